//! glTF 2.0's metallic-roughness material as its specification defines it (Appendix B): a
//! Lambertian diffuse lobe and a GGX microfacet lobe, mixed by Schlick's Fresnel term for the
//! dielectric (f₀ = 0.04, an index of refraction of 1.5) and tinted by the base colour for the
//! metal, the two mixed by metalness:
//!
//! - D = α² χ⁺(n·h) / (π ((n·h)²(α² − 1) + 1)²), α = roughness²;
//! - ν = G / (4|n·l||n·v|) = χ⁺(h·l) χ⁺(h·v) / (2(|n·v|√(α² + (1 − α²)(n·l)²) +
//!   |n·l|√(α² + (1 − α²)(n·v)²))), the height-correlated Smith term;
//! - w = (1 − |v·h|)⁵, dielectric = mix(base/π, Dν, 0.04 + 0.96 w),
//!   metal = (base + (1 − base) w) Dν, f = mix(dielectric, metal, metallic).
//!
//! Light. A light's colour c_l in tessera is the radiance a white Lambertian surface facing it
//! reflects (the text's Eq. 10.9 convention: Lambert is c_r c_l max(0, n·l)), that is its
//! irradiance E over π. The reflected radiance of the BRDF is then L = Σ π f c_l max(0, n·l),
//! which is Σ f E max(0, n·l) exactly; a glTF light's photometric intensity (lux for a
//! directional light, candela over d² for point and spot lights) is an irradiance, so the glTF
//! reader divides it by π ([`crate::io::gltf`]). With that, a rough white dielectric shows
//! (1 − F)·c_l max(0, n·l) under a light where the Lambert model shows c_l max(0, n·l).
//!
//! Light from all directions (the ambient term, taken as a uniform environment, and image
//! based light) uses the split-sum approximation: the specular lobe's integral against the
//! environment is the environment prefiltered to the lobe times the lobe's directional albedo,
//! f₀·A + B, with A and B tabulated once over (n·v, roughness) by importance sampling
//! ([`split_sum`]); the diffuse lobe's Fresnel weight over the hemisphere is tabulated over n·v.

use crate::math::{Color, Vec3};
use std::f32::consts::PI;
use std::sync::OnceLock;

/// The dielectric's reflectance at normal incidence: ((1 − 1.5)/(1 + 1.5))².
pub const DIELECTRIC_F0: f32 = 0.04;

/// The smallest α the BRDF is evaluated with: as α → 0 the distribution becomes a delta
/// function and D a division by zero (the specification's note); 0.045² is the smallest
/// roughness Filament shades with.
pub const MIN_ALPHA: f32 = 0.045 * 0.045;

/// A metallic-roughness surface at one point, after its textures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PbrSurface {
    /// glTF's base colour (linear RGB): the diffuse albedo of the dielectric and the
    /// reflectance at normal incidence of the metal.
    pub base: Color,
    pub metallic: f32,
    /// Perceptual roughness r ∈ [0, 1]; the distribution's α is r².
    pub roughness: f32,
}

impl PbrSurface {
    /// α = roughness², kept above [`MIN_ALPHA`].
    #[inline]
    pub fn alpha(&self) -> f32 {
        let r = self.roughness.clamp(0.0, 1.0);
        (r * r).max(MIN_ALPHA)
    }

    /// f₀ = mix(0.04, base, metallic), the reflectance at normal incidence.
    #[inline]
    pub fn f0(&self) -> Color {
        Vec3::splat(DIELECTRIC_F0).lerp(self.base, self.metallic.clamp(0.0, 1.0))
    }

    /// The diffuse colour (1 − metallic)·base: what the dielectric part scatters diffusely.
    #[inline]
    pub fn diffuse_color(&self) -> Color {
        self.base * (1.0 - self.metallic.clamp(0.0, 1.0))
    }
}

/// The GGX (Trowbridge-Reitz) distribution D at n·h.
#[inline]
pub fn distribution(n_h: f32, alpha: f32) -> f32 {
    if n_h <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let d = n_h * n_h * (a2 - 1.0) + 1.0;
    a2 / (PI * d * d)
}

/// The visibility ν = G/(4|n·l||n·v|) of the height-correlated Smith masking-shadowing
/// function (both χ⁺ factors hold whenever h is defined, since h·l = h·v = |l + v|/2).
#[inline]
pub fn visibility(n_l: f32, n_v: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let (nl, nv) = (n_l.abs(), n_v.abs());
    let d = nv * (a2 + (1.0 - a2) * nl * nl).sqrt() + nl * (a2 + (1.0 - a2) * nv * nv).sqrt();
    if d > 0.0 {
        0.5 / d
    } else {
        0.0
    }
}

/// The BRDF f(l, v) for unit normal n, unit vector v toward the eye and unit vector l toward
/// the light (per colour channel, without the cosine factor).
#[inline]
pub fn brdf(s: &PbrSurface, n: Vec3, v: Vec3, l: Vec3) -> Color {
    let Some(h) = (l + v).try_normalize() else {
        return Color::ZERO;
    };
    let alpha = s.alpha();
    let w = (1.0 - v.dot(h).abs()).clamp(0.0, 1.0).powi(5);
    let specular = distribution(n.dot(h), alpha) * visibility(n.dot(l), n.dot(v), alpha);
    let fd = DIELECTRIC_F0 + (1.0 - DIELECTRIC_F0) * w;
    let dielectric = (s.base * (1.0 / PI)).lerp(Vec3::splat(specular), fd);
    let metal = (s.base + (Vec3::ONE - s.base) * w) * specular;
    dielectric.lerp(metal, s.metallic.clamp(0.0, 1.0))
}

/// The radiance reflected toward v from the lights: Σ π f(l_k, v) c_k max(0, n·l_k), with
/// `light(k)` giving light k's unit vector l and colour c (visibility already applied).
#[inline]
pub fn direct(
    s: &PbrSurface,
    n: Vec3,
    v: Vec3,
    lights: impl Iterator<Item = (Vec3, Color)>,
) -> Color {
    let mut sum = Color::ZERO;
    for (l, c) in lights {
        let n_l = n.dot(l);
        if n_l <= 0.0 || c == Color::ZERO {
            continue;
        }
        sum += brdf(s, n, v, l) * c * (PI * n_l);
    }
    sum
}

/// Light reflected from all directions: `irradiance` E(n) of the diffuse environment and
/// `prefiltered`, the environment's radiance around the mirror direction prefiltered to the
/// lobe (for a uniform environment of radiance L: E = πL and prefiltered = L).
///
/// diffuse = (1 − metallic)·base·(1 − F̄_d)·E/π, with F̄_d the dielectric's Fresnel weight
/// averaged over the cosine-weighted hemisphere; specular = prefiltered·(f₀·A + B).
#[inline]
pub fn indirect(s: &PbrSurface, n_v: f32, irradiance: Color, prefiltered: Color) -> Color {
    let t = split_sum();
    let (a, b) = t.specular(n_v, s.roughness);
    let fd = DIELECTRIC_F0 + (1.0 - DIELECTRIC_F0) * t.diffuse_fresnel(n_v);
    s.diffuse_color() * (1.0 - fd) * irradiance * (1.0 / PI)
        + prefiltered * (s.f0() * a + Vec3::splat(b))
}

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
        let (i0, i1, fi) = self.cell(n_v.abs());
        let (j0, j1, fj) = self.cell(roughness);
        let at = |t: &[f32]| {
            let row = |j: usize| t[j * self.n + i0] * (1.0 - fi) + t[j * self.n + i1] * fi;
            row(j0) * (1.0 - fj) + row(j1) * fj
        };
        (at(&self.a), at(&self.b))
    }

    /// The cosine-weighted mean of (1 − v·h)⁵ at n·v.
    #[inline]
    pub fn diffuse_fresnel(&self, n_v: f32) -> f32 {
        let (i0, i1, f) = self.cell(n_v.abs());
        self.w[i0] * (1.0 - f) + self.w[i1] * f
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

/// The perceptual roughness whose GGX lobe matches a Blinn-Phong exponent p, inverting the
/// match [`crate::scene::material::roughness_to_exponent`] makes (p = 2/α² − 2 with α = r², so
/// r = (2/(p + 2))^¼): what a Phong material shaded with the glTF BRDF uses.
#[inline]
pub fn exponent_to_roughness(p: f32) -> f32 {
    (2.0 / (p.max(0.0) + 2.0)).sqrt().sqrt().clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The stored tables are what the integration computes now (within float noise between
    /// maths libraries); with `TESSERA_WRITE_TABLES=1` the test writes them instead.
    #[test]
    fn stored_split_sum_tables_are_the_integrals() {
        let built = SplitSum::build();
        if std::env::var("TESSERA_WRITE_TABLES").as_deref() == Ok("1") {
            let path = concat!(env!("CARGO_MANIFEST_DIR"), "/src/shading/split_sum.bin");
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

    /// Appendix B in f64, written from G and D (not ν), for the comparison.
    fn reference(s: &PbrSurface, n: Vec3, v: Vec3, l: Vec3) -> [f64; 3] {
        let d = |a: Vec3, b: Vec3| {
            f64::from(a.x) * f64::from(b.x)
                + f64::from(a.y) * f64::from(b.y)
                + f64::from(a.z) * f64::from(b.z)
        };
        let hv = l + v;
        let len = d(hv, hv).sqrt();
        let h = [
            f64::from(hv.x) / len,
            f64::from(hv.y) / len,
            f64::from(hv.z) / len,
        ];
        let dot3 = |a: Vec3, b: [f64; 3]| {
            f64::from(a.x) * b[0] + f64::from(a.y) * b[1] + f64::from(a.z) * b[2]
        };
        let r = f64::from(s.roughness);
        let alpha = (r * r).max(f64::from(MIN_ALPHA));
        let a2 = alpha * alpha;
        let (nl, nv, nh, vh) = (d(n, l), d(n, v), dot3(n, h), dot3(v, h));
        let chi = |x: f64| if x > 0.0 { 1.0 } else { 0.0 };
        let dd = a2 * chi(nh) / (std::f64::consts::PI * (nh * nh * (a2 - 1.0) + 1.0).powi(2));
        let g = 2.0 * nl.abs() * nv.abs() * chi(vh) * chi(vh)
            / (nv.abs() * (a2 + (1.0 - a2) * nl * nl).sqrt()
                + nl.abs() * (a2 + (1.0 - a2) * nv * nv).sqrt());
        let spec = g * dd / (4.0 * nl.abs() * nv.abs());
        let w = (1.0 - vh.abs()).powi(5);
        let m = f64::from(s.metallic);
        let base = [
            f64::from(s.base.x),
            f64::from(s.base.y),
            f64::from(s.base.z),
        ];
        base.map(|c| {
            let fd = 0.04 + 0.96 * w;
            let dielectric = (1.0 - fd) * c / std::f64::consts::PI + fd * spec;
            let metal = (c + (1.0 - c) * w) * spec;
            (1.0 - m) * dielectric + m * metal
        })
    }

    #[test]
    fn brdf_matches_appendix_b() {
        let mut worst = 0.0f64;
        for (metallic, base) in [
            (0.0, Vec3::new(0.8, 0.3, 0.1)),
            (1.0, Vec3::new(0.95, 0.64, 0.54)),
            (0.5, Vec3::splat(0.5)),
        ] {
            for roughness in [0.1f32, 0.3, 0.6, 1.0] {
                let s = PbrSurface {
                    base,
                    metallic,
                    roughness,
                };
                for (i, j) in (0..12).flat_map(|i| (0..12).map(move |j| (i, j))) {
                    let l =
                        Vec3::new(-0.7 + 0.12 * i as f32, 0.4, 0.2 + 0.1 * j as f32).normalize();
                    let v = Vec3::new(0.3, -0.2 + 0.05 * j as f32, 0.9).normalize();
                    let got = brdf(&s, Vec3::Z, v, l);
                    let want = reference(&s, Vec3::Z, v, l);
                    for (g, w) in [got.x, got.y, got.z].into_iter().zip(want) {
                        worst = worst.max((f64::from(g) - w).abs() / w.abs().max(1e-3));
                    }
                }
            }
        }
        assert!(worst < 1e-4, "worst relative error {worst}");
    }

    #[test]
    fn rough_white_dielectric_is_nearly_lambert() {
        // At normal incidence and roughness 1: π f = (1 − 0.04)·1 + π·0.04·Dν.
        let s = PbrSurface {
            base: Vec3::ONE,
            metallic: 0.0,
            roughness: 1.0,
        };
        let c = direct(&s, Vec3::Z, Vec3::Z, std::iter::once((Vec3::Z, Vec3::ONE)));
        let spec = distribution(1.0, 1.0) * visibility(1.0, 1.0, 1.0);
        assert!((c.x - (0.96 + PI * 0.04 * spec)).abs() < 1e-5, "{c}");
        // D = 1/π and ν = 1/4 at α = 1, n = h.
        assert!((spec - 0.25 / PI).abs() < 1e-6);
    }

    #[test]
    fn lights_below_the_surface_do_not_reach_it() {
        let s = PbrSurface {
            base: Vec3::ONE,
            metallic: 1.0,
            roughness: 0.5,
        };
        let c = direct(&s, Vec3::Z, Vec3::Z, std::iter::once((-Vec3::Z, Vec3::ONE)));
        assert_eq!(c, Color::ZERO);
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

    #[test]
    fn exponent_round_trip() {
        for r in [0.2f32, 0.5, 0.8] {
            let p = crate::scene::material::roughness_to_exponent(r);
            assert!((exponent_to_roughness(p) - r).abs() < 1e-3, "{r}");
        }
    }
}
