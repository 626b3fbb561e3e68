//! Spatial data structures for ray queries over triangles (chapter 12's bounding volume
//! hierarchies and space subdivision), behind one interface, [`RayQuery`]: the closest hit
//! along a ray, and whether anything at all lies on a segment (shadow rays).
//!
//! The ray tracer ([`crate::raytrace`]) renders with them.

pub mod bsp;
pub mod bvh;
pub mod grid;
pub mod kdtree;
pub mod triangle;

pub use bvh::Bvh;
pub use grid::Grid;
pub use kdtree::KdTree;

#[cfg(test)]
mod tests;

use crate::math::{Aabb, Vec3};
use crate::mode::modes;

modes! {
    /// Which spatial structure answers the ray tracer's queries.
    #[derive(Default)]
    pub enum AccelKind ("acceleration structure") {
        /// A four-wide bounding volume hierarchy by the surface-area heuristic.
        #[default]
        Bvh = "bvh",
        /// A uniform grid of about two cells per triangle.
        Grid = "grid" | "uniform-grid",
        /// A k-d tree by the surface-area heuristic.
        Kdtree = "kdtree" | "kd-tree",
    }
}

/// Builds the structure `kind` over `triangles` (their corners).
pub fn build(kind: AccelKind, triangles: &[[Vec3; 3]]) -> crate::Result<Box<dyn RayQuery>> {
    Ok(match kind {
        AccelKind::Bvh => Box::new(Bvh::build(triangles)?),
        AccelKind::Grid => Box::new(Grid::build(triangles)?),
        AccelKind::Kdtree => Box::new(KdTree::build(triangles)?),
    })
}

/// A ray p(t) = origin + t·dir, for t in (tmin, tmax). `dir` need not be unit length: t is
/// measured in units of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub origin: Vec3,
    pub dir: Vec3,
    pub tmin: f32,
    pub tmax: f32,
}

impl Ray {
    pub fn new(origin: Vec3, dir: Vec3) -> Ray {
        Ray {
            origin,
            dir,
            tmin: 0.0,
            tmax: f32::INFINITY,
        }
    }

    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.dir * t
    }
}

/// Where a ray meets a triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// The ray parameter of the hit.
    pub t: f32,
    /// The triangle's index in the list the structure was built from.
    pub triangle: u32,
    /// Barycentric weights of the triangle's three corners at the hit (summing to 1).
    pub weights: [f32; 3],
}

/// What every spatial structure answers.
pub trait RayQuery: Send + Sync {
    /// The nearest hit along the ray in (tmin, tmax).
    fn closest(&self, ray: &Ray) -> Option<Hit>;
    /// Whether any triangle lies on the ray in (tmin, tmax) (stops at the first found).
    fn occluded(&self, ray: &Ray) -> bool;
    /// Bytes the structure holds (nodes and its copy of the triangles).
    fn memory_bytes(&self) -> usize;
    /// The box around every triangle it holds (empty if none).
    fn bounds(&self) -> Aabb;
}

/// The stretch (t0, t1) of `ray` inside `bounds`, within its own (tmin, tmax), with the far
/// end scaled by `far_scale`; None if the ray misses the box. An axis on whose face plane the
/// ray lies (0·∞) leaves the span to the other axes.
pub(crate) fn span_in(ray: &Ray, bounds: &Aabb, far_scale: f32) -> Option<(f32, f32)> {
    let (mut t0, mut t1) = (ray.tmin, ray.tmax);
    for a in 0..3 {
        let inv = 1.0 / ray.dir[a];
        let mut tn = (bounds.min[a] - ray.origin[a]) * inv;
        let mut tf = (bounds.max[a] - ray.origin[a]) * inv;
        if tn > tf {
            std::mem::swap(&mut tn, &mut tf);
        }
        if tn.is_nan() || tf.is_nan() {
            continue;
        }
        t0 = t0.max(tn);
        t1 = t1.min(tf * far_scale);
    }
    (t0 <= t1).then_some((t0, t1))
}

/// Tests the triangles `items` of `tris` for a hit nearer than `best` (or than the ray's
/// tmax), keeping the nearest in `best`.
#[inline]
pub(crate) fn closest_among(
    s: &triangle::ShearedRay,
    tris: &[[Vec3; 3]],
    items: &[u32],
    ray: &Ray,
    best: &mut Option<Hit>,
) {
    let mut t_best = best.map_or(ray.tmax, |h| h.t);
    for &i in items {
        let t = &tris[i as usize];
        if let Some((th, w)) = s.intersect(t[0], t[1], t[2], ray.tmin, t_best) {
            t_best = th;
            *best = Some(Hit {
                t: th,
                triangle: i,
                weights: w,
            });
        }
    }
}

/// Whether any of the triangles `items` of `tris` lies on the ray.
#[inline]
pub(crate) fn any_among(
    s: &triangle::ShearedRay,
    tris: &[[Vec3; 3]],
    items: &[u32],
    ray: &Ray,
) -> bool {
    items.iter().any(|&i| {
        let t = &tris[i as usize];
        s.intersect(t[0], t[1], t[2], ray.tmin, ray.tmax).is_some()
    })
}
