//! The lit run shader: Lambert, Phong or Blinn-Phong (§10.2) with per-pixel normals, shading
//! eight samples of a run side by side. Every step is the general path's own arithmetic
//! ([`super::Fragment`], [`crate::shading::light_terms_shadowed`], [`combine`]) written lane
//! by lane: the same float operations in the same order, so the two agree bit for bit. What
//! does not vectorise is done lane by lane: the barycentrics (integer edge functions through
//! f64), shadow-map lookups, point and spot lights, non-integer exponents.

use super::fragment::geometric_normal;
use super::{NormalMode, ShadeCtx};
use crate::math::{fast_powf, Color, Mat3, Vec3};
use crate::raster::setup::SetupTri;
use crate::raster::vertex::{var, ClipVertex};
use crate::scene::{DrawList, Instance, Light, LightKind, Material, ShadingModel};
use crate::texture::lanes::{PointSampler, Points8, F8, LANES};
use crate::texture::TexCoordFn;
use wide::f32x8;

/// Eight 3-vectors, one per lane (structure of arrays), with glam's `Vec3` arithmetic.
#[derive(Clone, Copy)]
struct V3 {
    x: f32x8,
    y: f32x8,
    z: f32x8,
}

impl V3 {
    #[inline(always)]
    fn splat(v: Vec3) -> V3 {
        V3 {
            x: f32x8::splat(v.x),
            y: f32x8::splat(v.y),
            z: f32x8::splat(v.z),
        }
    }
    /// `Vec3::dot`: (x·x') + (y·y') + (z·z').
    #[inline(always)]
    fn dot(self, o: V3) -> f32x8 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    #[inline(always)]
    fn add(self, o: V3) -> V3 {
        V3 {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
    #[inline(always)]
    fn sub(self, o: V3) -> V3 {
        V3 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
    #[inline(always)]
    fn mul(self, o: V3) -> V3 {
        V3 {
            x: self.x * o.x,
            y: self.y * o.y,
            z: self.z * o.z,
        }
    }
    #[inline(always)]
    fn scale(self, s: f32x8) -> V3 {
        V3 {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
    #[inline(always)]
    fn neg(self) -> V3 {
        V3 {
            x: -self.x,
            y: -self.y,
            z: -self.z,
        }
    }
    /// Lane by lane, `a` where `m` is set, else `b`.
    #[inline(always)]
    fn select(m: f32x8, a: V3, b: V3) -> V3 {
        V3 {
            x: m.select(a.x, b.x),
            y: m.select(a.y, b.y),
            z: m.select(a.z, b.z),
        }
    }
    /// `Vec3::normalize_or`: v·(1/‖v‖) where that reciprocal is finite and positive, else
    /// `fallback`; also the mask of the lanes that took the fallback.
    #[inline(always)]
    fn normalize_or(self, fallback: V3) -> (V3, f32x8) {
        let rcp = f32x8::splat(1.0) / self.dot(self).sqrt();
        let ok = rcp.is_finite() & rcp.simd_gt(f32x8::splat(0.0));
        (V3::select(ok, self.scale(rcp), fallback), !ok)
    }
    #[inline(always)]
    fn lane(&self, l: usize) -> Vec3 {
        Vec3::new(
            self.x.as_array()[l],
            self.y.as_array()[l],
            self.z.as_array()[l],
        )
    }
}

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

/// `fast_powf(x, p)` lane by lane for lanes with x > 0: whole exponents by the same repeated
/// squaring, others through the scalar function.
#[inline(always)]
fn powf_lanes(x: f32x8, p: f32) -> f32x8 {
    if p == 0.0 {
        return f32x8::splat(1.0);
    }
    if p > 0.0 && p <= 65536.0 && p == p.trunc() {
        let mut n = p as u32;
        let (mut r, mut b) = (f32x8::splat(1.0), x);
        while n > 0 {
            if n & 1 == 1 {
                r *= b;
            }
            b *= b;
            n >>= 1;
        }
        return r;
    }
    let mut out = x.to_array();
    for o in &mut out {
        *o = fast_powf(*o, p);
    }
    f32x8::from(out)
}

/// The run shader for lit surfaces with per-pixel (Phong) normals: Lambert, Phong or
/// Blinn-Phong, colour from a constant or one flat texture through UV set 0, any lights and
/// shadow maps, no other maps, no vertex colours, no environment.
pub(crate) struct FastLit<'a> {
    tex: Option<PointSampler<'a>>,
    /// The material as the frame resolved it.
    mat: &'a Material,
    model: ShadingModel,
}

impl<'a> FastLit<'a> {
    pub(crate) fn for_instance(
        inst: &'a Instance,
        m: &'a Material,
        dl: &DrawList,
    ) -> Option<Self> {
        let model = m.model;
        let lit = matches!(
            model,
            ShadingModel::Lambert | ShadingModel::Phong | ShadingModel::BlinnPhong
        );
        let simple = lit
            && m.normals.unwrap_or_default() == NormalMode::Phong
            && inst.mesh.colors.is_none()
            && inst.mesh.normals.is_some()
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
        let zero = sp(0.0);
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
            // The shading normal: interpolated and normalised (the plane's normal where that
            // vanishes), turned toward the eye by the plane's side.
            let (n0, vanished) = interp3(&w, &nrm).normalize_or(V3::splat(Vec3::ZERO));
            let ge = gv.dot(e);
            let gn = gv.dot(n0);
            // (−g)·e is −(g·e) exactly: flip when the side facing n0 looks away from the eye.
            let flip = vanished.select(
                ge.simd_lt(zero),
                gn.simd_lt(zero)
                    .select((-ge).simd_lt(zero), ge.simd_lt(zero)),
            );
            let n0 = V3::select(vanished, gv, n0);
            let nv = V3::select(flip, n0.neg(), n0);
            let (diffuse, specular) = self.light_terms(ctx, nv, p, e, g, ambient, n);
            let c = c_r.mul(diffuse).add(c_p.mul(specular)).add(emission);
            let (cx, cy, cz) = (c.x.as_array(), c.y.as_array(), c.z.as_array());
            for (l, o) in out.iter_mut().enumerate() {
                *o = Color::new(cx[l], cy[l], cz[l]);
            }
        }
    }

    /// `light_terms_shadowed` lane by lane: (diffuse, specular), lanes 0..n meaningful.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn light_terms(
        &self,
        ctx: &ShadeCtx,
        n: V3,
        p: V3,
        e: V3,
        g: Vec3,
        ambient: V3,
        lanes: usize,
    ) -> (V3, V3) {
        let zero = f32x8::splat(0.0);
        let mut diffuse = ambient;
        let mut specular = V3::splat(Vec3::ZERO);
        let shininess = self.mat.shininess;
        for (k, light) in ctx.dl.lights.iter().enumerate() {
            // Toward the light and its colour; lanes where the colour is zero add nothing.
            let (l, c_l, mut on) = light_at(light, p, lanes);
            let shadow = ctx.shadows.get(k);
            let mut vis = f32x8::splat(1.0);
            if let Some(m) = shadow {
                vis = m.visibility_lanes(&[p.x, p.y, p.z], g, &[l.x, l.y, l.z]);
                on &= !vis.simd_le(zero);
            }
            if on.none() {
                continue;
            }
            let c_l = c_l.scale(vis);
            let d = diffuse.add(c_l.scale(n.dot(l).max(zero)));
            diffuse = V3::select(on, d, diffuse);
            let s = match self.model {
                ShadingModel::Phong => {
                    // reflect(l, n) = −l + (2(l·n))n.
                    let r = l.neg().add(n.scale(f32x8::splat(2.0) * l.dot(n)));
                    e.dot(r).max(zero)
                }
                ShadingModel::BlinnPhong => {
                    let (h, _) = e.add(l).normalize_or(V3::splat(Vec3::ZERO));
                    h.dot(n).max(zero)
                }
                _ => continue,
            };
            let lit = on & s.simd_gt(zero);
            if lit.none() {
                continue;
            }
            let sp = specular.add(c_l.scale(powf_lanes(s, shininess)));
            specular = V3::select(lit, sp, specular);
        }
        (diffuse, specular)
    }
}

/// `LIVE[n]`: the mask of lanes 0..n.
const LIVE: [f32x8; LANES + 1] = {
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

/// `Light::at` for each lane: the unit vector toward the light, its colour there and the
/// mask of lanes (among the first `lanes`) where that colour is not zero.
#[inline(always)]
fn light_at(light: &Light, p: V3, lanes: usize) -> (V3, V3, f32x8) {
    let live = LIVE[lanes.min(LANES)];
    if let LightKind::Directional = light.kind {
        let (l, c) = light.at(Vec3::ZERO);
        let on = if c == Vec3::ZERO {
            f32x8::splat(0.0)
        } else {
            live
        };
        return (V3::splat(l), V3::splat(c), on);
    }
    let (mut l, mut c, mut on) = ([[0f32; LANES]; 3], [[0f32; LANES]; 3], [0f32; LANES]);
    for i in 0..lanes {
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
