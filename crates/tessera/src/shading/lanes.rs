//! The shading arithmetic written once over a lane type: `f32` shades one sample (the general
//! path, [`super::shade`]), `f32x8` eight samples of a row side by side (the rasterizer's run
//! shaders). Every operation of the `f32x8` implementation is its `f32` counterpart lane by
//! lane — the same float operations in the same order — so one sample gets the same bits
//! whichever way it is shaded.

use crate::math::{fast_powf, Vec3};
use crate::scene::light::{Light, LightKind};
use crate::shading::{toon_band, ShadingModel};
use std::ops::{Add, BitAnd, Div, Mul, Neg, Not, Sub};
use wide::f32x8;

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
    /// [`fast_powf`] for the lanes where x > 0 (others are left unspecified).
    fn powf_positive(self, p: f32) -> Self;
    /// [`Light::at`] for each lane's point: the unit vector toward the light, its colour, and
    /// the lanes of `live` where that colour is not zero.
    fn light_at(light: &Light, p: V3<Self>, live: Self::Mask) -> (V3<Self>, V3<Self>, Self::Mask);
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
    fn powf_positive(self, p: f32) -> Self {
        fast_powf(self, p)
    }
    #[inline(always)]
    fn light_at(light: &Light, p: V3<f32>, live: bool) -> (V3<f32>, V3<f32>, bool) {
        let (l, c) = light.at(p.vec3());
        (V3::splat(l), V3::splat(c), live && c != Vec3::ZERO)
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
    fn powf_positive(self, p: f32) -> Self {
        if p == 0.0 {
            return f32x8::splat(1.0);
        }
        // Whole exponents by the same repeated squaring as `fast_powf`, in lanes.
        if p > 0.0 && p <= 65536.0 && p == p.trunc() {
            let mut n = p as u32;
            let (mut r, mut b) = (f32x8::splat(1.0), self);
            while n > 0 {
                if n & 1 == 1 {
                    r *= b;
                }
                b *= b;
                n >>= 1;
            }
            return r;
        }
        self.map(|x| fast_powf(x, p))
    }
    #[inline(always)]
    fn light_at(light: &Light, p: V3<f32x8>, live: f32x8) -> (V3<f32x8>, V3<f32x8>, f32x8) {
        if let LightKind::Directional = light.kind {
            let (l, c) = light.at(Vec3::ZERO);
            let on = if c == Vec3::ZERO { f32x8::ZERO } else { live };
            return (V3::splat(l), V3::splat(c), on);
        }
        let live_lanes = live.to_array();
        let (mut l, mut c, mut on) = ([[0f32; LANES]; 3], [[0f32; LANES]; 3], [0f32; LANES]);
        for i in 0..LANES {
            if live_lanes[i].to_bits() == 0 {
                continue;
            }
            let (li, ci) = light.at(p.lane(i));
            for (a, x) in [(&mut l, li), (&mut c, ci)] {
                a[0][i] = x.x;
                a[1][i] = x.y;
                a[2][i] = x.z;
            }
            if ci != Vec3::ZERO {
                on[i] = f32::from_bits(u32::MAX);
            }
        }
        let v3 = |a: [[f32; LANES]; 3]| V3 {
            x: f32x8::from(a[0]),
            y: f32x8::from(a[1]),
            z: f32x8::from(a[2]),
        };
        (v3(l), v3(c), f32x8::from(on))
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

/// The normal shading starts from (§10.2.2) and whether two-sided lighting must turn it
/// toward the eye: with `flat`, the plane's normal g; otherwise the interpolated normal
/// renormalised (g where it vanishes). It faces the eye unless the side of g it lies on looks
/// away from e; then `flip` is set and the caller shades with its negation (after normal and
/// bump maps, which perturb it in its own frame).
#[inline(always)]
pub fn facing_normal<L: Lane>(
    g: V3<L>,
    interpolated: V3<L>,
    e: V3<L>,
    flat: bool,
) -> (V3<L>, L::Mask) {
    let zero = L::splat(0.0);
    let ge = g.dot(e);
    if flat {
        return (g, ge.lt(zero));
    }
    let (n, vanished) = interpolated.normalize_or(V3::splat(Vec3::ZERO));
    // (−g)·e is −(g·e) exactly: flip when the side facing n looks away from the eye.
    let flip = L::select_mask(
        vanished,
        ge.lt(zero),
        L::select_mask(g.dot(n).lt(zero), (-ge).lt(zero), ge.lt(zero)),
    );
    (V3::select(vanished, g, n), flip)
}

/// The light terms of Eq. 10.9 (diffuse = c_a + Σ c_l·max(0, n·l), specular = Σ c_l·(highlight)^p)
/// at points p with unit normals n and unit eye vectors e, for the lanes of `live`;
/// `visibility(k, l)` scales light k (a shadow query). See [`super::light_terms_shadowed`] for
/// the models.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn light_terms_lanes<L: Lane>(
    model: ShadingModel,
    n: V3<L>,
    p: V3<L>,
    e: V3<L>,
    lights: &[Light],
    ambient: V3<L>,
    shininess: f32,
    bands: u32,
    live: L::Mask,
    visibility: impl Fn(usize, V3<L>) -> L,
) -> (V3<L>, V3<L>) {
    let zero = L::splat(0.0);
    let mut diffuse = ambient;
    let mut specular = V3::splat(Vec3::ZERO);
    if model == ShadingModel::Unlit {
        return (diffuse, specular);
    }
    for (k, light) in lights.iter().enumerate() {
        let (l, c_l, on) = L::light_at(light, p, live);
        if L::none(on) {
            continue;
        }
        let vis = visibility(k, l);
        let on = on & !vis.le(zero);
        if L::none(on) {
            continue;
        }
        let c_l = c_l.scale(vis);
        if model == ShadingModel::Toon {
            let band = n.dot(l).map(|x| toon_band(x, bands));
            diffuse = V3::select(on, diffuse.add(c_l.scale(band)), diffuse);
            // A hard highlight where the Blinn-Phong term passes one half.
            let (h, _) = e.add(l).normalize_or(V3::splat(Vec3::ZERO));
            let hs = h.dot(n).max(zero).map(|x| x.powf(shininess));
            let hard = on & hs.gt(L::splat(0.5));
            specular = V3::select(hard, specular.add(c_l), specular);
            continue;
        }
        diffuse = V3::select(on, diffuse.add(c_l.scale(n.dot(l).max(zero))), diffuse);
        let s = match model {
            // reflect(l, n) = −l + (2(l·n))n.
            ShadingModel::Phong => e
                .dot(l.neg().add(n.scale(L::splat(2.0) * l.dot(n))))
                .max(zero),
            ShadingModel::BlinnPhong => e
                .add(l)
                .normalize_or(V3::splat(Vec3::ZERO))
                .0
                .dot(n)
                .max(zero),
            _ => continue,
        };
        let lit = on & s.gt(zero);
        if L::none(lit) {
            continue;
        }
        specular = V3::select(
            lit,
            specular.add(c_l.scale(s.powf_positive(shininess))),
            specular,
        );
    }
    (diffuse, specular)
}
