//! The tile rasterizer's tests: coverage by the top-left rule, blocks against per-sample
//! tests, the depth test, and the depth-only path against the full one.

use super::*;
use crate::math::Vec4;
use crate::raster::setup::{setup_triangle, DepthKey, Viewport};
use crate::raster::{ClipVertex, NV};

/// The viewport of a `w`×`h` target with depth key `depth`.
fn viewport(w: u32, h: u32, depth: DepthKey) -> Viewport {
    Viewport {
        width: w,
        height: h,
        depth,
    }
}

/// A clip-space vertex at sample-space position (sx, sy) on a `w`×`h` target, depth z.
fn at(sx: f32, sy: f32, z: f32, w: u32, h: u32) -> ClipVertex {
    ClipVertex {
        clip: Vec4::new(sx / w as f32 * 2.0 - 1.0, 1.0 - sy / h as f32 * 2.0, z, 1.0),
        var: [0.0; NV],
    }
}

/// Coverage count per sample of a list of triangles (each rasterized into its own buffer).
fn coverage(tris_xy: &[[(f32, f32); 3]], w: u32, h: u32) -> Vec<u32> {
    let vp = viewport(w, h, DepthKey::ZOverW);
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
    let vp = viewport(8, 8, DepthKey::ZOverW);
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
    let vp = viewport(w, h, DepthKey::ZOverW);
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
    let vp = viewport(w, h, DepthKey::ZOverW);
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
    let vp = viewport(8, 8, DepthKey::ZOverW);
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

#[test]
fn depth_only_rasterization_matches_the_full_one_in_place() {
    // Random triangles (big and small, any depth, both orientations) into one tile of a
    // larger image: the depth-only path, writing in place with the image's stride, gives the
    // depths of the tile-buffer path and leaves the rest of the image alone.
    let (w, h) = (96u32, 80u32);
    let vp = viewport(w, h, DepthKey::ZOverW);
    let mut rng = crate::test_rng::Rng(0x9E37_79B9_7F4A_7C15);
    for case in 0..40 {
        let mut tris = Vec::new();
        while tris.len() < 60 {
            let size = if rng.below(4) == 0 { 60.0 } else { 4.0 };
            let (cx, cy) = (rng.unit() * w as f32, rng.unit() * h as f32);
            let v: [ClipVertex; 3] = std::array::from_fn(|_| {
                let (x, y) = (
                    cx + (rng.unit() - 0.5) * size,
                    cy + (rng.unit() - 0.5) * size,
                );
                at(x, y, rng.unit(), w, h)
            });
            let id = tris.len() as u32;
            if let Some(t) = setup_triangle(&vp, [0, 1, 2], [&v[0], &v[1], &v[2]], true, false, id)
            {
                tris.push(t);
            }
        }
        let r = Rect {
            x0: 16,
            y0: 8,
            x1: 16 + 64,
            y1: 8 + 64 - (case % 3) * 7,
        };
        let bin: Vec<u32> = (0..tris.len() as u32).collect();
        let n = r.width() * r.height();
        let (mut depth, mut ids) = (vec![f32::INFINITY; n], vec![NO_TRIANGLE; n]);
        rasterize_tile(r, &tris[..], &bin, &mut depth, &mut ids);
        let mut image = vec![f32::INFINITY; (w * h) as usize];
        let first = r.y0 as usize * w as usize + r.x0 as usize;
        rasterize_depth(r, &tris[..], &bin, &mut image[first..], w as usize);
        let mut drawn = 0;
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                let got = image[(y * w as i32 + x) as usize];
                if x >= r.x0 && x < r.x1 && y >= r.y0 && y < r.y1 {
                    let want = depth[(y - r.y0) as usize * r.width() + (x - r.x0) as usize];
                    assert_eq!(got.to_bits(), want.to_bits(), "case {case} at ({x}, {y})");
                    drawn += usize::from(want.is_finite());
                } else {
                    assert_eq!(
                        got,
                        f32::INFINITY,
                        "case {case}: ({x}, {y}) is outside the tile"
                    );
                }
            }
        }
        assert!(drawn > 100, "case {case}: only {drawn} samples drawn");
    }
}

/// A box: `(x0, y0, x1, y1)`, inclusive.
type Box4 = (i32, i32, i32, i32);

/// A filler of a box: `(triangle, plane, box, depth test, ids, depths, ids)`.
type Filler =
    dyn Fn(&SetupTri, &DepthPlane, (i32, i32, i32, i32), bool, bool, &mut [f32], &mut [u32]);

/// Compares `other` with the row walk ([`fill`] with edge tests) on random triangles of the
/// given sizes (in samples) around the tile `r` whose boxes `takes` accepts, bit for bit: the
/// same coverage (ties on sample centres included), the same rounding of the depth plane, with
/// and without the depth test and the ids. With `blocks`, each box is cut to the tile's 8×8
/// block of its first sample, as a partly covered box is split. Returns how many triangles
/// were compared.
fn against_the_row_walk(
    r: Rect,
    blocks: bool,
    sizes: &[f32],
    takes: &dyn Fn(&SetupTri, Box4) -> bool,
    other: &Filler,
) -> usize {
    let (w, h) = (r.x1 as u32 + 8, r.y1 as u32 + 8);
    let vp = viewport(w, h, DepthKey::Reciprocal);
    let (tw, th) = (r.width(), r.height());
    let mut g = crate::test_rng::Rng(0x9E37_79B9_7F4A_7C15);
    let mut taken = 0;
    for round in 0..12000 {
        let size = sizes[round % sizes.len()];
        let (cx, cy) = (
            r.x0 as f32 - 2.0 + g.unit() * (tw as f32 + 4.0),
            r.y0 as f32 - 2.0 + g.unit() * (th as f32 + 4.0),
        );
        let verts: [ClipVertex; 3] = std::array::from_fn(|_| {
            let mut x = cx + (g.unit() - 0.5) * size;
            let mut y = cy + (g.unit() - 0.5) * size;
            if round % 3 == 0 {
                // On the half-sample grid: edges through sample centres.
                x = (x * 2.0).round() / 2.0;
                y = (y * 2.0).round() / 2.0;
            }
            let mut v = at(x, y, 0.0, w, h);
            // Depths that vary across the triangle, in perspective.
            v.clip.w = 1.0 + 4.0 * g.unit();
            v.clip = Vec4::new(v.clip.x * v.clip.w, v.clip.y * v.clip.w, 0.5, v.clip.w);
            v
        });
        let Some(tri) = setup_triangle(
            &vp,
            [0, 1, 2],
            [&verts[0], &verts[1], &verts[2]],
            true,
            false,
            0,
        ) else {
            continue;
        };
        let (x0, y0) = (tri.bbox[0].max(r.x0), tri.bbox[1].max(r.y0));
        let (mut x1, mut y1) = (tri.bbox[2].min(r.x1 - 1), tri.bbox[3].min(r.y1 - 1));
        if blocks {
            let block = |c: i32, c0: i32| c0 + (c - c0).div_euclid(BLOCK) * BLOCK + BLOCK - 1;
            (x1, y1) = (x1.min(block(x0, r.x0)), y1.min(block(y0, r.y0)));
        }
        let rect = (x0, y0, x1, y1);
        if x0 > x1 || y0 > y1 || !takes(&tri, rect) {
            continue;
        }
        taken += 1;
        let plane = DepthPlane::new(&tri);
        // What is already there: depths around the triangle's, some ids.
        let before: Vec<f32> = (0..tw * th).map(|_| -0.9 + 0.8 * g.unit()).collect();
        let ids0: Vec<u32> = (0..tw * th).map(|i| i as u32 % 5).collect();
        macro_rules! both {
            ($dt:literal, $ids:literal) => {{
                let (mut d1, mut i1) = (before.clone(), ids0.clone());
                let (mut d2, mut i2) = (before.clone(), ids0.clone());
                fill::<$dt, $ids>(r, &tri, 7, &plane, rect, true, (&mut d1, &mut i1, tw));
                other(&tri, &plane, rect, $dt, $ids, &mut d2, &mut i2);
                let bits = |d: &[f32]| d.iter().map(|z| z.to_bits()).collect::<Vec<_>>();
                assert_eq!(
                    bits(&d1),
                    bits(&d2),
                    "{tri:?}, depth test {}, ids {}",
                    $dt,
                    $ids
                );
                assert_eq!(i1, i2, "{tri:?}");
            }};
        }
        both!(true, true);
        both!(false, true);
        both!(true, false);
    }
    taken
}

/// Calls `$f::<DEPTH_TEST, IDS>(r, tri, 7, plane, rect, (depth, ids, width))` for the flags
/// given at run time.
macro_rules! filler {
    ($($f:ident)::+, $r:expr) => {
        &move |tri: &SetupTri, plane: &DepthPlane, rect, dt: bool, ids: bool, d: &mut [f32], i: &mut [u32]| {
            let (r, tw) = ($r, $r.width());
            match (dt, ids) {
                (true, true) => $($f)::+::<true, true>(r, tri, 7, plane, rect, (d, i, tw)),
                (false, true) => $($f)::+::<false, true>(r, tri, 7, plane, rect, (d, i, tw)),
                (true, false) => $($f)::+::<true, false>(r, tri, 7, plane, rect, (d, i, tw)),
                (false, false) => $($f)::+::<false, false>(r, tri, 7, plane, rect, (d, i, tw)),
            }
        }
    };
}

/// The stamp gives every small box the depths and ids the row walk gives it, bit for bit;
/// triangles up to the stamp's extent (clipped to a few samples by the tile's edges) included.
#[test]
fn the_stamp_matches_the_row_walk() {
    // A tile away from the image's origin, so its offsets matter.
    let r = Rect {
        x0: 16,
        y0: 8,
        x1: 32,
        y1: 20,
    };
    let takes = |tri: &SetupTri, rect| stamp::takes(tri, r, rect);
    let taken = against_the_row_walk(
        r,
        false,
        &[0.7, 2.0, 4.2, 7.9],
        &takes,
        filler!(stamp::stamp, r),
    );
    assert!(taken > 2000, "the stamp took {taken} triangles");
}

/// Boxes at most eight samples wide, one step of eight lanes a row, give the row walk's
/// depths and ids bit for bit: in the tile's middle; at its right edge, where the step starts
/// left of the box; and cut to a block, where the lanes past the box are covered but belong
/// to the next block (both must be left alone).
#[test]
fn the_narrow_rows_match_the_row_walk() {
    let r = Rect {
        x0: 16,
        y0: 8,
        x1: 36,
        y1: 24,
    };
    let takes = |_: &SetupTri, (x0, _, x1, _): Box4| x1 - x0 < LANES as i32;
    let edge = |tri: &SetupTri, rect: Box4| takes(tri, rect) && rect.0 + LANES as i32 > r.x1;
    let sizes = [1.5, 4.2, 7.9, 11.0];
    let taken = against_the_row_walk(r, false, &sizes, &takes, filler!(fill_narrow, r));
    let at_the_edge = against_the_row_walk(r, false, &[7.9, 11.0], &edge, filler!(fill_narrow, r));
    let cut = against_the_row_walk(r, true, &[11.0, 20.0], &takes, filler!(fill_narrow, r));
    assert!(taken > 4000, "{taken} narrow boxes");
    assert!(
        at_the_edge > 500,
        "{at_the_edge} narrow boxes at the tile's right edge"
    );
    assert!(cut > 4000, "{cut} boxes cut to a block");
}

/// The blocks' depth bounds change nothing: random triangles, some large and in front,
/// many behind them, in a tile of whole and partial blocks, give the same depths and ids
/// with the bounds as without, bit for bit; and the bounds did hide boxes.
#[test]
fn the_depth_bounds_hide_only_what_fails_the_depth_test() {
    let (w, h) = (60u32, 44u32);
    let vp = viewport(w, h, DepthKey::Reciprocal);
    // A tile whose last block column and row are partial.
    let r = Rect {
        x0: 8,
        y0: 4,
        x1: 52,
        y1: 38,
    };
    let (tw, th) = (r.width(), r.height());
    let mut g = crate::test_rng::Rng(0x5851_F42D_4C95_7F2D);
    for case in 0..40 {
        let mut tris = Vec::new();
        for k in 0..300 {
            let size = [1.5, 6.0, 14.0, 40.0, 90.0][k % 5];
            let (cx, cy) = (
                r.x0 as f32 + g.unit() * tw as f32,
                r.y0 as f32 + g.unit() * th as f32,
            );
            // Depth falls back with the triangle's index, plus jitter, so that later ones are
            // mostly behind earlier ones, some in front, a few crossing.
            // Every other case in a thin slab, where the bounds' margins decide.
            let spread = [0.8, 0.004][case % 2];
            let base = 0.5 + spread * (k as f32 / 300.0 - 0.5 + 0.25 * (g.unit() - 0.5));
            let verts: [ClipVertex; 3] = std::array::from_fn(|_| {
                let x = cx + (g.unit() - 0.5) * size;
                let y = cy + (g.unit() - 0.5) * size;
                // In perspective: the key is −1/w, w the distance.
                let d = 1.0 + 9.0 * (base + spread / 16.0 * (g.unit() - 0.5)).clamp(0.01, 0.99);
                let mut v = at(x, y, 0.0, w, h);
                v.clip = Vec4::new(v.clip.x * d, v.clip.y * d, 0.5 * d, d);
                v
            });
            if let Some(t) = setup_triangle(
                &vp,
                [0, 1, 2],
                [&verts[0], &verts[1], &verts[2]],
                true,
                false,
                0,
            ) {
                tris.push(t);
            }
        }
        let bin: Vec<u32> = (0..tris.len() as u32).collect();
        let run = |bounds: bool| {
            let (mut d, mut ids) = (vec![1.0f32; tw * th], vec![NO_TRIANGLE; tw * th]);
            rasterize::<[SetupTri], true, true>(r, &tris[..], &bin, (&mut d, &mut ids, tw), bounds);
            (d.iter().map(|z| z.to_bits()).collect::<Vec<_>>(), ids)
        };
        let (with, without) = (run(true), run(false));
        assert_eq!(with.0, without.0, "case {case}: depths");
        assert_eq!(with.1, without.1, "case {case}: ids");
    }
}

#[test]
fn a_sole_cover_is_what_the_visibility_buffer_holds_everywhere() {
    // Scenes of a few triangles on a 64×64 target, 16×16 tiles: large ones across many tiles,
    // some with corners on sample centres (ties settled by the top-left rule), small ones,
    // and slivers whose boxes reach into tiles they do not cover. Wherever `sole_cover` names
    // a triangle, rasterizing the tile must give that triangle at every sample; and it must
    // name one in the tiles where it can.
    let (w, h) = (64u32, 64u32);
    let vp = viewport(w, h, DepthKey::ZOverW);
    let mut g = crate::test_rng::Rng(0x2545_F491_4F6C_DD1D);
    let mut r = move || g.unit();
    let (mut named, mut tiles) = (0, 0);
    for scene in 0..300 {
        let mut tris = Vec::new();
        for k in 0..1 + scene % 5 {
            let size = [300.0, 60.0, 6.0, 500.0][k % 4];
            let (cx, cy) = (r() * 64.0, r() * 64.0);
            let mut p = [(0.0f32, 0.0f32); 3];
            for c in &mut p {
                *c = (cx + (r() - 0.5) * size, cy + (r() - 0.5) * size);
                if scene % 3 == 0 {
                    // On sample centres.
                    *c = (c.0.floor() + 0.5, c.1.floor() + 0.5);
                }
            }
            let v = p.map(|(x, y)| at(x, y, 0.2 + 0.6 * r(), w, h));
            tris.extend(setup_triangle(
                &vp,
                [0, 1, 2],
                [&v[0], &v[1], &v[2]],
                true,
                false,
                0,
            ));
        }
        let bin: Vec<u32> = (0..tris.len() as u32).collect();
        for (tx, ty) in (0..4).flat_map(|y| (0..4).map(move |x| (x, y))) {
            let t = Rect {
                x0: 16 * tx,
                y0: 16 * ty,
                x1: 16 * tx + 16,
                y1: 16 * ty + 16,
            };
            let mut depth = vec![f32::INFINITY; 256];
            let mut ids = vec![NO_TRIANGLE; 256];
            rasterize_tile(t, &tris[..], &bin, &mut depth, &mut ids);
            tiles += 1;
            let seen: std::collections::BTreeSet<u32> = ids.iter().copied().collect();
            match sole_cover(t, &tris[..], &bin) {
                Some(s) => {
                    assert!(ids.iter().all(|&i| i == s), "scene {scene}, tile {tx},{ty}");
                    named += 1;
                }
                None => {
                    // Only where the tile is not one triangle at every sample with the
                    // others out of it: a tile of one triangle is named unless another
                    // triangle's samples are hidden behind it or only its box's corners
                    // straddle an edge (then the classification cannot tell).
                    if seen.len() == 1 && !seen.contains(&NO_TRIANGLE) && tris.len() == 1 {
                        panic!("scene {scene}, tile {tx},{ty}: one triangle everywhere, not named");
                    }
                }
            }
        }
    }
    assert!(named > tiles / 10, "{named} of {tiles} tiles named");
}
