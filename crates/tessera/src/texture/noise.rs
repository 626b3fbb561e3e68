//! Solid noise (§11.5.2) and turbulence (§11.5.3).
//!
//! Two noise functions:
//! - [`SolidNoise`]: exactly the text's construction: n = 256 random unit gradients G chosen by
//!   the rejection method, a random permutation P, Γ_ijk = G(φ(i + φ(j + φ(k)))) with
//!   φ(i) = P[i mod n], the cubic weight ω(t) = 2|t|³ − 3|t|² + 1, and the sum of
//!   ω(u)ω(v)ω(w)(Γ·(u, v, w)) over the 8 lattice corners. Seedable and deterministic (a
//!   SplitMix64 generator feeds the rejection sampling and a Fisher–Yates shuffle).
//! - [`improved_noise`]: Perlin's 2002 "improved noise", value-identical to his published
//!   `ImprovedNoise` (quintic fade 6t⁵ − 15t⁴ + 10t³, 12 edge gradients padded to 16, his
//!   permutation table), computed in f64. pbrt's and the `noise` crate's variants differ from it.

/// Perlin's permutation table from the 2002 reference implementation.
const PERLIN_PERMUTATION: [u8; 256] = [
    151, 160, 137, 91, 90, 15, 131, 13, 201, 95, 96, 53, 194, 233, 7, 225, 140, 36, 103, 30, 69,
    142, 8, 99, 37, 240, 21, 10, 23, 190, 6, 148, 247, 120, 234, 75, 0, 26, 197, 62, 94, 252, 219,
    203, 117, 35, 11, 32, 57, 177, 33, 88, 237, 149, 56, 87, 174, 20, 125, 136, 171, 168, 68, 175,
    74, 165, 71, 134, 139, 48, 27, 166, 77, 146, 158, 231, 83, 111, 229, 122, 60, 211, 133, 230,
    220, 105, 92, 41, 55, 46, 245, 40, 244, 102, 143, 54, 65, 25, 63, 161, 1, 216, 80, 73, 209, 76,
    132, 187, 208, 89, 18, 169, 200, 196, 135, 130, 116, 188, 159, 86, 164, 100, 109, 198, 173,
    186, 3, 64, 52, 217, 226, 250, 124, 123, 5, 202, 38, 147, 118, 126, 255, 82, 85, 212, 207, 206,
    59, 227, 47, 16, 58, 17, 182, 189, 28, 42, 223, 183, 170, 213, 119, 248, 152, 2, 44, 154, 163,
    70, 221, 153, 101, 155, 167, 43, 172, 9, 129, 22, 39, 253, 19, 98, 108, 110, 79, 113, 224, 232,
    178, 185, 112, 104, 218, 246, 97, 228, 251, 34, 242, 193, 238, 210, 144, 12, 191, 179, 162,
    241, 81, 51, 145, 235, 249, 14, 239, 107, 49, 192, 214, 31, 181, 199, 106, 157, 184, 84, 204,
    176, 115, 121, 50, 45, 127, 4, 150, 254, 138, 236, 205, 93, 222, 114, 67, 29, 24, 72, 243, 141,
    128, 195, 78, 66, 215, 61, 156, 180,
];

#[inline]
fn perm(i: usize) -> usize {
    PERLIN_PERMUTATION[i & 255] as usize
}

/// Perlin's 2002 improved noise at (x, y, z); zero at every lattice point, range about ±1.
///
/// # Example
///
/// ```
/// use std::sync::Arc;
/// use tessera::texture::noise::{improved_noise, Noise, SolidNoise};
///
/// // Zero on the integer lattice, smooth and bounded in between.
/// assert_eq!(improved_noise(3.0, -2.0, 7.0), 0.0);
/// let n = improved_noise(0.3, 0.6, 0.1);
/// assert!(n.abs() <= 1.0 && n != 0.0);
/// // The text's solid noise (§11.5.2), its turbulence (§11.5.3) of several octaves.
/// let solid = SolidNoise::new(1);
/// let (a, b) = (solid.noise(0.25, 0.5, 0.75), solid.noise(0.25, 0.5, 0.7501));
/// assert!((a - b).abs() < 1e-3, "continuous");
/// let turbulence = Noise::Solid(Arc::new(solid)).turbulence(0.25, 0.5, 0.75, 4);
/// assert!(turbulence >= 0.0);
/// ```
pub fn improved_noise(x: f64, y: f64, z: f64) -> f64 {
    fn fade(t: f64) -> f64 {
        t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
    }
    fn lerp(t: f64, a: f64, b: f64) -> f64 {
        a + t * (b - a)
    }
    fn grad(hash: usize, x: f64, y: f64, z: f64) -> f64 {
        let h = hash & 15;
        let u = if h < 8 { x } else { y };
        let v = if h < 4 {
            y
        } else if h == 12 || h == 14 {
            x
        } else {
            z
        };
        (if h & 1 == 0 { u } else { -u }) + (if h & 2 == 0 { v } else { -v })
    }
    if !(x.is_finite() && y.is_finite() && z.is_finite()) {
        return 0.0;
    }
    let (fx, fy, fz) = (x.floor(), y.floor(), z.floor());
    // The reference takes (int)floor(x) & 255; rem_euclid is the same for every integer.
    let xi = (fx.rem_euclid(256.0)) as usize;
    let yi = (fy.rem_euclid(256.0)) as usize;
    let zi = (fz.rem_euclid(256.0)) as usize;
    let (x, y, z) = (x - fx, y - fy, z - fz);
    let (u, v, w) = (fade(x), fade(y), fade(z));
    let a = perm(xi) + yi;
    let aa = perm(a) + zi;
    let ab = perm(a + 1) + zi;
    let b = perm(xi + 1) + yi;
    let ba = perm(b) + zi;
    let bb = perm(b + 1) + zi;
    lerp(
        w,
        lerp(
            v,
            lerp(u, grad(perm(aa), x, y, z), grad(perm(ba), x - 1.0, y, z)),
            lerp(
                u,
                grad(perm(ab), x, y - 1.0, z),
                grad(perm(bb), x - 1.0, y - 1.0, z),
            ),
        ),
        lerp(
            v,
            lerp(
                u,
                grad(perm(aa + 1), x, y, z - 1.0),
                grad(perm(ba + 1), x - 1.0, y, z - 1.0),
            ),
            lerp(
                u,
                grad(perm(ab + 1), x, y - 1.0, z - 1.0),
                grad(perm(bb + 1), x - 1.0, y - 1.0, z - 1.0),
            ),
        ),
    )
}

/// SplitMix64: a small, well-mixed generator for building the tables from a seed.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A canonical random number in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The text's solid noise with its random tables.
#[derive(Clone, Debug)]
pub struct SolidNoise {
    gradients: Vec<[f32; 3]>,
    permutation: Vec<u32>,
}

/// The text's table size n.
pub const SOLID_NOISE_N: usize = 256;

impl SolidNoise {
    /// Tables from `seed`: n unit gradients by rejection from the unit ball (v = 2ξ − 1 per axis,
    /// redrawn until ‖v‖ < 1, then normalised) and a random permutation of 0..n.
    pub fn new(seed: u64) -> SolidNoise {
        let mut rng = SplitMix64(seed);
        let mut gradients = Vec::with_capacity(SOLID_NOISE_N);
        while gradients.len() < SOLID_NOISE_N {
            let v = [
                2.0 * rng.unit() - 1.0,
                2.0 * rng.unit() - 1.0,
                2.0 * rng.unit() - 1.0,
            ];
            let l2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
            if l2 < 1.0 && l2 > 1e-12 {
                let l = l2.sqrt();
                gradients.push([(v[0] / l) as f32, (v[1] / l) as f32, (v[2] / l) as f32]);
            }
        }
        let mut permutation: Vec<u32> = (0..SOLID_NOISE_N as u32).collect();
        for i in (1..SOLID_NOISE_N).rev() {
            let j = (rng.next() % (i as u64 + 1)) as usize;
            permutation.swap(i, j);
        }
        SolidNoise {
            gradients,
            permutation,
        }
    }

    /// φ(i) = P[i mod n].
    #[inline]
    fn phi(&self, i: i64) -> i64 {
        self.permutation[i.rem_euclid(SOLID_NOISE_N as i64) as usize] as i64
    }

    /// Γ_ijk = G(φ(i + φ(j + φ(k)))).
    #[inline]
    fn gamma(&self, i: i64, j: i64, k: i64) -> [f32; 3] {
        self.gradients[self.phi(i + self.phi(j + self.phi(k))) as usize]
    }

    /// n(x, y, z) = Σ over the 8 corners of ω(u)ω(v)ω(w)(Γ_ijk · (u, v, w)), (u, v, w) the
    /// offset from the corner.
    pub fn noise(&self, x: f32, y: f32, z: f32) -> f32 {
        fn omega(t: f32) -> f32 {
            let t = t.abs();
            if t < 1.0 {
                (2.0 * t - 3.0) * t * t + 1.0
            } else {
                0.0
            }
        }
        if !(x.is_finite() && y.is_finite() && z.is_finite()) {
            return 0.0;
        }
        let (fx, fy, fz) = (x.floor(), y.floor(), z.floor());
        let (i0, j0, k0) = (fx as i64, fy as i64, fz as i64);
        let mut n = 0.0;
        for di in 0..2 {
            for dj in 0..2 {
                for dk in 0..2 {
                    let (u, v, w) = (
                        x - (fx + di as f32),
                        y - (fy + dj as f32),
                        z - (fz + dk as f32),
                    );
                    let g = self.gamma(i0 + di, j0 + dj, k0 + dk);
                    n += omega(u) * omega(v) * omega(w) * (g[0] * u + g[1] * v + g[2] * w);
                }
            }
        }
        n
    }
}

/// Which noise a procedural texture uses.
#[derive(Clone, Debug)]
pub enum Noise {
    /// The text's solid noise with tables from a seed.
    Solid(std::sync::Arc<SolidNoise>),
    /// Perlin's improved noise (fixed tables).
    Improved,
}

impl Noise {
    #[inline]
    pub fn at(&self, x: f32, y: f32, z: f32) -> f32 {
        match self {
            Noise::Solid(s) => s.noise(x, y, z),
            Noise::Improved => improved_noise(x as f64, y as f64, z as f64) as f32,
        }
    }

    /// Turbulence n_t(x) = Σ_{i<octaves} |n(2^i x)| / 2^i (§11.5.3).
    pub fn turbulence(&self, x: f32, y: f32, z: f32, octaves: u32) -> f32 {
        let mut t = 0.0;
        let mut f = 1.0;
        for _ in 0..octaves.clamp(1, 24) {
            t += self.at(x * f, y * f, z * f).abs() / f;
            f *= 2.0;
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(clippy::approx_constant)] // 3.14 is the reference's own example input
    fn improved_noise_matches_the_reference_values() {
        // From scripts/improved_noise_reference.py, an independent transcription of Perlin's
        // Java ImprovedNoise in double precision. The first is the example on Perlin's page.
        let cases = [
            ((3.14, 42.0, 7.0), 0.13691995878400012),
            ((0.5, 0.5, 0.5), -0.25),
            ((1.25, -2.75, 3.5), 0.12009716033935547),
            ((-7.3, 0.1, 12.9), -0.44753895935999943),
            ((100.7, 200.3, -300.9), 0.2790730698083202),
            ((0.1, 0.2, 0.3), 0.35122924878110723),
        ];
        for ((x, y, z), want) in cases {
            let got = improved_noise(x, y, z);
            assert!((got - want).abs() < 1e-12, "({x},{y},{z}): {got} vs {want}");
        }
    }

    #[test]
    fn zero_on_the_lattice() {
        let s = SolidNoise::new(7);
        for (i, j, k) in [(0, 0, 0), (3, -5, 8), (-100, 255, 256)] {
            assert_eq!(s.noise(i as f32, j as f32, k as f32), 0.0);
            assert_eq!(improved_noise(i as f64, j as f64, k as f64), 0.0);
        }
    }

    #[test]
    fn deterministic_per_seed_and_different_across_seeds() {
        let (a, b, c) = (SolidNoise::new(1), SolidNoise::new(1), SolidNoise::new(2));
        let p = (0.37, 1.91, -4.2);
        assert_eq!(a.noise(p.0, p.1, p.2), b.noise(p.0, p.1, p.2));
        assert_ne!(a.noise(p.0, p.1, p.2), c.noise(p.0, p.1, p.2));
        // The gradients are unit vectors and P is a permutation.
        for g in &a.gradients {
            assert!(((g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt() - 1.0).abs() < 1e-6);
        }
        let mut p = a.permutation.clone();
        p.sort();
        assert_eq!(p, (0..256).collect::<Vec<u32>>());
    }

    /// Bounded range, measured: over a million points the text's noise stays within ±0.75 and
    /// the improved noise within ±1 (docs/features.md gives the measured range).
    #[test]
    fn measured_range() {
        let s = SolidNoise::new(0);
        let mut rng = SplitMix64(99);
        let (mut lo, mut hi, mut lo2, mut hi2) = (0f32, 0f32, 0f64, 0f64);
        for _ in 0..1_000_000 {
            let (x, y, z) = (
                (rng.unit() * 64.0 - 32.0) as f32,
                (rng.unit() * 64.0 - 32.0) as f32,
                (rng.unit() * 64.0 - 32.0) as f32,
            );
            let n = s.noise(x, y, z);
            lo = lo.min(n);
            hi = hi.max(n);
            let m = improved_noise(x as f64, y as f64, z as f64);
            lo2 = lo2.min(m);
            hi2 = hi2.max(m);
        }
        assert!(lo > -0.75 && hi < 0.75, "solid noise range [{lo}, {hi}]");
        assert!(
            lo < -0.4 && hi > 0.4,
            "solid noise uses its range: [{lo}, {hi}]"
        );
        assert!(
            lo2 >= -1.0 && hi2 <= 1.0,
            "improved noise range [{lo2}, {hi2}]"
        );
        eprintln!("measured ranges: solid [{lo}, {hi}], improved [{lo2}, {hi2}]");
    }

    #[test]
    fn continuous() {
        let s = SolidNoise::new(3);
        let mut rng = SplitMix64(5);
        for _ in 0..10_000 {
            let (x, y, z) = (
                (rng.unit() * 20.0) as f32,
                (rng.unit() * 20.0) as f32,
                (rng.unit() * 20.0) as f32,
            );
            let e = 1e-3;
            assert!((s.noise(x, y, z) - s.noise(x + e, y, z)).abs() < 0.01);
            assert!(
                (improved_noise(x as f64, y as f64, z as f64)
                    - improved_noise(x as f64, (y + e) as f64, z as f64))
                .abs()
                    < 0.01
            );
        }
    }

    #[test]
    fn turbulence_adds_octaves() {
        let n = Noise::Improved;
        let p = (0.3, 0.6, 0.9);
        let t1 = n.turbulence(p.0, p.1, p.2, 1);
        assert!((t1 - n.at(p.0, p.1, p.2).abs()).abs() < 1e-7);
        let t2 = n.turbulence(p.0, p.1, p.2, 2);
        assert!((t2 - t1 - n.at(2.0 * p.0, 2.0 * p.1, 2.0 * p.2).abs() / 2.0).abs() < 1e-6);
    }
}
