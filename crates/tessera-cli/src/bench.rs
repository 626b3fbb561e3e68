//! `tessera bench`: times a scene's frames.

use crate::Ctx;
use anyhow::{bail, Context, Result};
use clap::Args;
use std::path::PathBuf;
use std::time::Instant;
use tessera::io::scene::{load_scene_file, scene_from_model};
use tessera::render::Backend;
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
    /// Print one JSON object (median_ms, min_ms, max_ms, mean_ms, frames, setup_ms, target,
    /// triangles, rasterized, culled_instances, culled_clusters, texel_reads: "gather" or
    /// "loads" as this CPU was measured or TESSERA_GATHER=1/0 asked, isa: "baseline" or
    /// "avx512" as this CPU has or TESSERA_ISA asked, …; with --rays, build_ms, rays, hits
    /// and rays_per_s).
    #[arg(long)]
    json: bool,
    /// Renderer, as `render --backend` [default: raster].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(Backend))]
    backend: Option<Backend>,
    /// The ray tracer's spatial structure, as `render --accel` [default: bvh].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(tessera::accel::AccelKind))]
    accel: Option<tessera::accel::AccelKind>,
    /// With `--backend raytrace`: time only `primary` rays (one through each pixel centre,
    /// closest hit, no shading) and report the BVH's build time and rays per second.
    #[arg(long, value_parser = ["primary"])]
    rays: Option<String>,
    /// With --rays: also write the rays and the scene's triangles to this folder as NumPy
    /// files (rays.npy: N×8 float32 origin, direction, tmin, tmax; triangles.npy: M×3×3
    /// float32 world-space corners), to trace the same rays with another ray tracer.
    #[arg(long, value_name = "DIR", requires = "rays")]
    rays_out: Option<PathBuf>,
    /// Draw every instance and triangle, without view-frustum culling (the same image), to
    /// measure what the culling saves.
    #[arg(long)]
    no_culling: bool,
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
    s.max_memory = ctx.max_memory;
    if let Some(b) = args.backend {
        s.backend = b;
    }
    if let Some(a) = args.accel {
        s.accel = a;
    }
    s.frustum_culling = !args.no_culling;
    if args.rays.is_some() {
        if s.backend != Backend::Raytrace {
            bail!("--rays needs --backend raytrace");
        }
        return bench_rays(&args, &scene, setup_ms);
    }
    let settings = scene.settings.clone();
    let cs = scene.color_space;
    let (times, last, last8, stats) = tessera::render::with_threads(args.threads, || {
        let mut times = Vec::with_capacity(args.frames);
        // One framebuffer redrawn every frame, as a viewer (and the peer's GL framebuffer) is.
        let mut frame = tessera::render::Frame::default();
        let mut frame8 = tessera::output::Rgb8Frame::default();
        let mut stats = tessera::render::RenderStats::default();
        for k in 0..args.warmup + args.frames {
            let t = Instant::now();
            stats = if float {
                tessera::render::render_into(
                    &scene.draw,
                    &scene.camera,
                    &settings,
                    None,
                    &mut frame,
                )?
            } else {
                tessera::render::render_rgb8_into(
                    &scene.draw,
                    &scene.camera,
                    &settings,
                    cs,
                    None,
                    &mut frame8,
                )?
            };
            let ms = t.elapsed().as_secs_f64() * 1e3;
            if k >= args.warmup {
                times.push(ms);
            }
        }
        Ok::<_, tessera::Error>((times, frame, frame8, stats))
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
            "triangles": stats.triangles,
            "rasterized": stats.rasterized,
            "culled_instances": stats.culled_instances,
            "culled_clusters": stats.culled_clusters,
            // How this process reads texels (chosen at start-up, `TESSERA_GATHER`).
            "texel_reads": if tessera::texture::lanes::hardware_gather() { "gather" } else { "loads" },
            // Which compiled copy of the hot loops ran (`TESSERA_ISA`, else this CPU's best).
            "isa": tessera::isa::current().name(),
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

/// `--rays primary`: the spatial structure's build time and the closest-hit throughput of one
/// camera ray per pixel, both on the chosen number of threads.
fn bench_rays(
    args: &BenchArgs,
    scene: &tessera::io::scene::SceneDescription,
    setup_ms: f64,
) -> Result<()> {
    use tessera::raytrace::primary;
    let s = &scene.settings;
    let (build_ms, accel, rays, hits, times) =
        tessera::render::with_threads(args.threads, || {
            let tris = primary::world_triangles(&scene.draw);
            let t = Instant::now();
            let accel = tessera::accel::build(s.accel, &tris)?;
            let build_ms = t.elapsed().as_secs_f64() * 1e3;
            let rays = primary::camera_rays(&scene.camera, s);
            let mut hits = 0;
            let mut times = Vec::with_capacity(args.frames);
            for k in 0..args.warmup + args.frames {
                let t = Instant::now();
                hits = primary::trace_closest(accel.as_ref(), &rays);
                if k >= args.warmup {
                    times.push(t.elapsed().as_secs_f64());
                }
            }
            if let Some(dir) = &args.rays_out {
                write_rays(dir, &rays, &tris)?;
            }
            Ok::<_, anyhow::Error>((build_ms, accel, rays, hits, times))
        })??;
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let rays_per_s = rays.len() as f64 / median;
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let ms = |t: f64| (t * 1e3).round() / 1e3;
    if args.json {
        let j = serde_json::json!({
            "path": args.scene.display().to_string(),
            "backend": "raytrace",
            "rays_kind": "primary",
            "width": s.width,
            "height": s.height,
            "threads": threads,
            "triangles": scene.draw.triangle_count(),
            "setup_ms": ms(setup_ms),
            "accel": s.accel.name(),
            "build_ms": ms(build_ms),
            "accel_bytes": accel.memory_bytes(),
            "rays": rays.len(),
            "hits": hits,
            "frames": times.len(),
            "median_ms": ms(median * 1e3),
            "rays_per_s": rays_per_s.round(),
        });
        println!("{j}");
    } else {
        println!(
            "{}: {} triangles, {} built in {build_ms:.1} ms ({:.1} MB); {} primary rays ({}×{}), {hits} hits, {threads} threads: median {:.2} ms, {:.2} M rays/s",
            args.scene.display(),
            scene.draw.triangle_count(),
            s.accel,
            accel.memory_bytes() as f64 / 1e6,
            rays.len(),
            s.width,
            s.height,
            median * 1e3,
            rays_per_s / 1e6
        );
    }
    Ok(())
}

/// Writes `rays.npy` (N×8 float32) and `triangles.npy` (M×3×3 float32) into `dir`.
fn write_rays(
    dir: &std::path::Path,
    rays: &[tessera::accel::Ray],
    tris: &[[tessera::math::Vec3; 3]],
) -> Result<()> {
    std::fs::create_dir_all(dir)?;
    let r: Vec<f32> = rays
        .iter()
        .flat_map(|r| {
            [
                r.origin.x, r.origin.y, r.origin.z, r.dir.x, r.dir.y, r.dir.z, r.tmin, r.tmax,
            ]
        })
        .collect();
    write_npy(&dir.join("rays.npy"), &[rays.len(), 8], &r)?;
    let t: Vec<f32> = tris
        .iter()
        .flat_map(|t| t.iter().flat_map(|p| p.to_array()))
        .collect();
    write_npy(&dir.join("triangles.npy"), &[tris.len(), 3, 3], &t)
}

/// A little-endian float32 array in NumPy's .npy format (version 1.0).
fn write_npy(path: &std::path::Path, shape: &[usize], data: &[f32]) -> Result<()> {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let mut header = format!(
        "{{'descr': '<f4', 'fortran_order': False, 'shape': ({},), }}",
        dims.join(", ")
    );
    // Magic, version and length take 10 bytes; the header pads to a multiple of 64 with a newline.
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut bytes = Vec::with_capacity(10 + header.len() + data.len() * 4);
    bytes.extend_from_slice(b"\x93NUMPY\x01\x00");
    bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
    bytes.extend_from_slice(header.as_bytes());
    for v in data {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    std::fs::write(path, bytes).with_context(|| format!("cannot write {}", path.display()))
}
