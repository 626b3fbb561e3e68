//! Triangle setup for a frame (clipping, fixed-point setup in parallel chunks) and binning of
//! the set-up triangles into tiles; the per-thread scratch buffers they reuse.

use super::pool::put_screen;
use super::RenderStats;
use crate::raster::clip::ClipVolume;
use crate::raster::setup::{setup_screen, setup_triangle, ScreenVertex, SetupTri, Viewport};
use crate::raster::setup_lanes::{small8, Corners8, Small8};
use crate::raster::tile::Rect;
use crate::raster::vertex::ClipVertex;
use crate::raster::vertex_pool::VertexPool;
use crate::scene::Instance;
use crate::{Error, Result};
use rayon::prelude::*;

/// Clipping and setup of every visible instance's triangles, in parallel chunks (clipped
/// triangles bring new vertices, appended to `pool`); `offsets[i]` is where instance i's
/// vertices start, and `screen` holds the screen vertex of each vertex of `pool`
/// ([`super::vertex_pass`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn setup_triangles(
    instances: &[Instance],
    visible: &[bool],
    kept: &[Option<super::cull::KeptClusters>],
    pool: &mut VertexPool,
    screen: Vec<ScreenVertex>,
    offsets: &[u32],
    vp: &Viewport,
    vol: &ClipVolume,
    perspective: bool,
    cull_back: bool,
    stats: &mut RenderStats,
) -> Result<Triangles> {
    debug_assert_eq!(screen.len(), pool.len());
    let free = chunk_buffers();
    let mut used: Vec<Vec<SetupTri>> = Vec::new();
    // Chunks of SETUP_CHUNK input triangles, in order, a chunk taking pieces (instance,
    // triangles) of as many instances as fill it: one parallel pass for the frame, not one an
    // instance (a model of many small parts would otherwise spend its setup forking and
    // joining).
    let mut jobs: Vec<Vec<(usize, std::ops::Range<usize>)>> = Vec::new();
    let mut room = 0;
    for (ii, inst) in instances.iter().enumerate() {
        let n = inst.mesh.indices.len();
        stats.triangles += n;
        if !visible[ii] {
            continue;
        }
        let mut t = 0;
        while t < n {
            if room == 0 {
                jobs.push(Vec::new());
                room = SETUP_CHUNK;
            }
            let take = room.min(n - t);
            if let Some(job) = jobs.last_mut() {
                job.push((ii, t..t + take));
            }
            t += take;
            room -= take;
        }
    }
    let chunks: Vec<ChunkOut> = jobs
        .par_iter()
        .map(|pieces| {
            let len = pieces.iter().map(|(_, r)| r.len()).sum();
            let piece = |(ii, r): &(usize, std::ops::Range<usize>)| {
                let (ii, base) = (*ii, offsets[*ii]);
                let (indices, kept) = (&instances[ii].mesh.indices[r.clone()], &kept[ii]);
                let first = r.start;
                indices
                    .iter()
                    .enumerate()
                    .filter(move |(t, _)| kept.as_ref().is_none_or(|k| k.keeps(first + t)))
                    .map(move |(_, idx)| (idx.map(|i| base + i), ii as u32))
            };
            let at = (&*pool, screen.as_slice());
            // A chunk of one instance (every chunk of a large mesh) without the joining.
            match pieces.as_slice() {
                [one] => setup_chunk(piece(one), len, at, vp, vol, perspective, cull_back, &free),
                _ => {
                    let items = pieces.iter().flat_map(piece);
                    setup_chunk(items, len, at, vp, vol, perspective, cull_back, &free)
                }
            }
        })
        .collect();
    append_chunks(chunks, pool, &mut used, stats, &free);
    put_screen(screen);
    finish(used, free, stats)
}

/// [`setup_triangles`] for a list of triangles (their corners in `pool`, and their instance)
/// drawn in the list's order, as painter's order needs; `screen` holds the screen vertices
/// of the vertices the vertex stage made (the first ones of `pool`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn setup_listed(
    list: &[([u32; 3], u32)],
    pool: &mut VertexPool,
    mut screen: Vec<ScreenVertex>,
    vp: &Viewport,
    vol: &ClipVolume,
    perspective: bool,
    cull_back: bool,
    stats: &mut RenderStats,
) -> Result<Triangles> {
    // The vertices the painter's order added (corners where it split triangles) get their
    // screen vertices here; the others came with theirs from the vertex stage.
    let done = screen.len();
    let pool_ref = &*pool;
    screen.par_extend(
        (done..pool_ref.len())
            .into_par_iter()
            .map(|i| ScreenVertex::new(vp, vol, &pool_ref.vertex(i))),
    );
    let free = chunk_buffers();
    let mut used: Vec<Vec<SetupTri>> = Vec::new();
    let chunks: Vec<ChunkOut> = list
        .par_chunks(SETUP_CHUNK)
        .map(|chunk| {
            let items = chunk.iter().copied();
            setup_chunk(
                items,
                chunk.len(),
                (&*pool, &screen),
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
    (pool, screen): (&VertexPool, &[ScreenVertex]),
    vp: &Viewport,
    vol: &ClipVolume,
    perspective: bool,
    cull_back: bool,
    free: &std::sync::Mutex<Vec<Vec<SetupTri>>>,
) -> ChunkOut {
    // The per-chunk buffers of the previous frame, reused for their capacity (fresh pages for
    // a million triangles' setup cost as much as the setup). Without one, as in a process's
    // first frame, the chunk is set up in this thread's staging buffer and copied out at its
    // size: room for every input triangle, most of it unused where half the mesh faces away,
    // would be fresh memory the kernel zeroes all the same (it is handed out in 2 MiB pages).
    let recycled = free.lock().map(|mut f| f.pop()).ok().flatten();
    let staged = recycled.is_none();
    let mut out =
        recycled.unwrap_or_else(|| SETUP_STAGE.with(|s| std::mem::take(&mut *s.borrow_mut())));
    out.clear();
    out.reserve(len);
    let mut extra: Vec<ClipVertex> = Vec::new();
    let (mut clipped, mut non_finite) = (0, 0);
    let mut poly = Vec::with_capacity(9);
    // Eight triangles at a time: the lanes first set up the small ones (most of a dense
    // mesh's), then each triangle is taken in order, the others by the scalar setup.
    let mut batch = [([0u32; 3], 0u32); 8];
    let mut items = items.peekable();
    while items.peek().is_some() {
        let mut n = 0;
        for (slot, item) in batch.iter_mut().zip(items.by_ref()) {
            *slot = item;
            n += 1;
        }
        let lanes = if n == 8 {
            let mut corners = Corners8::default();
            for (lane, (gi, _)) in batch.iter().enumerate() {
                corners.put(lane, gi.map(|i| &screen[i as usize]));
            }
            // A corner outside the clip volume has position 0 here; whatever the lanes say of
            // its triangle, that triangle takes the clipping path below.
            small8(&corners, vp.width, vp.height, cull_back)
        } else {
            Small8::default()
        };
        for (lane, &(gi, ii)) in batch[..n].iter().enumerate() {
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
                if lanes.keep >> lane & 1 != 0 {
                    out.push(lanes.tri(lane, gi, s, perspective, ii));
                } else if lanes.drop >> lane & 1 == 0 {
                    out.extend(setup_screen(vp, gi, s, perspective, cull_back, ii));
                }
                continue;
            }
            clipped += 1;
            vol.clip_triangle(&gi.map(|i| pool.vertex(i as usize)), &mut poly);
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
    }
    // A chunk that kept most of its triangles keeps the staging buffer itself (the thread
    // makes a new one); the copy pays where much of it would lie unused.
    if staged && out.len() < out.capacity() / 4 * 3 {
        let exact = out.to_vec();
        SETUP_STAGE.with(|s| *s.borrow_mut() = out);
        return (exact, extra, clipped, non_finite);
    }
    (out, extra, clipped, non_finite)
}

/// Appends the chunks' new vertices to `pool` (renumbering their triangles' references to
/// them) and their triangles to `used`, in order.
fn append_chunks(
    chunks: Vec<ChunkOut>,
    pool: &mut VertexPool,
    used: &mut Vec<Vec<SetupTri>>,
    stats: &mut RenderStats,
    free: &std::sync::Mutex<Vec<Vec<SetupTri>>>,
) {
    for (mut t, extra, clipped, non_finite) in chunks {
        // Only a chunk that clipped a triangle refers to new vertices (this pass is serial,
        // and a million set-up triangles are a hundred megabytes to walk).
        if !extra.is_empty() {
            let shift = pool.len() as u32;
            for tri in &mut t {
                for v in &mut tri.v {
                    if *v & LOCAL != 0 {
                        *v = (*v & !LOCAL) + shift;
                    }
                }
            }
        }
        for v in &extra {
            pool.push(v);
        }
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
    /// Per thread, the buffer a chunk is set up in when no buffer of a previous frame is left
    /// (see [`setup_chunk`]).
    static SETUP_STAGE: std::cell::RefCell<Vec<SetupTri>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

/// The triangles of each tile, in submission order: tile t's ids are
/// `ids[start[t]..start[t + 1]]` (one list for the frame, not one per tile).
#[derive(Debug)]
pub(crate) struct Bins {
    start: Vec<u32>,
    ids: Vec<u32>,
}

impl Bins {
    /// The number of tiles.
    pub(crate) fn len(&self) -> usize {
        self.start.len() - 1
    }
}

impl std::ops::Index<usize> for Bins {
    type Output = [u32];

    /// Tile `t`'s triangle ids.
    #[inline]
    fn index(&self, t: usize) -> &[u32] {
        &self.ids[self.start[t] as usize..self.start[t + 1] as usize]
    }
}

/// Bins triangles into tiles of `ts`×`ts` samples by their bounding boxes, in order.
///
/// In parallel: each setup chunk is binned on its own (a count per tile, then its ids placed
/// by a prefix sum, so no per-tile allocation), and each tile's list is the chunks' lists for
/// it in chunk order, which is submission order (a single chunk's lists are the frame's).
pub(crate) fn bin_triangles(tris: &Triangles, ts: i32, tiles_x: usize, tiles_y: usize) -> Bins {
    let tiles = tiles_x * tiles_y;
    // Per chunk: where each tile's ids start (tiles + 1 offsets) and the ids.
    let mut per_chunk: Vec<(Vec<u32>, Vec<u32>)> = if ts > 0 && ts.count_ones() == 1 {
        // A power-of-two side (32 samples at one sample a pixel, 64 at four and in a shadow
        // map): a shift rather than a division.
        let k = ts.trailing_zeros();
        bin_chunks(tris, tiles_x, tiles_y, |c| (c >> k) as usize)
    } else {
        bin_chunks(tris, tiles_x, tiles_y, |c| (c / ts) as usize)
    };
    if per_chunk.len() == 1 {
        let (start, ids) = per_chunk.swap_remove(0);
        return Bins { start, ids };
    }
    let range = |start: &[u32], t: usize| start[t] as usize..start[t + 1] as usize;
    // Each tile's count over the chunks (tiles × chunks terms, in parallel), then the
    // running sums.
    let counts: Vec<u32> = (0..tiles)
        .into_par_iter()
        .map(|t| {
            per_chunk
                .iter()
                .map(|(s, _)| range(s, t).len() as u32)
                .sum()
        })
        .collect();
    let mut start = Vec::with_capacity(tiles + 1);
    start.push(0u32);
    for (t, n) in counts.into_iter().enumerate() {
        start.push(start[t] + n);
    }
    let mut ids = vec![0u32; start[tiles] as usize];
    // Each tile's slice of the list, filled in parallel.
    let mut rest = ids.as_mut_slice();
    let mut slices = Vec::with_capacity(tiles);
    for t in 0..tiles {
        let (mine, after) = std::mem::take(&mut rest).split_at_mut(range(&start, t).len());
        slices.push(mine);
        rest = after;
    }
    slices
        .into_par_iter()
        .enumerate()
        .with_min_len(16)
        .for_each(|(t, out)| {
            let mut at = 0;
            for (s, chunk_ids) in &per_chunk {
                let part = &chunk_ids[range(s, t)];
                out[at..at + part.len()].copy_from_slice(part);
                at += part.len();
            }
        });
    Bins { start, ids }
}

/// Each setup chunk binned on its own ([`bin_triangles`]): per chunk, where each tile's ids
/// start (tiles + 1 offsets) and the ids; `tile` maps a sample coordinate (≥ 0) to its tile's.
///
/// The first pass keeps each triangle's span of tiles (four u16, 8 bytes), so that the second
/// reads those rather than the 96-byte triangles again.
fn bin_chunks(
    tris: &Triangles,
    tiles_x: usize,
    tiles_y: usize,
    tile: impl Fn(i32) -> usize + Sync,
) -> Vec<(Vec<u32>, Vec<u32>)> {
    let tiles = tiles_x * tiles_y;
    // Tile indices fit a u16: an image side is at most 32768 pixels, 32 a tile (1024 tiles),
    // and a shadow map's at most 16384 texels, 64 a tile (256).
    let span = |tri: &SetupTri| {
        let b = tri.bbox;
        [
            tile(b[0]),
            tile(b[1]),
            tile(b[2]).min(tiles_x - 1),
            tile(b[3]).min(tiles_y - 1),
        ]
        .map(|t| t as u16)
    };
    tris.chunks
        .par_iter()
        .enumerate()
        .map(|(c, chunk)| {
            let mut start = vec![0u32; tiles + 1];
            let spans: Vec<[u16; 4]> = chunk.iter().map(span).collect();
            for &[bx0, by0, bx1, by1] in &spans {
                for by in by0 as usize..=by1 as usize {
                    for bx in bx0 as usize..=bx1 as usize {
                        start[by * tiles_x + bx + 1] += 1;
                    }
                }
            }
            for t in 0..tiles {
                start[t + 1] += start[t];
            }
            let mut next = start.clone();
            let mut ids = vec![0u32; start[tiles] as usize];
            for (i, &[bx0, by0, bx1, by1]) in spans.iter().enumerate() {
                let id = ((c as u32) << TRI_CHUNK_BITS) | i as u32;
                for by in by0 as usize..=by1 as usize {
                    for bx in bx0 as usize..=bx1 as usize {
                        let slot = &mut next[by * tiles_x + bx];
                        ids[*slot as usize] = id;
                        *slot += 1;
                    }
                }
            }
            (start, ids)
        })
        .collect()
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
    bins: &Bins,
    tiles_x: usize,
    ts: i32,
    size: (u32, u32),
) -> Vec<usize> {
    (0..bins.len())
        .into_par_iter()
        .map(|ti| {
            let bin = &bins[ti];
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec4;
    use crate::raster::setup::DepthKey;

    #[test]
    fn parallel_binning_matches_binning_in_submission_order() {
        // Random triangles of every size (some beyond the screen's edges) in chunks of
        // different lengths: each tile's list is every triangle whose box meets it, in id order.
        let (w, h, ts) = (300u32, 200u32, 64i32);
        let vp = Viewport {
            width: w,
            height: h,
            depth: DepthKey::ZOverW,
        };
        let mut rng = crate::test_rng::Rng(0x2545_F491_4F6C_DD1D);
        let mut chunks = Vec::new();
        for len in [0usize, 1, 700, 3, 2500] {
            let mut chunk = Vec::new();
            while chunk.len() < len {
                let size = [2.0, 30.0, 400.0][rng.below(3) as usize];
                let (cx, cy) = (rng.unit() * w as f32, rng.unit() * h as f32);
                let v: [ClipVertex; 3] = std::array::from_fn(|_| {
                    let x = cx + (rng.unit() - 0.5) * size;
                    let y = cy + (rng.unit() - 0.5) * size;
                    ClipVertex {
                        clip: Vec4::new(
                            x / w as f32 * 2.0 - 1.0,
                            1.0 - y / h as f32 * 2.0,
                            0.5,
                            1.0,
                        ),
                        var: [0.0; crate::raster::NV],
                    }
                });
                chunk.extend(setup_triangle(
                    &vp,
                    [0, 1, 2],
                    [&v[0], &v[1], &v[2]],
                    false,
                    false,
                    0,
                ));
            }
            chunks.push(chunk);
        }
        let tris = Triangles { chunks };
        let (tx, ty) = (
            w.div_ceil(ts as u32) as usize,
            h.div_ceil(ts as u32) as usize,
        );
        let bins = bin_triangles(&tris, ts, tx, ty);
        assert_eq!(bins.len(), tx * ty);
        let mut want: Vec<Vec<u32>> = vec![Vec::new(); tx * ty];
        for (c, chunk) in tris.chunks.iter().enumerate() {
            for (i, tri) in chunk.iter().enumerate() {
                for (t, bin) in want.iter_mut().enumerate() {
                    let r = tile_rect(t, tx, ts, (w, h));
                    let b = tri.bbox;
                    if b[0] < r.x1 && b[2] >= r.x0 && b[1] < r.y1 && b[3] >= r.y0 {
                        bin.push(((c as u32) << TRI_CHUNK_BITS) | i as u32);
                    }
                }
            }
        }
        let got: Vec<Vec<u32>> = (0..bins.len()).map(|t| bins[t].to_vec()).collect();
        assert_eq!(got, want);
        assert!(want.iter().all(|b| !b.is_empty()));
    }
}
