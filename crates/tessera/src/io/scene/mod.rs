//! The TOML scene file: places models and generated shapes, the camera, lights and materials,
//! and the render settings. docs/scene-file.md documents every key with a complete example; the
//! built-in demo ([`crate::demo`]) is itself a scene file.
//!
//! Unknown keys are errors (a misspelt key should not be silently ignored). Relative paths are
//! resolved against the scene file's folder.

mod camera;
mod kinds;
mod lights;
mod materials;
mod objects;
mod schema;
mod settings;
mod shapes;

pub use camera::{auto_camera, frame_camera, turntable, CameraControls, UpAxis};
pub use lights::{default_lights, environment_from_image};

use crate::io::{self, Limits};
use crate::output::ColorSpace;
use crate::render::RenderSettings;
use crate::scene::{DrawList, PlacedCamera};
use crate::{Error, Result};
use camera::camera;
use lights::{environment, light};
use schema::SceneFile;
use settings::render_settings;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A scene ready to render: what to draw, from where, and how.
#[derive(Clone, Debug)]
pub struct SceneDescription {
    pub draw: DrawList,
    pub camera: PlacedCamera,
    pub settings: RenderSettings,
    pub color_space: ColorSpace,
    pub warnings: Vec<String>,
    /// The lights are the default key and fill light made for `camera` (none were given):
    /// a front end that moves the camera makes them again for the new one.
    pub default_lights: bool,
    /// What the file asks a front end for besides the image (guides, alpha, a turntable,
    /// AOVs, JPEG quality); the command line's options add to it.
    pub output: OutputRequest,
    /// The orbit the file's camera was framed with (empty when it gives eye and target or
    /// names a model's camera): a turntable starts from it.
    pub controls: CameraControls,
}

/// The `[render]` keys that ask a front end for more than the frame: each is the command
/// line's option of the same name (`grid = true` is `--grid`, `aov = ["depth"]` is
/// `--aov depth`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OutputRequest {
    /// A ground grid under the scene.
    pub grid: bool,
    /// The world's axes.
    pub axes: bool,
    /// Alpha where no surface is.
    pub transparent: bool,
    /// Views around the target: 1 to 3600.
    pub turntable: Option<u32>,
    /// Output variables besides the colour.
    pub aovs: Vec<crate::raytrace::aov::Aov>,
    /// JPEG quality, 1 to 100.
    pub quality: Option<u8>,
}

/// The largest scene file read (it is text: 64 MiB is far more than any scene needs).
const MAX_SCENE_FILE: u64 = 64 << 20;

/// Reads a scene file.
pub fn load_scene_file(path: &Path, limits: &Limits) -> Result<SceneDescription> {
    let bytes = io::read_file(path, MAX_SCENE_FILE)?;
    let text = String::from_utf8(bytes)
        .map_err(|e| Error::invalid(path, "scene file", format!("is not UTF-8 text ({e})")))?;
    let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    parse_scene(&text, path, &base, limits)
}

/// Parses scene-file text; `name` names it in errors, `base` resolves relative paths.
///
/// # Example
///
/// ```
/// use std::path::Path;
///
/// let text = r#"
/// [render]
/// width = 64
/// height = 48
/// [[material]]
/// name = "red"
/// model = "blinn-phong"
/// base_color = [0.8, 0.1, 0.1]
/// [[object]]
/// shape = "sphere"
/// material = "red"
/// "#;
/// let limits = tessera::io::Limits::default();
/// let scene = tessera::io::scene::parse_scene(text, Path::new("inline.toml"), Path::new("."), &limits)?;
/// assert_eq!(scene.settings.width, 64);
/// assert!(scene.default_lights, "no light was given: a key and a fill light");
/// let (frame, _) = tessera::render::render(&scene.draw, &scene.camera, &scene.settings, None)?;
/// assert_eq!(frame.pixels.len(), 64 * 48);
/// // A misspelt key is an error that names it.
/// let bad = tessera::io::scene::parse_scene("[render]\nwidht = 3\n", Path::new("bad.toml"), Path::new("."), &limits);
/// assert!(bad.unwrap_err().to_string().contains("widht"));
/// # Ok::<(), tessera::Error>(())
/// ```
pub fn parse_scene(
    text: &str,
    name: &Path,
    base: &Path,
    limits: &Limits,
) -> Result<SceneDescription> {
    let f: SceneFile = toml::from_str(text).map_err(|e| {
        Error::invalid(
            name,
            "scene file",
            e.to_string().trim_end().replace('\n', "\n  "),
        )
    })?;
    // TOML has nan and inf, and a number past f32's range becomes infinite once read: none
    // of them is a value any key takes.
    if let Ok(v) = toml::from_str::<toml::Value>(text) {
        if let Some((key, x)) = first_non_finite(&v, String::new()) {
            return Err(Error::invalid(
                name,
                &key,
                format!("is {x:e}: every number must be finite and within f32's range (±3.4e38)"),
            ));
        }
    }
    let mut warnings = Vec::new();

    let (s, color_space) = render_settings(&f.render, name)?;
    let r = &f.render;
    let srgb = color_space == ColorSpace::Srgb;
    let materials = materials::materials(&f.materials, name, base, srgb, limits, &mut warnings)?;
    let mut draw = objects::objects(&f.objects, &materials, name, base, limits, &mut warnings)?;

    // Lights from the file come after those the models bring.
    for (i, l) in f.lights.iter().enumerate() {
        draw.lights.push(light(l, &format!("light {i}"), name)?);
    }
    let aspect = s.width as f32 / s.height as f32;
    let camera = match &f.camera {
        Some(c) => camera(c, &draw, name, aspect)?,
        None => match draw.cameras.first() {
            Some(c) => c.clone(),
            None => auto_camera(&draw, aspect),
        },
    };
    let defaulted = draw.lights.is_empty() && r.default_lights.unwrap_or(true);
    if defaulted {
        draw.lights = default_lights(&camera);
    }
    if let Some(e) = &f.environment {
        draw.environment = Some(Arc::new(environment(
            e,
            name,
            base,
            srgb,
            limits,
            &mut warnings,
        )?));
    }
    warnings.extend(
        draw.make_finite()
            .into_iter()
            .map(|w| format!("{}: {w}", name.display())),
    );
    draw.prepare_tangents();
    Ok(SceneDescription {
        draw,
        camera,
        settings: s,
        color_space,
        warnings,
        default_lights: defaulted,
        output: settings::output_request(r, name)?,
        controls: match &f.camera {
            Some(c) => camera::controls(c, name)?,
            None => CameraControls::default(),
        },
    })
}

/// The first number in `v` that is not finite or not within f32's range, with its key path
/// (`light 2.intensity`, `object 0.position[1]`).
fn first_non_finite(v: &toml::Value, path: String) -> Option<(String, f64)> {
    match v {
        toml::Value::Float(x) if !x.is_finite() || x.abs() > f32::MAX as f64 => Some((path, *x)),
        toml::Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, x)| first_non_finite(x, format!("{path}[{i}]"))),
        toml::Value::Table(t) => t.iter().find_map(|(k, x)| {
            // Arrays of tables read as their element names: `light 2`, `object 0`.
            let key = if path.is_empty() {
                k.clone()
            } else {
                format!("{path}.{k}")
            };
            match x {
                toml::Value::Array(items) if items.iter().all(|i| i.is_table()) => {
                    let el = k.trim_end_matches('s');
                    items.iter().enumerate().find_map(|(i, x)| {
                        let base = if path.is_empty() {
                            format!("{el} {i}")
                        } else {
                            format!("{path}.{el} {i}")
                        };
                        first_non_finite(x, base)
                    })
                }
                _ => first_non_finite(x, key),
            }
        }),
        _ => None,
    }
}

/// Which camera a model file is seen through: its own N-th (by default the first, if it has
/// one), or the automatic one (`auto`, or when the file has none) with `controls` applied.
/// Controls that place the camera imply the automatic one; a field of view alone also
/// applies to the file's camera.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CameraChoice {
    pub auto: bool,
    pub index: Option<usize>,
    pub controls: CameraControls,
}

/// A model file given directly: its own camera (the first) or one framing its bounds, its own
/// lights or a default key and fill light.
/// With `auto_camera` the file's cameras are ignored.
pub fn scene_from_model(
    path: &Path,
    settings: RenderSettings,
    limits: &Limits,
    auto: bool,
) -> Result<SceneDescription> {
    scene_from_model_with(
        path,
        settings,
        limits,
        &CameraChoice {
            auto,
            ..Default::default()
        },
    )
}

/// [`scene_from_model`] seen through the camera `choice` names.
pub fn scene_from_model_with(
    path: &Path,
    settings: RenderSettings,
    limits: &Limits,
    choice: &CameraChoice,
) -> Result<SceneDescription> {
    let loaded = io::load_model(path, limits)?;
    let mut draw = loaded
        .scene
        .flatten()
        .map_err(|e| Error::invalid(path, "node hierarchy", e.to_string()))?;
    if draw.instances.is_empty() && draw.lines.is_empty() {
        return Err(Error::invalid(path, "scene", "has nothing to draw"));
    }
    let aspect = settings.width as f32 / settings.height as f32;
    let camera =
        pick_camera(&draw, aspect, choice).map_err(|e| Error::invalid(path, "camera", e))?;
    let defaulted = draw.lights.is_empty();
    if defaulted {
        draw.lights = default_lights(&camera);
    }
    let mut warnings = loaded.warnings;
    warnings.extend(
        draw.make_finite()
            .into_iter()
            .map(|w| format!("{}: {w}", path.display())),
    );
    draw.prepare_tangents();
    Ok(SceneDescription {
        draw,
        camera,
        settings,
        color_space: ColorSpace::Srgb,
        warnings,
        default_lights: defaulted,
        output: OutputRequest::default(),
        controls: choice.controls,
    })
}

/// The camera `choice` names among `draw`'s cameras and the automatic one.
pub fn pick_camera(
    draw: &DrawList,
    aspect: f32,
    choice: &CameraChoice,
) -> std::result::Result<PlacedCamera, String> {
    if let Some(i) = choice.index {
        let c = draw.cameras.get(i).cloned().ok_or_else(|| {
            format!(
                "camera {i} was asked for, but the file has {} (numbered from 0)",
                draw.cameras.len()
            )
        })?;
        return choice.controls.with_fov(c);
    }
    match draw.cameras.first() {
        Some(c) if !choice.auto && !choice.controls.places() => choice.controls.with_fov(c.clone()),
        _ => frame_camera(draw, aspect, &choice.controls),
    }
}

pub(super) fn resolve(base: &Path, file: &str) -> PathBuf {
    let p = Path::new(file);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}
