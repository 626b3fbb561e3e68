//! The options that say what to draw and how (input, size, camera, shading, textures,
//! shadows, environment, backend), shared by `tessera render` and `tessera view`, and the
//! scene they make.

use crate::{args, Ctx};
use anyhow::{bail, Result};
use clap::Args;
use std::path::PathBuf;
use tessera::accel::AccelKind;
use tessera::io::scene::{
    load_scene_file, pick_camera, scene_from_model_with, CameraChoice, CameraControls,
    SceneDescription, UpAxis,
};
use tessera::io::Limits;
use tessera::math::Vec3;
use tessera::output::ColorSpace;
use tessera::raster::{Cull, Interpolation};
use tessera::render::{Backend, NormalMode, Visibility};
use tessera::scene::ShadingModel;
use tessera::texture::Filter;

#[derive(Args, Clone)]
pub(crate) struct SceneArgs {
    /// A scene file (.toml) or a model (.gltf, .glb, .obj, .ply, .off, .stl). Omit it to render
    /// the built-in demo scene. A model gets its own first camera, or one that frames its
    /// bounds, and its own lights, or a default key and fill light.
    pub(crate) input: Option<PathBuf>,
    /// Image width in pixels [default: the scene's, else 960; with only --height given, from
    /// the camera's aspect ratio].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub(crate) width: Option<u32>,
    /// Image height in pixels [default: the scene's, else 540; with only --width given, from
    /// the camera's aspect ratio].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub(crate) height: Option<u32>,
    /// Samples per pixel: a perfect square N², taken on an N×N grid and box-filtered
    /// [default: the scene's, else 1].
    #[arg(long, value_parser = parse_spp)]
    pub(crate) spp: Option<u32>,
    /// Shading model for every material [default: each material's own].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(ShadingModel))]
    pub(crate) shading: Option<ShadingModel>,
    /// Normals used for lighting: phong (interpolated per pixel), gouraud (lighting per
    /// vertex), flat (per triangle) [default: the scene's, else phong].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(NormalMode))]
    pub(crate) normals: Option<NormalMode>,
    /// Attribute interpolation: perspective (correct) or screen (affine in screen space, to
    /// see the error of Figure 11.15) [default: perspective].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(Interpolation))]
    pub(crate) interpolation: Option<Interpolation>,
    /// Filter for every texture: nearest, bilinear (level 0 only), nearest-level, trilinear
    /// (mipmaps), aniso (anisotropic), ewa (elliptical weighted average)
    /// [default: each texture's own].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(Filter))]
    pub(crate) filter: Option<Filter>,
    /// Maximum anisotropy of the aniso and EWA filters [default: each texture's own, else 16].
    #[arg(long, value_parser = args::max_aniso)]
    pub(crate) max_aniso: Option<f32>,
    /// Lines to draw over the surfaces (§10.3.1), comma-separated: silhouettes, creases,
    /// boundaries, wireframe; `drawing` = the first three; `none` [default: the scene's, else none].
    #[arg(long, value_name = "LIST", value_parser = args::lines)]
    pub(crate) lines: Option<args::LineSet>,
    /// Line width in pixels (antialiased), more than 0 and at most 64 [default: 1.5].
    #[arg(long, value_parser = args::line_width)]
    pub(crate) line_width: Option<f32>,
    /// Edges whose faces meet at more than this angle (degrees, 0 to 180) are creases: drawn
    /// by `--lines creases`, and kept hard when normals are made for an OBJ, PLY, STL or OFF
    /// file that has none (smooth across gentler edges) [default: 30].
    #[arg(long, value_parser = args::crease_angle)]
    pub(crate) crease_angle: Option<f32>,
    /// Shadow maps (§11.4.4) for every light that has no shadow set-up of its own in the scene.
    #[arg(long)]
    pub(crate) shadows: bool,
    /// Shadow map side in texels (per cube face for point lights) [default: 2048]; implies
    /// --shadows.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub(crate) shadow_resolution: Option<u32>,
    /// Constant shadow bias ε in world units, at least 0 [default: one shadow texel]; implies
    /// --shadows.
    #[arg(long, value_name = "EPS", allow_negative_numbers = true, value_parser = args::non_negative)]
    pub(crate) shadow_bias: Option<f32>,
    /// Percentage-closer filtering: an odd kernel size K from 1 to 33 (K×K taps), `poisson`
    /// (16 taps) or `none` [default: 3]; implies --shadows.
    #[arg(long, value_name = "K", value_parser = args::pcf)]
    pub(crate) pcf: Option<tessera::render::shadow::Pcf>,
    /// An environment map (§11.4.5): a latitude–longitude image (.hdr, .exr, .png, .jpg) or
    /// `sky` (built in). It fills the background and lights the surfaces; replaces the scene's.
    #[arg(long, value_name = "IMAGE")]
    pub(crate) environment: Option<String>,
    /// Scales the environment's radiance, at least 0.
    #[arg(long, value_name = "X", default_value_t = 1.0, allow_negative_numbers = true, value_parser = args::non_negative)]
    pub(crate) env_intensity: f32,
    /// Exposure in stops: every pixel is multiplied by 2^EV before the tone map and encoding.
    #[arg(long, value_name = "EV", allow_negative_numbers = true, value_parser = args::exposure)]
    pub(crate) exposure: Option<f32>,
    /// Tone map from linear radiance to the displayed range: none (clamp at encoding), aces
    /// (three.js's ACES filmic) or khronos-neutral (Khronos PBR Neutral) [default: the
    /// scene's, else none].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(tessera::render::display::ToneMap))]
    pub(crate) tonemap: Option<tessera::render::display::ToneMap>,
    /// Face culling [default: none].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(Cull))]
    pub(crate) cull: Option<Cull>,
    /// Colour space of 8-bit textures and output [default: the scene's, else srgb].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(ColorSpace))]
    pub(crate) color_space: Option<ColorSpace>,
    /// For a model file: ignore the cameras it contains and frame its bounds instead.
    #[arg(long)]
    pub(crate) auto_camera: bool,
    /// Background colour where no surface is, linear RGB as R,G,B in [0, 1] (the scene
    /// file's `background`) [default: the scene's, else 0.02,0.02,0.03].
    #[arg(long, value_name = "R,G,B", value_parser = args::color)]
    pub(crate) background: Option<Vec3>,
    /// A ground grid under the model (on the plane through its lowest point across the up
    /// axis, lines a power of ten apart), as viewers draw one. Drawn by the rasterizer.
    #[arg(long)]
    pub(crate) grid: bool,
    /// The world's axes from the origin (X red, Y green, Z blue), as long as the model is
    /// wide. Drawn by the rasterizer.
    #[arg(long)]
    pub(crate) axes: bool,
    /// See the scene through the N-th camera the models bring (from 0).
    #[arg(long, value_name = "N", conflicts_with_all = ["auto_camera", "eye", "target", "azimuth", "elevation", "distance"])]
    pub(crate) camera: Option<usize>,
    /// Camera position [default: the automatic camera's, framing everything].
    #[arg(long, value_name = "X,Y,Z", value_parser = args::vec3, allow_hyphen_values = true)]
    pub(crate) eye: Option<Vec3>,
    /// The point the camera looks at [default: the centre of the bounds].
    #[arg(long, value_name = "X,Y,Z", value_parser = args::vec3, allow_hyphen_values = true)]
    pub(crate) target: Option<Vec3>,
    /// The direction that is up on screen [default: the up axis].
    #[arg(long, value_name = "X,Y,Z", value_parser = args::vec3, allow_hyphen_values = true)]
    pub(crate) up: Option<Vec3>,
    /// Vertical field of view in degrees [default: 40, or the file camera's].
    #[arg(long, value_name = "DEG", value_parser = args::yfov)]
    pub(crate) yfov: Option<f32>,
    /// Orbit: the eye's angle about the up axis, from the front (+Z; −Y when Z is up),
    /// positive toward +X [default: 28.8].
    #[arg(long, value_name = "DEG", value_parser = args::degrees, conflicts_with = "eye")]
    pub(crate) azimuth: Option<f32>,
    /// Orbit: the eye's angle above the horizon, −90 to 90 [default: 21.5].
    #[arg(long, value_name = "DEG", value_parser = args::elevation, conflicts_with = "eye")]
    pub(crate) elevation: Option<f32>,
    /// Orbit: the eye's distance from the target [default: the distance that frames
    /// everything from that direction].
    #[arg(long, value_name = "D", value_parser = args::positive, conflicts_with = "eye")]
    pub(crate) distance: Option<f32>,
    /// The world's up axis: +y (glTF), or +z for models authored Z-up (STL and many CAD
    /// files); also -y, ±x, -z [default: +y].
    #[arg(long, value_name = "AXIS", ignore_case = true, allow_hyphen_values = true, value_parser = mode_parser!(UpAxis))]
    pub(crate) up_axis: Option<UpAxis>,
    /// Worker threads [default: one per core]. The image is the same for any number.
    #[arg(long, value_parser = args::threads)]
    pub(crate) threads: Option<usize>,
    /// Renderer: raster (the rasterizer, shadow maps) or raytrace (a BVH, shadow rays and
    /// traced mirror reflections) [default: raster].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(Backend))]
    pub(crate) backend: Option<Backend>,
    /// The rasterizer's hidden-surface removal: zbuffer, or bsp (a BSP tree drawn back to
    /// front without a depth test: the painter's algorithm) [default: zbuffer].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(Visibility))]
    pub(crate) visibility: Option<Visibility>,
    /// The ray tracer's spatial structure: bvh, grid or kdtree; each gives the same image
    /// [default: bvh].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(AccelKind))]
    pub(crate) accel: Option<AccelKind>,
    /// The ray tracer's deepest chain of mirror reflections, 0 to 64 [default: 4].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(0..=64))]
    pub(crate) max_depth: Option<u32>,
    /// The ray tracer's environment lighting: 0 uses the environment's SH irradiance (as the
    /// rasterizer does); N > 0 integrates it by Monte Carlo with N shadow rays a shading point,
    /// so the scene's own occlusion of the sky is seen [default: 0].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(0..=65536))]
    pub(crate) env_samples: Option<u32>,
    /// Seed of the ray tracer's sample jitter (the image is the same for the same seed)
    /// [default: 0].
    #[arg(long)]
    pub(crate) seed: Option<u64>,
    /// Refuse an input that gives warnings (a texture cut short, a material not found, …):
    /// exit 1 with them, before rendering.
    #[arg(long)]
    pub(crate) strict: bool,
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

pub(crate) fn load(args: &SceneArgs, limits: &Limits) -> Result<SceneDescription> {
    let Some(input) = &args.input else {
        let mut scene = tessera::demo::demo_scene()?;
        place_camera(&mut scene, args, "the demo")?;
        return Ok(scene);
    };
    let is_toml = input
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    if is_toml {
        let mut scene = load_scene_file(input, limits)?;
        place_camera(&mut scene, args, &input.display().to_string())?;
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

/// Camera options on a scene that has its camera (a scene file, the demo) replace it
/// (framed as for a model) or, a field of view alone, change it; the scene's lights stay as
/// they are.
fn place_camera(scene: &mut SceneDescription, args: &SceneArgs, name: &str) -> Result<()> {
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
        scene.camera = picked.map_err(|e| anyhow::anyhow!("{name}: camera: {e}"))?;
    }
    Ok(())
}

/// The scene's own orbit controls with the command line's on top, field by field.
pub(crate) fn merged_controls(scene: &CameraControls, args: &SceneArgs) -> CameraControls {
    let a = camera_controls(args);
    CameraControls {
        eye: a.eye.or(scene.eye),
        target: a.target.or(scene.target),
        up: a.up.or(scene.up),
        yfov_deg: a.yfov_deg.or(scene.yfov_deg),
        azimuth_deg: a.azimuth_deg.or(scene.azimuth_deg),
        elevation_deg: a.elevation_deg.or(scene.elevation_deg),
        distance: a.distance.or(scene.distance),
        up_axis: a.up_axis.or(scene.up_axis),
    }
}

/// The camera options as the library's controls.
pub(crate) fn camera_controls(args: &SceneArgs) -> CameraControls {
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
    args: &SceneArgs,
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

/// Loads the scene and applies every option to it; warnings are printed unless `quiet`
/// (and are errors with `--strict`). The guides (`--grid`, `--axes` or the file's `grid`,
/// `axes`) are recorded in `output` and, `with_guides`, added to the lines drawn.
pub(crate) fn prepare(
    args: &SceneArgs,
    ctx: &Ctx,
    quiet: bool,
    with_guides: bool,
) -> Result<SceneDescription> {
    let mut limits = ctx.limits;
    if let Some(a) = args.crease_angle {
        limits.crease_angle_deg = a;
    }
    let mut scene = load(args, &limits)?;
    let s = &mut scene.settings;
    apply_size(s, args, scene.camera.camera.aspect());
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
    if !quiet {
        for w in &scene.warnings {
            eprintln!("warning: {w}");
        }
    }
    scene.output.grid |= args.grid;
    scene.output.axes |= args.axes;
    if with_guides {
        let up = args.up_axis.or(scene.controls.up_axis).unwrap_or_default();
        let guides = guides(&scene.draw, up, scene.output.grid, scene.output.axes);
        scene.draw.lines.extend(guides);
    }
    Ok(scene)
}

/// The guide lines asked for: a ground grid under what is drawn (across the up axis) and the
/// world's axes as long as the scene is wide.
pub(crate) fn guides(
    draw: &tessera::scene::DrawList,
    up_axis: UpAxis,
    grid: bool,
    axes: bool,
) -> Vec<(Vec3, Vec3, tessera::math::Color)> {
    let mut guides = Vec::new();
    if grid {
        guides.extend(tessera::scene::guides::ground_grid(draw, up_axis.up()));
    }
    if axes {
        let b = draw.bounds();
        let length = if b.is_empty() {
            1.0
        } else {
            (b.max - b.min).max_element().max(1e-6)
        };
        guides.extend(tessera::scene::guides::axes(length));
    }
    guides
}
