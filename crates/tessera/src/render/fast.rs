//! Run shaders: the fragment path specialised for the commonest simple materials, shading a
//! run of samples of one triangle along a row at a time (see [`super::shade_tile`]).
//! Their texture is read up to eight samples at a time ([`PointSampler`]). Materials
//! outside these cases take the general per-sample path, [`super::shade_sample`]. The lit
//! shader interpolates exactly as the general path does (the two agree bit for bit); the unlit
//! one steps the perspective-correct interpolants along the run (the same formulas in another
//! order, so results differ by float rounding).

use super::fast_lit::{FastLit, TriCache};
use super::ShadeCtx;
use crate::math::{Color, Mat3, Vec4};
use crate::raster::setup::SetupTri;
use crate::scene::{DrawList, Instance, Material, ShadingModel};
use crate::texture::lanes::{PointSampler, Points8, F8, LANES};
use crate::texture::{Filter, TexCoordFn};
use wide::f32x8;

/// The specialised shader an instance's material allows.
pub(crate) enum RunShader<'a> {
    Unlit(FastUnlit<'a>),
    Lit(FastLit<'a>),
}

impl<'a> RunShader<'a> {
    /// The run shader for `inst`, whose material as the frame resolved it is `mat`.
    pub(crate) fn for_instance(
        inst: &'a Instance,
        mat: &'a Material,
        dl: &DrawList,
    ) -> Option<Self> {
        FastUnlit::for_instance(inst, mat)
            .map(RunShader::Unlit)
            .or_else(|| FastLit::for_instance(inst, mat, dl).map(RunShader::Lit))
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
        cache: &mut TriCache,
    ) {
        match self {
            RunShader::Unlit(u) => u.shade_run(ctx, tri, sy, sx0, sx1, out, texels, cache),
            RunShader::Lit(l) => l.shade_run(ctx, tri, sy, sx0, sx1, out, texels, cache),
        }
    }
}

/// What [`FastUnlit`] reads of a triangle besides the barycentrics at a run's start: 1/w_k,
/// u_k/w_k and v_k/w_k at the corners, and the steps of q, N_u and N_v along x, then y.
#[derive(Clone, Copy, Default)]
pub(crate) struct UnlitConsts {
    iw: [f32; 3],
    uk: [f32; 3],
    vk: [f32; 3],
    steps: [f32; 6],
}

impl UnlitConsts {
    #[inline]
    fn of(ctx: &ShadeCtx, tri: &SetupTri) -> UnlitConsts {
        let c = ctx.pool.corners(tri.v);
        let v = [c[0].uv0(), c[1].uv0(), c[2].uv0()];
        let (dlx, dly) = tri.barycentric_steps();
        let iw = tri.inv_w;
        let uk = [0, 1, 2].map(|k| iw[k] * v[k][0]);
        let vk = [0, 1, 2].map(|k| iw[k] * v[k][1]);
        let dot = |a: &[f32; 3], b: &[f32; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        UnlitConsts {
            iw,
            uk,
            vk,
            steps: [
                dot(&dlx, &iw),
                dot(&dlx, &uk),
                dot(&dlx, &vk),
                dot(&dly, &iw),
                dot(&dly, &uk),
                dot(&dly, &vk),
            ],
        }
    }
}

/// The run shader for the commonest simple surface: unlit, colour from one flat texture read
/// through UV set 0 (no texture transform, no vertex colours, no other maps). Along a run of
/// samples of one triangle on a row, the perspective-correct interpolants q = Σ λ_k/w_k and
/// N_a = Σ λ_k a_k/w_k are affine in x, so each sample costs one reciprocal: a = N_a/q, and the
/// Jacobian follows from the quotient rule, ∂a/∂x = (∂N_a/∂x − a ∂q/∂x)/q (the same formulas
/// as [`Fragment`], arranged for stepping).
pub(crate) struct FastUnlit<'a> {
    tex: PointSampler<'a>,
    /// The filter reads the footprint (a level of detail): else the derivatives are not
    /// computed.
    footprint: bool,
    base: Vec4,
    emission: Color,
}

impl<'a> FastUnlit<'a> {
    fn for_instance(inst: &'a Instance, m: &'a Material) -> Option<Self> {
        let model = m.model;
        let tb = m.base_color_texture.as_ref()?;
        let simple = model == ShadingModel::Unlit
            && inst.mesh.colors.is_none()
            && !inst.mesh.uvs.is_empty()
            && matches!(tb.coords, TexCoordFn::Uv(0))
            && tb.transform == Mat3::IDENTITY
            && m.base_color_procedural.is_none()
            && m.specular_map.is_none()
            && m.shininess_map.is_none()
            && m.metallic_roughness.is_none()
            && m.emission_map.is_none();
        if !simple {
            return None;
        }
        let sampler = tb.sampler;
        Some(FastUnlit {
            tex: PointSampler::new(sampler, tb.flat()?),
            footprint: !matches!(sampler.filter, Filter::Nearest | Filter::Bilinear),
            base: m.base_color,
            emission: m.emission,
        })
    }

    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn shade_run(
        &self,
        ctx: &ShadeCtx,
        tri: &SetupTri,
        sy: i32,
        sx0: i32,
        sx1: i32,
        out: &mut [Color],
        texels: &mut u64,
        cache: &mut TriCache,
    ) {
        let dot = |a: &[f32; 3], b: &[f32; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let c = *cache.unlit(tri, || UnlitConsts::of(ctx, tri));
        let UnlitConsts { iw, uk, vk, .. } = c;
        let [dq, dnu, dnv, dq_y, dnu_y, dnv_y] = c.steps;
        let lam = tri.barycentrics(&tri.edges_at(sx0, sy));
        let (q0, nu0, nv0) = (dot(&lam, &iw), dot(&lam, &uk), dot(&lam, &vk));
        let n_run = (sx1 - sx0).max(0) as usize;
        debug_assert_eq!(out.len(), n_run);
        // Eight samples at a time: the interpolants at sample i of the run are a₀ + i·∂a/∂x,
        // then the quotients and the texture reads side by side.
        let step = f32x8::from([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        let sp = f32x8::splat;
        let base = self.base.truncate().to_array().map(sp);
        let emission = self.emission.to_array().map(sp);
        let points = |chunk: usize| {
            let t = sp((chunk * LANES) as f32) + step;
            let q = sp(q0) + t * sp(dq);
            let inv = sp(1.0) / q;
            let u = (sp(nu0) + t * sp(dnu)) * inv;
            let vv = (sp(nv0) + t * sp(dnv)) * inv;
            if !self.footprint {
                return Points8 {
                    u: u.to_array(),
                    v: vv.to_array(),
                    ..Points8::default()
                };
            }
            Points8 {
                u: u.to_array(),
                v: vv.to_array(),
                dudx: ((sp(dnu) - u * sp(dq)) * inv).to_array(),
                dvdx: ((sp(dnv) - vv * sp(dq)) * inv).to_array(),
                dudy: ((sp(dnu_y) - u * sp(dq_y)) * inv).to_array(),
                dvdy: ((sp(dnv_y) - vv * sp(dq_y)) * inv).to_array(),
            }
        };
        let put = |rgba: &[F8; 4], out: &mut [Color]| {
            let c = |ch: usize| base[ch] * f32x8::from(rgba[ch]) + emission[ch];
            crate::lanes::store_colors([c(0), c(1), c(2)], out);
        };
        let (mut rgba, mut rgba_b) = ([[0f32; LANES]; 4], [[0f32; LANES]; 4]);
        // Two full chunks at a time (their texture work side by side), then what is left.
        let mut pairs = out.chunks_exact_mut(2 * LANES);
        let mut chunk = 0;
        for pair in &mut pairs {
            let (a, b) = (points(chunk), points(chunk + 1));
            self.tex
                .sample_rgb_pair(&a, &b, &mut rgba, &mut rgba_b, texels);
            let (oa, ob) = pair.split_at_mut(LANES);
            put(&rgba, oa);
            put(&rgba_b, ob);
            chunk += 2;
        }
        for out in pairs.into_remainder().chunks_mut(LANES) {
            let pts = points(chunk);
            self.tex.sample_rgb(&pts, out.len(), &mut rgba, texels);
            put(&rgba, out);
            chunk += 1;
        }
    }
}
