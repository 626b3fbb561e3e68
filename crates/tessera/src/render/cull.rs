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

/// Whether the box `b` (object space) lies wholly outside the view frustum of the object →
/// clip matrix `m`: all eight corners beyond one of its six planes (−w ≤ x, y ≤ w, 0 ≤ z ≤ w).
/// An empty box is outside; a box with a non-finite corner is not (its triangles are
/// counted and skipped where they are set up).
pub(crate) fn outside_frustum(b: &Aabb, m: &Mat4) -> bool {
    if b.is_empty() {
        return true;
    }
    let mut all = 0b11_1111u8;
    for k in 0..8 {
        let p = Vec3::new(
            if k & 1 == 0 { b.min.x } else { b.max.x },
            if k & 2 == 0 { b.min.y } else { b.max.y },
            if k & 4 == 0 { b.min.z } else { b.max.z },
        );
        let c = *m * p.extend(1.0);
        if !c.is_finite() {
            return false;
        }
        let code = (c.x < -c.w) as u8
            | ((c.x > c.w) as u8) << 1
            | ((c.y < -c.w) as u8) << 2
            | ((c.y > c.w) as u8) << 3
            | ((c.z < 0.0) as u8) << 4
            | ((c.z > c.w) as u8) << 5;
        all &= code;
        if all == 0 {
            return false;
        }
    }
    true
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

/// The clusters of `mesh` (drawn with object → clip matrix `m`) that are kept, or None when
/// the mesh is too small to be split or every cluster is kept.
pub(crate) fn cull_clusters(mesh: &Mesh, m: &Mat4) -> Option<KeptClusters> {
    if mesh.indices.len() < MIN_CLUSTERED {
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
            (!outside_frustum(&b, m), lo, hi.saturating_add(1))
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
