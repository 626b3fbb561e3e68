//! The vertex stage: object → clip space, and the varyings the rasterizer interpolates
//! (world position and normal, two UV sets, tangent, colour, and Gouraud's light terms).

use super::view::View;
use crate::math::{Color, Mat3, Mat4, Vec3, Vec4};
use crate::raster::vertex::{var, ClipVertex, NV};
use crate::scene::{Instance, Light, Material};

/// Vertex `i` of the instance, with `mat` its material as the frame resolved it; `gouraud`:
/// evaluate the light terms at the vertex (§10.2.2).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn vertex_stage(
    inst: &Instance,
    mat: &Material,
    i: usize,
    view_proj: &Mat4,
    view: &View,
    gouraud: bool,
    lights: &[Light],
    ambient: Color,
) -> ClipVertex {
    let m = &inst.mesh;
    let p = inst.model.transform_point3(m.positions[i]);
    let mut v = ClipVertex {
        clip: *view_proj * p.extend(1.0),
        var: [0.0; NV],
    };
    v.set3(var::POS, p);
    let nrm = m
        .normals
        .as_ref()
        .map(|n| (inst.normal_matrix * n[i]).normalize_or_zero())
        .unwrap_or(Vec3::ZERO);
    v.set3(var::NORMAL, nrm);
    if let Some(uv) = m.uvs.first() {
        v.var[var::UV0] = uv[i].x;
        v.var[var::UV0 + 1] = uv[i].y;
    }
    if let Some(uv) = m.uvs.get(1) {
        v.var[var::UV1] = uv[i].x;
        v.var[var::UV1 + 1] = uv[i].y;
    }
    if let Some(t) = &m.tangents {
        // Tangents lie in the surface: they transform with the model matrix itself; a
        // mirroring transform flips the handedness of (t, b, n).
        let lin = Mat3::from_mat4(inst.model);
        let w = if lin.determinant() < 0.0 {
            -t[i].w
        } else {
            t[i].w
        };
        v.set3(var::TANGENT, lin * t[i].truncate());
        v.var[var::TANGENT + 3] = w;
    }
    let c = m.colors.as_ref().map(|c| c[i]).unwrap_or(Vec4::ONE);
    v.var[var::COLOR..var::COLOR + 4].copy_from_slice(&c.to_array());
    if gouraud {
        let t = crate::shading::vertex_light(mat, nrm, p, view.e(p), lights, ambient);
        v.set3(var::DIFFUSE, t.diffuse);
        v.set3(var::SPECULAR, t.specular);
    }
    v
}
