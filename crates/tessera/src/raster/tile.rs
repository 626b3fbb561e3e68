//! Rasterization of one screen tile into a visibility buffer: for every sample, the depth and
//! the index of the nearest triangle covering it (depth test LESS, triangles in submission order,
//! so the result does not depend on how tiles are spread over threads).

use super::setup::SetupTri;
use wide::{f32x8, i32x8, i64x4};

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
/// every sample is, and if all four are inside every edge every sample is.
#[inline]
fn classify(tri: &SetupTri, x0: i32, y0: i32, x1: i32, y1: i32) -> Cover {
    let c = [
        tri.edges_at(x0, y0),
        tri.edges_at(x1, y0),
        tri.edges_at(x0, y1),
        tri.edges_at(x1, y1),
    ];
    let mut all = true;
    for k in 0..3 {
        let inside = |e: &[i64; 3]| e[k] + i64::from(tri.bias[k]) >= 0;
        let n_in = c.iter().filter(|e| inside(e)).count();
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
        let inv_area = 1.0 / tri.area as f64;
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

/// The depth test LESS along a row: sample i, at depth (z₀ + i·∂z/∂x) rounded to f32, where
/// covered: `cover8(i)` gives the coverage mask of samples i…i+7 (i a multiple of 8), `cover1(i)`
/// that of one sample of the row's tail. Eight samples at a time with blends and whole stores
/// (the compiler's own vectorisation of [`depth_test`] uses masked stores, slow on AMD's Zen);
/// the same values.
///
/// Without `DEPTH_TEST` (painter's order) every covered sample takes the triangle: the last
/// drawn wins, and the depth is written for what is drawn over the surfaces afterwards.
#[inline(always)]
fn depth_row<const DEPTH_TEST: bool>(
    d: &mut [f32],
    id: &mut [u32],
    (z0, dzdx): (f64, f64),
    t: u32,
    mut cover8: impl FnMut(usize) -> f32x8,
    mut cover1: impl FnMut(usize) -> bool,
) {
    let n = d.len().min(id.len());
    let mut i = 0;
    let (dc, ic) = (d.chunks_exact_mut(LANES), id.chunks_exact_mut(LANES));
    for (dk, ik) in dc.zip(ic) {
        let z = f32x8::from(std::array::from_fn::<f32, LANES, _>(|k| {
            (z0 + dzdx * (i + k) as f64) as f32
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
        let ids: [i32; LANES] = std::array::from_fn(|k| ik[k] as i32);
        let closer_i = closer.to_bits().cast_signed();
        let new = closer_i
            .select(i32x8::splat(t as i32), i32x8::from(ids))
            .to_array();
        for (o, x) in ik.iter_mut().zip(new) {
            *o = x as u32;
        }
        i += LANES;
    }
    for k in i..n {
        if cover1(k) {
            let z = (z0 + dzdx * k as f64) as f32;
            if DEPTH_TEST {
                depth_test(&mut d[k], &mut id[k], z, t);
            } else {
                (d[k], id[k]) = (z, t);
            }
        }
    }
}

/// Depth-tests the samples of [x0, x1] × [y0, y1] (inclusive, inside the tile `r`) against
/// triangle `t`, each sample's coverage tested only when `test_edges`.
#[allow(clippy::too_many_arguments)]
#[inline]
fn fill<const DEPTH_TEST: bool>(
    r: Rect,
    tri: &SetupTri,
    t: u32,
    plane: &DepthPlane,
    (x0, y0, x1, y1): (i32, i32, i32, i32),
    test_edges: bool,
    depth: &mut [f32],
    ids: &mut [u32],
) {
    let w = r.width();
    let (dex, dey) = (plane.dex, plane.dey);
    let n = (x1 - x0 + 1) as usize;
    let mut row_e = tri.edges_at(x0, y0);
    for sy in y0..=y1 {
        let base = (sy - r.y0) as usize * w + (x0 - r.x0) as usize;
        // Depth at each sample from the row's start: z₀ + i·∂z/∂x (no running sum, so the
        // value of a sample does not depend on where its row was entered).
        let z0 = plane.at(&row_e);
        let (d, id) = (&mut depth[base..base + n], &mut ids[base..base + n]);
        if test_edges {
            // The edge functions along the row, E_k + i·∂E_k/∂x, eight samples at a time in i64
            // lanes (exact): covered where every E_k + bias_k ≥ 0, as `SetupTri::covers`.
            let e = row_e;
            let cover8 = |i: usize| {
                let (mut lo, mut hi) = (i64x4::splat(-1), i64x4::splat(-1));
                for k in 0..3 {
                    let at = e[k] + i64::from(tri.bias[k]) + i as i64 * dex[k];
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
            };
            let cover1 = |i: usize| {
                let at = [0, 1, 2].map(|k| e[k] + i as i64 * dex[k]);
                tri.covers(&at)
            };
            depth_row::<DEPTH_TEST>(d, id, (z0, plane.dzdx), t, cover8, cover1);
        } else {
            let all = f32x8::from_bits(i32x8::splat(-1).cast_unsigned());
            depth_row::<DEPTH_TEST>(d, id, (z0, plane.dzdx), t, |_| all, |_| true);
        }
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

/// Rasterizes the triangles `bin` (indices into `tris`, in order) into the tile `r`.
/// `depth` and `ids` are the tile's buffers, row-major, `r.width()` wide.
///
/// Each triangle's box (clipped to the tile) is first classified whole by its corners
/// (outside: skipped; inside: depth only); a box partly covered is split into 8×8 blocks on
/// the tile's grid, classified alike, so per-sample edge tests run only in blocks that a
/// triangle edge crosses.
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
    for &t in bin {
        let tri = tris.triangle(t);
        let x0 = tri.bbox[0].max(r.x0);
        let y0 = tri.bbox[1].max(r.y0);
        let x1 = tri.bbox[2].min(r.x1 - 1);
        let y1 = tri.bbox[3].min(r.y1 - 1);
        if x0 > x1 || y0 > y1 {
            continue;
        }
        let plane = DepthPlane::new(tri);
        if x1 - x0 < BLOCK && y1 - y0 < BLOCK {
            // A box no bigger than a block (most triangles of a dense mesh): classifying it
            // costs about what testing its samples does.
            fill::<DEPTH_TEST>(r, tri, t, &plane, (x0, y0, x1, y1), true, depth, ids);
            continue;
        }
        match classify(tri, x0, y0, x1, y1) {
            Cover::None => {}
            Cover::All => {
                fill::<DEPTH_TEST>(r, tri, t, &plane, (x0, y0, x1, y1), false, depth, ids)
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
                        let rect = (rx0, ry0, rx1, ry1);
                        match classify(tri, rx0, ry0, rx1, ry1) {
                            Cover::None => {}
                            Cover::All => {
                                fill::<DEPTH_TEST>(r, tri, t, &plane, rect, false, depth, ids)
                            }
                            Cover::Some => {
                                fill::<DEPTH_TEST>(r, tri, t, &plane, rect, true, depth, ids)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec4;
    use crate::raster::setup::{setup_triangle, Viewport};
    use crate::raster::{ClipVertex, NV};

    /// A clip-space vertex at sample-space position (sx, sy) on a `w`×`h` target, depth z.
    fn at(sx: f32, sy: f32, z: f32, w: u32, h: u32) -> ClipVertex {
        ClipVertex {
            clip: Vec4::new(sx / w as f32 * 2.0 - 1.0, 1.0 - sy / h as f32 * 2.0, z, 1.0),
            var: [0.0; NV],
        }
    }

    /// Coverage count per sample of a list of triangles (each rasterized into its own buffer).
    fn coverage(tris_xy: &[[(f32, f32); 3]], w: u32, h: u32) -> Vec<u32> {
        let vp = Viewport {
            width: w,
            height: h,
            depth: crate::raster::setup::DepthKey::ZOverW,
        };
        let mut count = vec![0u32; (w * h) as usize];
        for t in tris_xy {
            let verts = t.map(|(x, y)| at(x, y, 0.5, w, h));
            let Some(st) = setup_triangle(
                &vp,
                [0, 1, 2],
                [&verts[0], &verts[1], &verts[2]],
                true,
                false,
                0,
            ) else {
                continue;
            };
            let r = Rect {
                x0: 0,
                y0: 0,
                x1: w as i32,
                y1: h as i32,
            };
            let mut depth = vec![f32::INFINITY; (w * h) as usize];
            let mut ids = vec![NO_TRIANGLE; (w * h) as usize];
            rasterize_tile(r, &[st][..], &[0], &mut depth, &mut ids);
            for (c, id) in count.iter_mut().zip(&ids) {
                *c += u32::from(*id != NO_TRIANGLE);
            }
        }
        count
    }

    #[test]
    fn small_triangles_are_kept_exactly_when_they_cover_a_sample() {
        // Triangles whose box holds at most 2×2 sample centres are tested at setup: kept when
        // (and only when) the rasterizer would cover a centre, by the top-left rule, with a
        // fan of tiny triangles around one centre covering it exactly once.
        let vp = Viewport {
            width: 8,
            height: 8,
            depth: crate::raster::setup::DepthKey::ZOverW,
        };
        let setup = |t: [(f32, f32); 3]| {
            let v = t.map(|(x, y)| at(x, y, 0.5, 8, 8));
            setup_triangle(&vp, [0, 1, 2], [&v[0], &v[1], &v[2]], true, false, 0)
        };
        // Between the centres (3.5, 3.5) and (4.5, 3.5): nothing.
        assert!(setup([(3.7, 3.3), (4.3, 3.3), (4.0, 3.9)]).is_none());
        // Around (3.5, 3.5): kept.
        assert!(setup([(3.2, 3.2), (3.9, 3.3), (3.4, 3.9)]).is_some());
        // Box of 2×2 centres, covering only (4.5, 4.5): kept.
        assert!(setup([(4.45, 4.45), (5.6, 4.45), (4.45, 5.6)]).is_some());
        // A fan of eight triangles around the centre (2.5, 2.5): it is covered once, the
        // triangles that do not reach it are dropped, and coverage matches rasterization.
        let c = (2.5f32, 2.5f32);
        let ring: Vec<(f32, f32)> = (0..8)
            .map(|k| {
                let a = k as f32 * std::f32::consts::FRAC_PI_4 + 0.1;
                (c.0 + 0.3 * a.cos(), c.1 + 0.3 * a.sin())
            })
            .collect();
        let fan: Vec<[(f32, f32); 3]> = (0..8).map(|k| [c, ring[k], ring[(k + 1) % 8]]).collect();
        let kept = fan.iter().filter(|t| setup(**t).is_some()).count();
        assert_eq!(kept, 1, "exactly one fan triangle owns the centre");
        let count = coverage(&fan, 8, 8);
        assert_eq!(count.iter().sum::<u32>(), 1);
        assert_eq!(count[2 * 8 + 2], 1);
    }

    #[test]
    fn shared_edge_covers_each_sample_once() {
        // A square split along its diagonal, corners exactly on sample centres and between them.
        for (a, b) in [
            ((2.0, 2.0), (14.0, 14.0)),
            ((2.5, 2.5), (13.5, 13.5)),
            ((1.3, 2.7), (12.9, 15.1)),
        ] {
            let (x0, y0) = a;
            let (x1, y1) = b;
            let t1 = [(x0, y0), (x1, y0), (x1, y1)];
            let t2 = [(x0, y0), (x1, y1), (x0, y1)];
            let c = coverage(&[t1, t2], 16, 16);
            assert!(c.iter().all(|&n| n <= 1), "a sample covered twice");
            // Inside the square every sample is covered exactly once.
            for sy in 0..16 {
                for sx in 0..16 {
                    let (cx, cy) = (sx as f32 + 0.5, sy as f32 + 0.5);
                    if cx > x0 && cx < x1 && cy > y0 && cy < y1 {
                        assert_eq!(c[sy * 16 + sx], 1, "sample ({sx},{sy}) of {a:?}-{b:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn fan_around_a_sample_centre_covers_it_once() {
        // Eight triangles around a vertex that sits exactly on a sample centre, with edges along
        // rows, columns and diagonals through sample centres: the hardest case for a fill rule.
        let c = (8.5f32, 8.5f32);
        let mut tris = Vec::new();
        for k in 0..8 {
            let a0 = k as f32 * std::f32::consts::FRAC_PI_4;
            let a1 = a0 + std::f32::consts::FRAC_PI_4;
            let r = 6.0;
            let p0 = (
                (c.0 + r * a0.cos()).round() + 0.5,
                (c.1 + r * a0.sin()).round() + 0.5,
            );
            let p1 = (
                (c.0 + r * a1.cos()).round() + 0.5,
                (c.1 + r * a1.sin()).round() + 0.5,
            );
            tris.push([c, p0, p1]);
        }
        let cov = coverage(&tris, 18, 18);
        assert!(cov.iter().all(|&n| n <= 1), "a sample covered twice");
        assert_eq!(
            cov[8 * 18 + 8],
            1,
            "the centre sample is covered exactly once"
        );
        // The samples strictly inside the octagon-ish fan, along the rows through the centre.
        for d in -4i32..=4 {
            assert_eq!(cov[(8 * 18 + 8 + d) as usize], 1, "row sample {d}");
            assert_eq!(cov[((8 + d) * 18 + 8) as usize], 1, "column sample {d}");
        }
    }

    #[test]
    fn blocks_cover_exactly_the_samples_the_edge_functions_include() {
        // Random triangles over an offset tile (not on the block grid's origin), against the
        // plain per-sample test of the fill rule.
        let (w, h) = (96u32, 80u32);
        let vp = Viewport {
            width: w,
            height: h,
            depth: crate::raster::setup::DepthKey::ZOverW,
        };
        let r = Rect {
            x0: 13,
            y0: 21,
            x1: 13 + 45,
            y1: 21 + 37,
        };
        let mut seed = 12345u64;
        let mut rnd = |lo: f32, hi: f32| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((seed >> 40) as f32 / (1u64 << 24) as f32)
        };
        for _ in 0..300 {
            let pts: Vec<(f32, f32)> = (0..3)
                .map(|_| (rnd(-20.0, w as f32 + 20.0), rnd(-20.0, h as f32 + 20.0)))
                .collect();
            let verts = [0, 1, 2].map(|k| at(pts[k].0, pts[k].1, 0.5, w, h));
            let Some(st) = setup_triangle(
                &vp,
                [0, 1, 2],
                [&verts[0], &verts[1], &verts[2]],
                true,
                false,
                0,
            ) else {
                continue;
            };
            let n = r.width() * r.height();
            let mut depth = vec![f32::INFINITY; n];
            let mut ids = vec![NO_TRIANGLE; n];
            rasterize_tile(r, &[st][..], &[0], &mut depth, &mut ids);
            for sy in r.y0..r.y1 {
                for sx in r.x0..r.x1 {
                    let inside = sx >= st.bbox[0]
                        && sx <= st.bbox[2]
                        && sy >= st.bbox[1]
                        && sy <= st.bbox[3]
                        && st.covers(&st.edges_at(sx, sy));
                    let i = (sy - r.y0) as usize * r.width() + (sx - r.x0) as usize;
                    assert_eq!(ids[i] == 0, inside, "sample ({sx},{sy}) of {pts:?}");
                }
            }
        }
    }

    #[test]
    fn nearer_triangle_wins_whatever_the_order() {
        let (w, h) = (8, 8);
        let vp = Viewport {
            width: w,
            height: h,
            depth: crate::raster::setup::DepthKey::ZOverW,
        };
        let near = [(0.0, 0.0), (8.0, 0.0), (0.0, 8.0)].map(|(x, y)| at(x, y, 0.2, w, h));
        let far = [(0.0, 0.0), (8.0, 0.0), (0.0, 8.0)].map(|(x, y)| at(x, y, 0.7, w, h));
        let mk = |v: &[ClipVertex; 3], i| {
            setup_triangle(&vp, [0, 1, 2], [&v[0], &v[1], &v[2]], true, false, i).unwrap()
        };
        let tris = [mk(&near, 0), mk(&far, 1)];
        for order in [[0u32, 1], [1, 0]] {
            let r = Rect {
                x0: 0,
                y0: 0,
                x1: 8,
                y1: 8,
            };
            let mut depth = vec![f32::INFINITY; 64];
            let mut ids = vec![NO_TRIANGLE; 64];
            rasterize_tile(r, &tris[..], &order, &mut depth, &mut ids);
            assert_eq!(ids[0], 0);
            assert!((depth[0] - 0.2).abs() < 1e-6);
        }
    }

    #[test]
    fn back_faces_can_be_culled() {
        let vp = Viewport {
            width: 8,
            height: 8,
            depth: crate::raster::setup::DepthKey::ZOverW,
        };
        // Counter-clockwise on screen with y up = clockwise in y-down sample space order below.
        let ccw = [(1.0, 7.0), (7.0, 7.0), (1.0, 1.0)].map(|(x, y)| at(x, y, 0.5, 8, 8));
        let cw = [ccw[0], ccw[2], ccw[1]];
        assert!(
            setup_triangle(&vp, [0, 1, 2], [&ccw[0], &ccw[1], &ccw[2]], true, true, 0)
                .unwrap()
                .front
        );
        assert!(setup_triangle(&vp, [0, 1, 2], [&cw[0], &cw[1], &cw[2]], true, true, 0).is_none());
        assert!(
            !setup_triangle(&vp, [0, 1, 2], [&cw[0], &cw[1], &cw[2]], true, false, 0)
                .unwrap()
                .front
        );
    }
}
