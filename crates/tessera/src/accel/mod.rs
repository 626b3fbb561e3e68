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
