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
    /// A pinhole camera given by its intrinsics in OpenCV's pixel convention, for an image of
    /// `width` × `height` pixels: a point at camera-space (x, y, z), in front of the camera
    /// (z < 0, looking down −Z with +Y up), lands on the pixel (u, v) = (fx·x/(−z) + cx,
    /// fy·(−y)/(−z) + cy), with pixel centres at integers, u to the right and v down. The
    /// principal point need not be the centre and fx need not be fy.
    Intrinsics {
        fx: f32,
        fy: f32,
        cx: f32,
        cy: f32,
        width: f32,
        height: f32,
        znear: f32,
        zfar: Option<f32>,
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
            Projection::Intrinsics { width, height, .. } => Some(width / height),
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
            Projection::Intrinsics {
                fx,
                fy,
                cx,
                cy,
                width,
                height,
                znear,
                zfar,
            } => intrinsics_matrix([fx, fy, cx, cy], width, height, znear, zfar),
        }
    }

    pub fn is_orthographic(&self) -> bool {
        matches!(self.projection, Projection::Orthographic { .. })
    }
}

/// The projection of [`Projection::Intrinsics`]: the pixel (u, v) with centres at integers is
/// the continuous image point (u + ½, v + ½), so x_ndc = 2(u + ½)/W − 1 and y_ndc = 1 −
/// 2(v + ½)/H (NDC y up, image rows down); with w = −z the rows for x and y follow by
/// multiplying through, and z maps [znear, zfar] to [0, 1] as `Mat4::perspective_rh` does
/// (its infinite-far limit without a far plane).
fn intrinsics_matrix(k: [f32; 4], w: f32, h: f32, n: f32, far: Option<f32>) -> Mat4 {
    let [fx, fy, cx, cy] = k;
    let (a, b) = match far {
        Some(f) => (f / (n - f), n * f / (n - f)),
        None => (-1.0, -n),
    };
    Mat4::from_cols_array_2d(&[
        [2.0 * fx / w, 0.0, 0.0, 0.0],
        [0.0, 2.0 * fy / h, 0.0, 0.0],
        [
            1.0 - 2.0 * (cx + 0.5) / w,
            2.0 * (cy + 0.5) / h - 1.0,
            a,
            -1.0,
        ],
        [0.0, 0.0, b, 0.0],
    ])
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
    fn intrinsics_put_a_point_on_its_pixel() {
        // fx ≠ fy and an off-centre principal point: a point 4 in front, 1 right and 0.5 up
        // lands on u = 400·1/4 + 310 = 410, v = 300·(−0.5)/4 + 250 = 212.5.
        let c = Camera {
            name: String::new(),
            projection: Projection::Intrinsics {
                fx: 400.0,
                fy: 300.0,
                cx: 310.0,
                cy: 250.0,
                width: 640.0,
                height: 480.0,
                znear: 0.1,
                zfar: Some(100.0),
            },
        };
        let q = c.projection_matrix(640.0 / 480.0) * Vec4::new(1.0, 0.5, -4.0, 1.0);
        let (x, y) = (q.x / q.w, q.y / q.w);
        let u = (x + 1.0) / 2.0 * 640.0 - 0.5;
        let v = (1.0 - y) / 2.0 * 480.0 - 0.5;
        assert!(
            (u - 410.0).abs() < 1e-3 && (v - 212.5).abs() < 1e-3,
            "({u}, {v})"
        );
        let near = c.projection_matrix(1.0) * Vec4::new(0.0, 0.0, -0.1, 1.0);
        let far = c.projection_matrix(1.0) * Vec4::new(0.0, 0.0, -100.0, 1.0);
        assert!((near.z / near.w).abs() < 1e-5 && (far.z / far.w - 1.0).abs() < 1e-5);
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
