//! One frame, end to end: vertex stage → clipping → setup → binning → per-tile visibility →
//! shading of each visible sample → box-filter resolve of the N×N samples of each pixel.
//!
//! Tiles are independent and each processes its triangles in submission order, so the image is
//! bit-identical whatever the number of threads.
//!
//! The rasterizer is one backend of the shading path: for each visible sample it builds a
//! [`crate::shading::SurfacePoint`] from its fragment ([`Fragment`]) and hands it to
//! [`crate::shading::shade`], answering shadow queries with its shadow maps ([`shadow`]).

use crate::mesh::adjacency::EdgeFaces;
use crate::raster::clip::ClipVolume;
use crate::raster::lines;
use crate::raster::setup::{DepthKey, Viewport};
use crate::raster::vertex::ClipVertex;
use crate::raster::vertex_pool::{VertexPool, Width};
use crate::raster::Cull;
use crate::raster::Interpolation;
use crate::scene::{DrawList, Material, PlacedCamera, ShadingModel};
use crate::shading::SurfaceNeeds;
use crate::{Error, Result};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

pub mod budget;
mod cull;
pub mod display;
mod fast;
mod fast_lit;
pub(crate) mod fragment;
mod pool;
pub(crate) mod rows;
mod settings;
mod setup;
pub mod shadow;
mod shadow_lanes;
mod tile;
pub(crate) mod vertex;
pub(crate) mod view;

pub use crate::output::Frame;
pub use crate::shading::maps::surface_derivatives;
pub use crate::shading::NormalMode;
pub use fragment::Fragment;
pub use settings::{
    Backend, RenderSettings, RenderStats, Visibility, MAX_DEPTH, MAX_ENV_SAMPLES, MAX_MEMORY,
    MAX_SAMPLES, MAX_SIDE, TILE,
};

pub(crate) use pool::{
    put_scratch, take_scratch, take_screen, vertex_pass, VertexRun, SHADOW_SCRATCH, VERTEX_SCRATCH,
};
use rows::{FramePixels, FrameRows};
pub(crate) use setup::{bin_triangles, setup_listed, setup_triangles, tile_rect};
use tile::{shade_tile, ShadeCtx};
use view::View;

/// Each instance's material as this frame shades it: the frame's overrides (shading model,
/// filter, maximum anisotropy, normal mode) applied once, here, rather than per sample. The
/// environment's glossy prefiltering is made here too when a material will read it, before
/// the frame's threads start.
pub(crate) fn resolve_materials(dl: &DrawList, s: &RenderSettings) -> Vec<Material> {
    let materials = resolve_each(dl, s);
    if materials.iter().any(|m| m.model == ShadingModel::Pbr) {
        crate::shading::pbr::split_sum();
    }
    if let Some(env) = &dl.environment {
        if materials.iter().any(|m| {
            m.model == ShadingModel::Pbr
                || (m.glossy_reflection && m.reflectivity != crate::math::Color::ZERO)
        }) {
            env.prepare_glossy();
        }
    }
    materials
}

fn resolve_each(dl: &DrawList, s: &RenderSettings) -> Vec<Material> {
    dl.instances
        .iter()
        .map(|inst| {
            let mut m = Material::clone(&inst.material);
            if let Some(model) = s.shading_override {
                m.model = model;
            }
            // Constant metalness and roughness under a Phong model: mapped once here, as
            // shading would per sample.
            if let (Some(mr), false) = (&m.metallic_roughness, m.model == ShadingModel::Pbr) {
                if mr.texture.is_none() {
                    let (c_r, c_p, p) = crate::scene::material::metallic_roughness_to_phong(
                        m.base_color.truncate(),
                        mr.metallic,
                        mr.roughness,
                    );
                    m.base_color = c_r.extend(m.base_color.w);
                    (m.specular, m.shininess, m.metal) = (c_p, p, false);
                    m.metallic_roughness = None;
                }
            }
            m.normals = Some(m.normals.unwrap_or(s.normals));
            m.for_each_binding_mut(|tb| {
                if let Some(filter) = s.filter_override {
                    tb.sampler.filter = filter;
                }
                if let Some(a) = s.max_aniso {
                    tb.sampler.max_aniso = a;
                }
            });
            m
        })
        .collect()
}

/// Every instance's triangles (corners in `pool`, from `offsets`) in painter's order for the
/// view: a BSP tree over them (its cuts' new vertices appended to `pool`, their attributes
/// interpolated along the cut edges, exact for attributes that vary linearly over a
/// triangle), read back to front from the eye.
fn painter_order(
    dl: &DrawList,
    visible: &[bool],
    kept: &[Option<cull::KeptClusters>],
    pool: &mut VertexPool,
    offsets: &[u32],
    view: &View,
) -> Result<Vec<([u32; 3], u32)>> {
    use crate::accel::bsp::{BspTree, Piece};
    let mut pieces = Vec::with_capacity(dl.triangle_count());
    for (k, inst) in dl.instances.iter().enumerate().filter(|(k, _)| visible[*k]) {
        let base = offsets[k];
        let keeps = |t: usize| kept[k].as_ref().is_none_or(|c| c.keeps(t));
        pieces.extend(
            inst.mesh
                .indices
                .iter()
                .enumerate()
                .filter(|(t, _)| keeps(*t))
                .map(|(_, t)| Piece {
                    v: t.map(|i| base + i),
                    tag: k as u32,
                }),
        );
    }
    let mut positions: Vec<crate::math::Vec3> = (0..pool.len()).map(|i| pool.position(i)).collect();
    let mut cuts = Vec::new();
    let bsp = BspTree::build(&pieces, &mut positions, &mut cuts)?;
    for c in &cuts {
        let v = ClipVertex::lerp(&pool.vertex(c.a as usize), &pool.vertex(c.b as usize), c.t);
        pool.push(&v);
    }
    let eye = (!view.orthographic).then_some(view.eye);
    Ok(bsp
        .back_to_front(eye, view.forward)
        .into_iter()
        .map(|p| (p.v, p.tag))
        .collect())
}

/// The attributes the shaders of `inst` read ([`Width::of_surface`]).
pub(crate) fn pool_width(inst: &crate::scene::Instance, needs: &SurfaceNeeds) -> Width {
    let m = &inst.mesh;
    let uvs = needs.uv[0] || needs.uv[1];
    Width::of_surface(
        m.colors.is_some(),
        needs.vertex_light,
        m.tangents.is_some(),
        uvs,
    )
}

/// Renders the draw list seen from `camera`. `progress(done, total)` is called as each tile
/// finishes, with the work done and in all counted in samples: for the rasterizer an estimate
/// of the samples' worth a tile costs (from its triangles and their boxes: `setup::tile_work`),
/// for the ray tracer its pixels times the samples per pixel. A rate, and an ETA, from these follow the
/// samples shaded rather than the count of tiles.
///
/// # Example
///
/// A sphere under one light, framed by the automatic camera, written as a PNG:
///
/// ```
/// use std::sync::Arc;
/// use tessera::math::{Mat4, Vec3};
/// use tessera::scene::{DrawList, Instance, Light, Material};
///
/// let mut draw = DrawList::default();
/// let sphere = tessera::mesh::generate::uv_sphere(1.0, 32, 16);
/// draw.instances.push(Instance::new(Arc::new(sphere), Arc::new(Material::default()), Mat4::IDENTITY));
/// draw.lights.push(Light::directional(Vec3::NEG_Z, Vec3::ONE, 1.0));
/// let settings = tessera::render::RenderSettings { width: 64, height: 48, ..Default::default() };
/// let camera = tessera::io::scene::auto_camera(&draw, 64.0 / 48.0);
/// let (frame, stats) = tessera::render::render(&draw, &camera, &settings, None)?;
/// assert_eq!((frame.width, frame.height), (64, 48));
/// assert!(stats.triangles > 0);
/// // The sphere covers the centre; the corner is the background.
/// assert_ne!(frame.pixel(32, 24), settings.background);
/// assert_eq!(frame.pixel(0, 0), settings.background);
/// # Ok::<(), tessera::Error>(())
/// ```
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
    let mut stats = with_threads(s.threads, || {
        render_inner(dl, camera, s, progress, FramePixels::Float(&mut pixels))
    })??;
    if !s.display.is_identity() {
        use rayon::prelude::*;
        pixels.par_iter_mut().for_each(|p| *p = s.display.apply(*p));
    }
    stats.non_finite_pixels = make_pixels_finite(&mut pixels);
    *frame = Frame {
        width: s.width,
        height: s.height,
        pixels,
    };
    Ok(stats)
}

/// The brightest value a non-finite channel is clamped to: the largest half float, so that
/// an EXR of either precision holds it.
const BRIGHTEST: f32 = 65504.0;

/// Sets NaN channels to 0 and infinite ones to ±[`BRIGHTEST`], so that every pixel of a float
/// frame is finite; returns the pixels changed. (An 8-bit frame is finite by construction.)
fn make_pixels_finite(pixels: &mut [crate::math::Color]) -> usize {
    use rayon::prelude::*;
    pixels
        .par_chunks_mut(4096)
        .map(|chunk| {
            let mut n = 0;
            for p in chunk.iter_mut().filter(|p| !p.is_finite()) {
                *p = crate::math::Vec3::from_array(p.to_array().map(|c| {
                    if c.is_nan() {
                        0.0
                    } else {
                        c.clamp(-BRIGHTEST, BRIGHTEST)
                    }
                }));
                n += 1;
            }
            n
        })
        .sum()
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
        render_inner(
            dl,
            camera,
            s,
            progress,
            FramePixels::Rgb8(&mut rgb, cs, s.display),
        )
    })?;
    *frame = crate::output::Rgb8Frame {
        width: s.width,
        height: s.height,
        color_space: cs,
        rgb,
    };
    stats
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
    if s.backend == Backend::Raytrace {
        budget::check(dl, s, &vec![true; dl.instances.len()], Width::All)?;
        return crate::raytrace::render_frame(dl, camera, s, progress, pixels);
    }
    let n = s.grid()?;
    let (sw, sh) = (s.width * n, s.height * n);
    let aspect = s.width as f32 / s.height as f32;
    let (view, view_proj) = View::of_frame(camera, s, n);
    let mut stats = RenderStats::default();

    // Vertex stage, into the calling thread's vertex buffer of the previous frame (its
    // memory reused: a large mesh's vertices are tens of megabytes, and fresh pages cost).
    let materials = resolve_materials(dl, s);
    let needs: Vec<SurfaceNeeds> = materials
        .iter()
        .map(|m| SurfaceNeeds::of(m, dl.environment.as_deref(), false))
        .collect();
    let mut offsets = Vec::with_capacity(dl.instances.len());
    // View-frustum culling (see `cull`): an instance whose box lies outside the frustum, or a
    // cluster of a visible instance's triangles whose box does, has no sample to give, so it
    // skips setup, and the vertices only it uses skip the vertex stage.
    // Each mesh's box is found once, however many instances draw it.
    let mut boxes: std::collections::HashMap<*const crate::mesh::Mesh, crate::math::Aabb> =
        Default::default();
    let sides: Vec<cull::Side> = dl
        .instances
        .iter()
        .map(|inst| {
            if !s.frustum_culling {
                return cull::Side::Inside;
            }
            let b = boxes
                .entry(std::sync::Arc::as_ptr(&inst.mesh))
                .or_insert_with(|| inst.mesh.bounds());
            cull::frustum_side(b, &(view_proj * inst.model))
        })
        .collect();
    let visible: Vec<bool> = sides.iter().map(|&v| v != cull::Side::Outside).collect();
    stats.culled_instances = visible.iter().filter(|v| !**v).count();
    // The pool keeps the attributes some visible instance's shaders read.
    let width = dl
        .instances
        .iter()
        .zip(&needs)
        .zip(&visible)
        .filter(|(_, v)| **v)
        .map(|((inst, needs), _)| pool_width(inst, needs))
        .max()
        .unwrap_or(Width::Surface);
    budget::check(dl, s, &visible, width)?;
    let mut pool = take_scratch(&VERTEX_SCRATCH, width);
    // Only an instance that straddles the frustum has clusters to cull: one wholly inside
    // keeps them all (a thumbnail's model, framed whole, never pays for their boxes).
    let kept: Vec<Option<cull::KeptClusters>> = dl
        .instances
        .iter()
        .zip(&sides)
        .map(|(inst, &side)| {
            let b = boxes.get(&std::sync::Arc::as_ptr(&inst.mesh))?;
            (side == cull::Side::Straddles)
                .then(|| cull::cull_clusters(&inst.mesh, &(view_proj * inst.model), b))
                .flatten()
        })
        .collect();
    stats.culled_clusters = kept.iter().flatten().map(|k| k.culled()).sum();

    // Shadow pass: one depth image per shadowed light, from the light.
    let shadow_maps = shadow::render_shadow_maps(dl, s.shadows.as_ref(), Some((camera, aspect)))?;
    let vp = Viewport {
        width: sw,
        height: sh,
        depth: DepthKey::for_view(view.orthographic),
    };
    // Guard band: 4096 samples beyond each side of the screen.
    let vol = ClipVolume {
        gx: (sw as f32 + 8192.0) / sw as f32,
        gy: (sh as f32 + 8192.0) / sh as f32,
    };
    // The pool's runs: each visible instance's vertices, or where clusters were culled the
    // ranges the kept ones use (placeholders between them).
    let mut runs: Vec<VertexRun> = Vec::new();
    let mut len = 0;
    for (k, inst) in dl.instances.iter().enumerate() {
        offsets.push(len as u32);
        if !visible[k] {
            continue;
        }
        let n = inst.mesh.positions.len();
        match &kept[k] {
            None => runs.push(VertexRun {
                instance: k,
                ids: 0..n,
                at: len,
            }),
            Some(kc) => runs.extend(kc.vertices.iter().map(|&(a, b)| VertexRun {
                instance: k,
                ids: a as usize..(b as usize).min(n),
                at: len + a as usize,
            })),
        }
        len += n;
    }
    // Each vertex's screen vertex beside it, for the setup of the z-buffer path.
    let mut screen = take_screen();
    let stage = |k: usize, i: usize| {
        let (inst, mat, gouraud) = (&dl.instances[k], &materials[k], needs[k].vertex_light);
        vertex::vertex_stage(
            inst, mat, i, &view_proj, &view, gouraud, &dl.lights, s.ambient,
        )
    };
    vertex_pass(&mut pool, &mut screen, &runs, len, stage, &vp, &vol);

    // Clipping and setup, in parallel chunks; clipped triangles bring new vertices.
    let perspective = s.interpolation == Interpolation::Perspective;
    let cull_back = s.cull == Cull::Back;
    let tris = match s.visibility {
        Visibility::Zbuffer => setup_triangles(
            &dl.instances,
            &visible,
            &kept,
            &mut pool,
            screen,
            &offsets,
            &vp,
            &vol,
            perspective,
            cull_back,
            &mut stats,
        )?,
        Visibility::Bsp => {
            let list = painter_order(dl, &visible, &kept, &mut pool, &offsets, &view)?;
            stats.triangles += dl.triangle_count();
            setup_listed(
                &list,
                &mut pool,
                screen,
                &vp,
                &vol,
                perspective,
                cull_back,
                &mut stats,
            )?
        }
    };

    // Binning into tiles of TILE×TILE pixels.
    let ts = (TILE * n) as i32;
    let tiles_x = s.width.div_ceil(TILE) as usize;
    let tiles_y = s.height.div_ceil(TILE) as usize;
    let bins = bin_triangles(&tris, ts, tiles_x, tiles_y);

    // Lines (§10.3.1): feature edges → clipped sample-space segments, binned like triangles.
    let mut segments: Vec<lines::Segment> = Vec::new();
    let mut line_bins: Vec<Vec<u32>> = vec![Vec::new(); tiles_x * tiles_y];
    for &(a, b, color) in &dl.lines {
        if let Some(mut seg) = lines::project(a, b, &view_proj, &vol, &vp) {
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
                if let Some(mut seg) = lines::project(a, b, &view_proj, &vol, &vp) {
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
        shadows: shadow::ShadowMaps(&shadow_maps),
        materials: &materials,
        fast: dl
            .instances
            .iter()
            .zip(&materials)
            .map(|(inst, mat)| {
                s.run_shaders
                    .then(|| fast::RunShader::for_instance(inst, mat, dl))
                    .flatten()
            })
            .collect(),
        needs,
    };
    // Each tile's estimated cost, for progress reports only.
    let work = match progress {
        Some(_) => setup::tile_work(&tris, &bins, tiles_x, ts, (sw, sh)),
        None => Vec::new(),
    };
    let total: usize = work.iter().sum();
    let done = AtomicUsize::new(0);
    // Each tile gets its own rows of the frame (disjoint slices) to write its pixels into.
    let mut frame_rows = FrameRows::of_frame(pixels, s.width as usize, s.height as usize);
    let (shaded, texels) = frame_rows
        .tiles(bins.len())
        .into_par_iter()
        .enumerate()
        .map(|(ti, mut rows)| {
            let r = tile_rect(ti, tiles_x, ts, (sw, sh));
            let (shaded, texels) = shade_tile(&ctx, r, &bins[ti], &line_bins[ti], n, &mut rows);
            if let Some(p) = progress {
                p(
                    done.fetch_add(work[ti], Ordering::Relaxed) + work[ti],
                    total,
                );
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

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_limits;
#[cfg(test)]
mod tests_run_shaders;
