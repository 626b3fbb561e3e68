//! The shading models' arithmetic over a lane type ([`crate::lanes`]): `f32` shades one
//! sample (the general path, [`super::shade`]), `f32x8` eight samples of a row side by side
//! (the rasterizer's run shaders), with the same bits either way.

pub use crate::lanes::{Lane, LANES, LIVE, V3};
use crate::math::Vec3;
use crate::scene::light::{Light, LightKind};
use crate::shading::{toon_band, ShadingModel};
use std::ops::{Add, Neg};
use wide::f32x8;

/// [`Light::at`] over lanes.
pub trait LightLanes: Lane {
    /// [`Light::at`] for each lane's point: the unit vector toward the light, its colour, and
    /// the lanes of `live` where that colour is not zero.
    fn light_at(light: &Light, p: V3<Self>, live: Self::Mask) -> (V3<Self>, V3<Self>, Self::Mask);
}

impl LightLanes for f32 {
    #[inline(always)]
    fn light_at(light: &Light, p: V3<f32>, live: bool) -> (V3<f32>, V3<f32>, bool) {
        let (l, c) = light.at(p.vec3());
        (V3::splat(l), V3::splat(c), live && c != Vec3::ZERO)
    }
}

impl LightLanes for f32x8 {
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
pub fn light_terms_lanes<L: LightLanes>(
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

/// Eq. 10.9's combination c = c_r·diffuse + c_p·specular (the unlit case aside).
#[inline(always)]
pub fn combine_lanes<L: Lane>(c_r: V3<L>, c_p: V3<L>, diffuse: V3<L>, specular: V3<L>) -> V3<L> {
    c_r * diffuse + c_p * specular
}
