//! Each triangle's plane and corner angles, the inputs of the creased normals, computed eight
//! triangles at a time.

use crate::lanes::{Lane, V3};
use crate::math::Vec3;
use crate::mesh::Mesh;
use rayon::prelude::*;
use wide::f32x8;

/// Each triangle's unit plane normal (zero for a degenerate triangle) and its angles at its
/// three corners.
#[derive(Clone, Copy, Default)]
pub(super) struct Face {
    pub(super) unit: Vec3,
    pub(super) angles: [f32; 3],
}

/// Every triangle's [`Face`], eight triangles side by side in lanes (in parallel blocks).
pub(super) fn faces(m: &Mesh) -> Vec<Face> {
    // Made in place by the threads (an indexed collect), not filled first with defaults by
    // one: a million triangles' faces are 24 MB of new pages.
    let mut out: Vec<Face> = m
        .indices
        .par_chunks(8)
        .map(|tris| {
            let mut f = [Face::default(); 8];
            faces8(m, tris, &mut f[..tris.len()]);
            f
        })
        .collect::<Vec<[Face; 8]>>()
        .into_flattened();
    out.truncate(m.indices.len());
    out
}

/// The faces of up to eight triangles. The three corners' edge pairs all have the plane
/// normal N = (p₁ − p₀) × (p₂ − p₀) as their cross product, so each corner's angle is
/// atan2(‖N‖, its edges' dot product).
fn faces8(m: &Mesh, tris: &[[u32; 3]], out: &mut [Face]) {
    let corner = |k: usize| {
        let mut c = [[0f32; 8]; 3];
        for (j, t) in tris.iter().enumerate() {
            let p = m.positions[t[k] as usize];
            (c[0][j], c[1][j], c[2][j]) = (p.x, p.y, p.z);
        }
        V3 {
            x: f32x8::from(c[0]),
            y: f32x8::from(c[1]),
            z: f32x8::from(c[2]),
        }
    };
    let (p0, p1, p2) = (corner(0), corner(1), corner(2));
    let (e01, e02, e12) = (p1 - p0, p2 - p0, p2 - p1);
    let n = V3 {
        x: e01.y * e02.z - e01.z * e02.y,
        y: e01.z * e02.x - e01.x * e02.z,
        z: e01.x * e02.y - e01.y * e02.x,
    };
    let s = n.dot(n).sqrt();
    let zero = f32x8::splat(0.0);
    let angles = [
        corner_angle(s, e01.dot(e02)),
        corner_angle(s, zero - e12.dot(e01)),
        corner_angle(s, e02.dot(e12)),
    ]
    .map(|a| a.to_array());
    let (unit, _) = n.normalize_or(V3::splat(Vec3::ZERO));
    let (nx, ny, nz) = (unit.x.to_array(), unit.y.to_array(), unit.z.to_array());
    for (j, f) in out.iter_mut().enumerate() {
        *f = Face {
            unit: Vec3::new(nx[j], ny[j], nz[j]),
            angles: angles.map(|a| a[j]),
        };
    }
}

/// The angle atan2(s, c) between two edges with ‖u × v‖ = s ≥ 0 and u · v = c, in [0, π], in
/// each lane: Cephes' `atanf` polynomial on [0, tan π/8] after its reductions (within a few
/// units in the last place of the library's `atan2f`), without branches, eight at a time.
fn corner_angle<L: Lane>(s: L, c: L) -> L {
    use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    let k = L::splat;
    let b = c.abs();
    let (lo, hi) = (s.min(b), s.max(b));
    // atan(lo/hi), with atan t = π/4 + atan((t − 1)/(t + 1)) for t past tan π/8.
    let big = lo.gt(hi * k(0.414_213_56));
    let x = L::select(big, lo - hi, lo) / L::select(big, lo + hi, hi);
    let z = x * x;
    let poly = (((k(8.053_744_5e-2) * z - k(1.387_768_6e-1)) * z + k(1.997_771_1e-1)) * z
        - k(3.333_295e-1))
        * z
        * x
        + x;
    let at = poly + L::select(big, k(FRAC_PI_4), k(0.0));
    // The sine the larger: π/2 − atan(c/s); an obtuse corner: π − that.
    let acute = L::select(s.gt(b), k(FRAC_PI_2) - at, at);
    let angle = L::select(c.lt(k(0.0)), k(PI) - acute, acute);
    // Both zero (a degenerate corner): 0, as atan2(0, 0) is.
    L::select(hi.gt(k(0.0)), angle, k(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The angle without branches agrees with the library's atan2 over the whole range.
    #[test]
    fn corner_angle_matches_atan2() {
        let mut worst = 0f32;
        for i in 0..=2000 {
            let a = std::f32::consts::PI * i as f32 / 2000.0;
            for r in [1e-3f32, 1.0, 7.5e3] {
                let (s, c) = (r * a.sin().abs(), r * a.cos());
                worst = worst.max((corner_angle(s, c) - s.atan2(c)).abs());
            }
        }
        assert!(worst < 1e-6, "{worst}");
        assert_eq!(corner_angle(0.0, 0.0), 0.0);
    }
}
