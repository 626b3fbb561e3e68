//! The ray-tracing backend: one ray per sample from the camera through a BVH of the scene's
//! triangles (chapter 12), the hit's surface point filled from its ray differentials and
//! shaded by the same code as the rasterizer's samples ([`crate::shading::shade`]), shadows
//! by shadow rays, mirror reflections by recursive rays, and the environment for rays that
//! leave the scene (§11.4.5).
//!
//! Antialiasing by stratified supersampling: with N² samples a pixel, one sample in each cell
//! of its N×N grid, at a place in the cell drawn from a hash of the seed and the sample's
//! position (one sample: the pixel centre), box-filtered as the rasterizer resolves its grid.
//! Tiles are traced in parallel and each sample depends only on its position, so the image is
//! the same for any number of threads.
//!
//! Environment light: by default the SH irradiance the rasterizer uses; with
//! [`RenderSettings::env_samples`] above 0, Monte Carlo integration with shadow rays
//! (the `environment` module), so the scene's own shadowing of the sky is seen.
//!
//! Not yet in this backend: lines (silhouettes, creases; the rasterizer draws them), face
//! culling and screen-space (affine) interpolation, which are the rasterizer's own.

pub mod aov;
pub mod cache;
pub mod camera;
mod environment;
pub mod primary;
pub(crate) mod scene;
mod trace;

use crate::math::{Color, Vec3};
use crate::render::rows::{FramePixels, FrameRows, TileRows};
use crate::render::view::View;
use crate::render::{RenderSettings, RenderStats, TILE};
use crate::scene::{DrawList, PlacedCamera};
use crate::{Error, Result};
use rayon::prelude::*;
use scene::TraceScene;
use std::sync::atomic::{AtomicUsize, Ordering};

pub use camera::RayDiff;

/// The place of sample (sx, sy) in its cell of the sample grid, in [0, 1)²: a hash of the
/// seed and the sample's coordinates (SplitMix64's finaliser), or the centre with one sample
/// a pixel.
#[inline]
fn jitter(seed: u64, sx: u32, sy: u32, n: u32) -> (f32, f32) {
    if n == 1 {
        return (0.5, 0.5);
    }
    let mut z = seed ^ ((sx as u64) << 32 | sy as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    let unit = |bits: u64| (bits >> 40) as f32 / (1u64 << 24) as f32;
    (unit(z), unit(z << 24))
}

/// Renders the frame by ray tracing into `pixels` (the entry point is
/// [`crate::render::render`] with [`crate::render::Backend::Raytrace`]).
pub(crate) fn render_frame(
    dl: &DrawList,
    camera: &PlacedCamera,
    s: &RenderSettings,
    progress: Option<&(dyn Fn(usize, usize) + Sync)>,
    pixels: FramePixels,
) -> Result<RenderStats> {
    if s.lines.any() || !dl.lines.is_empty() {
        return Err(Error::Parameter(
            "lines (silhouettes, creases, boundaries, wireframe, scene lines) are drawn by the \
             rasterizer only: render them with the raster backend"
                .into(),
        ));
    }
    let n = s.grid()?;
    let (view, _) = View::of_frame(camera, s, n);
    let scene = TraceScene::new(dl, s, view)?;
    let tiles_x = s.width.div_ceil(TILE) as usize;
    let tiles_y = s.height.div_ceil(TILE) as usize;
    let tiles = tiles_x * tiles_y;
    // Progress in samples: each tile's pixels times the samples per pixel.
    let work = |ti: usize| {
        let (tx, ty) = ((ti % tiles_x) as u32, (ti / tiles_x) as u32);
        let w = (s.width - tx * TILE).min(TILE) as usize;
        let h = (s.height - ty * TILE).min(TILE) as usize;
        w * h * (n * n) as usize
    };
    let total = s.width as usize * s.height as usize * (n * n) as usize;
    let done = AtomicUsize::new(0);
    let mut frame_rows = FrameRows::of_frame(pixels, s.width as usize, s.height as usize);
    let texels: u64 = frame_rows
        .tiles(tiles)
        .into_par_iter()
        .enumerate()
        .map(|(ti, mut rows)| {
            let texels = trace_tile(&scene, ti, tiles_x, n, &mut rows);
            if let Some(p) = progress {
                p(
                    done.fetch_add(work(ti), Ordering::Relaxed) + work(ti),
                    total,
                );
            }
            texels
        })
        .sum();
    let triangles = dl.instances.iter().map(|i| i.mesh.indices.len()).sum();
    let samples = s.width as usize * s.height as usize * (n * n) as usize;
    Ok(RenderStats {
        triangles,
        samples_shaded: samples,
        texels_read: texels,
        ..Default::default()
    })
}

/// Traces the samples of tile `ti` into its rows, resolving each pixel's N×N samples with the
/// box filter (summed row by row, as the rasterizer does).
fn trace_tile(scene: &TraceScene, ti: usize, tiles_x: usize, n: u32, out: &mut TileRows) -> u64 {
    let s = scene.s;
    let (px0, py0) = ((ti % tiles_x) as u32 * TILE, (ti / tiles_x) as u32 * TILE);
    let (px1, py1) = ((px0 + TILE).min(s.width), (py0 + TILE).min(s.height));
    let inv = 1.0 / (n * n) as f32;
    let mut texels = 0u64;
    let mut line = vec![Color::ZERO; (px1 - px0) as usize];
    for py in py0..py1 {
        for (o, px) in line.iter_mut().zip(px0..px1) {
            let mut sum = Vec3::ZERO;
            for j in 0..n {
                for i in 0..n {
                    let (sx, sy) = (px * n + i, py * n + j);
                    let (jx, jy) = jitter(s.seed, sx, sy, n);
                    let rd = scene.view.camera_ray(sx as f32 + jx, sy as f32 + jy);
                    let key = s.seed ^ ((sx as u64) << 32 | sy as u64);
                    let c = scene.radiance(&rd, 0, key, &mut texels);
                    if n == 1 {
                        sum = c;
                    } else {
                        sum += c;
                    }
                }
            }
            *o = if n == 1 { sum } else { sum * inv };
        }
        out.put_row((py - py0) as usize, &line);
    }
    texels
}

#[cfg(test)]
mod tests;
