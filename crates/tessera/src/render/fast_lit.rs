//! The lit run shader: Lambert, Phong or Blinn-Phong (§10.2) with per-pixel normals, shading
//! eight samples of a run side by side. The lighting is the general path's own code
//! instantiated for eight lanes ([`crate::shading::lanes`]: [`facing_normal`],
//! [`light_terms_lanes`]); the fragment weights repeat [`super::Fragment`]'s arithmetic lane by
//! lane, so the two paths agree bit for bit. What does not vectorise is done lane by lane: the
//! barycentrics (integer edge functions through f64), shadow-map lookups of point lights and
//! Poisson kernels, point and spot lights, non-integer exponents.

use super::fragment::geometric_normal;
use super::{NormalMode, ShadeCtx};
use crate::math::{Color, Mat3};
use crate::raster::setup::SetupTri;
use crate::raster::vertex::{var, ClipVertex};
use crate::scene::{DrawList, Instance, Material, ShadingModel};
use crate::shading::lanes::{combine_lanes, facing_normal, light_terms_lanes, LightLanes, LIVE};

/// Eight 3-vectors, one per lane.
type V3 = crate::shading::lanes::V3<f32x8>;
use crate::texture::lanes::{PointSampler, Points8, F8, LANES};
use crate::texture::TexCoordFn;
use std::ops::{Add, Neg, Sub};
use wide::f32x8;

/// A vertex attribute (3 components at `at`) of the triangle's three vertices, each splat.
#[inline(always)]
fn corners3(v: [&ClipVertex; 3], at: usize) -> [V3; 3] {
    let c = |k: usize| V3::splat(v[k].get3(at));
    [c(0), c(1), c(2)]
}

/// `Fragment::interp3`: w₀a₀ + w₁a₁ + w₂a₂ per component.
#[inline(always)]
fn interp3(w: &[f32x8; 3], a: &[V3; 3]) -> V3 {
    V3 {
        x: w[0] * a[0].x + w[1] * a[1].x + w[2] * a[2].x,
        y: w[0] * a[0].y + w[1] * a[1].y + w[2] * a[2].y,
        z: w[0] * a[0].z + w[1] * a[1].z + w[2] * a[2].z,
    }
}

/// The same for one component whose corner values are `a`.
#[inline(always)]
fn interp1(w: &[f32x8; 3], a: [f32; 3]) -> f32x8 {
    w[0] * f32x8::splat(a[0]) + w[1] * f32x8::splat(a[1]) + w[2] * f32x8::splat(a[2])
}

/// The run shader for lit surfaces: Lambert, Phong or Blinn-Phong with per-pixel (Phong),
/// Gouraud or flat normals, colour from a constant or one flat texture through UV set 0, any
/// lights and shadow maps, no other maps, no vertex colours, no environment.
pub(crate) struct FastLit<'a> {
    tex: Option<PointSampler<'a>>,
    /// The material as the frame resolved it.
    mat: &'a Material,
    model: ShadingModel,
    normals: NormalMode,
}

impl<'a> FastLit<'a> {
    pub(crate) fn for_instance(inst: &'a Instance, m: &'a Material, dl: &DrawList) -> Option<Self> {
        let model = m.model;
        let lit = matches!(
            model,
            ShadingModel::Lambert | ShadingModel::Phong | ShadingModel::BlinnPhong
        );
        let normals = m.normals.unwrap_or_default();
        let simple = lit
            && (normals != NormalMode::Phong || inst.mesh.normals.is_some())
            && inst.mesh.colors.is_none()
            && dl.environment.is_none()
            && m.base_color_procedural.is_none()
            && m.specular_map.is_none()
            && m.shininess_map.is_none()
            && m.metallic_roughness.is_none()
            && m.occlusion_map.is_none()
            && m.emission_map.is_none()
            && m.normal_map.is_none()
            && m.bump_map.is_none();
        if !simple {
            return None;
        }
        let tex = match &m.base_color_texture {
            None => None,
            Some(tb) => {
                if !(matches!(tb.coords, TexCoordFn::Uv(0))
                    && tb.transform == Mat3::IDENTITY
                    && !inst.mesh.uvs.is_empty())
                {
                    return None;
                }
                Some(PointSampler::new(tb.sampler, tb.flat()?))
            }
        };
        Some(FastLit {
            tex,
            mat: m,
            model,
            normals,
        })
    }

    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub(crate) fn shade_run(
        &self,
        ctx: &ShadeCtx,
        tri: &SetupTri,
        sy: i32,
        sx0: i32,
        sx1: i32,
        out: &mut [Color],
        texels: &mut u64,
    ) {
        debug_assert_eq!(out.len(), (sx1 - sx0).max(0) as usize);
        let mat = self.mat;
        let sp = f32x8::splat;
        let v = tri.v.map(|i| &ctx.pool[i as usize]);
        // Constant over the triangle: its plane's normal, the barycentrics' steps, the
        // corner attributes.
        let g = geometric_normal(v);
        let gv = V3::splat(g);
        let iw = tri.inv_w;
        let (dlx, dly) = tri.barycentric_steps();
        let dqx = dlx[0] * iw[0] + dlx[1] * iw[1] + dlx[2] * iw[2];
        let dqy = dly[0] * iw[0] + dly[1] * iw[1] + dly[2] * iw[2];
        let pos = corners3(v, var::POS);
        let nrm = corners3(v, var::NORMAL);
        let (vertex_diffuse, vertex_specular) =
            (corners3(v, var::DIFFUSE), corners3(v, var::SPECULAR));
        let uv = |c: usize| [v[0].var[c], v[1].var[c], v[2].var[c]];
        let (uc, vc) = (uv(var::UV0), uv(var::UV0 + 1));
        let view = ctx.view;
        let back = V3::splat(-view.forward);
        let eye = V3::splat(view.eye);
        let c_p_const = V3::splat(mat.specular);
        let base = mat.base_color;
        let emission = V3::splat(mat.emission);
        let ambient = V3::splat(ctx.s.ambient);
        let e0 = tri.edges_at(sx0, sy);
        let (edx, _) = tri.edge_steps();
        // Where |e₀| + i·|∂e/∂x| stays below 2^52 over the run (and its last chunk's spare
        // lanes), every term and sum of e₀ + i·∂e/∂x is an integer a double holds exactly, so
        // the barycentrics can be stepped in f64 lanes and equal `SetupTri::barycentrics` bit
        // for bit; otherwise (huge triangles) they are taken lane by lane through it.
        let last = (out.len().div_ceil(LANES) * LANES) as i64;
        let exact = (0..3).all(|k| {
            const LIM: i64 = 1 << 52;
            edx[k]
                .checked_abs()
                .and_then(|d| d.checked_mul(last))
                .and_then(|d| d.checked_add(e0[k].checked_abs()?))
                .is_some_and(|m| m < LIM)
        });
        let inv = wide::f64x4::splat(tri.inv_area);
        let (lo, hi) = (
            wide::f64x4::from([0.0, 1.0, 2.0, 3.0]),
            wide::f64x4::from([4.0, 5.0, 6.0, 7.0]),
        );
        let mut rgba = [[0f32; LANES]; 4];
        for (chunk, out) in out.chunks_mut(LANES).enumerate() {
            let n = out.len();
            let first = (chunk * LANES) as i64;
            // Screen-space barycentrics, as `SetupTri::barycentrics` of the edge functions
            // (exact integers, stepped along the row).
            let mut lam: [F8; 3] = [[0.0; LANES]; 3];
            if exact {
                for k in 0..3 {
                    let at = wide::f64x4::splat((e0[k] + first * edx[k]) as f64);
                    let d = wide::f64x4::splat(edx[k] as f64);
                    let (a, b) = (
                        ((at + lo * d) * inv).to_array(),
                        ((at + hi * d) * inv).to_array(),
                    );
                    for l in 0..4 {
                        (lam[k][l], lam[k][l + 4]) = (a[l] as f32, b[l] as f32);
                    }
                }
            } else {
                for (l, i) in (first..first + LANES as i64).enumerate() {
                    let e = [e0[0] + i * edx[0], e0[1] + i * edx[1], e0[2] + i * edx[2]];
                    [lam[0][l], lam[1][l], lam[2][l]] = tri.barycentrics(&e);
                }
            }
            let lam = [
                f32x8::from(lam[0]),
                f32x8::from(lam[1]),
                f32x8::from(lam[2]),
            ];
            // `Fragment::with_derivatives`: perspective-correct weights b_k and their steps.
            let q = lam[0] * sp(iw[0]) + lam[1] * sp(iw[1]) + lam[2] * sp(iw[2]);
            let inv_q = sp(1.0) / q;
            let w = [
                lam[0] * sp(iw[0]) * inv_q,
                lam[1] * sp(iw[1]) * inv_q,
                lam[2] * sp(iw[2]) * inv_q,
            ];
            if let Some(tex) = &self.tex {
                let dw = |d: &[f32; 3], dq: f32| {
                    [0, 1, 2].map(|k| (sp(d[k] * iw[k]) - w[k] * sp(dq)) * inv_q)
                };
                let (dwx, dwy) = (dw(&dlx, dqx), dw(&dly, dqy));
                let pts = Points8 {
                    u: interp1(&w, uc).to_array(),
                    v: interp1(&w, vc).to_array(),
                    dudx: interp1(&dwx, uc).to_array(),
                    dvdx: interp1(&dwx, vc).to_array(),
                    dudy: interp1(&dwy, uc).to_array(),
                    dvdy: interp1(&dwy, vc).to_array(),
                };
                tex.sample_rgb(&pts, n, &mut rgba, texels);
            }
            let c_r = match &self.tex {
                Some(_) => V3 {
                    x: sp(base.x) * f32x8::from(rgba[0]),
                    y: sp(base.y) * f32x8::from(rgba[1]),
                    z: sp(base.z) * f32x8::from(rgba[2]),
                },
                None => V3::splat(base.truncate()),
            };
            let c_p = if mat.metal { c_r } else { c_p_const };
            let p = interp3(&w, &pos);
            let e = if view.orthographic {
                back
            } else {
                eye.sub(p).normalize_or(back).0
            };
            let (diffuse, specular) = if self.normals == NormalMode::Gouraud {
                // The light terms lit at the vertices, interpolated; shadowed by the mean
                // visibility of the shadowed lights (`shading::shade`'s Gouraud case).
                let (mut diffuse, mut specular) =
                    (interp3(&w, &vertex_diffuse), interp3(&w, &vertex_specular));
                let (mut sum, mut count) = (f32x8::splat(0.0), 0);
                for (k, light) in ctx.dl.lights.iter().enumerate() {
                    if let Some(m) = ctx.shadows.get(k) {
                        let (l, _, _) = f32x8::light_at(light, p, LIVE[n]);
                        sum += m.visibility_lanes(&[p.x, p.y, p.z], g, &[l.x, l.y, l.z]);
                        count += 1;
                    }
                }
                if count > 0 {
                    let vis = sum / f32x8::splat(count as f32);
                    diffuse = ambient.add(diffuse.sub(ambient).scale(vis));
                    specular = specular.scale(vis);
                }
                (diffuse, specular)
            } else {
                // The shading normal, turned toward the eye (`shading::shade`'s, in lanes).
                let flat = self.normals == NormalMode::Flat;
                let (n0, flip) = facing_normal(gv, interp3(&w, &nrm), e, flat);
                let nv = V3::select(flip, n0.neg(), n0);
                light_terms_lanes(
                    self.model,
                    nv,
                    p,
                    e,
                    &ctx.dl.lights,
                    ambient,
                    mat.shininess,
                    mat.bands,
                    LIVE[n],
                    |k, l| match ctx.shadows.get(k) {
                        Some(m) => m.visibility_lanes(&[p.x, p.y, p.z], g, &[l.x, l.y, l.z]),
                        None => f32x8::splat(1.0),
                    },
                )
            };
            let c = combine_lanes(c_r, c_p, diffuse, specular) + emission;
            let (cx, cy, cz) = (c.x.as_array(), c.y.as_array(), c.z.as_array());
            for (l, o) in out.iter_mut().enumerate() {
                *o = Color::new(cx[l], cy[l], cz[l]);
            }
        }
    }
}
