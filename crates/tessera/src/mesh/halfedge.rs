//! The half-edge structure (chapter 12): every triangle side is a half-edge with its origin
//! vertex, face, next half-edge in the face and twin (the opposite half-edge of the neighbour);
//! each vertex keeps one outgoing half-edge. Built in expected O(n) time with a hash map.
//!
//! Non-manifold input is represented, never followed forever: an edge with other than one
//! half-edge each way (a third face, or two faces traversing it the same way) leaves its
//! half-edges without twins and is counted; every walk is bounded by the number of half-edges.

use super::Mesh;

/// No half-edge (boundary, or not connected).
pub const NONE: u32 = u32::MAX;

/// # Example
///
/// The one-ring of the apex of a square pyramid (§12.1.3): its four neighbours and four faces,
/// walked from half-edge to twin.
///
/// ```
/// use tessera::math::Vec3;
/// use tessera::mesh::{halfedge::HalfEdgeMesh, Mesh};
///
/// let m = Mesh {
///     positions: vec![Vec3::Y, Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 0.0, -1.0), Vec3::new(1.0, 0.0, 1.0), Vec3::new(-1.0, 0.0, 1.0)],
///     indices: vec![[0, 2, 1], [0, 3, 2], [0, 4, 3], [0, 1, 4], [1, 2, 3], [1, 3, 4]],
///     ..Default::default()
/// };
/// let he = HalfEdgeMesh::new(&m);
/// assert_eq!(he.unpaired_edges, 0);
/// let (mut neighbours, mut faces) = he.one_ring(0);
/// neighbours.sort();
/// faces.sort();
/// assert_eq!(neighbours, vec![1, 2, 3, 4]);
/// assert_eq!(faces, vec![0, 1, 2, 3]);
/// ```
#[derive(Clone, Debug)]
pub struct HalfEdgeMesh {
    /// Half-edge h = 3f + k runs from `vertex[h]` to `vertex[next[h]]` along face f.
    pub vertex: Vec<u32>,
    pub twin: Vec<u32>,
    /// One outgoing half-edge per vertex (a boundary one when the vertex is on a boundary).
    pub outgoing: Vec<u32>,
    /// Edges whose half-edges could not be paired (third faces or opposite-wound pairs).
    pub unpaired_edges: usize,
    /// Triangles dropped for repeating a vertex.
    pub degenerate_faces: usize,
}

impl HalfEdgeMesh {
    /// Builds the structure on vertex indices (weld first to join split vertices).
    pub fn new(mesh: &Mesh) -> HalfEdgeMesh {
        let tris: Vec<[u32; 3]> = mesh
            .indices
            .iter()
            .copied()
            .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
            .collect();
        let degenerate_faces = mesh.indices.len() - tris.len();
        let n = tris.len() * 3;
        let mut vertex = Vec::with_capacity(n);
        for t in &tris {
            vertex.extend_from_slice(t);
        }
        // Pair half-edges by sorting them on their unordered edge: an edge with exactly one
        // half-edge each way gets twins; one half-edge alone is a boundary; anything else is
        // left unpaired and counted.
        let (sides, runs) = super::topology::sorted_sides(&tris);
        let mut twin = vec![NONE; n];
        let mut unpaired = 0;
        for w in runs.windows(2) {
            let run = &sides[w[0] as usize..w[1] as usize];
            if run.len() == 2 && run[0].3 != run[1].3 {
                // The half-edge of side k of triangle t is 3t + k; find k from the vertices.
                let he = |s: &(u32, u32, u32, bool)| {
                    let t = s.2;
                    let (from, _) = if s.3 { (s.0, s.1) } else { (s.1, s.0) };
                    // A side always starts at one of its triangle's corners.
                    let k = (0..3)
                        .find(|&k| vertex[(3 * t + k) as usize] == from)
                        .unwrap_or(0);
                    3 * t + k
                };
                let (a, b) = (he(&run[0]), he(&run[1]));
                twin[a as usize] = b;
                twin[b as usize] = a;
            } else if run.len() != 1 {
                unpaired += 1;
            }
        }
        let mut outgoing = vec![NONE; mesh.positions.len()];
        for h in 0..n as u32 {
            let v = vertex[h as usize] as usize;
            if outgoing[v] == NONE || twin[h as usize] == NONE {
                outgoing[v] = h;
            }
        }
        HalfEdgeMesh {
            vertex,
            twin,
            outgoing,
            unpaired_edges: unpaired,
            degenerate_faces,
        }
    }

    pub fn face(&self, h: u32) -> u32 {
        h / 3
    }

    /// The vertex a half-edge points to.
    pub fn head(&self, h: u32) -> u32 {
        self.vertex[next(h) as usize]
    }

    /// The faces on the edge of half-edge h: its own and, unless h is a boundary (or unpaired),
    /// its twin's.
    pub fn edge_faces(&self, h: u32) -> (u32, Option<u32>) {
        let t = self.twin[h as usize];
        (self.face(h), (t != NONE).then(|| self.face(t)))
    }

    /// The faces sharing a side with face f (None across boundaries or unpaired edges).
    pub fn face_neighbours(&self, f: u32) -> [Option<u32>; 3] {
        [0, 1, 2].map(|k| {
            let t = self.twin[(3 * f + k) as usize];
            (t != NONE).then_some(t / 3)
        })
    }

    /// The one-ring of vertex v: its neighbouring vertices and faces in order around it
    /// (counter-clockwise for consistently oriented meshes). For a boundary vertex the ring
    /// starts at the boundary and is open. Walks are bounded, so bad input cannot loop.
    pub fn one_ring(&self, v: u32) -> (Vec<u32>, Vec<u32>) {
        let (mut verts, mut faces) = (Vec::new(), Vec::new());
        let start = match self.outgoing.get(v as usize) {
            Some(&h) if h != NONE => h,
            _ => return (verts, faces),
        };
        let limit = self.vertex.len();
        let mut h = start;
        for _ in 0..=limit {
            verts.push(self.head(h));
            faces.push(self.face(h));
            // Around v: the previous half-edge of the face points into v; its twin leaves v.
            let prev = next(next(h));
            let t = self.twin[prev as usize];
            if t == NONE {
                verts.push(self.vertex[prev as usize]);
                break;
            }
            h = t;
            if h == start {
                break;
            }
        }
        (verts, faces)
    }

    /// Boundary loops as vertex cycles (for manifolds with boundary; walks are bounded).
    pub fn boundary_loops(&self) -> Vec<Vec<u32>> {
        let n = self.vertex.len();
        let mut used = vec![false; n];
        let mut loops = Vec::new();
        for h0 in 0..n as u32 {
            if self.twin[h0 as usize] != NONE || used[h0 as usize] {
                continue;
            }
            let mut lp = Vec::new();
            let mut h = h0;
            for _ in 0..=n {
                used[h as usize] = true;
                lp.push(self.vertex[h as usize]);
                // The next boundary half-edge leaves head(h): turn around it until one has no twin.
                let mut g = next(h);
                let mut steps = 0;
                while self.twin[g as usize] != NONE && steps <= n {
                    g = next(self.twin[g as usize]);
                    steps += 1;
                }
                if steps > n || g == h0 || used[g as usize] {
                    break;
                }
                h = g;
            }
            loops.push(lp);
        }
        loops
    }
}

/// The next half-edge in the same triangle.
#[inline]
pub fn next(h: u32) -> u32 {
    if h % 3 == 2 {
        h - 2
    } else {
        h + 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{generate, weld::weld_positions};

    #[test]
    fn closed_mesh_has_every_twin_and_full_rings() {
        let (m, _) = weld_positions(&generate::uv_sphere(1.0, 12, 6), 0.0);
        let he = HalfEdgeMesh::new(&m);
        assert_eq!(he.unpaired_edges, 0);
        assert!(he.twin.iter().all(|&t| t != NONE));
        for (h, &t) in he.twin.iter().enumerate() {
            assert_eq!(he.twin[t as usize], h as u32);
            assert_eq!(he.vertex[t as usize], he.head(h as u32));
        }
        // A ring vertex of the sphere has 6 neighbours (quads split into two triangles).
        let (verts, faces) = he.one_ring(12 + 3);
        assert_eq!((verts.len(), faces.len()), (6, 6));
        assert!(he.boundary_loops().is_empty());
    }

    #[test]
    fn plane_boundary_loop_and_open_rings() {
        let m = generate::plane(1.0, 3, 1.0);
        let he = HalfEdgeMesh::new(&m);
        let loops = he.boundary_loops();
        assert_eq!(loops.len(), 1);
        assert_eq!(loops[0].len(), 12, "4 sides of 3 edges");
        // A corner vertex: its ring is open and has one or two faces.
        let (_, faces) = he.one_ring(0);
        assert!(!faces.is_empty() && faces.len() <= 2);
        assert_eq!(
            he.face_neighbours(0).iter().filter(|n| n.is_some()).count(),
            2
        );
    }

    #[test]
    fn non_manifold_input_is_reported_not_followed() {
        // A fin: three triangles on one edge, and a degenerate one.
        let m = Mesh {
            positions: vec![
                crate::math::Vec3::ZERO,
                crate::math::Vec3::X,
                crate::math::Vec3::Y,
                crate::math::Vec3::Z,
                -crate::math::Vec3::Y,
            ],
            indices: vec![[0, 1, 2], [1, 0, 3], [0, 1, 4], [2, 2, 3]],
            ..Default::default()
        };
        let he = HalfEdgeMesh::new(&m);
        assert_eq!(he.degenerate_faces, 1);
        assert_eq!(he.unpaired_edges, 1);
        for v in 0..5 {
            let _ = he.one_ring(v); // terminates
        }
        let _ = he.boundary_loops();
    }
}
