//! A leaf's triangles in eight SIMD lanes, tested against a ray all at once.
//!
//! The test is the watertight one of [`crate::accel::triangle`], lane for lane: the same
//! operations in the same order (plain products and differences, no fused multiply-add), so
//! each lane finds exactly the hit the scalar test finds for its triangle. A leaf has at most
//! [`super::MAX_LEAF`] = 8 triangles, so one packet holds it, and eight lanes are one 256-bit
//! instruction on an x86-64-v3 CPU (two 128-bit ones on the portable build). Unused lanes hold
//! NaN corners, which every comparison of the test rejects.

use crate::accel::triangle::ShearedRay;
use crate::math::Vec3;
use wide::f32x8;

/// Lanes in a packet.
pub(crate) const LANES: usize = 8;

/// Up to eight triangles: `p[corner][axis]` holds that coordinate of that corner of each.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
pub(crate) struct Tri8 {
    pub(crate) p: [[f32x8; 3]; 3],
}

impl Tri8 {
    /// The packet of `tris` (at most eight), the unused lanes NaN.
    pub(crate) fn new(tris: &[[Vec3; 3]]) -> Tri8 {
        debug_assert!(tris.len() <= LANES);
        let mut p = [[[f32::NAN; LANES]; 3]; 3];
        for (lane, t) in tris.iter().enumerate() {
            for (corner, v) in t.iter().enumerate() {
                for a in 0..3 {
                    p[corner][a][lane] = v[a];
                }
            }
        }
        Tri8 {
            p: p.map(|c| c.map(f32x8::from)),
        }
    }

    /// The corners of the triangle in `lane`.
    pub(crate) fn triangle(&self, lane: usize) -> [Vec3; 3] {
        let c = |k: usize| {
            Vec3::new(
                self.p[k][0].as_array()[lane],
                self.p[k][1].as_array()[lane],
                self.p[k][2].as_array()[lane],
            )
        };
        [c(0), c(1), c(2)]
    }
}

/// The ray of a [`ShearedRay`] in lanes.
pub(crate) struct ShearedRay8 {
    o: [f32x8; 3],
    k: [usize; 3],
    s: [f32x8; 3],
}

/// What a packet test finds: the lanes hit within (tmin, tmax), and per lane the edge
/// functions and the scaled distance, to be divided by their sum.
pub(crate) struct Hits8 {
    pub(crate) mask: u32,
    u: f32x8,
    v: f32x8,
    w: f32x8,
    t_scaled: f32x8,
}

impl Hits8 {
    /// The distance and barycentric weights of the hit in `lane` (computed as the scalar test
    /// computes them).
    #[inline]
    pub(crate) fn get(&self, lane: usize) -> (f32, [f32; 3]) {
        let (u, v, w) = (
            self.u.as_array()[lane],
            self.v.as_array()[lane],
            self.w.as_array()[lane],
        );
        let inv = 1.0 / (u + v + w);
        (
            self.t_scaled.as_array()[lane] * inv,
            [u * inv, v * inv, w * inv],
        )
    }
}

impl ShearedRay8 {
    #[inline(always)]
    pub(crate) fn new(r: &ShearedRay) -> ShearedRay8 {
        ShearedRay8 {
            o: [
                f32x8::splat(r.origin.x),
                f32x8::splat(r.origin.y),
                f32x8::splat(r.origin.z),
            ],
            k: [r.kx, r.ky, r.kz],
            s: [f32x8::splat(r.sx), f32x8::splat(r.sy), f32x8::splat(r.sz)],
        }
    }

    /// Tests the ray against every triangle of `tri` for hits with t in (tmin, tmax).
    #[inline(always)]
    pub(crate) fn intersect(&self, tri: &Tri8, tmin: f32, tmax: f32) -> Hits8 {
        let [kx, ky, kz] = self.k;
        let [sx, sy, sz] = self.s;
        // Each corner relative to the origin, sheared so the ray runs along +z.
        let corner = |c: &[f32x8; 3]| {
            let z = c[kz] - self.o[kz];
            (
                (c[kx] - self.o[kx]) - sx * z,
                (c[ky] - self.o[ky]) - sy * z,
                z,
            )
        };
        let (ax, ay, az) = corner(&tri.p[0]);
        let (bx, by, bz) = corner(&tri.p[1]);
        let (cx, cy, cz) = corner(&tri.p[2]);
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        let zero = f32x8::ZERO;
        let exact_zero = u.simd_eq(zero) | v.simd_eq(zero) | w.simd_eq(zero);
        if exact_zero.to_bitmask() != 0 {
            // An edge passes through the ray to f32 precision: those lanes again in f64, as
            // the scalar test does.
            let m = exact_zero.to_bitmask();
            let (mut ua, mut va, mut wa) = (u.to_array(), v.to_array(), w.to_array());
            let (ax, ay, bx, by, cx, cy) = (
                ax.to_array(),
                ay.to_array(),
                bx.to_array(),
                by.to_array(),
                cx.to_array(),
                cy.to_array(),
            );
            let d =
                |p: f32, q: f32, r: f32, s: f32| (p as f64 * q as f64 - r as f64 * s as f64) as f32;
            for i in (0..LANES).filter(|i| m & (1 << i) != 0) {
                ua[i] = d(cx[i], by[i], cy[i], bx[i]);
                va[i] = d(ax[i], cy[i], ay[i], cx[i]);
                wa[i] = d(bx[i], ay[i], by[i], ax[i]);
            }
            (u, v, w) = (f32x8::from(ua), f32x8::from(va), f32x8::from(wa));
        }
        // Inside when the three edge functions agree in sign (NaN lanes agree with neither).
        let inside = (u.simd_ge(zero) & v.simd_ge(zero) & w.simd_ge(zero))
            | (u.simd_le(zero) & v.simd_le(zero) & w.simd_le(zero));
        let det = u + v + w;
        let t_scaled = u * (sz * az) + v * (sz * bz) + w * (sz * cz);
        // t = t_scaled / det within (tmin, tmax), compared without dividing: both sides
        // multiplied by det's sign, so |det| scales the bounds (exact, as a sign flip is).
        let ts = t_scaled.flipsign(det);
        let d = det.abs();
        let within = ts.simd_gt(f32x8::splat(tmin) * d) & ts.simd_lt(f32x8::splat(tmax) * d);
        let mask = (inside & det.simd_ne(zero) & within).to_bitmask();
        Hits8 {
            mask,
            u,
            v,
            w,
            t_scaled,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::tests::Rng;

    /// Every lane finds what the scalar test finds for its triangle, bit for bit: random
    /// triangles, and a fan whose shared corner and edges the rays pass through exactly (so
    /// that edge functions are exactly zero and take the f64 path), with the packet partly
    /// filled.
    #[test]
    fn lanes_agree_with_the_scalar_test() {
        let mut r = Rng(99);
        let fan: Vec<[Vec3; 3]> = (0..6)
            .map(|k| {
                let a = |k: i32| Vec3::new((k as f32).cos(), (k as f32).sin(), 0.0);
                [Vec3::ZERO, a(k), a(k + 1)]
            })
            .collect();
        let rays: Vec<(Vec3, Vec3)> = (0..3000)
            .map(|i| {
                if i % 3 == 0 {
                    // Straight down through the fan's centre or a point of an edge.
                    let target = fan[i % 6][1] * ((i % 4) as f32 * 0.25);
                    (target + Vec3::Z * 2.0, -Vec3::Z)
                } else {
                    (r.vec(6.0), r.vec(2.0))
                }
            })
            .collect();
        for round in 0..200 {
            let n = 1 + round % LANES;
            let tris: Vec<[Vec3; 3]> = if round % 2 == 0 {
                (0..n).map(|k| fan[k % 6]).collect()
            } else {
                (0..n)
                    .map(|_| [r.vec(3.0), r.vec(3.0), r.vec(3.0)])
                    .collect()
            };
            let packet = Tri8::new(&tris);
            for (k, t) in tris.iter().enumerate() {
                assert_eq!(packet.triangle(k), *t);
            }
            for &(o, d) in rays.iter().skip(round * 13 % 50).step_by(50) {
                let scalar = ShearedRay::new(o, d);
                let lanes = ShearedRay8::new(&scalar).intersect(&packet, 0.0, 40.0);
                for lane in 0..LANES {
                    let want = tris
                        .get(lane)
                        .and_then(|t| scalar.intersect(t[0], t[1], t[2], 0.0, 40.0));
                    let got = (lanes.mask & (1 << lane) != 0).then(|| lanes.get(lane));
                    assert_eq!(
                        got.map(|(t, w)| (t.to_bits(), w.map(f32::to_bits))),
                        want.map(|(t, w)| (t.to_bits(), w.map(f32::to_bits))),
                        "round {round}, lane {lane}, ray {o} {d}"
                    );
                }
            }
        }
    }
}
