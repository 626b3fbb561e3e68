//! The benchmark workloads' geometry, made exactly as the peer's `make_assets.py`
//! makes it, so tessera and llvmpipe draw the same triangles without shared files.

use super::Mesh;
use crate::math::{Vec2, Vec3};
use std::f64::consts::PI;

/// A radially displaced UV sphere of exactly 2·slices·(stacks − 1) triangles:
/// vertex (a, b), a = 0..=slices (longitude, seam duplicated), b = 0..=stacks (colatitude), at
/// φ = 2πa/slices, θ = πb/stacks, d = (sin θ cos φ, cos θ, −sin θ sin φ),
/// r = 1 + sin²θ (0.06 sin 8φ sin 6θ + 0.02 sin 29φ sin 23θ), P = r d, the analytic normal
/// normalize(∂P/∂θ × ∂P/∂φ) turned outward (d at the poles), uv = (u_rep·a/slices,
/// v_rep·b/stacks). The first and last rows of quads are single triangles. Computed in f64
/// and stored in f32, as the peer does.
pub fn bumpy_sphere(slices: u32, stacks: u32, u_rep: f32, v_rep: f32) -> Mesh {
    let (slices, stacks) = (slices.max(3), stacks.max(2));
    let w = slices as usize + 1;
    let mut m = Mesh {
        name: "bumpy_sphere".into(),
        ..Default::default()
    };
    let n_verts = w * (stacks as usize + 1);
    let (mut normals, mut uvs) = (Vec::with_capacity(n_verts), Vec::with_capacity(n_verts));
    m.positions.reserve(n_verts);
    for b in 0..=stacks {
        let th = PI * b as f64 / stacks as f64;
        let (st, ct) = th.sin_cos();
        for a in 0..=slices {
            let ph = 2.0 * PI * a as f64 / slices as f64;
            let (sp, cp) = ph.sin_cos();
            let d = [st * cp, ct, -st * sp];
            let d_th = [ct * cp, -st, -ct * sp];
            let d_ph = [-st * sp, 0.0, -st * cp];
            let f = 0.06 * (8.0 * ph).sin() * (6.0 * th).sin()
                + 0.02 * (29.0 * ph).sin() * (23.0 * th).sin();
            let f_th = 0.06 * (8.0 * ph).sin() * 6.0 * (6.0 * th).cos()
                + 0.02 * (29.0 * ph).sin() * 23.0 * (23.0 * th).cos();
            let f_ph = 0.06 * 8.0 * (8.0 * ph).cos() * (6.0 * th).sin()
                + 0.02 * 29.0 * (29.0 * ph).cos() * (23.0 * th).sin();
            let env = st * st;
            let r = 1.0 + env * f;
            let r_th = 2.0 * st * ct * f + env * f_th;
            let r_ph = env * f_ph;
            let p: [f64; 3] = std::array::from_fn(|k| r * d[k]);
            let p_th: [f64; 3] = std::array::from_fn(|k| r_th * d[k] + r * d_th[k]);
            let p_ph: [f64; 3] = std::array::from_fn(|k| r_ph * d[k] + r * d_ph[k]);
            let mut n = [
                p_th[1] * p_ph[2] - p_th[2] * p_ph[1],
                p_th[2] * p_ph[0] - p_th[0] * p_ph[2],
                p_th[0] * p_ph[1] - p_th[1] * p_ph[0],
            ];
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            if len < 1e-12 {
                n = d;
            } else {
                n = n.map(|x| x / len.max(1e-30));
            }
            if n[0] * d[0] + n[1] * d[1] + n[2] * d[2] < 0.0 {
                n = n.map(|x| -x);
            }
            m.positions
                .push(Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32));
            normals.push(Vec3::new(n[0] as f32, n[1] as f32, n[2] as f32));
            uvs.push(Vec2::new(
                (u_rep as f64 * a as f64 / slices as f64) as f32,
                (v_rep as f64 * b as f64 / stacks as f64) as f32,
            ));
        }
    }
    for b in 0..stacks as usize {
        for a in 0..slices as usize {
            let v00 = (b * w + a) as u32;
            let (v10, v01) = (v00 + 1, v00 + w as u32);
            let v11 = v01 + 1;
            if b != 0 {
                m.indices.push([v00, v11, v10]);
            }
            if b != stacks as usize - 1 {
                m.indices.push([v00, v01, v11]);
            }
        }
    }
    m.normals = Some(normals);
    m.uvs = vec![uvs];
    m
}

/// The peer's `mesh_plane`: the quad y = `y`, x, z ∈ [−half, half], u = x·uv_scale,
/// v = z·uv_scale, normal +y, two triangles.
pub fn quad(half: f32, y: f32, uv_scale: f32) -> Mesh {
    let xs = [-half, half, half, -half];
    let zs = [half, half, -half, -half];
    let positions: Vec<Vec3> = xs
        .iter()
        .zip(&zs)
        .map(|(&x, &z)| Vec3::new(x, y, z))
        .collect();
    let uvs = positions
        .iter()
        .map(|p| Vec2::new(p.x * uv_scale, p.z * uv_scale))
        .collect();
    Mesh {
        name: "quad".into(),
        normals: Some(vec![Vec3::Y; 4]),
        uvs: vec![uvs],
        indices: vec![[0, 1, 2], [0, 2, 3]],
        positions,
        ..Default::default()
    }
}

/// The peer's `mesh_screen_stack`: `count` camera-facing quads for a camera at (0, 0, eye_z)
/// looking down −z with vertical field of view `fov_y_deg` and aspect `aspect`; quad k at
/// distance 1 + 0.5·(count − 1 − k), covering the frustum there ×1.02, stored back to front;
/// u ∈ [0, 4] left to right, v ∈ [0, 4/aspect] bottom to top.
pub fn screen_stack(count: u32, aspect: f32, fov_y_deg: f32, eye_z: f32) -> Mesh {
    let t = (fov_y_deg as f64).to_radians() / 2.0;
    let t = t.tan();
    let (u_range, margin) = (4.0f64, 1.02f64);
    let v_range = u_range / aspect as f64;
    let mut m = Mesh {
        name: "screen_stack".into(),
        ..Default::default()
    };
    let mut uvs = Vec::new();
    for k in 0..count {
        let dist = 1.0 + 0.5 * (count - 1 - k) as f64;
        let hh = dist * t * margin;
        let hw = hh * aspect as f64;
        let z = (eye_z as f64 - dist) as f32;
        let base = m.positions.len() as u32;
        let (hw, hh) = (hw as f32, hh as f32);
        m.positions.extend([
            Vec3::new(-hw, -hh, z),
            Vec3::new(hw, -hh, z),
            Vec3::new(hw, hh, z),
            Vec3::new(-hw, hh, z),
        ]);
        let (u, v) = (u_range as f32, v_range as f32);
        uvs.extend([
            Vec2::ZERO,
            Vec2::new(u, 0.0),
            Vec2::new(u, v),
            Vec2::new(0.0, v),
        ]);
        m.indices.push([base, base + 1, base + 2]);
        m.indices.push([base, base + 2, base + 3]);
    }
    m.normals = Some(vec![Vec3::Z; m.positions.len()]);
    m.uvs = vec![uvs];
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bumpy_sphere_has_the_peers_counts() {
        let m = bumpy_sphere(1000, 501, 8.0, 4.0);
        assert_eq!(m.indices.len(), 1_000_000);
        assert_eq!(m.positions.len(), 502_502);
        let m = bumpy_sphere(400, 126, 8.0, 4.0);
        assert_eq!(m.indices.len(), 100_000);
        m.validate().unwrap();
    }

    #[test]
    fn screen_stack_is_back_to_front() {
        let m = screen_stack(64, 1920.0 / 1080.0, 60.0, 5.0);
        assert_eq!(m.indices.len(), 128);
        assert!(m.positions[0].z < m.positions[m.positions.len() - 1].z);
    }
}
