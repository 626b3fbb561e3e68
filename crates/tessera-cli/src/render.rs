//! `tessera render`: a scene file or a model (or the built-in demo) to an image.

use crate::render_out::{numbered, write_with_aovs};
use crate::{args, display, Ctx};
use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::time::Instant;
use tessera::accel::AccelKind;
use tessera::io::scene::{
    load_scene_file, pick_camera, scene_from_model_with, CameraChoice, CameraControls,
    SceneDescription, UpAxis,
};
use tessera::io::Limits;
use tessera::math::Vec3;
use tessera::output::ColorSpace;
use tessera::raster::{Cull, Interpolation};
use tessera::raytrace::aov::Aov;
use tessera::render::{Backend, NormalMode, Visibility};
use tessera::scene::ShadingModel;
use tessera::texture::Filter;

#[derive(Args)]
pub(crate) struct RenderArgs {
    /// A scene file (.toml) or a model (.gltf, .glb, .obj, .ply, .off, .stl). Omit it to render
    /// the built-in demo scene. A model gets its own first camera, or one that frames its
    /// bounds, and its own lights, or a default key and fill light.
    input: Option<PathBuf>,
    /// Output image: .png (8-bit, sRGB unless the scene says linear), .jpg (the same, lossy)
    /// or .exr (32-bit float, linear). Written to a temporary file and renamed, so it is never left half-written.
    #[arg(short, long, default_value = "out.png", value_parser = args::image_output)]
    pub(crate) output: PathBuf,
    /// Image width in pixels [default: the scene's, else 960; with only --height given, from
    /// the camera's aspect ratio].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    width: Option<u32>,
    /// Image height in pixels [default: the scene's, else 540; with only --width given, from
    /// the camera's aspect ratio].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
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
    #[arg(long, value_parser = args::max_aniso)]
    max_aniso: Option<f32>,
    /// Lines to draw over the surfaces (§10.3.1), comma-separated: silhouettes, creases,
    /// boundaries, wireframe; `drawing` = the first three; `none` [default: the scene's, else none].
    #[arg(long, value_name = "LIST", value_parser = args::lines)]
    lines: Option<args::LineSet>,
    /// Line width in pixels (antialiased), more than 0 and at most 64 [default: 1.5].
    #[arg(long, value_parser = args::line_width)]
    line_width: Option<f32>,
    /// Edges whose faces meet at more than this angle (degrees, 0 to 180) are creases: drawn
    /// by `--lines creases`, and kept hard when normals are made for an OBJ, PLY, STL or OFF
    /// file that has none (smooth across gentler edges) [default: 30].
    #[arg(long, value_parser = args::crease_angle)]
    crease_angle: Option<f32>,
    /// Shadow maps (§11.4.4) for every light that has no shadow set-up of its own in the scene.
    #[arg(long)]
    shadows: bool,
    /// Shadow map side in texels (per cube face for point lights) [default: 2048]; implies
    /// --shadows.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=16384))]
    shadow_resolution: Option<u32>,
    /// Constant shadow bias ε in world units, at least 0 [default: one shadow texel]; implies
    /// --shadows.
    #[arg(long, value_name = "EPS", allow_negative_numbers = true, value_parser = args::non_negative)]
    shadow_bias: Option<f32>,
    /// Percentage-closer filtering: an odd kernel size K from 1 to 33 (K×K taps), `poisson`
    /// (16 taps) or `none` [default: 3]; implies --shadows.
    #[arg(long, value_name = "K", value_parser = args::pcf)]
    pcf: Option<tessera::render::shadow::Pcf>,
    /// An environment map (§11.4.5): a latitude–longitude image (.hdr, .exr, .png, .jpg) or
    /// `sky` (built in). It fills the background and lights the surfaces; replaces the scene's.
    #[arg(long, value_name = "IMAGE")]
    environment: Option<String>,
    /// Scales the environment's radiance, at least 0.
    #[arg(long, value_name = "X", default_value_t = 1.0, allow_negative_numbers = true, value_parser = args::non_negative)]
    env_intensity: f32,
    /// Exposure in stops: every pixel is multiplied by 2^EV before the tone map and encoding.
    #[arg(long, value_name = "EV", allow_negative_numbers = true, value_parser = args::exposure)]
    exposure: Option<f32>,
    /// Tone map from linear radiance to the displayed range: none (clamp at encoding), aces
    /// (three.js's ACES filmic) or khronos-neutral (Khronos PBR Neutral) [default: the
    /// scene's, else none].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(tessera::render::display::ToneMap))]
    tonemap: Option<tessera::render::display::ToneMap>,
    /// Face culling [default: none].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(Cull))]
    cull: Option<Cull>,
    /// Colour space of 8-bit textures and output [default: the scene's, else srgb].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(ColorSpace))]
    color_space: Option<ColorSpace>,
    /// For a model file: ignore the cameras it contains and frame its bounds instead.
    #[arg(long)]
    auto_camera: bool,
    /// Background colour where no surface is, linear RGB as R,G,B in [0, 1] (the scene
    /// file's `background`) [default: the scene's, else 0.02,0.02,0.03].
    #[arg(long, value_name = "R,G,B", value_parser = args::color)]
    background: Option<Vec3>,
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
    /// A ground grid under the model (on the plane through its lowest point across the up
    /// axis, lines a power of ten apart), as viewers draw one. Drawn by the rasterizer.
    #[arg(long)]
    grid: bool,
    /// The world's axes from the origin (X red, Y green, Z blue), as long as the model is
    /// wide. Drawn by the rasterizer.
    #[arg(long)]
    axes: bool,
    /// Write N views around the target instead of one: OUT's stem with _000 … _{N−1}
    /// before the extension, the azimuth stepped by 360°/N from --azimuth (or the default
    /// view's), every view at one distance.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=3600), conflicts_with_all = ["camera", "eye"])]
    turntable: Option<u32>,
    /// See the scene through the N-th camera the models bring (from 0).
    #[arg(long, value_name = "N", conflicts_with_all = ["auto_camera", "eye", "target", "azimuth", "elevation", "distance"])]
    camera: Option<usize>,
    /// Camera position [default: the automatic camera's, framing everything].
    #[arg(long, value_name = "X,Y,Z", value_parser = args::vec3, allow_hyphen_values = true)]
    eye: Option<Vec3>,
    /// The point the camera looks at [default: the centre of the bounds].
    #[arg(long, value_name = "X,Y,Z", value_parser = args::vec3, allow_hyphen_values = true)]
    target: Option<Vec3>,
    /// The direction that is up on screen [default: the up axis].
    #[arg(long, value_name = "X,Y,Z", value_parser = args::vec3, allow_hyphen_values = true)]
    up: Option<Vec3>,
    /// Vertical field of view in degrees [default: 40, or the file camera's].
    #[arg(long, value_name = "DEG", value_parser = args::yfov)]
    yfov: Option<f32>,
    /// Orbit: the eye's angle about the up axis, from the front (+Z; −Y when Z is up),
    /// positive toward +X [default: 28.8].
    #[arg(long, value_name = "DEG", value_parser = args::degrees, conflicts_with = "eye")]
    azimuth: Option<f32>,
    /// Orbit: the eye's angle above the horizon, −90 to 90 [default: 21.5].
    #[arg(long, value_name = "DEG", value_parser = args::elevation, conflicts_with = "eye")]
    elevation: Option<f32>,
    /// Orbit: the eye's distance from the target [default: the distance that frames
    /// everything from that direction].
    #[arg(long, value_name = "D", value_parser = args::positive, conflicts_with = "eye")]
    distance: Option<f32>,
    /// The world's up axis: +y (glTF), or +z for models authored Z-up (STL and many CAD
    /// files); also -y, ±x, -z [default: +y].
    #[arg(long, value_name = "AXIS", ignore_case = true, allow_hyphen_values = true, value_parser = mode_parser!(UpAxis))]
    up_axis: Option<UpAxis>,
    /// Worker threads [default: one per core]. The image is the same for any number.
    #[arg(long, value_parser = args::threads)]
    threads: Option<usize>,
    /// Renderer: raster (the rasterizer, shadow maps) or raytrace (a BVH, shadow rays and
    /// traced mirror reflections) [default: raster].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(Backend))]
    backend: Option<Backend>,
    /// The rasterizer's hidden-surface removal: zbuffer, or bsp (a BSP tree drawn back to
    /// front without a depth test: the painter's algorithm) [default: zbuffer].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(Visibility))]
    visibility: Option<Visibility>,
    /// The ray tracer's spatial structure: bvh, grid or kdtree; each gives the same image
    /// [default: bvh].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(AccelKind))]
    accel: Option<AccelKind>,
    /// The ray tracer's deepest chain of mirror reflections, 0 to 64 [default: 4].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(0..=64))]
    max_depth: Option<u32>,
    /// The ray tracer's environment lighting: 0 uses the environment's SH irradiance (as the
    /// rasterizer does); N > 0 integrates it by Monte Carlo with N shadow rays a shading point,
    /// so the scene's own occlusion of the sky is seen [default: 0].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(0..=65536))]
    env_samples: Option<u32>,
    /// Seed of the ray tracer's sample jitter (the image is the same for the same seed)
    /// [default: 0].
    #[arg(long)]
    seed: Option<u64>,
    /// Refuse an input that gives warnings (a texture cut short, a material not found, …):
    /// exit 1 with them, before rendering.
    #[arg(long)]
    strict: bool,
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

fn load(args: &RenderArgs, limits: &Limits) -> Result<SceneDescription> {
    let Some(input) = &args.input else {
        return Ok(tessera::demo::demo_scene()?);
    };
    let is_toml = input
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    if is_toml {
        let mut scene = load_scene_file(input, limits)?;
        // Camera options replace the scene's camera (framed as for a model) or, a field of
        // view alone, change it; the scene's lights stay as they are.
        let controls = camera_controls(args);
        if args.camera.is_some() || controls.places() || controls.yfov_deg.is_some() {
            let mut s = scene.settings.clone();
            apply_size(&mut s, args, scene.camera.camera.aspect());
            let aspect = s.width as f32 / s.height as f32;
            let choice = CameraChoice {
                auto: true,
                index: args.camera,
                controls,
            };
            let picked = if args.camera.is_some() || controls.places() {
                pick_camera(&scene.draw, aspect, &choice)
            } else {
                controls.with_fov(scene.camera.clone())
            };
            scene.camera =
                picked.map_err(|e| anyhow::anyhow!("{}: camera: {e}", input.display()))?;
        }
        Ok(scene)
    } else if tessera::io::is_model_file(input) {
        let mut s = tessera::render::RenderSettings::default();
        // Pick the image size first: the automatic camera frames the model for it.
        apply_size(&mut s, args, None);
        let choice = CameraChoice {
            auto: args.auto_camera,
            index: args.camera,
            controls: camera_controls(args),
        };
        let mut scene = scene_from_model_with(input, s, limits, &choice)?;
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

/// The camera options as the library's controls.
fn camera_controls(args: &RenderArgs) -> CameraControls {
    CameraControls {
        eye: args.eye,
        target: args.target,
        up: args.up,
        yfov_deg: args.yfov,
        azimuth_deg: args.azimuth,
        elevation_deg: args.elevation,
        distance: args.distance,
        up_axis: args.up_axis,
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

/// The output being rendered and written, if any (an interrupt then removes its temporary
/// file and says it was not written; one already in place has nothing to undo).
static CURRENT: std::sync::Mutex<Option<PathBuf>> = std::sync::Mutex::new(None);

pub(crate) fn render(args: RenderArgs, ctx: &Ctx) -> Result<()> {
    let mut limits = ctx.limits;
    if let Some(a) = args.crease_angle {
        limits.crease_angle_deg = a;
    }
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
    if let Some(set) = args.lines {
        let l = &mut s.lines;
        (l.silhouettes, l.creases, l.boundaries, l.wireframe) =
            (set.silhouettes, set.creases, set.boundaries, set.wireframe);
    }
    if let Some(w) = args.line_width {
        s.lines.width = w;
    }
    if let Some(a) = args.crease_angle {
        s.lines.crease_angle_deg = a;
    }
    if let Some(a) = args.max_aniso {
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
        if let Some(p) = args.pcf {
            st.pcf = p;
        }
        st.validate()?;
        s.shadows = Some(st);
    }
    if args.threads.is_some() {
        s.threads = args.threads;
    }
    if let Some(b) = args.backend {
        s.backend = b;
    }
    if let Some(a) = args.accel {
        s.accel = a;
    }
    if let Some(v) = args.visibility {
        s.visibility = v;
    }
    if let Some(d) = args.max_depth {
        s.max_depth = d;
    }
    if let Some(n) = args.env_samples {
        s.env_samples = n;
    }
    if let Some(seed) = args.seed {
        s.seed = seed;
    }
    s.max_samples = ctx.max_samples;
    s.max_memory = ctx.max_memory;
    if let Some(b) = args.background {
        s.background = b;
    }
    if let Some(ev) = args.exposure {
        s.display.exposure_ev = ev;
    }
    if let Some(t) = args.tonemap {
        s.display.tonemap = t;
    }
    s.validate()?;
    if let Some(spec) = &args.environment {
        let env = tessera::io::scene::environment_from_image(
            spec,
            args.env_intensity,
            &limits,
            &mut scene.warnings,
        )?;
        scene.draw.environment = Some(std::sync::Arc::new(env));
    }
    if args.strict && !scene.warnings.is_empty() {
        bail!(
            "{} (--strict: warnings are errors)",
            scene.warnings.join("; ")
        );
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

    if args.grid || args.axes {
        let up = args.up_axis.unwrap_or_default().up();
        let mut guides = Vec::new();
        if args.grid {
            guides.extend(tessera::scene::guides::ground_grid(&scene.draw, up));
        }
        if args.axes {
            let b = scene.draw.bounds();
            let length = if b.is_empty() {
                1.0
            } else {
                (b.max - b.min).max_element().max(1e-6)
            };
            guides.extend(tessera::scene::guides::axes(length));
        }
        scene.draw.lines.extend(guides.iter().copied());
    }
    // The views: one, or a turntable's (each with the default lights remade for it, when the
    // scene's lights are the default ones).
    let views: Vec<(tessera::scene::PlacedCamera, PathBuf)> = match args.turntable {
        None => vec![(scene.camera.clone(), args.output.clone())],
        Some(n) => {
            let aspect = scene.settings.width as f32 / scene.settings.height as f32;
            let cams =
                tessera::io::scene::turntable(&scene.draw, aspect, &camera_controls(&args), n)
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
    let aovs: Vec<Aov> = args.aov.clone().map(|l| l.0).unwrap_or_default();
    if args.transparent {
        // Rendered over black, so that a pixel holds coverage × colour (see write_rgba8_with).
        scene.settings.background = Vec3::ZERO;
        if let Some(env) = &scene.draw.environment {
            let mut e = (**env).clone();
            e.background = false;
            scene.draw.environment = Some(std::sync::Arc::new(e));
        }
    }
    let quality = args.quality.unwrap_or(tessera::output::JPEG_QUALITY);
    let count = views.len();
    for (k, (camera, output)) in views.into_iter().enumerate() {
        if let Ok(mut c) = CURRENT.lock() {
            *c = Some(output.clone());
        }
        // Guides were added after the camera was fitted to the model: take them in too.
        let mut camera = camera;
        if args.grid || args.axes {
            let ends = scene.draw.lines.iter().flat_map(|&(a, b, _)| [a, b]);
            tessera::scene::guides::fit_depth_range(&mut camera, ends);
        }
        if args.turntable.is_some() && scene.default_lights {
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
        let stats = if args.transparent || !aovs.is_empty() {
            let (frame, stats) =
                tessera::render::render(&scene.draw, &camera, &scene.settings, Some(&progress))?;
            let mut wanted = aovs.clone();
            if args.transparent && !wanted.contains(&Aov::Coverage) {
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
                args.transparent,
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
