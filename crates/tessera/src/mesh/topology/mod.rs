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

mod closed;
mod parts;
mod problems;
#[cfg(test)]
mod reference;
mod star;
#[cfg(test)]
mod tests;

pub(crate) use parts::{fans, flip_constraints, propagate_flips, sorted_sides, Csr, Dsu};
pub use problems::{problems, Problems};

use super::Mesh;
use parts::ParityDsu;
use rayon::prelude::*;
use std::borrow::Cow;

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

/// Computes the report for `mesh` (its positions and triangles; other attributes are ignored).
/// A closed, consistently oriented manifold (the commonest mesh checked) is recognised from
/// each vertex's corners alone, and its report made from them (`closed`). Any other mesh
/// takes the general walk: each vertex's triangles are listed by counting, and each vertex's
/// star (its triangles) is walked on its own, in parallel; components and orientability come
/// from a union–find with parity over the edges the stars found. Both are linear in the
/// triangles but for the small sort or scan within each vertex's corners.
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
    let classes = weld.then(|| super::weld::position_classes(&mesh.positions, 0.0));
    report_by(
        mesh,
        classes
            .as_ref()
            .map(|(class, first)| (class.as_slice(), first.len())),
    )
}

/// [`report`] with the vertices' identities given: None for their indices, or each vertex's
/// class (numbered from 0) and the number of classes.
pub(crate) fn report_by(mesh: &Mesh, classes: Option<(&[u32], usize)>) -> TopologyReport {
    let (id, nv) = match classes {
        Some((class, n)) => (Some(class), n),
        None => (None, mesh.positions.len()),
    };
    let vid = |t: &[u32; 3]| t.map(|i| id.map_or(i, |id| id[i as usize]));
    let distinct = |v: &[u32; 3]| v[0] != v[1] && v[1] != v[2] && v[0] != v[2];
    // The kept triangles: the mesh's own when none is dropped and there is no weld.
    let tris: Cow<[[u32; 3]]> = if id.is_none() && mesh.indices.par_iter().all(distinct) {
        Cow::Borrowed(&mesh.indices)
    } else {
        Cow::Owned(mesh.indices.par_iter().map(vid).filter(distinct).collect())
    };
    let degenerate = mesh.indices.len() - tris.len();
    let zero_area = mesh
        .indices
        .par_iter()
        .filter(|t| {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            distinct(&vid(t)) && (b - a).cross(c - a).length_squared() == 0.0
        })
        .count();
    let f = tris.len();
    if let Some(c) = closed::closed_manifold(&tris, nv) {
        let euler = c.vertices as i64 - c.edges as i64 + f as i64;
        return TopologyReport {
            vertices: c.vertices,
            faces: f,
            edges: c.edges,
            boundary_edges: 0,
            nonmanifold_edges: 0,
            nonmanifold_vertices: 0,
            degenerate_faces: degenerate,
            zero_area_faces: zero_area,
            duplicate_faces: c.duplicates,
            components: c.components,
            boundary_loops: Some(0),
            euler_characteristic: euler,
            // Each component closed and orientable: genus (2 − χ_c)/2, summed.
            genus: Some(c.components as i64 - euler / 2),
            is_manifold: true,
            is_manifold_with_boundary: true,
            is_consistently_oriented: true,
            is_orientable: true,
            is_watertight: true,
        };
    }
    let incident = Csr::incidence(nv, &tris);
    let mut led = vec![0u32; nv];
    let parts = star::stars(&tris, &incident, &mut led);
    let stars = star::Stars::total(&parts);
    let e = stars.edges;
    let v = (0..nv as u32)
        .into_par_iter()
        .filter(|&x| !incident.of(x).is_empty())
        .count();
    let mut marks: Vec<u32> = parts
        .iter()
        .flat_map(|p| p.nonmanifold_marks.iter().copied())
        .collect();
    marks.sort_unstable();
    marks.dedup();
    let nonmanifold_vertices = marks.len();

    // Orientation: two-colour the triangles by flips over valence-2 edges. Components: those
    // classes, joined further over the edges of valence ≥ 3.
    let mut flips = ParityDsu::new(f);
    let mut contradicted = Vec::new();
    for &(a, b, differ) in parts.iter().flat_map(|p| &p.flips) {
        if !flips.union(a, b, differ) {
            contradicted.push(a);
        }
    }
    let mut joined = Dsu::new(f);
    for &(a, b) in parts.iter().flat_map(|p| &p.links) {
        let (ra, rb) = (flips.find(a).0, flips.find(b).0);
        joined.union(ra, rb);
    }
    let root: Vec<u32> = (0..f as u32)
        .map(|t| {
            let r = flips.find(t).0;
            joined.find(r)
        })
        .collect();
    // Components numbered in the order of their first triangles.
    let mut comp_of_root = vec![u32::MAX; f];
    let mut components = 0usize;
    for &r in &root {
        if comp_of_root[r as usize] == u32::MAX {
            comp_of_root[r as usize] = components as u32;
            components += 1;
        }
    }
    let comp_of = |t: u32| comp_of_root[root[t as usize] as usize] as usize;
    let mut comp_orientable = vec![true; components];
    for &t in &contradicted {
        comp_orientable[comp_of(t)] = false;
    }

    let (boundary_edges, nonmanifold_edges) = (stars.boundary_edges, stars.nonmanifold_edges);
    let is_watertight = f > 0 && boundary_edges == 0 && nonmanifold_edges == 0;
    let is_manifold = is_watertight && nonmanifold_vertices == 0;
    let is_manifold_with_boundary = nonmanifold_edges == 0 && !stars.multi_fan;

    // Boundary loops (in a manifold with boundary every boundary vertex has two boundary
    // edges): the classes of the boundary-edge graph, each in its mesh component. Genus per
    // component from its own V, E, F and loops; a vertex (one fan) and the edges it leads lie
    // in its first triangle's component.
    let (boundary_loops, genus) = if is_manifold_with_boundary {
        let mut d = Dsu::new(nv);
        for &(a, b, _) in parts.iter().flat_map(|p| &p.boundary) {
            d.union(a, b);
        }
        let mut loop_comp = vec![u32::MAX; nv];
        let mut cb = vec![0i64; components];
        let mut loops = 0;
        for &(a, _, t) in parts.iter().flat_map(|p| &p.boundary) {
            let r = d.find(a) as usize;
            if loop_comp[r] == u32::MAX {
                loop_comp[r] = comp_of(t) as u32;
                cb[comp_of(t)] += 1;
                loops += 1;
            }
        }
        let (mut cv, mut ce, mut cf) = (
            vec![0i64; components],
            vec![0i64; components],
            vec![0i64; components],
        );
        for x in 0..nv as u32 {
            if let Some(&t) = incident.of(x).first() {
                cv[comp_of(t)] += 1;
                ce[comp_of(t)] += led[x as usize] as i64;
            }
        }
        for t in 0..f as u32 {
            cf[comp_of(t)] += 1;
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
        duplicate_faces: stars.duplicates,
        components,
        boundary_loops,
        euler_characteristic: v as i64 - e as i64 + f as i64,
        genus,
        is_manifold,
        is_manifold_with_boundary,
        is_consistently_oriented: !stars.inconsistent,
        is_orientable: contradicted.is_empty(),
        is_watertight,
    }
}
