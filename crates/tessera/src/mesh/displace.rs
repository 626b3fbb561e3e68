//! Displacement mapping (§11.4.3): tessellate the surface finely, move every vertex along its
//! smooth normal by a height map, and recompute the normals of the moved surface. Unlike a bump
//! or normal map this changes the geometry, so silhouettes and shadows show the relief.

use super::Mesh;
use crate::math::{Vec2, Vec3, Vec4};
use std::collections::HashMap;

/// The most triangles a tessellation may produce (a guard against a file or a setting that
/// would exhaust memory: 2^24 triangles is about 1.5 GB of mesh with attributes).
pub const MAX_TESSELLATED_TRIANGLES: usize = 1 << 24;

/// Splits every triangle into four at its edge midpoints, `levels` times. Midpoints are shared
/// between the two triangles of an edge (by vertex index), so a watertight mesh stays
/// watertight; new points are placed on the smooth surface of the vertex normals by Phong
/// tessellation, and the other attributes interpolated linearly (normals renormalised). Tangents are
/// dropped (recompute them afterwards). Err if the result would exceed
/// [`MAX_TESSELLATED_TRIANGLES`].
pub fn subdivide(mesh: &Mesh, levels: u32) -> Result<Mesh, String> {
    let out_tris = (mesh.indices.len() as u128) << (2 * levels.min(32));
    if out_tris > MAX_TESSELLATED_TRIANGLES as u128 {
        return Err(format!(
            "subdividing {} triangles {levels} times gives {out_tris} triangles, more than the limit of {MAX_TESSELLATED_TRIANGLES}",
            mesh.indices.len()
        ));
    }
    let mut m = mesh.clone();
    m.tangents = None;
    for _ in 0..levels {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut tris = Vec::with_capacity(m.indices.len() * 4);
        let old = std::mem::take(&mut m.indices);
        for t in &old {
            let mut e = [0u32; 3];
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let key = (a.min(b), a.max(b));
                e[k] = *mid.entry(key).or_insert_with(|| midpoint(&mut m, a, b));
            }
            tris.push([t[0], e[0], e[2]]);
            tris.push([e[0], t[1], e[1]]);
            tris.push([e[2], e[1], t[2]]);
            tris.push([e[0], e[1], e[2]]);
        }
        m.indices = tris;
    }
    Ok(m)
}

/// Levels of [`subdivide`] needed for every edge to be at most `max_edge` long (capped at 10).
pub fn levels_for_edge(mesh: &Mesh, max_edge: f32) -> u32 {
    let longest = mesh
        .indices
        .iter()
        .flat_map(|t| {
            (0..3).map(move |k| {
                (mesh.positions[t[k] as usize] - mesh.positions[t[(k + 1) % 3] as usize]).length()
            })
        })
        .fold(0.0f32, f32::max);
    if !(max_edge > 0.0) || !(longest > max_edge) {
        return 0;
    }
    ((longest / max_edge).log2().ceil() as u32).min(10)
}

/// Phong tessellation's shape factor α (Boubekeur and Alexa 2008 recommend ¾).
const PHONG_ALPHA: f32 = 0.75;

fn midpoint(m: &mut Mesh, a: u32, b: u32) -> u32 {
    let (a, b) = (a as usize, b as usize);
    let (pa, pb) = (m.positions[a], m.positions[b]);
    let mid = (pa + pb) * 0.5;
    // On the smooth surface the vertex normals describe: Phong tessellation moves the linear
    // midpoint toward the average of its projections onto the two vertices' tangent planes,
    // p = (1 − α) m + α ½ (π_a(m) + π_b(m)), π_i(q) = q − ((q − p_i)·n_i) n_i.
    let p = match &m.normals {
        Some(n) => {
            let proj = |q: Vec3, p: Vec3, n: Vec3| q - n * (q - p).dot(n);
            let q = (proj(mid, pa, n[a]) + proj(mid, pb, n[b])) * 0.5;
            mid * (1.0 - PHONG_ALPHA) + q * PHONG_ALPHA
        }
        None => mid,
    };
    m.positions.push(if p.is_finite() { p } else { mid });
    if let Some(n) = &mut m.normals {
        let v = (n[a] + n[b]).normalize_or(n[a]);
        n.push(v);
    }
    for set in &mut m.uvs {
        let v: Vec2 = (set[a] + set[b]) * 0.5;
        set.push(v);
    }
    if let Some(c) = &mut m.colors {
        let v: Vec4 = (c[a] + c[b]) * 0.5;
        c.push(v);
    }
    m.positions.len() as u32 - 1
}

/// Moves vertex i to p_i + h_i · n_i (n the smooth unit normal; computed first if missing),
/// with h_i = `height(i, p_i, uv_i)`, then recomputes the normals. Vertices that share a
/// position (seam copies) get the same height and the same new normal, so the surface does not
/// crack or crease along texture seams.
pub fn displace(mesh: &mut Mesh, mut height: impl FnMut(usize, Vec3, Vec2) -> f32) {
    mesh.ensure_normals();
    let key = |p: Vec3| p.to_array().map(f32::to_bits);
    // One height and one normal per distinct position: the first vertex's.
    let mut first: HashMap<[u32; 3], usize> = HashMap::new();
    let owner: Vec<usize> = (0..mesh.positions.len())
        .map(|i| *first.entry(key(mesh.positions[i])).or_insert(i))
        .collect();
    let normals = mesh.normals.clone().unwrap_or_default();
    let mut moved = mesh.positions.clone();
    let mut h = vec![f32::NAN; mesh.positions.len()];
    for i in 0..mesh.positions.len() {
        let o = owner[i];
        if h[o].is_nan() {
            let uv = mesh.uvs.first().map(|u| u[o]).unwrap_or(Vec2::ZERO);
            let x = height(o, mesh.positions[o], uv);
            h[o] = if x.is_finite() { x } else { 0.0 };
        }
        moved[i] = mesh.positions[o] + normals[o] * h[o];
    }
    mesh.positions = moved;
    // Area-weighted normals of the moved surface, accumulated per position.
    let mut acc: HashMap<[u32; 3], Vec3> = HashMap::new();
    for t in &mesh.indices {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
        let n = (b - a).cross(c - a);
        for p in [a, b, c] {
            *acc.entry(key(p)).or_insert(Vec3::ZERO) += n;
        }
    }
    let new_normals = mesh
        .positions
        .iter()
        .zip(&normals)
        .map(|(p, old)| {
            acc.get(&key(*p))
                .and_then(|n| n.try_normalize())
                .unwrap_or(*old)
        })
        .collect();
    mesh.normals = Some(new_normals);
    mesh.tangents = None;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate;
    use crate::mesh::topology;

    #[test]
    fn subdivision_quadruples_and_keeps_a_closed_mesh_closed() {
        let m = generate::icosphere(1.0, 1);
        let s = subdivide(&m, 2).unwrap();
        assert_eq!(s.indices.len(), m.indices.len() * 16);
        let r = topology::report(&s, false);
        assert!(
            r.is_manifold && r.is_watertight && r.is_consistently_oriented,
            "{r:?}"
        );
        // Euler's formula holds: V − E + F = 2 for the sphere.
        assert_eq!(r.euler_characteristic, 2);
    }

    #[test]
    fn subdivision_refuses_huge_outputs() {
        let m = generate::icosphere(1.0, 1);
        assert!(subdivide(&m, 12).is_err());
    }

    #[test]
    fn constant_displacement_grows_a_sphere() {
        let mut m = generate::icosphere(1.0, 3);
        // Phong tessellation keeps new points near the sphere (within 1 % here).
        let s = subdivide(&m, 2).unwrap();
        for p in &s.positions {
            assert!((p.length() - 1.0).abs() < 0.01, "{}", p.length());
        }
        displace(&mut m, |_, _, _| 0.25);
        for (p, n) in m.positions.iter().zip(m.normals.as_ref().unwrap()) {
            assert!((p.length() - 1.25).abs() < 1e-3, "{}", p.length());
            assert!(n.dot(p.normalize()) > 0.99);
        }
    }

    #[test]
    fn seam_copies_move_together() {
        // The UV sphere duplicates vertices along its seam: they must stay together.
        let mut m = generate::uv_sphere(1.0, 16, 8);
        displace(&mut m, |_, _, uv| uv.x * 0.3);
        let mut seen: HashMap<[u32; 3], usize> = HashMap::new();
        for p in &m.positions {
            *seen.entry(p.to_array().map(f32::to_bits)).or_default() += 1;
        }
        assert!(
            seen.values().any(|&c| c > 1),
            "seam copies should still coincide"
        );
    }
}
