//! Spatial data structures for ray queries over triangles (chapter 12's bounding volume
//! hierarchies and space subdivision), behind one interface, [`RayQuery`]: the closest hit
//! along a ray, and whether anything at all lies on a segment (shadow rays).
//!
//! The ray tracer ([`crate::raytrace`]) renders with them.

pub mod bvh;
pub mod triangle;

pub use bvh::Bvh;

use crate::math::Vec3;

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
pub trait RayQuery: Sync {
    /// The nearest hit along the ray in (tmin, tmax).
    fn closest(&self, ray: &Ray) -> Option<Hit>;
    /// Whether any triangle lies on the ray in (tmin, tmax) (stops at the first found).
    fn occluded(&self, ray: &Ray) -> bool;
    /// Bytes the structure holds (nodes and its copy of the triangles).
    fn memory_bytes(&self) -> usize;
}
