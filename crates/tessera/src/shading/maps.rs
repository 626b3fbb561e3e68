//! Texture applications at a sample (§11.4.1–11.4.2): material parameters read from maps, the
//! surface's tangent frame, and normals perturbed by normal and bump maps.

use super::{SurfacePoint, UvSet};
use crate::math::{Mat3, Mat4, Vec2, Vec3, Vec4};
use crate::scene::material::{BumpMap, MapSource, NormalMap, NormalSpace, ParamMap, TextureImage};
use crate::scene::{ProceduralBinding, TextureBinding};
use crate::texture::{Footprint, Space, TexCoordFn};

/// The binding's texture coordinates and footprint at the sample, after M_T (None for a cube
/// texture, which is read by direction).
#[inline]
pub fn binding_coords(tb: &TextureBinding, sp: &SurfacePoint) -> Option<(Vec2, Footprint)> {
    let (uv, fp) = match tb.coords {
        TexCoordFn::Cube(_) => return None,
        TexCoordFn::Uv(set) => {
            let t = sp.uv_set(set);
            (t.uv, t.footprint)
        }
        ref func => {
            let (p, dpdx, dpdy) = sp.point_in(tb.space);
            func.eval(p, dpdx, dpdy)
        }
    };
    Some(tb.transform_footprint(uv, &fp))
}

/// Reads a material's texture at the surface point: coordinates and footprint from the
/// binding's coordinate function, then M_T, then its sampler.
#[inline]
pub fn sample_binding(tb: &TextureBinding, sp: &SurfacePoint, texels: &mut u64) -> Vec4 {
    match &tb.texture {
        TextureImage::Cube(cube) => {
            let m = match tb.coords {
                TexCoordFn::Cube(m) => m,
                _ => Mat4::IDENTITY,
            };
            let (p, dpdx, dpdy) = sp.point_in(tb.space);
            let d = m.transform_point3(p);
            cube.sample(
                &tb.sampler,
                d,
                m.transform_vector3(dpdx),
                m.transform_vector3(dpdy),
                texels,
            )
        }
        TextureImage::Flat(mip) => {
            let (uv, fp) = binding_coords(tb, sp).unwrap_or_default();
            tb.sampler.sample_counted(mip, uv, &fp, texels)
        }
    }
}

/// The flat texture of `tb` at `uv` with footprint `fp` (transparent black for a cube).
#[inline]
fn read_flat(tb: &TextureBinding, uv: Vec2, fp: &Footprint, texels: &mut u64) -> Vec4 {
    match tb.flat() {
        Some(mip) => tb.sampler.sample_counted(mip, uv, fp, texels),
        None => Vec4::ZERO,
    }
}

/// A procedural binding's input point: M·p (solid) or M·(u, v, 0).
#[inline]
pub fn procedural_point(pb: &ProceduralBinding, sp: &SurfacePoint) -> Vec3 {
    let q = if pb.solid {
        match pb.space {
            Space::World => sp.p,
            Space::Object => sp.instance.object_from_world.transform_point3(sp.p),
        }
    } else {
        sp.uv[0].uv.extend(0.0)
    };
    pb.matrix.transform_point3(q)
}

#[inline]
fn finish(pm: &ParamMap, c: Vec4) -> Vec4 {
    pm.apply(c)
}

/// A parameter map's value at the sample (RGBA; a selected channel is splatted).
#[inline]
pub fn eval_param(pm: &ParamMap, sp: &SurfacePoint, texels: &mut u64) -> Vec4 {
    let raw = match &pm.source {
        MapSource::Texture(tb) => sample_binding(tb, sp, texels),
        MapSource::Procedural(pb) => pb.texture.eval(procedural_point(pb, sp)).extend(1.0),
    };
    finish(pm, raw)
}

/// A scalar parameter: the selected channel, or the mean of RGB.
#[inline]
pub fn scalar(c: Vec4) -> f32 {
    ParamMap::scalar(c)
}

/// ∂p/∂u and ∂p/∂v from the screen derivatives of the point and of (u, v): the columns of
/// [p_x p_y]·J⁻¹, J the Jacobian of (u, v) with respect to screen (x, y). These are the
/// tangents to the lines of constant v and constant u (§11.4.2). None where (u, v) does not
/// change across the sample (J singular).
#[inline]
pub fn surface_derivatives(dpdx: Vec3, dpdy: Vec3, fp: &Footprint) -> Option<(Vec3, Vec3)> {
    let (ux, vx, uy, vy) = (fp.dx.x, fp.dx.y, fp.dy.x, fp.dy.y);
    let det = ux * vy - uy * vx;
    if !(det.abs() > 1e-30) {
        return None;
    }
    let inv = 1.0 / det;
    let pu = (dpdx * vy - dpdy * vx) * inv;
    let pv = (dpdy * ux - dpdx * uy) * inv;
    (pu.is_finite() && pv.is_finite()).then_some((pu, pv))
}

/// An orthonormal tangent frame (t, b) at unit normal n: t from `tangent` squared up against n
/// (Gram–Schmidt, §2.4.7), b = w · (n × t).
#[inline]
fn square_up(n: Vec3, tangent: Vec3, w: f32) -> Option<(Vec3, Vec3)> {
    let t = (tangent - n * n.dot(tangent)).try_normalize()?;
    Some((t, n.cross(t) * w))
}

/// The tangent frame for a map read through `tb` at unit normal n: the mesh's tangents
/// (MikkTSpace or glTF TANGENT) when the map uses the vertex UVs they were made for, else the
/// frame of the coordinate function's own derivatives (constant-v and constant-u directions).
#[inline]
fn tangent_frame(
    tb: &TextureBinding,
    n: Vec3,
    sp: &SurfacePoint,
    fp: &Footprint,
) -> Option<(Vec3, Vec3)> {
    if let (TexCoordFn::Uv(0), Some(t)) = (tb.coords, sp.tangent) {
        let w = if t.w < 0.0 { -1.0 } else { 1.0 };
        if let Some(frame) = square_up(n, t.truncate(), w) {
            return Some(frame);
        }
    }
    let (pu, pv) = surface_derivatives(sp.dpdx, sp.dpdy, fp)?;
    let w = if n.cross(pu).dot(pv) < 0.0 { -1.0 } else { 1.0 };
    square_up(n, pu, w)
}

/// The normal read from a normal map at the sample, from unit normal n (facing the side the
/// vertex normals face).
#[inline]
pub fn apply_normal_map(nm: &NormalMap, n: Vec3, sp: &SurfacePoint, texels: &mut u64) -> Vec3 {
    let Some((uv, fp)) = binding_coords(&nm.texture, sp) else {
        return n;
    };
    let c = read_flat(&nm.texture, uv, &fp, texels);
    let m = Vec3::new(
        (2.0 * c.x - 1.0) * nm.scale,
        (2.0 * c.y - 1.0) * nm.scale,
        2.0 * c.z - 1.0,
    );
    if nm.space == NormalSpace::Tangent && m.x.abs() <= 1e-6 && m.y.abs() <= 1e-6 {
        // (0, 0, 1) in the tangent frame is n itself: returned exactly, without the rounding
        // of a renormalisation. (A filtered constant map can come back a few ulps off 0.5;
        // 1e-6 is far below what an 8- or 16-bit map can encode.)
        return if m.z > 0.0 { n } else { -n };
    }
    let out = match nm.space {
        NormalSpace::Object => sp.instance.normal_matrix * m,
        NormalSpace::Tangent => match tangent_frame(&nm.texture, n, sp, &fp) {
            Some((t, b)) => t * m.x + b * m.y + n * m.z,
            None => return n,
        },
    };
    out.try_normalize().unwrap_or(n)
}

/// The normal of the bump-displaced surface p + s·h·n (§11.4.2), from unit normal n.
///
/// For a height over (u, v): with p_u, p_v the surface derivatives and A = (p_u × p_v)·n,
/// to first order n' ∝ n + (s/A)(h_u (n × p_v) − h_v (n × p_u)) (Blinn 1978), h_u and h_v by
/// central differences. For a solid procedural height h(q), q = M·p: n' ∝ n − s ∇_S h, with
/// the surface gradient ∇_S h = ∇h − (∇h·n)n and ∇h = (∂q/∂p)ᵀ ∇_q h.
#[inline]
pub fn apply_bump(bm: &BumpMap, n: Vec3, sp: &SurfacePoint, texels: &mut u64) -> Vec3 {
    let hp = &bm.height;
    let (dpdx, dpdy) = (sp.dpdx, sp.dpdy);
    let uv_bump = |uv: Vec2, fp: &Footprint, du: f32, dv: f32, h: &mut dyn FnMut(Vec2) -> f32| {
        let Some((pu, pv)) = surface_derivatives(dpdx, dpdy, fp) else {
            return n;
        };
        let a = pu.cross(pv).dot(n);
        if a.abs() < 1e-30 {
            return n;
        }
        let hu = (h(uv + Vec2::new(du, 0.0)) - h(uv - Vec2::new(du, 0.0))) / (2.0 * du);
        let hv = (h(uv + Vec2::new(0.0, dv)) - h(uv - Vec2::new(0.0, dv))) / (2.0 * dv);
        let np = n + (n.cross(pv) * hu - n.cross(pu) * hv) * (bm.strength / a);
        np.try_normalize().unwrap_or(n)
    };
    match &hp.source {
        MapSource::Texture(tb) => {
            let Some((uv, fp)) = binding_coords(tb, sp) else {
                return n;
            };
            let (du, dv) = match tb.flat() {
                // One texel of the level the footprint reads, at least.
                Some(mip) => {
                    let b = mip.base();
                    (
                        (1.0 / b.width() as f32).max(fp.dx.x.abs().max(fp.dy.x.abs()) * 0.5),
                        (1.0 / b.height() as f32).max(fp.dx.y.abs().max(fp.dy.y.abs()) * 0.5),
                    )
                }
                None => return n,
            };
            uv_bump(uv, &fp, du, dv, &mut |q| {
                scalar(finish(hp, read_flat(tb, q, &fp, texels)))
            })
        }
        MapSource::Procedural(pb) if !pb.solid => {
            let UvSet { uv, footprint: fp } = sp.uv[0];
            let (dx, dy) = (fp.dx, fp.dy);
            let du = 1e-3f32.max(dx.x.abs().max(dy.x.abs()) * 0.5);
            let dv = 1e-3f32.max(dx.y.abs().max(dy.y.abs()) * 0.5);
            uv_bump(uv, &fp, du, dv, &mut |q| {
                let c = pb
                    .texture
                    .eval(pb.matrix.transform_point3(Vec3::new(q.x, q.y, 0.0)));
                scalar(finish(hp, c.extend(1.0)))
            })
        }
        MapSource::Procedural(pb) => {
            let q = procedural_point(pb, sp);
            // ∂q/∂p_world: M times the world → object map for object-space textures.
            let lin = match pb.space {
                Space::World => Mat3::from_mat4(pb.matrix),
                Space::Object => Mat3::from_mat4(pb.matrix * sp.instance.object_from_world),
            };
            // Step: the sample's footprint in q space (a little filtering), at least 1e-3.
            let d = 1e-3f32.max(0.5 * (lin * dpdx).length().max((lin * dpdy).length()));
            let h = |q: Vec3| scalar(finish(hp, pb.texture.eval(q).extend(1.0)));
            let gq = Vec3::new(
                h(q + Vec3::X * d) - h(q - Vec3::X * d),
                h(q + Vec3::Y * d) - h(q - Vec3::Y * d),
                h(q + Vec3::Z * d) - h(q - Vec3::Z * d),
            ) / (2.0 * d);
            let g = lin.transpose() * gq;
            let gs = g - n * g.dot(n);
            (n - gs * bm.strength).try_normalize().unwrap_or(n)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn surface_derivatives_invert_the_jacobian() {
        // A surface with p_u = (2, 0, 0), p_v = (0, 0, −3) seen with an arbitrary Jacobian.
        let (pu, pv) = (Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 0.0, -3.0));
        let fp = Footprint {
            dx: Vec2::new(0.3, 0.1),
            dy: Vec2::new(-0.2, 0.5),
        };
        let dpdx = pu * fp.dx.x + pv * fp.dx.y;
        let dpdy = pu * fp.dy.x + pv * fp.dy.y;
        let (a, b) = surface_derivatives(dpdx, dpdy, &fp).unwrap();
        assert!(
            (a - pu).length() < 1e-5 && (b - pv).length() < 1e-5,
            "{a} {b}"
        );
        assert!(surface_derivatives(dpdx, dpdy, &Footprint::default()).is_none());
    }
}
