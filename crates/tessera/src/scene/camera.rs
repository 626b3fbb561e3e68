//! Cameras with glTF 2.0 conventions: the camera looks down its −Z axis with +Y up; the
//! projection maps view-space depth [znear, zfar] to [0, 1].

use crate::math::{Mat4, Vec3};

#[derive(Clone, Debug, PartialEq)]
pub enum Projection {
    /// glTF `perspective`: vertical field of view in radians, optional aspect ratio (width /
    /// height; when absent the image's), near plane, optional far plane (absent: infinite).
    Perspective {
        yfov: f32,
        aspect: Option<f32>,
        znear: f32,
        zfar: Option<f32>,
    },
    /// glTF `orthographic`: half-width `xmag` and half-height `ymag` of the view volume.
    Orthographic {
        xmag: f32,
        ymag: f32,
        znear: f32,
        zfar: f32,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    pub name: String,
    pub projection: Projection,
}

impl Camera {
    pub fn perspective(yfov: f32, znear: f32, zfar: Option<f32>) -> Self {
        Camera {
            name: String::new(),
            projection: Projection::Perspective {
                yfov,
                aspect: None,
                znear,
                zfar,
            },
        }
    }

    /// The aspect ratio the camera asks for, if any.
    pub fn aspect(&self) -> Option<f32> {
        match self.projection {
            Projection::Perspective { aspect, .. } => aspect,
            Projection::Orthographic { xmag, ymag, .. } => Some(xmag / ymag),
        }
    }

    /// The projection matrix (view → clip) for an image of aspect `image_aspect`, with
    /// clip-space depth z/w ∈ [0, 1] from znear to zfar. An infinite far plane uses the limit of
    /// the finite matrix as zfar → ∞ (glTF Appendix on projection).
    ///
    /// The vertical extent (yfov, ymag) is kept and the horizontal one follows the image, so an
    /// image whose shape differs from the camera's `aspect` is wider or narrower, never
    /// stretched. (Callers choose the image size from [`Camera::aspect`] when the user gives
    /// none, and then the two agree.)
    pub fn projection_matrix(&self, image_aspect: f32) -> Mat4 {
        match self.projection {
            Projection::Perspective {
                yfov, znear, zfar, ..
            } => {
                let a = image_aspect;
                match zfar {
                    Some(f) => Mat4::perspective_rh(yfov, a, znear, f),
                    None => Mat4::perspective_infinite_rh(yfov, a, znear),
                }
            }
            Projection::Orthographic {
                ymag, znear, zfar, ..
            } => {
                let xmag = ymag * image_aspect;
                Mat4::orthographic_rh(-xmag, xmag, -ymag, ymag, znear, zfar)
            }
        }
    }

    pub fn is_orthographic(&self) -> bool {
        matches!(self.projection, Projection::Orthographic { .. })
    }
}

/// The camera → world transform of a camera at `eye` looking at `target` with `up` roughly up
/// (the inverse of a look-at view matrix).
pub fn look_at(eye: Vec3, target: Vec3, up: Vec3) -> Mat4 {
    Mat4::look_at_rh(eye, target, up).inverse()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec4;

    #[test]
    fn perspective_maps_near_and_far_to_0_and_1() {
        let c = Camera::perspective(1.0, 0.5, Some(20.0));
        let p = c.projection_matrix(1.5);
        let near = p * Vec4::new(0.0, 0.0, -0.5, 1.0);
        let far = p * Vec4::new(0.0, 0.0, -20.0, 1.0);
        assert!((near.z / near.w).abs() < 1e-6);
        assert!((far.z / far.w - 1.0).abs() < 1e-6);
        // Top of the frustum at distance d is at y = d·tan(yfov/2).
        let top = p * Vec4::new(0.0, 3.0 * (0.5f32).tan(), -3.0, 1.0);
        assert!((top.y / top.w - 1.0).abs() < 1e-5);
        // Aspect: x = aspect · tan(yfov/2) · d is the right edge.
        let right = p * Vec4::new(1.5 * 3.0 * (0.5f32).tan(), 0.0, -3.0, 1.0);
        assert!((right.x / right.w - 1.0).abs() < 1e-5);
    }

    #[test]
    fn infinite_far_keeps_depth_below_one() {
        let c = Camera::perspective(1.0, 0.1, None);
        let p = c.projection_matrix(1.0);
        let v = p * Vec4::new(0.0, 0.0, -1e6, 1.0);
        assert!(v.z / v.w < 1.0 && v.z / v.w > 0.99);
    }

    #[test]
    fn look_at_looks_down_minus_z() {
        let m = look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y);
        let forward = m.transform_vector3(-Vec3::Z);
        assert!((forward - -Vec3::Z).length() < 1e-6);
        assert!((m.transform_point3(Vec3::ZERO) - Vec3::new(0.0, 0.0, 5.0)).length() < 1e-6);
    }
}
