//! Texture coordinate functions φ: S → T (§11.2), evaluated per sample from the interpolated
//! surface point, together with the footprint: the derivatives of (u, v) with respect to screen
//! x and y, by the chain rule through φ's Jacobian (exact, no finite differences).
//!
//! Every geometric function first maps the point by a 4×4 matrix M (the "texturing matrix"
//! M_t of §11.2.1, or for the spherical and cylindrical maps the frame they are taken in), then
//! applies the text's formula to p' = M p.

use super::Footprint;
use crate::math::{Mat4, Vec2, Vec3, Vec4};
use crate::mode::modes;
use std::f32::consts::{PI, TAU};

modes! {
    /// Where the point comes from.
    #[derive(Default)]
    pub enum Space ("space") {
        /// The object's own coordinates (the texture moves with the object).
        #[default]
        Object = "object",
        /// World coordinates.
        World = "world",
    }
}

/// # Example
///
/// Coordinate functions of §11.2.1: a planar map that reads (x, z) of a floor, and spherical
/// coordinates (u from the longitude, v from the latitude).
///
/// ```
/// use tessera::math::{Mat4, Vec2, Vec3};
/// use tessera::texture::TexCoordFn;
///
/// // u = x/4, v = z/4, as the floor of Figure 11.2.
/// let floor = TexCoordFn::Planar(Mat4::from_cols_array_2d(&[
///     [0.25, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.25, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0],
/// ]));
/// let (uv, _) = floor.eval(Vec3::new(2.0, 0.0, -1.0), Vec3::ZERO, Vec3::ZERO);
/// assert_eq!(uv, Vec2::new(0.5, -0.25));
/// // On the sphere's equator (z = 0 in the map's frame) v is one half.
/// let (uv, _) = TexCoordFn::Spherical(Mat4::IDENTITY).eval(Vec3::new(0.0, 1.0, 0.0), Vec3::ZERO, Vec3::ZERO);
/// assert!((uv.y - 0.5).abs() < 1e-6);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TexCoordFn {
    /// Per-vertex texture coordinates, interpolated (§11.2.2): set 0 or 1 (TEXCOORD_n).
    Uv(usize),
    /// Planar projection: (u, v) = (p'_x, p'_y) with p' = M_t p, M_t affine (§11.2.1).
    Planar(Mat4),
    /// Projective: (u, v) = (p'_x / p'_w, p'_y / p'_w) with p' = P_t p (§11.2.1).
    Projective(Mat4),
    /// Spherical: u = (π + atan2(y, x)) / 2π, v = (π − acos(z / ‖p'‖)) / π (§11.2.1).
    Spherical(Mat4),
    /// Cylindrical: u = (π + atan2(y, x)) / 2π, v = (1 + z) / 2. (The text prints an extra
    /// factor 1/2π in the v component; the intended map, which sends z ∈ [−1, 1] to [0, 1], is
    /// implemented.)
    Cylindrical(Mat4),
    /// Cubemap (§11.2.1): the direction d = M p (linear part of M on offsets), for a cubemap
    /// texture; [`TexCoordFn::eval`] gives its (s, t) on the chosen face.
    Cube(Mat4),
}

impl Default for TexCoordFn {
    fn default() -> Self {
        TexCoordFn::Uv(0)
    }
}

/// The change of the azimuth u = (π + atan2(y, x))/2π (the spherical and cylindrical maps'
/// u) for a change (dx, dy) at (x, y); 0 on the axis, where u is undefined.
#[inline]
fn azimuth_derivative(x: f32, y: f32, dx: f32, dy: f32) -> f32 {
    let rho2 = x * x + y * y;
    if rho2 > 0.0 {
        (x * dy - y * dx) / (TAU * rho2)
    } else {
        0.0
    }
}

impl TexCoordFn {
    /// (u, v) and the footprint at point p with screen derivatives dp/dx, dp/dy (all in the
    /// space the function is defined in). Not for [`TexCoordFn::Uv`] (returns zeros).
    pub fn eval(&self, p: Vec3, dpdx: Vec3, dpdy: Vec3) -> (Vec2, Footprint) {
        let apply = |m: &Mat4| {
            (
                *m * p.extend(1.0),
                *m * dpdx.extend(0.0),
                *m * dpdy.extend(0.0),
            )
        };
        match self {
            TexCoordFn::Uv(_) => (Vec2::ZERO, Footprint::default()),
            TexCoordFn::Cube(m) => {
                let (q, _, _) = apply(m);
                (
                    super::cubemap::face_coords(q.truncate()).1,
                    Footprint::default(),
                )
            }
            TexCoordFn::Planar(m) => {
                let (q, qx, qy) = apply(m);
                (
                    Vec2::new(q.x, q.y),
                    Footprint {
                        dx: Vec2::new(qx.x, qx.y),
                        dy: Vec2::new(qy.x, qy.y),
                    },
                )
            }
            TexCoordFn::Projective(m) => {
                let (q, qx, qy) = apply(m);
                let inv = if q.w != 0.0 { 1.0 / q.w } else { 0.0 };
                let uv = Vec2::new(q.x, q.y) * inv;
                let d = |dq: Vec4| (Vec2::new(dq.x, dq.y) - uv * dq.w) * inv;
                (
                    uv,
                    Footprint {
                        dx: d(qx),
                        dy: d(qy),
                    },
                )
            }
            TexCoordFn::Spherical(m) => {
                let (q, qx, qy) = apply(m);
                let (q, qx, qy) = (q.truncate(), qx.truncate(), qy.truncate());
                let u = (PI + q.y.atan2(q.x)) / TAU;
                let r = q.length();
                let c = if r > 0.0 {
                    (q.z / r).clamp(-1.0, 1.0)
                } else {
                    0.0
                };
                let v = (PI - c.acos()) / PI;
                let du = |d: Vec3| azimuth_derivative(q.x, q.y, d.x, d.y);
                let s = (1.0 - c * c).sqrt();
                let dv = |d: Vec3| {
                    if r > 0.0 && s > 1e-7 {
                        let dc = d.z / r - q.z * q.dot(d) / (r * r * r);
                        dc / (PI * s)
                    } else {
                        0.0
                    }
                };
                (
                    Vec2::new(u, v),
                    Footprint {
                        dx: Vec2::new(du(qx), dv(qx)),
                        dy: Vec2::new(du(qy), dv(qy)),
                    },
                )
            }
            TexCoordFn::Cylindrical(m) => {
                let (q, qx, qy) = apply(m);
                let u = (PI + q.y.atan2(q.x)) / TAU;
                let v = (1.0 + q.z) / 2.0;
                let du = |d: Vec4| azimuth_derivative(q.x, q.y, d.x, d.y);
                (
                    Vec2::new(u, v),
                    Footprint {
                        dx: Vec2::new(du(qx), qx.z / 2.0),
                        dy: Vec2::new(du(qy), qy.z / 2.0),
                    },
                )
            }
        }
    }

    /// The matrix M of a geometric function.
    pub fn matrix(&self) -> Option<&Mat4> {
        match self {
            TexCoordFn::Uv(_) => None,
            TexCoordFn::Planar(m)
            | TexCoordFn::Projective(m)
            | TexCoordFn::Spherical(m)
            | TexCoordFn::Cylindrical(m)
            | TexCoordFn::Cube(m) => Some(m),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Derivatives against central differences of the function itself.
    fn check_derivatives(f: &TexCoordFn, p: Vec3, dp: Vec3) {
        let (uv, fp) = f.eval(p, dp, Vec3::ZERO);
        let h = 1e-3;
        let (a, _) = f.eval(p + dp * h, Vec3::ZERO, Vec3::ZERO);
        let (b, _) = f.eval(p - dp * h, Vec3::ZERO, Vec3::ZERO);
        let fd = (a - b) / (2.0 * h);
        assert!(
            (fp.dx - fd).length() < 1e-3 * (1.0 + fd.length()),
            "{f:?} at {p}: {} vs {fd} (uv {uv})",
            fp.dx
        );
    }

    #[test]
    fn spherical_matches_the_text_on_known_points() {
        let f = TexCoordFn::Spherical(Mat4::IDENTITY);
        // Poles: v = 0 at −z, 1 at +z; the −x direction is u = 1/2 + 1/2 = 1 (atan2 = π) → seam.
        assert!(
            (f.eval(Vec3::new(0.0, 0.0, -2.0), Vec3::ZERO, Vec3::ZERO)
                .0
                .y
                - 0.0)
                .abs()
                < 1e-6
        );
        assert!((f.eval(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, Vec3::ZERO).0.y - 1.0).abs() < 1e-6);
        let (uv, _) = f.eval(Vec3::new(1.0, 0.0, 0.0), Vec3::ZERO, Vec3::ZERO);
        assert!((uv - Vec2::new(0.5, 0.5)).length() < 1e-6);
        let (uv, _) = f.eval(Vec3::new(0.0, 1.0, 0.0), Vec3::ZERO, Vec3::ZERO);
        assert!((uv.x - 0.75).abs() < 1e-6);
    }

    #[test]
    fn cylindrical_maps_z_from_minus_one_to_one_onto_zero_to_one() {
        let f = TexCoordFn::Cylindrical(Mat4::IDENTITY);
        assert!(
            (f.eval(Vec3::new(1.0, 0.0, -1.0), Vec3::ZERO, Vec3::ZERO)
                .0
                .y)
                .abs()
                < 1e-6
        );
        assert!((f.eval(Vec3::new(1.0, 0.0, 1.0), Vec3::ZERO, Vec3::ZERO).0.y - 1.0).abs() < 1e-6);
    }

    #[test]
    fn projective_divides_by_w() {
        let m = Mat4::from_cols(
            Vec4::new(1.0, 0.0, 0.0, 0.0),
            Vec4::new(0.0, 1.0, 0.0, 0.0),
            Vec4::new(0.0, 0.0, 0.0, 1.0),
            Vec4::new(0.0, 0.0, 0.0, 0.0),
        );
        let (uv, _) =
            TexCoordFn::Projective(m).eval(Vec3::new(2.0, 4.0, 2.0), Vec3::ZERO, Vec3::ZERO);
        assert_eq!(uv, Vec2::new(1.0, 2.0));
    }

    #[test]
    fn derivatives_follow_the_chain_rule() {
        let frame = Mat4::from_rotation_x(0.3) * Mat4::from_translation(Vec3::new(0.1, -0.2, 0.3));
        let proj = Mat4::from_cols(
            Vec4::new(0.5, 0.1, 0.0, 0.2),
            Vec4::new(0.0, 0.5, 0.0, 0.1),
            Vec4::new(0.2, 0.0, 1.0, 0.3),
            Vec4::new(0.0, 0.0, 0.0, 1.0),
        );
        for f in [
            TexCoordFn::Planar(frame),
            TexCoordFn::Projective(proj),
            TexCoordFn::Spherical(frame),
            TexCoordFn::Cylindrical(frame),
        ] {
            for p in [Vec3::new(0.3, 0.7, -0.2), Vec3::new(-0.5, 0.2, 0.6)] {
                for dp in [Vec3::X * 0.1, Vec3::new(0.02, -0.05, 0.07)] {
                    check_derivatives(&f, p, dp);
                }
            }
        }
    }
}
