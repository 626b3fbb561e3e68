//! Closing holes: the boundary loops of a mesh (its edges used by one triangle, §12.1.1), each
//! walked so that the triangles closing it turn the same way as the triangles around it, and
//! triangulated in its own plane (ear clipping, as for a file's polygons: `io::polygon`).
//!
//! Where two loops touch at a vertex (a pinch), the walk cuts the loop there into two, so each
//! loop closed is a simple polygon. A chain of boundary edges that does not close (around a
//! non-manifold or inconsistently oriented region) is left open.

use super::Mesh;
use crate::math::Vec3;
use std::collections::HashMap;

/// Loops of at most this many edges are ear-clipped from each corner in turn until the
/// triangulation adds no edge the mesh has; longer ones get one try.
const ROTATED_TRIES: usize = 64;

/// What [`fill`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Filled {
    pub filled: usize,
    pub triangles: usize,
    /// Loops longer than the limit, chains that do not close, and loops whose closing
    /// triangles would meet the mesh along an edge it has (making it non-manifold).
    pub left: usize,
}

/// How many triangles use each edge (its corners' positions, smaller first).
type Valence = HashMap<(u32, u32), u32>;

/// A boundary edge as the hole sees it: from `from` to `to`, the reverse of its triangle's.
struct HoleEdge {
    from: u32,
    to: u32,
    /// The vertex (attributes) of the triangle's corner at `from`.
    attribute: u32,
    triangle: usize,
}

/// The boundary loops of `topo` (triangles over positions), each a list of hole edges in
/// order, and the count of chains that do not close.
fn boundary_loops(topo: &[[u32; 3]], corners: &[[u32; 3]]) -> (Vec<Vec<HoleEdge>>, usize, Valence) {
    let mut valence = Valence::new();
    for t in topo {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *valence.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let mut edges = Vec::new();
    for (ti, (t, c)) in topo.iter().zip(corners).enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if valence[&(a.min(b), a.max(b))] == 1 {
                edges.push(HoleEdge {
                    from: b,
                    to: a,
                    attribute: c[(k + 1) % 3],
                    triangle: ti,
                });
            }
        }
    }
    let mut leaving: HashMap<u32, Vec<usize>> = HashMap::new();
    for (e, h) in edges.iter().enumerate() {
        leaving.entry(h.from).or_default().push(e);
    }
    let mut used = vec![false; edges.len()];
    let mut loops: Vec<Vec<usize>> = Vec::new();
    let mut open = 0;
    for e0 in 0..edges.len() {
        if used[e0] {
            continue;
        }
        used[e0] = true;
        let mut path = vec![e0];
        let mut on_path: HashMap<u32, usize> = HashMap::from([(edges[e0].from, 0)]);
        let mut at = edges[e0].to;
        while !path.is_empty() {
            if let Some(&i) = on_path.get(&at) {
                // Back at a vertex of the path: the edges since then close a loop.
                let lp = path.split_off(i);
                for &e in &lp {
                    on_path.remove(&edges[e].from);
                }
                loops.push(lp);
                continue;
            }
            let next = leaving
                .get(&at)
                .and_then(|out| out.iter().copied().find(|&e| !used[e]));
            let Some(e) = next else {
                open += 1;
                break;
            };
            used[e] = true;
            on_path.insert(at, path.len());
            path.push(e);
            at = edges[e].to;
        }
    }
    // Hand each loop its edges, in order.
    let mut slots: Vec<Option<HoleEdge>> = edges.into_iter().map(Some).collect();
    let loops = loops
        .into_iter()
        .map(|lp| lp.into_iter().filter_map(|e| slots[e].take()).collect())
        .collect();
    (loops, open, valence)
}

/// Closes the boundary loops of at most `max_edges` edges, appending their triangles to
/// `topo`, `corners` and `groups`. Each corner of a closing triangle is a new vertex in `work`:
/// a copy of the rim corner's attributes with the loop's own normal (Newell's), so that a cap
/// is shaded flat rather than with the side's normals.
pub(crate) fn fill(
    topo: &mut Vec<[u32; 3]>,
    corners: &mut Vec<[u32; 3]>,
    groups: &mut Vec<u32>,
    positions: &[Vec3],
    work: &mut Mesh,
    max_edges: usize,
) -> Filled {
    let (loops, open, mut edges) = boundary_loops(topo, corners);
    let key = |a: u32, b: u32| (a.min(b), a.max(b));
    let mut done = Filled {
        left: open,
        ..Default::default()
    };
    let mut tris = Vec::new();
    for lp in loops {
        let n = lp.len();
        if n < 3 {
            continue;
        }
        if n > max_edges {
            done.left += 1;
            continue;
        }
        let pts: Vec<Vec3> = lp.iter().map(|h| positions[h.from as usize]).collect();
        let normal = (0..n)
            .map(|i| pts[i].cross(pts[(i + 1) % n]))
            .sum::<Vec3>()
            .try_normalize()
            .unwrap_or(Vec3::Z);
        // A closing triangle's inner edge that the mesh already has (a one-sided sheet whose
        // rim is the whole sheet, closed along its own diagonal) would make it non-manifold:
        // ear clipping is tried from each corner of a short loop for a triangulation without one.
        let inner = |t: &[u32; 3]| {
            let t = *t;
            (0..3)
                .map(move |k| (t[k] as usize, t[(k + 1) % 3] as usize))
                .filter(move |&(a, b)| (a + 1) % n != b && (b + 1) % n != a)
        };
        let mut found = false;
        for start in 0..if n <= ROTATED_TRIES { n } else { 1 } {
            let poly: Vec<u32> = (0..n as u32)
                .map(|i| (i + start as u32) % n as u32)
                .collect();
            tris.clear();
            crate::io::polygon::triangulate(&poly, &pts, &mut tris);
            if !tris
                .iter()
                .flat_map(inner)
                .any(|(a, b)| edges.contains_key(&key(lp[a].from, lp[b].from)))
            {
                found = true;
                break;
            }
        }
        if !found {
            done.left += 1;
            continue;
        }
        let vertices: Vec<u32> = lp
            .iter()
            .map(|h| {
                let v = work.duplicate_vertex(h.attribute);
                if let Some(ns) = &mut work.normals {
                    ns[v as usize] = normal;
                }
                v
            })
            .collect();
        let group = groups[lp[0].triangle];
        for t in &tris {
            for k in 0..3 {
                let (a, b) = (lp[t[k] as usize].from, lp[t[(k + 1) % 3] as usize].from);
                *edges.entry(key(a, b)).or_default() += 1;
            }
        }
        for t in &tris {
            topo.push(t.map(|i| lp[i as usize].from));
            corners.push(t.map(|i| vertices[i as usize]));
            groups.push(group);
        }
        done.filled += 1;
        done.triangles += tris.len();
        debug_assert!(lp.windows(2).all(|w| w[0].to == w[1].from));
    }
    done
}

#[cfg(test)]
mod tests {
    use crate::mesh::generate;
    use crate::mesh::repair::{repair_with, RepairOptions};
    use crate::mesh::topology;

    fn fill(m: &crate::mesh::Mesh, max: Option<usize>) -> crate::mesh::repair::Repaired {
        repair_with(
            m,
            None,
            &RepairOptions {
                weld: true,
                fill_holes: true,
                max_hole_edges: max,
                ..Default::default()
            },
        )
    }

    #[test]
    fn an_open_cylinder_is_closed_by_two_flat_caps_facing_out() {
        // A sphere with its top and bottom rings of triangles removed: two 16-edge holes.
        let mut s = generate::uv_sphere(1.0, 16, 8);
        s.indices
            .retain(|t| t.iter().all(|&i| s.positions[i as usize].y.abs() < 0.99));
        let before = topology::report(&s, true);
        assert_eq!(before.boundary_loops, Some(2));
        let r = fill(&s, None);
        assert_eq!((r.report.holes_filled, r.report.holes_left), (2, 0));
        assert_eq!(r.report.hole_triangles, 2 * 14);
        let after = topology::report(&r.mesh, true);
        assert!(
            after.is_watertight && after.is_consistently_oriented,
            "{after:?}"
        );
        assert_eq!(after.genus, Some(0));
        // Outward (positive volume), and the caps' normals are the caps' planes': ±y.
        let m = &r.mesh;
        let vol: f64 = m
            .indices
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| m.positions[i as usize].as_dvec3());
                a.dot(b.cross(c))
            })
            .sum();
        assert!(vol > 0.0);
        let n = m.normals.as_ref().unwrap();
        for t in &m.indices[m.indices.len() - 28..] {
            for &i in t {
                let y = m.positions[i as usize].y;
                assert!(
                    (n[i as usize].y - y.signum()).abs() < 1e-5,
                    "{:?}",
                    n[i as usize]
                );
            }
        }
    }

    #[test]
    fn long_loops_are_left_open_when_asked() {
        let mut s = generate::uv_sphere(1.0, 16, 8);
        s.indices
            .retain(|t| t.iter().all(|&i| s.positions[i as usize].y < 0.99));
        let r = fill(&s, Some(8));
        assert_eq!((r.report.holes_filled, r.report.holes_left), (0, 1));
        let r = fill(&s, Some(16));
        assert_eq!((r.report.holes_filled, r.report.holes_left), (1, 0));
    }

    #[test]
    fn loops_touching_at_a_vertex_are_closed_apart() {
        use crate::math::Vec3;
        // A square of 4×4 quads with two holes meeting at the centre: the two middle quads of
        // the diagonal removed.
        let mut m = crate::mesh::Mesh::default();
        for j in 0..5 {
            for i in 0..5 {
                m.positions.push(Vec3::new(i as f32, j as f32, 0.0));
            }
        }
        for j in 0..4u32 {
            for i in 0..4u32 {
                if (i, j) == (1, 1) || (i, j) == (2, 2) {
                    continue;
                }
                let v = j * 5 + i;
                m.indices.push([v, v + 1, v + 6]);
                m.indices.push([v, v + 6, v + 5]);
            }
        }
        let r = repair_with(
            &m,
            None,
            &RepairOptions {
                fill_holes: true,
                max_hole_edges: Some(4),
                ..Default::default()
            },
        );
        assert_eq!((r.report.holes_filled, r.report.holes_left), (2, 1));
        assert_eq!(r.report.hole_triangles, 4);
        // Filled triangles face +z like the rest.
        for t in &r.mesh.indices {
            let [a, b, c] = t.map(|i| r.mesh.positions[i as usize]);
            assert!((b - a).cross(c - a).z > 0.0);
        }
    }
}
