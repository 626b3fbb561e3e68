//! Where a mesh's problems are (the edges, vertices and faces the report counts), for drawing
//! them.

use super::parts::{fans, flip_constraints, propagate_flips, sorted_sides, Csr};
use crate::mesh::Mesh;
use std::collections::HashMap;

/// Where a mesh's problems are, for drawing them: edges and vertices by position, faces by index
/// into `mesh.indices`.
#[derive(Clone, Debug, Default)]
pub struct Problems {
    pub boundary_edges: Vec<(crate::math::Vec3, crate::math::Vec3)>,
    pub nonmanifold_edges: Vec<(crate::math::Vec3, crate::math::Vec3)>,
    pub nonmanifold_vertices: Vec<crate::math::Vec3>,
    /// The triangles repair would flip to orient their component consistently (the minority).
    pub inconsistent_faces: Vec<usize>,
}

/// Locates the problems the report counts (same definitions; `weld` as in [`super::report`]).
pub fn problems(mesh: &Mesh, weld: bool) -> Problems {
    let b = |x: f32| (if x == 0.0 { 0.0f32 } else { x }).to_bits();
    let mut map: HashMap<[u32; 3], u32> = HashMap::new();
    let id: Vec<u32> = (0..mesh.positions.len())
        .map(|i| {
            if weld {
                let p = mesh.positions[i];
                let n = map.len() as u32;
                *map.entry([b(p.x), b(p.y), b(p.z)]).or_insert(n)
            } else {
                i as u32
            }
        })
        .collect();
    let nv = if weld {
        map.len()
    } else {
        mesh.positions.len()
    };
    // Kept triangles and where they came from; a position for every vertex id.
    let mut pos = vec![crate::math::Vec3::ZERO; nv];
    for (i, &v) in id.iter().enumerate() {
        pos[v as usize] = mesh.positions[i];
    }
    let (mut tris, mut origin) = (Vec::new(), Vec::new());
    for (k, t) in mesh.indices.iter().enumerate() {
        let v = t.map(|i| id[i as usize]);
        if v[0] != v[1] && v[1] != v[2] && v[0] != v[2] {
            tris.push(v);
            origin.push(k);
        }
    }
    let (sides, runs) = sorted_sides(&tris);
    let mut out = Problems::default();
    let mut nm_vertex = vec![false; nv];
    for w in runs.windows(2) {
        let run = &sides[w[0] as usize..w[1] as usize];
        let e = (pos[run[0].0 as usize], pos[run[0].1 as usize]);
        match run.len() {
            1 => out.boundary_edges.push(e),
            2 => {}
            _ => {
                out.nonmanifold_edges.push(e);
                nm_vertex[run[0].0 as usize] = true;
                nm_vertex[run[0].1 as usize] = true;
            }
        }
    }
    // Several fans at a vertex (as in the report).
    let mut inc = Vec::new();
    for (ti, t) in tris.iter().enumerate() {
        for &v in t {
            inc.push((v, ti as u32));
        }
    }
    let incident: Csr<u32> = Csr::new(nv, &inc);
    for vert in 0..nv as u32 {
        let list = incident.of(vert);
        if list.len() < 2 {
            continue;
        }
        let mut buf = Vec::new();
        if fans(vert, list, &tris, &mut buf).1 > 1 {
            nm_vertex[vert as usize] = true;
        }
    }
    out.nonmanifold_vertices = (0..nv).filter(|&v| nm_vertex[v]).map(|v| pos[v]).collect();
    // The minority of each consistently orientable piece.
    let nbrs = flip_constraints(tris.len(), &sides, &runs);
    let mut flip = vec![None; tris.len()];
    for start in 0..tris.len() {
        if flip[start].is_some() {
            continue;
        }
        let (piece, _) = propagate_flips(&nbrs, &mut flip, start as u32);
        let flipped: Vec<u32> = piece
            .iter()
            .copied()
            .filter(|&t| flip[t as usize] == Some(true))
            .collect();
        let minority = if flipped.len() * 2 > piece.len() {
            piece
                .iter()
                .copied()
                .filter(|&t| flip[t as usize] != Some(true))
                .collect()
        } else {
            flipped
        };
        out.inconsistent_faces
            .extend(minority.into_iter().map(|t| origin[t as usize]));
    }
    out
}
