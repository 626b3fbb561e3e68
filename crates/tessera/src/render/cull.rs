//! View-frustum culling (§12.3's bounding volumes used to skip geometry): a two-level
//! hierarchy of boxes, each instance's box and, within a large mesh, the boxes of its
//! clusters — runs of [`CLUSTER`] consecutive triangles of its index buffer. An instance whose
//! box lies outside the frustum skips the vertex stage and setup; within a visible one, so
//! do the clusters outside it, and the vertices only they use.
//!
//! Clusters are runs of the index buffer rather than spatial groups so that the triangles
//! kept are drawn in the file's order (the z-buffer's ties, and so the image, are those of a
//! render without culling); meshes as files store them (scanned, tessellated, generated)
//! have index buffers coherent enough that a run of a few hundred triangles spans a small
//! box. The boxes are made anew each frame, in parallel: one pass over the index buffer,
//! a few milliseconds for a million triangles.

use crate::math::{Aabb, Mat4, Vec3};
use crate::mesh::Mesh;
use rayon::prelude::*;

/// Triangles a cluster holds (the last of a mesh may hold fewer).
pub(crate) const CLUSTER: usize = 256;

/// Meshes of fewer triangles are not split into clusters: their instance's box decides.
const MIN_CLUSTERED: usize = 4 * CLUSTER;

/// Where a box lies with respect to a view frustum.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Side {
    /// Wholly outside: all eight corners beyond one of the six planes.
    Outside,
    /// Wholly inside: every corner within all six planes (so is every point of the box, the
    /// frustum being convex), and no part of it can be culled.
    Inside,
    /// Neither, or not known (a corner that is not finite).
    Straddles,
}

/// Where the box `b` (object space) lies with respect to the view frustum of the object →
/// clip matrix `m` (−w ≤ x, y ≤ w, 0 ≤ z ≤ w). An empty box is outside; a box with a
/// non-finite corner straddles (its triangles are counted and skipped where they are set up).
pub(crate) fn frustum_side(b: &Aabb, m: &Mat4) -> Side {
    if b.is_empty() {
        return Side::Outside;
    }
    let (mut all, mut any) = (0b11_1111u8, 0u8);
    for k in 0..8 {
        let p = Vec3::new(
            if k & 1 == 0 { b.min.x } else { b.max.x },
            if k & 2 == 0 { b.min.y } else { b.max.y },
            if k & 4 == 0 { b.min.z } else { b.max.z },
        );
        let c = *m * p.extend(1.0);
        if !c.is_finite() {
            return Side::Straddles;
        }
        let code = (c.x < -c.w) as u8
            | ((c.x > c.w) as u8) << 1
            | ((c.y < -c.w) as u8) << 2
            | ((c.y > c.w) as u8) << 3
            | ((c.z < 0.0) as u8) << 4
            | ((c.z > c.w) as u8) << 5;
        all &= code;
        any |= code;
    }
    match (all, any) {
        (0, 0) => Side::Inside,
        (0, _) => Side::Straddles,
        _ => Side::Outside,
    }
}

/// Which clusters of one instance's mesh are kept, and the ranges of vertices they use.
pub(crate) struct KeptClusters {
    /// Per cluster, whether any of it may be inside the frustum.
    pub(crate) kept: Vec<bool>,
    /// Sorted, disjoint half-open ranges of vertex indices that cover every vertex a kept
    /// cluster's triangles use.
    pub(crate) vertices: Vec<(u32, u32)>,
}

impl KeptClusters {
    /// Whether triangle `t` (its index in the mesh's index buffer) is in a kept cluster.
    #[inline]
    pub(crate) fn keeps(&self, t: usize) -> bool {
        self.kept[t / CLUSTER]
    }

    /// Clusters culled.
    pub(crate) fn culled(&self) -> usize {
        self.kept.iter().filter(|k| !**k).count()
    }
}

/// Whether the sphere of centre `c` and radius `r` (object space) lies wholly inside the
/// view frustum of `m`: its centre at least `r` inside each of the six planes. A plane of
/// clip space, such as w − x ≥ 0, is the plane (row 3 − row 0 of `m`) · (p, 1) ≥ 0 in object
/// space, whose distance from `c` is that value over the length of the row's xyz.
pub(crate) fn sphere_inside(c: Vec3, r: f32, m: &Mat4) -> bool {
    let (x, y, z, w) = (m.row(0), m.row(1), m.row(2), m.row(3));
    let p = c.extend(1.0);
    [w + x, w - x, w + y, w - y, z, w - z]
        .iter()
        .all(|plane| plane.dot(p) >= r * plane.truncate().length())
}

/// The least radius about the box's centre that holds every position of `mesh`.
fn radius_about(mesh: &Mesh, c: Vec3) -> f32 {
    mesh.positions
        .par_chunks(1 << 16)
        .map(|ps| {
            ps.iter()
                .map(|p| (*p - c).length_squared())
                .fold(0.0, f32::max)
        })
        .reduce(|| 0.0, f32::max)
        .sqrt()
}

/// The clusters of `mesh` (drawn with object → clip matrix `m`; `b` its box) that are kept,
/// or None when the mesh is too small to be split or every cluster is kept.
///
/// A mesh whose box straddles the frustum may still lie wholly inside it (a sphere's box
/// pokes out of a view that holds the sphere): its bounding sphere about the box's centre,
/// one pass over the positions, decides that before the clusters' boxes are made (a pass
/// over the index buffer, gathering three positions a triangle).
pub(crate) fn cull_clusters(mesh: &Mesh, m: &Mat4, b: &Aabb) -> Option<KeptClusters> {
    if mesh.indices.len() < MIN_CLUSTERED {
        return None;
    }
    let centre = (b.min + b.max) * 0.5;
    if sphere_inside(centre, radius_about(mesh, centre), m) {
        return None;
    }
    let n = mesh.positions.len();
    // Per cluster: kept, and the least and greatest vertex index it uses.
    let clusters: Vec<(bool, u32, u32)> = mesh
        .indices
        .par_chunks(CLUSTER)
        .map(|tris| {
            let mut b = Aabb::EMPTY;
            let (mut lo, mut hi) = (u32::MAX, 0u32);
            for &i in tris.iter().flatten() {
                lo = lo.min(i);
                hi = hi.max(i);
                // An index out of range is set up (and reported) as before: keep the cluster.
                match mesh.positions.get(i as usize) {
                    Some(&p) => b.grow(p),
                    None => return (true, 0, n as u32),
                }
            }
            (
                frustum_side(&b, m) != Side::Outside,
                lo,
                hi.saturating_add(1),
            )
        })
        .collect();
    if clusters.iter().all(|c| c.0) {
        return None;
    }
    let mut ranges: Vec<(u32, u32)> = clusters
        .iter()
        .filter(|c| c.0)
        .map(|c| (c.1, c.2))
        .collect();
    ranges.sort_unstable();
    let mut vertices: Vec<(u32, u32)> = Vec::with_capacity(ranges.len());
    for (a, b) in ranges {
        match vertices.last_mut() {
            Some(last) if a <= last.1 => last.1 = last.1.max(b),
            _ => vertices.push((a, b)),
        }
    }
    Some(KeptClusters {
        kept: clusters.iter().map(|c| c.0).collect(),
        vertices,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 90° view down −z from the origin, near 1, far 10 (glam's 0 ≤ z ≤ w convention).
    fn view() -> Mat4 {
        Mat4::perspective_rh(std::f32::consts::FRAC_PI_2, 1.0, 1.0, 10.0)
    }

    fn cube(c: Vec3, half: f32) -> Aabb {
        Aabb {
            min: c - Vec3::splat(half),
            max: c + Vec3::splat(half),
        }
    }

    #[test]
    fn boxes_are_inside_outside_or_straddling() {
        let m = view();
        let at = |x, y, z, h| frustum_side(&cube(Vec3::new(x, y, z), h), &m);
        assert_eq!(at(0.0, 0.0, -5.0, 1.0), Side::Inside);
        // Past the far plane, behind the eye, wholly left of the 45° side plane.
        assert_eq!(at(0.0, 0.0, -12.0, 1.0), Side::Outside);
        assert_eq!(at(0.0, 0.0, 3.0, 1.0), Side::Outside);
        assert_eq!(at(-9.0, 0.0, -5.0, 1.0), Side::Outside);
        // Across the near plane, the far plane, and a side plane (x = −z at z = −5).
        assert_eq!(at(0.0, 0.0, -1.0, 0.5), Side::Straddles);
        assert_eq!(at(0.0, 0.0, -10.0, 0.5), Side::Straddles);
        assert_eq!(at(-5.0, 0.0, -5.0, 0.5), Side::Straddles);
        assert_eq!(frustum_side(&Aabb::EMPTY, &m), Side::Outside);
        let nan = Aabb {
            min: Vec3::splat(f32::NAN),
            max: Vec3::splat(0.0),
        };
        assert_eq!(frustum_side(&nan, &m), Side::Straddles);
    }

    #[test]
    fn spheres_inside_the_frustum_are_told_from_the_rest() {
        let m = view();
        // Centre 5 in front: the side planes x = ±z are 5/√2 ≈ 3.54 away, near 4, far 5.
        let c = Vec3::new(0.0, 0.0, -5.0);
        assert!(sphere_inside(c, 3.5, &m));
        assert!(!sphere_inside(c, 3.6, &m));
        // Its box (half 3.5) has corners outside the side planes: it straddles.
        assert_eq!(frustum_side(&cube(c, 3.5), &m), Side::Straddles);
        // Near the far plane: 1 from it.
        let c = Vec3::new(0.0, 0.0, -9.0);
        assert!(sphere_inside(c, 0.99, &m));
        assert!(!sphere_inside(c, 1.01, &m));
        // Off to one side: x = 2 at z = −5 is (5 − 2)/√2 ≈ 2.12 from the plane x = −z.
        let c = Vec3::new(2.0, 0.0, -5.0);
        assert!(sphere_inside(c, 2.1, &m));
        assert!(!sphere_inside(c, 2.2, &m));
    }
}
