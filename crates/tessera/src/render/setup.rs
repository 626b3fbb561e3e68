//! Triangle setup for a frame (clipping, fixed-point setup in parallel chunks) and binning of
//! the set-up triangles into tiles; the per-thread scratch buffers they reuse.

use super::RenderStats;
use crate::raster::clip::ClipVolume;
use crate::raster::setup::{setup_screen, setup_triangle, ScreenVertex, SetupTri, Viewport};
use crate::raster::tile::Rect;
use crate::raster::vertex::ClipVertex;
use crate::scene::Instance;
use crate::{Error, Result};
use rayon::prelude::*;

thread_local! {
    /// Per thread, the vertex buffer of the last frame (and of the last shadow pass), kept
    /// for its capacity.
    pub(crate) static VERTEX_SCRATCH: std::cell::RefCell<Vec<ClipVertex>> =
        const { std::cell::RefCell::new(Vec::new()) };
    pub(crate) static SHADOW_SCRATCH: std::cell::RefCell<Vec<ClipVertex>> =
        const { std::cell::RefCell::new(Vec::new()) };
    /// Per thread, the screen vertices of the last setup, kept for their capacity.
    static SCREEN_SCRATCH: std::cell::RefCell<Vec<ScreenVertex>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

/// Every pool vertex divided, snapped and classified once ([`ScreenVertex`]), in parallel.
fn screen_vertices(pool: &[ClipVertex], vp: &Viewport, vol: &ClipVolume) -> Vec<ScreenVertex> {
    let mut out = SCREEN_SCRATCH.with(|s| std::mem::take(&mut *s.borrow_mut()));
    out.clear();
    out.par_extend(pool.par_iter().map(|v| ScreenVertex::new(vp, vol, v)));
    out
}

fn put_screen(v: Vec<ScreenVertex>) {
    SCREEN_SCRATCH.with(|s| *s.borrow_mut() = v);
}

/// The scratch buffer, emptied (its capacity kept).
pub(crate) fn take_scratch(
    key: &'static std::thread::LocalKey<std::cell::RefCell<Vec<ClipVertex>>>,
) -> Vec<ClipVertex> {
    let mut v = key.with(|s| std::mem::take(&mut *s.borrow_mut()));
    v.clear();
    v
}

pub(crate) fn put_scratch(
    key: &'static std::thread::LocalKey<std::cell::RefCell<Vec<ClipVertex>>>,
    v: Vec<ClipVertex>,
) {
    key.with(|s| *s.borrow_mut() = v);
}

/// Clipping and setup of every visible instance's triangles, in parallel chunks (clipped
/// triangles bring new vertices, appended to `pool`); `offsets[i]` is where instance i's
/// vertices start.
#[allow(clippy::too_many_arguments)]
pub(crate) fn setup_triangles(
    instances: &[Instance],
    visible: &[bool],
    kept: &[Option<super::cull::KeptClusters>],
    pool: &mut Vec<ClipVertex>,
    offsets: &[u32],
    vp: &Viewport,
    vol: &ClipVolume,
    perspective: bool,
    cull_back: bool,
    stats: &mut RenderStats,
) -> Result<Triangles> {
    let free = chunk_buffers();
    let mut used: Vec<Vec<SetupTri>> = Vec::new();
    let screen = screen_vertices(pool, vp, vol);
    for (ii, inst) in instances.iter().enumerate() {
        let base = offsets[ii];
        stats.triangles += inst.mesh.indices.len();
        if !visible[ii] {
            continue;
        }
        let chunks: Vec<ChunkOut> = inst
            .mesh
            .indices
            .par_chunks(SETUP_CHUNK)
            .enumerate()
            .map(|(c, chunk)| {
                let first = c * SETUP_CHUNK;
                let keeps = |t: usize| kept[ii].as_ref().is_none_or(|k| k.keeps(first + t));
                let items = chunk
                    .iter()
                    .enumerate()
                    .filter(move |(t, _)| keeps(*t))
                    .map(|(_, idx)| (idx.map(|i| base + i), ii as u32));
                setup_chunk(
                    items,
                    chunk.len(),
                    (pool, &screen),
                    vp,
                    vol,
                    perspective,
                    cull_back,
                    &free,
                )
            })
            .collect();
        append_chunks(chunks, pool, &mut used, stats, &free);
    }
    put_screen(screen);
    finish(used, free, stats)
}

/// [`setup_triangles`] for a list of triangles (their corners in `pool`, and their instance)
/// drawn in the list's order, as painter's order needs.
#[allow(clippy::too_many_arguments)]
pub(crate) fn setup_listed(
    list: &[([u32; 3], u32)],
    pool: &mut Vec<ClipVertex>,
    vp: &Viewport,
    vol: &ClipVolume,
    perspective: bool,
    cull_back: bool,
    stats: &mut RenderStats,
) -> Result<Triangles> {
    let free = chunk_buffers();
    let mut used: Vec<Vec<SetupTri>> = Vec::new();
    let screen = screen_vertices(pool, vp, vol);
    let chunks: Vec<ChunkOut> = list
        .par_chunks(SETUP_CHUNK)
        .map(|chunk| {
            let items = chunk.iter().copied();
            setup_chunk(
                items,
                chunk.len(),
                (pool, &screen),
                vp,
                vol,
                perspective,
                cull_back,
                &free,
            )
        })
        .collect();
    append_chunks(chunks, pool, &mut used, stats, &free);
    put_screen(screen);
    finish(used, free, stats)
}

/// The per-chunk setup buffers of the previous frame, for the chunks to take from.
fn chunk_buffers() -> std::sync::Mutex<Vec<Vec<SetupTri>>> {
    std::sync::Mutex::new(CHUNK_SCRATCH.with(|s| std::mem::take(&mut *s.borrow_mut())))
}

/// A setup chunk's triangles, its new (clipped) vertices, and its counts of clipped and
/// non-finite triangles.
type ChunkOut = (Vec<SetupTri>, Vec<ClipVertex>, usize, usize);

/// Clips and sets up one chunk of triangles (corner indices into `pool` and its screen
/// vertices, instance), in order.
#[allow(clippy::too_many_arguments)]
fn setup_chunk(
    items: impl Iterator<Item = ([u32; 3], u32)>,
    len: usize,
    (pool, screen): (&[ClipVertex], &[ScreenVertex]),
    vp: &Viewport,
    vol: &ClipVolume,
    perspective: bool,
    cull_back: bool,
    free: &std::sync::Mutex<Vec<Vec<SetupTri>>>,
) -> ChunkOut {
    // The per-chunk buffers of the previous frame, reused for their capacity (fresh pages for
    // a million triangles' setup cost as much as the setup).
    let mut out = free
        .lock()
        .map(|mut f| f.pop())
        .ok()
        .flatten()
        .unwrap_or_default();
    out.clear();
    out.reserve(len);
    let mut extra: Vec<ClipVertex> = Vec::new();
    let (mut clipped, mut non_finite) = (0, 0);
    let mut poly = Vec::with_capacity(9);
    for (gi, ii) in items {
        let s = gi.map(|i| &screen[i as usize]);
        let (any, all) = (
            s[0].code | s[1].code | s[2].code,
            s[0].code & s[1].code & s[2].code,
        );
        if any & ScreenVertex::NON_FINITE != 0 {
            non_finite += 1;
            continue;
        }
        if all != 0 {
            continue; // entirely outside one plane
        }
        if any == 0 {
            out.extend(setup_screen(vp, gi, s, perspective, cull_back, ii));
            continue;
        }
        clipped += 1;
        let v = gi.map(|i| &pool[i as usize]);
        vol.clip_triangle(&[*v[0], *v[1], *v[2]], &mut poly);
        if poly.len() < 3 {
            continue;
        }
        // New vertices are numbered locally with the top bit set; fixed up below.
        let first = extra.len() as u32 | LOCAL;
        extra.extend_from_slice(&poly);
        for k in 1..poly.len() - 1 {
            let ids = [first, first + k as u32, first + k as u32 + 1];
            let vs = [&poly[0], &poly[k], &poly[k + 1]];
            out.extend(setup_triangle(vp, ids, vs, perspective, cull_back, ii));
        }
    }
    (out, extra, clipped, non_finite)
}

/// Appends the chunks' new vertices to `pool` (renumbering their triangles' references to
/// them) and their triangles to `used`, in order.
fn append_chunks(
    chunks: Vec<ChunkOut>,
    pool: &mut Vec<ClipVertex>,
    used: &mut Vec<Vec<SetupTri>>,
    stats: &mut RenderStats,
    free: &std::sync::Mutex<Vec<Vec<SetupTri>>>,
) {
    for (mut t, extra, clipped, non_finite) in chunks {
        let shift = pool.len() as u32;
        for tri in &mut t {
            for v in &mut tri.v {
                if *v & LOCAL != 0 {
                    *v = (*v & !LOCAL) + shift;
                }
            }
        }
        pool.extend(extra);
        stats.clipped += clipped;
        stats.non_finite += non_finite;
        // A small chunk's triangles join the previous chunk's while the ids fit, so that many
        // small instances (or chunks mostly clipped away) do not use up the chunk ids; large
        // chunks stay as they are (copying them would cost a frame of a big mesh dearly).
        match used.last_mut() {
            Some(last) if t.len() <= SMALL_CHUNK && last.len() + t.len() <= 1 << TRI_CHUNK_BITS => {
                last.extend_from_slice(&t);
                t.clear();
                free.lock().unwrap_or_else(|p| p.into_inner()).push(t);
            }
            _ => used.push(t),
        }
    }
}

/// The frame's triangles from the chunks, or an error if their ids would not fit.
fn finish(
    used: Vec<Vec<SetupTri>>,
    free: std::sync::Mutex<Vec<Vec<SetupTri>>>,
    stats: &mut RenderStats,
) -> Result<Triangles> {
    let total: usize = used.iter().map(Vec::len).sum();
    stats.rasterized += total;
    if used.len() > 1 << (32 - TRI_CHUNK_BITS) {
        return Err(Error::Parameter(format!(
            "too many triangles to draw: {total} after clipping, in {} chunks of {SETUP_CHUNK} \
             input triangles; at most {} chunks fit a 32-bit triangle id",
            used.len(),
            1u64 << (32 - TRI_CHUNK_BITS)
        )));
    }
    // The buffers this frame did not need stay for the next one.
    let rest = free.into_inner().unwrap_or_default();
    CHUNK_SCRATCH.with(|s| *s.borrow_mut() = rest);
    Ok(Triangles { chunks: used })
}

/// Input triangles per setup chunk.
const SETUP_CHUNK: usize = 8192;
/// Chunks of at most this many triangles join the previous chunk (so at most one chunk id a
/// 1024 triangles drawn, and 2^16 ids cover 2^26 triangles).
const SMALL_CHUNK: usize = 1024;
/// Bits of a triangle id that index within its chunk: a chunk's 8192 triangles give at most
/// 7 each after clipping (a triangle clipped by six planes has at most 9 corners), 57344 < 2^16.
const TRI_CHUNK_BITS: u32 = 16;

/// The frame's set-up triangles, as the setup chunks made them (no copy into one array: a
/// million triangles are ~170 MB); triangle id = chunk · 2^16 + index in the chunk, in
/// submission order.
pub(crate) struct Triangles {
    chunks: Vec<Vec<SetupTri>>,
}

impl Triangles {
    #[inline]
    pub(crate) fn get(&self, id: u32) -> &SetupTri {
        &self.chunks[(id >> TRI_CHUNK_BITS) as usize][(id & ((1 << TRI_CHUNK_BITS) - 1)) as usize]
    }

    /// Every triangle with its id, in submission order.
    pub(crate) fn iter(&self) -> impl Iterator<Item = (u32, &SetupTri)> {
        self.chunks.iter().enumerate().flat_map(|(c, ch)| {
            ch.iter()
                .enumerate()
                .map(move |(i, t)| (((c as u32) << TRI_CHUNK_BITS) | i as u32, t))
        })
    }

    /// Gives the chunks' buffers back for the next frame's setup.
    pub(crate) fn recycle(self) {
        CHUNK_SCRATCH.with(|s| s.borrow_mut().extend(self.chunks));
    }
}

impl crate::raster::tile::TriangleSource for Triangles {
    #[inline]
    fn triangle(&self, id: u32) -> &SetupTri {
        self.get(id)
    }
}

thread_local! {
    /// The per-chunk setup buffers of the last frame, kept for their capacity (see
    /// [`setup_triangles`]).
    static CHUNK_SCRATCH: std::cell::RefCell<Vec<Vec<SetupTri>>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

/// Bins triangles into tiles of `ts`×`ts` samples by their bounding boxes, in order.
pub(crate) fn bin_triangles(
    tris: &Triangles,
    ts: i32,
    tiles_x: usize,
    tiles_y: usize,
) -> Vec<Vec<u32>> {
    let mut bins: Vec<Vec<u32>> = vec![Vec::new(); tiles_x * tiles_y];
    for (t, tri) in tris.iter() {
        let (bx0, by0) = ((tri.bbox[0] / ts) as usize, (tri.bbox[1] / ts) as usize);
        let (bx1, by1) = ((tri.bbox[2] / ts) as usize, (tri.bbox[3] / ts) as usize);
        for by in by0..=by1.min(tiles_y - 1) {
            for bx in bx0..=bx1.min(tiles_x - 1) {
                bins[by * tiles_x + bx].push(t);
            }
        }
    }
    bins
}

/// An estimate of each tile's work, in shaded samples' worth: the samples its triangles'
/// boxes cover (at most the tile's, each shaded once), a thirty-second of a sample for each
/// sample a coverage test visits or the resolve writes, and five samples per triangle binned
/// to it (its edge set-up and walk). The weights are a least-squares fit of single-thread tile
/// times over `scenes/bench/*.toml` and `scenes/shading.toml` (about 1 ns per visited sample,
/// 32 ns per shaded one, 160 ns per triangle). Progress is reported in these units, so that its
/// rate, and an ETA from it, follows what a tile costs rather than the count of tiles: on
/// `big_mesh` the share of time it misplaces falls from 69 % (tiles) to 6 %.
pub(crate) fn tile_work(
    tris: &Triangles,
    bins: &[Vec<u32>],
    tiles_x: usize,
    ts: i32,
    size: (u32, u32),
) -> Vec<usize> {
    bins.iter()
        .enumerate()
        .map(|(ti, bin)| {
            let r = tile_rect(ti, tiles_x, ts, size);
            let own = ((r.x1 - r.x0).max(0) as usize) * ((r.y1 - r.y0).max(0) as usize);
            let visited: usize = bin
                .iter()
                .map(|&t| {
                    let b = tris.get(t).bbox;
                    let w = (b[2] + 1).min(r.x1) - b[0].max(r.x0);
                    let h = (b[3] + 1).min(r.y1) - b[1].max(r.y0);
                    (w.max(0) as usize) * (h.max(0) as usize)
                })
                .sum();
            visited.min(own) + (visited + own) / 32 + 5 * bin.len() + 1
        })
        .collect()
}

/// The samples of tile `ti` (row-major, `tiles_x` tiles a row) of `ts`×`ts` samples, clipped to
/// a target of `size` samples.
pub(crate) fn tile_rect(ti: usize, tiles_x: usize, ts: i32, size: (u32, u32)) -> Rect {
    let (tx, ty) = ((ti % tiles_x) as i32, (ti / tiles_x) as i32);
    Rect {
        x0: tx * ts,
        y0: ty * ts,
        x1: ((tx + 1) * ts).min(size.0 as i32),
        y1: ((ty + 1) * ts).min(size.1 as i32),
    }
}

/// Marks a vertex index local to a setup chunk.
const LOCAL: u32 = 1 << 31;
