//! Polygons of more than three corners (OBJ, PLY and OFF faces) into triangles: a fan when
//! the polygon is convex, else ear clipping in the polygon's plane, so that a concave face
//! (an L, a ring closed through a bridge to its hole) covers what it outlines and no more.
//!
//! The plane is Newell's (the polygon's vector area, robust for nearly flat polygons); the
//! polygon is projected onto the coordinate plane its normal is most along, oriented
//! counter-clockwise. An ear is a convex corner whose triangle holds no reflex corner of the
//! polygon (corners at the same place as the ear's own, as a bridge's two sides are, do not
//! count). The work is bounded: past 64·n² point tests, or for polygons of more than
//! [`MAX_EAR_CLIPPED`] corners, the rest is fanned.

use crate::math::Vec3;

/// Polygons with more corners than this are fanned.
pub const MAX_EAR_CLIPPED: usize = 1024;

/// Appends the triangles of polygon `poly` (indices into `positions`) to `out`: n − 2 of
/// them, always (a polygon with an index out of range or a non-finite corner is fanned; the
/// mesh's own checks report it).
pub(crate) fn triangulate(poly: &[u32], positions: &[Vec3], out: &mut Vec<[u32; 3]>) {
    if poly.len() < 3 {
        return;
    }
    if poly.len() == 3 || poly.len() > MAX_EAR_CLIPPED {
        return super::fan(poly, out);
    }
    let Some(pts) = projected(poly, positions) else {
        return super::fan(poly, out);
    };
    let n = poly.len();
    let turn = |a: usize, b: usize, c: usize| cross(pts[a], pts[b], pts[c]);
    if (0..n).all(|i| turn((i + n - 1) % n, i, (i + 1) % n) >= 0.0) {
        return super::fan(poly, out);
    }
    // Ear clipping over a ring of the remaining corners.
    let mut next: Vec<usize> = (0..n).map(|i| (i + 1) % n).collect();
    let mut prev: Vec<usize> = (0..n).map(|i| (i + n - 1) % n).collect();
    let mut left = n;
    let mut budget = 64 * n * n;
    let mut i = 0;
    let mut since_ear = 0;
    while left > 3 {
        let (a, c) = (prev[i], next[i]);
        let mut ear = turn(a, i, c) > 0.0;
        if ear {
            // No reflex corner of the rest inside (or on) the triangle a, i, c.
            let mut k = next[c];
            while k != a {
                budget = budget.saturating_sub(1);
                let p = pts[k];
                let at_corner = p == pts[a] || p == pts[i] || p == pts[c];
                if !at_corner
                    && turn(prev[k], k, next[k]) <= 0.0
                    && cross(pts[a], pts[i], p) >= 0.0
                    && cross(pts[i], pts[c], p) >= 0.0
                    && cross(pts[c], pts[a], p) >= 0.0
                {
                    ear = false;
                    break;
                }
                k = next[k];
            }
        }
        // A whole round without an ear (a degenerate or self-crossing polygon), or the work
        // budget spent: clip here anyway, so that n − 2 triangles always come out.
        if ear || since_ear > left || budget == 0 {
            out.push([poly[a], poly[i], poly[c]]);
            next[a] = c;
            prev[c] = a;
            left -= 1;
            since_ear = 0;
            i = a;
        } else {
            since_ear += 1;
            i = c;
        }
    }
    out.push([poly[prev[i]], poly[i], poly[next[i]]]);
}

/// Polygons that readers fanned as they went (before they had every position): each the
/// index of its first triangle and its number of corners, to be triangulated again by
/// [`Fanned::reclip`] once the positions are known.
#[derive(Default)]
pub(crate) struct Fanned(Vec<(usize, usize)>);

impl Fanned {
    /// Fans `poly` onto `out`, remembering it if it has more than three corners.
    pub(crate) fn fan(&mut self, poly: &[u32], out: &mut Vec<[u32; 3]>) {
        if poly.len() > 3 && poly.len() <= MAX_EAR_CLIPPED {
            self.0.push((out.len(), poly.len()));
        }
        super::fan(poly, out);
    }

    /// Triangulates every remembered polygon again (the same number of triangles, in place).
    pub(crate) fn reclip(&self, positions: &[Vec3], tris: &mut [[u32; 3]]) {
        let mut poly = Vec::new();
        let mut out = Vec::new();
        for &(first, n) in &self.0 {
            let fan = &tris[first..first + n - 2];
            poly.clear();
            poly.extend_from_slice(&fan[0]);
            poly.extend(fan[1..].iter().map(|t| t[2]));
            out.clear();
            triangulate(&poly, positions, &mut out);
            tris[first..first + n - 2].copy_from_slice(&out);
        }
    }
}

/// Twice the signed area of the 2D triangle a, b, c (positive counter-clockwise).
#[inline]
fn cross(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// The polygon's corners in its plane's 2D coordinates, counter-clockwise; None when an index
/// is out of range, a corner is not finite or the polygon has no area.
fn projected(poly: &[u32], positions: &[Vec3]) -> Option<Vec<[f64; 2]>> {
    let p: Vec<[f64; 3]> = poly
        .iter()
        .map(|&i| {
            let v = *positions.get(i as usize)?;
            v.is_finite()
                .then_some([v.x as f64, v.y as f64, v.z as f64])
        })
        .collect::<Option<_>>()?;
    // Newell's normal.
    let mut nrm = [0.0f64; 3];
    for (k, a) in p.iter().enumerate() {
        let b = p[(k + 1) % p.len()];
        nrm[0] += (a[1] - b[1]) * (a[2] + b[2]);
        nrm[1] += (a[2] - b[2]) * (a[0] + b[0]);
        nrm[2] += (a[0] - b[0]) * (a[1] + b[1]);
    }
    let axis = (0..3).max_by(|&i, &j| nrm[i].abs().total_cmp(&nrm[j].abs()))?;
    if nrm[axis] == 0.0 {
        return None;
    }
    // The other two axes, in the order that keeps the polygon counter-clockwise.
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    let (u, v) = if nrm[axis] > 0.0 { (u, v) } else { (v, u) };
    Some(p.iter().map(|q| [q[u], q[v]]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(tris: &[[u32; 3]], pos: &[Vec3]) -> f32 {
        tris.iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| pos[i as usize]);
                (b - a).cross(c - a).length() / 2.0
            })
            .sum()
    }

    /// An L (concave) tilted out of every axis plane: ear clipping covers its area exactly
    /// (a fan from the reflex corner's neighbour would cover more), with n − 2 triangles.
    #[test]
    fn a_concave_l_is_covered_exactly() {
        let l2 = [
            (0.0, 0.0),
            (2.0, 0.0),
            (2.0, 1.0),
            (1.0, 1.0),
            (1.0, 2.0),
            (0.0, 2.0),
        ];
        let u = Vec3::new(0.8, 0.36, -0.48).normalize();
        let v = Vec3::new(-0.28, 0.96, 0.1);
        let v = (v - u * u.dot(v)).normalize();
        for start in 0..6 {
            let pos: Vec<Vec3> = (0..6)
                .map(|k| {
                    let (x, y) = l2[(k + start) % 6];
                    u * x + v * y
                })
                .collect();
            let poly: Vec<u32> = (0..6).collect();
            for order in [poly.clone(), poly.iter().rev().copied().collect()] {
                let mut out = Vec::new();
                triangulate(&order, &pos, &mut out);
                assert_eq!(out.len(), 4);
                assert!(
                    (area(&out, &pos) - 3.0).abs() < 1e-5,
                    "{}",
                    area(&out, &pos)
                );
            }
        }
    }

    /// A square ring (outer 4×4, hole 2×2) as one polygon through a bridge: its area is 12.
    #[test]
    fn a_ring_through_a_bridge_keeps_its_hole() {
        let pos: Vec<Vec3> = [
            (0.0, 0.0),
            (4.0, 0.0),
            (4.0, 4.0),
            (0.0, 4.0),
            (0.0, 0.0), // back to the start, then over the bridge to the hole
            (1.0, 1.0),
            (1.0, 3.0),
            (3.0, 3.0),
            (3.0, 1.0),
            (1.0, 1.0),
        ]
        .iter()
        .map(|&(x, y)| Vec3::new(x, y, 0.0))
        .collect();
        let poly: Vec<u32> = (0..pos.len() as u32).collect();
        let mut out = Vec::new();
        triangulate(&poly, &pos, &mut out);
        assert_eq!(out.len(), poly.len() - 2);
        assert!(
            (area(&out, &pos) - 12.0).abs() < 1e-4,
            "{}",
            area(&out, &pos)
        );
    }

    /// A convex polygon is fanned as before; a degenerate one still gives n − 2 triangles.
    #[test]
    fn convex_is_a_fan_and_degenerate_still_gives_n_minus_2() {
        let pos: Vec<Vec3> = (0..7)
            .map(|k| {
                let a = k as f32 / 7.0 * std::f32::consts::TAU;
                Vec3::new(a.cos(), a.sin(), 0.0)
            })
            .collect();
        let poly: Vec<u32> = (0..7).collect();
        let mut out = Vec::new();
        triangulate(&poly, &pos, &mut out);
        let mut fan = Vec::new();
        crate::io::fan(&poly, &mut fan);
        assert_eq!(out, fan);
        let line = vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::X * 2.0,
            Vec3::X * 3.0,
            Vec3::Y * 0.0,
        ];
        let mut out = Vec::new();
        triangulate(&[0, 1, 2, 3, 4], &line, &mut out);
        assert_eq!(out.len(), 3);
    }
}
