//! `tessera render`: a scene file or a model (or the built-in demo) to an image.

use crate::render_out::{numbered, write_with_aovs};
use crate::scene_args::{merged_controls, prepare, SceneArgs};
use crate::{args, display, Ctx};
use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::time::Instant;
use tessera::math::Vec3;
use tessera::raytrace::aov::Aov;

#[derive(Args)]
pub(crate) struct RenderArgs {
    #[command(flatten)]
    pub(crate) scene: SceneArgs,
    /// Output image: .png (8-bit, sRGB unless the scene says linear), .jpg (the same, lossy)
    /// or .exr (32-bit float, linear). Written to a temporary file and renamed, so it is never left half-written.
    #[arg(short, long, default_value = "out.png", value_parser = args::image_output)]
    pub(crate) output: PathBuf,
    /// Output variables besides the colour, comma-separated: depth (distance along the view
    /// axis, +inf where no surface is), normal, position, uv, instance, material, coverage.
    /// In an EXR output they are extra channels (Z, N.X N.Y N.Z, P.X P.Y P.Z, uv.U uv.V,
    /// id.instance, id.material, A); beside a PNG or JPEG, files STEM.depth.exr, ….
    #[arg(long, value_name = "LIST", value_parser = args::aovs)]
    aov: Option<args::AovList>,
    /// JPEG quality, 1 (smallest file) to 100 (best) [default: 92].
    #[arg(long, value_name = "Q", value_parser = clap::value_parser!(u8).range(1..=100))]
    quality: Option<u8>,
    /// Alpha where no surface is: a PNG with an alpha channel (0 where nothing is drawn, the
    /// pixel's coverage at edges) or an EXR with A; the background is not drawn.
    #[arg(long)]
    transparent: bool,
    /// Write N views around the target instead of one: OUT's stem with _000 … _{N−1}
    /// before the extension, the azimuth stepped by 360°/N from --azimuth (or the default
    /// view's), every view at one distance.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=3600), conflicts_with_all = ["camera", "eye"])]
    turntable: Option<u32>,
    /// No progress bar, warnings or summary on stderr.
    #[arg(short, long)]
    quiet: bool,
}

/// The output being rendered and written, if any (an interrupt then removes its temporary
/// file and says it was not written; one already in place has nothing to undo).
static CURRENT: std::sync::Mutex<Option<PathBuf>> = std::sync::Mutex::new(None);

pub(crate) fn render(args: RenderArgs, ctx: &Ctx) -> Result<()> {
    // Check the output name before doing any work.
    let format = tessera::output::Format::from_path(&args.output)?;
    if args.transparent && format == tessera::output::Format::Jpeg {
        clap::Error::raw(
            clap::error::ErrorKind::ArgumentConflict,
            "--transparent needs a PNG or EXR output: JPEG has no alpha channel\n",
        )
        .exit();
    }
    let t0 = Instant::now();
    let mut scene = prepare(&args.scene, ctx, args.quiet, true)?;
    let load_time = t0.elapsed();
    // The file's output keys, under the command line's options.
    let want = &scene.output;
    let transparent = args.transparent || want.transparent;
    if transparent && format == tessera::output::Format::Jpeg {
        bail!(
            "{}: render.transparent needs a PNG or EXR output: JPEG has no alpha channel",
            display(
                args.scene
                    .input
                    .as_deref()
                    .unwrap_or(std::path::Path::new("scene"))
            )
        );
    }
    let turntable = args.turntable.or(want.turntable);
    let aovs: Vec<Aov> = args.aov.clone().map_or_else(|| want.aovs.clone(), |l| l.0);
    let quality = args
        .quality
        .or(want.quality)
        .unwrap_or(tessera::output::JPEG_QUALITY);
    let guided = want.grid || want.axes;

    // The views: one, or a turntable's (each with the default lights remade for it, when the
    // scene's lights are the default ones).
    let views: Vec<(tessera::scene::PlacedCamera, PathBuf)> = match turntable {
        None => vec![(scene.camera.clone(), args.output.clone())],
        Some(n) => {
            let aspect = scene.settings.width as f32 / scene.settings.height as f32;
            let cams = tessera::io::scene::turntable(
                &scene.draw,
                aspect,
                &merged_controls(&scene.controls, &args.scene),
                n,
            )
            .map_err(|e| anyhow::anyhow!("--turntable: {e}"))?;
            cams.into_iter()
                .enumerate()
                .map(|(k, c)| (c, numbered(&args.output, k, n)))
                .collect()
        }
    };
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new(0);
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} rendering [{bar:30}] {percent:>3}% {elapsed} elapsed, about {eta} left",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b
    };
    // Ctrl-C (or SIGTERM) during the render or the write: clear the bar, remove the temporary
    // file of the output being made, and say once that it was not written.
    {
        let bar = bar.clone();
        let handler = move || {
            bar.finish_and_clear();
            let current = CURRENT.lock().ok().and_then(|c| c.clone());
            if let Some(out) = current {
                let _ = std::fs::remove_file(tessera::output::temp_path(&out));
                eprintln!("interrupted; {} not written", out.display());
            }
            std::process::exit(130);
        };
        // Only the first render of a process can install it (the CLI renders once).
        let _ = ctrlc::set_handler(handler);
    }
    if transparent {
        // Rendered over black, so that a pixel holds coverage × colour (see write_rgba8_with).
        scene.settings.background = Vec3::ZERO;
        if let Some(env) = &scene.draw.environment {
            let mut e = (**env).clone();
            e.background = false;
            scene.draw.environment = Some(std::sync::Arc::new(e));
        }
    }
    let count = views.len();
    for (k, (camera, output)) in views.into_iter().enumerate() {
        if let Ok(mut c) = CURRENT.lock() {
            *c = Some(output.clone());
        }
        // Guides were added after the camera was fitted to the model: take them in too.
        let mut camera = camera;
        if guided {
            let ends = scene.draw.lines.iter().flat_map(|&(a, b, _)| [a, b]);
            tessera::scene::guides::fit_depth_range(&mut camera, ends);
        }
        if turntable.is_some() && scene.default_lights {
            scene.draw.lights = tessera::io::scene::default_lights(&camera);
        }
        // Progress in samples' worth (see `tessera::render::render`), so the ETA follows the
        // work; over a turntable, each view counts as one share of the whole.
        let progress = |done: usize, total: usize| {
            bar.set_length((total * count) as u64);
            bar.set_position((k * total + done) as u64);
        };
        let t1 = Instant::now();
        let format = tessera::output::Format::from_path(&output)?;
        // PNG and JPEG get their bytes straight from the tiles; EXR keeps the float frame, and
        // so do alpha and AOVs, which are written beside it.
        let stats = if transparent || !aovs.is_empty() {
            let (frame, stats) =
                tessera::render::render(&scene.draw, &camera, &scene.settings, Some(&progress))?;
            let mut wanted = aovs.clone();
            if transparent && !wanted.contains(&Aov::Coverage) {
                wanted.push(Aov::Coverage);
            }
            let image = tessera::raytrace::aov::render_aovs(
                &scene.draw,
                &camera,
                &scene.settings,
                &wanted,
            )?;
            if k + 1 == count {
                bar.finish_and_clear();
            }
            write_with_aovs(
                quality,
                &frame,
                &image,
                &aovs,
                transparent,
                &output,
                format,
                scene.color_space,
                ctx,
            )?;
            stats
        } else if format.is_8bit() {
            let mut f8 = tessera::output::Rgb8Frame::default();
            let stats = tessera::render::render_rgb8_into(
                &scene.draw,
                &camera,
                &scene.settings,
                scene.color_space,
                Some(&progress),
                &mut f8,
            )?;
            if k + 1 == count {
                bar.finish_and_clear();
            }
            tessera::output::write_rgb8_quality(&f8, &output, ctx.clobber, quality)
                .context("cannot write")?;
            stats
        } else {
            let (frame, stats) =
                tessera::render::render(&scene.draw, &camera, &scene.settings, Some(&progress))?;
            if k + 1 == count {
                bar.finish_and_clear();
            }
            tessera::output::write_frame_quality(
                &frame,
                &output,
                scene.color_space,
                ctx.clobber,
                quality,
            )
            .context("cannot write")?;
            stats
        };
        if let Ok(mut c) = CURRENT.lock() {
            *c = None;
        }
        let render_time = t1.elapsed();
        if !args.quiet {
            if stats.non_finite_pixels > 0 {
                eprintln!(
                    "warning: {} pixels came out NaN or infinite (a value too large for f32 along the way): NaN set to 0, infinities to ±65504",
                    stats.non_finite_pixels
                );
            }
            if stats.non_finite > 0 {
                eprintln!(
                    "warning: skipped {} triangles with non-finite vertices",
                    stats.non_finite
                );
            }
            bar.suspend(|| {
                eprintln!(
                    "wrote {} ({}×{}, {} spp, {} triangles, {} clipped): load {:.1} ms, render {:.1} ms",
                    display(&output),
                    scene.settings.width,
                    scene.settings.height,
                    scene.settings.spp,
                    stats.triangles,
                    stats.clipped,
                    load_time.as_secs_f64() * 1e3,
                    render_time.as_secs_f64() * 1e3
                )
            });
        }
    }
    Ok(())
}
