//! Assigning texture coordinates to a mesh from a coordinate function (§11.2.1), and the seams
//! that brings (§11.2.5, Figure 11.17).
//!
//! Spherical and cylindrical maps jump from u ≈ 1 back to u ≈ 0 where atan2 wraps. A triangle
//! whose vertices lie on both sides of that meridian interpolates across the whole texture
//! (Figure 11.17, left) unless its vertices on the u ≈ 0 side are duplicated with u + 1 (right):
//! same positions, texture coordinates one period apart. Pole vertices, where u is undefined,
//! are likewise duplicated per triangle with the u of the triangle's other vertices.

use super::Mesh;
use crate::math::Vec2;
use crate::texture::TexCoordFn;
use std::collections::HashMap;

/// What [`assign_uvs`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SeamReport {
    /// Triangles that straddled the seam.
    pub seam_triangles: usize,
    /// Vertices added (duplicates at the seam and at the poles).
    pub added_vertices: usize,
}

/// Sets UV set 0 from `func` (spherical, cylindrical, planar, …) evaluated at each vertex's
/// object-space position. With `fix_seams`, vertices are duplicated along the u seam and at the
/// poles so that no triangle interpolates across the wrap; without, the mesh keeps its vertices
/// and the triangles across the seam show the artefact of Figure 11.17 (left).
pub fn assign_uvs(mesh: &mut Mesh, func: &TexCoordFn, fix_seams: bool) -> SeamReport {
    use crate::math::Vec3;
    let uvs: Vec<Vec2> = mesh
        .positions
        .iter()
        .map(|&p| func.eval(p, Vec3::ZERO, Vec3::ZERO).0)
        .collect();
    mesh.uvs = vec![uvs];
    let mut report = SeamReport::default();
    let wraps = matches!(func, TexCoordFn::Spherical(_) | TexCoordFn::Cylindrical(_));
    if !fix_seams || !wraps {
        if wraps {
            report.seam_triangles = mesh
                .indices
                .iter()
                .filter(|t| span(t.map(|i| mesh.uvs[0][i as usize].x)) > 0.5)
                .count();
        }
        return report;
    }
    let Some(&m) = func.matrix() else {
        return report; // UV and cube functions returned above
    };
    // A vertex is a pole when it lies on the map's axis (u undefined).
    let is_pole = |p: Vec3| {
        let q = m.transform_point3(p);
        q.x * q.x + q.y * q.y < 1e-12 * (1.0 + q.length_squared())
    };
    let mut dup: HashMap<(u32, u32), u32> = HashMap::new(); // (vertex, u shift as bits) → copy
    let n_before = mesh.positions.len();
    for t in 0..mesh.indices.len() {
        let tri = mesh.indices[t];
        let poles = tri.map(|i| is_pole(mesh.positions[i as usize]));
        // Unwrap the non-pole vertices first: if they straddle the seam, the ones near u = 0
        // move to u + 1.
        let mut us = tri.map(|i| mesh.uvs[0][i as usize].x);
        let (lo, hi) = (0..3)
            .filter(|&k| !poles[k])
            .fold((f32::MAX, f32::MIN), |(a, b), k| {
                (a.min(us[k]), b.max(us[k]))
            });
        let straddles = hi - lo > 0.5;
        if straddles {
            report.seam_triangles += 1;
            for k in 0..3 {
                if !poles[k] && us[k] < 0.5 {
                    us[k] += 1.0;
                }
            }
        }
        // A pole takes the mean u of the triangle's other vertices.
        for k in 0..3 {
            if poles[k] {
                let others: Vec<f32> = (0..3).filter(|&j| !poles[j]).map(|j| us[j]).collect();
                if !others.is_empty() {
                    us[k] = others.iter().sum::<f32>() / others.len() as f32;
                }
            }
        }
        for k in 0..3 {
            let i = tri[k];
            let (u, v) = (us[k], mesh.uvs[0][i as usize].y);
            if u == mesh.uvs[0][i as usize].x {
                continue;
            }
            let copy = *dup.entry((i, u.to_bits())).or_insert_with(|| {
                let c = mesh.duplicate_vertex(i);
                mesh.uvs[0][c as usize] = Vec2::new(u, v);
                c
            });
            mesh.indices[t][k] = copy;
        }
    }
    report.added_vertices = mesh.positions.len() - n_before;
    report
}

fn span(u: [f32; 3]) -> f32 {
    u.iter().cloned().fold(f32::MIN, f32::max) - u.iter().cloned().fold(f32::MAX, f32::min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Mat4;
    use crate::mesh::{generate, weld::weld_positions};

    /// A sphere with shared vertices everywhere (the generator's seam column welded away), and
    /// the spherical map about +Y (the text's map has z as the pole; the frame turns y into z).
    fn welded_sphere() -> (Mesh, TexCoordFn) {
        let (m, _) = weld_positions(&generate::uv_sphere(1.0, 24, 12), 1e-5);
        let frame = Mat4::from_cols_array_2d(&[
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ]);
        (m, TexCoordFn::Spherical(frame))
    }

    #[test]
    fn broken_seam_has_triangles_across_the_texture() {
        let (mut m, f) = welded_sphere();
        let r = assign_uvs(&mut m, &f, false);
        // Two per band of the 24×12 sphere next to the meridian, at least.
        assert!(r.seam_triangles >= 20, "{r:?}");
        assert_eq!(r.added_vertices, 0);
    }

    #[test]
    fn fixed_seam_has_none_and_keeps_positions() {
        let (mut m, f) = welded_sphere();
        let before: Vec<_> = m
            .indices
            .iter()
            .map(|t| t.map(|i| m.positions[i as usize]))
            .collect();
        let r = assign_uvs(&mut m, &f, true);
        assert!(r.added_vertices > 0);
        m.validate().unwrap();
        for (t, old) in m.indices.iter().zip(&before) {
            // Same triangle in space …
            assert_eq!(t.map(|i| m.positions[i as usize]), *old);
            // … and no triangle spans more than half the texture any more.
            assert!(
                span(t.map(|i| m.uvs[0][i as usize].x)) <= 0.5,
                "{t:?} {:?} {:?}",
                t.map(|i| m.uvs[0][i as usize]),
                t.map(|i| m.positions[i as usize])
            );
        }
    }
}
