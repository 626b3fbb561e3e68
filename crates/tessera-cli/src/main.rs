//! `tessera`: the command-line front end. Thin: each subcommand is a few calls into the library.

use anyhow::{bail, Context, Result};
use clap::builder::TypedValueParser;
use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;
use tessera::io::Limits;
use tessera::output::{Clobber, ColorSpace};
use tessera::raster::{Cull, Interpolation};
use tessera::render::NormalMode;

/// A clap value parser for one of tessera's modes: the canonical names listed in `--help`,
/// the aliases accepted too, and the words parsed by the library's own parser.
macro_rules! mode_parser {
    ($mode:ty) => {
        clap::builder::PossibleValuesParser::new(<$mode>::NAMES.iter().zip(<$mode>::ALIASES).map(
            |(name, aliases)| {
                clap::builder::PossibleValue::new(*name).aliases(aliases.iter().copied())
            },
        ))
        .try_map(|word| word.parse::<$mode>())
    };
}
use tessera::io::scene::{load_scene_file, scene_from_model, SceneDescription};
use tessera::scene::ShadingModel;
use tessera::texture::Filter;

#[derive(Parser)]
#[command(
    name = "tessera",
    version,
    about = "A CPU renderer: shading, texture mapping and mesh data structures",
    long_about = "A CPU renderer: shading, texture mapping and mesh data structures.\n\n\
        Reads glTF 2.0 (.gltf, .glb), OBJ/MTL, PLY, OFF and STL models, or a TOML scene file, \
        and writes PNG (8-bit sRGB) or OpenEXR (float) images.\n\n\
        Exit status: 0 on success, 1 when an input or output file is bad, 2 on a usage error."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    #[command(flatten)]
    global: GlobalArgs,
}

/// Safety options shared by every subcommand (issue: hostile input).
#[derive(Args)]
struct GlobalArgs {
    /// Let references inside model files (glTF uris, OBJ mtllib, MTL maps) be absolute paths,
    /// URIs or `..` paths that leave the model's folder. Off by default: a model from
    /// elsewhere cannot make tessera read files outside its own folder.
    #[arg(long, global = true)]
    allow_outside_paths: bool,
    /// Refuse to overwrite an existing output file (checked before any work is done, and again,
    /// atomically, when the file is put in place).
    #[arg(long, global = true)]
    no_clobber: bool,
    /// Largest image (texture) side a file may declare, in pixels [default: 16384].
    #[arg(long, global = true, value_name = "PIXELS")]
    max_image_side: Option<u32>,
    /// Largest decoded image, in bytes of float RGBA texels (16 per texel) [default: 1 GiB,
    /// 8192×8192].
    #[arg(long, global = true, value_name = "BYTES")]
    max_image_bytes: Option<u64>,
    /// Most vertices or triangles one mesh of a file may have [default: 2^28].
    #[arg(long, global = true, value_name = "N")]
    max_elements: Option<u64>,
    /// Most samples (width × height × spp) an output image may have [default: 2^28].
    #[arg(long, global = true, value_name = "N")]
    max_samples: Option<u64>,
}

/// What every subcommand takes from [`GlobalArgs`].
struct Ctx {
    limits: Limits,
    clobber: Clobber,
    max_samples: u64,
}

impl GlobalArgs {
    fn ctx(&self) -> Ctx {
        let d = Limits::default();
        Ctx {
            limits: Limits {
                max_image_side: self.max_image_side.unwrap_or(d.max_image_side),
                max_image_bytes: self.max_image_bytes.unwrap_or(d.max_image_bytes),
                max_elements: self.max_elements.unwrap_or(d.max_elements),
                allow_outside_paths: self.allow_outside_paths,
            },
            clobber: if self.no_clobber {
                Clobber::Refuse
            } else {
                Clobber::Replace
            },
            max_samples: self.max_samples.unwrap_or(tessera::render::MAX_SAMPLES),
        }
    }

    /// With --no-clobber, refuses an existing output (if there is one) before any work is done.
    fn check_output(&self, path: Option<&Path>) -> Result<()> {
        match path {
            Some(p) if self.no_clobber => Ok(tessera::output::refuse_existing(p)?),
            _ => Ok(()),
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file or a model to an image (with no input: the built-in demo scene).
    Render(RenderArgs),
    /// Reproduce one of the text's figures and measure it.
    Figure(FigureArgs),
    /// Draw a model's texture layout (its triangles in texture space over its texture) and
    /// report the layout's quality: overlaps, flips, area and shape distortion, seams.
    UvLayout(UvLayoutArgs),
    /// Report a mesh's topology (§12.1.1): counts, manifoldness, orientation, components,
    /// boundary loops, Euler characteristic and genus, with the definitions in the docs.
    Check(CheckArgs),
    /// Repair a mesh (remove degenerate and duplicate triangles, orient consistently and
    /// outward) and write it as OBJ or PLY.
    Repair(RepairArgs),
    /// Time a scene's frames: loading, texture decoding and mipmaps once (reported as setup),
    /// then warm-up frames, then timed frames, each a whole frame (shadow maps, vertices,
    /// rasterization, shading, resolve); prints min / median / max milliseconds.
    Bench(BenchArgs),
}

#[derive(Args)]
struct BenchArgs {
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
    #[arg(long)]
    threads: Option<usize>,
    /// Write the last frame here (.png or .exr).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Time frames rendered to 32-bit float RGB (as for EXR output) rather than to the 8-bit
    /// image a PNG (or a GL framebuffer) holds. Implied by an `.exr` output.
    #[arg(long)]
    float: bool,
    /// Print one JSON object (median_ms, min_ms, max_ms, mean_ms, frames, setup_ms, target, …).
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct RepairArgs {
    /// A model file; all its meshes are repaired and written as one.
    mesh: PathBuf,
    /// Output mesh (.obj or .ply), written atomically.
    #[arg(short, long)]
    output: PathBuf,
    /// Merge vertices with exactly equal positions first.
    #[arg(long)]
    weld: bool,
    /// Also split non-manifold vertices: each extra fan gets its own copy of the vertex.
    #[arg(long)]
    split_nonmanifold: bool,
}

#[derive(Args)]
struct CheckArgs {
    /// A model file (.gltf, .glb, .obj, .ply, .off, .stl); all its meshes are checked as one.
    mesh: PathBuf,
    /// Treat vertices with exactly equal positions (−0 = +0) as one vertex.
    #[arg(long)]
    weld: bool,
    /// Print one JSON object instead of words.
    #[arg(long)]
    json: bool,
    /// Also draw the mesh with its problems highlighted: boundary edges red, non-manifold
    /// edges magenta, non-manifold vertices yellow, inconsistently oriented faces orange; a
    /// legend of colour swatches with their counts at the top left (in that order).
    #[arg(long, value_name = "PNG")]
    render: Option<PathBuf>,
}

#[derive(Args)]
struct UvLayoutArgs {
    /// A model file (.gltf, .glb, .obj, .ply, .off, .stl).
    mesh: PathBuf,
    /// Output image (.png or .exr).
    #[arg(short, long, default_value = "layout.png")]
    output: PathBuf,
    /// Side of the image in pixels; it shows texture space [0, 1]².
    #[arg(long, default_value_t = 1024)]
    size: u32,
    /// Replace the model's UVs by a coordinate function first: spherical or cylindrical
    /// (about the model's bounding-box centre, pole along +y), or planar (x, y).
    #[arg(long)]
    uv: Option<String>,
    /// With --uv: weld vertices closer than this first, so the seam is a real one.
    #[arg(long)]
    weld: Option<f32>,
    /// With --uv: "fixed" duplicates vertices along the seam, "broken" does not.
    #[arg(long, default_value = "fixed")]
    seams: String,
}

#[derive(Args)]
struct FigureArgs {
    /// Which figure: `grazing-plane` (Figures 11.3 and 11.21: every texture filter on the
    /// grazing plane, against the exact per-pixel average; prints PSNR, texels read per pixel
    /// and frame times, and writes each image, the reference and a contact sheet).
    name: String,
    /// Folder for the images (created if missing).
    #[arg(short, long, default_value = "figures")]
    output: PathBuf,
    /// Timed frames per filter (after one warm-up frame).
    #[arg(long, default_value_t = 5)]
    frames: usize,
    /// Maximum anisotropy of the aniso and EWA filters.
    #[arg(long, default_value_t = 16.0)]
    max_aniso: f32,
    /// Also time trilinear and aniso with tiled texel storage against the row-major default.
    #[arg(long)]
    layouts: bool,
    /// Also score these images (8-bit PNGs of the same scene from another renderer, e.g. the
    /// llvmpipe peer's) against the exact reference.
    #[arg(long, value_name = "PNG")]
    compare: Vec<PathBuf>,
}

#[derive(Args)]
struct RenderArgs {
    /// A scene file (.toml) or a model (.gltf, .glb, .obj, .ply, .off, .stl). Omit it to render
    /// the built-in demo scene. A model gets its own first camera, or one that frames its
    /// bounds, and its own lights, or a default key and fill light.
    input: Option<PathBuf>,
    /// Output image: .png (8-bit, sRGB unless the scene says linear) or .exr (32-bit float,
    /// linear). Written to a temporary file and renamed, so it is never left half-written.
    #[arg(short, long, default_value = "out.png")]
    output: PathBuf,
    /// Image width in pixels [default: the scene's, else 960; with only --height given, from
    /// the camera's aspect ratio].
    #[arg(long)]
    width: Option<u32>,
    /// Image height in pixels [default: the scene's, else 540; with only --width given, from
    /// the camera's aspect ratio].
    #[arg(long)]
    height: Option<u32>,
    /// Samples per pixel: a perfect square N², taken on an N×N grid and box-filtered
    /// [default: the scene's, else 1].
    #[arg(long, value_parser = parse_spp)]
    spp: Option<u32>,
    /// Shading model for every material [default: each material's own].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(ShadingModel))]
    shading: Option<ShadingModel>,
    /// Normals used for lighting: phong (interpolated per pixel), gouraud (lighting per
    /// vertex), flat (per triangle) [default: the scene's, else phong].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(NormalMode))]
    normals: Option<NormalMode>,
    /// Attribute interpolation: perspective (correct) or screen (affine in screen space, to
    /// see the error of Figure 11.15) [default: perspective].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(Interpolation))]
    interpolation: Option<Interpolation>,
    /// Filter for every texture: nearest, bilinear (level 0 only), nearest-level, trilinear
    /// (mipmaps), aniso (anisotropic), ewa (elliptical weighted average)
    /// [default: each texture's own].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(Filter))]
    filter: Option<Filter>,
    /// Maximum anisotropy of the aniso and EWA filters [default: each texture's own, else 16].
    #[arg(long)]
    max_aniso: Option<f32>,
    /// Lines to draw over the surfaces (§10.3.1), comma-separated: silhouettes, creases,
    /// boundaries, wireframe; `drawing` = the first three; `none` [default: the scene's, else none].
    #[arg(long, value_name = "LIST")]
    lines: Option<String>,
    /// Line width in pixels (antialiased).
    #[arg(long)]
    line_width: Option<f32>,
    /// Edges whose faces meet at more than this angle (degrees) are creases [default: 30].
    #[arg(long)]
    crease_angle: Option<f32>,
    /// Shadow maps (§11.4.4) for every light that has no shadow set-up of its own in the scene.
    #[arg(long)]
    shadows: bool,
    /// Shadow map side in texels (per cube face for point lights) [default: 2048]; implies
    /// --shadows.
    #[arg(long, value_name = "N")]
    shadow_resolution: Option<u32>,
    /// Constant shadow bias ε in world units [default: one shadow texel]; implies --shadows.
    #[arg(long, value_name = "EPS")]
    shadow_bias: Option<f32>,
    /// Percentage-closer filtering: an odd kernel size K (K×K taps) or `poisson` (16 taps)
    /// [default: 3]; implies --shadows.
    #[arg(long, value_name = "K")]
    pcf: Option<String>,
    /// An environment map (§11.4.5): a latitude–longitude image (.hdr, .exr, .png, .jpg) or
    /// `sky` (built in). It fills the background and lights the surfaces; replaces the scene's.
    #[arg(long, value_name = "IMAGE")]
    environment: Option<String>,
    /// Scales the environment's radiance [default: 1].
    #[arg(long, value_name = "X", default_value_t = 1.0)]
    env_intensity: f32,
    /// Face culling [default: none].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(Cull))]
    cull: Option<Cull>,
    /// Colour space of 8-bit textures and output [default: the scene's, else srgb].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(ColorSpace))]
    color_space: Option<ColorSpace>,
    /// For a model file: ignore the cameras it contains and frame its bounds instead.
    #[arg(long)]
    auto_camera: bool,
    /// Worker threads [default: one per core]. The image is the same for any number.
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bar, warnings or summary on stderr.
    #[arg(short, long)]
    quiet: bool,
}

/// `--spp` must be a perfect square (an N×N grid).
fn parse_spp(s: &str) -> Result<u32, String> {
    let n: u32 = s
        .parse()
        .map_err(|_| format!("'{s}' is not a whole number"))?;
    let r = (n as f64).sqrt().round() as u32;
    if n == 0 || r * r != n {
        return Err(format!(
            "{n} is not a perfect square (1, 4, 9, 16, …): samples lie on an N×N grid"
        ));
    }
    Ok(n)
}

/// Built for x86-64-v3 (the workspace default, .cargo/config.toml) but run on a CPU without
/// AVX2 or FMA: say so and how to rebuild, rather than die of an illegal instruction later.
fn cpu_supports_build() -> bool {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        if !(std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma"))
        {
            eprintln!(
                "tessera: this build needs a CPU with AVX2 and FMA (x86-64-v3); rebuild with \
                 RUSTFLAGS=\"-C target-cpu=x86-64-v2\" cargo build --release"
            );
            return false;
        }
    }
    true
}

fn main() -> ExitCode {
    if !cpu_supports_build() {
        return ExitCode::from(2);
    }
    let cli = Cli::parse();
    std::panic::set_hook(Box::new(|info| {
        eprintln!("tessera: internal error (a bug; please report it): {info}");
    }));
    let g = &cli.global;
    let ctx = g.ctx();
    let result = std::panic::catch_unwind(|| match cli.command {
        Command::Render(args) => g
            .check_output(Some(&args.output))
            .and_then(|()| render(args, &ctx)),
        Command::Figure(args) => figure(args, &ctx),
        Command::UvLayout(args) => g
            .check_output(Some(&args.output))
            .and_then(|()| uv_layout(args, &ctx)),
        Command::Check(args) => g
            .check_output(args.render.as_deref())
            .and_then(|()| check(args, &ctx)),
        Command::Repair(args) => g
            .check_output(Some(&args.output))
            .and_then(|()| repair(args, &ctx)),
        Command::Bench(args) => g
            .check_output(args.output.as_deref())
            .and_then(|()| bench(args, &ctx)),
    });
    match result {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
        Err(_) => ExitCode::from(1),
    }
}

fn bench(args: BenchArgs, ctx: &Ctx) -> Result<()> {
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

fn load(args: &RenderArgs, limits: &Limits) -> Result<SceneDescription> {
    let Some(input) = &args.input else {
        return Ok(tessera::demo::demo_scene()?);
    };
    let is_toml = input
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    if is_toml {
        Ok(load_scene_file(input, limits)?)
    } else if tessera::io::is_model_file(input) {
        let mut s = tessera::render::RenderSettings::default();
        // Pick the image size first: the automatic camera frames the model for it.
        apply_size(&mut s, args, None);
        let mut scene = scene_from_model(input, s, limits, args.auto_camera)?;
        // With no size given, a camera from the file sets the image's shape.
        let aspect = scene.camera.camera.aspect().filter(|_| !args.auto_camera);
        if let (None, None, Some(a)) = (args.width, args.height, aspect) {
            if a.is_finite() && a > 0.0 {
                let s = &mut scene.settings;
                s.height = ((s.width as f32 / a).round() as u32).clamp(1, 16384);
            }
        }
        Ok(scene)
    } else {
        bail!(
            "{}: not a scene file (.toml) or a model ({})",
            input.display(),
            tessera::io::MODEL_EXTENSIONS.join(", ")
        )
    }
}

/// Width and height from the options; with only one given, the other follows the camera's
/// aspect ratio when it has one.
fn apply_size(
    s: &mut tessera::render::RenderSettings,
    args: &RenderArgs,
    camera_aspect: Option<f32>,
) {
    let aspect = camera_aspect.unwrap_or(s.width as f32 / s.height as f32);
    match (args.width, args.height) {
        (Some(w), Some(h)) => (s.width, s.height) = (w, h),
        (Some(w), None) => (s.width, s.height) = (w, ((w as f32 / aspect).round() as u32).max(1)),
        (None, Some(h)) => (s.width, s.height) = (((h as f32 * aspect).round() as u32).max(1), h),
        (None, None) => {}
    }
}

fn render(args: RenderArgs, ctx: &Ctx) -> Result<()> {
    let limits = ctx.limits;
    // Check the output name before doing any work.
    tessera::output::Format::from_path(&args.output)?;
    let t0 = Instant::now();
    let mut scene = load(&args, &limits)?;
    let s = &mut scene.settings;
    apply_size(s, &args, scene.camera.camera.aspect());
    if let Some(n) = args.spp {
        s.spp = n;
    }
    if let Some(m) = args.shading {
        s.shading_override = Some(m);
    }
    if let Some(n) = args.normals {
        s.normals = n;
    }
    if let Some(i) = args.interpolation {
        s.interpolation = i;
    }
    if let Some(f) = args.filter {
        s.filter_override = Some(f);
    }
    if let Some(c) = args.cull {
        s.cull = c;
    }
    if let Some(list) = &args.lines {
        let l = &mut s.lines;
        (l.silhouettes, l.creases, l.boundaries, l.wireframe) = (false, false, false, false);
        for item in list.split(',').map(str::trim).filter(|x| !x.is_empty()) {
            match item {
                "silhouettes" => l.silhouettes = true,
                "creases" => l.creases = true,
                "boundaries" => l.boundaries = true,
                "wireframe" => l.wireframe = true,
                "drawing" => (l.silhouettes, l.creases, l.boundaries) = (true, true, true),
                "none" => {}
                other => bail!("unknown --lines entry '{other}' (expected silhouettes, creases, boundaries, wireframe, drawing or none)"),
            }
        }
    }
    if let Some(w) = args.line_width {
        if !(0.0..=64.0).contains(&w) {
            bail!("--line-width must be between 0 and 64 pixels, got {w}");
        }
        s.lines.width = w;
    }
    if let Some(a) = args.crease_angle {
        s.lines.crease_angle_deg = a;
    }
    if let Some(a) = args.max_aniso {
        if a.is_nan() || a < 1.0 {
            bail!("--max-aniso must be at least 1, got {a}");
        }
        s.max_aniso = Some(a);
    }
    if args.shadows
        || args.shadow_resolution.is_some()
        || args.shadow_bias.is_some()
        || args.pcf.is_some()
    {
        let mut st = s.shadows.unwrap_or_default();
        if let Some(r) = args.shadow_resolution {
            st.resolution = r;
        }
        if let Some(b) = args.shadow_bias {
            st.bias = Some(b);
        }
        if let Some(p) = &args.pcf {
            st.pcf = match p.as_str() {
                "poisson" => tessera::render::shadow::Pcf::Poisson {
                    taps: 16,
                    radius: 1.5,
                },
                k => tessera::render::shadow::Pcf::Box(k.parse().map_err(|_| {
                    anyhow::anyhow!("--pcf must be an odd kernel size or 'poisson', got '{k}'")
                })?),
            };
        }
        st.validate()?;
        s.shadows = Some(st);
    }
    if args.threads.is_some() {
        s.threads = args.threads;
    }
    s.max_samples = ctx.max_samples;
    s.validate()?;
    if let Some(spec) = &args.environment {
        let env = tessera::io::scene::environment_from_image(spec, args.env_intensity, &limits)?;
        scene.draw.environment = Some(std::sync::Arc::new(env));
    }
    if let Some(cs) = args.color_space {
        scene.color_space = cs;
    }
    if !args.quiet {
        for w in &scene.warnings {
            eprintln!("warning: {w}");
        }
    }
    let load_time = t0.elapsed();

    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new(0);
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} rendering [{bar:30}] {pos}/{len} tiles {elapsed}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b
    };
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let t1 = Instant::now();
    // A PNG gets its bytes straight from the tiles; EXR keeps the float frame.
    let (stats, render_time) = if tessera::output::Format::from_path(&args.output)?
        == tessera::output::Format::Png
    {
        let mut f8 = tessera::output::Rgb8Frame::default();
        let stats = tessera::render::render_rgb8_into(
            &scene.draw,
            &scene.camera,
            &scene.settings,
            scene.color_space,
            Some(&progress),
            &mut f8,
        )?;
        bar.finish_and_clear();
        let render_time = t1.elapsed();
        tessera::output::write_rgb8_with(&f8, &args.output, ctx.clobber)
            .with_context(|| format!("cannot write {}", args.output.display()))?;
        (stats, render_time)
    } else {
        let (frame, stats) =
            tessera::render::render(&scene.draw, &scene.camera, &scene.settings, Some(&progress))?;
        bar.finish_and_clear();
        let render_time = t1.elapsed();
        tessera::output::write_frame_with(&frame, &args.output, scene.color_space, ctx.clobber)
            .with_context(|| format!("cannot write {}", args.output.display()))?;
        (stats, render_time)
    };
    if !args.quiet {
        if stats.non_finite > 0 {
            eprintln!(
                "warning: skipped {} triangles with non-finite vertices",
                stats.non_finite
            );
        }
        eprintln!(
            "wrote {} ({}×{}, {} spp, {} triangles, {} clipped): load {:.1} ms, render {:.1} ms",
            display(&args.output),
            scene.settings.width,
            scene.settings.height,
            scene.settings.spp,
            stats.triangles,
            stats.clipped,
            load_time.as_secs_f64() * 1e3,
            render_time.as_secs_f64() * 1e3
        );
    }
    Ok(())
}

fn display(p: &Path) -> String {
    p.display().to_string()
}

fn figure(args: FigureArgs, ctx: &Ctx) -> Result<()> {
    use tessera::figures::grazing;
    use tessera::texture::{Filter, Layout};
    if args.name != "grazing-plane" {
        bail!("unknown figure '{}' (available: grazing-plane)", args.name);
    }
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("cannot create {}", args.output.display()))?;
    eprintln!("computing the exact reference ...");
    let reference = grazing::exact_reference(grazing::WIDTH, grazing::HEIGHT);
    let filters = [
        Filter::Nearest,
        Filter::Bilinear,
        Filter::Trilinear,
        Filter::Anisotropic,
        Filter::Ewa,
    ];
    eprintln!(
        "rendering {} filters × {} frames ...",
        filters.len(),
        args.frames + 1
    );
    let results = grazing::evaluate(
        &filters,
        args.frames,
        args.max_aniso,
        Layout::RowMajor, // the scene file's (and the library's) default
        &reference,
    )?;
    let (w, h) = (grazing::WIDTH, grazing::HEIGHT);
    let ref_frame = tessera::render::Frame {
        width: w,
        height: h,
        pixels: reference
            .iter()
            .map(|&v| tessera::math::Vec3::splat(v as f32))
            .collect(),
    };
    let write = |name: &str, f: &tessera::render::Frame| -> Result<()> {
        let p = args.output.join(name);
        tessera::output::write_frame_with(f, &p, ColorSpace::Linear, ctx.clobber)
            .with_context(|| format!("cannot write {}", p.display()))
    };
    write("grazing_reference.png", &ref_frame)?;
    for r in &results {
        write(&format!("grazing_{}.png", r.filter), &r.frame)?;
    }
    // Contact sheet: the rows 330–489 of each image (the far band and what lies below it),
    // stacked: reference, nearest, bilinear, trilinear, aniso, ewa.
    let (r0, r1) = (330u32, 490u32);
    let mut sheet = Vec::new();
    for f in std::iter::once(&ref_frame).chain(results.iter().map(|r| &r.frame)) {
        sheet.extend_from_slice(&f.pixels[(r0 * w) as usize..(r1 * w) as usize]);
    }
    let sheet = tessera::render::Frame {
        width: w,
        height: (r1 - r0) * 6,
        pixels: sheet,
    };
    write("grazing_contact_sheet.png", &sheet)?;
    let tri = results
        .iter()
        .find(|r| r.filter == Filter::Trilinear)
        .map(|r| r.median_ms)
        .unwrap_or(1.0);
    println!("| filter | PSNR whole (dB) | PSNR far band (dB) | texels/pixel | median ms | min ms | time / trilinear |");
    println!("|---|---|---|---|---|---|---|");
    for r in &results {
        println!(
            "| {} | {:.2} | {:.2} | {:.1} | {:.1} | {:.1} | {:.2} |",
            r.filter,
            r.psnr_whole,
            r.psnr_far,
            r.texels_per_pixel,
            r.median_ms,
            r.min_ms,
            r.median_ms / tri
        );
    }
    for p in &args.compare {
        let img = image::open(p)
            .with_context(|| format!("cannot read {}", p.display()))?
            .to_rgb8();
        if (img.width(), img.height()) != (w, h) {
            bail!(
                "{}: is {}×{}, the test is {w}×{h}",
                p.display(),
                img.width(),
                img.height()
            );
        }
        let grey: Vec<u8> = img.as_raw().chunks_exact(3).map(|c| c[0]).collect();
        println!(
            "| {} | {:.2} | {:.2} | | | | |",
            p.display(),
            tessera::figures::psnr(&grey, &reference, w as usize, None),
            tessera::figures::psnr(&grey, &reference, w as usize, Some(grazing::FAR_BAND))
        );
    }
    if args.layouts {
        let sub = [Filter::Trilinear, Filter::Anisotropic];
        // Interleave the two layouts round by round.
        let mut rows: Vec<(Layout, Vec<tessera::figures::grazing::FilterResult>)> = Vec::new();
        for layout in [Layout::RowMajor, Layout::Tiled] {
            rows.push((
                layout,
                grazing::evaluate(&sub, args.frames, args.max_aniso, layout, &reference)?,
            ));
        }
        println!();
        println!("| filter | row-major median ms | tiled median ms | tiled / row-major |");
        println!("|---|---|---|---|");
        for (k, f) in sub.iter().enumerate() {
            let (a, b) = (rows[0].1[k].median_ms, rows[1].1[k].median_ms);
            println!("| {f} | {a:.1} | {b:.1} | {:.3} |", b / a);
        }
    }
    eprintln!("wrote the images to {}", args.output.display());
    Ok(())
}

fn uv_layout(args: UvLayoutArgs, ctx: &Ctx) -> Result<()> {
    use tessera::math::{Mat4, Vec2, Vec3};
    use tessera::mesh::{uv, uv_layout, weld};
    use tessera::texture::TexCoordFn;
    tessera::output::Format::from_path(&args.output)?;
    if args.size == 0 || args.size > 8192 {
        bail!("--size must be between 1 and 8192, got {}", args.size);
    }
    let loaded = tessera::io::load_model(&args.mesh, &ctx.limits)?;
    let dl = loaded.scene.flatten()?;
    let bounds = dl.bounds();
    let mut meshes = Vec::new();
    for inst in &dl.instances {
        let mut m = (*inst.mesh).clone();
        if let Some(kind) = &args.uv {
            if let Some(eps) = args.weld {
                m = weld::weld_positions(&m, eps.max(0.0)).0;
            }
            // Object space → a frame centred on the bounds with the pole along +y.
            let c = if bounds.is_empty() {
                Vec3::ZERO
            } else {
                inst.model.inverse().transform_point3(bounds.center())
            };
            let r = bounds.radius().max(1e-9);
            let frame = Mat4::from_cols_array_2d(&[
                [1.0, 0.0, 0.0, 0.0],
                [0.0, 0.0, 1.0, 0.0],
                [0.0, -1.0, 0.0, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ]) * Mat4::from_scale(Vec3::splat(1.0 / r))
                * Mat4::from_translation(-c);
            let f = match kind.as_str() {
                "spherical" => TexCoordFn::Spherical(frame),
                "cylindrical" => TexCoordFn::Cylindrical(frame),
                "planar" => TexCoordFn::Planar(
                    Mat4::from_translation(Vec3::splat(0.5))
                        * Mat4::from_scale(Vec3::splat(0.5))
                        * Mat4::from_scale(Vec3::splat(1.0 / r))
                        * Mat4::from_translation(-c),
                ),
                other => {
                    bail!("unknown --uv '{other}' (expected spherical, cylindrical or planar)")
                }
            };
            let fix = match args.seams.as_str() {
                "fixed" => true,
                "broken" => false,
                other => bail!("unknown --seams '{other}' (expected fixed or broken)"),
            };
            uv::assign_uvs(&mut m, &f, fix);
        }
        meshes.push((m, inst.material.clone()));
    }
    if meshes.iter().all(|(m, _)| m.uvs.is_empty()) {
        bail!(
            "{}: has no texture coordinates (use --uv to assign some)",
            args.mesh.display()
        );
    }
    // Background: the first flat base-colour texture, else a light grid.
    let tex = meshes.iter().find_map(|(_, mat)| {
        mat.base_color_texture
            .as_ref()
            .and_then(|b| b.flat().map(|m| (m.base().clone(), b.sampler)))
    });
    let background = move |q: Vec2| -> Vec3 {
        match &tex {
            Some((t, s)) => s.bilinear(t, q, &mut ()).truncate() * 0.6 + Vec3::splat(0.2),
            None => {
                let g = ((q * 10.0).fract() - Vec2::splat(0.5)).abs().max_element() > 0.48;
                Vec3::splat(if g { 0.55 } else { 0.8 })
            }
        }
    };
    let mut img: Option<Vec<Vec3>> = None;
    println!("| mesh | triangles | overlapping | flipped | degenerate | area ratio p5/median/p95 | stretch median/p95/max | seam edges | uv extent |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for (k, (m, _)) in meshes.iter().enumerate() {
        let Some(r) = uv_layout::report(m) else {
            continue;
        };
        println!(
            "| {} | {} | {} | {} | {} | {:.2} / {:.2} / {:.2} | {:.2} / {:.2} / {:.2} | {} | [{:.2}, {:.2}]×[{:.2}, {:.2}] |",
            if m.name.is_empty() { format!("#{k}") } else { m.name.clone() },
            r.triangles, r.overlapping, r.flipped, r.degenerate,
            r.area_ratio_p5, r.area_ratio_median, r.area_ratio_p95,
            r.stretch_median, r.stretch_p95, r.stretch_max,
            r.seam_edges, r.uv_min.x, r.uv_max.x, r.uv_min.y, r.uv_max.y
        );
        let bg: &dyn Fn(Vec2) -> Vec3 = &background;
        let layer = match &img {
            None => uv_layout::draw(m, args.size, Vec3::new(0.9, 0.1, 0.1), bg),
            Some(prev) => {
                let prev = prev.clone();
                let size = args.size;
                uv_layout::draw(m, args.size, Vec3::new(0.9, 0.1, 0.1), &move |q: Vec2| {
                    let x = ((q.x * size as f32) as u32).min(size - 1);
                    let y = (((1.0 - q.y) * size as f32) as u32).min(size - 1);
                    prev[(y * size + x) as usize]
                })
            }
        };
        if layer.is_some() {
            img = layer;
        }
    }
    let pixels = img.unwrap_or_default();
    let frame = tessera::render::Frame {
        width: args.size,
        height: args.size,
        pixels,
    };
    tessera::output::write_frame_with(&frame, &args.output, ColorSpace::Srgb, ctx.clobber)
        .with_context(|| format!("cannot write {}", args.output.display()))?;
    eprintln!("wrote {}", args.output.display());
    Ok(())
}

/// All of a model's meshes in world space, as one (positions and triangles).
fn whole_mesh(path: &Path, limits: &Limits) -> Result<tessera::mesh::Mesh> {
    Ok(whole_mesh_and_memory(path, limits)?.0)
}

/// [`whole_mesh`], and the bytes the model's meshes (with their attributes) take as indexed
/// meshes and as separate triangles (§12.1.2).
fn whole_mesh_and_memory(
    path: &Path,
    limits: &Limits,
) -> Result<(tessera::mesh::Mesh, usize, usize)> {
    let loaded = tessera::io::load_model(path, limits)?;
    let dl = loaded.scene.flatten()?;
    let indexed: usize = dl.instances.iter().map(|i| i.mesh.memory_bytes()).sum();
    let separate: usize = dl
        .instances
        .iter()
        .map(|i| tessera::mesh::separate::TriangleSoup::from_indexed(&i.mesh).memory_bytes())
        .sum();
    let mut all = tessera::mesh::Mesh::default();
    for inst in &dl.instances {
        let base = all.positions.len() as u32;
        all.positions.extend(
            inst.mesh
                .positions
                .iter()
                .map(|&p| inst.model.transform_point3(p)),
        );
        all.indices
            .extend(inst.mesh.indices.iter().map(|t| t.map(|i| i + base)));
    }
    Ok((all, indexed, separate))
}

fn repair(args: RepairArgs, ctx: &Ctx) -> Result<()> {
    let all = whole_mesh(&args.mesh, &ctx.limits)?;
    let (fixed, r) = tessera::mesh::repair::repair_with(&all, args.weld, args.split_nonmanifold);
    tessera::io::write::write_mesh_with(&fixed, &args.output, ctx.clobber)?;
    println!(
        "merged {} vertices, removed {} degenerate and {} duplicate triangles, split {} non-manifold vertex fans, flipped {} for consistency and {} outward; {} components not orientable",
        r.vertices_merged, r.degenerate_removed, r.duplicates_removed, r.vertices_split, r.flipped_for_consistency, r.flipped_outward, r.non_orientable_components
    );
    eprintln!("wrote {}", args.output.display());
    Ok(())
}

fn check(args: CheckArgs, ctx: &Ctx) -> Result<()> {
    use tessera::mesh::topology;
    let (all, indexed, separate) = whole_mesh_and_memory(&args.mesh, &ctx.limits)?;
    let r = topology::report(&all, args.weld);
    if let Some(out) = &args.render {
        render_problems(&all, args.weld, out, ctx.clobber)?;
    }
    if args.json {
        let mut j = serde_json::to_value(&r)?;
        j["path"] = args.mesh.display().to_string().into();
        j["memory_indexed_bytes"] = indexed.into();
        j["memory_separate_bytes"] = separate.into();
        println!("{}", serde_json::to_string_pretty(&j)?);
        return Ok(());
    }
    let yn = |b: bool| if b { "yes" } else { "no" };
    let opt = |x: Option<i64>| {
        x.map(|v| v.to_string())
            .unwrap_or_else(|| "not defined".into())
    };
    println!(
        "{}{}",
        args.mesh.display(),
        if args.weld { " (welded)" } else { "" }
    );
    println!(
        "  vertices {}, faces {}, edges {}",
        r.vertices, r.faces, r.edges
    );
    println!(
        "  boundary edges {}, non-manifold edges {}, non-manifold vertices {}",
        r.boundary_edges, r.nonmanifold_edges, r.nonmanifold_vertices
    );
    println!(
        "  degenerate faces {} (dropped), zero-area faces {}, duplicate faces {}",
        r.degenerate_faces, r.zero_area_faces, r.duplicate_faces
    );
    println!(
        "  components {}, boundary loops {}, Euler characteristic {}, genus {}",
        r.components,
        opt(r.boundary_loops.map(|x| x as i64)),
        r.euler_characteristic,
        opt(r.genus)
    );
    println!(
        "  watertight {}, manifold {}, manifold with boundary {}, consistently oriented {}, orientable {}",
        yn(r.is_watertight), yn(r.is_manifold), yn(r.is_manifold_with_boundary), yn(r.is_consistently_oriented), yn(r.is_orientable)
    );
    println!(
        "  storage as loaded (positions and attributes): indexed {indexed} bytes, separate triangles {separate} bytes"
    );
    Ok(())
}

fn render_problems(
    mesh: &tessera::mesh::Mesh,
    weld: bool,
    out: &Path,
    clobber: Clobber,
) -> Result<()> {
    use std::sync::Arc;
    use tessera::math::{Mat4, Vec3, Vec4};
    use tessera::scene::{DrawList, Instance, Material, ShadingModel};
    tessera::output::Format::from_path(out)?;
    let p = tessera::mesh::topology::problems(mesh, weld);
    let bad: std::collections::HashSet<usize> = p.inconsistent_faces.iter().copied().collect();
    let part = |keep: bool| tessera::mesh::Mesh {
        positions: mesh.positions.clone(),
        indices: mesh
            .indices
            .iter()
            .enumerate()
            .filter(|(k, _)| bad.contains(k) == keep)
            .map(|(_, t)| *t)
            .collect(),
        ..Default::default()
    };
    let mat = |c: Vec3| {
        Arc::new(Material {
            model: ShadingModel::Lambert,
            base_color: c.extend(1.0),
            lines: false,
            ..Default::default()
        })
    };
    let (red, magenta, yellow, orange) = (
        Vec3::new(0.9, 0.05, 0.05),
        Vec3::new(0.8, 0.0, 0.8),
        Vec3::new(1.0, 0.85, 0.0),
        Vec3::new(1.0, 0.45, 0.05),
    );
    let mut dl = DrawList::default();
    for (m, c) in [(part(false), Vec3::splat(0.7)), (part(true), orange)] {
        if !m.indices.is_empty() {
            let mut m = m;
            m.ensure_normals();
            dl.instances
                .push(Instance::new(Arc::new(m), mat(c), Mat4::IDENTITY));
        }
    }
    if dl.instances.is_empty() {
        bail!("the mesh has no faces to draw");
    }
    let size = dl.bounds().radius().max(1e-6) * 0.012;
    dl.lines
        .extend(p.boundary_edges.iter().map(|&(a, b)| (a, b, red)));
    dl.lines
        .extend(p.nonmanifold_edges.iter().map(|&(a, b)| (a, b, magenta)));
    for &v in &p.nonmanifold_vertices {
        for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
            dl.lines.push((v - axis * size, v + axis * size, yellow));
        }
    }
    let mut s = tessera::render::RenderSettings {
        width: 960,
        height: 720,
        spp: 4,
        background: Vec3::splat(0.95),
        ..Default::default()
    };
    s.lines.width = 2.5;
    let cam = tessera::io::scene::auto_camera(&dl, s.width as f32 / s.height as f32);
    dl.lights = tessera::io::scene::default_lights(&cam);
    let (mut frame, _) = tessera::render::render(&dl, &cam, &s, None)?;
    // Legend: swatch and count per problem kind.
    let counts = [
        p.boundary_edges.len(),
        p.nonmanifold_edges.len(),
        p.nonmanifold_vertices.len(),
        p.inconsistent_faces.len(),
    ];
    for (k, (&c, n)) in [red, magenta, yellow, orange]
        .iter()
        .zip(counts)
        .enumerate()
    {
        let y = 12 + k as u32 * 26;
        tessera::figures::fill_rect(&mut frame, 12, y, 20, 20, c);
        tessera::figures::draw_number(&mut frame, 42, y + 2, n, 3, Vec3::splat(0.1));
    }
    tessera::output::write_frame_with(&frame, out, ColorSpace::Srgb, clobber)
        .with_context(|| format!("cannot write {}", out.display()))?;
    eprintln!(
        "wrote {}: boundary edges (red) {}, non-manifold edges (magenta) {}, non-manifold vertices (yellow) {}, inconsistently oriented faces (orange) {}",
        out.display(), counts[0], counts[1], counts[2], counts[3]
    );
    let _ = Vec4::ZERO;
    Ok(())
}
