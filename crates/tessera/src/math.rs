//! Maths at the bottom: glam re-exported, plus colour-space curves and small helpers.
//! Nothing here knows about meshes, textures or rendering.

pub use glam::{Mat3, Mat4, Quat, Vec2, Vec3, Vec4};

/// Linear RGB colour.
pub type Color = Vec3;

/// The sRGB electro-optical transfer function (IEC 61966-2-1): encoded value in [0, 1] → linear.
#[inline]
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Inverse of [`srgb_to_linear`]: linear value (clamped to [0, 1]) → encoded value in [0, 1].
#[inline]
pub fn linear_to_srgb(c: f32) -> f32 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// Lookup table from an 8-bit sRGB code to linear (decoding textures fast and identically).
pub fn srgb8_to_linear_table() -> &'static [f32; 256] {
    use std::sync::OnceLock;
    static TABLE: OnceLock<[f32; 256]> = OnceLock::new();
    TABLE.get_or_init(|| {
        let mut t = [0.0; 256];
        for (i, v) in t.iter_mut().enumerate() {
            *v = srgb_to_linear(i as f32 / 255.0);
        }
        t
    })
}

/// Linear value → 8-bit sRGB code, rounded to nearest exactly as `to_u8(linear_to_srgb(c))`
/// would be, without a `powf` per value: a 4097-entry table gives the code at the start of the
/// value's 1/4096 bin, and the exact code boundaries (decoded once) settle the rest. No bin
/// holds more than one boundary (the encoding's steepest slope, 12.92 · 255 codes per unit
/// near black, is 0.8 codes a bin; a test checks every bin), so one comparison does, without
/// branches.
#[inline]
pub fn linear_to_srgb8(c: f32) -> u8 {
    let t = srgb8_tables();
    // NaN and values ≤ 0 to 0, values ≥ 1 to 1 (the last bin, code 255); c · 4096 is exact.
    let c = if c > 0.0 { c.min(1.0) } else { 0.0 };
    let code = t.start[(c * 4096.0) as usize];
    code + u8::from(t.bounds[code as usize] <= c)
}

/// [`linear_to_srgb8`] of each value of `src` into `dst` (as many as the shorter holds): eight
/// values at a time, the clamp, the bin and the boundary test in f32x8 lanes and the two table
/// reads by scalar loads (the same operations on each value, so the same codes).
pub fn linear_to_srgb8_slice(src: &[f32], dst: &mut [u8]) {
    use wide::{f32x8, i32x8};
    let t = srgb8_tables();
    let n = src.len().min(dst.len());
    let (src, dst) = (&src[..n], &mut dst[..n]);
    let mut d8 = dst.chunks_exact_mut(8);
    let mut s8 = src.chunks_exact(8);
    let (zero, one, bins) = (f32x8::ZERO, f32x8::ONE, f32x8::splat(4096.0));
    for (d, s) in (&mut d8).zip(&mut s8) {
        let v = f32x8::from(s);
        // NaN and values ≤ 0 to 0, values ≥ 1 to 1, as the scalar `if`.
        let c = v.simd_gt(zero).select(v.min(one), zero);
        let bin = (c * bins)
            .fast_trunc_int()
            .min(i32x8::splat(4096))
            .to_array();
        let code: [u8; 8] = std::array::from_fn(|l| t.start[(bin[l] as u32 as usize).min(4096)]);
        let bound = f32x8::from(code.map(|k| t.bounds[usize::from(k)]));
        // The next code where the value reached its boundary: a true lane is −1 as an i32.
        let up: i32x8 = bytemuck::cast(bound.simd_le(c));
        let out = (i32x8::from(code.map(i32::from)) - up).to_array();
        d.copy_from_slice(&out.map(|x| x as u8));
    }
    for (o, &v) in d8.into_remainder().iter_mut().zip(s8.remainder()) {
        *o = linear_to_srgb8(v);
    }
}

/// The tables of [`linear_to_srgb8`].
struct Srgb8Tables {
    /// `bounds[k]`: the linear value where code k + 1 begins, the encoded value reaching
    /// (k + ½)/255; `bounds[255]` = ∞ (no code after 255).
    bounds: [f32; 256],
    /// `start[i]`: the code of i/4096.
    start: [u8; 4097],
}

fn srgb8_tables() -> &'static Srgb8Tables {
    use std::sync::OnceLock;
    static T: OnceLock<Srgb8Tables> = OnceLock::new();
    T.get_or_init(|| {
        let mut bounds = [f32::INFINITY; 256];
        for (k, v) in bounds.iter_mut().take(255).enumerate() {
            *v = srgb_to_linear((k as f32 + 0.5) / 255.0);
        }
        let mut start = [0u8; 4097];
        for (i, s) in start.iter_mut().enumerate() {
            *s = bounds.partition_point(|&b| b <= i as f32 / 4096.0) as u8;
        }
        Srgb8Tables { bounds, start }
    })
}

/// Quantise a value in [0, 1] to 8 bits with rounding (NaN → 0).
#[inline]
#[allow(clippy::manual_clamp)] // max-then-min maps NaN to 0; clamp would keep it
pub fn to_u8(c: f32) -> u8 {
    // `max` takes 0 for NaN; the sum lies in [0.5, 255.5], so the i32 cast is exact and the
    // u8 one a truncation. Written without branches so slices of values convert in SIMD lanes.
    (c.max(0.0).min(1.0) * 255.0 + 0.5) as i32 as u8
}

/// An axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    /// The empty box (min = +∞, max = −∞); growing it by any point gives that point.
    pub const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    pub fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    /// The smallest box holding both (an empty box adds nothing).
    pub fn union(&self, other: &Aabb) -> Aabb {
        Aabb {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    /// Grows the box to hold `other` too (an empty box adds nothing).
    pub fn grow_box(&mut self, other: &Aabb) {
        *self = self.union(other);
    }

    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x
    }

    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Half the diagonal: the radius of a sphere around [`Aabb::center`] that holds the box.
    pub fn radius(&self) -> f32 {
        (self.max - self.min).length() * 0.5
    }
}

/// log₂ x without a libm call (levels of detail, highlights): the exponent from the float's
/// bits, the mantissa reduced to m ∈ [√½, √2) (halved, and the exponent raised by one, when it
/// is √2 or more), and log₂ m = x·P(x), x = m − 1, with P the degree-8 polynomial
/// `LOG2_POLY`; within 2·10⁻⁷ of `f32::log2` for normal positive x (plus rounding where the
/// result is large; a test checks it, measured worst a quarter of that), far below what
/// changes a blend weight. Zero, subnormal, negative, infinite and NaN input fall back to
/// `f32::log2`. A polynomial, not a table: the texture lanes evaluate the same operations
/// eight at a time, where a table costs sixteen scattered loads.
#[inline]
pub fn fast_log2(x: f32) -> f32 {
    let bits = x.to_bits();
    let e = ((bits >> 23) & 0xff) as i32;
    if e == 0 || e == 0xff || (bits >> 31) != 0 {
        return x.log2();
    }
    let mant = bits & 0x007f_ffff;
    let (m, e) = if mant >= SQRT2_MANTISSA {
        (f32::from_bits(mant | 0x3f00_0000), e - 126)
    } else {
        (f32::from_bits(mant | 0x3f80_0000), e - 127)
    };
    let x = m - 1.0;
    e as f32 + x * log2_poly(x)
}

/// The 23 mantissa bits of √2 as an f32 (0x3fb504f3): mantissas from here up are reduced to
/// m/2 by [`fast_log2`].
pub(crate) const SQRT2_MANTISSA: u32 = 0x0035_04f3;

/// P(x) ≈ log₂(1 + x)/x on [√½ − 1, √2 − 1], lowest power first: a least-squares fit at 4000
/// Chebyshev nodes (close to the minimax polynomial), rounded to f32. The constant term came
/// out as 1/ln 2 = log₂ e to the last bit, the limit of log₂(1 + x)/x at 0.
pub(crate) const LOG2_POLY: [f32; 9] = [
    std::f32::consts::LOG2_E,
    -0.721_347_33,
    0.480_910_6,
    -0.360_704_84,
    0.287_918_33,
    -0.238_920_35,
    0.215_669_85,
    -0.207_421_03,
    0.126_148_46,
];

/// [`LOG2_POLY`] at x by Estrin's scheme (pairs of terms, then pairs of pairs: a chain of four
/// multiply-adds instead of Horner's eight; the level of detail waits on it). Separate
/// multiplications and additions, so that the lanes' version ([`log2_poly_with`] on lanes)
/// gives the same bits.
#[inline(always)]
fn log2_poly(x: f32) -> f32 {
    log2_poly_with(x, |c| c)
}

/// Estrin's scheme for [`LOG2_POLY`] on any number type (f32 or SIMD lanes), `splat` turning a
/// coefficient into one.
#[inline(always)]
pub(crate) fn log2_poly_with<T>(x: T, splat: impl Fn(f32) -> T) -> T
where
    T: Copy + std::ops::Mul<Output = T> + std::ops::Add<Output = T>,
{
    let c = LOG2_POLY.map(splat);
    let x2 = x * x;
    let x4 = x2 * x2;
    let p01 = c[0] + c[1] * x;
    let p23 = c[2] + c[3] * x;
    let p45 = c[4] + c[5] * x;
    let p67 = c[6] + c[7] * x;
    let q0 = p01 + p23 * x2;
    let q1 = p45 + p67 * x2;
    q0 + (q1 + c[8] * x4) * x4
}

/// Whether the texture filters' weighted sums use fused multiply-adds (a·b + c rounded once):
/// when the build's target has FMA (x86-64-v3, the default here). The scalar filters and the
/// lanes decide alike, so they agree bit for bit in either build; a build without FMA rounds
/// each product and sum separately.
pub const FUSED: bool = cfg!(target_feature = "fma");

/// a·b + c for the texture filters: fused when [`FUSED`].
#[inline(always)]
pub fn madd4(a: Vec4, b: f32, c: Vec4) -> Vec4 {
    if FUSED {
        a.mul_add(Vec4::splat(b), c)
    } else {
        a * b + c
    }
}

/// a·b + c for one float, as [`madd4`] decides: fused when [`FUSED`].
#[inline(always)]
pub fn madd1(a: f32, b: f32, c: f32) -> f32 {
    if FUSED {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// 2^x without a libm call: 2^n (n the nearest integer) from the float's exponent bits times
/// 2^f, f ∈ [−½, ½], from a degree-6 polynomial (Taylor series of e^{f ln 2}); relative error below 3·10⁻⁷ (a test
/// checks it). Below −126 it returns 0, above 127 infinity; NaN stays NaN.
#[inline]
pub fn fast_exp2(x: f32) -> f32 {
    if x.is_nan() {
        return x;
    }
    if x < -126.0 {
        return 0.0;
    }
    if x >= 127.5 {
        return f32::INFINITY;
    }
    if x >= 128.0 {
        return f32::INFINITY;
    }
    // Round to the nearest integer, so the fraction is in [−½, ½] and the series short.
    let fl = x.round_ties_even();
    let f = x - fl;
    const L: f32 = std::f32::consts::LN_2;
    let y = f * L;
    let p = 1.0
        + y * (1.0
            + y * (0.5
                + y * (1.0 / 6.0 + y * (1.0 / 24.0 + y * (1.0 / 120.0 + y * (1.0 / 720.0))))));
    f32::from_bits((((fl as i32) + 127) as u32) << 23) * p
}

/// x^p for x ≥ 0 (the Phong highlight's power): repeated squaring for whole p up to 65536,
/// else exp2(p log₂ x) with the two functions above; 0^p = 0 for p > 0, x^0 = 1.
#[inline]
pub fn fast_powf(x: f32, p: f32) -> f32 {
    if p == 0.0 {
        return 1.0;
    }
    if x <= 0.0 {
        return 0.0;
    }
    // Whole exponents (the usual Phong exponents) by repeated squaring: a handful of
    // multiplications, exact to a few ulps (the text's remark that powers of two are cheap).
    if let Some(n) = whole_exponent(p) {
        return pow_by_squaring(1.0, x, n);
    }
    fast_exp2(p * fast_log2(x))
}

/// p as a whole exponent in 1..=65536 for [`pow_by_squaring`], if it is one.
#[inline(always)]
pub fn whole_exponent(p: f32) -> Option<u32> {
    (p > 0.0 && p <= 65536.0 && p == p.trunc()).then_some(p as u32)
}

/// xⁿ by repeated squaring, `one` the multiplicative identity: the same multiplications in
/// the same order for a float and for lanes of floats.
#[inline(always)]
pub fn pow_by_squaring<T: Copy + std::ops::Mul<Output = T>>(one: T, x: T, mut n: u32) -> T {
    let (mut r, mut b) = (one, x);
    while n > 0 {
        if n & 1 == 1 {
            r = r * b;
        }
        b = b * b;
        n >>= 1;
    }
    r
}

#[cfg(test)]
mod tests {
    #[test]
    fn fast_log2_is_exact_at_powers_of_two_and_close_across_the_mantissa_split() {
        use super::{fast_log2, SQRT2_MANTISSA};
        // log₂ 2^e is e: the reduced mantissa is 1, x = 0, and e + 0·P(0) = e exactly.
        for e in -126..=127 {
            let x = 2f32.powi(e);
            assert_eq!(fast_log2(x), e as f32, "2^{e}");
        }
        // Either side of the split at √2 (the reduction halves the mantissa from there up),
        // in several binades: the two formulas agree with log₂ to the test's tolerance.
        for e in [-20i32, -1, 0, 1, 7, 30] {
            let split = f32::from_bits((((e + 127) as u32) << 23) | SQRT2_MANTISSA);
            for x in [
                f32::from_bits(split.to_bits() - 1),
                split,
                f32::from_bits(split.to_bits() + 1),
            ] {
                let err = (fast_log2(x) - x.log2()).abs();
                assert!(
                    err <= 2e-7 + x.log2().abs() * 2.0 * f32::EPSILON,
                    "{x}: {err}"
                );
            }
        }
    }

    #[test]
    fn fast_log2_matches_the_library_log2() {
        let mut worst = 0.0f32;
        let mut x = 1e-30f32;
        while x < 1e30 {
            // 2e-7, plus two float ulps of the result when it is large.
            let tol = 2e-7 + x.log2().abs() * 2.0 * f32::EPSILON;
            worst = worst.max((fast_log2(x) - x.log2()).abs() / tol);
            x *= 1.000_37;
        }
        assert!(worst <= 1.0, "{worst} × the tolerance");
        assert_eq!(fast_log2(0.0), f32::NEG_INFINITY);
        assert!(fast_log2(f32::NAN).is_nan());
    }

    #[test]
    fn fast_exp2_and_powf_match_the_library() {
        let mut worst = 0.0f32;
        let mut x = -125.0f32;
        while x < 127.0 {
            let (a, b) = (fast_exp2(x), x.exp2());
            worst = worst.max(((a - b) / b).abs());
            x += 0.0137;
        }
        assert!(worst < 3e-7, "exp2 relative error {worst}");
        let mut worst = 0.0f32;
        for p in [1.0f32, 4.0, 16.0, 48.0, 100.0, 1000.0] {
            for k in 1..1000 {
                let x = k as f32 / 1000.0;
                let (a, b) = (fast_powf(x, p), x.powf(p));
                if b > 1e-30 {
                    worst = worst.max(((a - b) / b).abs() / p.max(1.0));
                }
            }
        }
        assert!(
            worst < 1e-5,
            "powf relative error per unit exponent {worst}"
        );
        assert_eq!(fast_powf(0.0, 5.0), 0.0);
        assert_eq!(fast_powf(0.3, 0.0), 1.0);
    }

    use super::*;

    #[test]
    fn srgb_round_trip_all_codes() {
        for i in 0..=255u8 {
            let lin = srgb_to_linear(i as f32 / 255.0);
            assert_eq!(to_u8(linear_to_srgb(lin)), i, "code {i}");
        }
    }

    #[test]
    fn srgb_known_values() {
        // Mid-grey code 188 is about 50% linear (0.5029); linear 0.5 encodes to 0.7354.
        assert!((srgb_to_linear(188.0 / 255.0) - 0.5029).abs() < 1e-3);
        assert!((linear_to_srgb(0.5) - 0.7354).abs() < 1e-3);
        assert_eq!(linear_to_srgb(0.0), 0.0);
        assert!((linear_to_srgb(1.0) - 1.0).abs() < 1e-6);
        // The two pieces of the curve meet: continuity at the threshold.
        let a = 0.04045f32;
        assert!((a / 12.92 - ((a + 0.055) / 1.055).powf(2.4)).abs() < 1e-6);
    }

    #[test]
    fn srgb8_table_agrees_with_the_curve() {
        for i in 0..=255u8 {
            assert_eq!(linear_to_srgb8(srgb_to_linear(i as f32 / 255.0)), i);
        }
        let mut disagreements = 0;
        for k in 0..100_000 {
            let v = k as f32 / 100_000.0;
            if linear_to_srgb8(v) != to_u8(linear_to_srgb(v)) {
                disagreements += 1; // only possible within float rounding of a boundary
            }
        }
        assert!(disagreements <= 2, "{disagreements}");
        assert_eq!(linear_to_srgb8(-1.0), 0);
        assert_eq!(linear_to_srgb8(5.0), 255);
        assert_eq!(linear_to_srgb8(f32::NAN), 0);
    }

    /// One comparison after the table settles every value: no 1/4096 bin holds two code
    /// boundaries, and at each boundary, a float either side of it and each bin's ends the
    /// code is the count of boundaries at or below the value (what a search would give).
    #[test]
    fn one_step_past_the_table_is_the_boundary_search() {
        let t = srgb8_tables();
        assert!(t.start.windows(2).all(|w| w[1] - w[0] <= 1));
        let search = |c: f32| t.bounds.partition_point(|&b| b <= c) as u8;
        let mut values: Vec<f32> = (0..=4096).map(|i| i as f32 / 4096.0).collect();
        for &b in &t.bounds[..255] {
            values.extend([b.next_down(), b, b.next_up()]);
        }
        values.extend((1..4096).map(|i| (i as f32 / 4096.0).next_down()));
        for c in values.into_iter().filter(|c| *c > 0.0 && *c < 1.0) {
            assert_eq!(linear_to_srgb8(c), search(c), "{c}");
        }
    }

    #[test]
    fn nan_and_out_of_range_are_safe() {
        assert_eq!(to_u8(f32::NAN), 0);
        assert_eq!(to_u8(2.0), 255);
        assert_eq!(to_u8(-1.0), 0);
        assert_eq!(linear_to_srgb(f32::NAN), 0.0);
        for v in [
            f32::INFINITY,
            f32::NEG_INFINITY,
            -0.0,
            f32::MIN_POSITIVE,
            1e-40,
        ] {
            assert_eq!(to_u8(v), if v > 0.5 { 255 } else { 0 }, "{v}");
        }
    }

    #[test]
    fn to_u8_rounds_half_up_over_the_whole_range() {
        // Against the definition in f64: the nearest code to 255·c, halves up. Steps of
        // 1/65536 cover every code and both sides of every rounding boundary.
        for i in -100..=65636 {
            let c = i as f32 / 65536.0;
            let want = (c.clamp(0.0, 1.0) as f64 * 255.0 + 0.5).floor() as u8;
            assert_eq!(to_u8(c), want, "{c}");
        }
    }
}
