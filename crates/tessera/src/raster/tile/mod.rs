//! Rasterization of one screen tile into a visibility buffer: for every sample, the depth and
//! the index of the nearest triangle covering it (depth test LESS, triangles in submission order,
//! so the result does not depend on how tiles are spread over threads).

use super::setup::SetupTri;
use wide::{f32x8, f64x4, i32x8, i64x4};

/// Samples per depth-test step.
const LANES: usize = 8;

/// Marks a sample no triangle covers.
pub const NO_TRIANGLE: u32 = u32::MAX;

/// A rectangle of samples: [x0, x1) × [y0, y1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    pub x0: i32,
    pub y0: i32,
    pub x1: i32,
    pub y1: i32,
}

impl Rect {
    pub fn width(&self) -> usize {
        (self.x1 - self.x0) as usize
    }
    pub fn height(&self) -> usize {
        (self.y1 - self.y0) as usize
    }
}

/// Side of the blocks a partly covered tile is split into (tile-relative grid).
const BLOCK: i32 = 8;

/// How a rectangle of samples relates to a triangle.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Cover {
    /// No sample inside.
    None,
    /// Every sample inside: only depth needs testing.
    All,
    /// Some: test each sample.
    Some,
}

/// Classifies the inclusive rectangle [x0, x1] × [y0, y1] by the edge functions at its four
/// corner samples: an edge function is affine, so if all four corners are outside one edge
/// every sample is, and if all four are inside every edge every sample is. The corners'
/// values are the first corner's plus whole steps (the same integers as evaluating each).
#[inline]
fn classify(tri: &SetupTri, plane: &DepthPlane, x0: i32, y0: i32, x1: i32, y1: i32) -> Cover {
    let e = tri.edges_at(x0, y0);
    let (w, h) = (i64::from(x1 - x0), i64::from(y1 - y0));
    let mut all = true;
    for (k, &ek) in e.iter().enumerate() {
        let a = ek + i64::from(tri.bias[k]);
        let (sx, sy) = (w * plane.dex[k], h * plane.dey[k]);
        let c = [a, a + sx, a + sy, a + sx + sy];
        let n_in = c.iter().filter(|&&v| v >= 0).count();
        if n_in == 0 {
            return Cover::None;
        }
        all &= n_in == 4;
    }
    if all {
        Cover::All
    } else {
        Cover::Some
    }
}

/// A triangle's constants for filling its samples, computed once per triangle and tile: the
/// edge functions' steps, and the depth plane (z is affine in screen space,
/// z = Σ λ_k z_k = (Σ E_k z_k) / area).
struct DepthPlane {
    dex: [i64; 3],
    dey: [i64; 3],
    zk: [f64; 3],
    inv_area: f64,
    dzdx: f64,
}

impl DepthPlane {
    fn new(tri: &SetupTri) -> Self {
        let (dex, dey) = tri.edge_steps();
        // The setup's 1/area (the same division, done once per triangle).
        let inv_area = tri.inv_area;
        let zk = tri.z.map(f64::from);
        let dzdx =
            (dex[0] as f64 * zk[0] + dex[1] as f64 * zk[1] + dex[2] as f64 * zk[2]) * inv_area;
        DepthPlane {
            dex,
            dey,
            zk,
            inv_area,
            dzdx,
        }
    }

    #[inline]
    fn at(&self, e: &[i64; 3]) -> f64 {
        (e[0] as f64 * self.zk[0] + e[1] as f64 * self.zk[1] + e[2] as f64 * self.zk[2])
            * self.inv_area
    }
}

/// The depth test LESS of one sample: triangle `t` at depth `z` replaces what is nearer.
#[inline(always)]
fn depth_test(d: &mut f32, id: &mut u32, z: f32, t: u32) {
    if z < *d {
        *d = z;
        *id = t;
    }
}

/// Depths z₀ + (i + k)·∂z/∂x of samples i…i+7 of a row (sample 0 at z₀), in two f64 vectors
/// of four lanes (a multiply and an add each, as the scalar expression of [`depth_row`]'s
/// tail: the same values), then rounded to f32. `i` may be negative (lanes left of the row's
/// first sample, masked off by the caller).
#[inline(always)]
fn lane_depths((z0, dzdx): (f64, f64), i: f64) -> f32x8 {
    let at = f64x4::splat(i) + f64x4::from([0.0, 1.0, 2.0, 3.0]);
    let lo = f64x4::splat(z0) + f64x4::splat(dzdx) * at;
    let hi = f64x4::splat(z0) + f64x4::splat(dzdx) * (at + f64x4::splat(4.0));
    let (lo, hi) = (lo.to_array(), hi.to_array());
    f32x8::from(std::array::from_fn::<f32, LANES, _>(|k| {
        if k < 4 {
            lo[k] as f32
        } else {
            hi[k - 4] as f32
        }
    }))
}

/// The depth test LESS of eight adjacent samples `d` (and their ids), at depths `z`, where
/// `cov`: blends and whole stores (the compiler's own vectorisation of [`depth_test`] uses
/// masked stores, slow on AMD's Zen). [`depth_row`]'s loop spells the same step out itself:
/// written with this function and [`lane_depths`] it compiled to 8 % more instructions on
/// `fill`'s frame.
///
/// Without `DEPTH_TEST` (painter's order) every covered sample takes the triangle: the last
/// drawn wins, and the depth is written for what is drawn over the surfaces afterwards.
#[inline(always)]
fn depth_step<const DEPTH_TEST: bool, const IDS: bool>(
    dk: &mut [f32; LANES],
    ik: Option<&mut [u32; LANES]>,
    z: f32x8,
    cov: f32x8,
    t: u32,
) {
    let old = f32x8::from(*dk);
    // Opaque to the optimiser, which would otherwise turn the blends and stores below back
    // into masked stores.
    let closer = if DEPTH_TEST {
        std::hint::black_box(z.simd_lt(old) & cov)
    } else {
        std::hint::black_box(cov)
    };
    *dk = closer.select(z, old).to_array();
    if let Some(ik) = ik {
        let closer_i = closer.to_bits().cast_signed();
        let new = closer_i
            .select(i32x8::splat(t as i32), i32x8::from(ik.map(|i| i as i32)))
            .to_array();
        *ik = new.map(|x| x as u32);
    }
}

/// The coverage of samples i…i+7 of a row whose first sample has the edge values `e`, as a
/// lane mask: every E_k + bias_k + (i + l)·∂E_k/∂x ≥ 0 (as [`SetupTri::covers`]), in i64
/// lanes (exact).
#[inline(always)]
fn cover8(tri: &SetupTri, dex: &[i64; 3], e: &[i64; 3], i: i64) -> f32x8 {
    let (mut lo, mut hi) = (i64x4::splat(-1), i64x4::splat(-1));
    for k in 0..3 {
        let at = e[k] + i64::from(tri.bias[k]) + i * dex[k];
        let step = i64x4::from([0, dex[k], 2 * dex[k], 3 * dex[k]]);
        let first = i64x4::splat(at) + step;
        let second = first + i64x4::splat(4 * dex[k]);
        lo &= first.simd_gt(i64x4::splat(-1));
        hi &= second.simd_gt(i64x4::splat(-1));
    }
    let (lo, hi) = (lo.to_array(), hi.to_array());
    f32x8::from(std::array::from_fn::<f32, LANES, _>(|l| {
        f32::from_bits(if l < 4 { lo[l] } else { hi[l - 4] } as u32)
    }))
}

/// The depth test LESS along a row: sample i, at depth (z₀ + i·∂z/∂x) rounded to f32, where
/// covered: `cover8(i)` gives the coverage mask of samples i…i+7 (i a multiple of 8), `cover1(i)`
/// that of one sample of the row's tail. Eight samples at a time with blends and whole stores
/// (the compiler's own vectorisation of [`depth_test`] uses masked stores, slow on AMD's Zen);
/// the same values.
///
/// Without `DEPTH_TEST` (painter's order) every covered sample takes the triangle: the last
/// drawn wins, and the depth is written for what is drawn over the surfaces afterwards.
#[inline(always)]
fn depth_row<const DEPTH_TEST: bool, const IDS: bool>(
    d: &mut [f32],
    id: &mut [u32],
    (z0, dzdx): (f64, f64),
    t: u32,
    mut cover8: impl FnMut(usize) -> f32x8,
    mut cover1: impl FnMut(usize) -> bool,
) {
    let n = d.len();
    let mut i = 0;
    while i + LANES <= n {
        let dk = &mut d[i..i + LANES];
        // z₀ + (i + k)·∂z/∂x in two f64 vectors of four lanes (a multiply and an add each,
        // as the scalar expression of the row's tail below: the same values), then rounded
        // to f32.
        let at = f64x4::splat(i as f64) + f64x4::from([0.0, 1.0, 2.0, 3.0]);
        let lo = f64x4::splat(z0) + f64x4::splat(dzdx) * at;
        let hi = f64x4::splat(z0) + f64x4::splat(dzdx) * (at + f64x4::splat(4.0));
        let (lo, hi) = (lo.to_array(), hi.to_array());
        let z = f32x8::from(std::array::from_fn::<f32, LANES, _>(|k| {
            if k < 4 {
                lo[k] as f32
            } else {
                hi[k - 4] as f32
            }
        }));
        let cov = cover8(i);
        let old: [f32; LANES] = std::array::from_fn(|k| dk[k]);
        let old = f32x8::from(old);
        // Opaque to the optimiser, which would otherwise turn the blends and stores below back
        // into masked stores.
        let closer = if DEPTH_TEST {
            std::hint::black_box(z.simd_lt(old) & cov)
        } else {
            std::hint::black_box(cov)
        };
        dk.copy_from_slice(&closer.select(z, old).to_array());
        if IDS {
            let ik = &mut id[i..i + LANES];
            let ids: [i32; LANES] = std::array::from_fn(|k| ik[k] as i32);
            let closer_i = closer.to_bits().cast_signed();
            let new = closer_i
                .select(i32x8::splat(t as i32), i32x8::from(ids))
                .to_array();
            for (o, x) in ik.iter_mut().zip(new) {
                *o = x as u32;
            }
        }
        i += LANES;
    }
    for k in i..n {
        if cover1(k) {
            let z = (z0 + dzdx * k as f64) as f32;
            if IDS {
                if DEPTH_TEST {
                    depth_test(&mut d[k], &mut id[k], z, t);
                } else {
                    (d[k], id[k]) = (z, t);
                }
            } else if !DEPTH_TEST || z < d[k] {
                d[k] = z;
            }
        }
    }
}

/// Depth-tests the samples of [x0, x1] × [y0, y1] (inclusive, inside the tile `r`) against
/// triangle `t`, each sample's coverage tested only when `test_edges`.
#[allow(clippy::too_many_arguments)]
#[inline]
fn fill<const DEPTH_TEST: bool, const IDS: bool>(
    r: Rect,
    tri: &SetupTri,
    t: u32,
    plane: &DepthPlane,
    (x0, y0, x1, y1): (i32, i32, i32, i32),
    test_edges: bool,
    (depth, ids, w): (&mut [f32], &mut [u32], usize),
) {
    let (dex, dey) = (plane.dex, plane.dey);
    let n = (x1 - x0 + 1) as usize;
    let mut row_e = tri.edges_at(x0, y0);
    for sy in y0..=y1 {
        let base = (sy - r.y0) as usize * w + (x0 - r.x0) as usize;
        // Depth at each sample from the row's start: z₀ + i·∂z/∂x (no running sum, so the
        // value of a sample does not depend on where its row was entered).
        let z0 = plane.at(&row_e);
        let d = &mut depth[base..base + n];
        let id = if IDS {
            &mut ids[base..base + n]
        } else {
            &mut []
        };
        if test_edges {
            // The edge functions along the row, E_k + i·∂E_k/∂x, eight samples at a time in i64
            // lanes (exact): covered where every E_k + bias_k ≥ 0, as `SetupTri::covers`.
            let e = row_e;
            let cover8 = |i: usize| cover8(tri, &dex, &e, i as i64);
            let cover1 = |i: usize| {
                let at = [0, 1, 2].map(|k| e[k] + i as i64 * dex[k]);
                tri.covers(&at)
            };
            depth_row::<DEPTH_TEST, IDS>(d, id, (z0, plane.dzdx), t, cover8, cover1);
        } else {
            let all = f32x8::from_bits(i32x8::splat(-1).cast_unsigned());
            depth_row::<DEPTH_TEST, IDS>(d, id, (z0, plane.dzdx), t, |_| all, |_| true);
        }
        row_e[0] += dey[0];
        row_e[1] += dey[1];
        row_e[2] += dey[2];
    }
}

/// [`fill`] with edge tests of a box at most eight samples wide, in a tile at least eight
/// wide: each row is one step of eight lanes from the sample `s` that keeps them inside the
/// tile's row, lanes outside [x0, x1] masked off and the others given the row walk's coverage
/// and depths (the same writes, without the row walk's one-sample tail).
#[inline]
fn fill_narrow<const DEPTH_TEST: bool, const IDS: bool>(
    r: Rect,
    tri: &SetupTri,
    t: u32,
    plane: &DepthPlane,
    (x0, y0, x1, y1): (i32, i32, i32, i32),
    (depth, ids, w): (&mut [f32], &mut [u32], usize),
) {
    let (dex, dey) = (plane.dex, plane.dey);
    let s = x0.min(r.x1 - LANES as i32);
    // Lane l is the row's sample off + l (off ≤ 0).
    let off = i64::from(s - x0);
    let columns = {
        let lane = i32x8::from([0, 1, 2, 3, 4, 5, 6, 7]) + i32x8::splat(s);
        let inside = !lane.simd_lt(i32x8::splat(x0)) & !i32x8::splat(x1).simd_lt(lane);
        f32x8::from_bits(inside.cast_unsigned())
    };
    let mut row_e = tri.edges_at(x0, y0);
    for sy in y0..=y1 {
        let at = (sy - r.y0) as usize * w + (s - r.x0) as usize;
        let z = lane_depths((plane.at(&row_e), plane.dzdx), off as f64);
        let cov = cover8(tri, &dex, &row_e, off) & columns;
        let Some(dk) = depth[at..].first_chunk_mut::<LANES>() else {
            return;
        };
        let ik = if IDS {
            ids[at..].first_chunk_mut::<LANES>()
        } else {
            None
        };
        depth_step::<DEPTH_TEST, IDS>(dk, ik, z, cov, t);
        row_e[0] += dey[0];
        row_e[1] += dey[1];
        row_e[2] += dey[2];
    }
}

/// Where the rasterizer finds triangle `id` of a bin.
pub trait TriangleSource {
    fn triangle(&self, id: u32) -> &SetupTri;
}

impl TriangleSource for [SetupTri] {
    #[inline]
    fn triangle(&self, id: u32) -> &SetupTri {
        &self[id as usize]
    }
}

/// The triangle's sample box within the tile `r`, inclusive (x0, y0, x1, y1), if they meet.
#[inline]
fn box_in(tri: &SetupTri, r: Rect) -> Option<(i32, i32, i32, i32)> {
    let x0 = tri.bbox[0].max(r.x0);
    let y0 = tri.bbox[1].max(r.y0);
    let x1 = tri.bbox[2].min(r.x1 - 1);
    let y1 = tri.bbox[3].min(r.y1 - 1);
    (x0 <= x1 && y0 <= y1).then_some((x0, y0, x1, y1))
}

/// The triangle of `bin` that covers every sample of the tile `r` when every other triangle of
/// the bin covers none of them (each classified by the corners of its box within the tile, as
/// [`rasterize_tile`] classifies it): the visibility buffer would then hold that triangle at
/// every sample whatever the depths, so the tile can be shaded a whole row at a time without
/// being rasterized. `None` as soon as a triangle covers only some samples, or a second one
/// covers them all; a dense mesh's first triangle in a tile usually ends the search.
pub fn sole_cover<T: TriangleSource + ?Sized>(r: Rect, tris: &T, bin: &[u32]) -> Option<u32> {
    let mut sole = None;
    for &t in bin {
        let tri = tris.triangle(t);
        let Some((x0, y0, x1, y1)) = box_in(tri, r) else {
            continue;
        };
        let whole = (x0, y0, x1, y1) == (r.x0, r.y0, r.x1 - 1, r.y1 - 1);
        match classify(tri, &DepthPlane::new(tri), x0, y0, x1, y1) {
            Cover::None => {}
            Cover::All if whole && sole.is_none() => sole = Some(t),
            _ => return None,
        }
    }
    sole
}

/// Rasterizes the triangles `bin` (indices into `tris`, in order) into the tile `r`.
/// `depth` and `ids` are the tile's buffers, row-major, `r.width()` wide.
///
/// Each triangle's box (clipped to the tile) is first classified whole by its corners
/// (outside: skipped; inside: depth only); a box partly covered is split into 8×8 blocks on
/// the tile's grid, classified alike, so per-sample edge tests run only in blocks that a
/// triangle edge crosses. A box or block whose triangle lies wholly behind the depths already
/// in its 8×8 blocks is skipped (`raster::tile::hiz`).
pub fn rasterize_tile<T: TriangleSource + ?Sized>(
    r: Rect,
    tris: &T,
    bin: &[u32],
    depth: &mut [f32],
    ids: &mut [u32],
) {
    rasterize_tile_with::<T, true>(r, tris, bin, depth, ids)
}

/// [`rasterize_tile`] with the depth test LESS (`DEPTH_TEST`) or without it, for triangles
/// given in painter's order (back to front: [`crate::accel::bsp`]), where the last triangle
/// drawn over a sample is the one seen.
pub fn rasterize_tile_with<T: TriangleSource + ?Sized, const DEPTH_TEST: bool>(
    r: Rect,
    tris: &T,
    bin: &[u32],
    depth: &mut [f32],
    ids: &mut [u32],
) {
    let w = r.width();
    rasterize::<T, DEPTH_TEST, true>(r, tris, bin, (depth, ids, w), DEPTH_TEST);
}

/// [`rasterize_tile`] for depth alone (a shadow map's pass: no triangle ids), into rows
/// `stride` samples apart: `depth[0]` is the tile's first sample, so a tile is rasterized in
/// place in a whole image.
pub fn rasterize_depth<T: TriangleSource + ?Sized>(
    r: Rect,
    tris: &T,
    bin: &[u32],
    depth: &mut [f32],
    stride: usize,
) {
    // Without the blocks' depth bounds: on the shadow maps measured (a bumpy sphere over a
    // plane) they found little hidden and cost a sixth of the pass.
    rasterize::<T, true, false>(r, tris, bin, (depth, &mut [], stride), false);
}

/// Rasterizes `bin` into the tile `r`, skipping what the blocks' depth bounds show hidden
/// where `bounds` ([`hiz`]; the same result either way).
fn rasterize<T: TriangleSource + ?Sized, const DEPTH_TEST: bool, const IDS: bool>(
    r: Rect,
    tris: &T,
    bin: &[u32],
    (depth, ids, w): (&mut [f32], &mut [u32], usize),
    bounds: bool,
) {
    let mut hiz = hiz::HiZ::new(r, DEPTH_TEST && bounds);
    let narrow = r.width() >= LANES;
    for &t in bin {
        let tri = tris.triangle(t);
        let Some(rect) = box_in(tri, r) else {
            continue;
        };
        let (x0, y0, x1, y1) = rect;
        let plane = DepthPlane::new(tri);
        if stamp::takes(tri, r, rect) {
            // Too small for the bounds to pay: stamped without them (the bounds stay valid).
            stamp::stamp::<DEPTH_TEST, IDS>(r, tri, t, &plane, rect, (depth, ids, w));
            continue;
        }
        // The triangle's nearest and farthest depths (a sample's lies between).
        let near = tri.z[0].min(tri.z[1]).min(tri.z[2]);
        let far = tri.z[0].max(tri.z[1]).max(tri.z[2]);
        if hiz.hidden(r, rect, near) {
            continue;
        }
        if x1 - x0 < BLOCK && y1 - y0 < BLOCK {
            // A box no bigger than a block (most triangles of a dense mesh): classifying it
            // costs about what testing its samples does.
            if narrow {
                fill_narrow::<DEPTH_TEST, IDS>(r, tri, t, &plane, rect, (depth, ids, w));
            } else {
                fill::<DEPTH_TEST, IDS>(r, tri, t, &plane, rect, true, (depth, ids, w));
            }
            continue;
        }
        match classify(tri, &plane, x0, y0, x1, y1) {
            Cover::None => {}
            Cover::All => {
                fill::<DEPTH_TEST, IDS>(r, tri, t, &plane, rect, false, (depth, ids, w));
                hiz.covered(r, rect, far);
            }
            Cover::Some => {
                // Blocks of the tile's 8×8 grid that meet the box.
                let gx = |x: i32| r.x0 + (x - r.x0).div_euclid(BLOCK) * BLOCK;
                let gy = |y: i32| r.y0 + (y - r.y0).div_euclid(BLOCK) * BLOCK;
                let mut by = gy(y0);
                while by <= y1 {
                    let (ry0, ry1) = (by.max(y0), (by + BLOCK - 1).min(y1));
                    let mut bx = gx(x0);
                    while bx <= x1 {
                        let (rx0, rx1) = (bx.max(x0), (bx + BLOCK - 1).min(x1));
                        let block = (rx0, ry0, rx1, ry1);
                        let cover = match hiz.hidden(r, block, near) {
                            true => Cover::None,
                            false => classify(tri, &plane, rx0, ry0, rx1, ry1),
                        };
                        if cover == Cover::Some && narrow {
                            fill_narrow::<DEPTH_TEST, IDS>(
                                r,
                                tri,
                                t,
                                &plane,
                                block,
                                (depth, ids, w),
                            );
                            hiz.refresh(r, block, depth, w);
                        } else if cover != Cover::None {
                            // Per-sample edge tests only where an edge crosses the block.
                            let test_edges = cover == Cover::Some;
                            fill::<DEPTH_TEST, IDS>(
                                r,
                                tri,
                                t,
                                &plane,
                                block,
                                test_edges,
                                (depth, ids, w),
                            );
                            if test_edges {
                                hiz.refresh(r, block, depth, w);
                            } else {
                                hiz.covered(r, block, far);
                            }
                        }
                        bx += BLOCK;
                    }
                    by += BLOCK;
                }
            }
        }
    }
}

mod hiz;
mod stamp;
#[cfg(test)]
mod tests;
