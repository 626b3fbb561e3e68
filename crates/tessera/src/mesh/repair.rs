//! Mesh repair: remove degenerate and duplicate triangles, orient every orientable component
//! consistently (flipping its minority of triangles), and turn closed components outward (by
//! the sign of their enclosed volume). Each step reports what it changed.

use super::Mesh;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RepairReport {
    pub vertices_merged: usize,
    pub degenerate_removed: usize,
    pub duplicates_removed: usize,
    /// Triangles flipped to make their component consistently oriented.
    pub flipped_for_consistency: usize,
    /// Triangles flipped because their closed component faced inward.
    pub flipped_outward: usize,
    /// Components that cannot be oriented (left as they were, e.g. a Möbius band).
    pub non_orientable_components: usize,
    /// Vertex copies made to give each fan of a non-manifold vertex its own vertex.
    pub vertices_split: usize,
    /// Vertices no triangle used (any the file had, and those of removed triangles), dropped.
    pub unused_removed: usize,
}

/// Repairs a copy of `mesh`; with `weld`, exactly coincident vertices are merged first.
pub fn repair(mesh: &Mesh, weld: bool) -> (Mesh, RepairReport) {
    repair_with(mesh, weld, false)
}

/// Gives every fan of a vertex after the first its own copy of the vertex (all attributes), so
/// that vertices where surfaces only touch (a bowtie's pinch) become manifold. Returns the
/// number of copies made.
pub fn split_nonmanifold_vertices(m: &mut Mesh) -> usize {
    use super::topology::Csr;
    let nv = m.positions.len();
    let mut inc = Vec::new();
    for (ti, t) in m.indices.iter().enumerate() {
        for &v in t {
            inc.push((v, ti as u32));
        }
    }
    let incident: Csr<u32> = Csr::new(nv, &inc);
    let mut copies = 0;
    for vert in 0..nv as u32 {
        let list: Vec<u32> = incident.of(vert).to_vec();
        if list.len() < 2 {
            continue;
        }
        let mut buf = Vec::new();
        let (labels, _) = super::topology::fans(vert, &list, &m.indices, &mut buf);
        let first_root = labels[0];
        let mut copy_of_root: std::collections::HashMap<u32, u32> =
            std::collections::HashMap::new();
        for (li, &t) in list.iter().enumerate() {
            let root = labels[li];
            if root == first_root {
                continue;
            }
            let c = *copy_of_root.entry(root).or_insert_with(|| {
                copies += 1;
                m.positions.push(m.positions[vert as usize]);
                if let Some(n) = &mut m.normals {
                    n.push(n[vert as usize]);
                }
                for set in &mut m.uvs {
                    set.push(set[vert as usize]);
                }
                if let Some(c) = &mut m.colors {
                    c.push(c[vert as usize]);
                }
                if let Some(t) = &mut m.tangents {
                    t.push(t[vert as usize]);
                }
                m.positions.len() as u32 - 1
            });
            for v in &mut m.indices[t as usize] {
                if *v == vert {
                    *v = c;
                }
            }
        }
    }
    copies
}

/// [`repair`], optionally also splitting non-manifold vertices (one copy per extra fan).
pub fn repair_with(mesh: &Mesh, weld: bool, split_nonmanifold: bool) -> (Mesh, RepairReport) {
    let mut r = RepairReport::default();
    let mut m = if weld {
        let (w, merged) = super::weld::weld_positions(mesh, 0.0);
        r.vertices_merged = merged;
        w
    } else {
        mesh.clone()
    };
    // Degenerate and duplicate triangles.
    let before = m.indices.len();
    m.indices
        .retain(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
    r.degenerate_removed = before - m.indices.len();
    let mut seen = std::collections::HashSet::new();
    let before = m.indices.len();
    m.indices.retain(|t| {
        let mut k = *t;
        k.sort_unstable();
        seen.insert(k)
    });
    r.duplicates_removed = before - m.indices.len();
    if split_nonmanifold {
        r.vertices_split = split_nonmanifold_vertices(&mut m);
    }

    // Orientation: over valence-2 edges, neighbours must traverse their edge in opposite
    // directions; propagate flips component by component.
    let f = m.indices.len();
    let (sides, runs) = super::topology::sorted_sides(&m.indices);
    let nbrs = super::topology::flip_constraints(f, &sides, &runs);
    // Any shared edge links triangles into components; edges of valence ≠ 2 make them open.
    let mut open = vec![false; f];
    let mut pairs = Vec::new();
    for w in runs.windows(2) {
        let run = &sides[w[0] as usize..w[1] as usize];
        if run.len() != 2 {
            for s in run {
                open[s.2 as usize] = true;
            }
        }
        for p in run.windows(2) {
            pairs.push((p[0].2, p[1].2));
            pairs.push((p[1].2, p[0].2));
        }
    }
    let all_nbrs = super::topology::Csr::new(f, &pairs);
    let mut flip: Vec<Option<bool>> = vec![None; f];
    let mut visited = vec![false; f];
    for start in 0..f {
        if visited[start] {
            continue;
        }
        // The component (by any shared edge).
        let mut comp = vec![start as u32];
        visited[start] = true;
        let mut i = 0;
        while i < comp.len() {
            for &o in all_nbrs.of(comp[i]) {
                if !visited[o as usize] {
                    visited[o as usize] = true;
                    comp.push(o);
                }
            }
            i += 1;
        }
        // 2-colouring by flips (valence-2 edges only; a component may split into several
        // pieces here when joined only through non-manifold edges).
        let mut ok = true;
        for &s in &comp {
            if flip[s as usize].is_some() {
                continue;
            }
            let (piece, piece_ok) = super::topology::propagate_flips(&nbrs, &mut flip, s);
            ok &= piece_ok;
            // Flip the minority of the piece.
            let flips = piece
                .iter()
                .filter(|&&t| flip[t as usize] == Some(true))
                .count();
            if flips * 2 > piece.len() {
                for &t in &piece {
                    flip[t as usize] = flip[t as usize].map(|x| !x);
                }
            }
        }
        if !ok {
            r.non_orientable_components += 1;
            for &t in &comp {
                flip[t as usize] = Some(false);
            }
            continue;
        }
        for &t in &comp {
            if flip[t as usize] == Some(true) {
                m.indices[t as usize].swap(1, 2);
                r.flipped_for_consistency += 1;
            }
        }
        // Closed component: outward by the sign of its volume Σ p0·(p1 × p2) / 6.
        if comp.iter().all(|&t| !open[t as usize]) {
            let vol: f64 = comp
                .iter()
                .map(|&t| {
                    let [a, b, c] =
                        m.indices[t as usize].map(|i| m.positions[i as usize].as_dvec3());
                    a.dot(b.cross(c))
                })
                .sum();
            if vol < 0.0 {
                for &t in &comp {
                    m.indices[t as usize].swap(1, 2);
                }
                r.flipped_outward += comp.len();
            }
        }
    }
    let (m, unused) = super::weld::drop_unused_vertices(&m);
    r.unused_removed = unused;
    (m, r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{generate, topology};

    #[test]
    fn flipped_faces_are_restored_and_closed_meshes_face_out() {
        let (mut m, _) = crate::mesh::weld::weld_positions(&generate::uv_sphere(1.0, 16, 8), 0.0);
        // Flip a few faces, and turn everything inside out for good measure.
        for t in [0usize, 5, 17, 40] {
            m.indices[t].swap(1, 2);
        }
        let inside_out: Vec<[u32; 3]> = m.indices.iter().map(|t| [t[0], t[2], t[1]]).collect();
        for mesh in [
            m.clone(),
            Mesh {
                indices: inside_out,
                ..m.clone()
            },
        ] {
            assert!(!topology::report(&mesh, false).is_consistently_oriented);
            let (fixed, rep) = repair(&mesh, false);
            let t = topology::report(&fixed, false);
            assert!(t.is_consistently_oriented && t.is_manifold, "{rep:?}");
            // Outward: positive volume.
            let vol: f32 = fixed
                .indices
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|i| fixed.positions[i as usize]);
                    a.dot(b.cross(c))
                })
                .sum();
            assert!(vol > 0.0);
        }
    }

    #[test]
    fn bowtie_vertex_is_split() {
        use crate::math::Vec3;
        let bow = Mesh {
            positions: vec![
                Vec3::ZERO,
                Vec3::X,
                Vec3::new(1.0, 1.0, 0.0),
                -Vec3::X,
                Vec3::new(-1.0, -1.0, 0.0),
            ],
            indices: vec![[0, 1, 2], [0, 3, 4]],
            ..Default::default()
        };
        assert_eq!(topology::report(&bow, false).nonmanifold_vertices, 1);
        let (fixed, r) = repair_with(&bow, false, true);
        assert_eq!(r.vertices_split, 1);
        let t = topology::report(&fixed, false);
        assert_eq!((t.nonmanifold_vertices, t.vertices), (0, 6));
        assert!(t.is_manifold_with_boundary);
    }

    #[test]
    fn degenerate_and_duplicates_are_removed() {
        let mut m = generate::cube(1.0);
        m.indices.push(m.indices[0]);
        m.indices.push([0, 0, 1]);
        let (fixed, r) = repair(&m, true);
        assert_eq!(
            (
                r.degenerate_removed,
                r.duplicates_removed,
                r.vertices_merged
            ),
            (1, 1, 16)
        );
        assert_eq!(fixed.indices.len(), 12);
    }
}
