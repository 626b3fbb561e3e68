//! `tessera bench`: times a scene's frames.

use crate::Ctx;
use anyhow::{bail, Result};
use clap::Args;
use std::path::PathBuf;
use std::time::Instant;
use tessera::io::scene::{load_scene_file, scene_from_model};
use tessera::texture::Filter;

#[derive(Args)]
pub(crate) struct BenchArgs {
    /// A scene file (.toml) or a model.
    scene: PathBuf,
    /// Filter for every texture, as `render --filter` (`aniso`: anisotropic, at most 16×)
    /// [default: each texture's own].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(Filter))]
    filter: Option<Filter>,
    /// Timed frames.
    #[arg(long, default_value_t = 10)]
    frames: usize,
    /// Untimed frames first.
    #[arg(long, default_value_t = 3)]
    warmup: usize,
    /// Worker threads [default: one per core].
    #[arg(long, value_parser = crate::args::threads)]
    threads: Option<usize>,
    /// Write the last frame here (.png or .exr).
    #[arg(short, long, value_parser = crate::args::image_output)]
    pub(crate) output: Option<PathBuf>,
    /// Time frames rendered to 32-bit float RGB (as for EXR output) rather than to the 8-bit
    /// image a PNG (or a GL framebuffer) holds. Implied by an `.exr` output.
    #[arg(long)]
    float: bool,
    /// Print one JSON object (median_ms, min_ms, max_ms, mean_ms, frames, setup_ms, target, …).
    #[arg(long)]
    json: bool,
}

pub(crate) fn bench(args: BenchArgs, ctx: &Ctx) -> Result<()> {
    use tessera::texture::Filter;
    if args.frames == 0 {
        bail!("--frames must be at least 1");
    }
    let float = match &args.output {
        Some(o) => {
            args.float || tessera::output::Format::from_path(o)? == tessera::output::Format::Exr
        }
        None => args.float,
    };
    let limits = ctx.limits;
    let t0 = Instant::now();
    let mut scene = if args
        .scene
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"))
    {
        load_scene_file(&args.scene, &limits)?
    } else {
        scene_from_model(
            &args.scene,
            tessera::render::RenderSettings::default(),
            &limits,
            false,
        )?
    };
    let setup_ms = t0.elapsed().as_secs_f64() * 1e3;
    let s = &mut scene.settings;
    if let Some(f) = args.filter {
        s.filter_override = Some(f);
        if f == Filter::Anisotropic {
            s.max_aniso = Some(16.0);
        }
    }
    s.threads = None;
    s.max_samples = ctx.max_samples;
    let settings = scene.settings.clone();
    let cs = scene.color_space;
    let (times, last, last8) = tessera::render::with_threads(args.threads, || {
        let mut times = Vec::with_capacity(args.frames);
        // One framebuffer redrawn every frame, as a viewer (and the peer's GL framebuffer) is.
        let mut frame = tessera::render::Frame::default();
        let mut frame8 = tessera::output::Rgb8Frame::default();
        for k in 0..args.warmup + args.frames {
            let t = Instant::now();
            if float {
                tessera::render::render_into(
                    &scene.draw,
                    &scene.camera,
                    &settings,
                    None,
                    &mut frame,
                )?;
            } else {
                tessera::render::render_rgb8_into(
                    &scene.draw,
                    &scene.camera,
                    &settings,
                    cs,
                    None,
                    &mut frame8,
                )?;
            }
            let ms = t.elapsed().as_secs_f64() * 1e3;
            if k >= args.warmup {
                times.push(ms);
            }
        }
        Ok::<_, tessera::Error>((times, frame, frame8))
    })??;
    let target = if float { "float" } else { "rgb8" };
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    let median = if n % 2 == 1 {
        sorted[n / 2]
    } else {
        (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0
    };
    let mean = sorted.iter().sum::<f64>() / n as f64;
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let filter = args.filter.map_or("scene", Filter::name);
    if args.json {
        // Milliseconds to the microsecond, as measured.
        let ms = |t: f64| (t * 1e3).round() / 1e3;
        let j = serde_json::json!({
            "path": args.scene.display().to_string(),
            "scene": args.scene.display().to_string(),
            "filter": filter,
            "width": settings.width,
            "height": settings.height,
            "spp": settings.spp,
            "threads": threads,
            "frames": n,
            "warmup": args.warmup,
            "setup_ms": ms(setup_ms),
            "target": target,
            "min_ms": ms(sorted[0]),
            "median_ms": ms(median),
            "mean_ms": ms(mean),
            "max_ms": ms(sorted[n - 1]),
            "frame_ms": times.iter().map(|&t| ms(t)).collect::<Vec<_>>(),
        });
        println!("{j}");
    } else {
        println!(
            "{}: {}×{}, {} spp, filter {filter}, {threads} threads, {target} frame: setup {setup_ms:.1} ms; {n} frames after {} warm-up: min {:.2} ms, median {median:.2} ms, max {:.2} ms",
            args.scene.display(),
            settings.width,
            settings.height,
            settings.spp,
            args.warmup,
            sorted[0],
            sorted[n - 1]
        );
    }
    if let Some(o) = &args.output {
        if float {
            tessera::output::write_frame_with(&last, o, scene.color_space, ctx.clobber)?;
        } else {
            tessera::output::write_rgb8_with(&last8, o, ctx.clobber)?;
        }
    }
    Ok(())
}
