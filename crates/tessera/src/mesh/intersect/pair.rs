//! The narrow phase of the self-intersection search: whether two triangles meet, in double
//! precision. Two triangles are apart if one lies strictly on one side of the other's plane;
//! otherwise, if they are not coplanar, they meet exactly when an edge of one crosses the
//! other (the ends of their common segment lie on edges); if coplanar, when two edges cross or
//! a corner of one lies inside the other.

use glam::DVec3;

/// Whether two triangles meet (cross, touch or overlap).
pub fn triangles_meet(a: &[DVec3; 3], b: &[DVec3; 3]) -> bool {
    // The largest coordinate of the six corners, which scales both plane tests' tolerance.
    let size = a
        .iter()
        .chain(b.iter())
        .map(|p| p.abs().max_element())
        .fold(0.0, f64::max);
    // Signed distances (scaled) of each triangle's corners from the other's plane, with
    // values within rounding of zero taken as zero.
    let side = |n: DVec3, p0: DVec3, t: &[DVec3; 3]| -> [f64; 3] {
        let eps = n.length() * size * 1e-12;
        t.map(|p| {
            let s = n.dot(p - p0);
            if s.abs() <= eps {
                0.0
            } else {
                s
            }
        })
    };
    let apart = |d: &[f64; 3]| d.iter().all(|&x| x > 0.0) || d.iter().all(|&x| x < 0.0);
    let nb = (b[1] - b[0]).cross(b[2] - b[0]);
    let da = side(nb, b[0], a);
    if apart(&da) {
        return false;
    }
    let na = (a[1] - a[0]).cross(a[2] - a[0]);
    if apart(&side(na, a[0], b)) {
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
