//! An environment prefiltered for glossy reflection: the radiance convolved with the
//! normalised Phong lobe (p + 1)/(2π) cos^p θ around each direction, for a ladder of exponents
//! p, each stored as a cubemap as fine as its lobe needs. A glossy lookup of exponent p reads
//! the two rungs around it and blends them in log p (as a mipmap's levels are blended in
//! log size).
//!
//! The convolution is computed once per environment by filtered importance sampling (Křivánek
//! and Colbert 2008): directions drawn from the lobe, each read from a mipmap level whose texel
//! covers the solid angle 1/(N·pdf) the sample stands for, so that a few dozen samples give a smooth
//! result. The samples read a cubemap resampled from the environment first: a cube face has no
//! singular point, where a latitude–longitude map's u is undefined at its poles (a footprint
//! there is unbounded, and a glossy reflection of the zenith read through one sparkles).

use super::cubemap::{face_coords, Face, FACES};
use super::{CubeMap, DownsampleFilter, Filter, Sampler, Texture, Wrap};
use crate::math::{Color, Vec3, Vec4};
use rayon::prelude::*;
use std::f32::consts::PI;

/// The sharpest rung's exponent; lobes sharper than that are read from the environment itself.
pub const SHARPEST: f32 = 256.0;
/// Rungs: p = 256, 128, …, 0.5 (a factor of 2 between neighbours).
const RUNGS: usize = 10;
/// Samples per texel on the finest rungs (more on the coarser ones, whose texels are few).
const SAMPLES: u32 = 48;
/// Face size of the resampled cube the rungs are computed from.
const BASE: u32 = 128;

/// The prefiltered ladder.
#[derive(Clone, Debug)]
pub struct GlossyLadder {
    rungs: Vec<CubeMap>,
}

/// The unit direction through GL face `face` at (s, t) ∈ [0, 1]² (the inverse of
/// [`face_coords`]).
pub fn face_direction(face: Face, s: f32, t: f32) -> Vec3 {
    let (sc, tc) = (2.0 * s - 1.0, 2.0 * t - 1.0);
    let d = match face {
        Face::PosX => Vec3::new(1.0, -tc, -sc),
        Face::NegX => Vec3::new(-1.0, -tc, sc),
        Face::PosY => Vec3::new(sc, 1.0, tc),
        Face::NegY => Vec3::new(sc, -1.0, -tc),
        Face::PosZ => Vec3::new(sc, -tc, 1.0),
        Face::NegZ => Vec3::new(-sc, -tc, -1.0),
    };
    d.normalize()
}

/// A cube of face size n whose texel in direction d holds f(d, texel solid angle), texels in
/// our storage order (row 0 at the bottom: t = 1 − v).
fn cube_of(n: u32, f: impl Fn(Vec3, f32) -> Color + Sync) -> CubeMap {
    let faces: Vec<Texture> = FACES
        .par_iter()
        .map(|&face| {
            let texels = (0..n * n)
                .map(|k| {
                    let (i, j) = (k % n, k / n);
                    let (u, v) = ((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                    let d = face_direction(face, u, 1.0 - v);
                    // A texel's solid angle: (2/n)² of the face plane at distance 1, over r³.
                    let (sc, tc) = (2.0 * u - 1.0, 1.0 - 2.0 * v);
                    let r2 = 1.0 + sc * sc + tc * tc;
                    let omega = (2.0 / n as f32).powi(2) / (r2 * r2.sqrt());
                    f(d, omega).extend(1.0)
                })
                .collect();
            Texture::new(n, n, texels)
        })
        .collect();
    // Six square faces of one size: from_faces cannot refuse them.
    CubeMap::from_faces(faces, DownsampleFilter::Box).unwrap_or_else(|_| unreachable!())
}

/// A number in [0, 1) hashed from a direction's bits.
fn hash_unit(d: Vec3) -> f32 {
    let mut h = d.x.to_bits() ^ d.y.to_bits().rotate_left(11) ^ d.z.to_bits().rotate_left(22);
    h ^= h >> 16;
    h = h.wrapping_mul(0x7feb_352d);
    h ^= h >> 15;
    h = h.wrapping_mul(0x846c_a68b);
    h ^= h >> 16;
    (h >> 8) as f32 / (1u32 << 24) as f32
}

/// The i-th of n Hammersley points in [0, 1)².
fn hammersley(i: u32, n: u32) -> (f32, f32) {
    (
        (i as f32 + 0.5) / n as f32,
        i.reverse_bits() as f32 / 4_294_967_296.0,
    )
}

impl GlossyLadder {
    /// Prefilters `radiance(d, solid_angle)` (the environment's radiance around direction d,
    /// averaged over about that solid angle).
    pub fn new(radiance: impl Fn(Vec3, f32) -> Color + Sync) -> GlossyLadder {
        let base = cube_of(BASE, &radiance);
        let sampler = Sampler {
            filter: Filter::Trilinear,
            wrap_u: Wrap::ClampToEdge,
            wrap_v: Wrap::ClampToEdge,
            ..Default::default()
        };
        let rungs = (0..RUNGS)
            .map(|k| {
                let p = SHARPEST / (1u32 << k) as f32;
                // Texels about as wide as the lobe's standard deviation σ = 1/√p radians (a
                // face spans π/2), within 8..32: the prefiltered radiance is smooth at that
                // scale, so bilinear reads between texels are close.
                let sigma = 1.0 / p.sqrt();
                let n = ((PI / 2.0 / sigma) as u32)
                    .next_power_of_two()
                    .clamp(8, BASE / 4);
                let samples = SAMPLES * (BASE / 4 / n).clamp(1, 2);
                cube_of(n, |c, _| {
                    let t = c.any_orthonormal_vector();
                    let b = c.cross(t);
                    // The pattern turned by an amount hashed from the direction, so that the
                    // tangent's jumps between neighbouring texels leave noise, not seams.
                    let turn = hash_unit(c);
                    let mut sum = Vec4::ZERO;
                    for i in 0..samples {
                        let (u1, u2) = hammersley(i, samples);
                        let cos_t = u1.powf(1.0 / (p + 1.0));
                        let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
                        let phi = 2.0 * PI * (u2 + turn);
                        let d = c * cos_t + (t * phi.cos() + b * phi.sin()) * sin_t;
                        let pdf = (p + 1.0) / (2.0 * PI) * cos_t.powf(p);
                        // The sample stands for a solid angle ω = 1/(N·pdf): read a level
                        // coarser than a footprint of that area (twice √ω radians a side),
                        // which Křivánek and Colbert find removes the remaining noise, but
                        // at most a fifth of a face's width, so that the lobe's rare far
                        // samples do not read a face's mean.
                        let side = (2.0 * (1.0 / (samples as f32 * pdf.max(1e-6))).sqrt()).min(0.3);
                        sum += base.sample(&sampler, d, t * side, b * side, &mut ());
                    }
                    sum.truncate() / samples as f32
                })
            })
            .collect();
        GlossyLadder { rungs }
    }

    /// The radiance around direction d convolved with the lobe of exponent p ≤ [`SHARPEST`]
    /// (p below the last rung reads the last rung).
    pub fn lookup(&self, d: Vec3, p: f32) -> Color {
        let x = (SHARPEST / p.clamp(1e-3, SHARPEST))
            .log2()
            .clamp(0.0, (RUNGS - 1) as f32);
        let k = (x.floor() as usize).min(RUNGS - 2);
        let f = x - k as f32;
        let read = |k: usize| point_bilinear(&self.rungs[k], d);
        read(k) * (1.0 - f) + read(k + 1) * f
    }
}

/// A bilinear read of a cube's level 0 in direction d (each face clamped at its edges).
fn point_bilinear(cube: &CubeMap, d: Vec3) -> Color {
    let (face, st) = face_coords(d);
    let m = cube.face(face);
    let sampler = Sampler {
        filter: Filter::Bilinear,
        wrap_u: Wrap::ClampToEdge,
        wrap_v: Wrap::ClampToEdge,
        ..Default::default()
    };
    let uv = crate::math::Vec2::new(st.x, 1.0 - st.y);
    sampler
        .sample_counted(m, uv, &Default::default(), &mut ())
        .truncate()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn face_direction_inverts_face_coords() {
        for face in FACES {
            for (s, t) in [(0.5, 0.5), (0.1, 0.8), (0.9, 0.3)] {
                let d = face_direction(face, s, t);
                let (f, st) = face_coords(d);
                assert_eq!(f, face);
                assert!((st - crate::math::Vec2::new(s, t)).length() < 1e-5);
            }
        }
    }

    #[test]
    fn a_uniform_environment_stays_uniform() {
        let ladder = GlossyLadder::new(|_, _| Vec3::new(0.5, 1.0, 2.0));
        for p in [300.0, 100.0, 7.0, 1.0, 0.2] {
            for d in [Vec3::Y, Vec3::new(0.3, -0.5, 0.8).normalize(), Vec3::X] {
                let c = ladder.lookup(d, p);
                assert!(
                    (c - Vec3::new(0.5, 1.0, 2.0)).length() < 1e-3,
                    "{p} {d}: {c}"
                );
            }
        }
    }

    #[test]
    fn the_lobe_integral_of_a_linear_radiance() {
        // For L(ω) = ω·z, the normalised Phong lobe around c gives (p + 1)/(p + 2) c·z: the
        // mean of cos θ under the lobe times the projection of c (the lobe is symmetric).
        let ladder = GlossyLadder::new(|d, _| Vec3::splat(d.z + 1.0));
        for p in [128.0f32, 16.0, 2.0] {
            for c in [Vec3::Z, Vec3::new(0.6, 0.0, 0.8), Vec3::new(0.0, 0.8, -0.6)] {
                let want = 1.0 + (p + 1.0) / (p + 2.0) * c.z;
                let got = ladder.lookup(c, p).x;
                assert!((got - want).abs() < 0.03, "p {p} c {c}: {got} vs {want}");
            }
        }
    }
}
