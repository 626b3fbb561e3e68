//! The depth test of a small triangle's box, at most 4 × 4 samples, as one stamp: its sixteen
//! samples are two vectors of eight lanes (two rows of four each), covered where the edge
//! functions, taken in i32 lanes, pass the top-left rule, and given the depths [`super::fill`]
//! gives them, bit for bit. A dense mesh's triangles are mostly this small, and the row walk
//! takes each of their short rows sample by sample.

use super::{DepthPlane, Rect};
use crate::raster::setup::SetupTri;
use wide::{f32x8, f64x4, i32x8};

/// The stamp's side, in samples.
const SIDE: i32 = 4;

/// The largest extent (max − min of the corners' fixed-point coordinates, per axis) of a
/// triangle the stamp takes.
///
/// A sample of the box lies between the corners' least and greatest coordinates, so each
/// factor of an edge function E = Δx·(p_y − y_a) − Δy·(p_x − x_a) is at most this in
/// magnitude, each product below 2^30 and E itself below 2^31: the i32 lanes hold it exactly.
/// (Lanes outside the box may wrap; they are masked off.)
const MAX_EXTENT: i32 = (1 << 15) - 1;

/// Whether the stamp takes triangle `tri`'s box `[x0, x1] × [y0, y1]` (inclusive, inside the
/// tile `r`): at most 4 × 4 samples, its four columns inside the tile's row, and the triangle
/// small enough for exact i32 edge functions.
#[inline]
pub(super) fn takes(tri: &SetupTri, r: Rect, (x0, y0, x1, y1): (i32, i32, i32, i32)) -> bool {
    let extent = |c: [i32; 3]| c[0].max(c[1]).max(c[2]) - c[0].min(c[1]).min(c[2]);
    x1 - x0 < SIDE
        && y1 - y0 < SIDE
        && x0 + SIDE <= r.x1
        && extent(tri.x) <= MAX_EXTENT
        && extent(tri.y) <= MAX_EXTENT
}

/// Depth-tests the box `[x0, x1] × [y0, y1]` (one [`takes`]) against triangle `t`, as
/// [`super::fill`] with per-sample edge tests does: the same coverage, the same depths, the
/// same writes.
#[inline]
pub(super) fn stamp<const DEPTH_TEST: bool, const IDS: bool>(
    r: Rect,
    tri: &SetupTri,
    t: u32,
    plane: &DepthPlane,
    (x0, y0, x1, y1): (i32, i32, i32, i32),
    (depth, ids, w): (&mut [f32], &mut [u32], usize),
) {
    let (bw, bh) = (x1 - x0 + 1, y1 - y0 + 1);
    let e = tri.edges_at(x0, y0);
    // Lane l of half h is the sample (i, j) = (l mod 4, 2h + l div 4) of the box.
    let lane_i = i32x8::from([0, 1, 2, 3, 0, 1, 2, 3]);
    let lane_j = i32x8::from([0, 0, 0, 0, 1, 1, 1, 1]);
    // E_k + bias_k at (i, j) of the first half, wrapping where it leaves the box (masked off
    // there); the second half is two rows further down.
    let at: [i32x8; 3] = std::array::from_fn(|k| {
        i32x8::splat(e[k] as i32 + i32::from(tri.bias[k]))
            + lane_i * i32x8::splat(plane.dex[k] as i32)
            + lane_j * i32x8::splat(plane.dey[k] as i32)
    });
    let covered = |h: i32| {
        let j = lane_j + i32x8::splat(2 * h);
        let mut c = lane_i.simd_lt(i32x8::splat(bw)) & j.simd_lt(i32x8::splat(bh));
        for (a, dey) in at.iter().zip(plane.dey) {
            c &= (*a + i32x8::splat(2 * h * dey as i32)).simd_gt(i32x8::splat(-1));
        }
        c
    };
    let cover = [covered(0), covered(1)];
    if (cover[0] | cover[1]).to_bitmask() == 0 {
        return;
    }
    // Each row's depth as the row walk takes it: the plane at the row's first sample, then
    // z₀ + i·∂z/∂x in f64, rounded to f32.
    let mut z = [f32::INFINITY; 16];
    let steps = f64x4::from([0.0, 1.0, 2.0, 3.0]) * f64x4::splat(plane.dzdx);
    for j in 0..bh as usize {
        let row_e: [i64; 3] = std::array::from_fn(|k| e[k] + j as i64 * plane.dey[k]);
        let row = (f64x4::splat(plane.at(&row_e)) + steps).to_array();
        for (zi, v) in z[4 * j..4 * j + 4].iter_mut().zip(row) {
            *zi = v as f32;
        }
    }
    let base = |j: usize| (y0 - r.y0) as usize * w + j * w + (x0 - r.x0) as usize;
    for h in 0..2 {
        let rows = (2 * h)..(2 * h + 2).min(bh as usize);
        if rows.is_empty() {
            break;
        }
        let mut old = [f32::INFINITY; 8];
        for j in rows.clone() {
            let b = base(j);
            old[4 * (j - 2 * h)..4 * (j - 2 * h) + 4].copy_from_slice(&depth[b..b + 4]);
        }
        let zh = f32x8::from(std::array::from_fn::<f32, 8, _>(|l| z[8 * h + l]));
        let old = f32x8::from(old);
        let cov = f32x8::from_bits(cover[h].cast_unsigned());
        // Opaque to the optimiser, which would otherwise make masked stores of the blends.
        let closer = if DEPTH_TEST {
            std::hint::black_box(zh.simd_lt(old) & cov)
        } else {
            std::hint::black_box(cov)
        };
        let new = closer.select(zh, old).to_array();
        let mut now = [0i32; 8];
        if IDS {
            for j in rows.clone() {
                let (b, l) = (base(j), 4 * (j - 2 * h));
                for (o, &v) in now[l..l + 4].iter_mut().zip(&ids[b..b + 4]) {
                    *o = v as i32;
                }
            }
            let closer_i = closer.to_bits().cast_signed();
            now = closer_i
                .select(i32x8::splat(t as i32), i32x8::from(now))
                .to_array();
        }
        for j in rows {
            let (b, l) = (base(j), 4 * (j - 2 * h));
            depth[b..b + 4].copy_from_slice(&new[l..l + 4]);
            if IDS {
                for (o, &v) in ids[b..b + 4].iter_mut().zip(&now[l..l + 4]) {
                    *o = v as u32;
                }
            }
        }
    }
}
