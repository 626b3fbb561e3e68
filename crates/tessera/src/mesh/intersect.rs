//! Self-intersections: pairs of triangles of a mesh that share no corner and yet meet (cross,
//! touch or overlap), found with a BVH (§12.3's other use, collision detection): each
//! triangle asks the hierarchy for the triangles whose boxes meet its own, and each such pair
//! is tested exactly. Triangles sharing a corner position (even through different vertex
//! indices, as in an unwelded STL) are neighbours and not tested.
//!
//! The pair test, in double precision: two triangles are apart if one lies strictly on one
//! side of the other's plane; otherwise, if they are not coplanar, they meet exactly when an
//! edge of one crosses the other (the ends of their common segment lie on edges); if
//! coplanar, when two edges cross or a corner of one lies inside the other.

use super::Mesh;
use crate::accel::Bvh;
use crate::math::{Aabb, Vec3};
use glam::DVec3;
use rayon::prelude::*;

/// The pairs (i, j), i < j, of triangles that meet without sharing a corner, in order.
/// Degenerate triangles (zero area) are left out.
pub fn self_intersections(mesh: &Mesh) -> crate::Result<Vec<[u32; 2]>> {
    // The same corner position is the same corner, whatever the index.
    let (corner, _) = super::weld::position_classes(&mesh.positions, 0.0);
    let tris: Vec<[Vec3; 3]> = mesh
        .indices
        .iter()
        .map(|t| t.map(|i| mesh.positions.get(i as usize).copied().unwrap_or(Vec3::NAN)))
        .collect();
    let bvh = Bvh::build(&tris)?;
    let d = |p: Vec3| DVec3::new(p.x as f64, p.y as f64, p.z as f64);
    let mut pairs: Vec<[u32; 2]> = (0..tris.len())
        .into_par_iter()
        .flat_map_iter(|i| {
            let t = &tris[i];
            let mut found = Vec::new();
            let area = (t[1] - t[0]).cross(t[2] - t[0]).length_squared();
            if !(area > 0.0) || !t.iter().all(|p| p.is_finite()) {
                return found;
            }
            let ci = mesh.indices[i].map(|v| corner.get(v as usize).copied().unwrap_or(u32::MAX));
            let b = Aabb {
                min: t[0].min(t[1]).min(t[2]),
                max: t[0].max(t[1]).max(t[2]),
            };
            let a = t.map(d);
            bvh.overlapping(&b, |j| {
                let j = j as usize;
                if j <= i {
                    return;
                }
                let cj =
                    mesh.indices[j].map(|v| corner.get(v as usize).copied().unwrap_or(u32::MAX));
                if ci.iter().any(|c| cj.contains(c)) {
                    return;
                }
                let u = &tris[j];
                if !((u[1] - u[0]).cross(u[2] - u[0]).length_squared() > 0.0) {
                    return;
                }
                if triangles_meet(&a, &u.map(d)) {
                    found.push([i as u32, j as u32]);
                }
            });
            found
        })
        .collect();
    pairs.sort_unstable();
    Ok(pairs)
}

/// Whether two triangles meet (cross, touch or overlap).
pub fn triangles_meet(a: &[DVec3; 3], b: &[DVec3; 3]) -> bool {
    let na = (a[1] - a[0]).cross(a[2] - a[0]);
    let nb = (b[1] - b[0]).cross(b[2] - b[0]);
    // Signed distances (scaled) of each triangle's corners from the other's plane, with
    // values within rounding of zero taken as zero.
    let scale = |n: DVec3, t: &[DVec3; 3], o: &[DVec3; 3]| {
        let size = t
            .iter()
            .chain(o.iter())
            .map(|p| p.abs().max_element())
            .fold(0.0, f64::max);
        n.length() * size * 1e-12
    };
    let side = |n: DVec3, p0: DVec3, t: &[DVec3; 3], eps: f64| -> [f64; 3] {
        t.map(|p| {
            let s = n.dot(p - p0);
            if s.abs() <= eps {
                0.0
            } else {
                s
            }
        })
    };
    let ea = scale(nb, b, a);
    let da = side(nb, b[0], a, ea);
    if da.iter().all(|&x| x > 0.0) || da.iter().all(|&x| x < 0.0) {
        return false;
    }
    let eb = scale(na, a, b);
    let db = side(na, a[0], b, eb);
    if db.iter().all(|&x| x > 0.0) || db.iter().all(|&x| x < 0.0) {
        return false;
    }
    if da.iter().all(|&x| x == 0.0) {
        return coplanar_meet(a, b, na);
    }
    (0..3).any(|k| segment_meets_triangle(a[k], a[(k + 1) % 3], b))
        || (0..3).any(|k| segment_meets_triangle(b[k], b[(k + 1) % 3], a))
}

/// Whether segment pq meets triangle t (Möller–Trumbore with the segment's parameter in
/// [0, 1] and the barycentrics in [0, 1], so touching counts).
fn segment_meets_triangle(p: DVec3, q: DVec3, t: &[DVec3; 3]) -> bool {
    let dir = q - p;
    let (e1, e2) = (t[1] - t[0], t[2] - t[0]);
    let h = dir.cross(e2);
    let det = e1.dot(h);
    let tol = 1e-12 * e1.length() * e2.length() * dir.length();
    if det.abs() <= tol {
        return false; // parallel to the plane: the other triangle's edges decide
    }
    let inv = 1.0 / det;
    let s = p - t[0];
    let u = s.dot(h) * inv;
    let qv = s.cross(e1);
    let v = dir.dot(qv) * inv;
    let w = e2.dot(qv) * inv;
    let e = 1e-12;
    u >= -e && v >= -e && u + v <= 1.0 + e && (-e..=1.0 + e).contains(&w)
}

/// Two triangles in one plane (normal n) meet: an edge of one crosses an edge of the other,
/// or a corner of one lies in the other.
fn coplanar_meet(a: &[DVec3; 3], b: &[DVec3; 3], n: DVec3) -> bool {
    // Drop the normal's largest axis.
    let m = n.abs();
    let (x, y) = if m.x >= m.y && m.x >= m.z {
        (1, 2)
    } else if m.y >= m.z {
        (0, 2)
    } else {
        (0, 1)
    };
    let p = |v: DVec3| (v[x], v[y]);
    let (a2, b2) = (a.map(p), b.map(p));
    let orient = |o: (f64, f64), s: (f64, f64), t: (f64, f64)| {
        (s.0 - o.0) * (t.1 - o.1) - (s.1 - o.1) * (t.0 - o.0)
    };
    let cross = |p1, p2, q1, q2| {
        let (d1, d2) = (orient(q1, q2, p1), orient(q1, q2, p2));
        let (d3, d4) = (orient(p1, p2, q1), orient(p1, p2, q2));
        d1 * d2 <= 0.0 && d3 * d4 <= 0.0 && !(d1 == 0.0 && d2 == 0.0 && d3 == 0.0 && d4 == 0.0)
    };
    for i in 0..3 {
        for j in 0..3 {
            if cross(a2[i], a2[(i + 1) % 3], b2[j], b2[(j + 1) % 3]) {
                return true;
            }
        }
    }
    let inside = |pt: (f64, f64), t: &[(f64, f64); 3]| {
        let s = [
            orient(t[0], t[1], pt),
            orient(t[1], t[2], pt),
            orient(t[2], t[0], pt),
        ];
        s.iter().all(|&v| v >= 0.0) || s.iter().all(|&v| v <= 0.0)
    };
    inside(a2[0], &b2) || inside(b2[0], &a2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate;

    fn join(a: &Mesh, b: &Mesh, shift: Vec3) -> Mesh {
        let mut m = a.clone();
        let base = m.positions.len() as u32;
        m.positions.extend(b.positions.iter().map(|&p| p + shift));
        m.indices
            .extend(b.indices.iter().map(|t| t.map(|i| i + base)));
        m.normals = None;
        m.uvs.clear();
        m
    }

    #[test]
    fn closed_meshes_do_not_intersect_themselves() {
        for m in [
            generate::uv_sphere(1.0, 32, 16),
            generate::torus(1.0, 0.3, 40, 20),
            generate::cube(1.0),
        ] {
            assert_eq!(
                self_intersections(&m).unwrap(),
                Vec::<[u32; 2]>::new(),
                "{}",
                m.name
            );
        }
    }

    #[test]
    fn interpenetrating_spheres_intersect_along_their_circle() {
        let s = generate::uv_sphere(1.0, 24, 12);
        let m = join(&s, &s, Vec3::new(1.0, 0.1, 0.05));
        let pairs = self_intersections(&m).unwrap();
        // Against testing every pair of non-neighbouring triangles.
        let n = s.indices.len();
        let d = |p: Vec3| DVec3::new(p.x as f64, p.y as f64, p.z as f64);
        let tri = |k: usize| m.indices[k].map(|i| d(m.positions[i as usize]));
        let mut brute = Vec::new();
        for i in 0..n {
            for j in n..2 * n {
                if triangles_meet(&tri(i), &tri(j)) {
                    brute.push([i as u32, j as u32]);
                }
            }
        }
        assert!(!brute.is_empty());
        assert_eq!(pairs, brute);
        // Moved apart, they do not meet.
        assert!(self_intersections(&join(&s, &s, Vec3::new(2.5, 0.0, 0.0)))
            .unwrap()
            .is_empty());
    }

    #[test]
    fn the_pair_test_knows_crossing_touching_and_coplanar_cases() {
        let v = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
        let a = [v(0.0, 0.0, 0.0), v(2.0, 0.0, 0.0), v(0.0, 2.0, 0.0)];
        // Piercing through the middle.
        assert!(triangles_meet(
            &a,
            &[v(0.5, 0.5, -1.0), v(0.5, 0.5, 1.0), v(0.6, 0.2, 1.0)]
        ));
        // Above the plane.
        assert!(!triangles_meet(
            &a,
            &[v(0.5, 0.5, 0.1), v(0.5, 0.6, 1.0), v(0.6, 0.2, 1.0)]
        ));
        // Crossing the plane beside the triangle.
        assert!(!triangles_meet(
            &a,
            &[v(3.0, 3.0, -1.0), v(3.0, 3.0, 1.0), v(3.5, 3.0, 1.0)]
        ));
        // Touching with a corner.
        assert!(triangles_meet(
            &a,
            &[v(0.5, 0.5, 0.0), v(0.5, 0.6, 1.0), v(0.6, 0.2, 1.0)]
        ));
        // Coplanar and overlapping; coplanar and apart.
        assert!(triangles_meet(
            &a,
            &[v(1.0, 1.0, 0.0), v(-1.0, 0.5, 0.0), v(0.5, -1.0, 0.0)]
        ));
        assert!(!triangles_meet(
            &a,
            &[v(3.0, 3.0, 0.0), v(4.0, 3.0, 0.0), v(3.0, 4.0, 0.0)]
        ));
        // One inside the other, coplanar.
        assert!(triangles_meet(
            &a,
            &[v(0.2, 0.2, 0.0), v(0.4, 0.2, 0.0), v(0.2, 0.4, 0.0)]
        ));
    }
}
