//! Camera rays with their differentials (Igehy 1999, as pbrt carries them): for each sample,
//! the ray from the eye through it and the derivatives of its origin and direction per sample
//! step across (x) and down (y) the image.
//!
//! The ray starts on the near plane and ends on the far one, so the ray tracer sees exactly
//! the depth range the rasterizer clips to: a perspective ray is eye + t·d with d reaching
//! the near plane at t = 1; an orthographic one runs from the near plane (t = 0) to the far
//! plane (t = 1).

use crate::accel::Ray;
use crate::math::Vec3;
use crate::render::view::View;
use crate::scene::Projection;

/// A ray and its differentials: ∂o/∂x, ∂o/∂y, ∂d/∂x, ∂d/∂y.
#[derive(Clone, Copy, Debug)]
pub struct RayDiff {
    pub ray: Ray,
    pub dodx: Vec3,
    pub dody: Vec3,
    pub dddx: Vec3,
    pub dddy: Vec3,
}

impl RayDiff {
    /// The unit direction and its derivatives (of d/|d|: (∂d − d̂(d̂·∂d))/|d|).
    #[inline]
    pub fn unit_direction(&self) -> (Vec3, Vec3, Vec3) {
        let len = self.ray.dir.length().max(1e-30);
        let d = self.ray.dir / len;
        let du = |dd: Vec3| (dd - d * d.dot(dd)) / len;
        (d, du(self.dddx), du(self.dddy))
    }
}

impl View {
    /// The camera ray through sample-space point (x, y) (pixel centres at half-integers of
    /// the sample grid), with its differentials.
    #[inline]
    pub(crate) fn camera_ray(&self, x: f32, y: f32) -> RayDiff {
        // Made in camera space (the eye at the origin) and turned into the world.
        let m = &self.world_from_camera;
        let near = self.unproject(x, y, 0.0);
        let step_x = m.transform_vector3(self.unproject(x + 1.0, y, 0.0) - near);
        let step_y = m.transform_vector3(self.unproject(x, y + 1.0, 0.0) - near);
        if self.orthographic {
            let far = self.unproject(x, y, 1.0);
            return RayDiff {
                ray: Ray {
                    origin: m.transform_point3(near),
                    dir: m.transform_vector3(far - near),
                    tmin: 0.0,
                    tmax: 1.0,
                },
                dodx: step_x,
                dody: step_y,
                dddx: Vec3::ZERO,
                dddy: Vec3::ZERO,
            };
        }
        let dir = m.transform_vector3(near);
        let tmax = match self.projection {
            Projection::Perspective {
                znear,
                zfar: Some(f),
                ..
            } => f / znear,
            _ => f32::INFINITY,
        };
        RayDiff {
            ray: Ray {
                origin: self.eye,
                dir,
                tmin: 1.0,
                tmax,
            },
            dodx: Vec3::ZERO,
            dody: Vec3::ZERO,
            dddx: step_x,
            dddy: step_y,
        }
    }
}
