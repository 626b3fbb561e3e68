//! The camera as the shading of a frame sees it: the eye, view rays and depth → distance.

use crate::math::{Color, Mat4, Vec3, Vec4};
use crate::scene::Projection;

/// What the shader needs of the view.
pub(crate) struct View {
    /// Sample space → world at depth ½ (for view rays).
    pub(crate) world_from_sample: Mat4,
    /// Sample space → camera space (the eye at the origin), and camera → world: camera rays
    /// are made in camera space, where a ray's direction is not the small difference of two
    /// large world positions.
    pub(crate) camera_from_sample: Mat4,
    pub(crate) world_from_camera: Mat4,
    pub(crate) eye: Vec3,
    pub(crate) forward: Vec3,
    pub(crate) orthographic: bool,
    /// The projection (for turning depth back into distance).
    pub(crate) projection: Projection,
}

impl View {
    /// The view of `camera` for a frame of `s`'s size with an n×n sample grid per pixel, and
    /// the camera's view-projection matrix (world → clip).
    pub(crate) fn of_frame(
        camera: &crate::scene::PlacedCamera,
        s: &super::RenderSettings,
        n: u32,
    ) -> (View, Mat4) {
        let (sw, sh) = (s.width * n, s.height * n);
        let aspect = s.width as f32 / s.height as f32;
        let proj = camera.camera.projection_matrix(aspect);
        let view_proj = proj * camera.world_from_camera.inverse();
        let sample_to_ndc = Mat4::from_translation(Vec3::new(-1.0, 1.0, 0.5))
            * Mat4::from_scale(Vec3::new(2.0 / sw as f32, -2.0 / sh as f32, 1.0));
        let view = View {
            world_from_sample: view_proj.inverse() * sample_to_ndc,
            camera_from_sample: proj.inverse() * sample_to_ndc,
            world_from_camera: camera.world_from_camera,
            eye: camera.world_from_camera.transform_point3(Vec3::ZERO),
            forward: camera
                .world_from_camera
                .transform_vector3(-Vec3::Z)
                .normalize_or(-Vec3::Z),
            orthographic: camera.camera.is_orthographic(),
            projection: camera.camera.projection.clone(),
        };
        (view, view_proj)
    }

    /// The camera-space point at sample-space (x, y) and clip depth z/w (0 the near plane,
    /// 1 the far one).
    #[inline]
    pub(crate) fn unproject(&self, x: f32, y: f32, depth: f32) -> Vec3 {
        let w = self.camera_from_sample * Vec4::new(x, y, depth - 0.5, 1.0);
        w.truncate() / w.w
    }

    /// View distance of a point from its depth key ([`crate::raster::setup::DepthKey`]):
    /// perspective −1/w with w = d; orthographic z/w = (d − n)/(f − n).
    #[inline]
    pub(crate) fn distance(&self, z: f32) -> f32 {
        match self.projection {
            // The key is −1/w, and w the distance along the view axis.
            Projection::Perspective { .. } | Projection::Intrinsics { .. } => -1.0 / z,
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
