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

mod split_sum;
#[cfg(test)]
mod tests;

pub use split_sum::{split_sum, SplitSum, SplitSumLanes};

use super::lanes::{Lane, LightLanes, V3};
use crate::math::{pow_by_squaring, Color, Vec3};
use crate::scene::light::Light;
use std::f32::consts::PI;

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

/// Surfaces over lanes ([`super::lanes`]): each lane's base colour, with the metalness and
/// roughness the lanes share (one material's constants, as the run shaders have them). What
/// [`brdf_lanes`], [`direct_lanes`] and [`indirect_lanes`] read; `PbrLanes<f32>` is one
/// [`PbrSurface`].
#[derive(Clone, Copy, Debug)]
pub struct PbrLanes<L> {
    pub base: V3<L>,
    /// Metalness, clamped to [0, 1].
    pub metallic: f32,
    pub roughness: f32,
    /// [`PbrSurface::alpha`].
    pub alpha: f32,
}

impl<L: Lane> PbrLanes<L> {
    /// Base colours `base` with metalness and roughness as a [`PbrSurface`] takes them.
    #[inline(always)]
    pub fn new(base: V3<L>, metallic: f32, roughness: f32) -> Self {
        let s = PbrSurface {
            base: Vec3::ZERO,
            metallic,
            roughness,
        };
        PbrLanes {
            base,
            metallic: metallic.clamp(0.0, 1.0),
            roughness,
            alpha: s.alpha(),
        }
    }

    /// [`PbrSurface::f0`]: mix(0.04, base, metallic).
    #[inline(always)]
    fn f0(&self) -> V3<L> {
        let m = self.metallic;
        V3::splat(Vec3::splat(DIELECTRIC_F0 * (1.0 - m))) + self.base.scale(L::splat(m))
    }

    /// [`PbrSurface::diffuse_color`]: (1 − metallic)·base.
    #[inline(always)]
    fn diffuse_color(&self) -> V3<L> {
        self.base.scale(L::splat(1.0 - self.metallic))
    }
}

impl PbrLanes<f32> {
    /// One surface.
    #[inline(always)]
    pub fn of(s: &PbrSurface) -> Self {
        PbrLanes::new(V3::splat(s.base), s.metallic, s.roughness)
    }
}

/// The GGX (Trowbridge-Reitz) distribution D at n·h.
#[inline]
pub fn distribution(n_h: f32, alpha: f32) -> f32 {
    distribution_lanes(n_h, alpha)
}

/// [`distribution`] in lanes.
#[inline(always)]
fn distribution_lanes<L: Lane>(n_h: L, alpha: f32) -> L {
    let a2 = alpha * alpha;
    let d = n_h * n_h * L::splat(a2 - 1.0) + L::splat(1.0);
    L::select(
        n_h.le(L::splat(0.0)),
        L::splat(0.0),
        L::splat(a2) / (L::splat(PI) * d * d),
    )
}

/// The visibility ν = G/(4|n·l||n·v|) of the height-correlated Smith masking-shadowing
/// function (both χ⁺ factors hold whenever h is defined, since h·l = h·v = |l + v|/2).
#[inline]
pub fn visibility(n_l: f32, n_v: f32, alpha: f32) -> f32 {
    visibility_lanes(n_l, n_v, alpha)
}

/// [`visibility`] in lanes.
#[inline(always)]
fn visibility_lanes<L: Lane>(n_l: L, n_v: L, alpha: f32) -> L {
    let a2 = L::splat(alpha * alpha);
    let b = L::splat(1.0 - alpha * alpha);
    let (nl, nv) = (n_l.abs(), n_v.abs());
    let d = nv * (a2 + b * nl * nl).sqrt() + nl * (a2 + b * nv * nv).sqrt();
    L::select(d.gt(L::splat(0.0)), L::splat(0.5) / d, L::splat(0.0))
}

/// The BRDF f(l, v) for unit normal n, unit vector v toward the eye and unit vector l toward
/// the light (per colour channel, without the cosine factor).
#[inline]
pub fn brdf(s: &PbrSurface, n: Vec3, v: Vec3, l: Vec3) -> Color {
    brdf_lanes(&PbrLanes::of(s), V3::splat(n), V3::splat(v), V3::splat(l)).vec3()
}

/// [`brdf`] in lanes.
#[inline(always)]
pub fn brdf_lanes<L: Lane>(s: &PbrLanes<L>, n: V3<L>, v: V3<L>, l: V3<L>) -> V3<L> {
    let zero = V3::splat(Vec3::ZERO);
    // h is undefined where l = −v: no reflection there.
    let (h, undefined) = (l + v).normalize_or(zero);
    let one = L::splat(1.0);
    let w = pow_by_squaring(one, (one - v.dot(h).abs()).clamp(0.0, 1.0), 5);
    let specular =
        distribution_lanes(n.dot(h), s.alpha) * visibility_lanes(n.dot(l), n.dot(v), s.alpha);
    let fd = L::splat(DIELECTRIC_F0) + L::splat(1.0 - DIELECTRIC_F0) * w;
    let spec3 = V3 {
        x: specular,
        y: specular,
        z: specular,
    };
    // mix(a, b, t) as glam's lerp computes it: a(1 − t) + bt.
    let dielectric = s.base.scale(L::splat(1.0 / PI)).scale(one - fd) + spec3.scale(fd);
    let metal = (s.base + (V3::splat(Vec3::ONE) - s.base).scale(w)).scale(specular);
    let m = s.metallic;
    let f = dielectric.scale(L::splat(1.0 - m)) + metal.scale(L::splat(m));
    V3::select(undefined, zero, f)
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

/// [`direct`] over lanes with the lights of a scene: at points p, for the lanes of `live`,
/// light k scaled by `visibility(k, l)` where that gives a visibility (a shadow map's answer;
/// asked only where the light reaches the lanes from above the surface).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn direct_lanes<L: LightLanes>(
    s: &PbrLanes<L>,
    n: V3<L>,
    v: V3<L>,
    p: V3<L>,
    lights: &[Light],
    live: L::Mask,
    visibility: impl Fn(usize, V3<L>) -> Option<L>,
) -> V3<L> {
    let zero = L::splat(0.0);
    let mut sum = V3::splat(Vec3::ZERO);
    for (k, light) in lights.iter().enumerate() {
        let (l, c, on) = L::light_at(light, p, live);
        if L::none(on) {
            continue;
        }
        let n_l = n.dot(l);
        let mut on = on & !n_l.le(zero);
        if L::none(on) {
            continue;
        }
        let mut c = c;
        if let Some(vis) = visibility(k, l) {
            on = on & !vis.le(zero);
            if L::none(on) {
                continue;
            }
            c = c.scale(vis);
        }
        let f = brdf_lanes(s, n, v, l);
        sum = V3::select(on, sum + (f * c).scale(L::splat(PI) * n_l), sum);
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
    indirect_lanes(
        &PbrLanes::of(s),
        n_v,
        V3::splat(irradiance),
        V3::splat(prefiltered),
    )
    .vec3()
}

/// [`indirect`] in lanes (the tables read lane by lane).
#[inline(always)]
pub fn indirect_lanes<L: SplitSumLanes>(
    s: &PbrLanes<L>,
    n_v: L,
    irradiance: V3<L>,
    prefiltered: V3<L>,
) -> V3<L> {
    let t = split_sum();
    let [a, b, w] = L::split_sum_at(t, n_v, s.roughness);
    let fd = L::splat(DIELECTRIC_F0) + L::splat(1.0 - DIELECTRIC_F0) * w;
    let diffuse =
        (s.diffuse_color().scale(L::splat(1.0) - fd) * irradiance).scale(L::splat(1.0 / PI));
    diffuse + prefiltered * (s.f0().scale(a) + V3 { x: b, y: b, z: b })
}

/// The perceptual roughness whose GGX lobe matches a Blinn-Phong exponent p, inverting the
/// match [`crate::scene::material::roughness_to_exponent`] makes (p = 2/α² − 2 with α = r², so
/// r = (2/(p + 2))^¼): what a Phong material shaded with the glTF BRDF uses.
#[inline]
pub fn exponent_to_roughness(p: f32) -> f32 {
    (2.0 / (p.max(0.0) + 2.0)).sqrt().sqrt().clamp(0.0, 1.0)
}
