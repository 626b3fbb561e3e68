//! One frame, end to end: vertex stage → clipping → setup → binning → per-tile visibility →
//! shading of each visible sample → box-filter resolve of the N×N samples of each pixel.
//!
//! Tiles are independent and each processes its triangles in submission order, so the image is
//! bit-identical whatever the number of threads.

use crate::math::{Color, Mat3, Mat4, Vec2, Vec3, Vec4};
use crate::mesh::adjacency::EdgeFaces;
use crate::raster::clip::ClipVolume;
use crate::raster::lines::{self, LineSettings};
use crate::raster::setup::{setup_triangle, SetupTri, Viewport};
use crate::raster::tile::{rasterize_tile, Rect, NO_TRIANGLE};
use crate::raster::vertex::{var, ClipVertex, NV};
use crate::raster::{Cull, Interpolation};
use crate::scene::material::{ShininessMapping, TextureImage};
use crate::scene::{DrawList, Instance, Light, PlacedCamera, ShadingModel, TextureBinding};
use crate::shading::{combine, gooch, light_terms, light_terms_shadowed, LightTerms};
use crate::texture::{Filter, Space, TexCoordFn};
use crate::{Error, Result};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

mod fast;
mod fast_lit;
mod maps;
pub mod shadow;
mod shadow_lanes;

pub use crate::output::Frame;
pub use crate::shading::NormalMode;
pub use maps::surface_derivatives;

/// Everything about how a frame is made, with documented defaults.
#[derive(Clone, Debug)]
pub struct RenderSettings {
    /// Image size in pixels (default 960×540).
    pub width: u32,
    pub height: u32,
    /// Samples per pixel, a perfect square N² taken on a regular N×N grid and averaged with a
    /// box filter (default 1: one sample at the pixel centre).
    pub spp: u32,
    pub normals: NormalMode,
    pub interpolation: Interpolation,
    pub cull: Cull,
    /// Replaces every material's shading model.
    pub shading_override: Option<ShadingModel>,
    /// Replaces every texture's filter.
    pub filter_override: Option<Filter>,
    /// Replaces every texture's maximum anisotropy (anisotropic and EWA filters).
    pub max_aniso: Option<f32>,
    /// Linear colour where nothing is drawn.
    pub background: Color,
    /// The ambient light c_a of Eq. 10.9.
    pub ambient: Color,
    /// Worker threads (None: rayon's default, one per core).
    pub threads: Option<usize>,
    /// Silhouettes, creases, boundaries, wireframe (§10.3.1): none by default.
    pub lines: LineSettings,
    /// Shadow maps (§11.4.4) for every light that has no set-up of its own (None: only lights
    /// with their own `shadow` cast shadows).
    pub shadows: Option<shadow::ShadowSettings>,
    /// The most samples (width × height × spp) this frame may have ([`MAX_SAMPLES`] unless
    /// the caller's limits say otherwise: `--max-samples`).
    pub max_samples: u64,
    /// Shade the commonest simple materials with the specialised run shaders (default true).
    /// False takes the general per-sample path everywhere: the same image (the lit run
    /// shader's bit for bit, the unlit one's to float rounding), slower; for tests and
    /// comparisons.
    pub run_shaders: bool,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 960,
            height: 540,
            spp: 1,
            normals: NormalMode::Phong,
            interpolation: Interpolation::Perspective,
            cull: Cull::None,
            shading_override: None,
            filter_override: None,
            max_aniso: None,
            background: Vec3::new(0.02, 0.02, 0.03),
            ambient: Vec3::splat(0.1),
            threads: None,
            lines: LineSettings::default(),
            shadows: None,
            max_samples: MAX_SAMPLES,
            run_shaders: true,
        }
    }
}

/// The default most samples (width × height × spp) a frame may have: 2^28, about 16k×16k at
/// 1 spp, or 4K at 32 spp; the colour buffer of that many samples takes 3 GiB.
pub const MAX_SAMPLES: u64 = 1 << 28;
/// The most samples on one side of the sample grid (keeps fixed-point coordinates in range).
pub const MAX_SIDE: u64 = 32768;
/// Tile side in pixels.
pub const TILE: u32 = 32;

impl RenderSettings {
    /// The side N of the sample grid, or an error if `spp` is not a perfect square.
    pub fn grid(&self) -> Result<u32> {
        let n = (self.spp as f64).sqrt().round() as u32;
        if n == 0 || n * n != self.spp {
            return Err(Error::Parameter(format!(
                "spp must be a perfect square (1, 4, 9, 16, …): an N×N grid; got {}",
                self.spp
            )));
        }
        Ok(n)
    }

    pub fn validate(&self) -> Result<()> {
        let n = self.grid()?;
        if self.width == 0 || self.height == 0 {
            return Err(Error::Parameter(format!(
                "image size must be positive, got {}×{}",
                self.width, self.height
            )));
        }
        let samples = self.width as u64 * self.height as u64 * (n as u64 * n as u64);
        if samples > self.max_samples {
            return Err(Error::Parameter(format!(
                "{}×{} pixels at {} samples each is {samples} samples, more than the limit of {} (raise it with --max-samples)",
                self.width, self.height, self.spp, self.max_samples
            )));
        }
        if self.width as u64 * n as u64 > MAX_SIDE || self.height as u64 * n as u64 > MAX_SIDE {
            return Err(Error::Parameter(format!(
                "{}×{} pixels with a {n}×{n} sample grid is more than {MAX_SIDE} samples on a side",
                self.width, self.height
            )));
        }
        if let Some(st) = &self.shadows {
            st.validate()?;
        }
        if self.threads == Some(0) {
            return Err(Error::Parameter("threads must be at least 1".into()));
        }
        Ok(())
    }
}

/// Counts of what happened to the triangles of a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderStats {
    pub triangles: usize,
    /// Triangles cut by the near/far planes or the guard band.
    pub clipped: usize,
    /// Triangles with a NaN or infinite vertex after transformation, skipped.
    pub non_finite: usize,
    /// Triangles that reached the rasterizer.
    pub rasterized: usize,
    pub samples_shaded: usize,
    /// Texels the texture filters read (for comparing their cost).
    pub texels_read: u64,
}

/// What the shader needs of the view.
struct View {
    /// Sample space → world at depth ½ (for view rays).
    world_from_sample: Mat4,
    eye: Vec3,
    forward: Vec3,
    orthographic: bool,
    /// The projection (for turning depth back into distance).
    projection: crate::scene::Projection,
}

impl View {
    /// View distance of a point with clip-space depth z/w (inverting the projection's depth
    /// mapping: perspective z/w = r(n/d − 1) with r = f/(n − f), or 1 − n/d for an infinite far
    /// plane; orthographic z/w = (d − n)/(f − n)).
    #[inline]
    fn distance(&self, z: f32) -> f32 {
        use crate::scene::Projection;
        match self.projection {
            Projection::Perspective {
                znear,
                zfar: Some(f),
                ..
            } => {
                let r = f / (znear - f);
                znear * r / (z + r)
            }
            Projection::Perspective {
                znear, zfar: None, ..
            } => znear / (1.0 - z).max(1e-12),
            Projection::Orthographic { znear, zfar, .. } => znear + z * (zfar - znear),
        }
    }

    /// The view ray's unit direction through sample-space point (x, y).
    #[inline]
    fn ray(&self, x: f32, y: f32) -> Vec3 {
        if self.orthographic {
            return self.forward;
        }
        let w = self.world_from_sample * Vec4::new(x, y, 0.0, 1.0);
        ((w.truncate() / w.w) - self.eye).normalize_or(self.forward)
    }

    /// The environment seen along the view ray of sample (sx, sy), filtered over the
    /// sample's footprint of directions.
    #[inline]
    fn background(
        &self,
        env: &crate::texture::Environment,
        sx: i32,
        sy: i32,
        texels: &mut u64,
    ) -> Color {
        let (x, y) = (sx as f32 + 0.5, sy as f32 + 0.5);
        let d = self.ray(x, y);
        let dx = self.ray(x + 1.0, y) - d;
        let dy = self.ray(x, y + 1.0) - d;
        env.lookup(d, dx, dy, texels)
    }

    /// Unit vector from p toward the eye (the text's e).
    #[inline]
    fn e(&self, p: Vec3) -> Vec3 {
        if self.orthographic {
            -self.forward
        } else {
            (self.eye - p).normalize_or(-self.forward)
        }
    }
}

/// Renders the draw list seen from `camera`. `progress(done, total)` is called as tiles finish.
pub fn render(
    dl: &DrawList,
    camera: &PlacedCamera,
    s: &RenderSettings,
    progress: Option<&(dyn Fn(usize, usize) + Sync)>,
) -> Result<(Frame, RenderStats)> {
    let mut frame = Frame::default();
    let stats = render_into(dl, camera, s, progress, &mut frame)?;
    Ok((frame, stats))
}

/// [`render`] into an existing frame, reusing its pixel memory when it already has the size
/// (as an interactive viewer or a benchmark redraws one framebuffer): every pixel is
/// overwritten.
pub fn render_into(
    dl: &DrawList,
    camera: &PlacedCamera,
    s: &RenderSettings,
    progress: Option<&(dyn Fn(usize, usize) + Sync)>,
    frame: &mut Frame,
) -> Result<RenderStats> {
    s.validate()?;
    let mut pixels = std::mem::take(&mut frame.pixels);
    let stats = with_threads(s.threads, || {
        render_inner(dl, camera, s, progress, FramePixels::Float(&mut pixels))
    })?;
    *frame = Frame {
        width: s.width,
        height: s.height,
        pixels,
    };
    stats
}

/// [`render_into`] straight to an 8-bit RGB image in the colour space `cs`, as PNG output,
/// thumbnails and a GL framebuffer want it: each tile is shaded into a small float buffer and
/// encoded from there ([`crate::output::encode_rgb8`]), so the frame in memory is 3 bytes a
/// pixel rather than 12. The bytes are exactly those of [`render_into`]'s frame encoded
/// afterwards with [`crate::output::to_rgb8`].
pub fn render_rgb8_into(
    dl: &DrawList,
    camera: &PlacedCamera,
    s: &RenderSettings,
    cs: crate::output::ColorSpace,
    progress: Option<&(dyn Fn(usize, usize) + Sync)>,
    frame: &mut crate::output::Rgb8Frame,
) -> Result<RenderStats> {
    s.validate()?;
    let mut rgb = std::mem::take(&mut frame.rgb);
    let stats = with_threads(s.threads, || {
        render_inner(dl, camera, s, progress, FramePixels::Rgb8(&mut rgb, cs))
    })?;
    *frame = crate::output::Rgb8Frame {
        width: s.width,
        height: s.height,
        color_space: cs,
        rgb,
    };
    stats
}

/// The memory a frame's pixels go to (resized to the image).
enum FramePixels<'a> {
    Float(&'a mut Vec<Color>),
    /// Three bytes a pixel, encoded in the colour space.
    Rgb8(&'a mut Vec<u8>, crate::output::ColorSpace),
}

/// One tile's rows of the frame (disjoint from every other tile's).
enum TileRows<'a> {
    Float(Vec<&'a mut [Color]>),
    Rgb8(Vec<&'a mut [u8]>, crate::output::ColorSpace),
}

impl<'a> TileRows<'a> {
    /// The frame's pixels (resized to `width`×`height`) cut into the rows of each of its
    /// `tiles` tiles.
    fn of_frame(
        pixels: FramePixels<'a>,
        width: usize,
        height: usize,
        tiles: usize,
    ) -> Vec<TileRows<'a>> {
        fn sized<T: Copy + Default>(v: &mut Vec<T>, len: usize) -> &mut Vec<T> {
            if v.len() != len {
                v.clear();
                v.resize(len, T::default());
            }
            v
        }
        let t = TILE as usize;
        match pixels {
            FramePixels::Float(v) => split_into_tiles(sized(v, width * height), width, 1, t, tiles)
                .into_iter()
                .map(TileRows::Float)
                .collect(),
            FramePixels::Rgb8(v, cs) => {
                split_into_tiles(sized(v, 3 * width * height), width, 3, t, tiles)
                    .into_iter()
                    .map(|r| TileRows::Rgb8(r, cs))
                    .collect()
            }
        }
    }

    /// The tile's rows as colours, when the frame stores colours (samples are then shaded
    /// straight into it).
    fn colors(&mut self) -> Option<&mut [&'a mut [Color]]> {
        match self {
            TileRows::Float(rows) => Some(rows),
            TileRows::Rgb8(..) => None,
        }
    }

    /// Sets every pixel of the tile to `c`.
    fn fill(&mut self, c: Color) {
        match self {
            TileRows::Float(rows) => rows.iter_mut().for_each(|r| r.fill(c)),
            TileRows::Rgb8(rows, cs) => {
                // One row's bytes made once, then copied into every row.
                let mut px = [0u8; 3];
                crate::output::encode_rgb8(&[c], &mut px, *cs);
                let mut pattern = [0u8; 3 * TILE as usize];
                for d in pattern.chunks_exact_mut(3) {
                    d.copy_from_slice(&px);
                }
                for r in rows.iter_mut() {
                    let k = r.len().min(pattern.len());
                    r[..k].copy_from_slice(&pattern[..k]);
                }
            }
        }
    }

    /// Stores row `y` of the tile's resolved pixels.
    fn put_row(&mut self, y: usize, row: &[Color]) {
        match self {
            TileRows::Float(rows) => rows[y].copy_from_slice(row),
            TileRows::Rgb8(rows, cs) => crate::output::encode_rgb8(row, rows[y], *cs),
        }
    }
}

/// Runs `f` on a pool of `threads` workers (None: rayon's global pool), so that repeated
/// [`render`] calls inside it (with `threads: None`) share one pool.
pub fn with_threads<R: Send>(threads: Option<usize>, f: impl FnOnce() -> R + Send) -> Result<R> {
    match threads {
        Some(0) => Err(Error::Parameter("threads must be at least 1".into())),
        Some(t) => Ok(rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .map_err(|e| Error::Parameter(format!("cannot start {t} threads: {e}")))?
            .install(f)),
        None => Ok(f()),
    }
}

/// The frame's work, its pixels stored in `pixels`.
fn render_inner(
    dl: &DrawList,
    camera: &PlacedCamera,
    s: &RenderSettings,
    progress: Option<&(dyn Fn(usize, usize) + Sync)>,
    pixels: FramePixels,
) -> Result<RenderStats> {
    let n = s.grid()?;
    let (sw, sh) = (s.width * n, s.height * n);
    let aspect = s.width as f32 / s.height as f32;
    let proj = camera.camera.projection_matrix(aspect);
    let view_m = camera.world_from_camera.inverse();
    let view_proj = proj * view_m;
    let sample_to_ndc = Mat4::from_translation(Vec3::new(-1.0, 1.0, 0.5))
        * Mat4::from_scale(Vec3::new(2.0 / sw as f32, -2.0 / sh as f32, 1.0));
    let view = View {
        world_from_sample: view_proj.inverse() * sample_to_ndc,
        eye: camera.world_from_camera.transform_point3(Vec3::ZERO),
        forward: camera
            .world_from_camera
            .transform_vector3(-Vec3::Z)
            .normalize_or(-Vec3::Z),
        orthographic: camera.camera.is_orthographic(),
        projection: camera.camera.projection.clone(),
    };
    let mut stats = RenderStats::default();

    // Shadow pass: one depth image per shadowed light, from the light.
    let shadow_maps = shadow::render_shadow_maps(dl, s.shadows.as_ref(), Some((camera, aspect)))?;

    // Vertex stage, into the calling thread's vertex buffer of the previous frame (its
    // memory reused: a large mesh's vertices are tens of megabytes, and fresh pages cost).
    let mut pool: Vec<ClipVertex> = take_scratch(&VERTEX_SCRATCH);
    let mut offsets = Vec::with_capacity(dl.instances.len());
    for inst in &dl.instances {
        offsets.push(pool.len() as u32);
        let model = s.shading_override.unwrap_or(inst.material.model);
        let gouraud = inst.material.normals.unwrap_or(s.normals) == NormalMode::Gouraud;
        pool.par_extend((0..inst.mesh.positions.len()).into_par_iter().map(|i| {
            vertex_stage(
                inst, i, &view_proj, &view, gouraud, model, &dl.lights, s.ambient,
            )
        }));
    }

    // Clipping and setup, in parallel chunks; clipped triangles bring new vertices.
    let vp = Viewport {
        width: sw,
        height: sh,
    };
    // Guard band: 4096 samples beyond each side of the screen.
    let vol = ClipVolume {
        gx: (sw as f32 + 8192.0) / sw as f32,
        gy: (sh as f32 + 8192.0) / sh as f32,
    };
    let perspective = s.interpolation == Interpolation::Perspective;
    let cull_back = s.cull == Cull::Back;
    let tris = setup_triangles(
        &dl.instances,
        &mut pool,
        &offsets,
        &vp,
        &vol,
        perspective,
        cull_back,
        &mut stats,
    )?;

    // Binning into tiles of TILE×TILE pixels.
    let ts = (TILE * n) as i32;
    let tiles_x = s.width.div_ceil(TILE) as usize;
    let tiles_y = s.height.div_ceil(TILE) as usize;
    let bins = bin_triangles(&tris, ts, tiles_x, tiles_y);

    // Lines (§10.3.1): feature edges → clipped sample-space segments, binned like triangles.
    let mut segments: Vec<lines::Segment> = Vec::new();
    let mut line_bins: Vec<Vec<u32>> = vec![Vec::new(); tiles_x * tiles_y];
    for &(a, b, color) in &dl.lines {
        if let Some(mut seg) = lines::project(a, b, &view_proj, &vol, sw, sh) {
            seg.color = color;
            segments.push(seg);
        }
    }
    if s.lines.any() {
        let toward_eye = view.orthographic.then_some(-view.forward);
        for inst in dl.instances.iter().filter(|i| i.material.lines) {
            let adjacency = EdgeFaces::new(&inst.mesh);
            for (a, b, _) in lines::feature_edges(inst, &adjacency, view.eye, toward_eye, &s.lines)
            {
                if let Some(mut seg) = lines::project(a, b, &view_proj, &vol, sw, sh) {
                    seg.color = s.lines.color;
                    segments.push(seg);
                }
            }
        }
    }
    let pad = s.lines.width.max(0.0) * n as f32 * 0.5 + 1.0;
    for (k, seg) in segments.iter().enumerate() {
        let [x0, y0, x1, y1] = seg.bbox(pad);
        let (x0, y0) = (x0.max(0), y0.max(0));
        let (x1, y1) = (x1.min(sw as i32 - 1), y1.min(sh as i32 - 1));
        if x0 > x1 || y0 > y1 {
            continue;
        }
        for by in (y0 / ts) as usize..=((y1 / ts) as usize).min(tiles_y - 1) {
            for bx in (x0 / ts) as usize..=((x1 / ts) as usize).min(tiles_x - 1) {
                line_bins[by * tiles_x + bx].push(k as u32);
            }
        }
    }

    // Per tile: visibility, shading, lines, resolve.
    let ctx = ShadeCtx {
        dl,
        segments: &segments,
        pool: &pool,
        tris: &tris,
        view: &view,
        s,
        shadows: &shadow_maps,
        fast: dl
            .instances
            .iter()
            .map(|inst| {
                s.run_shaders
                    .then(|| fast::RunShader::for_instance(inst, s, dl))
                    .flatten()
            })
            .collect(),
        derivatives: dl
            .instances
            .iter()
            .map(|inst| inst.material.reads_textures() || dl.environment.is_some())
            .collect(),
    };
    let done = AtomicUsize::new(0);
    let total = bins.len();
    // Each tile gets its own rows of the frame (disjoint slices) to write its pixels into.
    let tile_rows = TileRows::of_frame(pixels, s.width as usize, s.height as usize, bins.len());
    let (shaded, texels) = tile_rows
        .into_par_iter()
        .enumerate()
        .map(|(ti, mut rows)| {
            let r = tile_rect(ti, tiles_x, ts, (sw, sh));
            let (shaded, texels) = shade_tile(&ctx, r, &bins[ti], &line_bins[ti], n, &mut rows);
            if let Some(p) = progress {
                p(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            }
            (shaded, texels)
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    stats.samples_shaded += shaded;
    stats.texels_read += texels;
    drop(ctx);
    shadow::recycle(shadow_maps);
    put_scratch(&VERTEX_SCRATCH, pool);
    tris.recycle();
    Ok(stats)
}

thread_local! {
    /// Per thread, the vertex buffer of the last frame (and of the last shadow pass), kept
    /// for its capacity.
    pub(crate) static VERTEX_SCRATCH: std::cell::RefCell<Vec<ClipVertex>> =
        const { std::cell::RefCell::new(Vec::new()) };
    pub(crate) static SHADOW_SCRATCH: std::cell::RefCell<Vec<ClipVertex>> =
        const { std::cell::RefCell::new(Vec::new()) };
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

/// Clipping and setup of every instance's triangles, in parallel chunks (clipped triangles
/// bring new vertices, appended to `pool`); `offsets[i]` is where instance i's vertices start.
#[allow(clippy::too_many_arguments)]
pub(crate) fn setup_triangles(
    instances: &[Instance],
    pool: &mut Vec<ClipVertex>,
    offsets: &[u32],
    vp: &Viewport,
    vol: &ClipVolume,
    perspective: bool,
    cull_back: bool,
    stats: &mut RenderStats,
) -> Result<Triangles> {
    // The per-chunk buffers of the previous frame, reused for their capacity (fresh pages for
    // a million triangles' setup cost as much as the setup).
    let free = std::sync::Mutex::new(CHUNK_SCRATCH.with(|s| std::mem::take(&mut *s.borrow_mut())));
    let mut used: Vec<Vec<SetupTri>> = Vec::new();
    for (ii, inst) in instances.iter().enumerate() {
        let base = offsets[ii];
        stats.triangles += inst.mesh.indices.len();
        let chunks: Vec<(Vec<SetupTri>, Vec<ClipVertex>, usize, usize)> = inst
            .mesh
            .indices
            .par_chunks(SETUP_CHUNK)
            .map(|chunk| {
                let mut out = free
                    .lock()
                    .map(|mut f| f.pop())
                    .ok()
                    .flatten()
                    .unwrap_or_default();
                out.clear();
                out.reserve(chunk.len());
                let mut extra: Vec<ClipVertex> = Vec::new();
                let (mut clipped, mut non_finite) = (0, 0);
                let mut poly = Vec::with_capacity(9);
                for idx in chunk {
                    let gi = idx.map(|i| base + i);
                    let v = gi.map(|i| &pool[i as usize]);
                    if !(v[0].clip.is_finite() && v[1].clip.is_finite() && v[2].clip.is_finite()) {
                        non_finite += 1;
                        continue;
                    }
                    let codes = [vol.outcode(v[0]), vol.outcode(v[1]), vol.outcode(v[2])];
                    if codes[0] & codes[1] & codes[2] != 0 {
                        continue; // entirely outside one plane
                    }
                    if codes[0] | codes[1] | codes[2] == 0 {
                        out.extend(setup_triangle(vp, gi, v, perspective, cull_back, ii as u32));
                        continue;
                    }
                    clipped += 1;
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
                        out.extend(setup_triangle(
                            vp,
                            ids,
                            vs,
                            perspective,
                            cull_back,
                            ii as u32,
                        ));
                    }
                }
                (out, extra, clipped, non_finite)
            })
            .collect();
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
            used.push(t);
            stats.clipped += clipped;
            stats.non_finite += non_finite;
        }
    }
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

/// Each tile's rows of a row-major image `width` pixels wide cut into `tile`×`tile` tiles
/// (disjoint slices, so tiles can write their pixels in parallel), tile ty·tiles_x + tx at
/// index `ty·⌈width/tile⌉ + tx`; `tiles` is the number of tiles. A pixel is `per_pixel`
/// elements of the slice.
pub(crate) fn split_into_tiles<T: Send>(
    image: &mut [T],
    width: usize,
    per_pixel: usize,
    tile: usize,
    tiles: usize,
) -> Vec<Vec<&mut [T]>> {
    let tiles_x = width.div_ceil(tile);
    let band = width * per_pixel * tile;
    if band == 0 {
        return (0..tiles).map(|_| Vec::new()).collect();
    }
    // A band of `tile` rows at a time, the bands in parallel (cutting a 1080p frame's rows
    // into its tiles' pieces took a quarter of a millisecond on one thread); the tiles come
    // out in order, band by band.
    let mut out: Vec<Vec<&mut [T]>> = image
        .par_chunks_mut(band)
        .flat_map_iter(|rows| {
            let mut band_tiles: Vec<Vec<&mut [T]>> =
                (0..tiles_x).map(|_| Vec::with_capacity(tile)).collect();
            for row in rows.chunks_mut(width * per_pixel) {
                for (t, seg) in band_tiles.iter_mut().zip(row.chunks_mut(tile * per_pixel)) {
                    t.push(seg);
                }
            }
            band_tiles
        })
        .collect();
    out.truncate(tiles);
    while out.len() < tiles {
        out.push(Vec::new());
    }
    out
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

#[allow(clippy::too_many_arguments)]
#[inline]
fn vertex_stage(
    inst: &Instance,
    i: usize,
    view_proj: &Mat4,
    view: &View,
    gouraud: bool,
    model: ShadingModel,
    lights: &[Light],
    ambient: Color,
) -> ClipVertex {
    let m = &inst.mesh;
    let p = inst.model.transform_point3(m.positions[i]);
    let mut v = ClipVertex {
        clip: *view_proj * p.extend(1.0),
        var: [0.0; NV],
    };
    v.set3(var::POS, p);
    let nrm = m
        .normals
        .as_ref()
        .map(|n| (inst.normal_matrix * n[i]).normalize_or_zero())
        .unwrap_or(Vec3::ZERO);
    v.set3(var::NORMAL, nrm);
    if let Some(uv) = m.uvs.first() {
        v.var[var::UV0] = uv[i].x;
        v.var[var::UV0 + 1] = uv[i].y;
    }
    if let Some(uv) = m.uvs.get(1) {
        v.var[var::UV1] = uv[i].x;
        v.var[var::UV1 + 1] = uv[i].y;
    }
    if let Some(t) = &m.tangents {
        // Tangents lie in the surface: they transform with the model matrix itself; a
        // mirroring transform flips the handedness of (t, b, n).
        let lin = Mat3::from_mat4(inst.model);
        let w = if lin.determinant() < 0.0 {
            -t[i].w
        } else {
            t[i].w
        };
        v.set3(var::TANGENT, lin * t[i].truncate());
        v.var[var::TANGENT + 3] = w;
    }
    let c = m.colors.as_ref().map(|c| c[i]).unwrap_or(Vec4::ONE);
    v.var[var::COLOR..var::COLOR + 4].copy_from_slice(&c.to_array());
    if gouraud {
        let t = light_terms(
            model,
            nrm,
            p,
            view.e(p),
            lights,
            ambient,
            inst.material.shininess,
            inst.material.bands,
        );
        v.set3(var::DIFFUSE, t.diffuse);
        v.set3(var::SPECULAR, t.specular);
    }
    v
}

pub(crate) struct ShadeCtx<'a> {
    dl: &'a DrawList,
    segments: &'a [lines::Segment],
    pool: &'a [ClipVertex],
    tris: &'a Triangles,
    view: &'a View,
    s: &'a RenderSettings,
    shadows: &'a [Option<shadow::ShadowMap>],
    /// Per instance, the specialised run shader its material allows, if any.
    fast: Vec<Option<fast::RunShader<'a>>>,
    /// Per instance, whether its samples need screen derivatives (it reads textures or maps,
    /// or an environment is reflected).
    derivatives: Vec<bool>,
}

thread_local! {
    /// Per thread, the depth, triangle-id, sample-colour and resolved-row buffers of the last
    /// tile, kept for their capacity (every tile overwrites all of them).
    #[allow(clippy::type_complexity)]
    static TILE_SCRATCH: std::cell::RefCell<(Vec<f32>, Vec<u32>, Vec<Color>, Vec<Color>)> =
        const { std::cell::RefCell::new((Vec::new(), Vec::new(), Vec::new(), Vec::new())) };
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
fn shade_tile(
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
        depth.clear();
        depth.resize(w * h, f32::INFINITY);
        ids.clear();
        ids.resize(w * h, NO_TRIANGLE);
        rasterize_tile(r, ctx.tris, bin, depth, ids);
        if n == 1 {
            if let Some(rows) = out.colors() {
                return shade_samples(ctx, r, line_bin, n, depth, ids, rows);
            }
        }
        // No clearing: shade_samples writes every sample of the tile.
        colors.resize(w * h, Color::ZERO);
        let mut rows: Vec<&mut [Color]> = colors.chunks_mut(w).collect();
        let counts = shade_samples(ctx, r, line_bin, n, depth, ids, &mut rows);
        if n == 1 {
            for (py, row) in rows.iter().enumerate() {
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
                for row in &rows[py * nn..(py + 1) * nn] {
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

/// Shades every visible sample of the rasterized tile (`depth`, `ids`) into `out`, its rows
/// of samples, then draws the lines over them.
fn shade_samples(
    ctx: &ShadeCtx,
    r: Rect,
    line_bin: &[u32],
    n: u32,
    depth: &[f32],
    ids: &[u32],
    out_rows: &mut [&mut [Color]],
) -> (usize, u64) {
    let (w, h) = (r.width(), r.height());
    debug_assert_eq!(out_rows.len(), h);
    let mut shaded = 0;
    let mut texels = 0u64;
    // Shade every visible sample once, a run of samples of one triangle along a row at a time;
    // every sample of the tile is written below.
    let sky = match &ctx.dl.environment {
        Some(env) if env.background => Some(env),
        _ => None,
    };
    for ly in 0..h {
        let row = &ids[ly * w..(ly + 1) * w];
        let out_row = &mut *out_rows[ly];
        let sy = r.y0 + ly as i32;
        let mut lx = 0;
        while lx < w {
            let id = row[lx];
            let end = run_end(row, lx);
            let (sx0, sx1) = (r.x0 + lx as i32, r.x0 + end as i32);
            let out = &mut out_row[lx..end];
            if id == NO_TRIANGLE {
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
                    Some(fast) => fast.shade_run(ctx, tri, sy, sx0, sx1, out, &mut texels),
                    None => {
                        for (o, sx) in out.iter_mut().zip(sx0..sx1) {
                            *o = shade_sample(ctx, tri, sx, sy, &mut texels);
                        }
                    }
                }
            }
            lx = end;
        }
    }
    // Lines over the shaded samples, depth-tested against the surfaces.
    if !line_bin.is_empty() {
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
                        let (dx, dy) = (tri.dl_dx, tri.dl_dy);
                        let zx = dx[0] * tri.z[0] + dx[1] * tri.z[1] + dx[2] * tri.z[2];
                        let zy = dy[0] * tri.z[0] + dy[1] * tri.z[1] + dy[2] * tri.z[2];
                        let slack = (zx.abs() + zy.abs()) * (half + 1.0);
                        z <= d_surface + slack
                            || ctx.view.distance(z)
                                <= ctx.view.distance(d_surface) * (1.0 + ls.depth_tolerance)
                    };
                    if visible {
                        let o = &mut out_rows[i / w][i % w];
                        *o = *o * (1.0 - c) + seg.color * c;
                    }
                }
            }
        }
    }
    (shaded, texels)
}

/// Interpolated attributes at a sample and the screen-space derivatives of its texture
/// coordinates (the Jacobian of §11.3.1, per sample step).
#[derive(Clone, Copy, Debug)]
pub struct Fragment {
    /// Interpolation weights b_k: perspective-correct (λ_k/w_k)/Σ(λ_j/w_j), or λ_k.
    pub weights: [f32; 3],
    /// ∂b_k/∂x and ∂b_k/∂y.
    pub dweights_dx: [f32; 3],
    pub dweights_dy: [f32; 3],
}

impl Fragment {
    /// §11.2.4: with screen-space barycentrics λ, interpolating a/w and 1/w linearly and
    /// dividing is the same as weighting the vertex values by b_k = (λ_k/w_k) / Σ_j(λ_j/w_j).
    /// (The text's loop writes 2/w_2 in the sum for 1/w; the intended term is 1/w_2.)
    /// The derivatives follow from the quotient rule: ∂b_k = (∂λ_k/w_k − b_k ∂q)/q with
    /// q = Σ λ_j/w_j.
    #[inline]
    pub fn new(tri: &SetupTri, sx: i32, sy: i32) -> Fragment {
        Self::with_derivatives(tri, sx, sy, true)
    }

    /// [`Fragment::new`]; without `derivatives` the ∂b_k are left zero (for surfaces that read
    /// no texture, which need none).
    #[inline]
    pub fn with_derivatives(tri: &SetupTri, sx: i32, sy: i32, derivatives: bool) -> Fragment {
        let e = tri.edges_at(sx, sy);
        let lam = tri.barycentrics(&e);
        let (dlx, dly) = tri.barycentric_steps();
        let iw = tri.inv_w;
        let q = lam[0] * iw[0] + lam[1] * iw[1] + lam[2] * iw[2];
        let inv_q = 1.0 / q;
        let weights = [
            lam[0] * iw[0] * inv_q,
            lam[1] * iw[1] * inv_q,
            lam[2] * iw[2] * inv_q,
        ];
        if !derivatives {
            return Fragment {
                weights,
                dweights_dx: [0.0; 3],
                dweights_dy: [0.0; 3],
            };
        }
        let dqx = dlx[0] * iw[0] + dlx[1] * iw[1] + dlx[2] * iw[2];
        let dqy = dly[0] * iw[0] + dly[1] * iw[1] + dly[2] * iw[2];
        let mut dweights_dx = [0.0; 3];
        let mut dweights_dy = [0.0; 3];
        for k in 0..3 {
            dweights_dx[k] = (dlx[k] * iw[k] - weights[k] * dqx) * inv_q;
            dweights_dy[k] = (dly[k] * iw[k] - weights[k] * dqy) * inv_q;
        }
        Fragment {
            weights,
            dweights_dx,
            dweights_dy,
        }
    }

    #[inline]
    pub fn interp(&self, v: [&ClipVertex; 3], at: usize) -> f32 {
        self.weights[0] * v[0].var[at]
            + self.weights[1] * v[1].var[at]
            + self.weights[2] * v[2].var[at]
    }

    #[inline]
    pub fn interp3(&self, v: [&ClipVertex; 3], at: usize) -> Vec3 {
        Vec3::new(
            self.interp(v, at),
            self.interp(v, at + 1),
            self.interp(v, at + 2),
        )
    }

    /// The world position and its derivatives with respect to screen x and y.
    #[inline]
    pub fn pos_with_derivatives(&self, v: [&ClipVertex; 3]) -> (Vec3, Vec3, Vec3) {
        let d = |w: &[f32; 3]| {
            let at = var::POS;
            Vec3::new(
                w[0] * v[0].var[at] + w[1] * v[1].var[at] + w[2] * v[2].var[at],
                w[0] * v[0].var[at + 1] + w[1] * v[1].var[at + 1] + w[2] * v[2].var[at + 1],
                w[0] * v[0].var[at + 2] + w[1] * v[1].var[at + 2] + w[2] * v[2].var[at + 2],
            )
        };
        (d(&self.weights), d(&self.dweights_dx), d(&self.dweights_dy))
    }

    /// The texture coordinates at `at` and their derivatives (du/dx, dv/dx), (du/dy, dv/dy).
    #[inline]
    pub fn uv_with_derivatives(&self, v: [&ClipVertex; 3], at: usize) -> (Vec2, Vec2, Vec2) {
        let d =
            |w: &[f32; 3], c: usize| w[0] * v[0].var[c] + w[1] * v[1].var[c] + w[2] * v[2].var[c];
        (
            Vec2::new(d(&self.weights, at), d(&self.weights, at + 1)),
            Vec2::new(d(&self.dweights_dx, at), d(&self.dweights_dx, at + 1)),
            Vec2::new(d(&self.dweights_dy, at), d(&self.dweights_dy, at + 1)),
        )
    }
}

/// The surface point and its screen derivatives in the space a coordinate function asks for.
#[inline]
fn point_in(
    space: Space,
    f: &Fragment,
    v: [&ClipVertex; 3],
    inst: &Instance,
) -> (Vec3, Vec3, Vec3) {
    let (p, dpdx, dpdy) = f.pos_with_derivatives(v);
    match space {
        Space::World => (p, dpdx, dpdy),
        Space::Object => {
            let m = &inst.object_from_world;
            (
                m.transform_point3(p),
                m.transform_vector3(dpdx),
                m.transform_vector3(dpdy),
            )
        }
    }
}

/// Reads a material's texture at the sample: coordinates and footprint from the binding's
/// coordinate function, then M_T, then the sampler (the frame's filter overrides applied).
#[inline]
fn sample_binding(
    tb: &TextureBinding,
    f: &Fragment,
    v: [&ClipVertex; 3],
    inst: &Instance,
    s: &RenderSettings,
    texels: &mut u64,
) -> Vec4 {
    let sampler = maps::sampler_of(tb, s);
    match &tb.texture {
        TextureImage::Cube(cube) => {
            let m = match tb.coords {
                TexCoordFn::Cube(m) => m,
                _ => Mat4::IDENTITY,
            };
            let (p, dpdx, dpdy) = point_in(tb.space, f, v, inst);
            let d = m.transform_point3(p);
            cube.sample(
                &sampler,
                d,
                m.transform_vector3(dpdx),
                m.transform_vector3(dpdy),
                texels,
            )
        }
        TextureImage::Flat(mip) => {
            let (uv, fp) = maps::binding_coords(tb, f, v, inst).unwrap_or_default();
            sampler.sample_counted(mip, uv, &fp, texels)
        }
    }
}

#[inline]
fn shade_sample(ctx: &ShadeCtx, tri: &SetupTri, sx: i32, sy: i32, texels: &mut u64) -> Color {
    let inst = &ctx.dl.instances[tri.instance as usize];
    let mat = &inst.material;
    let f = Fragment::with_derivatives(tri, sx, sy, ctx.derivatives[tri.instance as usize]);
    let v = tri.v.map(|i| &ctx.pool[i as usize]);
    let s = ctx.s;
    let model = s.shading_override.unwrap_or(mat.model);

    // Vertex colours, when the mesh has them (interpolating the constant white of a mesh
    // without would only add rounding).
    let mut base = if inst.mesh.colors.is_some() {
        mat.base_color
            * Vec4::new(
                f.interp(v, var::COLOR),
                f.interp(v, var::COLOR + 1),
                f.interp(v, var::COLOR + 2),
                f.interp(v, var::COLOR + 3),
            )
    } else {
        mat.base_color
    };
    if let Some(tb) = &mat.base_color_texture {
        base *= sample_binding(tb, &f, v, inst, s, texels);
    }
    if let Some(pb) = &mat.base_color_procedural {
        base *= pb
            .texture
            .eval(maps::procedural_point(pb, &f, v, inst))
            .extend(1.0);
    }
    // Shading parameters (§11.4.1): constants, or read from maps.
    let mut c_r = base.truncate();
    let mut c_p = if mat.metal { c_r } else { mat.specular };
    let mut shininess = mat.shininess;
    if let Some(mr) = &mat.metallic_roughness {
        let t = sample_binding(&mr.texture, &f, v, inst, s, texels);
        (c_r, c_p, shininess) = crate::scene::material::metallic_roughness_to_phong(
            c_r,
            mr.metallic * t.z,
            mr.roughness * t.y,
        );
    }
    if let Some(pm) = &mat.specular_map {
        c_p *= maps::eval_param(pm, &f, v, inst, s, texels).truncate();
    }
    if let Some((pm, mapping)) = &mat.shininess_map {
        let x = maps::scalar(maps::eval_param(pm, &f, v, inst, s, texels)).clamp(0.0, 1.0);
        shininess = match *mapping {
            ShininessMapping::Range { lo, hi } => lo * (hi / lo).powf(x),
            ShininessMapping::Roughness { factor } => {
                crate::scene::material::roughness_to_exponent(factor * x)
            }
        };
    }
    let emission = match &mat.emission_map {
        Some(pm) => mat.emission * maps::eval_param(pm, &f, v, inst, s, texels).truncate(),
        None => mat.emission,
    };
    if model == ShadingModel::Unlit {
        return c_r + emission;
    }
    let ambient = match &mat.occlusion_map {
        Some((pm, strength)) => {
            let ao = maps::scalar(maps::eval_param(pm, &f, v, inst, s, texels));
            s.ambient * (1.0 + strength * (ao - 1.0))
        }
        None => s.ambient,
    };
    let p = f.interp3(v, var::POS);
    let normals = mat.normals.unwrap_or(s.normals);
    let g = geometric_normal(v);
    if normals == NormalMode::Gouraud && model != ShadingModel::Gooch {
        let mut t = LightTerms {
            diffuse: f.interp3(v, var::DIFFUSE),
            specular: f.interp3(v, var::SPECULAR),
        };
        // Shadows with Gouraud shading: the interpolated lit part (everything but the ambient
        // term) scaled by the mean visibility of the shadowed lights at the sample (exact with
        // one light).
        let (sum, count) = ctx.shadows.iter().zip(&ctx.dl.lights).fold(
            (0.0, 0),
            |(sum, count), (m, light)| match m {
                Some(m) => (sum + m.visibility(p, g, light.at(p).0), count + 1),
                None => (sum, count),
            },
        );
        if count > 0 {
            let vis = sum / count as f32;
            t.diffuse = s.ambient + (t.diffuse - s.ambient) * vis;
            t.specular *= vis;
        }
        return combine(model, c_r, c_p, &t) + emission;
    }
    let e = ctx.view.e(p);
    // The normal on the side the vertex normals face (or the plane normal), and whether the
    // eye sees the other side: two-sided lighting flips it toward the eye afterwards.
    let (n0, flip) = match normals {
        NormalMode::Flat => (g, g.dot(e) < 0.0),
        _ => {
            let n = f.interp3(v, var::NORMAL).normalize_or_zero();
            if n == Vec3::ZERO {
                (g, g.dot(e) < 0.0)
            } else {
                let gs = if g.dot(n) < 0.0 { -g } else { g };
                (n, gs.dot(e) < 0.0)
            }
        }
    };
    // Normal and bump maps (§11.4.2) perturb the normal in its own frame, before the flip.
    let mut n0 = n0;
    if let Some(nm) = &mat.normal_map {
        n0 = maps::apply_normal_map(nm, n0, &f, v, inst, s, texels);
    }
    if let Some(bm) = &mat.bump_map {
        n0 = maps::apply_bump(bm, n0, &f, v, inst, s, texels);
    }
    let n = if flip { -n0 } else { n0 };
    if model == ShadingModel::Gooch {
        return gooch(
            n,
            p,
            &ctx.dl.lights,
            mat.cool + c_r * mat.gooch_alpha,
            mat.warm + c_r * mat.gooch_beta,
        ) + emission;
    }
    let mut t = light_terms_shadowed(
        model,
        n,
        p,
        e,
        &ctx.dl.lights,
        ambient,
        shininess,
        mat.bands,
        |k, l| match &ctx.shadows[k] {
            Some(m) => m.visibility(p, g, l),
            None => 1.0,
        },
    );
    let mut c = emission;
    if let Some(env) = &ctx.dl.environment {
        // Diffuse light from the whole environment: Lambert's E(n)/π (a uniform environment of
        // radiance L adds L, like an ambient term of L).
        if env.diffuse {
            t.diffuse += env.irradiance(n) * std::f32::consts::FRAC_1_PI;
        }
        // Reflection mapping (§11.4.5): c += k_m · env(r), r the view direction mirrored
        // about n, filtered over the screen footprint of r (or blurred to the lobe of p).
        if mat.reflectivity != Vec3::ZERO {
            let r = crate::shading::reflect(e, n);
            let env_c = if mat.glossy_reflection {
                env.glossy(r, shininess, texels)
            } else {
                let (drx, dry) = reflection_derivatives(ctx, &f, v, p, n, flip);
                env.lookup(r, drx, dry, texels)
            };
            c += mat.reflectivity * env_c;
        }
    }
    combine(model, c_r, c_p, &t) + c
}

/// Screen derivatives of the reflected view vector r = 2(e·n)n − e: with e and n changing
/// across the sample, dr = 2[(de·n + e·dn) n + (e·n) dn] − de, where de follows from the
/// point's derivatives (perspective: de = −(dp − e(e·dp))/|eye − p|) and dn from the
/// interpolated normal's (projected off n, divided by its length).
fn reflection_derivatives(
    ctx: &ShadeCtx,
    f: &Fragment,
    v: [&ClipVertex; 3],
    p: Vec3,
    n: Vec3,
    flip: bool,
) -> (Vec3, Vec3) {
    let (_, dpdx, dpdy) = f.pos_with_derivatives(v);
    let e = ctx.view.e(p);
    let dist = (ctx.view.eye - p).length().max(1e-12);
    let de = |dp: Vec3| {
        if ctx.view.orthographic {
            Vec3::ZERO
        } else {
            -(dp - e * e.dot(dp)) / dist
        }
    };
    let nn = f.interp3(v, var::NORMAL);
    let len = nn.length();
    let dn = |w: &[f32; 3]| {
        if len < 1e-12 {
            return Vec3::ZERO;
        }
        let at = var::NORMAL;
        let d = Vec3::new(
            w[0] * v[0].var[at] + w[1] * v[1].var[at] + w[2] * v[2].var[at],
            w[0] * v[0].var[at + 1] + w[1] * v[1].var[at + 1] + w[2] * v[2].var[at + 1],
            w[0] * v[0].var[at + 2] + w[1] * v[1].var[at + 2] + w[2] * v[2].var[at + 2],
        );
        let d = (d - n * n.dot(d)) / len;
        if flip {
            -d
        } else {
            d
        }
    };
    let dr = |de: Vec3, dn: Vec3| 2.0 * ((de.dot(n) + e.dot(dn)) * n + e.dot(n) * dn) - de;
    (
        dr(de(dpdx), dn(&f.dweights_dx)),
        dr(de(dpdy), dn(&f.dweights_dy)),
    )
}

/// The unit normal of the triangle's plane (either orientation).
#[inline]
fn geometric_normal(v: [&ClipVertex; 3]) -> Vec3 {
    let (p0, p1, p2) = (
        v[0].get3(var::POS),
        v[1].get3(var::POS),
        v[2].get3(var::POS),
    );
    (p1 - p0).cross(p2 - p0).normalize_or_zero()
}

#[cfg(test)]
mod tests;
