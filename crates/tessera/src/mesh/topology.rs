//! Mesh topology (§12.1.1): the report of what kind of surface a triangle mesh is, with the
//! definitions below used exactly, so results can be compared with other tools.
//!
//! - Polygons are fan-triangulated from their first vertex (the loaders do this). With `weld`,
//!   vertices with exactly equal positions (−0 = +0, no tolerance) are one vertex. A triangle
//!   that repeats a vertex is dropped and counted in `degenerate_faces`; zero-area triangles with
//!   three distinct vertices are kept and counted in `zero_area_faces`; a triangle with the same
//!   three vertices as an earlier one is kept and counted in `duplicate_faces`. `vertices` counts
//!   the vertices used by a kept triangle, `faces` the kept triangles, `edges` the distinct
//!   unordered vertex pairs that are a triangle side.
//! - An edge's valence is the number of triangles having it as a side: 1 boundary, 2 manifold,
//!   ≥ 3 non-manifold. A vertex's fans are the classes of its triangles linked through shared
//!   edges at the vertex; a vertex is non-manifold when it has more than one fan or is an end of
//!   a non-manifold edge.
//! - `is_watertight`: at least one face and every edge of valence 2 (pinched vertices allowed).
//!   `is_manifold`: watertight and no non-manifold vertex (the text's two conditions).
//!   `is_manifold_with_boundary`: every edge of valence 1 or 2 and every vertex one fan (closed
//!   manifolds included).
//! - `is_consistently_oriented`: every valence-2 edge is traversed in opposite directions by its
//!   two triangles. `is_orientable`: some choice of per-triangle flips makes that true
//!   (valence ≥ 3 edges ignored).
//! - `components`: triangles linked by shared edges. `boundary_loops`: the cycles of boundary
//!   edges, only for manifolds with boundary. `euler_characteristic` = V − E + F. `genus`: only
//!   for manifolds with boundary whose components are all orientable: Σ over components of
//!   (2 − χ_c − b_c)/2, b_c the component's boundary loops.

use super::Mesh;
use std::collections::HashMap;

/// The topology report. `None` where a quantity is not defined for the mesh.
/// Serialised (serde) with these field names; `None` becomes null.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct TopologyReport {
    pub vertices: usize,
    pub faces: usize,
    pub edges: usize,
    pub boundary_edges: usize,
    pub nonmanifold_edges: usize,
    pub nonmanifold_vertices: usize,
    pub degenerate_faces: usize,
    pub zero_area_faces: usize,
    pub duplicate_faces: usize,
    pub components: usize,
    pub boundary_loops: Option<usize>,
    pub euler_characteristic: i64,
    pub genus: Option<i64>,
    pub is_manifold: bool,
    pub is_manifold_with_boundary: bool,
    pub is_consistently_oriented: bool,
    pub is_orientable: bool,
    pub is_watertight: bool,
}

/// Union–find with path halving.
pub(crate) struct Dsu(Vec<u32>);

impl Dsu {
    pub(crate) fn new(n: usize) -> Dsu {
        Dsu((0..n as u32).collect())
    }
    pub(crate) fn find(&mut self, mut x: u32) -> u32 {
        while self.0[x as usize] != x {
            let p = self.0[self.0[x as usize] as usize];
            self.0[x as usize] = p;
            x = p;
        }
        x
    }
    pub(crate) fn union(&mut self, a: u32, b: u32) {
        let (a, b) = (self.find(a), self.find(b));
        if a != b {
            self.0[a as usize] = b;
        }
    }
}

/// Compressed adjacency lists: the neighbours of item i are `items[start[i]..start[i + 1]]`.
pub(crate) struct Csr<T> {
    start: Vec<u32>,
    items: Vec<T>,
}

impl<T: Copy + Default> Csr<T> {
    /// From (owner, item) pairs for `n` owners.
    pub(crate) fn new(n: usize, pairs: &[(u32, T)]) -> Csr<T> {
        let mut start = vec![0u32; n + 1];
        for &(o, _) in pairs {
            start[o as usize + 1] += 1;
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut items = vec![T::default(); pairs.len()];
        for &(o, it) in pairs {
            items[fill[o as usize] as usize] = it;
            fill[o as usize] += 1;
        }
        Csr { start, items }
    }

    pub(crate) fn of(&self, i: u32) -> &[T] {
        &self.items[self.start[i as usize] as usize..self.start[i as usize + 1] as usize]
    }
}

/// One triangle side: (smaller vertex, larger vertex, triangle, traversed smaller → larger).
type Side = (u32, u32, u32, bool);

/// All sides of `tris` sorted by edge, and the start of each edge's run (plus the end).
pub(crate) fn sorted_sides(tris: &[[u32; 3]]) -> (Vec<Side>, Vec<u32>) {
    let mut sides: Vec<Side> = Vec::with_capacity(tris.len() * 3);
    for (ti, t) in tris.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            sides.push((a.min(b), a.max(b), ti as u32, a < b));
        }
    }
    sides.sort_unstable_by_key(|s| ((s.0 as u64) << 32) | s.1 as u64);
    let mut runs = Vec::with_capacity(sides.len() / 2 + 1);
    for i in 0..sides.len() {
        if i == 0 || (sides[i].0, sides[i].1) != (sides[i - 1].0, sides[i - 1].1) {
            runs.push(i as u32);
        }
    }
    runs.push(sides.len() as u32);
    (sides, runs)
}

/// Over valence-2 edges, each triangle's neighbours and whether the two must differ in flip
/// (they traverse their shared edge the same way).
pub(crate) fn flip_constraints(f: usize, sides: &[Side], runs: &[u32]) -> Csr<(u32, bool)> {
    let mut pairs = Vec::new();
    for w in runs.windows(2) {
        if w[1] - w[0] == 2 {
            let (a, b) = (sides[w[0] as usize], sides[w[0] as usize + 1]);
            let differ = a.3 == b.3;
            pairs.push((a.2, (b.2, differ)));
            pairs.push((b.2, (a.2, differ)));
        }
    }
    Csr::new(f, &pairs)
}

/// Propagates orientation flips from triangle `start` over the constraints, setting `flip` for
/// every triangle reached. Returns the triangles reached and whether the constraints were all
/// satisfiable (orientable).
pub(crate) fn propagate_flips(
    nbrs: &Csr<(u32, bool)>,
    flip: &mut [Option<bool>],
    start: u32,
) -> (Vec<u32>, bool) {
    flip[start as usize] = Some(false);
    let mut stack = vec![start];
    let mut piece = vec![start];
    let mut ok = true;
    while let Some(t) = stack.pop() {
        let Some(ft) = flip[t as usize] else {
            continue; // set before pushing, always
        };
        for &(o, differ) in nbrs.of(t) {
            let want = ft ^ differ;
            match flip[o as usize] {
                None => {
                    flip[o as usize] = Some(want);
                    stack.push(o);
                    piece.push(o);
                }
                Some(x) if x != want => ok = false,
                _ => {}
            }
        }
    }
    (piece, ok)
}

/// The fans of vertex `vert` whose triangles are `list` (indices into `tris`): for each
/// triangle of `list`, a label shared by the triangles of the same fan (linked through shared
/// edges at the vertex), and the number of fans. `buf` is scratch space.
pub(crate) fn fans(
    vert: u32,
    list: &[u32],
    tris: &[[u32; 3]],
    buf: &mut Vec<(u32, u32)>,
) -> (Vec<u32>, usize) {
    buf.clear();
    for (li, &t) in list.iter().enumerate() {
        for &w in &tris[t as usize] {
            if w != vert {
                buf.push((w, li as u32));
            }
        }
    }
    buf.sort_unstable();
    let mut d = Dsu::new(list.len());
    for p in buf.windows(2) {
        if p[0].0 == p[1].0 {
            d.union(p[0].1, p[1].1);
        }
    }
    let labels: Vec<u32> = (0..list.len() as u32).map(|k| d.find(k)).collect();
    let count = labels
        .iter()
        .enumerate()
        .filter(|&(k, &l)| l == k as u32)
        .count();
    (labels, count)
}

/// Computes the report for `mesh` (its positions and triangles; other attributes are ignored).
/// Edges are found by sorting triangle sides, so the cost is O(n log n) with small constants.
///
/// # Example
///
/// A tetrahedron is watertight with genus 0 (χ = V − E + F = 4 − 6 + 4 = 2); without a face it
/// has one boundary loop.
///
/// ```
/// use tessera::math::Vec3;
/// use tessera::mesh::{topology, Mesh};
///
/// let mut m = Mesh {
///     positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z],
///     indices: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
///     ..Default::default()
/// };
/// let r = topology::report(&m, false);
/// assert!(r.is_watertight && r.is_consistently_oriented);
/// assert_eq!((r.euler_characteristic, r.genus), (2, Some(0)));
/// m.indices.pop();
/// let r = topology::report(&m, false);
/// assert_eq!((r.boundary_edges, r.boundary_loops), (3, Some(1)));
/// assert!(r.is_manifold_with_boundary && !r.is_watertight);
/// ```
pub fn report(mesh: &Mesh, weld: bool) -> TopologyReport {
    // Vertex identity: index, or exact position with −0 folded onto +0.
    let (id, nv): (Vec<u32>, usize) = if weld {
        let mut map: HashMap<[u32; 3], u32> = HashMap::with_capacity(mesh.positions.len());
        let b = |x: f32| (if x == 0.0 { 0.0f32 } else { x }).to_bits();
        let id = mesh
            .positions
            .iter()
            .map(|p| {
                let n = map.len() as u32;
                *map.entry([b(p.x), b(p.y), b(p.z)]).or_insert(n)
            })
            .collect();
        (id, map.len())
    } else {
        (
            (0..mesh.positions.len() as u32).collect(),
            mesh.positions.len(),
        )
    };
    let (mut degenerate, mut zero_area) = (0, 0);
    let mut tris: Vec<[u32; 3]> = Vec::with_capacity(mesh.indices.len());
    for t in &mesh.indices {
        let v = t.map(|i| id[i as usize]);
        if v[0] == v[1] || v[1] == v[2] || v[0] == v[2] {
            degenerate += 1;
            continue;
        }
        let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
        if (b - a).cross(c - a).length_squared() == 0.0 {
            zero_area += 1;
        }
        tris.push(v);
    }
    // Duplicates: triangles with the same vertex set as an earlier one.
    let duplicates = {
        let mut keys: Vec<[u32; 3]> = tris
            .iter()
            .map(|t| {
                let mut k = *t;
                k.sort_unstable();
                k
            })
            .collect();
        keys.sort_unstable();
        keys.windows(2).filter(|w| w[0] == w[1]).count()
    };
    let f = tris.len();
    let (sides, runs) = sorted_sides(&tris);
    let e = runs.len() - 1;
    let valence = |k: usize| (runs[k + 1] - runs[k]) as usize;
    let boundary_edges = (0..e).filter(|&k| valence(k) == 1).count();
    let nonmanifold_edges = (0..e).filter(|&k| valence(k) >= 3).count();

    // Vertices used, and per vertex its triangles.
    let mut inc_pairs = Vec::with_capacity(f * 3);
    for (ti, t) in tris.iter().enumerate() {
        for &v in t {
            inc_pairs.push((v, ti as u32));
        }
    }
    let incident: Csr<u32> = Csr::new(nv, &inc_pairs);
    let used: Vec<u32> = (0..nv as u32)
        .filter(|&v| !incident.of(v).is_empty())
        .collect();
    let v = used.len();

    // Non-manifold vertices: ends of non-manifold edges, and vertices with several fans. At v,
    // two of its triangles are in one fan when linked through shared edges (v, w): sort the
    // (w, triangle) pairs of v and join the triangles with equal w.
    let mut nonmanifold_vertex = vec![false; nv];
    for k in 0..e {
        if valence(k) >= 3 {
            let s = sides[runs[k] as usize];
            nonmanifold_vertex[s.0 as usize] = true;
            nonmanifold_vertex[s.1 as usize] = true;
        }
    }
    let mut multi_fan = false;
    let mut buf: Vec<(u32, u32)> = Vec::new();
    for &vert in &used {
        let list = incident.of(vert);
        if list.len() < 2 {
            continue;
        }
        let (_, n_fans) = fans(vert, list, &tris, &mut buf);
        if n_fans > 1 {
            multi_fan = true;
            nonmanifold_vertex[vert as usize] = true;
        }
    }
    let nonmanifold_vertices = nonmanifold_vertex.iter().filter(|&&x| x).count();

    // Components (triangles linked by any shared edge) and orientation.
    let mut comp = Dsu::new(f);
    let mut consistent = true;
    for k in 0..e {
        let run = &sides[runs[k] as usize..runs[k + 1] as usize];
        for w in run.windows(2) {
            comp.union(w[0].2, w[1].2);
        }
        if run.len() == 2 && run[0].3 == run[1].3 {
            consistent = false;
        }
    }
    let roots: Vec<u32> = (0..f as u32).map(|t| comp.find(t)).collect();
    let mut comp_of_root = vec![u32::MAX; f];
    let mut components = 0usize;
    for &r in &roots {
        if comp_of_root[r as usize] == u32::MAX {
            comp_of_root[r as usize] = components as u32;
            components += 1;
        }
    }
    let comp_of = |t: u32| comp_of_root[roots[t as usize] as usize] as usize;

    // Orientability: 2-colour the triangles by flips over valence-2 edges.
    let nbrs = flip_constraints(f, &sides, &runs);
    let mut flip: Vec<Option<bool>> = vec![None; f];
    let mut orientable = true;
    let mut comp_orientable = vec![true; components];
    for start in 0..f {
        if flip[start].is_some() {
            continue;
        }
        let (_, ok) = propagate_flips(&nbrs, &mut flip, start as u32);
        if !ok {
            orientable = false;
            comp_orientable[comp_of(start as u32)] = false;
        }
    }

    let is_watertight = f > 0 && boundary_edges == 0 && nonmanifold_edges == 0;
    let is_manifold = is_watertight && nonmanifold_vertices == 0;
    let is_manifold_with_boundary = nonmanifold_edges == 0 && !multi_fan;

    // Boundary loops (for manifolds with boundary every boundary vertex has two boundary
    // edges): the components of the boundary-edge graph, each in its mesh component.
    let (boundary_loops, genus) = if is_manifold_with_boundary {
        let mut d = Dsu::new(nv);
        for k in 0..e {
            if valence(k) == 1 {
                let s = sides[runs[k] as usize];
                d.union(s.0, s.1);
            }
        }
        let mut loop_comp: HashMap<u32, usize> = HashMap::new();
        for k in 0..e {
            if valence(k) == 1 {
                let s = sides[runs[k] as usize];
                loop_comp.insert(d.find(s.0), comp_of(s.2));
            }
        }
        let loops = loop_comp.len();
        let (mut cv, mut ce, mut cf, mut cb) = (
            vec![0i64; components],
            vec![0i64; components],
            vec![0i64; components],
            vec![0i64; components],
        );
        for &vert in &used {
            cv[comp_of(incident.of(vert)[0])] += 1;
        }
        for k in 0..e {
            ce[comp_of(sides[runs[k] as usize].2)] += 1;
        }
        for t in 0..f as u32 {
            cf[comp_of(t)] += 1;
        }
        for &c in loop_comp.values() {
            cb[c] += 1;
        }
        let genus = comp_orientable.iter().all(|&o| o).then(|| {
            (0..components)
                .map(|c| (2 - (cv[c] - ce[c] + cf[c]) - cb[c]) / 2)
                .sum()
        });
        (Some(loops), genus)
    } else {
        (None, None)
    };

    TopologyReport {
        vertices: v,
        faces: f,
        edges: e,
        boundary_edges,
        nonmanifold_edges,
        nonmanifold_vertices,
        degenerate_faces: degenerate,
        zero_area_faces: zero_area,
        duplicate_faces: duplicates,
        components,
        boundary_loops,
        euler_characteristic: v as i64 - e as i64 + f as i64,
        genus,
        is_manifold,
        is_manifold_with_boundary,
        is_consistently_oriented: consistent,
        is_orientable: orientable,
        is_watertight,
    }
}

/// Where a mesh's problems are, for drawing them: edges and vertices by position, faces by index
/// into `mesh.indices`.
#[derive(Clone, Debug, Default)]
pub struct Problems {
    pub boundary_edges: Vec<(crate::math::Vec3, crate::math::Vec3)>,
    pub nonmanifold_edges: Vec<(crate::math::Vec3, crate::math::Vec3)>,
    pub nonmanifold_vertices: Vec<crate::math::Vec3>,
    /// The triangles repair would flip to orient their component consistently (the minority).
    pub inconsistent_faces: Vec<usize>,
}

/// Locates the problems the report counts (same definitions; `weld` as in [`report`]).
pub fn problems(mesh: &Mesh, weld: bool) -> Problems {
    let b = |x: f32| (if x == 0.0 { 0.0f32 } else { x }).to_bits();
    let mut map: HashMap<[u32; 3], u32> = HashMap::new();
    let id: Vec<u32> = (0..mesh.positions.len())
        .map(|i| {
            if weld {
                let p = mesh.positions[i];
                let n = map.len() as u32;
                *map.entry([b(p.x), b(p.y), b(p.z)]).or_insert(n)
            } else {
                i as u32
            }
        })
        .collect();
    let nv = if weld {
        map.len()
    } else {
        mesh.positions.len()
    };
    // Kept triangles and where they came from; a position for every vertex id.
    let mut pos = vec![crate::math::Vec3::ZERO; nv];
    for (i, &v) in id.iter().enumerate() {
        pos[v as usize] = mesh.positions[i];
    }
    let (mut tris, mut origin) = (Vec::new(), Vec::new());
    for (k, t) in mesh.indices.iter().enumerate() {
        let v = t.map(|i| id[i as usize]);
        if v[0] != v[1] && v[1] != v[2] && v[0] != v[2] {
            tris.push(v);
            origin.push(k);
        }
    }
    let (sides, runs) = sorted_sides(&tris);
    let mut out = Problems::default();
    let mut nm_vertex = vec![false; nv];
    for w in runs.windows(2) {
        let run = &sides[w[0] as usize..w[1] as usize];
        let e = (pos[run[0].0 as usize], pos[run[0].1 as usize]);
        match run.len() {
            1 => out.boundary_edges.push(e),
            2 => {}
            _ => {
                out.nonmanifold_edges.push(e);
                nm_vertex[run[0].0 as usize] = true;
                nm_vertex[run[0].1 as usize] = true;
            }
        }
    }
    // Several fans at a vertex (as in the report).
    let mut inc = Vec::new();
    for (ti, t) in tris.iter().enumerate() {
        for &v in t {
            inc.push((v, ti as u32));
        }
    }
    let incident: Csr<u32> = Csr::new(nv, &inc);
    for vert in 0..nv as u32 {
        let list = incident.of(vert);
        if list.len() < 2 {
            continue;
        }
        let mut buf = Vec::new();
        if fans(vert, list, &tris, &mut buf).1 > 1 {
            nm_vertex[vert as usize] = true;
        }
    }
    out.nonmanifold_vertices = (0..nv).filter(|&v| nm_vertex[v]).map(|v| pos[v]).collect();
    // The minority of each consistently orientable piece.
    let nbrs = flip_constraints(tris.len(), &sides, &runs);
    let mut flip = vec![None; tris.len()];
    for start in 0..tris.len() {
        if flip[start].is_some() {
            continue;
        }
        let (piece, _) = propagate_flips(&nbrs, &mut flip, start as u32);
        let flipped: Vec<u32> = piece
            .iter()
            .copied()
            .filter(|&t| flip[t as usize] == Some(true))
            .collect();
        let minority = if flipped.len() * 2 > piece.len() {
            piece
                .iter()
                .copied()
                .filter(|&t| flip[t as usize] != Some(true))
                .collect()
        } else {
            flipped
        };
        out.inconsistent_faces
            .extend(minority.into_iter().map(|t| origin[t as usize]));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;
    use crate::mesh::generate;

    fn mesh(positions: Vec<Vec3>, indices: Vec<[u32; 3]>) -> Mesh {
        Mesh {
            positions,
            indices,
            ..Default::default()
        }
    }

    fn tetrahedron() -> Mesh {
        mesh(
            vec![Vec3::new(0.0, 0.0, 0.0), Vec3::X, Vec3::Y, Vec3::Z],
            vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        )
    }

    #[test]
    fn tetrahedron_is_a_sphere() {
        let r = report(&tetrahedron(), false);
        assert_eq!(
            (
                r.vertices,
                r.edges,
                r.faces,
                r.euler_characteristic,
                r.genus
            ),
            (4, 6, 4, 2, Some(0))
        );
        assert!(r.is_manifold && r.is_watertight && r.is_consistently_oriented && r.is_orientable);
        assert_eq!(r.boundary_loops, Some(0));
    }

    #[test]
    fn welded_cube_and_torus() {
        let r = report(&generate::cube(1.0), true);
        assert_eq!(
            (r.vertices, r.edges, r.faces, r.genus),
            (8, 18, 12, Some(0))
        );
        assert!(r.is_manifold && r.is_consistently_oriented);
        // Unwelded, the cube is six separate squares with boundaries.
        let u = report(&generate::cube(1.0), false);
        assert_eq!(
            (u.components, u.boundary_loops, u.is_watertight),
            (6, Some(6), false)
        );
        let t = report(&generate::torus(1.0, 0.3, 24, 12), true);
        assert_eq!((t.euler_characteristic, t.genus), (0, Some(1)));
        assert!(t.is_manifold);
    }

    /// The boundary surface of a set of unit voxels: a quad (two triangles, outward) for every
    /// voxel face with no voxel behind it, vertices shared on the integer grid.
    fn voxel_surface(voxels: &[(i32, i32, i32)]) -> Mesh {
        let set: std::collections::HashSet<_> = voxels.iter().copied().collect();
        let mut ids: HashMap<(i32, i32, i32), u32> = HashMap::new();
        let mut m = Mesh::default();
        let mut id = |p: (i32, i32, i32), m: &mut Mesh| {
            *ids.entry(p).or_insert_with(|| {
                m.positions
                    .push(Vec3::new(p.0 as f32, p.1 as f32, p.2 as f32));
                m.positions.len() as u32 - 1
            })
        };
        for &(x, y, z) in voxels {
            // (neighbour offset, the face's four corners counter-clockwise seen from outside)
            type Cell = (i32, i32, i32);
            let faces: [(Cell, [Cell; 4]); 6] = [
                ((1, 0, 0), [(1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1)]),
                ((-1, 0, 0), [(0, 0, 0), (0, 0, 1), (0, 1, 1), (0, 1, 0)]),
                ((0, 1, 0), [(0, 1, 0), (0, 1, 1), (1, 1, 1), (1, 1, 0)]),
                ((0, -1, 0), [(0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)]),
                ((0, 0, 1), [(0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]),
                ((0, 0, -1), [(0, 0, 0), (0, 1, 0), (1, 1, 0), (1, 0, 0)]),
            ];
            for (d, corners) in faces {
                if set.contains(&(x + d.0, y + d.1, z + d.2)) {
                    continue;
                }
                let c = corners.map(|(a, b, c)| id((x + a, y + b, z + c), &mut m));
                m.indices.push([c[0], c[1], c[2]]);
                m.indices.push([c[0], c[2], c[3]]);
            }
        }
        m
    }

    #[test]
    fn genus_two_surface() {
        // A 3 × 5 × 1 slab of voxels with two holes: a double torus.
        let voxels: Vec<(i32, i32, i32)> = (0..3)
            .flat_map(|x| (0..5).map(move |y| (x, y, 0)))
            .filter(|&(x, y, _)| !(x == 1 && (y == 1 || y == 3)))
            .collect();
        let r = report(&voxel_surface(&voxels), false);
        assert!(r.is_manifold && r.is_consistently_oriented, "{r:?}");
        assert_eq!((r.euler_characteristic, r.genus), (-2, Some(2)));
        // One hole: a torus; a solid block: a sphere.
        let one: Vec<_> = voxels.iter().copied().chain([(1, 3, 0)]).collect();
        assert_eq!(report(&voxel_surface(&one), false).genus, Some(1));
        let solid: Vec<_> = (0..3)
            .flat_map(|x| (0..5).map(move |y| (x, y, 0)))
            .collect();
        assert_eq!(report(&voxel_surface(&solid), false).genus, Some(0));
    }

    #[test]
    fn mobius_band_is_not_orientable() {
        // The generator's band: a strip of quads whose ends are joined with a half twist.
        let r = report(&generate::mobius(1.0, 0.6, 12), false);
        assert!(!r.is_orientable && !r.is_consistently_oriented);
        assert!(r.is_manifold_with_boundary && !r.is_watertight);
        assert_eq!(
            r.boundary_loops,
            Some(1),
            "a Möbius band has one boundary curve"
        );
        assert_eq!(r.genus, None);
        assert_eq!(r.euler_characteristic, 0);
    }

    #[test]
    fn bowtie_and_fin_are_non_manifold() {
        // Two triangles sharing only a vertex.
        let bow = mesh(
            vec![
                Vec3::ZERO,
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(-1.0, 0.0, 0.0),
                Vec3::new(-1.0, -1.0, 0.0),
            ],
            vec![[0, 1, 2], [0, 3, 4]],
        );
        let r = report(&bow, false);
        assert_eq!(
            (r.nonmanifold_vertices, r.nonmanifold_edges, r.components),
            (1, 0, 2)
        );
        assert!(!r.is_manifold_with_boundary && r.boundary_loops.is_none());
        // Three triangles on one edge.
        let fin = mesh(
            vec![
                Vec3::ZERO,
                Vec3::X,
                Vec3::Y,
                Vec3::Z,
                Vec3::new(0.0, -1.0, 0.0),
            ],
            vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
        );
        let r = report(&fin, false);
        assert_eq!((r.nonmanifold_edges, r.nonmanifold_vertices), (1, 2));
        assert!(!r.is_manifold_with_boundary && !r.is_watertight);
    }

    #[test]
    fn flipped_face_and_open_cylinder() {
        let mut t = tetrahedron();
        t.indices[3] = [1, 3, 2];
        let r = report(&t, false);
        assert!(!r.is_consistently_oriented && r.is_orientable && r.is_manifold);
        // An open cylinder: 2 boundary loops, χ = 0, genus 0.
        let r = report(&generate::cylinder(1.0, 1.0, 16, false), false);
        assert_eq!(
            (r.boundary_loops, r.euler_characteristic, r.genus),
            (Some(2), 0, Some(0))
        );
        assert!(r.is_manifold_with_boundary && r.is_consistently_oriented);
    }

    #[test]
    fn degenerate_zero_area_and_duplicates_are_counted() {
        let m = mesh(
            vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(2.0, 0.0, 0.0)],
            vec![[0, 1, 2], [0, 0, 1], [0, 1, 3], [2, 0, 1]],
        );
        let r = report(&m, false);
        assert_eq!(
            (
                r.degenerate_faces,
                r.zero_area_faces,
                r.duplicate_faces,
                r.faces
            ),
            (1, 1, 1, 3)
        );
        let j = serde_json::to_value(r).unwrap();
        assert!(j["degenerate_faces"] == 1 && j["genus"].is_null(), "{j}");
    }
}
