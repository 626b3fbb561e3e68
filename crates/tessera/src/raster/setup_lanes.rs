//! Triangle setup of small triangles, eight at a time: which of them the scalar setup
//! ([`super::setup::setup_screen`]) drops (zero area, a culled back face, a box with no sample
//! centre, or a small box none of whose samples it covers), and for the others the very
//! [`SetupTri`] it makes, so that none of them take the scalar setup (a few hundred
//! instructions a triangle; a dense mesh's triangles are mostly small).
//!
//! The lanes decide only for small triangles, at most [`SMALL_EXTENT`] fixed-point units across
//! in x and in y: their edge functions, taken relative to the triangle's own corners, fit an
//! i32 exactly (see [`small8`]), so they are the same integers as the scalar setup's i64
//! ones, and every decision here is the one the scalar setup makes. Larger triangles are left
//! to the scalar setup.

use super::setup::{ScreenVertex, SetupTri, ONE, SUBPIXEL_BITS};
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

/// What the lanes decided for eight triangles ([`small8`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct Small8 {
    /// A bit for each lane whose triangle the scalar setup drops.
    pub drop: u32,
    /// A bit for each lane whose triangle the scalar setup keeps, as [`Small8::tri`] makes it.
    pub keep: u32,
    /// Lane by lane: the doubled signed area (corners in their given order), whether corners
    /// 1 and 2 trade places (the area is negative), the positively oriented corners, each
    /// edge's top-left bias, and the sample box x0, y0, x1, y1.
    area: [i32; 8],
    flip: u32,
    x: [[i32; 8]; 3],
    y: [[i32; 8]; 3],
    bias: [[i32; 8]; 3],
    bbox: [[i32; 8]; 4],
}

impl Small8 {
    /// The set-up triangle of lane `lane`, a [`Small8::keep`] lane: corner indices `v` (in the
    /// order the lanes were given) and screen vertices `s`, of instance `instance`; the scalar
    /// setup's triangle field for field.
    #[inline]
    pub fn tri(
        &self,
        lane: usize,
        mut v: [u32; 3],
        s: [&ScreenVertex; 3],
        perspective: bool,
        instance: u32,
    ) -> SetupTri {
        let area = self.area[lane];
        let mut z = s.map(|s| s.z);
        let mut inv_w = if perspective {
            s.map(|s| s.inv_w)
        } else {
            [1.0; 3]
        };
        if self.flip >> lane & 1 != 0 {
            v.swap(1, 2);
            z.swap(1, 2);
            inv_w.swap(1, 2);
        }
        let area = i64::from(area.unsigned_abs());
        SetupTri {
            inv_area: 1.0 / area as f64,
            v,
            x: self.x.map(|c| c[lane]),
            y: self.y.map(|c| c[lane]),
            bbox: self.bbox.map(|c| c[lane]),
            z,
            inv_w,
            instance,
            bias: self.bias.map(|b| b[lane] as i8),
            front: self.area[lane] < 0,
        }
    }
}

/// Setup of eight triangles for a viewport of `width`×`height` samples: the lanes whose
/// triangle the scalar setup certainly drops, and, of the small ones, those it keeps and what
/// it makes of them.
///
/// Bounds: with every extent at most 2^14 and the candidate samples at most three samples
/// (3 · 2^12) beyond a corner's box, each factor of an edge function is below 2^15 in
/// magnitude, each product below 2^30, and the sums taken below 2^31. A larger triangle's
/// lane may overflow (wide's integer operators wrap, they do not trap); its result is masked
/// off, so it is neither dropped nor kept here.
#[inline]
pub fn small8(c: &Corners8, width: u32, height: u32, cull_back: bool) -> Small8 {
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

    // Edge k is opposite corner k, from corner a = k + 1 to b = k + 2: its function at p is
    // (x_b − x_a)(p_y − y_a) − (y_b − y_a)(p_x − x_a), and its bias is 0 on a top or left
    // edge, −1 otherwise (the top-left rule).
    let deltas: [(i32x8, i32x8); 3] = std::array::from_fn(|k| {
        let (a, b) = ((k + 1) % 3, (k + 2) % 3);
        (x[b] - x[a], y[b] - y[a])
    });
    let bias = deltas.map(|(dx, dy)| {
        let top_left = (dy.simd_eq(zero) & dx.simd_gt(zero)) | dy.simd_lt(zero);
        top_left.select(zero, i32x8::splat(-1))
    });

    // A box of at most four samples, none covered. Its width and height are positive where
    // it is not empty; elsewhere the test below is masked off.
    let (bw, bh) = (x1 - x0 + one, y1 - y0 + one);
    let count = bw * bh;
    let tiny = small & !empty & count.simd_le(i32x8::splat(4));
    if tiny.to_bitmask() != 0 {
        let px = (x0 << SUBPIXEL_BITS) + half;
        let py = (y0 << SUBPIXEL_BITS) + half;
        let step = i32x8::splat(ONE as i32);
        let edges: [(i32x8, i32x8, i32x8); 3] = std::array::from_fn(|k| {
            let a = (k + 1) % 3;
            let (dx, dy) = deltas[k];
            let first = dx * (py - y[a]) - dy * (px - x[a]) + bias[k];
            // Per sample step in x the function changes by −dy · ONE, in y by dx · ONE.
            (first, zero - dy * step, dx * step)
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
            for (first, sx, sy) in &edges {
                covered &= (*first + i * *sx + j * *sy).simd_ge(zero);
            }
            any |= covered;
        }
        drop |= tiny & !any;
    }
    let bits = |m: i32x8| m.to_bitmask() & 0xFF;
    Small8 {
        drop: bits(drop & small),
        keep: bits(small & !drop),
        area: area.to_array(),
        flip: bits(flip),
        x: x.map(i32x8::to_array),
        y: y.map(i32x8::to_array),
        bias: bias.map(i32x8::to_array),
        bbox: [x0, y0, x1, y1].map(i32x8::to_array),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::setup::{setup_screen, DepthKey, Viewport};

    /// A screen vertex whose depth and 1/w differ from its neighbours' (so that a corner
    /// taken in the wrong order shows).
    fn vertex(x: i32, y: i32) -> ScreenVertex {
        ScreenVertex {
            x,
            y,
            z: x.rem_euclid(97) as f32 / 97.0,
            inv_w: 0.1 + y.rem_euclid(89) as f32 / 89.0,
            code: 0,
        }
    }

    /// Every triangle the lanes drop, the scalar setup drops; for small triangles they drop
    /// exactly the ones it drops, and make of the others exactly the triangle it makes.
    #[test]
    fn the_lanes_set_up_what_the_scalar_setup_does() {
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
                let lanes = small8(&c, w, h, cull_back);
                for (lane, t) in tris.iter().enumerate() {
                    let (v, s) = ([7, 8, 9], [&t[0], &t[1], &t[2]]);
                    let made = setup_screen(&vp, v, s, true, cull_back, 3);
                    let kept = made.is_some();
                    if lanes.keep >> lane & 1 != 0 {
                        assert_eq!(Some(lanes.tri(lane, v, s, true, 3)), made, "{t:?}");
                    }
                    let xs = t.map(|v| v.x);
                    let ys = t.map(|v| v.y);
                    let ext = |a: [i32; 3]| a.iter().max().unwrap() - a.iter().min().unwrap();
                    let small = ext(xs) <= SMALL_EXTENT && ext(ys) <= SMALL_EXTENT;
                    let drop = lanes.drop >> lane & 1 == 1;
                    let keep = lanes.keep >> lane & 1 == 1;
                    assert!(!(drop && kept), "dropped a kept triangle: {t:?}");
                    if small {
                        assert_eq!(drop, !kept, "{t:?}, cull {cull_back}");
                        assert_eq!(keep, kept, "{t:?}, cull {cull_back}");
                        decided[usize::from(kept)] += 1;
                    } else {
                        assert!(!drop && !keep);
                    }
                }
            }
        }
        // Both outcomes are well represented.
        assert!(decided[0] > 50_000 && decided[1] > 50_000, "{decided:?}");
    }
}
