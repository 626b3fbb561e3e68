//! Tangent frames for tangent-space normal maps (§11.4.2): per vertex, the direction of
//! increasing u on the surface and the handedness of (t, b, n), computed with MikkTSpace (the
//! `bevy_mikktspace` crate, byte-identical to the reference C code) so that normal maps baked by
//! other tools with the same algorithm look right here.
//!
//! MikkTSpace gives one frame per triangle corner. Where the corners meeting at a vertex
//! disagree (a mirrored UV island, a UV seam that shares positions), the vertex is duplicated,
//! one copy per distinct frame.

use super::Mesh;
use crate::math::{Vec3, Vec4};
use std::collections::HashMap;

struct Corners<'a> {
    mesh: &'a Mesh,
    uv_set: usize,
    out: Vec<Vec4>,
}

impl bevy_mikktspace::Geometry for Corners<'_> {
    fn num_faces(&self) -> usize {
        self.mesh.indices.len()
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.positions[self.mesh.indices[face][vert] as usize].to_array()
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        let i = self.mesh.indices[face][vert] as usize;
        self.mesh
            .normals
            .as_ref()
            .map(|n| n[i].to_array())
            .unwrap_or([0.0, 0.0, 1.0])
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        let i = self.mesh.indices[face][vert] as usize;
        self.mesh.uvs[self.uv_set][i].to_array()
    }
    fn set_tangent(&mut self, ts: Option<bevy_mikktspace::TangentSpace>, face: usize, vert: usize) {
        // No frame (an isolated degenerate triangle): an arbitrary one, filled in below.
        self.out[face * 3 + vert] = ts
            .map(|t| Vec4::from_array(t.tangent_encoded()))
            .unwrap_or(Vec4::ZERO);
    }
}

/// Fills `mesh.tangents` from UV set `uv_set` with MikkTSpace (normals are computed first if
/// missing). Returns how many vertices were duplicated because their corners' frames differ.
/// A mesh without that UV set is left without tangents (returns 0); the renderer then uses the
/// frame of the texture coordinates' screen derivatives.
pub fn generate(mesh: &mut Mesh, uv_set: usize) -> usize {
    if mesh.uvs.len() <= uv_set || mesh.indices.is_empty() {
        return 0;
    }
    mesh.ensure_normals();
    let mut c = Corners {
        mesh,
        uv_set,
        out: vec![Vec4::ZERO; mesh.indices.len() * 3],
    };
    // The crate's error type has no variants: generation cannot fail.
    let _ = bevy_mikktspace::generate_tangents(&mut c);
    let corners = c.out;

    let n = mesh.positions.len();
    let mut tangents = vec![Vec4::ZERO; n];
    let mut assigned = vec![false; n];
    let mut copies: HashMap<(u32, [u32; 4]), u32> = HashMap::new();
    let mut added = 0;
    for (t, tri) in mesh.indices.clone().iter().enumerate() {
        for (k, &vi) in tri.iter().enumerate() {
            let mut tan = corners[t * 3 + k];
            if tan.truncate().length_squared() < 1e-12 {
                tan = fallback(mesh.normals.as_ref().map(|n| n[vi as usize]));
            }
            let v = vi as usize;
            if !assigned[v] {
                assigned[v] = true;
                tangents[v] = tan;
                continue;
            }
            if same(tangents[v], tan) {
                continue;
            }
            let key = (vi, tan.to_array().map(f32::to_bits));
            let copy = *copies.entry(key).or_insert_with(|| {
                added += 1;
                mesh.positions.push(mesh.positions[v]);
                if let Some(nr) = &mut mesh.normals {
                    nr.push(nr[v]);
                }
                for set in &mut mesh.uvs {
                    set.push(set[v]);
                }
                if let Some(c) = &mut mesh.colors {
                    c.push(c[v]);
                }
                tangents.push(tan);
                mesh.positions.len() as u32 - 1
            });
            mesh.indices[t][k] = copy;
        }
    }
    // Vertices no triangle uses still get a valid frame.
    for (v, done) in assigned.iter().enumerate() {
        if !done {
            tangents[v] = fallback(mesh.normals.as_ref().map(|n| n[v]));
        }
    }
    mesh.tangents = Some(tangents);
    added
}

/// Two frames the same for interpolation purposes (same handedness, directions within ~0.5°).
fn same(a: Vec4, b: Vec4) -> bool {
    a.w == b.w && a.truncate().dot(b.truncate()) > 0.99996
}

/// Any unit vector perpendicular to n, handedness +1.
fn fallback(n: Option<Vec3>) -> Vec4 {
    let n = n.unwrap_or(Vec3::Z).normalize_or(Vec3::Z);
    n.any_orthonormal_vector().extend(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate as gen;

    #[test]
    fn plane_tangents_follow_u_and_bitangents_v() {
        // The generated plane has u along +x and v along −z, normal +y.
        let mut m = gen::plane(2.0, 4, 1.0);
        assert_eq!(generate(&mut m, 0), 0);
        let n = m.normals.as_ref().unwrap();
        for (t, nv) in m.tangents.as_ref().unwrap().iter().zip(n) {
            assert!((t.truncate() - Vec3::X).length() < 1e-5, "{t}");
            let b = t.w * nv.cross(t.truncate());
            assert!((b - Vec3::NEG_Z).length() < 1e-5, "{b}");
        }
    }

    #[test]
    fn sphere_tangents_are_unit_and_perpendicular_to_the_normal() {
        let mut m = gen::uv_sphere(1.0, 32, 16);
        generate(&mut m, 0);
        let n = m.normals.as_ref().unwrap();
        let t = m.tangents.as_ref().unwrap();
        assert_eq!(t.len(), m.positions.len());
        m.validate().unwrap();
        for (t, n) in t.iter().zip(n) {
            assert!((t.truncate().length() - 1.0).abs() < 1e-3, "{t} at {n}");
            assert!(t.truncate().dot(*n).abs() < 1e-3);
        }
    }
}
