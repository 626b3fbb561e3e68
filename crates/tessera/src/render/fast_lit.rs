//! The lit run shader: Lambert, Phong or Blinn-Phong (§10.2), or glTF's metallic-roughness
//! BRDF with constant metalness and roughness ([`crate::shading::pbr`]), with per-pixel
//! normals, shading eight samples of a run side by side, or eight samples of several
//! triangles' short runs (a dense mesh's runs are mostly one to three samples long), each lane
//! with its own triangle's constants. The lighting is the general path's own code
//! instantiated for eight lanes ([`crate::shading::lanes`]: [`facing_normal`],
//! [`light_terms_lanes`]; [`direct_lanes`], [`indirect_lanes`]); the fragment weights repeat
//! [`super::Fragment`]'s arithmetic lane by lane, so the two paths agree bit for bit. What
//! does not vectorise is done lane by lane: the barycentrics (integer edge functions through
//! f64), shadow-map lookups of point lights and Poisson kernels, point and spot lights,
//! non-integer exponents, the BRDF's split-sum tables.

use super::fast::UnlitConsts;
use super::fragment::plane_normal;
use super::{NormalMode, ShadeCtx};
use crate::math::{Color, Mat3, Vec3};
use crate::raster::setup::SetupTri;
use crate::raster::vertex::var;
use crate::raster::vertex_pool::POS_NORMAL;
use crate::scene::{DrawList, Instance, Material, ShadingModel};
use crate::shading::lanes::{combine_lanes, facing_normal, light_terms_lanes, LightLanes, LIVE};
use crate::shading::pbr::{direct_lanes, indirect_lanes, PbrLanes};
use std::f32::consts::PI;

/// Eight 3-vectors, one per lane.
type V3 = crate::shading::lanes::V3<f32x8>;
use crate::texture::lanes::{PointSampler, Points8, F8, LANES};
use crate::texture::TexCoordFn;
use std::ops::{Add, Neg, Sub};
use wide::f32x8;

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
fn interp1(w: &[f32x8; 3], a: &[f32x8; 3]) -> f32x8 {
    w[0] * a[0] + w[1] * a[1] + w[2] * a[2]
}

/// The run shader for lit surfaces: Lambert, Phong or Blinn-Phong with per-pixel (Phong),
/// Gouraud or flat normals, or the glTF BRDF with constant metalness and roughness; colour
/// from a constant or one flat texture through UV set 0, any lights and shadow maps, no other
/// maps, no vertex colours, no environment.
pub(crate) struct FastLit<'a> {
    tex: Option<PointSampler<'a>>,
    /// The material as the frame resolved it.
    mat: &'a Material,
    model: ShadingModel,
    normals: NormalMode,
    /// Gouraud shading: the vertices lit, their light terms interpolated (not under the glTF
    /// BRDF, which shades every sample).
    gouraud: bool,
    /// Under the glTF BRDF ([`ShadingModel::Pbr`]), the material's metalness and roughness.
    pbr: Option<(f32, f32)>,
}

impl<'a> FastLit<'a> {
    pub(crate) fn for_instance(inst: &'a Instance, m: &'a Material, dl: &DrawList) -> Option<Self> {
        let model = m.model;
        let pbr = model == ShadingModel::Pbr;
        let lit = pbr
            || matches!(
                model,
                ShadingModel::Lambert | ShadingModel::Phong | ShadingModel::BlinnPhong
            );
        let normals = m.normals.unwrap_or_default();
        // The glTF BRDF interpolates the vertex normals under Gouraud shading too.
        let interpolates = match normals {
            NormalMode::Phong => true,
            NormalMode::Gouraud => pbr,
            NormalMode::Flat => false,
        };
        // Constant metalness and roughness (a texture of them takes the general path).
        let constant_mr = match &m.metallic_roughness {
            None => true,
            Some(mr) => pbr && mr.texture.is_none(),
        };
        let simple = lit
            && (!interpolates || inst.mesh.normals.is_some())
            && inst.mesh.colors.is_none()
            && dl.environment.is_none()
            && m.base_color_procedural.is_none()
            && m.specular_map.is_none()
            && m.shininess_map.is_none()
            && constant_mr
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
        // As `shading::shade` takes them: a Phong material under the BRDF is a metal or not,
        // with the roughness of its exponent.
        let pbr = pbr.then(|| match &m.metallic_roughness {
            Some(mr) => (mr.metallic, mr.roughness),
            None => (
                f32::from(u8::from(m.metal)),
                crate::shading::pbr::exponent_to_roughness(m.shininess),
            ),
        });
        Some(FastLit {
            tex,
            mat: m,
            model,
            normals,
            gouraud: normals == NormalMode::Gouraud && pbr.is_none(),
            pbr,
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
        cache: &mut TriCache,
    ) {
        debug_assert_eq!(out.len(), (sx1 - sx0).max(0) as usize);
        // Constant over the triangle, the same in every lane.
        let mut lanes = LaneTris::splat(cache.get(ctx, tri, self.parts()));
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
            lanes.lam = lam.map(f32x8::from);
            self.shade_lanes(ctx, &lanes, n, out, texels);
        }
    }

    /// Shades the samples of several triangles' short runs eight at a time, each lane with its
    /// own triangle's constants: `samples` holds (triangle, x) of samples on row `sy`, and
    /// `out[i]` receives sample i's colour. The same arithmetic as [`FastLit::shade_run`] lane
    /// for lane, so the colours are those it would give.
    pub(crate) fn shade_samples(
        &self,
        ctx: &ShadeCtx,
        samples: &[(&SetupTri, i32)],
        sy: i32,
        out: &mut [Color],
        texels: &mut u64,
        cache: &mut TriCache,
    ) {
        let args = (ctx, samples, sy, out, texels, cache);
        match (self.tex.is_some(), self.gouraud) {
            (true, true) => self.shade_samples_with::<true, true>(args),
            (true, false) => self.shade_samples_with::<true, false>(args),
            (false, true) => self.shade_samples_with::<false, true>(args),
            (false, false) => self.shade_samples_with::<false, false>(args),
        }
    }

    /// [`FastLit::shade_samples`] for a texture or none (`TEX`) and Gouraud shading or not.
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn shade_samples_with<const TEX: bool, const GOURAUD: bool>(
        &self,
        (ctx, samples, sy, out, texels, cache): (
            &ShadeCtx,
            &[(&SetupTri, i32)],
            i32,
            &mut [Color],
            &mut u64,
            &mut TriCache,
        ),
    ) {
        let parts = Parts {
            textured: TEX,
            gouraud: GOURAUD,
        };
        let Some(&(first, _)) = samples.first() else {
            return;
        };
        // Every lane of every batch is written below (what `parts` leaves out keeps the
        // first triangle's finite values, unread).
        let mut lanes = LaneTris::splat(cache.get(ctx, first, parts));
        for (batch, out) in samples.chunks(LANES).zip(out.chunks_mut(LANES)) {
            // Spare lanes repeat the last sample (finite values; their results are dropped).
            let n = batch.len();
            for l in 0..LANES {
                let (tri, sx) = batch[l.min(n - 1)];
                let lam = tri.barycentrics(&tri.edges_at(sx, sy));
                lanes.put(l, cache.get(ctx, tri, parts), lam, parts);
            }
            self.shade_lanes(ctx, &lanes, n, out, texels);
        }
    }

    /// What the lane code reads of a triangle.
    fn parts(&self) -> Parts {
        Parts {
            textured: self.tex.is_some(),
            gouraud: self.gouraud,
        }
    }

    crate::isa::with_avx512_copy! {
        /// The lane code: eight samples' colours from their barycentrics and their triangles'
        /// constants (`n` of the lanes live, written to `out`); the copy compiled for AVX-512
        /// where that runs ([`crate::isa`]), else the baseline's.
        fn shade_lanes / shade_lanes_avx512 => shade_lanes_body
            [] []
            (&self, ctx: &ShadeCtx, t: &LaneTris, n: usize, out: &mut [Color], texels: &mut u64)
    }

    /// The body of [`FastLit::shade_lanes`], compiled into each copy.
    #[inline(always)]
    fn shade_lanes_body(
        &self,
        ctx: &ShadeCtx,
        t: &LaneTris,
        n: usize,
        out: &mut [Color],
        texels: &mut u64,
    ) {
        let mat = self.mat;
        let sp = f32x8::splat;
        let view = ctx.view;
        let back = V3::splat(-view.forward);
        let eye = V3::splat(view.eye);
        let c_p_const = V3::splat(mat.specular);
        let base = mat.base_color;
        let emission = V3::splat(mat.emission);
        let ambient = V3::splat(ctx.s.ambient);
        let (lam, iw) = (&t.lam, &t.iw);
        // `Fragment::with_derivatives`: perspective-correct weights b_k and their steps.
        let q = lam[0] * iw[0] + lam[1] * iw[1] + lam[2] * iw[2];
        let inv_q = sp(1.0) / q;
        let w = [
            lam[0] * iw[0] * inv_q,
            lam[1] * iw[1] * inv_q,
            lam[2] * iw[2] * inv_q,
        ];
        let mut rgba = [[0f32; LANES]; 4];
        if let Some(tex) = &self.tex {
            let dw = |d: &[f32x8; 3], dq: f32x8| [0, 1, 2].map(|k| (d[k] - w[k] * dq) * inv_q);
            let (dwx, dwy) = (dw(&t.dlx_iw, t.dqx), dw(&t.dly_iw, t.dqy));
            let pts = Points8 {
                u: interp1(&w, &t.uc).to_array(),
                v: interp1(&w, &t.vc).to_array(),
                dudx: interp1(&dwx, &t.uc).to_array(),
                dvdx: interp1(&dwx, &t.vc).to_array(),
                dudy: interp1(&dwy, &t.uc).to_array(),
                dvdy: interp1(&dwy, &t.vc).to_array(),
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
        let p = interp3(&w, &t.pos);
        let g = [t.g.x, t.g.y, t.g.z];
        let e = if view.orthographic {
            back
        } else {
            eye.sub(p).normalize_or(back).0
        };
        let (diffuse, specular) = if self.gouraud {
            // The light terms lit at the vertices, interpolated; shadowed by the mean
            // visibility of the shadowed lights (`shading::shade`'s Gouraud case).
            let (mut diffuse, mut specular) = (interp3(&w, &t.vd), interp3(&w, &t.vs));
            let (mut sum, mut count) = (f32x8::splat(0.0), 0);
            for (k, light) in ctx.dl.lights.iter().enumerate() {
                if let Some(m) = ctx.shadows.get(k) {
                    let (l, _, _) = f32x8::light_at(light, p, LIVE[n]);
                    sum += m.visibility_lanes(&[p.x, p.y, p.z], &g, &[l.x, l.y, l.z]);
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
            let (n0, flip) = facing_normal(t.g, interp3(&w, &t.nrm), e, flat);
            let nv = V3::select(flip, n0.neg(), n0);
            if let Some((metallic, roughness)) = self.pbr {
                // `shading::shade`'s glTF BRDF: the lights, then the ambient light as a
                // uniform environment (no occlusion map here).
                let s = PbrLanes::new(c_r, metallic, roughness);
                let direct = direct_lanes(&s, nv, e, p, &ctx.dl.lights, LIVE[n], |k, l| {
                    let m = ctx.shadows.get(k)?;
                    Some(m.visibility_lanes(&[p.x, p.y, p.z], &g, &[l.x, l.y, l.z]))
                });
                let a = ctx.s.ambient;
                let indirect = indirect_lanes(&s, nv.dot(e), V3::splat(a * PI), V3::splat(a));
                return store(direct + indirect + emission, out);
            }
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
                    Some(m) => m.visibility_lanes(&[p.x, p.y, p.z], &g, &[l.x, l.y, l.z]),
                    None => f32x8::splat(1.0),
                },
            )
        };
        store(combine_lanes(c_r, c_p, diffuse, specular) + emission, out);
    }
}

/// The first `out.len()` lanes of `c` into `out`.
#[inline(always)]
fn store(c: V3, out: &mut [Color]) {
    crate::lanes::store_colors([c.x, c.y, c.z], out);
}

/// The constants of the triangles a tile has shaded lately, by the triangle's place in the
/// frame's list of set-up triangles (direct-mapped, a slot each). A triangle is shaded a row
/// at a time, so without them its constants were made again for every row of every tile it
/// covers: about ten times a triangle where triangles are large (100 k at 3840 × 2160).
pub(crate) struct TriCache {
    /// The address of the slot's triangle, 0 for none.
    keys: [usize; SLOTS],
    consts: [TriConsts; SLOTS],
    /// The unlit run shader's constants of one triangle (a tile's rows mostly belong to one
    /// or two), and its address.
    unlit_key: usize,
    unlit: UnlitConsts,
}

/// [`TriCache`]'s slots: a tile's row meets few triangles, and a tile's triangles are mostly
/// neighbours in the list.
const SLOTS: usize = 64;

impl TriCache {
    pub(crate) fn new() -> Box<TriCache> {
        Box::new(TriCache {
            keys: [0; SLOTS],
            consts: [TriConsts::default(); SLOTS],
            unlit_key: 0,
            unlit: UnlitConsts::default(),
        })
    }

    /// The unlit run shader's constants of `tri`, made by `make` unless they are the ones
    /// remembered.
    #[inline(always)]
    pub(crate) fn unlit(
        &mut self,
        tri: &SetupTri,
        make: impl FnOnce() -> UnlitConsts,
    ) -> &UnlitConsts {
        let key = tri as *const SetupTri as usize;
        if self.unlit_key != key {
            self.unlit = make();
            self.unlit_key = key;
        }
        &self.unlit
    }

    /// Forgets every triangle (a triangle is known by its address, which the next frame's
    /// triangles may reuse).
    pub(crate) fn clear(&mut self) {
        self.keys = [0; SLOTS];
        self.unlit_key = 0;
    }

    /// `tri`'s constants, made now if its slot holds another triangle's. `parts` is the same
    /// for every call with one triangle (it follows from its instance's material).
    #[inline(always)]
    fn get(&mut self, ctx: &ShadeCtx, tri: &SetupTri, parts: Parts) -> &TriConsts {
        let key = tri as *const SetupTri as usize;
        let slot = key / std::mem::size_of::<SetupTri>() % SLOTS;
        if self.keys[slot] != key {
            self.fill(slot, key, ctx, tri, parts);
        }
        &self.consts[slot]
    }

    /// A miss (about one lookup in ten where triangles are large) out of the lookup's line.
    #[inline(never)]
    fn fill(&mut self, slot: usize, key: usize, ctx: &ShadeCtx, tri: &SetupTri, parts: Parts) {
        self.consts[slot] = TriConsts::of(ctx, tri, parts);
        self.keys[slot] = key;
    }
}

/// What the lane code reads of a sample's triangle, computed once per triangle.
#[derive(Clone, Copy, Default)]
struct TriConsts {
    /// The unit normal of its plane.
    g: Vec3,
    iw: [f32; 3],
    /// ∂λ_k/∂x · (1/w_k) and ∂λ_k/∂y · (1/w_k), and their sums ∂q/∂x, ∂q/∂y.
    dlx_iw: [f32; 3],
    dly_iw: [f32; 3],
    dqx: f32,
    dqy: f32,
    uc: [f32; 3],
    vc: [f32; 3],
    pos: [Vec3; 3],
    nrm: [Vec3; 3],
    /// Gouraud shading's lit vertex terms (zero otherwise).
    vd: [Vec3; 3],
    vs: [Vec3; 3],
}

/// Which of a triangle's constants the lane code reads besides its plane, positions, normals
/// and 1/w: the texture coordinates and their screen derivatives' parts, the vertices' light.
#[derive(Clone, Copy)]
struct Parts {
    textured: bool,
    gouraud: bool,
}

impl TriConsts {
    /// The constants of `tri` (those `parts` leaves out are zero).
    #[inline]
    fn of(ctx: &ShadeCtx, tri: &SetupTri, parts: Parts) -> TriConsts {
        let v = ctx.pool.corners(tri.v);
        let s = [v[0].pos_normal(), v[1].pos_normal(), v[2].pos_normal()];
        let iw = tri.inv_w;
        let (dlx, dly) = match parts.textured {
            true => tri.barycentric_steps(),
            false => ([0.0; 3], [0.0; 3]),
        };
        let corners = |at: usize| {
            let p = |a: &[f32; POS_NORMAL]| Vec3::new(a[at], a[at + 1], a[at + 2]);
            [p(s[0]), p(s[1]), p(s[2])]
        };
        let uv = |c: usize| match parts.textured {
            true => [v[0].var[c], v[1].var[c], v[2].var[c]],
            false => [0.0; 3],
        };
        let lit = |at: usize| [v[0].get3(at), v[1].get3(at), v[2].get3(at)];
        let none = [Vec3::ZERO; 3];
        let gouraud = parts.gouraud;
        let pos = corners(var::POS);
        TriConsts {
            g: plane_normal(pos),
            iw,
            dlx_iw: [0, 1, 2].map(|k| dlx[k] * iw[k]),
            dly_iw: [0, 1, 2].map(|k| dly[k] * iw[k]),
            dqx: dlx[0] * iw[0] + dlx[1] * iw[1] + dlx[2] * iw[2],
            dqy: dly[0] * iw[0] + dly[1] * iw[1] + dly[2] * iw[2],
            uc: uv(var::UV0),
            vc: uv(var::UV0 + 1),
            pos,
            nrm: corners(var::NORMAL),
            vd: if gouraud { lit(var::DIFFUSE) } else { none },
            vs: if gouraud { lit(var::SPECULAR) } else { none },
        }
    }
}

/// Eight samples' barycentrics and triangle constants, one lane each.
struct LaneTris {
    lam: [f32x8; 3],
    g: V3,
    iw: [f32x8; 3],
    dlx_iw: [f32x8; 3],
    dly_iw: [f32x8; 3],
    dqx: f32x8,
    dqy: f32x8,
    uc: [f32x8; 3],
    vc: [f32x8; 3],
    pos: [V3; 3],
    nrm: [V3; 3],
    vd: [V3; 3],
    vs: [V3; 3],
}

impl LaneTris {
    /// One triangle's constants in every lane (the barycentrics left to fill).
    fn splat(c: &TriConsts) -> LaneTris {
        let s = |a: [f32; 3]| a.map(f32x8::splat);
        let v = |a: [Vec3; 3]| a.map(V3::splat);
        LaneTris {
            lam: [f32x8::splat(0.0); 3],
            g: V3::splat(c.g),
            iw: s(c.iw),
            dlx_iw: s(c.dlx_iw),
            dly_iw: s(c.dly_iw),
            dqx: f32x8::splat(c.dqx),
            dqy: f32x8::splat(c.dqy),
            uc: s(c.uc),
            vc: s(c.vc),
            pos: v(c.pos),
            nrm: v(c.nrm),
            vd: v(c.vd),
            vs: v(c.vs),
        }
    }

    /// Lane `l` takes triangle constants `c` and barycentrics `lam`.
    #[inline]
    #[allow(clippy::needless_range_loop)] // k indexes a dozen arrays at once
    fn put(&mut self, l: usize, c: &TriConsts, lam: [f32; 3], parts: Parts) {
        let put3 = |dst: &mut V3, v: Vec3| {
            dst.x.as_mut_array()[l] = v.x;
            dst.y.as_mut_array()[l] = v.y;
            dst.z.as_mut_array()[l] = v.z;
        };
        for k in 0..3 {
            self.lam[k].as_mut_array()[l] = lam[k];
            self.iw[k].as_mut_array()[l] = c.iw[k];
            if parts.textured {
                self.dlx_iw[k].as_mut_array()[l] = c.dlx_iw[k];
                self.dly_iw[k].as_mut_array()[l] = c.dly_iw[k];
                self.uc[k].as_mut_array()[l] = c.uc[k];
                self.vc[k].as_mut_array()[l] = c.vc[k];
            }
            put3(&mut self.pos[k], c.pos[k]);
            put3(&mut self.nrm[k], c.nrm[k]);
            if parts.gouraud {
                put3(&mut self.vd[k], c.vd[k]);
                put3(&mut self.vs[k], c.vs[k]);
            }
        }
        put3(&mut self.g, c.g);
        if parts.textured {
            self.dqx.as_mut_array()[l] = c.dqx;
            self.dqy.as_mut_array()[l] = c.dqy;
        }
    }
}
