//! A frame's vertex pool: the vertex stage's output (clip-space vertices at the frame's
//! [`Width`], and beside each its screen vertex for the setup), written in parallel, and the
//! per-thread buffers it reuses.

use crate::raster::clip::ClipVolume;
use crate::raster::setup::{ScreenVertex, Viewport};
use crate::raster::vertex::ClipVertex;
use crate::raster::vertex_pool::{each_width, Row, VertexPool, Width};
use rayon::prelude::*;
use std::ops::Range;

thread_local! {
    /// Per thread, the vertex pool of the last frame (and of the last shadow pass), kept
    /// for its capacity.
    pub(crate) static VERTEX_SCRATCH: std::cell::RefCell<VertexPool> =
        std::cell::RefCell::new(VertexPool::new(Width::Surface));
    pub(crate) static SHADOW_SCRATCH: std::cell::RefCell<VertexPool> =
        std::cell::RefCell::new(VertexPool::new(Width::Clip));
    /// Per thread, the screen vertices of the last setup, kept for their capacity.
    static SCREEN_SCRATCH: std::cell::RefCell<Vec<ScreenVertex>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

pub(crate) fn put_screen(v: Vec<ScreenVertex>) {
    SCREEN_SCRATCH.with(|s| *s.borrow_mut() = v);
}

/// This thread's screen-vertex buffer of the last setup, emptied (its capacity kept), for a
/// vertex stage to fill beside its pool ([`vertex_pass`]).
pub(crate) fn take_screen() -> Vec<ScreenVertex> {
    let mut v = SCREEN_SCRATCH.with(|s| std::mem::take(&mut *s.borrow_mut()));
    v.clear();
    v
}

/// Appends the vertices `stage` makes of `ids` to `pool` and their screen vertices to
/// `screen`, in one parallel pass: each vertex is divided and snapped while it is at hand,
/// rather than read back from a pool of tens of megabytes by a pass of its own.
fn extend_with_screen<const N: usize>(
    pool: &mut Vec<Row<N>>,
    screen: &mut Vec<ScreenVertex>,
    ids: std::ops::Range<usize>,
    stage: impl Fn(usize) -> ClipVertex + Sync,
    vp: &Viewport,
    vol: &ClipVolume,
) {
    let base = screen.len();
    screen.resize(base + ids.len(), ScreenVertex::UNUSED);
    pool.par_extend(
        screen[base..]
            .par_iter_mut()
            .zip(ids.into_par_iter())
            .map(|(s, i)| {
                let v = stage(i);
                *s = ScreenVertex::new(vp, vol, &v);
                Row::of(&v)
            }),
    );
}

/// Pads `pool` with [`ClipVertex::UNUSED`] and `screen` with [`ScreenVertex::UNUSED`] to
/// `len` vertices.
fn pad_unused<const N: usize>(pool: &mut Vec<Row<N>>, screen: &mut Vec<ScreenVertex>, len: usize) {
    pool.resize(len, Row::UNUSED);
    screen.resize(len, ScreenVertex::UNUSED);
}

/// The scratch pool, emptied and at `width` (its capacity kept when the width is its own).
pub(crate) fn take_scratch(
    key: &'static std::thread::LocalKey<std::cell::RefCell<VertexPool>>,
    width: Width,
) -> VertexPool {
    let mut v = key.with(|s| std::mem::take(&mut *s.borrow_mut()));
    v.reset(width);
    v
}

pub(crate) fn put_scratch(
    key: &'static std::thread::LocalKey<std::cell::RefCell<VertexPool>>,
    v: VertexPool,
) {
    key.with(|s| *s.borrow_mut() = v);
}

/// Vertices `ids` of instance `instance`, placed at `at` in the pool (runs in increasing
/// `at`, not overlapping; the pool between them holds placeholders).
#[derive(Clone, Debug)]
pub(crate) struct VertexRun {
    pub instance: usize,
    pub ids: Range<usize>,
    pub at: usize,
}

/// A run at least this long gets a parallel pass of its own; shorter ones are batched, each
/// run of a batch a task (a model of many small parts, such as a CAD assembly, would
/// otherwise spend its vertex stage forking and joining).
const OWN_PASS: usize = 16384;
/// Most vertices (with the placeholders between them) one batch of short runs spans; its
/// span is cleared to placeholders first, so it is kept to what the caches hold.
const BATCH_SPAN: usize = 65536;

/// Appends the vertices of `runs` (and placeholders up to `len`) to `pool`, and their screen
/// vertices to `screen`, where `stage(instance, i)` makes vertex i of an instance: long runs
/// each by [`extend_with_screen`], short ones batched into one parallel pass.
pub(crate) fn vertex_pass(
    pool: &mut VertexPool,
    screen: &mut Vec<ScreenVertex>,
    runs: &[VertexRun],
    len: usize,
    stage: impl Fn(usize, usize) -> ClipVertex + Sync,
    vp: &Viewport,
    vol: &ClipVolume,
) {
    each_width!(&mut pool.rows, rows => pass_rows(rows, screen, runs, len, &stage, vp, vol));
}

/// [`vertex_pass`] into a pool's rows.
fn pass_rows<const N: usize>(
    pool: &mut Vec<Row<N>>,
    screen: &mut Vec<ScreenVertex>,
    runs: &[VertexRun],
    len: usize,
    stage: &(impl Fn(usize, usize) -> ClipVertex + Sync),
    vp: &Viewport,
    vol: &ClipVolume,
) {
    let base = pool.len();
    let mut k = 0;
    while k < runs.len() {
        let run = &runs[k];
        if run.ids.len() >= OWN_PASS {
            pad_unused(pool, screen, base + run.at);
            let one = |i: usize| stage(run.instance, i);
            extend_with_screen(pool, screen, run.ids.clone(), one, vp, vol);
            k += 1;
            continue;
        }
        // The batch: this run and the short ones after it while the span stays small.
        let first = k;
        let from = pool.len();
        let mut end = base + run.at + run.ids.len();
        k += 1;
        while let Some(r) = runs.get(k) {
            let r_end = base + r.at + r.ids.len();
            if r.ids.len() >= OWN_PASS || r_end - from > BATCH_SPAN {
                break;
            }
            end = r_end;
            k += 1;
        }
        pad_unused(pool, screen, end);
        // Each run's own stretch of the pool and of the screen vertices.
        let (mut p, mut s) = (&mut pool[from..], &mut screen[from..]);
        let mut at = from;
        let mut tasks = Vec::with_capacity(k - first);
        for r in &runs[first..k] {
            let skip = base + r.at - at;
            let (pr, rest) = std::mem::take(&mut p)[skip..].split_at_mut(r.ids.len());
            p = rest;
            let (sr, rest) = std::mem::take(&mut s)[skip..].split_at_mut(r.ids.len());
            s = rest;
            at = base + r.at + r.ids.len();
            tasks.push((r, pr, sr));
        }
        tasks.into_par_iter().for_each(|(r, pr, sr)| {
            for ((pv, sv), i) in pr.iter_mut().zip(sr).zip(r.ids.clone()) {
                let v = stage(r.instance, i);
                *sv = ScreenVertex::new(vp, vol, &v);
                *pv = Row::of(&v);
            }
        });
    }
    pad_unused(pool, screen, base + len);
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec4;

    fn vp() -> (Viewport, ClipVolume) {
        let vp = Viewport {
            width: 64,
            height: 64,
            depth: crate::raster::setup::DepthKey::for_view(false),
        };
        (vp, ClipVolume { gx: 2.0, gy: 2.0 })
    }

    /// Vertex i of instance k at x = k + i / 10⁵ (distinct for every vertex in the tests).
    /// Its attributes: k, then i, then zeros.
    fn stage(k: usize, i: usize) -> ClipVertex {
        let mut var = [0.0; crate::raster::NV];
        (var[0], var[1]) = (k as f32, i as f32);
        ClipVertex {
            clip: Vec4::new(k as f32 + i as f32 * 1e-5, 0.5, 0.5, 1.0),
            var,
        }
    }

    #[test]
    fn runs_land_where_they_are_placed_with_placeholders_between() {
        let (vp, vol) = vp();
        // Short runs (batched, one batch cut by its span), a long one, gaps and a tail.
        let mut runs = Vec::new();
        let mut at = 3;
        for k in 0..40 {
            let n = [5, 0, 3000, 16384, 20000, 7][k % 6];
            runs.push(VertexRun {
                instance: k,
                ids: 2..2 + n,
                at,
            });
            at += n + k % 3;
        }
        let len = at + 4;
        let mut pool = VertexPool::new(Width::Surface);
        pool.push(&stage(99, 1));
        pool.push(&stage(99, 1));
        let mut screen = vec![ScreenVertex::UNUSED; 2];
        vertex_pass(&mut pool, &mut screen, &runs, len, stage, &vp, &vol);
        assert_eq!((pool.len(), screen.len()), (2 + len, 2 + len));
        let mut want = vec![ClipVertex::UNUSED; len];
        for r in &runs {
            for (j, i) in r.ids.clone().enumerate() {
                want[r.at + j] = stage(r.instance, i);
            }
        }
        for (g, w) in want.iter().enumerate() {
            let bits = |v: &ClipVertex| v.clip.to_array().map(f32::to_bits);
            let got = pool.vertex(2 + g);
            assert_eq!(bits(&got), bits(w), "vertex {g}");
            assert_eq!(got.var[..2], w.var[..2], "vertex {g}");
            assert_eq!(screen[2 + g], ScreenVertex::new(&vp, &vol, w), "vertex {g}");
        }
    }
}
