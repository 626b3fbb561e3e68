//! Arithmetic written once over a lane type: `f32` for one sample, `f32x8` for eight side by
//! side (structure of arrays). Every operation of the `f32x8` implementation is its `f32`
//! counterpart lane by lane — the same float operations in the same order — so code generic
//! over [`Lane`] gives one sample the same bits whichever width computes it. The shading
//! models (`shading::lanes`) and the texture filters' arithmetic (`texture::filter_math`) are
//! written this way.

use crate::math::{
    fast_log2, fast_powf, log2_poly_with, madd1, pow_by_squaring, whole_exponent, Vec3, FUSED,
    SQRT2_MANTISSA,
};
use std::ops::{Add, BitAnd, Div, Mul, Neg, Not, Sub};
use wide::{f32x8, i32x8};

/// Lanes of f32: one (`f32`) or eight (`f32x8`).
pub trait Lane:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// One truth value a lane (`bool`, or an all-ones/all-zeros `f32x8`).
    type Mask: Copy + BitAnd<Output = Self::Mask> + Not<Output = Self::Mask>;
    fn splat(x: f32) -> Self;
    fn max(self, o: Self) -> Self;
    fn sqrt(self) -> Self;
    fn lt(self, o: Self) -> Self::Mask;
    fn le(self, o: Self) -> Self::Mask;
    fn gt(self, o: Self) -> Self::Mask;
    fn is_finite(self) -> Self::Mask;
    /// Lane by lane, `a` where `m` holds, else `b`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    fn select_mask(m: Self::Mask, a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Whether `m` holds in no lane.
    fn none(m: Self::Mask) -> bool;
    /// `f` applied lane by lane (for what has no lane form).
    fn map(self, f: impl Fn(f32) -> f32) -> Self;
    /// `f` applied lane by lane, K results a lane (table lookups with several outputs).
    fn map_n<const K: usize>(self, f: impl Fn(f32) -> [f32; K]) -> [Self; K];
    /// [`fast_powf`] for the lanes where x > 0 (others are left unspecified).
    fn powf_positive(self, p: f32) -> Self;
    fn floor(self) -> Self;
    fn abs(self) -> Self;
    fn min(self, o: Self) -> Self;
    /// `f32::clamp` (for a NaN the caller decides first).
    fn clamp(self, lo: f32, hi: f32) -> Self;
    fn is_nan(self) -> Self::Mask;
    /// a·b + c, fused where the build has FMA ([`FUSED`]), as the texture filters compute it.
    fn madd(self, b: Self, c: Self) -> Self;
    /// [`fast_log2`] in each lane.
    fn fast_log2(self) -> Self;
}

impl Lane for f32 {
    type Mask = bool;
    #[inline(always)]
    fn splat(x: f32) -> Self {
        x
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f32::max(self, o)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f32::sqrt(self)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn select_mask(m: bool, a: bool, b: bool) -> bool {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn none(m: bool) -> bool {
        !m
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f32) -> f32) -> Self {
        f(self)
    }
    #[inline(always)]
    fn map_n<const K: usize>(self, f: impl Fn(f32) -> [f32; K]) -> [Self; K] {
        f(self)
    }
    #[inline(always)]
    fn powf_positive(self, p: f32) -> Self {
        fast_powf(self, p)
    }
    #[inline(always)]
    fn floor(self) -> Self {
        f32::floor(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32::abs(self)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        f32::min(self, o)
    }
    #[inline(always)]
    fn clamp(self, lo: f32, hi: f32) -> Self {
        f32::clamp(self, lo, hi)
    }
    #[inline(always)]
    fn is_nan(self) -> bool {
        f32::is_nan(self)
    }
    #[inline(always)]
    fn madd(self, b: Self, c: Self) -> Self {
        madd1(self, b, c)
    }
    #[inline(always)]
    fn fast_log2(self) -> Self {
        fast_log2(self)
    }
}

/// The number of lanes of `f32x8`.
pub const LANES: usize = 8;

/// `LIVE[n]`: the mask of lanes 0..n.
pub const LIVE: [f32x8; LANES + 1] = {
    let mut m = [f32x8::ZERO; LANES + 1];
    let mut n = 0;
    while n <= LANES {
        let mut a = [0f32; LANES];
        let mut i = 0;
        while i < n {
            a[i] = f32::from_bits(u32::MAX);
            i += 1;
        }
        m[n] = f32x8::from_array(a);
        n += 1;
    }
    m
};

impl Lane for f32x8 {
    type Mask = f32x8;
    #[inline(always)]
    fn splat(x: f32) -> Self {
        f32x8::splat(x)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f32x8::max(self, o)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f32x8::sqrt(self)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> f32x8 {
        self.simd_lt(o)
    }
    #[inline(always)]
    fn le(self, o: Self) -> f32x8 {
        self.simd_le(o)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> f32x8 {
        self.simd_gt(o)
    }
    #[inline(always)]
    fn is_finite(self) -> f32x8 {
        f32x8::is_finite(self)
    }
    #[inline(always)]
    fn select(m: f32x8, a: Self, b: Self) -> Self {
        m.select(a, b)
    }
    #[inline(always)]
    fn select_mask(m: f32x8, a: f32x8, b: f32x8) -> f32x8 {
        m.select(a, b)
    }
    #[inline(always)]
    fn none(m: f32x8) -> bool {
        m.none()
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f32) -> f32) -> Self {
        f32x8::from(self.to_array().map(f))
    }
    #[inline(always)]
    fn map_n<const K: usize>(self, f: impl Fn(f32) -> [f32; K]) -> [Self; K] {
        let mut out = [[0f32; LANES]; K];
        for (l, x) in self.to_array().into_iter().enumerate() {
            for (o, y) in out.iter_mut().zip(f(x)) {
                o[l] = y;
            }
        }
        out.map(f32x8::from)
    }
    #[inline(always)]
    fn powf_positive(self, p: f32) -> Self {
        if p == 0.0 {
            return f32x8::splat(1.0);
        }
        // Whole exponents by the same repeated squaring as `fast_powf`, in lanes.
        if let Some(n) = whole_exponent(p) {
            return pow_by_squaring(f32x8::splat(1.0), self, n);
        }
        self.map(|x| fast_powf(x, p))
    }
    #[inline(always)]
    fn floor(self) -> Self {
        f32x8::floor(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32x8::abs(self)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        f32x8::min(self, o)
    }
    #[inline(always)]
    fn clamp(self, lo: f32, hi: f32) -> Self {
        f32x8::clamp(self, f32x8::splat(lo), f32x8::splat(hi))
    }
    #[inline(always)]
    fn is_nan(self) -> f32x8 {
        f32x8::is_nan(self)
    }
    #[inline(always)]
    fn madd(self, b: Self, c: Self) -> Self {
        if FUSED {
            self.mul_add(b, c)
        } else {
            self * b + c
        }
    }
    #[inline(always)]
    fn fast_log2(self) -> Self {
        log2_lanes(self)
    }
}

/// A 3-vector of lanes (structure of arrays), with glam's `Vec3` arithmetic: `V3<f32>` does
/// exactly what `Vec3` does.
#[derive(Clone, Copy, Debug)]
pub struct V3<L> {
    pub x: L,
    pub y: L,
    pub z: L,
}

impl<L: Lane> V3<L> {
    #[inline(always)]
    pub fn splat(v: Vec3) -> Self {
        V3 {
            x: L::splat(v.x),
            y: L::splat(v.y),
            z: L::splat(v.z),
        }
    }
    /// `Vec3::dot`: (x·x') + (y·y') + (z·z').
    #[inline(always)]
    pub fn dot(self, o: Self) -> L {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    #[inline(always)]
    pub fn scale(self, s: L) -> Self {
        V3 {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
    /// Lane by lane, `a` where `m` holds, else `b`.
    #[inline(always)]
    pub fn select(m: L::Mask, a: Self, b: Self) -> Self {
        V3 {
            x: L::select(m, a.x, b.x),
            y: L::select(m, a.y, b.y),
            z: L::select(m, a.z, b.z),
        }
    }
    /// `Vec3::normalize_or`: v·(1/‖v‖) where that reciprocal is finite and positive, else
    /// `fallback`; also the mask of the lanes that took the fallback.
    #[inline(always)]
    pub fn normalize_or(self, fallback: Self) -> (Self, L::Mask) {
        let rcp = L::splat(1.0) / self.dot(self).sqrt();
        let ok = rcp.is_finite() & rcp.gt(L::splat(0.0));
        (V3::select(ok, self.scale(rcp), fallback), !ok)
    }
}

impl<L: Lane> Add for V3<L> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        V3 {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
}

impl<L: Lane> Sub for V3<L> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        V3 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
}

/// Component by component.
impl<L: Lane> Mul for V3<L> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        V3 {
            x: self.x * o.x,
            y: self.y * o.y,
            z: self.z * o.z,
        }
    }
}

impl<L: Lane> Neg for V3<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        V3 {
            x: -self.x,
            y: -self.y,
            z: -self.z,
        }
    }
}

impl V3<f32> {
    #[inline(always)]
    pub fn vec3(self) -> Vec3 {
        Vec3::new(self.x, self.y, self.z)
    }
}

impl V3<f32x8> {
    #[inline(always)]
    pub fn lane(&self, l: usize) -> Vec3 {
        Vec3::new(
            self.x.as_array()[l],
            self.y.as_array()[l],
            self.z.as_array()[l],
        )
    }
}

/// [`fast_log2`] in eight lanes: the same reduction and polynomial, lane by lane; zero,
/// negative, subnormal and non-finite lanes through the scalar function.
#[inline(always)]
pub fn log2_lanes(input: f32x8) -> f32x8 {
    let bits = input.to_bits().cast_signed();
    let e: i32x8 = (bits >> 23u32) & i32x8::splat(0xff);
    let special =
        e.simd_eq(i32x8::splat(0)) | e.simd_eq(i32x8::splat(0xff)) | bits.simd_lt(i32x8::splat(0));
    let mant = bits & i32x8::splat(0x007f_ffff);
    let big = mant.simd_ge(i32x8::splat(SQRT2_MANTISSA as i32));
    let m = f32x8::from_bits(
        (mant | big.select(i32x8::splat(0x3f00_0000), i32x8::splat(0x3f80_0000))).cast_unsigned(),
    );
    let e = e - big.select(i32x8::splat(126), i32x8::splat(127));
    let x = m - f32x8::splat(1.0);
    let p = log2_poly_with(x, f32x8::splat);
    let mut out = (f32x8::from_i32x8(e) + x * p).to_array();
    if special.any() {
        let (xs, sp) = (input.to_array(), special.to_array());
        for l in 0..LANES {
            if sp[l] != 0 {
                out[l] = fast_log2(xs[l]);
            }
        }
    }
    f32x8::from_array(out)
}

/// Stores the first `out.len()` lanes of the channels `c` as colours (r, g, b of lane l into
/// `out[l]`). Eight whole colours are 24 floats, r₀ g₀ b₀ r₁ …: each channel is permuted once
/// so that its lanes for the three vectors of eight floats sit where those vectors want them
/// (r to lanes 0, 3, 6 of the first, 1, 4, 7 of the second, 2, 5 of the third), and each
/// vector blends the three: three permutations, six blends and three stores, where a colour
/// at a time takes twenty-four scalar stores. Fewer lanes take a colour at a time.
#[inline(always)]
pub fn store_colors(c: [f32x8; 3], out: &mut [Vec3]) {
    if out.len() == LANES {
        let flat: &mut [f32] = bytemuck::cast_slice_mut(out);
        let [r, g, b] = interleave3(c);
        flat[..8].copy_from_slice(r.as_array());
        flat[8..16].copy_from_slice(g.as_array());
        flat[16..24].copy_from_slice(b.as_array());
        return;
    }
    let (x, y, z) = (c[0].as_array(), c[1].as_array(), c[2].as_array());
    for (l, o) in out.iter_mut().enumerate() {
        *o = Vec3::new(x[l], y[l], z[l]);
    }
}

/// The 24 floats r₀ g₀ b₀ r₁ g₁ b₁ … r₇ g₇ b₇ of three channels' eight lanes, as three
/// vectors (see [`store_colors`]).
#[inline(always)]
pub fn interleave3([r, g, b]: [f32x8; 3]) -> [f32x8; 3] {
    use wide::u32x8;
    let perm = |v: f32x8, idx: [u32; 8]| f32x8::from_bits(v.to_bits().shuffle(u32x8::from(idx)));
    // r' = r₀ r₃ r₆ r₁ r₄ r₇ r₂ r₅: lanes 0, 3, 6 hold r₀ r₁ r₂ (the first vector's), lanes
    // 1, 4, 7 hold r₃ r₄ r₅ (the second's), lanes 2, 5 hold r₆ r₇ (the third's); g' and b' the
    // same for where g and b go.
    let r = perm(r, [0, 3, 6, 1, 4, 7, 2, 5]);
    let g = perm(g, [5, 0, 3, 6, 1, 4, 7, 2]);
    let b = perm(b, [2, 5, 0, 3, 6, 1, 4, 7]);
    let lanes = |on: [bool; 8]| f32x8::from(on.map(|x| if x { f32::from_bits(!0) } else { 0.0 }));
    let (t, f) = (true, false);
    let m036 = lanes([t, f, f, t, f, f, t, f]);
    let m147 = lanes([f, t, f, f, t, f, f, t]);
    let m25 = lanes([f, f, t, f, f, t, f, f]);
    [
        m036.select(r, m147.select(g, b)),
        m147.select(r, m25.select(g, b)),
        m25.select(r, m036.select(g, b)),
    ]
}

#[cfg(test)]
mod interleave_tests {
    use super::*;

    #[test]
    fn stored_colors_are_each_lanes_channels() {
        let c = [0.0f32, 100.0, 200.0].map(|k| f32x8::from(std::array::from_fn(|l| k + l as f32)));
        for n in 0..=LANES {
            let mut out = vec![Vec3::splat(-1.0); n];
            store_colors(c, &mut out);
            for (l, o) in out.iter().enumerate() {
                assert_eq!(
                    *o,
                    Vec3::new(l as f32, 100.0 + l as f32, 200.0 + l as f32),
                    "{n} lanes"
                );
            }
        }
    }
}
