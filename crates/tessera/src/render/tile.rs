//! Shading a tile: visibility by the tile rasterizer, then every visible sample shaded once
//! (a run of one triangle's samples along a row at a time, by a run shader where the material
//! allows one, else sample by sample through the general path), the lines drawn over them,
//! and the N×N samples of each pixel resolved.

use super::fast;
use super::fast_lit::TriCache;
use super::fragment::Fragment;
use super::rows::TileRows;
use super::setup::Triangles;
use super::shadow::ShadowMaps;
use super::view::View;
use super::RenderSettings;
use crate::math::{Color, Vec2, Vec3};
use crate::raster::lines;
use crate::raster::setup::SetupTri;
use crate::raster::tile::{rasterize_tile, rasterize_tile_with, sole_cover, Rect, NO_TRIANGLE};
use crate::raster::vertex_pool::VertexPool;
use crate::scene::{DrawList, Material};
use crate::shading::{shade, Lighting, SurfaceNeeds};

/// What every tile of a frame shades with.
pub(crate) struct ShadeCtx<'a> {
    pub(crate) dl: &'a DrawList,
    pub(crate) segments: &'a [lines::Segment],
    pub(crate) pool: &'a VertexPool,
    pub(crate) tris: &'a Triangles,
    pub(crate) view: &'a View,
    pub(crate) s: &'a RenderSettings,
    pub(crate) shadows: ShadowMaps<'a>,
    /// Per instance, its material with the frame's overrides applied.
    pub(crate) materials: &'a [Material],
    /// Per instance, what its samples' surface points need.
    pub(crate) needs: Vec<SurfaceNeeds>,
    /// Per instance, the specialised run shader its material allows, if any.
    pub(crate) fast: Vec<Option<fast::RunShader<'a>>>,
}

thread_local! {
    /// Per thread, the depth, triangle-id, sample-colour and resolved-row buffers of the last
    /// tile, kept for their capacity (every tile overwrites all of them).
    #[allow(clippy::type_complexity)]
    static TILE_SCRATCH: std::cell::RefCell<(Vec<f32>, Vec<u32>, Vec<Color>, Vec<Color>)> =
        const { std::cell::RefCell::new((Vec::new(), Vec::new(), Vec::new(), Vec::new())) };
    /// Per thread, the run shaders' triangle constants ([`TriCache`]), cleared per tile.
    static TRI_CACHE: std::cell::RefCell<Option<Box<TriCache>>> =
        const { std::cell::RefCell::new(None) };
}

/// Where the run of samples starting at `start` ends: the first index after it that holds
/// another triangle id (eight ids compared at a time while the run goes on).
#[inline]
fn run_end(row: &[u32], start: usize) -> usize {
    let id = row[start];
    let mut end = start + 1;
    while let Some(chunk) = row.get(end..end + 8) {
        if chunk.iter().fold(0, |acc, &x| acc | (x ^ id)) != 0 {
            break;
        }
        end += 8;
    }
    while end < row.len() && row[end] == id {
        end += 1;
    }
    end
}

/// Rasterizes and shades one tile into `out`, its rows of the frame; returns the tile's samples
/// shaded and texels read. With one sample per pixel and a float frame the samples are shaded
/// straight into the frame; otherwise into a per-thread buffer, resolved (the box filter over
/// each pixel's N×N samples) and stored from there.
pub(crate) fn shade_tile(
    ctx: &ShadeCtx,
    r: Rect,
    bin: &[u32],
    line_bin: &[u32],
    n: u32,
    out: &mut TileRows,
) -> (usize, u64) {
    // A tile no triangle or line reaches, over a plain background (the sky above a horizon,
    // the margin around a model): every pixel is the background, resolved as the box filter
    // would resolve N×N copies of it (the same sums, so the same bits).
    if bin.is_empty()
        && line_bin.is_empty()
        && !ctx.dl.environment.as_ref().is_some_and(|e| e.background)
    {
        let b = ctx.s.background;
        let c = if n == 1 {
            b
        } else {
            let mut sum = Vec3::ZERO;
            for _ in 0..n * n {
                sum += b;
            }
            sum * (1.0 / (n * n) as f32)
        };
        out.fill(c);
        return (0, 0);
    }
    TILE_SCRATCH.with(|scratch| {
        let mut scratch = scratch.borrow_mut();
        let (depth, ids, colors, line) = &mut *scratch;
        let (w, h) = (r.width(), r.height());
        // A tile inside one triangle that no other one reaches (most of a large triangle's
        // tiles) is that triangle at every sample, in either visibility order: its rows are
        // shaded as whole runs, without a visibility buffer. The lines need the buffer's
        // depths.
        let sole = match line_bin.is_empty() {
            true => sole_cover(r, ctx.tris, bin),
            false => None,
        };
        let vis = match sole {
            Some(t) => Visible::Sole(t),
            None => {
                depth.clear();
                depth.resize(w * h, f32::INFINITY);
                ids.clear();
                ids.resize(w * h, NO_TRIANGLE);
                match ctx.s.visibility {
                    super::Visibility::Zbuffer => rasterize_tile(r, ctx.tris, bin, depth, ids),
                    // Painter's order: the bins hold the triangles back to front.
                    super::Visibility::Bsp => {
                        rasterize_tile_with::<_, false>(r, ctx.tris, bin, depth, ids)
                    }
                }
                Visible::Buffer(depth, ids)
            }
        };
        if n == 1 {
            if let Some(rows) = out.colors() {
                return shade_samples(ctx, r, line_bin, n, vis, rows);
            }
        }
        // No clearing: shade_samples writes every sample of the tile.
        colors.resize(w * h, Color::ZERO);
        let counts = shade_samples(ctx, r, line_bin, n, vis, &mut Flat(colors, w));
        if n == 1 {
            for (py, row) in colors.chunks_exact(w).enumerate() {
                out.put_row(py, row);
            }
            return counts;
        }
        // Box-filter resolve of each pixel's N×N samples.
        let nn = n as usize;
        let inv = 1.0 / (n * n) as f32;
        line.clear();
        line.resize(w / nn, Color::ZERO);
        for py in 0..h / nn {
            for (px, o) in line.iter_mut().enumerate() {
                let mut sum = Vec3::ZERO;
                for row in colors[py * nn * w..(py + 1) * nn * w].chunks_exact(w) {
                    for c in &row[px * nn..(px + 1) * nn] {
                        sum += *c;
                    }
                }
                *o = sum * inv;
            }
            out.put_row(py, line);
        }
        counts
    })
}

/// The rows of samples a tile is shaded into: the frame's own rows, or a tile-sized buffer.
trait SampleRows {
    fn row(&mut self, y: usize) -> &mut [Color];
}

impl SampleRows for [&mut [Color]] {
    #[inline]
    fn row(&mut self, y: usize) -> &mut [Color] {
        self[y]
    }
}

/// A buffer of rows of the given width, one after another.
struct Flat<'c>(&'c mut [Color], usize);

impl SampleRows for Flat<'_> {
    #[inline]
    fn row(&mut self, y: usize) -> &mut [Color] {
        &mut self.0[y * self.1..(y + 1) * self.1]
    }
}

/// Samples of one instance's short runs on one row, waiting to be shaded together.
#[derive(Default)]
struct Pending<'t> {
    instance: u32,
    samples: Vec<(&'t SetupTri, i32)>,
    /// Each sample's place in the row.
    at: Vec<usize>,
    colors: Vec<Color>,
}

impl Pending<'_> {
    /// Shades the waiting samples into `row`.
    fn flush(
        &mut self,
        ctx: &ShadeCtx,
        sy: i32,
        row: &mut [Color],
        texels: &mut u64,
        cache: &mut TriCache,
    ) {
        if self.samples.is_empty() {
            return;
        }
        if let Some(fast::RunShader::Lit(lit)) = &ctx.fast[self.instance as usize] {
            self.colors.clear();
            self.colors.resize(self.samples.len(), Color::ZERO);
            lit.shade_samples(ctx, &self.samples, sy, &mut self.colors, texels, cache);
            for (&x, &c) in self.at.iter().zip(&self.colors) {
                row[x] = c;
            }
        }
        self.samples.clear();
        self.at.clear();
    }
}

/// What a tile's samples see.
#[derive(Clone, Copy)]
enum Visible<'b> {
    /// The rasterized tile: each sample's depth and triangle, row by row.
    Buffer(&'b [f32], &'b [u32]),
    /// One triangle at every sample ([`sole_cover`]).
    Sole(u32),
}

/// Shades every visible sample of the tile into `out`, its rows of samples, then draws the
/// lines over them (which need [`Visible::Buffer`]).
fn shade_samples(
    ctx: &ShadeCtx,
    r: Rect,
    line_bin: &[u32],
    n: u32,
    vis: Visible,
    out_rows: &mut (impl SampleRows + ?Sized),
) -> (usize, u64) {
    let (w, h) = (r.width(), r.height());
    let mut shaded = 0;
    let mut texels = 0u64;
    // Shade every visible sample once, a run of samples of one triangle along a row at a time;
    // every sample of the tile is written below.
    let lighting = Lighting {
        lights: &ctx.dl.lights,
        ambient: ctx.s.ambient,
        environment: ctx.dl.environment.as_deref(),
        shadows: &ctx.shadows,
        environment_query: &crate::shading::EnvironmentOnly,
    };
    let sky = match &ctx.dl.environment {
        Some(env) if env.background => Some(env),
        _ => None,
    };
    // Short runs of lit run-shaded triangles (a dense mesh's runs are mostly one to three
    // samples) wait here, up to a row at a time, and are shaded eight samples of several
    // triangles at a time rather than a run at a time in mostly idle lanes.
    let mut pending = Pending::default();
    // This thread's triangle constants, taken for the tile and handed back after it.
    let mut cache = TRI_CACHE.with(|c| c.take()).unwrap_or_else(TriCache::new);
    cache.clear();
    for ly in 0..h {
        let out_row = out_rows.row(ly);
        let sy = r.y0 + ly as i32;
        let mut lx = 0;
        while lx < w {
            let (id, end) = match vis {
                Visible::Buffer(_, ids) => {
                    let row = &ids[ly * w..(ly + 1) * w];
                    (row[lx], run_end(row, lx))
                }
                Visible::Sole(t) => (t, w),
            };
            let (sx0, sx1) = (r.x0 + lx as i32, r.x0 + end as i32);
            if id == NO_TRIANGLE {
                let out = &mut out_row[lx..end];
                match sky {
                    Some(env) => {
                        for (o, sx) in out.iter_mut().zip(sx0..sx1) {
                            *o = ctx.view.background(env, sx, sy, &mut texels);
                        }
                    }
                    None => out.fill(ctx.s.background),
                }
            } else {
                shaded += end - lx;
                let tri = ctx.tris.get(id);
                match &ctx.fast[tri.instance as usize] {
                    Some(fast::RunShader::Lit(_)) if end - lx < crate::texture::lanes::LANES => {
                        if pending.instance != tri.instance {
                            pending.flush(ctx, sy, out_row, &mut texels, &mut cache);
                            pending.instance = tri.instance;
                        }
                        for (x, sx) in (lx..end).zip(sx0..sx1) {
                            pending.samples.push((tri, sx));
                            pending.at.push(x);
                        }
                    }
                    Some(fast) => {
                        let out = &mut out_row[lx..end];
                        fast.shade_run(ctx, tri, sy, sx0, sx1, out, &mut texels, &mut cache)
                    }
                    None => {
                        for (o, sx) in out_row[lx..end].iter_mut().zip(sx0..sx1) {
                            *o = shade_sample(ctx, &lighting, tri, sx, sy, &mut texels);
                        }
                    }
                }
            }
            lx = end;
        }
        pending.flush(ctx, sy, out_row, &mut texels, &mut cache);
    }
    TRI_CACHE.with(|c| *c.borrow_mut() = Some(cache));
    // Lines over the shaded samples, depth-tested against the surfaces.
    if let (false, Visible::Buffer(depth, ids)) = (line_bin.is_empty(), vis) {
        let ls = &ctx.s.lines;
        let half = ls.width.max(0.0) * n as f32 * 0.5;
        let pad = half + 1.0;
        for &k in line_bin {
            let seg = &ctx.segments[k as usize];
            let [x0, y0, x1, y1] = seg.bbox(pad);
            for sy in y0.max(r.y0)..=y1.min(r.y1 - 1) {
                for sx in x0.max(r.x0)..=x1.min(r.x1 - 1) {
                    let p = Vec2::new(sx as f32 + 0.5, sy as f32 + 0.5);
                    let Some((c, z)) = lines::coverage(seg, p, half) else {
                        continue;
                    };
                    let i = (sy - r.y0) as usize * w + (sx - r.x0) as usize;
                    let d_surface = depth[i];
                    // Visible if in front of the surface seen at this sample, allowing what the
                    // surface's own depth slope spans over the line's width (a slope-scaled
                    // offset, as polygon offset does) plus a small relative tolerance.
                    let visible = d_surface == f32::INFINITY || {
                        let tri = ctx.tris.get(ids[i]);
                        let (dx, dy) = tri.barycentric_steps();
                        let zx = dx[0] * tri.z[0] + dx[1] * tri.z[1] + dx[2] * tri.z[2];
                        let zy = dy[0] * tri.z[0] + dy[1] * tri.z[1] + dy[2] * tri.z[2];
                        let slack = (zx.abs() + zy.abs()) * (half + 1.0);
                        z <= d_surface + slack
                            || ctx.view.distance(z)
                                <= ctx.view.distance(d_surface) * (1.0 + ls.depth_tolerance)
                    };
                    if visible {
                        let o = &mut out_rows.row(i / w)[i % w];
                        *o = *o * (1.0 - c) + seg.color * c;
                    }
                }
            }
        }
    }
    (shaded, texels)
}

/// Shades one sample by the general path: its fragment's surface point through
/// [`crate::shading::shade`].
#[inline]
fn shade_sample(
    ctx: &ShadeCtx,
    lighting: &Lighting<ShadowMaps>,
    tri: &SetupTri,
    sx: i32,
    sy: i32,
    texels: &mut u64,
) -> Color {
    let k = tri.instance as usize;
    let needs = &ctx.needs[k];
    let f = Fragment::with_derivatives(tri, sx, sy, needs.derivatives);
    let v = ctx.pool.corners(tri.v);
    let sp = f.surface_point(v, &ctx.dl.instances[k], &ctx.materials[k], needs, ctx.view);
    shade(&sp, lighting, texels)
}
