//! Environment maps (§11.4.5): light arriving from far away, as a function of direction only,
//! stored as a latitude–longitude image or a cubemap and read with the same filtered lookups as
//! any texture.
//!
//! - Latitude–longitude: the spherical coordinate function of §11.2.1 applied to the direction,
//!   with its pole on world +Y (up) and the image centre (u = ½) looking down −Z, u growing
//!   toward +X: the usual layout of equirectangular panoramas.
//! - Cubemaps: OpenGL's face table (§11.2.1), the direction used as it is.
//! - Diffuse light from the environment: irradiance E(n) = ∫ L(ω) max(0, n·ω) dω from the
//!   nine-coefficient spherical-harmonic expansion of L (Ramamoorthi and Hanrahan 2001):
//!   E(n) = Σ Â_l L_lm Y_lm(n), Â₀ = π, Â₁ = 2π/3, Â₂ = π/4.
//! - Glossy reflection: the lookup widened to the angular width of a Phong lobe of exponent p
//!   (cos^p θ ≈ exp(−pθ²/2): a standard deviation of 1/√p radians), so the mipmap level that
//!   lookup selects is the map prefiltered to the lobe (anisotropic, so that the stretch of a
//!   latitude–longitude map near its poles does not blur the lobe further).

use super::prefilter::{GlossyLadder, SHARPEST};
use super::{CubeMap, Filter, Footprint, MipMap, Sampler, TexCoordFn, TexelCounter};
use crate::math::{Color, Mat3, Mat4, Vec2, Vec3, Vec4};
use std::f32::consts::PI;
use std::sync::{Arc, OnceLock};

/// The image an environment is read from.
#[derive(Clone, Debug)]
pub enum EnvImage {
    LatLong(Arc<MipMap>),
    Cube(Arc<CubeMap>),
}

#[derive(Clone, Debug)]
pub struct Environment {
    pub image: EnvImage,
    pub sampler: Sampler,
    /// World → map directions (a rotation, or a rotation and a mirror).
    pub rotation: Mat3,
    /// Scales the map's values (radiance).
    pub intensity: f32,
    /// Shown where the view ray meets no surface.
    pub background: bool,
    /// Adds the environment's diffuse irradiance E(n)/π to every surface's diffuse term.
    pub diffuse: bool,
    /// The SH9 coefficients L_lm of the radiance (×intensity), order (0,0), (1,−1), (1,0),
    /// (1,1), (2,−2), (2,−1), (2,0), (2,1), (2,2).
    pub sh: [Color; 9],
    /// The radiance prefiltered to glossy lobes, made on first use ([`Self::prepare_glossy`]).
    glossy: OnceLock<Arc<GlossyLadder>>,
}

/// Latitude–longitude frame: the map direction q = (−d_z, d_x, d_y) feeds the spherical
/// function, so its pole is +Y and u = ½ looks down −Z.
const LATLONG: Mat4 = Mat4::from_cols(
    Vec4::new(0.0, 1.0, 0.0, 0.0),
    Vec4::new(0.0, 0.0, 1.0, 0.0),
    Vec4::new(-1.0, 0.0, 0.0, 0.0),
    Vec4::new(0.0, 0.0, 0.0, 1.0),
);

/// The real SH basis up to l = 2 at unit direction d.
#[inline]
pub fn sh9(d: Vec3) -> [f32; 9] {
    let (x, y, z) = (d.x, d.y, d.z);
    [
        0.282_095,
        0.488_603 * y,
        0.488_603 * z,
        0.488_603 * x,
        1.092_548 * x * y,
        1.092_548 * y * z,
        0.315_392 * (3.0 * z * z - 1.0),
        1.092_548 * x * z,
        0.546_274 * (x * x - y * y),
    ]
}

impl Environment {
    /// An environment over `image`, rotated by `rotation` (world → map), with its SH
    /// expansion computed (by quadrature over a latitude–longitude grid as fine as the map,
    /// of the bilinearly reconstructed map).
    pub fn new(image: EnvImage, sampler: Sampler, rotation: Mat3, intensity: f32) -> Self {
        let mut env = Environment {
            image,
            sampler,
            rotation,
            intensity,
            background: true,
            diffuse: true,
            sh: [Color::ZERO; 9],
            glossy: OnceLock::new(),
        };
        // The quadrature grid: the latitude–longitude map's own texels (capped), so a small
        // bright source is integrated with its true footprint.
        let (w, h) = match &env.image {
            EnvImage::LatLong(m) => (
                m.base().width().clamp(64, 2048),
                m.base().height().clamp(32, 1024),
            ),
            EnvImage::Cube(c) => {
                let s = c.face(super::cubemap::Face::PosX).base().width();
                ((4 * s).clamp(64, 2048), (2 * s).clamp(32, 1024))
            }
        };
        env.sh = env.project_sh(w, h);
        env
    }

    /// The radiance arriving from direction `d` (toward the light), with screen derivatives
    /// of the direction for the filter's footprint.
    #[inline]
    pub fn lookup<C: TexelCounter>(
        &self,
        d: Vec3,
        dd_dx: Vec3,
        dd_dy: Vec3,
        count: &mut C,
    ) -> Color {
        self.lookup_with(&self.sampler, d, dd_dx, dd_dy, count)
    }

    #[inline]
    fn lookup_with<C: TexelCounter>(
        &self,
        sampler: &Sampler,
        d: Vec3,
        dd_dx: Vec3,
        dd_dy: Vec3,
        count: &mut C,
    ) -> Color {
        let (q, qx, qy) = (
            self.rotation * d,
            self.rotation * dd_dx,
            self.rotation * dd_dy,
        );
        let c = match &self.image {
            EnvImage::Cube(cube) => cube.sample(sampler, q, qx, qy, count),
            EnvImage::LatLong(mip) => {
                let (uv, fp) = TexCoordFn::Spherical(LATLONG).eval(q, qx, qy);
                sampler.sample_counted(mip, uv, &fp, count)
            }
        };
        c.truncate() * self.intensity
    }

    /// The environment seen in a glossy mirror of Phong exponent `p`: the radiance around
    /// direction `d` averaged over the normalised lobe (p + 1)/(2π) cos^p θ.
    ///
    /// Lobes up to [`SHARPEST`] come from the prefiltered ladder ([`GlossyLadder`]). Sharper
    /// ones (within a few degrees) are the lookup in `d` widened to the lobe's width w = 2/√p,
    /// anisotropic so that the mipmap level follows the lobe's narrow side, and on a
    /// latitude–longitude map laid along the map's axes (w/π of v, w/(2π sin θ) of u at polar
    /// angle θ), so that it does not swing with an arbitrary tangent at the poles. Between
    /// SHARPEST and twice that, the two are blended.
    #[inline]
    pub fn glossy<C: TexelCounter>(&self, d: Vec3, p: f32, count: &mut C) -> Color {
        let d = d.normalize_or(Vec3::Y);
        let p = p.max(0.0);
        if p <= SHARPEST {
            return self.ladder().lookup(d, p) * self.intensity;
        }
        let sharp = self.sharp_glossy(d, p, count);
        if p >= 2.0 * SHARPEST {
            return sharp;
        }
        let f = (p / SHARPEST).log2();
        self.ladder().lookup(d, SHARPEST) * self.intensity * (1.0 - f) + sharp * f
    }

    /// The prefiltered ladder, made now if it was not (call before a parallel frame, so that
    /// the threads do not wait on one of them making it).
    pub fn prepare_glossy(&self) {
        self.ladder();
    }

    fn ladder(&self) -> &GlossyLadder {
        self.glossy.get_or_init(|| {
            let sampler = Sampler {
                filter: Filter::Trilinear,
                ..self.sampler
            };
            Arc::new(GlossyLadder::new(|d, omega| {
                // A footprint of the texel's solid angle, √ω radians a side, in map radiance
                // (the intensity is applied at lookup).
                let t = d.any_orthonormal_vector() * omega.sqrt();
                let b = d.cross(t);
                self.lookup_with(&sampler, d, t, b, &mut ()) / self.intensity.max(f32::MIN_POSITIVE)
            }))
        })
    }

    fn sharp_glossy<C: TexelCounter>(&self, d: Vec3, p: f32, count: &mut C) -> Color {
        let w = (2.0 / p.max(1.0).sqrt()).min(2.0);
        let mut s = self.sampler;
        s.filter = Filter::Anisotropic;
        s.max_aniso = s.max_aniso.max(16.0);
        if let EnvImage::LatLong(mip) = &self.image {
            let q = (self.rotation * d).normalize_or(Vec3::Y);
            let (uv, _) = TexCoordFn::Spherical(LATLONG).eval(q, Vec3::ZERO, Vec3::ZERO);
            let sin_t = (1.0 - q.y * q.y).max(0.0).sqrt();
            let du = (w / (2.0 * PI * sin_t.max(1e-6))).min(1.0);
            let fp = Footprint {
                dx: Vec2::new(du, 0.0),
                dy: Vec2::new(0.0, w / PI),
            };
            return s.sample_counted(mip, uv, &fp, count).truncate() * self.intensity;
        }
        let t = d.any_orthonormal_vector();
        let b = d.cross(t);
        self.lookup_with(&s, d, t * w, b * w, count)
    }

    /// Irradiance at unit normal n from the SH9 expansion: E(n) = Σ Â_l L_lm Y_lm(n).
    #[inline]
    pub fn irradiance(&self, n: Vec3) -> Color {
        const A: [f32; 9] = [
            PI,
            2.0 * PI / 3.0,
            2.0 * PI / 3.0,
            2.0 * PI / 3.0,
            PI / 4.0,
            PI / 4.0,
            PI / 4.0,
            PI / 4.0,
            PI / 4.0,
        ];
        let y = sh9(n);
        let mut e = Color::ZERO;
        for k in 0..9 {
            e += self.sh[k] * (A[k] * y[k]);
        }
        e.max(Color::ZERO)
    }

    /// Radiance from `d` as the SH projection and the Monte Carlo reference integrate it:
    /// level 0, bilinear.
    pub fn radiance(&self, d: Vec3) -> Color {
        let mut s = self.sampler;
        s.filter = Filter::Bilinear;
        self.lookup_with(&s, d, Vec3::ZERO, Vec3::ZERO, &mut ())
    }

    /// L_lm = ∫ L(ω) Y_lm(ω) dω by the midpoint rule on a w×h grid in (φ, θ), each cell
    /// weighted by its solid angle sin θ Δθ Δφ.
    fn project_sh(&self, w: u32, h: u32) -> [Color; 9] {
        let mut sh = [Color::ZERO; 9];
        let (dphi, dtheta) = (2.0 * PI / w as f32, PI / h as f32);
        for j in 0..h {
            let theta = (j as f32 + 0.5) * dtheta;
            let (st, ct) = theta.sin_cos();
            let weight = st * dtheta * dphi;
            for i in 0..w {
                let phi = (i as f32 + 0.5) * dphi;
                let d = Vec3::new(st * phi.cos(), ct, st * phi.sin());
                let l = self.radiance(d) * weight;
                for (c, y) in sh.iter_mut().zip(sh9(d)) {
                    *c += l * y;
                }
            }
        }
        sh
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::{DownsampleFilter, Texture, Wrap};

    /// A latitude–longitude map whose texel at direction d holds f(d).
    fn latlong(w: u32, h: u32, f: impl Fn(Vec3) -> f32) -> Environment {
        let mut texels = Vec::new();
        for j in 0..h {
            for i in 0..w {
                let (u, v) = ((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
                // Invert the spherical map: φ = 2πu − π, polar angle from +Y = π(1 − v).
                let phi = 2.0 * PI * u - PI;
                let th = PI * (1.0 - v);
                let q = Vec3::new(th.sin() * phi.cos(), th.sin() * phi.sin(), th.cos());
                // q = (−d_z, d_x, d_y).
                let d = Vec3::new(q.y, q.z, -q.x);
                texels.push(Vec4::splat(f(d)));
            }
        }
        let mip = MipMap::new(
            Texture::new(w, h, texels),
            DownsampleFilter::Box,
            (Wrap::Repeat, Wrap::ClampToEdge),
        );
        let sampler = Sampler {
            wrap_u: Wrap::Repeat,
            wrap_v: Wrap::ClampToEdge,
            ..Default::default()
        };
        Environment::new(
            EnvImage::LatLong(Arc::new(mip)),
            sampler,
            Mat3::IDENTITY,
            1.0,
        )
    }

    #[test]
    fn latlong_layout_centre_looks_down_minus_z_and_top_is_up() {
        let env = latlong(64, 32, |d| d.x + 2.0 * d.y - 3.0 * d.z);
        for d in [
            Vec3::X,
            Vec3::Y,
            Vec3::NEG_Z,
            Vec3::new(0.3, -0.5, 0.8).normalize(),
        ] {
            let want = d.x + 2.0 * d.y - 3.0 * d.z;
            let got = env.radiance(d).x;
            assert!((got - want).abs() < 0.15, "{d}: {got} vs {want}");
        }
    }

    #[test]
    fn irradiance_of_a_linear_sky_is_exact() {
        // L = 1 + d_y: E(n) = π + (2π/3) n_y exactly (the l ≤ 1 terms carry it all).
        let env = latlong(256, 128, |d| 1.0 + d.y);
        for n in [Vec3::Y, Vec3::NEG_Y, Vec3::X, Vec3::new(0.6, 0.8, 0.0)] {
            let want = PI + 2.0 * PI / 3.0 * n.y;
            let got = env.irradiance(n).x;
            assert!((got - want).abs() < 0.01 * PI, "{n}: {got} vs {want}");
        }
    }
}
