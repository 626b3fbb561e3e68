//! The vertex stage: object-space vertices to clip space, with the attributes ("varyings") that
//! are interpolated across triangles.

use crate::math::{Vec3, Vec4};

/// Number of interpolated attributes per vertex.
pub const NV: usize = 24;

/// Where each attribute sits in [`ClipVertex::var`].
pub mod var {
    /// World-space position (3).
    pub const POS: usize = 0;
    /// World-space normal, not normalised after interpolation (3).
    pub const NORMAL: usize = 3;
    /// TEXCOORD_0 (2).
    pub const UV0: usize = 6;
    /// TEXCOORD_1 (2).
    pub const UV1: usize = 8;
    /// Linear RGBA vertex colour (4).
    pub const COLOR: usize = 10;
    /// Gouraud shading: the diffuse light factor c_a + Σ c_l max(0, n·l) at the vertex (3).
    pub const DIFFUSE: usize = 14;
    /// Gouraud shading: the highlight factor Σ c_l (h·n)^p at the vertex (3).
    pub const SPECULAR: usize = 17;
    /// World-space tangent (3) and handedness (1), for tangent-space normal maps.
    pub const TANGENT: usize = 20;
}

/// A vertex after the vertex stage: homogeneous clip-space position (x, y, z, w) with
/// z/w ∈ [0, 1] inside the view volume, and its attributes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipVertex {
    pub clip: Vec4,
    pub var: [f32; NV],
}

impl ClipVertex {
    /// A placeholder for a vertex no drawn triangle uses (not finite, so a triangle that did
    /// read it would be skipped as non-finite).
    pub const UNUSED: ClipVertex = ClipVertex {
        clip: Vec4::splat(f32::NAN),
        var: [0.0; NV],
    };

    /// Linear interpolation a + t (b − a) of everything: exact for clip-space quantities, which
    /// are all affine in the object's space.
    #[inline]
    pub fn lerp(a: &ClipVertex, b: &ClipVertex, t: f32) -> ClipVertex {
        let mut var = [0.0; NV];
        for (k, v) in var.iter_mut().enumerate() {
            *v = a.var[k] + t * (b.var[k] - a.var[k]);
        }
        ClipVertex {
            clip: a.clip + t * (b.clip - a.clip),
            var,
        }
    }

    #[inline]
    pub fn get3(&self, at: usize) -> Vec3 {
        Vec3::new(self.var[at], self.var[at + 1], self.var[at + 2])
    }

    #[inline]
    pub fn set3(&mut self, at: usize, v: Vec3) {
        self.var[at..at + 3].copy_from_slice(&v.to_array());
    }
}
