//! Edge–face adjacency: for every edge of a triangle mesh, the triangles that have it as a side.
//! Edges are keyed by vertex *position* (exactly equal positions, −0 = +0), so meshes whose
//! vertices are split for normals or texture seams are still connected across those splits.

use super::Mesh;
use crate::math::Vec3;
use std::collections::HashMap;

/// One edge and the triangles on it (1: boundary, 2: manifold, ≥ 3: non-manifold).
#[derive(Clone, Debug, PartialEq)]
pub struct Edge {
    /// Vertex indices of one triangle's copy of the edge (positions `a`, `b`).
    pub a: u32,
    pub b: u32,
    pub faces: Vec<u32>,
}

/// The edges of a mesh with their faces.
#[derive(Clone, Debug, Default)]
pub struct EdgeFaces {
    pub edges: Vec<Edge>,
}

fn key(p: Vec3) -> [u32; 3] {
    let b = |x: f32| (if x == 0.0 { 0.0f32 } else { x }).to_bits();
    [b(p.x), b(p.y), b(p.z)]
}

impl EdgeFaces {
    /// Builds the adjacency in expected O(n) time with a hash map. Degenerate triangle sides
    /// (both ends at the same position) are skipped.
    pub fn new(mesh: &Mesh) -> EdgeFaces {
        let mut map: HashMap<([u32; 3], [u32; 3]), usize> =
            HashMap::with_capacity(mesh.indices.len() * 3 / 2);
        let mut edges: Vec<Edge> = Vec::new();
        for (f, t) in mesh.indices.iter().enumerate() {
            for k in 0..3 {
                let (i, j) = (t[k], t[(k + 1) % 3]);
                let (ki, kj) = (
                    key(mesh.positions[i as usize]),
                    key(mesh.positions[j as usize]),
                );
                if ki == kj {
                    continue;
                }
                let k2 = if ki < kj { (ki, kj) } else { (kj, ki) };
                let e = *map.entry(k2).or_insert_with(|| {
                    edges.push(Edge {
                        a: i,
                        b: j,
                        faces: Vec::with_capacity(2),
                    });
                    edges.len() - 1
                });
                edges[e].faces.push(f as u32);
            }
        }
        EdgeFaces { edges }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate;

    #[test]
    fn closed_cube_has_twelve_manifold_edges_plus_diagonals() {
        // 12 cube edges + 6 face diagonals, every one shared by exactly two triangles, even though
        // the generator splits vertices per face.
        let e = EdgeFaces::new(&generate::cube(1.0));
        assert_eq!(e.edges.len(), 18);
        assert!(e.edges.iter().all(|e| e.faces.len() == 2));
    }

    #[test]
    fn plane_boundary() {
        let e = EdgeFaces::new(&generate::plane(1.0, 2, 1.0));
        let boundary = e.edges.iter().filter(|e| e.faces.len() == 1).count();
        assert_eq!(boundary, 8);
    }
}
