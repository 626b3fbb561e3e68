//! Shading, written once for every backend. A backend that finds a surface fills a
//! [`SurfacePoint`]; [`shade`] turns it, its material and the lights into a colour. Below
//! that: the shading models of §10.2 (given the unit normal n, the unit vector e toward the
//! eye and the lights, the light terms, combined with the material's colours by Eq. 10.9),
//! the texture applications of §11.4 ([`maps`]) and the shading modes ([`model`]).

use crate::math::{Color, Vec3};
use crate::scene::light::Light;

pub mod lanes;
pub mod maps;
mod material;
pub mod model;
pub mod pbr;
mod surface;

pub use material::{shade, vertex_light};
pub use model::{NormalMode, ShadingModel};
pub use surface::{
    EnvironmentOnly, EnvironmentQuery, Lighting, ShadowQuery, SurfaceNeeds, SurfacePoint,
    Unshadowed, UvSet,
};

use lanes::V3;

/// The two light factors of Eq. 10.9, c = c_r·diffuse + c_p·specular:
/// diffuse = c_a + Σ c_l max(0, n·l) and specular = Σ c_l (highlight)^p.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LightTerms {
    pub diffuse: Color,
    pub specular: Color,
}

/// Phong's reflected vector r = −l + 2(l·n)n (Eq. 10.6).
#[inline]
pub fn reflect(l: Vec3, n: Vec3) -> Vec3 {
    -l + 2.0 * l.dot(n) * n
}

/// Blinn-Phong's half vector h = (e + l)/‖e + l‖ (the text's Figure 10.8); when e = −l it is
/// undefined and we return n's perpendicular-free choice 0 (no highlight).
#[inline]
pub fn half_vector(e: Vec3, l: Vec3) -> Vec3 {
    (e + l).normalize_or_zero()
}

/// The light terms at point p with unit normal n and unit eye vector e.
///
/// - Lambert: diffuse only.
/// - Phong: highlight c_l max(0, e·r)^p (Eq. 10.5).
/// - Blinn-Phong: highlight c_l max(0, h·n)^p (Eq. 10.7; the max only guards the power against
///   a negative base, which Eq. 10.7 avoids for eye and light above the surface). As in
///   Eq. 10.9, the highlight is not gated by n·l.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn light_terms(
    model: ShadingModel,
    n: Vec3,
    p: Vec3,
    e: Vec3,
    lights: &[Light],
    ambient: Color,
    shininess: f32,
    bands: u32,
) -> LightTerms {
    light_terms_shadowed(model, n, p, e, lights, ambient, shininess, bands, |_, _| {
        1.0
    })
}

/// [`light_terms`] with each light's colour scaled by its visibility at p, `visibility(k, l)`
/// for light k with unit vector l toward it (1: lit, 0: in shadow; a shadow map's answer). As
/// in the peer's convention, the visibility scales both the diffuse and the highlight term of
/// that light, and never the ambient term.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn light_terms_shadowed(
    model: ShadingModel,
    n: Vec3,
    p: Vec3,
    e: Vec3,
    lights: &[Light],
    ambient: Color,
    shininess: f32,
    bands: u32,
    visibility: impl Fn(usize, Vec3) -> f32,
) -> LightTerms {
    let (diffuse, specular) = lanes::light_terms_lanes::<f32>(
        model,
        V3::splat(n),
        V3::splat(p),
        V3::splat(e),
        lights,
        V3::splat(ambient),
        shininess,
        bands,
        true,
        |k, l| visibility(k, l.vec3()),
    );
    LightTerms {
        diffuse: diffuse.vec3(),
        specular: specular.vec3(),
    }
}

/// Cool-to-warm shading (§10.3.2): k_w = (1 + n·l)/2, c = k_w c_warm + (1 − k_w) c_cool, with l
/// toward the first light (or straight up without one).
#[inline]
pub fn gooch(n: Vec3, p: Vec3, lights: &[Light], cool: Color, warm: Color) -> Color {
    let l = lights.first().map(|li| li.at(p).0).unwrap_or(Vec3::Y);
    let kw = (1.0 + n.dot(l)) / 2.0;
    warm * kw + cool * (1.0 - kw)
}

/// Toon shading's diffuse quantiser: n·l ∈ [0, 1] onto `bands` evenly spaced levels from 0 to 1.
#[inline]
pub fn toon_band(x: f32, bands: u32) -> f32 {
    let b = bands.max(2) as f32;
    ((x.clamp(0.0, 1.0) * b).floor().min(b - 1.0)) / (b - 1.0)
}

/// Eq. 10.9: c = c_r·diffuse + c_p·specular, or c_r for unlit surfaces.
#[inline]
pub fn combine(model: ShadingModel, c_r: Color, c_p: Color, t: &LightTerms) -> Color {
    match model {
        ShadingModel::Unlit => c_r,
        _ => lanes::combine_lanes(
            V3::splat(c_r),
            V3::splat(c_p),
            V3::splat(t.diffuse),
            V3::splat(t.specular),
        )
        .vec3(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sun(dir_to_light: Vec3) -> Light {
        Light::directional(-dir_to_light, Vec3::ONE, 1.0)
    }

    #[test]
    fn reflection_is_mirror_about_n() {
        let l = Vec3::new(1.0, 1.0, 0.0).normalize();
        let r = reflect(l, Vec3::Y);
        assert!((r - Vec3::new(-1.0, 1.0, 0.0).normalize()).length() < 1e-6);
    }

    #[test]
    fn lambert_is_cosine_law() {
        let l = Vec3::new(0.0, 0.5, 3f32.sqrt() / 2.0); // 60° from n = Y
        let t = light_terms(
            ShadingModel::Lambert,
            Vec3::Y,
            Vec3::ZERO,
            Vec3::Y,
            &[sun(l)],
            Vec3::ZERO,
            1.0,
            3,
        );
        assert!((t.diffuse.x - 0.5).abs() < 1e-6);
        assert_eq!(t.specular, Vec3::ZERO);
    }

    #[test]
    fn highlights_peak_at_the_mirror_direction() {
        let l = Vec3::new(1.0, 1.0, 0.0).normalize();
        let e = Vec3::new(-1.0, 1.0, 0.0).normalize();
        for model in [ShadingModel::Phong, ShadingModel::BlinnPhong] {
            let t = light_terms(
                model,
                Vec3::Y,
                Vec3::ZERO,
                e,
                &[sun(l)],
                Vec3::ZERO,
                50.0,
                3,
            );
            assert!((t.specular.x - 1.0).abs() < 1e-5, "{model}");
            let off = Vec3::new(-0.8, 1.0, 0.3).normalize();
            let t2 = light_terms(
                model,
                Vec3::Y,
                Vec3::ZERO,
                off,
                &[sun(l)],
                Vec3::ZERO,
                50.0,
                3,
            );
            assert!(t2.specular.x < 0.5, "{model}");
        }
    }

    #[test]
    fn blinn_angle_is_half_the_phong_angle() {
        // With e at angle σ from r, the Phong base is cos σ and the Blinn base is cos(σ/2) for
        // vectors in the plane of incidence.
        let l = Vec3::new(0.0, 1.0, 0.0);
        let sigma = 0.3f32;
        let e = Vec3::new(sigma.sin(), sigma.cos(), 0.0);
        let p = light_terms(
            ShadingModel::Phong,
            Vec3::Y,
            Vec3::ZERO,
            e,
            &[sun(l)],
            Vec3::ZERO,
            1.0,
            3,
        );
        let b = light_terms(
            ShadingModel::BlinnPhong,
            Vec3::Y,
            Vec3::ZERO,
            e,
            &[sun(l)],
            Vec3::ZERO,
            1.0,
            3,
        );
        assert!((p.specular.x - sigma.cos()).abs() < 1e-5);
        assert!((b.specular.x - (sigma / 2.0).cos()).abs() < 1e-5);
    }

    #[test]
    fn gooch_blends_cool_to_warm() {
        let (cool, warm) = (Vec3::new(0.4, 0.4, 0.7), Vec3::new(0.8, 0.6, 0.6));
        let l = [sun(Vec3::Y)];
        assert!((gooch(Vec3::Y, Vec3::ZERO, &l, cool, warm) - warm).length() < 1e-6);
        assert!((gooch(-Vec3::Y, Vec3::ZERO, &l, cool, warm) - cool).length() < 1e-6);
        assert!((gooch(Vec3::X, Vec3::ZERO, &l, cool, warm) - (cool + warm) / 2.0).length() < 1e-6);
    }

    #[test]
    fn toon_bands() {
        assert_eq!(toon_band(0.1, 3), 0.0);
        assert_eq!(toon_band(0.5, 3), 0.5);
        assert_eq!(toon_band(0.9, 3), 1.0);
        assert_eq!(toon_band(1.0, 3), 1.0);
        assert_eq!(toon_band(0.74, 4), 2.0 / 3.0);
    }

    #[test]
    fn eq_10_9_combination() {
        let t = LightTerms {
            diffuse: Vec3::splat(0.5),
            specular: Vec3::splat(0.25),
        };
        let c = combine(
            ShadingModel::BlinnPhong,
            Vec3::new(1.0, 0.5, 0.0),
            Vec3::splat(0.4),
            &t,
        );
        assert!((c - Vec3::new(0.6, 0.35, 0.1)).length() < 1e-6);
        assert_eq!(
            combine(ShadingModel::Unlit, Vec3::X, Vec3::ONE, &t),
            Vec3::X
        );
    }
}
