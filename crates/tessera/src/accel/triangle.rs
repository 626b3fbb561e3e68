//! The watertight ray–triangle test of Woop, Benthin and Wald (JCGT 2013), as pbrt-v3 and
//! Embree's robust mode use it: the triangle is moved into a frame where the ray runs along
//! +z from the origin, and the three 2D edge functions U, V, W of its projected corners decide
//! the hit. Two triangles sharing an edge compute that edge's function from the same two
//! corners in the same order (up to sign), so a ray through the edge hits one of them: none
//! slips through, and where a function is exactly zero it is recomputed in double precision.

use crate::math::Vec3;

/// A ray prepared for the watertight test: its origin, the axis its direction is largest
/// along (kz) and the other two (kx, ky, ordered so the frame keeps its handedness), and the
/// shear that maps the direction to +z.
#[derive(Clone, Copy, Debug)]
pub struct ShearedRay {
    pub origin: Vec3,
    pub(crate) kx: usize,
    pub(crate) ky: usize,
    pub(crate) kz: usize,
    pub(crate) sx: f32,
    pub(crate) sy: f32,
    pub(crate) sz: f32,
}

impl ShearedRay {
    /// `dir` need not be unit length; hits are reported in units of it.
    #[inline]
    pub fn new(origin: Vec3, dir: Vec3) -> ShearedRay {
        let a = dir.abs();
        let kz = if a.x > a.y {
            if a.x > a.z {
                0
            } else {
                2
            }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if dir[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let dz = dir[kz];
        ShearedRay {
            origin,
            kx,
            ky,
            kz,
            sx: dir[kx] / dz,
            sy: dir[ky] / dz,
            sz: 1.0 / dz,
        }
    }

    /// The hit of triangle (p0, p1, p2) with t in (tmin, tmax): t and the barycentric weights
    /// of p0, p1, p2 (summing to 1). Either side of the triangle is hit.
    #[inline(always)]
    pub fn intersect(
        &self,
        p0: Vec3,
        p1: Vec3,
        p2: Vec3,
        tmin: f32,
        tmax: f32,
    ) -> Option<(f32, [f32; 3])> {
        let (a, b, c) = (p0 - self.origin, p1 - self.origin, p2 - self.origin);
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        let ax = a[kx] - self.sx * a[kz];
        let ay = a[ky] - self.sy * a[kz];
        let bx = b[kx] - self.sx * b[kz];
        let by = b[ky] - self.sy * b[kz];
        let cx = c[kx] - self.sx * c[kz];
        let cy = c[ky] - self.sy * c[kz];
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        if u == 0.0 || v == 0.0 || w == 0.0 {
            let d = |p: f64, q: f64, r: f64, s: f64| (p * q - r * s) as f32;
            u = d(cx as f64, by as f64, cy as f64, bx as f64);
            v = d(ax as f64, cy as f64, ay as f64, cx as f64);
            w = d(bx as f64, ay as f64, by as f64, ax as f64);
        }
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let (az, bz, cz) = (self.sz * a[kz], self.sz * b[kz], self.sz * c[kz]);
        let t_scaled = u * az + v * bz + w * cz;
        // t = t_scaled / det within (tmin, tmax), compared without dividing (det's sign flips
        // the inequalities).
        if det < 0.0 {
            if t_scaled >= tmin * det || t_scaled <= tmax * det {
                return None;
            }
        } else if t_scaled <= tmin * det || t_scaled >= tmax * det {
            return None;
        }
        let inv = 1.0 / det;
        Some((t_scaled * inv, [u * inv, v * inv, w * inv]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_the_inside_at_the_right_distance_and_weights() {
        let r = ShearedRay::new(Vec3::new(0.25, 0.25, 5.0), Vec3::new(0.0, 0.0, -2.0));
        let (t, b) = r
            .intersect(Vec3::ZERO, Vec3::X, Vec3::Y, 0.0, f32::INFINITY)
            .unwrap();
        assert!((t - 2.5).abs() < 1e-6, "t = {t}");
        assert!((b[0] - 0.5).abs() < 1e-6 && (b[1] - 0.25).abs() < 1e-6);
        assert!((b[2] - 0.25).abs() < 1e-6);
        // Both orientations are hit.
        assert!(r
            .intersect(Vec3::ZERO, Vec3::Y, Vec3::X, 0.0, f32::INFINITY)
            .is_some());
        // Outside the triangle, behind the origin, or past tmax: no hit.
        let out = ShearedRay::new(Vec3::new(0.75, 0.75, 5.0), -Vec3::Z);
        assert!(out
            .intersect(Vec3::ZERO, Vec3::X, Vec3::Y, 0.0, f32::INFINITY)
            .is_none());
        assert!(r
            .intersect(Vec3::ZERO, Vec3::X, Vec3::Y, 0.0, 2.4)
            .is_none());
        let back = ShearedRay::new(Vec3::new(0.25, 0.25, -5.0), -Vec3::Z);
        assert!(back
            .intersect(Vec3::ZERO, Vec3::X, Vec3::Y, 0.0, f32::INFINITY)
            .is_none());
    }

    /// Rays aimed at the shared edges and the shared centre of a flat fan of triangles, in a
    /// plane tilted off every axis, from many directions, hit at least one triangle of the
    /// fan: none slips through.
    #[test]
    fn no_ray_slips_through_a_fans_shared_edges() {
        let n = 7;
        let centre = Vec3::new(0.3, -0.2, 0.1);
        let (u, v) = (
            Vec3::new(0.8, 0.36, -0.48).normalize(),
            Vec3::new(-0.28, 0.96, 0.1).normalize(),
        );
        let ring: Vec<Vec3> = (0..n)
            .map(|k| {
                let a = k as f32 / n as f32 * std::f32::consts::TAU;
                centre + u * (a.cos() * 1.3) + v * (a.sin() * 0.9)
            })
            .collect();
        let tris: Vec<[Vec3; 3]> = (0..n)
            .map(|k| [centre, ring[k], ring[(k + 1) % n]])
            .collect();
        let mut targets = vec![centre];
        for &corner in &ring {
            // Points on each spoke (edge shared by two triangles).
            for s in [0.1f32, 0.37, 0.5, 0.77, 0.93] {
                targets.push(centre + (corner - centre) * s);
            }
        }
        let mut misses = 0;
        let mut rays = 0;
        for (i, &target) in targets.iter().enumerate() {
            for j in 0..40 {
                let a = (i * 40 + j) as f32 * 0.618_034 * std::f32::consts::TAU;
                // Directions over the sphere, none closer than ~6° to the fan's plane.
                let z = ((j as f32 + 0.5) / 40.0) * 1.8 - 0.9;
                let w = u.cross(v);
                let (c, s) = (
                    a.cos() * (1.0 - z * z).sqrt(),
                    a.sin() * (1.0 - z * z).sqrt(),
                );
                let dir = u * c + v * s + w * z;
                if dir.dot(w).abs() < 0.1 {
                    continue;
                }
                let origin = target - dir * 3.7;
                let r = ShearedRay::new(origin, dir);
                rays += 1;
                let hit = tris
                    .iter()
                    .any(|t| r.intersect(t[0], t[1], t[2], 0.0, f32::INFINITY).is_some());
                if !hit {
                    misses += 1;
                }
            }
        }
        assert_eq!(misses, 0, "{misses} of {rays} rays slipped through");
    }

    /// Two triangles of a quad sharing its diagonal: rays along a line across the diagonal
    /// in fine steps hit exactly one triangle or both (on the edge), never none.
    #[test]
    fn no_ray_slips_through_a_shared_diagonal() {
        let (a, b, c, d) = (
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.3),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(-1.0, 1.0, -0.3),
        );
        let dir = Vec3::new(0.013, -0.021, -1.0);
        for i in 0..20001 {
            let s = i as f32 / 20000.0 * 1.6 - 0.8;
            // Points near the diagonal a–c.
            let target = Vec3::new(s, s + (i % 7) as f32 * 1e-7, 0.0);
            let r = ShearedRay::new(target - dir * 10.0, dir);
            let h1 = r.intersect(a, b, c, 0.0, f32::INFINITY).is_some();
            let h2 = r.intersect(a, c, d, 0.0, f32::INFINITY).is_some();
            assert!(h1 || h2, "ray {i} at {target} slipped through");
        }
    }
}
