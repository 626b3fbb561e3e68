//! The topology report's quick path, for the commonest mesh a report meets: a closed,
//! consistently oriented manifold (every edge the side of exactly two triangles, traversed in
//! opposite directions, and every vertex one fan). Such a mesh is recognised, and its report
//! made, from each vertex's corners alone; any other mesh is left to the general walk of
//! `star`, which this path's answers must equal (tested against it and the plain reference).
//!
//! Each corner of a triangle at vertex v gives the pair (next, previous): the triangle runs
//! previous → v → next. Around v, the triangle with corner (n, p) meets, across its side p–v,
//! the triangle whose side v–p runs from v, that is the corner whose next is p. So, at v:
//! - the nexts are distinct (no side v → w run twice) and every previous is a next (every side
//!   w → v has its opposite v → w), which makes every edge at v the side of exactly two
//!   triangles traversed in opposite directions, and no edge a boundary;
//! - "the corner whose next is my previous" is then a permutation of v's corners, the step
//!   from one triangle to the next around v, and v is one fan when it is a single cycle.
//!
//! If every vertex passes, the mesh is closed, manifold and consistently oriented, hence
//! orientable, with no boundary loops, and each closed orientable component c has genus
//! (2 − χ_c)/2, so the genus is components − χ/2. Two triangles with the same three vertices
//! can only be the two faces of a separate "pillow" (each edge of one is shared with the
//! other, and with nothing else): its vertices have two corners each.

use super::parts::Dsu;
use rayon::prelude::*;

/// What the quick path found for a closed, consistently oriented manifold.
pub(super) struct Closed {
    /// Vertices with at least one triangle.
    pub vertices: usize,
    pub edges: usize,
    /// Triangles with the same three vertices as another (one per pillow).
    pub duplicates: usize,
    pub components: usize,
}

/// What a run of vertices found: the vertices used, the edges they lead (to a larger
/// vertex), the pillows they lead.
#[derive(Clone, Copy, Default)]
struct Tally {
    vertices: usize,
    edges: usize,
    duplicates: usize,
}

/// The report's figures for `tris` (no triangle repeating a vertex) over `nv` vertices when
/// the mesh is a closed, consistently oriented manifold; `None` when it is not one.
pub(super) fn closed_manifold(tris: &[[u32; 3]], nv: usize) -> Option<Closed> {
    if tris.is_empty() {
        return None;
    }
    let (start, corners) = corners_by_vertex(tris, nv);
    let corners_of = |v: usize| &corners[start[v] as usize..start[v + 1] as usize];
    const CHUNK: usize = 4096;
    let tally = (0..nv.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut t = Tally::default();
            let mut scratch = (Vec::new(), Vec::new());
            for v in c * CHUNK..((c + 1) * CHUNK).min(nv) {
                let l = corners_of(v);
                if l.is_empty() {
                    continue;
                }
                if !one_fan(l, &mut scratch) {
                    return None;
                }
                let v = v as u32;
                t.vertices += 1;
                t.edges += l.iter().filter(|c| c[0] > v).count();
                t.duplicates += usize::from(l.len() == 2 && l[0][0] > v && l[0][1] > v);
            }
            Some(t)
        })
        .try_reduce(Tally::default, |a, b| {
            Some(Tally {
                vertices: a.vertices + b.vertices,
                edges: a.edges + b.edges,
                duplicates: a.duplicates + b.duplicates,
            })
        })?;
    // Components: the vertices joined by the edges (every vertex one fan, so triangles that
    // share a vertex are joined through their fan's edges).
    let mut d = Dsu::new(nv);
    for v in 0..nv {
        for c in corners_of(v) {
            if c[0] > v as u32 {
                d.union(v as u32, c[0]);
            }
        }
    }
    let components = (0..nv)
        .filter(|&v| start[v] < start[v + 1] && d.find(v as u32) == v as u32)
        .count();
    Some(Closed {
        vertices: tally.vertices,
        edges: tally.edges,
        duplicates: tally.duplicates,
        components,
    })
}

/// Every corner's (next, previous), grouped by vertex in triangle order: vertex v's are
/// `corners[start[v]..start[v + 1]]` (a counting sort).
fn corners_by_vertex(tris: &[[u32; 3]], nv: usize) -> (Vec<u32>, Vec<[u32; 2]>) {
    let mut start = vec![0u32; nv + 1];
    for t in tris {
        for &v in t {
            start[v as usize + 1] += 1;
        }
    }
    for i in 0..nv {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut corners = vec![[0u32; 2]; tris.len() * 3];
    for &[a, b, c] in tris {
        for (v, next, prev) in [(a, b, c), (b, c, a), (c, a, b)] {
            let f = &mut fill[v as usize];
            corners[*f as usize] = [next, prev];
            *f += 1;
        }
    }
    (start, corners)
}

/// Whether a vertex with corners `l` (next, previous) passes: distinct nexts, distinct
/// previouses each of which is a next (so "the corner whose next is my previous" is a
/// permutation), and that permutation one cycle through all of them. `scratch` is working
/// space for vertices of many corners.
fn one_fan(l: &[[u32; 2]], scratch: &mut (Vec<u64>, Vec<u32>)) -> bool {
    let d = l.len();
    if d <= 32 {
        // Side by side: each corner's step, each corner reached once.
        let mut step = [0u8; 32];
        let mut hit = 0u32;
        for (i, c) in l.iter().enumerate() {
            if l[i + 1..].iter().any(|o| o[0] == c[0]) {
                return false; // a side v → w run twice
            }
            let Some(j) = l.iter().position(|o| o[0] == c[1]) else {
                return false; // w → v with no v → w: a boundary or a flipped neighbour
            };
            step[i] = j as u8;
            hit |= 1 << j;
        }
        // Two corners with the same previous: a side w → v run twice.
        hit.count_ones() as usize == d && one_cycle(d, |i| step[i] as usize)
    } else {
        // Sorted nexts (next · 2³² + corner), each previous found by binary search.
        let (nexts, prevs) = scratch;
        nexts.clear();
        nexts.extend(l.iter().enumerate().map(|(i, c)| (c[0] as u64) << 32 | i as u64));
        nexts.sort_unstable();
        prevs.clear();
        prevs.extend(l.iter().map(|c| c[1]));
        prevs.sort_unstable();
        if nexts.windows(2).any(|p| p[0] >> 32 == p[1] >> 32)
            || prevs.windows(2).any(|p| p[0] == p[1])
        {
            return false;
        }
        let find = |w: u32| {
            let k = nexts.partition_point(|&e| ((e >> 32) as u32) < w);
            nexts
                .get(k)
                .filter(|&&e| (e >> 32) as u32 == w)
                .map(|&e| e as u32 as usize)
        };
        // Distinct previouses, all among the distinct nexts: the step is a permutation.
        let mut step = Vec::with_capacity(d);
        for c in l {
            match find(c[1]) {
                Some(j) => step.push(j),
                None => return false,
            }
        }
        one_cycle(d, |i| step[i])
    }
}

/// Whether the permutation `step` of 0..d is one cycle: d steps from 0 back to 0.
#[inline]
fn one_cycle(d: usize, step: impl Fn(usize) -> usize) -> bool {
    let (mut i, mut n) = (step(0), 1);
    while i != 0 && n <= d {
        i = step(i);
        n += 1;
    }
    n == d
}
