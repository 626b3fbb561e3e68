//! The topology report computed the plain way — every triangle side sorted by edge, the fans
//! of each vertex, orientation flips propagated — kept as the independent reference the fast
//! report ([`super::report`]) is tested against.

use super::parts::{fans, flip_constraints, propagate_flips, sorted_sides, Csr, Dsu};
use super::TopologyReport;
use crate::mesh::Mesh;
use std::collections::HashMap;

/// The report by sorting every side (see the module).
pub(super) fn report(mesh: &Mesh, weld: bool) -> TopologyReport {
    // Vertex identity: index, or exact position with −0 folded onto +0.
    let (id, nv): (Vec<u32>, usize) = if weld {
        let mut map: HashMap<[u32; 3], u32> = HashMap::with_capacity(mesh.positions.len());
        let b = |x: f32| (if x == 0.0 { 0.0f32 } else { x }).to_bits();
        let id = mesh
            .positions
            .iter()
            .map(|p| {
                let n = map.len() as u32;
                *map.entry([b(p.x), b(p.y), b(p.z)]).or_insert(n)
            })
            .collect();
        (id, map.len())
    } else {
        (
            (0..mesh.positions.len() as u32).collect(),
            mesh.positions.len(),
        )
    };
    let (mut degenerate, mut zero_area) = (0, 0);
    let mut tris: Vec<[u32; 3]> = Vec::with_capacity(mesh.indices.len());
    for t in &mesh.indices {
        let v = t.map(|i| id[i as usize]);
        if v[0] == v[1] || v[1] == v[2] || v[0] == v[2] {
            degenerate += 1;
            continue;
        }
        let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
        if (b - a).cross(c - a).length_squared() == 0.0 {
            zero_area += 1;
        }
        tris.push(v);
    }
    // Duplicates: triangles with the same vertex set as an earlier one.
    let duplicates = {
        let mut keys: Vec<[u32; 3]> = tris
            .iter()
            .map(|t| {
                let mut k = *t;
                k.sort_unstable();
                k
            })
            .collect();
        keys.sort_unstable();
        keys.windows(2).filter(|w| w[0] == w[1]).count()
    };
    let f = tris.len();
    let (sides, runs) = sorted_sides(&tris);
    let e = runs.len() - 1;
    let valence = |k: usize| (runs[k + 1] - runs[k]) as usize;
    let boundary_edges = (0..e).filter(|&k| valence(k) == 1).count();
    let nonmanifold_edges = (0..e).filter(|&k| valence(k) >= 3).count();

    // Vertices used, and per vertex its triangles.
    let mut inc_pairs = Vec::with_capacity(f * 3);
    for (ti, t) in tris.iter().enumerate() {
        for &v in t {
            inc_pairs.push((v, ti as u32));
        }
    }
    let incident: Csr<u32> = Csr::new(nv, &inc_pairs);
    let used: Vec<u32> = (0..nv as u32)
        .filter(|&v| !incident.of(v).is_empty())
        .collect();
    let v = used.len();

    // Non-manifold vertices: ends of non-manifold edges, and vertices with several fans. At v,
    // two of its triangles are in one fan when linked through shared edges (v, w): sort the
    // (w, triangle) pairs of v and join the triangles with equal w.
    let mut nonmanifold_vertex = vec![false; nv];
    for k in 0..e {
        if valence(k) >= 3 {
            let s = sides[runs[k] as usize];
            nonmanifold_vertex[s.0 as usize] = true;
            nonmanifold_vertex[s.1 as usize] = true;
        }
    }
    let mut multi_fan = false;
    let mut buf: Vec<(u32, u32)> = Vec::new();
    for &vert in &used {
        let list = incident.of(vert);
        if list.len() < 2 {
            continue;
        }
        let (_, n_fans) = fans(vert, list, &tris, &mut buf);
        if n_fans > 1 {
            multi_fan = true;
            nonmanifold_vertex[vert as usize] = true;
        }
    }
    let nonmanifold_vertices = nonmanifold_vertex.iter().filter(|&&x| x).count();

    // Components (triangles linked by any shared edge) and orientation.
    let mut comp = Dsu::new(f);
    let mut consistent = true;
    for k in 0..e {
        let run = &sides[runs[k] as usize..runs[k + 1] as usize];
        for w in run.windows(2) {
            comp.union(w[0].2, w[1].2);
        }
        if run.len() == 2 && run[0].3 == run[1].3 {
            consistent = false;
        }
    }
    let roots: Vec<u32> = (0..f as u32).map(|t| comp.find(t)).collect();
    let mut comp_of_root = vec![u32::MAX; f];
    let mut components = 0usize;
    for &r in &roots {
        if comp_of_root[r as usize] == u32::MAX {
            comp_of_root[r as usize] = components as u32;
            components += 1;
        }
    }
    let comp_of = |t: u32| comp_of_root[roots[t as usize] as usize] as usize;

    // Orientability: 2-colour the triangles by flips over valence-2 edges.
    let nbrs = flip_constraints(f, &sides, &runs);
    let mut flip: Vec<Option<bool>> = vec![None; f];
    let mut orientable = true;
    let mut comp_orientable = vec![true; components];
    for start in 0..f {
        if flip[start].is_some() {
            continue;
        }
        let (_, ok) = propagate_flips(&nbrs, &mut flip, start as u32);
        if !ok {
            orientable = false;
            comp_orientable[comp_of(start as u32)] = false;
        }
    }

    let is_watertight = f > 0 && boundary_edges == 0 && nonmanifold_edges == 0;
    let is_manifold = is_watertight && nonmanifold_vertices == 0;
    let is_manifold_with_boundary = nonmanifold_edges == 0 && !multi_fan;

    // Boundary loops (for manifolds with boundary every boundary vertex has two boundary
    // edges): the components of the boundary-edge graph, each in its mesh component.
    let (boundary_loops, genus) = if is_manifold_with_boundary {
        let mut d = Dsu::new(nv);
        for k in 0..e {
            if valence(k) == 1 {
                let s = sides[runs[k] as usize];
                d.union(s.0, s.1);
            }
        }
        let mut loop_comp: HashMap<u32, usize> = HashMap::new();
        for k in 0..e {
            if valence(k) == 1 {
                let s = sides[runs[k] as usize];
                loop_comp.insert(d.find(s.0), comp_of(s.2));
            }
        }
        let loops = loop_comp.len();
        let (mut cv, mut ce, mut cf, mut cb) = (
            vec![0i64; components],
            vec![0i64; components],
            vec![0i64; components],
            vec![0i64; components],
        );
        for &vert in &used {
            cv[comp_of(incident.of(vert)[0])] += 1;
        }
        for k in 0..e {
            ce[comp_of(sides[runs[k] as usize].2)] += 1;
        }
        for t in 0..f as u32 {
            cf[comp_of(t)] += 1;
        }
        for &c in loop_comp.values() {
            cb[c] += 1;
        }
        let genus = comp_orientable.iter().all(|&o| o).then(|| {
            (0..components)
                .map(|c| (2 - (cv[c] - ce[c] + cf[c]) - cb[c]) / 2)
                .sum()
        });
        (Some(loops), genus)
    } else {
        (None, None)
    };

    TopologyReport {
        vertices: v,
        faces: f,
        edges: e,
        boundary_edges,
        nonmanifold_edges,
        nonmanifold_vertices,
        degenerate_faces: degenerate,
        zero_area_faces: zero_area,
        duplicate_faces: duplicates,
        components,
        boundary_loops,
        euler_characteristic: v as i64 - e as i64 + f as i64,
        genus,
        is_manifold,
        is_manifold_with_boundary,
        is_consistently_oriented: consistent,
        is_orientable: orientable,
        is_watertight,
    }
}
