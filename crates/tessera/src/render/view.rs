//! The camera as the shading of a frame sees it: the eye, view rays and depth → distance.

use crate::math::{Color, Mat4, Vec3, Vec4};
use crate::scene::Projection;

/// What the shader needs of the view.
pub(crate) struct View {
    /// Sample space → world at depth ½ (for view rays).
    pub(crate) world_from_sample: Mat4,
    pub(crate) eye: Vec3,
    pub(crate) forward: Vec3,
    pub(crate) orthographic: bool,
    /// The projection (for turning depth back into distance).
    pub(crate) projection: Projection,
}

impl View {
    /// View distance of a point with clip-space depth z/w (inverting the projection's depth
    /// mapping: perspective z/w = r(n/d − 1) with r = f/(n − f), or 1 − n/d for an infinite far
    /// plane; orthographic z/w = (d − n)/(f − n)).
    #[inline]
    pub(crate) fn distance(&self, z: f32) -> f32 {
        match self.projection {
            Projection::Perspective {
                znear,
                zfar: Some(f),
                ..
            } => {
                let r = f / (znear - f);
                znear * r / (z + r)
            }
            Projection::Perspective {
                znear, zfar: None, ..
            } => znear / (1.0 - z).max(1e-12),
            Projection::Orthographic { znear, zfar, .. } => znear + z * (zfar - znear),
        }
    }

    /// The view ray's unit direction through sample-space point (x, y).
    #[inline]
    pub(crate) fn ray(&self, x: f32, y: f32) -> Vec3 {
        if self.orthographic {
            return self.forward;
        }
        let w = self.world_from_sample * Vec4::new(x, y, 0.0, 1.0);
        ((w.truncate() / w.w) - self.eye).normalize_or(self.forward)
    }

    /// The environment seen along the view ray of sample (sx, sy), filtered over the
    /// sample's footprint of directions.
    #[inline]
    pub(crate) fn background(
        &self,
        env: &crate::texture::Environment,
        sx: i32,
        sy: i32,
        texels: &mut u64,
    ) -> Color {
        let (x, y) = (sx as f32 + 0.5, sy as f32 + 0.5);
        let d = self.ray(x, y);
        let dx = self.ray(x + 1.0, y) - d;
        let dy = self.ray(x, y + 1.0) - d;
        env.lookup(d, dx, dy, texels)
    }

    /// Unit vector from p toward the eye (the text's e).
    #[inline]
    pub(crate) fn e(&self, p: Vec3) -> Vec3 {
        if self.orthographic {
            -self.forward
        } else {
            (self.eye - p).normalize_or(-self.forward)
        }
    }
}
