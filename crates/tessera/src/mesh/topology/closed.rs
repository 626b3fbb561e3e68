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
    if tris.is_empty() || tris.len() >= 1 << 30 {
        return None; // (corners are named in 32 bits)
    }
    let (start, corners) = corners_by_vertex(tris, nv);
    let corners_of = |v: usize| &corners[start[v] as usize..start[v + 1] as usize];
    // Runs of vertices, each walked once for its fans and figures and for the components: a
    // run joins its own edges (both ends in it) in its part of the union–find, and keeps
    // those to later runs (few, where neighbouring vertices have near indices) for after.
    const RUN: usize = 4096;
    let mut parent: Vec<u32> = (0..nv as u32).collect();
    let runs: Vec<(Tally, Vec<(u32, u32)>)> = parent
        .par_chunks_mut(RUN)
        .enumerate()
        .map(|(r, part)| {
            let (lo, hi) = ((r * RUN) as u32, (r * RUN + part.len()) as u32);
            let mut t = Tally::default();
            let mut between = Vec::new();
            let (mut l, mut scratch) = (Vec::new(), Vec::new());
            for v in lo..hi {
                let named = corners_of(v as usize);
                if named.is_empty() {
                    continue;
                }
                l.clear();
                l.extend(named.iter().map(|&k| next_previous(tris, k)));
                if !one_fan(&l, &mut scratch) {
                    return None;
                }
                t.vertices += 1;
                t.duplicates += usize::from(l.len() == 2 && l[0][0] > v && l[0][1] > v);
                for &[w, _] in &l {
                    if w > v {
                        t.edges += 1;
                        if w < hi {
                            uf::join(part, lo, v, w);
                        } else {
                            between.push((v, w));
                        }
                    }
                }
            }
            Some((t, between))
        })
        .collect::<Option<_>>()?;
    let mut tally = Tally::default();
    for (t, between) in runs {
        tally.vertices += t.vertices;
        tally.edges += t.edges;
        tally.duplicates += t.duplicates;
        for (a, b) in between {
            uf::join(&mut parent, 0, a, b);
        }
    }
    // Components: the vertices joined by the edges (every vertex one fan, so triangles that
    // share a vertex are joined through their fan's edges).
    let components = (0..nv as u32)
        .filter(|&v| start[v as usize + 1] > start[v as usize] && uf::root(&mut parent, 0, v) == v)
        .count();
    Some(Closed {
        vertices: tally.vertices,
        edges: tally.edges,
        duplicates: tally.duplicates,
        components,
    })
}

/// Corner `k` (triangle k / 4, its corner k % 4) as (next, previous): the triangle runs
/// previous → its vertex → next.
#[inline]
fn next_previous(tris: &[[u32; 3]], k: u32) -> [u32; 2] {
    let t = tris[(k >> 2) as usize];
    match k & 3 {
        0 => [t[1], t[2]],
        1 => [t[2], t[0]],
        _ => [t[0], t[1]],
    }
}

/// A union–find over a part of the vertices, [base, base + parent.len()), each joined class
/// named by its smallest vertex.
mod uf {
    pub(super) fn root(parent: &mut [u32], base: u32, mut x: u32) -> u32 {
        while parent[(x - base) as usize] != x {
            let p = parent[(parent[(x - base) as usize] - base) as usize];
            parent[(x - base) as usize] = p;
            x = p;
        }
        x
    }

    pub(super) fn join(parent: &mut [u32], base: u32, a: u32, b: u32) {
        let (a, b) = (root(parent, base, a), root(parent, base, b));
        if a != b {
            parent[(a.max(b) - base) as usize] = a.min(b);
        }
    }
}

/// Every corner, named triangle · 4 + its corner (0, 1, 2), grouped by vertex in triangle
/// order: vertex v's are `corners[start[v]..start[v + 1]]` (a counting sort). Four bytes a
/// corner, where the corner's (next, previous) would take eight: they are read back from the
/// triangle, which for a vertex's few corners costs less than the memory would.
fn corners_by_vertex(tris: &[[u32; 3]], nv: usize) -> (Vec<u32>, Vec<u32>) {
    let start = super::parts::corner_starts(nv, tris);
    let mut fill = start.clone();
    let mut corners = vec![0u32; tris.len() * 3];
    for (t, tri) in tris.iter().enumerate() {
        for (k, &v) in tri.iter().enumerate() {
            let f = &mut fill[v as usize];
            corners[*f as usize] = (t as u32) << 2 | k as u32;
            *f += 1;
        }
    }
    (start, corners)
}

/// Whether the corners `l` (next, previous) of a vertex are one fan of a closed, consistently
/// oriented manifold: stepping from corner 0 to the corner whose next is the current one's
/// previous (the neighbour across the side previous–v) comes back to corner 0 in exactly
/// d = `l.len()` steps. `scratch` is working space for vertices of many corners.
///
/// That one walk checks every condition. It meets d distinct corners (one met twice before
/// corner 0 would be on a cycle that never returns), so every corner's previous is some
/// corner's next (every side w → v has its opposite v → w) and the step is a permutation.
/// A lookup by next can reach d distinct corners only if the nexts are distinct (no side
/// v → w run twice), and a permutation leaves no two corners with one previous (no side
/// w → v run twice). So every edge at v is the side of exactly two triangles, in opposite
/// directions, and the triangles at v are one cycle around it: one fan.
fn one_fan(l: &[[u32; 2]], scratch: &mut Vec<u64>) -> bool {
    if l.len() <= 32 {
        // A scan of the corners for each step.
        one_cycle(l, |w| l.iter().position(|o| o[0] == w))
    } else {
        // The nexts sorted (next · 2³² + corner), each step a binary search.
        scratch.clear();
        scratch.extend(
            l.iter()
                .enumerate()
                .map(|(i, c)| (c[0] as u64) << 32 | i as u64),
        );
        scratch.sort_unstable();
        one_cycle(l, |w| {
            let k = scratch.partition_point(|&e| ((e >> 32) as u32) < w);
            scratch
                .get(k)
                .filter(|&&e| (e >> 32) as u32 == w)
                .map(|&e| e as u32 as usize)
        })
    }
}

/// The walk of [`one_fan`]: `corner_with_next(w)` is a corner whose next is w, if any.
#[inline]
fn one_cycle(l: &[[u32; 2]], corner_with_next: impl Fn(u32) -> Option<usize>) -> bool {
    let (mut i, mut n) = (0, 0);
    loop {
        let Some(j) = corner_with_next(l[i][1]) else {
            return false;
        };
        n += 1;
        if j == 0 || n >= l.len() {
            return j == 0 && n == l.len();
        }
        i = j;
    }
}
