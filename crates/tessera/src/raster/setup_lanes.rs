//! Triangle setup's rejections, eight triangles at a time: which of them the scalar setup
//! ([`super::setup::setup_screen`]) certainly drops (zero area, a culled back face, a box with
//! no sample centre, or a small box none of whose samples it covers), so that only the others
//! take the scalar setup. On a dense mesh in a small image most triangles are dropped, and the
//! scalar setup of each costs a few hundred instructions.
//!
//! The lanes decide only for small triangles, at most [`SMALL_EXTENT`] fixed-point units across
//! in x and in y: their edge functions, taken relative to the triangle's own corners, fit an
//! i32 exactly (see [`drops8`]), so they are the same integers as the scalar setup's i64
//! ones and every rejection here is one the scalar setup makes. Larger triangles are left to
//! the scalar setup.

use super::setup::{ScreenVertex, ONE, SUBPIXEL_BITS};
use wide::i32x8;

/// The largest extent (max − min, in fixed point, per axis) of a triangle the lanes decide
/// for: four samples.
pub const SMALL_EXTENT: i32 = 4 * ONE as i32;

/// The corners of eight triangles lane by lane: `x[k]`, `y[k]` the fixed-point position of
/// corner k of each.
#[derive(Clone, Copy, Debug, Default)]
pub struct Corners8 {
    pub x: [[i32; 8]; 3],
    pub y: [[i32; 8]; 3],
}

impl Corners8 {
    /// Lane `lane` from three screen vertices.
    #[inline]
    pub fn put(&mut self, lane: usize, s: [&ScreenVertex; 3]) {
        for (k, v) in s.iter().enumerate() {
            self.x[k][lane] = v.x;
            self.y[k][lane] = v.y;
        }
    }
}

/// A bit for each lane whose triangle the scalar setup certainly drops, for a viewport of
/// `width`×`height` samples.
///
/// Bounds: with every extent at most 2^14 and the candidate samples at most three samples
/// (3 · 2^12) beyond a corner's box, each factor of an edge function is below 2^15 in
/// magnitude, each product below 2^30, and the sums taken below 2^31. A larger triangle's
/// lane may overflow (wide's integer operators wrap, they do not trap); its result is masked
/// off, so it is never dropped here.
#[inline]
pub fn drops8(c: &Corners8, width: u32, height: u32, cull_back: bool) -> u32 {
    let x = c.x.map(i32x8::from);
    let y = c.y.map(i32x8::from);
    let zero = i32x8::splat(0);
    let one = i32x8::splat(1);
    let min3 = |v: &[i32x8; 3]| v[0].min(v[1]).min(v[2]);
    let max3 = |v: &[i32x8; 3]| v[0].max(v[1]).max(v[2]);
    let (minx, maxx, miny, maxy) = (min3(&x), max3(&x), min3(&y), max3(&y));
    let lim = i32x8::splat(SMALL_EXTENT);
    let small = (maxx - minx).simd_le(lim) & (maxy - miny).simd_le(lim);

    // Twice the signed area, relative to corner 0 (the scalar setup's `edge` of the corners).
    let (ex1, ey1) = (x[1] - x[0], y[1] - y[0]);
    let (ex2, ey2) = (x[2] - x[0], y[2] - y[0]);
    let area = ex1 * ey2 - ey1 * ex2;
    let mut drop = area.simd_eq(zero);
    // Front faces have negative area (y points down); the scalar setup culls the others.
    if cull_back {
        drop |= area.simd_gt(zero);
    }
    // Positively oriented: corners 1 and 2 swapped where the area is negative.
    let flip = area.simd_lt(zero);
    let (x, y) = (
        [x[0], flip.select(x[2], x[1]), flip.select(x[1], x[2])],
        [y[0], flip.select(y[2], y[1]), flip.select(y[1], y[2])],
    );

    // The box of sample centres s·ONE + ½ONE within [min, max], clipped to the viewport.
    let half = i32x8::splat((ONE / 2) as i32);
    let x0 = ((minx - half + i32x8::splat(ONE as i32 - 1)) >> SUBPIXEL_BITS).max(zero);
    let y0 = ((miny - half + i32x8::splat(ONE as i32 - 1)) >> SUBPIXEL_BITS).max(zero);
    let x1 = ((maxx - half) >> SUBPIXEL_BITS).min(i32x8::splat(width as i32 - 1));
    let y1 = ((maxy - half) >> SUBPIXEL_BITS).min(i32x8::splat(height as i32 - 1));
    let empty = x0.simd_gt(x1) | y0.simd_gt(y1);
    drop |= empty;

    // A box of at most four samples, none covered. Its width and height are positive where
    // it is not empty; elsewhere the test below is masked off.
    let (bw, bh) = (x1 - x0 + one, y1 - y0 + one);
    let count = bw * bh;
    let tiny = small & !empty & count.simd_le(i32x8::splat(4));
    if tiny.to_bitmask() != 0 {
        // Edge k is opposite corner k, from corner a = k + 1 to b = k + 2: its function at
        // p is (x_b − x_a)(p_y − y_a) − (y_b − y_a)(p_x − x_a), and its bias is 0 on a top
        // or left edge, −1 otherwise (the top-left rule).
        let px = (x0 << SUBPIXEL_BITS) + half;
        let py = (y0 << SUBPIXEL_BITS) + half;
        let step = i32x8::splat(ONE as i32);
        let edges: [(i32x8, i32x8, i32x8, i32x8); 3] = std::array::from_fn(|k| {
            let (a, b) = ((k + 1) % 3, (k + 2) % 3);
            let (dx, dy) = (x[b] - x[a], y[b] - y[a]);
            let top_left = (dy.simd_eq(zero) & dx.simd_gt(zero)) | dy.simd_lt(zero);
            let bias = top_left.select(zero, i32x8::splat(-1));
            let first = dx * (py - y[a]) - dy * (px - x[a]) + bias;
            // Per sample step in x the function changes by −dy · ONE, in y by dx · ONE.
            (first, zero - dy * step, dx * step, bias)
        });
        // The box's samples row by row: sample m at (m mod bw, m div bw) for bw ≤ 2, along
        // the row for wider boxes (which are one row high).
        let (w1, w2) = (bw.simd_eq(one), bw.simd_eq(i32x8::splat(2)));
        let mut any = zero.simd_ne(zero);
        for m in 0..4i32 {
            let mi = i32x8::splat(m);
            let i = w1.select(zero, w2.select(i32x8::splat(m & 1), mi));
            let j = w1.select(mi, w2.select(i32x8::splat(m >> 1), zero));
            let mut covered = mi.simd_lt(count);
            for (first, sx, sy, _) in &edges {
                covered &= (*first + i * *sx + j * *sy).simd_ge(zero);
            }
            any |= covered;
        }
        drop |= tiny & !any;
    }
    (drop & small).to_bitmask() & 0xFF
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::setup::{setup_screen, DepthKey, Viewport};

    fn vertex(x: i32, y: i32) -> ScreenVertex {
        ScreenVertex {
            x,
            y,
            z: 0.5,
            inv_w: 1.0,
            code: 0,
        }
    }

    /// Every triangle the lanes drop, the scalar setup drops; and for small triangles they
    /// drop exactly the ones it drops.
    #[test]
    fn the_lanes_drop_what_the_scalar_setup_drops() {
        let mut g = crate::test_rng::Rng(0x2545_F491_4F6C_DD1D);
        let (w, h) = (40u32, 30u32);
        let vp = Viewport {
            width: w,
            height: h,
            depth: DepthKey::Reciprocal,
        };
        let one = ONE as i32;
        let mut decided = [0usize; 2];
        for round in 0..40_000 {
            let mut c = Corners8::default();
            let mut tris = [[vertex(0, 0); 3]; 8];
            for (lane, t) in tris.iter_mut().enumerate() {
                // Mostly small triangles near sample centres and the viewport's edges, some
                // on the sample grid or its half (ties of the fill rule), some degenerate,
                // some larger than the lanes decide for.
                let size = match (round + lane) % 4 {
                    0 => one / 4,
                    1 => one,
                    2 => 3 * one,
                    _ => 6 * one,
                };
                let cx = (g.unit() * (w as f32 + 4.0) - 2.0) * one as f32;
                let cy = (g.unit() * (h as f32 + 4.0) - 2.0) * one as f32;
                for v in t.iter_mut() {
                    let mut px = cx as i32 + ((g.unit() - 0.5) * size as f32) as i32;
                    let mut py = cy as i32 + ((g.unit() - 0.5) * size as f32) as i32;
                    if round % 3 != 2 {
                        // Onto a grid of half samples (edges through sample centres), or one
                        // unit short of it (boxes ending just before a centre).
                        let off = (round % 3) as i32;
                        px = px.div_euclid(one / 2) * (one / 2) - off;
                        py = py.div_euclid(one / 2) * (one / 2) - off;
                    }
                    *v = vertex(px, py);
                }
                if round % 17 == 0 {
                    t[2] = t[1]; // zero area
                }
                c.put(lane, [&t[0], &t[1], &t[2]]);
            }
            for cull_back in [false, true] {
                let dropped = drops8(&c, w, h, cull_back);
                for (lane, t) in tris.iter().enumerate() {
                    let kept =
                        setup_screen(&vp, [0, 1, 2], [&t[0], &t[1], &t[2]], true, cull_back, 0)
                            .is_some();
                    let xs = t.map(|v| v.x);
                    let ys = t.map(|v| v.y);
                    let ext = |a: [i32; 3]| a.iter().max().unwrap() - a.iter().min().unwrap();
                    let small = ext(xs) <= SMALL_EXTENT && ext(ys) <= SMALL_EXTENT;
                    let drop = dropped >> lane & 1 == 1;
                    assert!(!(drop && kept), "dropped a kept triangle: {t:?}");
                    if small {
                        assert_eq!(drop, !kept, "{t:?}, cull {cull_back}");
                        decided[usize::from(kept)] += 1;
                    } else {
                        assert!(!drop);
                    }
                }
            }
        }
        // Both outcomes are well represented.
        assert!(decided[0] > 50_000 && decided[1] > 50_000, "{decided:?}");
    }
}
