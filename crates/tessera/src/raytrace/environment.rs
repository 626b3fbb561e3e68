//! Environment lighting by Monte Carlo integration (§11.4.5: "computed in a ray tracer using
//! Monte Carlo integration"): the irradiance E(n) = ∫ L(ω) V(p, ω) max(0, n·ω) dω at a point,
//! with V the visibility of the environment along ω (a shadow ray), so surfaces that the
//! scene hides from the sky darken where the rasterizer's SH irradiance cannot know it.
//!
//! Two sampling techniques are combined by the balance heuristic (Veach's multiple importance
//! sampling), half the samples each: directions drawn in proportion to the environment's
//! luminance (a piecewise-constant distribution over a 1024×512 latitude–longitude grid, each
//! cell weighted by its solid angle, so a small sun is found) and cosine-weighted directions
//! about n (good where the environment is even). Each technique's samples are stratified
//! (one in each of N strata of the first coordinate, a scrambled van der Corput sequence for
//! the second), placed by a hash of the frame's seed and the sample, so the estimate is the
//! same for any number of threads.

use crate::math::{Color, Vec3};
use crate::texture::Environment;
use std::f32::consts::PI;

const W: usize = 1024;
const H: usize = 512;

/// A distribution over directions in proportion to an environment's luminance.
pub(crate) struct EnvSampler {
    /// Per row, the cumulative weights of its cells (W + 1 each, from 0).
    cond: Vec<f32>,
    /// The cumulative weights of the rows (H + 1, from 0).
    marg: Vec<f32>,
}

/// The direction of latitude–longitude coordinates (u, v) ∈ [0, 1)²: φ = 2πu about +Y,
/// θ = πv from +Y.
#[inline]
fn direction(u: f32, v: f32) -> Vec3 {
    let (st, ct) = (PI * v).sin_cos();
    let (sp, cp) = (2.0 * PI * u).sin_cos();
    Vec3::new(st * cp, ct, st * sp)
}

/// Where an index lands in a cumulative table: the cell k with cdf[k] ≤ x < cdf[k + 1], and
/// x's place in it.
#[inline]
fn find(cdf: &[f32], x: f32) -> (usize, f32) {
    let n = cdf.len() - 1;
    let k = cdf.partition_point(|&c| c <= x).clamp(1, n) - 1;
    let w = cdf[k + 1] - cdf[k];
    let t = if w > 0.0 {
        ((x - cdf[k]) / w).clamp(0.0, 1.0)
    } else {
        0.5
    };
    (k, t)
}

impl EnvSampler {
    pub(crate) fn new(env: &Environment) -> EnvSampler {
        // The luminance at each cell's centre, as the estimator reads it (level 0, bilinear)...
        let mut centre = vec![0.0f32; W * H];
        for j in 0..H {
            let v = (j as f32 + 0.5) / H as f32;
            for i in 0..W {
                let l = env.radiance(direction((i as f32 + 0.5) / W as f32, v));
                centre[j * W + i] = (0.2126 * l.x + 0.7152 * l.y + 0.0722 * l.z).max(0.0);
            }
        }
        // ...then the most of it over the cell and its neighbours (a bright texel reaches the
        // cells around it through the bilinear filter), weighted by the cell's solid angle.
        let mut weights = vec![0.0f32; W * H];
        let mut sum = 0.0f64;
        for j in 0..H {
            let s = (PI * (j as f32 + 0.5) / H as f32).sin();
            for i in 0..W {
                let mut m = 0.0f32;
                for dj in [-1i64, 0, 1] {
                    let jj = (j as i64 + dj).clamp(0, H as i64 - 1) as usize;
                    for di in [W - 1, 0, 1] {
                        m = m.max(centre[jj * W + (i + di) % W]);
                    }
                }
                weights[j * W + i] = m * s;
                sum += (m * s) as f64;
            }
        }
        // A floor of a hundredth of the mean keeps every direction possible.
        let floor = (sum / (W * H) as f64 * 0.01).max(1e-12) as f32;
        let mut cond = vec![0.0f32; H * (W + 1)];
        let mut marg = vec![0.0f32; H + 1];
        for j in 0..H {
            let s = (PI * (j as f32 + 0.5) / H as f32).sin();
            let row = &mut cond[j * (W + 1)..(j + 1) * (W + 1)];
            for i in 0..W {
                row[i + 1] = row[i] + weights[j * W + i] + floor * s;
            }
            marg[j + 1] = marg[j] + row[W];
        }
        EnvSampler { cond, marg }
    }

    fn row(&self, j: usize) -> &[f32] {
        &self.cond[j * (W + 1)..(j + 1) * (W + 1)]
    }

    /// A direction for (u1, u2) ∈ [0, 1)² and its probability density per solid angle.
    pub(crate) fn sample(&self, u1: f32, u2: f32) -> (Vec3, f32) {
        let total = self.marg[H];
        let (j, tv) = find(&self.marg, u2 * total);
        let row = self.row(j);
        let (i, tu) = find(row, u1 * row[W]);
        let (u, v) = ((i as f32 + tu) / W as f32, (j as f32 + tv) / H as f32);
        let d = direction(u, v);
        (d, self.pdf_cell(i, j))
    }

    /// The density per solid angle of the cell (i, j): its share of the weight over its
    /// solid angle (2π/W)(π/H) sin θ.
    fn pdf_cell(&self, i: usize, j: usize) -> f32 {
        let row = self.row(j);
        let p = (row[i + 1] - row[i]) / self.marg[H];
        let s = (PI * (j as f32 + 0.5) / H as f32).sin().max(1e-6);
        p * (W * H) as f32 / (2.0 * PI * PI * s)
    }

    /// The density per solid angle of direction `d` (unit).
    pub(crate) fn pdf(&self, d: Vec3) -> f32 {
        let v = d.y.clamp(-1.0, 1.0).acos() / PI;
        let mut u = d.z.atan2(d.x) / (2.0 * PI);
        if u < 0.0 {
            u += 1.0;
        }
        let i = ((u * W as f32) as usize).min(W - 1);
        let j = ((v * H as f32) as usize).min(H - 1);
        self.pdf_cell(i, j)
    }
}

/// The radical inverse of i in base 2 (van der Corput), in [0, 1).
#[inline]
fn van_der_corput(i: u32) -> f32 {
    (i.reverse_bits() >> 8) as f32 / (1u32 << 24) as f32
}

/// Two pseudo-random numbers in [0, 1) from a key (SplitMix64's finaliser).
#[inline]
pub(crate) fn hash2(key: u64) -> (f32, f32) {
    let mut z = key.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    let unit = |bits: u64| (bits >> 40) as f32 / (1u64 << 24) as f32;
    (unit(z), unit(z << 24))
}

/// A unit frame (t, b) completing unit n (Duff et al. 2017).
#[inline]
fn frame(n: Vec3) -> (Vec3, Vec3) {
    let s = 1.0f32.copysign(n.z);
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    (
        Vec3::new(1.0 + s * n.x * n.x * a, s * b, -s * n.x),
        Vec3::new(b, s + n.y * n.y * a, -n.y),
    )
}

/// E(n) at a point, by `samples` directions (half from each technique): `visible(ω)` says
/// whether the environment is seen from the point along ω; `key` places the samples.
pub(crate) fn irradiance(
    env: &Environment,
    sampler: &EnvSampler,
    n: Vec3,
    samples: u32,
    key: u64,
    mut visible: impl FnMut(Vec3) -> bool,
) -> Color {
    let half = (samples / 2).max(1);
    let (t, b) = frame(n);
    // The key mixed once, then one hash per sample from it.
    let base = key.wrapping_mul(0xD134_2543_DE82_EF95).rotate_left(29) ^ 0x5851_F42D_4C95_7F2D;
    let (r1, r2) = hash2(base);
    let mut sum = Color::ZERO;
    for k in 0..half {
        let u1 = (k as f32 + hash2(base.wrapping_add(k as u64 + 1)).0) / half as f32;
        let u2 = (van_der_corput(k) + r2).fract();
        // Luminance sampling.
        let (d, pe) = sampler.sample(u1, u2);
        let c = n.dot(d);
        if c > 0.0 && visible(d) {
            let pc = c / PI;
            sum += env.radiance(d) * (c / (pe + pc));
        }
        // Cosine sampling (the strata rotated so the two sets differ).
        let v1 = (u1 + r1).fract();
        let (r, phi) = (v1.sqrt(), 2.0 * PI * u2);
        let z = (1.0 - v1).max(0.0).sqrt();
        let d = t * (r * phi.cos()) + b * (r * phi.sin()) + n * z;
        let c = n.dot(d);
        if c > 0.0 && visible(d) {
            let (pc, pe) = (c / PI, sampler.pdf(d));
            sum += env.radiance(d) * (c / (pe + pc));
        }
    }
    sum / half as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sky() -> crate::texture::Environment {
        crate::io::scene::environment_from_image(
            "sky",
            1.0,
            &crate::io::Limits::default(),
            &mut Vec::new(),
        )
        .unwrap()
    }

    #[test]
    fn the_luminance_distribution_is_a_density_over_the_sphere() {
        let env = sky();
        let s = EnvSampler::new(&env);
        // ∫ pdf dω = 1, by the midpoint rule on a fine grid.
        let (w, h) = (512, 256);
        let mut total = 0.0f64;
        for j in 0..h {
            let v = (j as f32 + 0.5) / h as f32;
            let solid = (2.0 * PI / w as f32) * (PI / h as f32) * (PI * v).sin();
            for i in 0..w {
                total += (s.pdf(direction((i as f32 + 0.5) / w as f32, v)) * solid) as f64;
            }
        }
        assert!((total - 1.0).abs() < 0.01, "∫ pdf = {total}");
        // A sample's reported density is the density at its direction.
        for k in 0..100 {
            let (d, p) = s.sample((k as f32 + 0.5) / 100.0, ((k * 37) % 100) as f32 / 100.0);
            let q = s.pdf(d);
            assert!((p - q).abs() <= 1e-3 * p.max(q) + 1e-6, "{p} vs {q} at {d}");
        }
    }

    #[test]
    fn monte_carlo_irradiance_matches_the_brute_force_integral() {
        // Unoccluded, against a stratified integral over a fine grid (the quantity the SH
        // irradiance approximates): within 1.5 %.
        let env = sky();
        let s = EnvSampler::new(&env);
        for n in [
            Vec3::Y,
            Vec3::X,
            Vec3::NEG_Z,
            Vec3::new(0.3, -0.5, 0.81).normalize(),
        ] {
            let mut reference = Color::ZERO;
            let (w, h) = (1024, 512);
            for j in 0..h {
                let z = -1.0 + 2.0 * (j as f32 + 0.5) / h as f32;
                for i in 0..w {
                    let phi = 2.0 * PI * (i as f32 + 0.5) / w as f32;
                    let r = (1.0 - z * z).max(0.0).sqrt();
                    let d = Vec3::new(r * phi.cos(), z, r * phi.sin());
                    let c = n.dot(d);
                    if c > 0.0 {
                        reference += env.radiance(d) * c;
                    }
                }
            }
            reference *= 4.0 * PI / (w * h) as f32;
            let mc = irradiance(&env, &s, n, 4096, 12345, |_| true);
            let err = (mc - reference).abs().max_element() / reference.max_element();
            assert!(
                err < 0.015,
                "n = {n}: Monte Carlo {mc}, reference {reference}"
            );
        }
    }
}
