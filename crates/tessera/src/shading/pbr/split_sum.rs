//! The split-sum tables of the light from all directions ([`super::indirect`]): the specular
//! lobe's directional albedo f₀·A + B over (n·v, roughness), and the diffuse lobe's mean
//! Fresnel weight over n·v, integrated by importance sampling once and stored with the source.

use super::{visibility, MIN_ALPHA};
use crate::math::Vec3;
use crate::texture::lanes::gather_u32_upto;
use std::f32::consts::PI;
use std::sync::OnceLock;
use wide::{f32x8, i32x8};

/// The split-sum tables, over n·v ∈ [0, 1] (and roughness ∈ [0, 1]), sampled at cell
/// centres and read bilinearly.
pub struct SplitSum {
    /// A and B of ∫ f_spec cos = f₀ A + B, n × n, indexed [roughness][n·v].
    a: Vec<f32>,
    b: Vec<f32>,
    /// The cosine-weighted mean of (1 − v·h)⁵ over l, by n·v.
    w: Vec<f32>,
    n: usize,
}

/// Table resolution and samples per entry: read between its cells, the table's A + B is
/// within 0.5 % of a 400×800 grid quadrature at n·v = 0.5, and within 1.5 % at grazing.
const TABLE: usize = 32;
const SAMPLES: u32 = 256;

/// The i-th of n Hammersley points in [0, 1)².
fn hammersley(i: u32, n: u32) -> (f32, f32) {
    (
        (i as f32 + 0.5) / n as f32,
        i.reverse_bits() as f32 / 4_294_967_296.0,
    )
}

impl SplitSum {
    fn build() -> SplitSum {
        use rayon::prelude::*;
        let n = TABLE;
        let view = |i: usize| {
            let n_v = ((i as f32 + 0.5) / n as f32).max(1e-4);
            (n_v, Vec3::new((1.0 - n_v * n_v).max(0.0).sqrt(), 0.0, n_v))
        };
        // Diffuse: l cosine-distributed, so the estimator of ∫ x cos/π is the mean of x.
        let w = (0..n)
            .map(|i| {
                let (_, v) = view(i);
                let mut sw = 0.0f64;
                for k in 0..SAMPLES {
                    let (u1, u2) = hammersley(k, SAMPLES);
                    let (r, phi) = (u1.sqrt(), 2.0 * PI * u2);
                    let l = Vec3::new(r * phi.cos(), r * phi.sin(), (1.0 - u1).max(0.0).sqrt());
                    if let Some(h) = (l + v).try_normalize() {
                        sw += f64::from((1.0 - v.dot(h)).clamp(0.0, 1.0).powi(5));
                    }
                }
                (sw / f64::from(SAMPLES)) as f32
            })
            .collect();
        // Specular, each cell [roughness j][n·v i] on its own (in parallel: the same numbers
        // for any number of threads).
        let ab: Vec<(f32, f32)> = (0..n * n)
            .into_par_iter()
            .map(|cell| {
                let (i, j) = (cell % n, cell / n);
                let (n_v, v) = view(i);
                let rough = (j as f32 + 0.5) / n as f32;
                let alpha = (rough * rough).max(MIN_ALPHA);
                let (mut sa, mut sb) = (0.0f64, 0.0f64);
                // Near grazing the reflected lobe is cut by the horizon and the estimate
                // varies most: those rows take more samples.
                let samples = if i < 4 { 16 * SAMPLES } else { SAMPLES };
                for k in 0..samples {
                    // h drawn from D(h)(n·h): cos²θ = (1 − u)/(1 + (α² − 1)u).
                    let (u1, u2) = hammersley(k, samples);
                    let cos2 = (1.0 - u1) / (1.0 + (alpha * alpha - 1.0) * u1);
                    let (ct, st, phi) = (cos2.sqrt(), (1.0 - cos2).max(0.0).sqrt(), 2.0 * PI * u2);
                    let h = Vec3::new(st * phi.cos(), st * phi.sin(), ct);
                    let v_h = v.dot(h);
                    let l = 2.0 * v_h * h - v;
                    if l.z <= 0.0 || v_h <= 0.0 {
                        continue;
                    }
                    // f cos / pdf = D ν (n·l) · 4(v·h) / (D (n·h)).
                    let g = 4.0 * visibility(l.z, n_v, alpha) * l.z * v_h / ct;
                    let fw = (1.0 - v_h).powi(5);
                    sa += f64::from(g * (1.0 - fw));
                    sb += f64::from(g * fw);
                }
                (
                    (sa / f64::from(samples)) as f32,
                    (sb / f64::from(samples)) as f32,
                )
            })
            .collect();
        let (a, b) = ab.into_iter().unzip();
        SplitSum { a, b, w, n }
    }

    /// Position x ∈ [0, 1] on a table of cell centres: the two cells and the weight of the second.
    #[inline]
    fn cell(&self, x: f32) -> (usize, usize, f32) {
        let t = (x.clamp(0.0, 1.0) * self.n as f32 - 0.5).clamp(0.0, (self.n - 1) as f32);
        let i = t.floor() as usize;
        (i, (i + 1).min(self.n - 1), t - i as f32)
    }

    /// (A, B) at n·v and roughness.
    #[inline]
    pub fn specular(&self, n_v: f32, roughness: f32) -> (f32, f32) {
        let [a, b, _] = self.at(n_v, self.cell(roughness));
        (a, b)
    }

    /// The cosine-weighted mean of (1 − v·h)⁵ at n·v.
    #[inline]
    pub fn diffuse_fresnel(&self, n_v: f32) -> f32 {
        self.at(n_v, (0, 0, 0.0))[2]
    }

    /// A, B and the diffuse lobe's Fresnel weight at n·v, for the roughness whose cells are
    /// `rough` ([`SplitSum::cell`] of it: the same for a whole material).
    #[inline]
    fn at(&self, n_v: f32, rough: (usize, usize, f32)) -> [f32; 3] {
        let (i0, i1, fi) = self.cell(n_v.abs());
        let (j0, j1, fj) = rough;
        let n = self.n;
        let at = |t: &[f32]| {
            let row = |j: usize| t[j * n + i0] * (1.0 - fi) + t[j * n + i1] * fi;
            row(j0) * (1.0 - fj) + row(j1) * fj
        };
        [
            at(&self.a),
            at(&self.b),
            self.w[i0] * (1.0 - fi) + self.w[i1] * fi,
        ]
    }
}

/// A, B ([`SplitSum::specular`]) and the diffuse Fresnel weight ([`SplitSum::diffuse_fresnel`])
/// over lanes ([`crate::lanes`]), at one roughness: the same cells and the same arithmetic
/// for each lane, the table entries read lane by lane.
pub trait SplitSumLanes: crate::lanes::Lane {
    fn split_sum_at(t: &SplitSum, n_v: Self, roughness: f32) -> [Self; 3];
}

impl SplitSumLanes for f32 {
    #[inline(always)]
    fn split_sum_at(t: &SplitSum, n_v: f32, roughness: f32) -> [f32; 3] {
        t.at(n_v, t.cell(roughness))
    }
}

impl SplitSumLanes for f32x8 {
    #[inline(always)]
    fn split_sum_at(t: &SplitSum, n_v: f32x8, roughness: f32) -> [f32x8; 3] {
        use crate::lanes::Lane;
        let rough = t.cell(roughness);
        if n_v.is_nan().any() {
            return n_v.map_n(|x| t.at(x, rough));
        }
        // `SplitSum::cell` in lanes: for numbers, max-then-min is `clamp`, and ⌊t⌋ is exactly
        // the integer cell that `as usize` makes of it.
        let n = t.n as f32;
        let x = n_v.abs().max(f32x8::ZERO).min(f32x8::ONE);
        let u = (x * f32x8::splat(n) - f32x8::splat(0.5))
            .max(f32x8::ZERO)
            .min(f32x8::splat(n - 1.0));
        let floor = u.floor();
        let fi = u - floor;
        let i0 = floor.fast_trunc_int();
        let i1 = (i0 + i32x8::ONE).min(i32x8::splat(t.n as i32 - 1));
        let (j0, j1, fj) = rough;
        // Entries of `table` at row `row`, columns `i` (scalar loads of indices clamped into
        // the table: the cells are within it already).
        let read = |table: &[f32], row: usize, i: i32x8| {
            let table: &[u32] = bytemuck::cast_slice(table);
            let idx = i32x8::splat((row * t.n) as i32) + i;
            let last = table.len() as i32 - 1;
            f32x8::from_bits(gather_u32_upto(table, idx, last, false).cast_unsigned())
        };
        let one_fi = f32x8::ONE - fi;
        let at = |table: &[f32]| {
            let row = |j: usize| read(table, j, i0) * one_fi + read(table, j, i1) * fi;
            row(j0) * f32x8::splat(1.0 - fj) + row(j1) * f32x8::splat(fj)
        };
        let w = read(&t.w, 0, i0) * one_fi + read(&t.w, 0, i1) * fi;
        [at(&t.a), at(&t.b), w]
    }
}

/// [`SplitSum::build`]'s tables as it computes them, stored with the source (little-endian
/// f32: A, then B, each [`TABLE`]², then the diffuse term's [`TABLE`]), so that a process
/// reads them rather than spending about 100 M instructions (9 ms on two cores) integrating
/// them. A test recomputes them and compares; `TESSERA_WRITE_TABLES=1` with that test
/// rewrites the file after a change to the integration.
const STORED: &[u8] = include_bytes!("split_sum.bin");

impl SplitSum {
    /// The stored tables, if the file holds tables of this size.
    fn stored(bytes: &[u8]) -> Option<SplitSum> {
        let n = TABLE;
        if bytes.len() != 4 * (2 * n * n + n) {
            return None;
        }
        let mut f = bytes
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]));
        let a: Vec<f32> = f.by_ref().take(n * n).collect();
        let b: Vec<f32> = f.by_ref().take(n * n).collect();
        let w: Vec<f32> = f.collect();
        Some(SplitSum { a, b, w, n })
    }

    /// The tables as [`SplitSum::stored`] reads them.
    #[cfg(test)]
    fn to_bytes(&self) -> Vec<u8> {
        let all = self.a.iter().chain(&self.b).chain(&self.w);
        all.flat_map(|x| x.to_le_bytes()).collect()
    }
}

/// The split-sum tables: the stored ones, else built on first use, their cells in parallel.
pub fn split_sum() -> &'static SplitSum {
    static T: OnceLock<SplitSum> = OnceLock::new();
    T.get_or_init(|| SplitSum::stored(STORED).unwrap_or_else(SplitSum::build))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;
    use crate::shading::pbr::{brdf, PbrSurface};
    use std::f32::consts::PI;

    /// The stored tables are what the integration computes now (within float noise between
    /// maths libraries); with `TESSERA_WRITE_TABLES=1` the test writes them instead.
    #[test]
    fn stored_split_sum_tables_are_the_integrals() {
        let built = SplitSum::build();
        if std::env::var("TESSERA_WRITE_TABLES").as_deref() == Ok("1") {
            let path = concat!(env!("CARGO_MANIFEST_DIR"), "/src/shading/pbr/split_sum.bin");
            std::fs::write(path, built.to_bytes()).unwrap();
            return;
        }
        let stored = SplitSum::stored(STORED).expect("split_sum.bin holds 32² + 32² + 32 floats");
        let pairs = [
            (&stored.a, &built.a),
            (&stored.b, &built.b),
            (&stored.w, &built.w),
        ];
        for (k, (s, b)) in pairs.into_iter().enumerate() {
            assert_eq!(s.len(), b.len());
            for (i, (x, y)) in s.iter().zip(b.iter()).enumerate() {
                assert!(
                    (x - y).abs() <= 1e-6,
                    "table {k} entry {i}: stored {x}, computed {y}"
                );
            }
        }
        // Not a table of zeros: A + B at normal incidence and low roughness is near 1.
        let (a, b) = stored.specular(1.0, 0.0);
        assert!((a + b - 1.0).abs() < 0.05, "A + B = {}", a + b);
        assert!(SplitSum::stored(&STORED[4..]).is_none());
    }

    #[test]
    fn split_sum_conserves_energy_and_matches_the_furnace() {
        let t = split_sum();
        for i in 0..=10 {
            for j in 0..=10 {
                let (a, b) = t.specular(i as f32 / 10.0, j as f32 / 10.0);
                assert!(
                    a >= 0.0 && b >= 0.0 && a + b <= 1.0 + 1e-3,
                    "{i} {j}: {a} {b}"
                );
            }
        }
        // A smooth white mirror facing the eye reflects (nearly) everything: f₀ = 1 gives A + B.
        let (a, b) = t.specular(1.0, 0.0);
        assert!(a + b > 0.97, "{a} {b}");
        // At grazing (n·v = 1/64, the first row) and roughness 0.5, a 1500×3000 grid
        // quadrature of the same integral gives 0.9737 (the least accurate row of the table).
        let (a, b) = t.specular(1.0 / 64.0, 0.5);
        assert!((a + b - 0.9737).abs() < 0.015, "{a} {b}");
        // The same integral by brute force over a uniform hemisphere grid, at n·v = 0.5, r = 0.5.
        let s = PbrSurface {
            base: Vec3::ONE,
            metallic: 1.0,
            roughness: 0.5,
        };
        let v = Vec3::new(0.75f32.sqrt(), 0.0, 0.5);
        let (nt, np) = (400, 800);
        let mut sum = 0.0f64;
        for it in 0..nt {
            let th = (it as f32 + 0.5) / nt as f32 * PI / 2.0;
            for ip in 0..np {
                let ph = (ip as f32 + 0.5) / np as f32 * 2.0 * PI;
                let l = Vec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos());
                let f = brdf(&s, Vec3::Z, v, l).x;
                sum += f64::from(f * th.cos() * th.sin())
                    * f64::from(PI / 2.0 / nt as f32)
                    * f64::from(2.0 * PI / np as f32);
            }
        }
        let (a, b) = t.specular(0.5, 0.5);
        eprintln!("A + B: table {}, grid {sum}", a + b);
        assert!(
            ((a + b) as f64 - sum).abs() < 0.005 * sum,
            "table {} vs grid {sum}",
            a + b
        );
    }
}
