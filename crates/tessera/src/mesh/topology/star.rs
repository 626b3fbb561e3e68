//! The per-vertex pass of the topology report. Around each vertex v (its star: the triangles
//! with v as a corner) every triangle gives two entries, one for each of its other corners w,
//! with the direction in which the triangle traverses the side vw. Sorted by w, the entries
//! give, for each w, the triangles sharing the edge vw; the edges with w > v are v's own (so
//! each edge is counted at exactly one end), and linking the triangles that share any edge at
//! v gives v's fans. Vertices are independent, so the pass runs in parallel, and its working
//! set is one star.

use super::parts::Csr;
use rayon::prelude::*;

/// What the stars of all vertices found.
#[derive(Default)]
pub(super) struct Stars {
    pub edges: usize,
    pub boundary_edges: usize,
    pub nonmanifold_edges: usize,
    /// Triangles with the same three vertices as another one, less one per such set.
    pub duplicates: usize,
    /// Whether some edge of valence 2 is traversed the same way by both its triangles.
    pub inconsistent: bool,
    /// Whether some vertex has more than one fan.
    pub multi_fan: bool,
    /// Vertices with several fans and the ends of non-manifold edges (with repeats).
    pub nonmanifold_marks: Vec<u32>,
    /// For each edge of valence 2: its triangles, and whether their flips must differ (they
    /// traverse the edge the same way).
    pub flips: Vec<(u32, u32, bool)>,
    /// For each edge of valence ≥ 3, its triangles in consecutive pairs (one component).
    pub links: Vec<(u32, u32)>,
    /// Boundary edges: both vertices and the triangle.
    pub boundary: Vec<(u32, u32, u32)>,
}

impl Stars {
    /// The counts and flags of `parts` together (their lists are left apart, to be read in
    /// order, rather than copied into one).
    pub fn total(parts: &[Stars]) -> Stars {
        let mut t = Stars::default();
        for o in parts {
            t.edges += o.edges;
            t.boundary_edges += o.boundary_edges;
            t.nonmanifold_edges += o.nonmanifold_edges;
            t.duplicates += o.duplicates;
            t.inconsistent |= o.inconsistent;
            t.multi_fan |= o.multi_fan;
        }
        t
    }
}

/// Scratch space for one star.
#[derive(Default)]
struct Scratch {
    /// w, the index in the star and whether the side is traversed from the smaller vertex to
    /// the larger, packed as w · 2³² + index · 2 + direction (so sorting is by w).
    sides: Vec<u64>,
    /// Union–find over the star's triangles, for its fans.
    fan: Vec<u32>,
    /// The other two corners (sorted) of the triangles whose smallest corner is v.
    led: Vec<(u32, u32)>,
}

fn root(fan: &mut [u32], mut x: u32) -> u32 {
    while fan[x as usize] != x {
        let p = fan[fan[x as usize] as usize];
        fan[x as usize] = p;
        x = p;
    }
    x
}

/// Walks the star of `v` (its triangles `list`), adding what it finds to `out`; returns the
/// number of edges v leads.
fn star(v: u32, list: &[u32], tris: &[[u32; 3]], s: &mut Scratch, out: &mut Stars) -> u32 {
    s.sides.clear();
    s.led.clear();
    for (li, &t) in list.iter().enumerate() {
        let c = tris[t as usize];
        let k = if c[0] == v {
            0
        } else if c[1] == v {
            1
        } else {
            2
        };
        let (next, prev) = (c[(k + 1) % 3], c[(k + 2) % 3]);
        // The triangle runs prev → v → next.
        let side = |w: u32, up: bool| (w as u64) << 32 | (li as u64) << 1 | up as u64;
        s.sides.push(side(next, v < next));
        s.sides.push(side(prev, prev < v));
        if v < next && v < prev {
            s.led.push((next.min(prev), next.max(prev)));
        }
    }
    s.sides.sort_unstable();
    let (w_of, li_of, up_of) = (
        |e: u64| (e >> 32) as u32,
        |e: u64| (e as u32 >> 1) as usize,
        |e: u64| e & 1 == 1,
    );
    s.fan.clear();
    s.fan.extend(0..list.len() as u32);
    let mut led = 0;
    let mut a = 0;
    while a < s.sides.len() {
        let w = w_of(s.sides[a]);
        let mut b = a + 1;
        while b < s.sides.len() && w_of(s.sides[b]) == w {
            b += 1;
        }
        let run = &s.sides[a..b];
        for p in run.windows(2) {
            let (x, y) = (
                root(&mut s.fan, li_of(p[0]) as u32),
                root(&mut s.fan, li_of(p[1]) as u32),
            );
            s.fan[x as usize] = y;
        }
        if w > v {
            led += 1;
            match run.len() {
                1 => {
                    out.boundary_edges += 1;
                    out.boundary.push((v, w, list[li_of(run[0])]));
                }
                2 => {
                    let same = up_of(run[0]) == up_of(run[1]);
                    out.inconsistent |= same;
                    out.flips
                        .push((list[li_of(run[0])], list[li_of(run[1])], same));
                }
                _ => {
                    out.nonmanifold_edges += 1;
                    out.nonmanifold_marks.extend([v, w]);
                    for p in run.windows(2) {
                        out.links.push((list[li_of(p[0])], list[li_of(p[1])]));
                    }
                }
            }
        }
        a = b;
    }
    let fans = (0..list.len() as u32)
        .filter(|&k| s.fan[k as usize] == k)
        .count();
    if fans > 1 {
        out.multi_fan = true;
        out.nonmanifold_marks.push(v);
    }
    if s.led.len() > 1 {
        s.led.sort_unstable();
        out.duplicates += s.led.windows(2).filter(|p| p[0] == p[1]).count();
    }
    out.edges += led as usize;
    led
}

/// Walks every vertex's star, a block of vertices at a time (what each block found, in vertex
/// order); `led[v]` is set to the number of edges v leads.
pub(super) fn stars(tris: &[[u32; 3]], incident: &Csr<u32>, led: &mut [u32]) -> Vec<Stars> {
    const CHUNK: usize = 2048;
    led.par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(ci, chunk)| {
            // About three edges a vertex, each of valence 2 on a closed surface.
            let mut out = Stars {
                flips: Vec::with_capacity(chunk.len() * 3),
                ..Stars::default()
            };
            let mut s = Scratch::default();
            for (k, slot) in chunk.iter_mut().enumerate() {
                let v = (ci * CHUNK + k) as u32;
                *slot = star(v, incident.of(v), tris, &mut s, &mut out);
            }
            out
        })
        .collect()
}
