//! Material evaluation: a surface point, its material and the light → the colour the viewer
//! sees. Written once for every backend: the parameters of §11.4.1 read from maps, the normal
//! perturbed by normal and bump maps (§11.4.2), the shading model (§10.2, §10.3.2), shadows
//! through a [`ShadowQuery`], environment light and reflection (§11.4.5).

use super::lanes::{facing_normal, V3};
use super::maps::{
    apply_bump, apply_normal_map, eval_param, procedural_point, sample_binding, scalar,
};
use super::pbr::{self, PbrLanes, PbrSurface};
use super::{
    combine, gooch, light_terms_shadowed, reflect, EnvironmentQuery, LightTerms, Lighting,
    NormalMode, ShadingModel, ShadowQuery, SurfacePoint,
};
use crate::math::{Color, Vec3};
use crate::scene::material::{
    metallic_roughness_to_phong, roughness_to_exponent, ShininessMapping,
};

/// The colour of surface point `sp` under `lighting`; `texels` counts the texels read.
#[inline(always)]
pub fn shade<S: ShadowQuery, R: EnvironmentQuery>(
    sp: &SurfacePoint,
    lighting: &Lighting<S, R>,
    texels: &mut u64,
) -> Color {
    let mat = sp.material;
    let model = mat.model;

    // Vertex colours, when the mesh has them.
    let mut base = match sp.color {
        Some(c) => mat.base_color * c,
        None => mat.base_color,
    };
    if let Some(tb) = &mat.base_color_texture {
        base *= sample_binding(tb, sp, texels);
    }
    if let Some(pb) = &mat.base_color_procedural {
        base *= pb.texture.eval(procedural_point(pb, sp)).extend(1.0);
    }
    // Shading parameters (§11.4.1): constants, or read from maps. glTF's metalness and
    // roughness are factors times the blue and green channels of their texture.
    let mut c_r = base.truncate();
    let metallic_roughness = mat.metallic_roughness.as_ref().map(|mr| match &mr.texture {
        Some(tb) => {
            let t = sample_binding(tb, sp, texels);
            (mr.metallic * t.z, mr.roughness * t.y)
        }
        None => (mr.metallic, mr.roughness),
    });
    let mut c_p = if mat.metal { c_r } else { mat.specular };
    let mut shininess = mat.shininess;
    if let (Some((m, r)), false) = (metallic_roughness, model == ShadingModel::Pbr) {
        (c_r, c_p, shininess) = metallic_roughness_to_phong(c_r, m, r);
    }
    if let Some(pm) = &mat.specular_map {
        c_p *= eval_param(pm, sp, texels).truncate();
    }
    if let Some((pm, mapping)) = &mat.shininess_map {
        let x = scalar(eval_param(pm, sp, texels)).clamp(0.0, 1.0);
        shininess = match *mapping {
            ShininessMapping::Range { lo, hi } => lo * (hi / lo).powf(x),
            ShininessMapping::Roughness { factor } => roughness_to_exponent(factor * x),
        };
    }
    let emission = match &mat.emission_map {
        Some(pm) => mat.emission * eval_param(pm, sp, texels).truncate(),
        None => mat.emission,
    };
    if model == ShadingModel::Unlit {
        return c_r + emission;
    }
    let occlusion = match &mat.occlusion_map {
        Some((pm, strength)) => {
            let ao = scalar(eval_param(pm, sp, texels));
            1.0 + strength * (ao - 1.0)
        }
        None => 1.0,
    };
    let ambient = lighting.ambient * occlusion;
    let p = sp.p;
    let g = sp.geometric_normal;
    let shadows = lighting.shadows;
    let normals = mat.normals.unwrap_or_default();
    if let (Some(mut t), true) = (sp.vertex_light, normals == NormalMode::Gouraud) {
        // Shadows with Gouraud shading: the interpolated lit part (everything but the ambient
        // term) scaled by the mean visibility of the shadowed lights at the point (exact with
        // one light).
        let (sum, count) =
            lighting
                .lights
                .iter()
                .enumerate()
                .fold((0.0, 0), |(sum, count), (k, light)| {
                    if shadows.casts_shadows(k) {
                        (sum + shadows.visibility(k, p, g, light.at(p).0), count + 1)
                    } else {
                        (sum, count)
                    }
                });
        if count > 0 {
            let vis = sum / count as f32;
            t.diffuse = lighting.ambient + (t.diffuse - lighting.ambient) * vis;
            t.specular *= vis;
        }
        return combine(model, c_r, c_p, &t) + emission;
    }
    let e = sp.e;
    // The normal on the side the vertex normals face (or the plane normal), and whether the
    // eye sees the other side: two-sided lighting flips it toward the eye afterwards.
    let (n0, flip) = facing_normal(
        V3::splat(g),
        V3::splat(sp.normal),
        V3::splat(e),
        normals == NormalMode::Flat,
    );
    // Normal and bump maps (§11.4.2) perturb the normal in its own frame, before the flip.
    let mut n0 = n0.vec3();
    if let Some(nm) = &mat.normal_map {
        n0 = apply_normal_map(nm, n0, sp, texels);
    }
    if let Some(bm) = &mat.bump_map {
        n0 = apply_bump(bm, n0, sp, texels);
    }
    let n = if flip { -n0 } else { n0 };
    if model == ShadingModel::Pbr {
        // A Phong material shaded with the glTF BRDF: metal or not, roughness from its exponent.
        let (metallic, roughness) = metallic_roughness.unwrap_or_else(|| {
            (
                f32::from(u8::from(mat.metal)),
                pbr::exponent_to_roughness(shininess),
            )
        });
        let surface = PbrSurface {
            base: c_r,
            metallic,
            roughness,
        };
        return shade_pbr(sp, lighting, &surface, n, occlusion, texels) + emission;
    }
    if model == ShadingModel::Gooch {
        return gooch(
            n,
            p,
            lighting.lights,
            mat.cool + c_r * mat.gooch_alpha,
            mat.warm + c_r * mat.gooch_beta,
        ) + emission;
    }
    let mut t = light_terms_shadowed(
        model,
        n,
        p,
        e,
        lighting.lights,
        ambient,
        shininess,
        mat.bands,
        |k, l| {
            if shadows.casts_shadows(k) {
                shadows.visibility(k, p, g, l)
            } else {
                1.0
            }
        },
    );
    let mut c = emission;
    let env = lighting.environment;
    // Diffuse light from the whole environment: Lambert's E(n)/π (a uniform environment of
    // radiance L adds L, like an ambient term of L).
    if let Some(env) = env.filter(|e| e.diffuse) {
        let e_n = lighting
            .environment_query
            .irradiance(sp, n)
            .unwrap_or_else(|| env.irradiance(n));
        t.diffuse += e_n * std::f32::consts::FRAC_1_PI;
    }
    // Mirror reflection (§11.4.5): c += k_m · L(r), r the view direction mirrored about n.
    // L is the reflected ray's light where the backend traces it, else the environment's
    // (reflection mapping), filtered over the footprint of r (or blurred to the lobe of p).
    if mat.reflectivity != Vec3::ZERO && (env.is_some() || lighting.environment_query.traces()) {
        let r = reflect(e, n);
        let light = if mat.glossy_reflection {
            env.map(|env| env.glossy(r, shininess, texels))
        } else {
            let (drx, dry) = reflection_derivatives(sp, n, flip);
            lighting
                .environment_query
                .reflected(sp, r, drx, dry, texels)
                .or_else(|| env.map(|env| env.lookup(r, drx, dry, texels)))
        };
        if let Some(light) = light {
            c += mat.reflectivity * light;
        }
    }
    combine(model, c_r, c_p, &t) + c
}

/// The glTF BRDF at `sp` with shading normal n: the lights (each through its shadow query),
/// then the light from all directions, scaled by the occlusion: the ambient term as a uniform
/// environment of that radiance, and the environment (its SH irradiance for the diffuse lobe,
/// its lookup around the mirror direction widened to the lobe for the specular one).
fn shade_pbr<S: ShadowQuery, R: EnvironmentQuery>(
    sp: &SurfacePoint,
    lighting: &Lighting<S, R>,
    surface: &PbrSurface,
    n: Vec3,
    occlusion: f32,
    texels: &mut u64,
) -> Color {
    let (p, g, e) = (sp.p, sp.geometric_normal, sp.e);
    let shadows = lighting.shadows;
    let direct = pbr::direct_lanes(
        &PbrLanes::of(surface),
        V3::splat(n),
        V3::splat(e),
        V3::splat(p),
        lighting.lights,
        true,
        |k, l| {
            shadows
                .casts_shadows(k)
                .then(|| shadows.visibility(k, p, g, l.vec3()))
        },
    )
    .vec3();
    let mut irradiance = lighting.ambient * std::f32::consts::PI;
    let mut prefiltered = lighting.ambient;
    if let Some(env) = lighting.environment {
        if env.diffuse {
            irradiance += lighting
                .environment_query
                .irradiance(sp, n)
                .unwrap_or_else(|| env.irradiance(n));
        }
        // The reflected-direction lobe is about twice as wide as the half-vector one that
        // roughness_to_exponent matches, so its exponent is a quarter of it.
        let lobe = (roughness_to_exponent(surface.roughness) / 4.0).max(1.0);
        prefiltered += env.glossy(reflect(e, n), lobe, texels);
    }
    direct + pbr::indirect(surface, n.dot(e), irradiance, prefiltered) * occlusion
}

/// Screen derivatives of the reflected view vector r = 2(e·n)n − e: with e and n changing
/// across the sample, dr = 2[(de·n + e·dn) n + (e·n) dn] − de, with dn the interpolated
/// normal's derivative projected off n and divided by its length (the derivative of the
/// renormalised normal), turned with n when two-sided lighting flipped it.
fn reflection_derivatives(sp: &SurfacePoint, n: Vec3, flip: bool) -> (Vec3, Vec3) {
    let e = sp.e;
    let len = sp.normal.length();
    let dn = |d: Vec3| {
        if len < 1e-12 {
            return Vec3::ZERO;
        }
        let d = (d - n * n.dot(d)) / len;
        if flip {
            -d
        } else {
            d
        }
    };
    let dr = |de: Vec3, dn: Vec3| 2.0 * ((de.dot(n) + e.dot(dn)) * n + e.dot(n) * dn) - de;
    (dr(sp.dedx, dn(sp.dndx)), dr(sp.dedy, dn(sp.dndy)))
}

/// Gouraud shading's vertex stage (§10.2.2): the light terms at a vertex with unit normal n,
/// for a material shaded with `model`, ignoring shadows (applied per sample).
#[inline]
pub fn vertex_light(
    mat: &crate::scene::Material,
    n: Vec3,
    p: Vec3,
    e: Vec3,
    lights: &[crate::scene::light::Light],
    ambient: Color,
) -> LightTerms {
    super::light_terms(
        mat.model,
        n,
        p,
        e,
        lights,
        ambient,
        mat.shininess,
        mat.bands,
    )
}
