//! The TOML scene file: places models and generated shapes, the camera, lights and materials,
//! and the render settings. The README documents every key with a complete example; the
//! built-in demo ([`crate::demo`]) is itself a scene file.
//!
//! Unknown keys are errors (a misspelt key should not be silently ignored). Relative paths are
//! resolved against the scene file's folder.

use crate::io::{self, Limits};
use crate::math::{Mat3, Mat4, Vec3, Vec4};
use crate::mesh::generate;
use crate::output::ColorSpace;
use crate::raster::{Cull, Interpolation};
use crate::render::RenderSettings;
use crate::scene::camera::look_at;
use crate::scene::light::{Pcf, ShadowFit, ShadowSettings};
use crate::scene::material::{
    BumpMap, Channel, MapSource, NormalMap, NormalSpace, ParamMap, ShininessMapping,
};
use crate::scene::{
    Camera, DrawList, Light, LightKind, Material, PlacedCamera, Projection, TextureBinding,
};
use crate::shading::{NormalMode, ShadingModel};
use crate::texture::{
    test_image, DownsampleFilter, Filter, Layout, LodMetric, MipMap, Sampler, Space, TexCoordFn,
    Texture, Wrap,
};
use crate::{Error, Result};
use serde::Deserialize;
use std::collections::HashMap;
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
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    #[serde(default)]
    render: RenderSection,
    camera: Option<CameraSection>,
    #[serde(default, rename = "light")]
    lights: Vec<LightSection>,
    #[serde(default, rename = "material")]
    materials: Vec<MaterialSection>,
    #[serde(default, rename = "object")]
    objects: Vec<ObjectSection>,
    environment: Option<EnvironmentSection>,
}

/// `[environment]`: the map (`image`, a texture section: a latitude–longitude `file` or
/// `builtin = "sky"`, or a cube), its intensity, rotation about +Y and uses.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct EnvironmentSection {
    image: TextureSection,
    intensity: Option<f32>,
    rotate_deg: Option<f32>,
    background: Option<bool>,
    diffuse: Option<bool>,
    /// Mirror the map left–right: cubemaps follow OpenGL's face table, which is left-handed
    /// (seen from inside in our right-handed world their images read mirrored); skyboxes
    /// authored for a right-handed viewer need this.
    mirror_x: Option<bool>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct RenderSection {
    width: Option<u32>,
    height: Option<u32>,
    spp: Option<u32>,
    normals: Option<String>,
    interpolation: Option<String>,
    cull: Option<String>,
    shading: Option<String>,
    filter: Option<String>,
    background: Option<[f32; 3]>,
    ambient: Option<[f32; 3]>,
    color_space: Option<String>,
    default_lights: Option<bool>,
    lines: Option<LinesSection>,
    /// Shadow maps for every light without its own `shadow` set-up.
    shadows: Option<ShadowSpec>,
}

/// `shadow = true` (defaults) or a table of settings.
#[derive(Deserialize, Debug, Clone)]
#[serde(untagged)]
enum ShadowSpec {
    On(bool),
    Table(ShadowSection),
}

#[derive(Deserialize, Debug, Clone, Default)]
#[serde(deny_unknown_fields)]
struct ShadowSection {
    resolution: Option<u32>,
    bias: Option<f32>,
    slope_bias: Option<f32>,
    /// An odd kernel size (box PCF) or "poisson".
    pcf: Option<PcfSpec>,
    taps: Option<u32>,
    radius: Option<f32>,
    /// "scene" (default), "view", or "explicit" with center/half_extent/distance/near/far.
    fit: Option<String>,
    center: Option<[f32; 3]>,
    half_extent: Option<f32>,
    distance: Option<f32>,
    near: Option<f32>,
    far: Option<f32>,
}

#[derive(Deserialize, Debug, Clone)]
#[serde(untagged)]
enum PcfSpec {
    Size(u32),
    Name(String),
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct LinesSection {
    silhouettes: Option<bool>,
    creases: Option<bool>,
    crease_angle_deg: Option<f32>,
    boundaries: Option<bool>,
    wireframe: Option<bool>,
    width: Option<f32>,
    color: Option<[f32; 3]>,
    depth_tolerance: Option<f32>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct CameraSection {
    /// Use the n-th camera found in the scene's models instead of eye/target.
    model: Option<usize>,
    eye: Option<[f32; 3]>,
    target: Option<[f32; 3]>,
    up: Option<[f32; 3]>,
    projection: Option<String>,
    yfov_deg: Option<f32>,
    aspect: Option<f32>,
    znear: Option<f32>,
    zfar: Option<f32>,
    xmag: Option<f32>,
    ymag: Option<f32>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct LightSection {
    #[serde(rename = "type")]
    kind: String,
    direction: Option<[f32; 3]>,
    position: Option<[f32; 3]>,
    color: Option<[f32; 3]>,
    intensity: Option<f32>,
    range: Option<f32>,
    inner_cone_deg: Option<f32>,
    outer_cone_deg: Option<f32>,
    shadow: Option<ShadowSpec>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct MaterialSection {
    name: String,
    model: Option<String>,
    base_color: Option<Vec<f32>>,
    specular: Option<Spec>,
    shininess: Option<f32>,
    metal: Option<bool>,
    normals: Option<String>,
    texture: Option<TextureSection>,
    procedural: Option<ProceduralSection>,
    /// Maps of §11.4.1–11.4.2 (a texture section, or `procedural = { … }` inside it).
    specular_map: Option<TextureSection>,
    shininess_map: Option<TextureSection>,
    occlusion_map: Option<TextureSection>,
    emission: Option<[f32; 3]>,
    emission_map: Option<TextureSection>,
    normal_map: Option<TextureSection>,
    bump_map: Option<TextureSection>,
    /// Mirror reflection k_m of the environment (§11.4.5).
    reflectivity: Option<Spec>,
    /// Environment reflection blurred to the material's exponent instead of a mirror.
    glossy: Option<bool>,
    lines: Option<bool>,
    cool: Option<[f32; 3]>,
    warm: Option<[f32; 3]>,
    gooch_alpha: Option<f32>,
    gooch_beta: Option<f32>,
    bands: Option<u32>,
}

/// A colour given as one number (grey) or RGB.
#[derive(Deserialize, Debug, Clone, Copy)]
#[serde(untagged)]
enum Spec {
    Grey(f32),
    Rgb([f32; 3]),
}

impl Spec {
    fn rgb(self) -> Vec3 {
        match self {
            Spec::Grey(g) => Vec3::splat(g),
            Spec::Rgb(c) => Vec3::from_array(c),
        }
    }
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct TextureSection {
    file: Option<String>,
    /// One image holding six cube faces (see `cube_layout`).
    cube: Option<String>,
    cube_layout: Option<String>,
    /// Six face images in GL order: +x −x +y −y +z −z.
    cube_faces: Option<Vec<String>>,
    builtin: Option<String>,
    size: Option<u32>,
    squares: Option<u32>,
    colors: Option<[[f32; 3]; 2]>,
    filter: Option<String>,
    wrap: Option<String>,
    wrap_u: Option<String>,
    wrap_v: Option<String>,
    uv_set: Option<usize>,
    coords: Option<String>,
    space: Option<String>,
    /// Rows of the 4×4 matrix of a geometric coordinate function.
    matrix: Option<[[f32; 4]; 4]>,
    mip_filter: Option<String>,
    layout: Option<String>,
    max_aniso: Option<f32>,
    lod_bias: Option<f32>,
    min_lod: Option<f32>,
    max_lod: Option<f32>,
    border: Option<[f32; 4]>,
    lod_metric: Option<String>,
    offset: Option<[f32; 2]>,
    scale: Option<[f32; 2]>,
    rotation_deg: Option<f32>,
    // Parameter maps (§11.4): which channel, inverted, or a procedural source instead of an
    // image; the bump/occlusion strength or normal-map scale; the exponent range.
    channel: Option<String>,
    invert: Option<bool>,
    procedural: Option<ProceduralSection>,
    strength: Option<f32>,
    normal_space: Option<String>,
    range: Option<[f32; 2]>,
    roughness: Option<f32>,
    /// builtin = "bumps-normal": the relief depth per unit of (u, v).
    depth: Option<f32>,
    /// builtin = "tiles": fine checks per tile.
    sub: Option<u32>,
    /// Displacement: subdivision levels, or the longest edge wanted (object units).
    subdivide: Option<u32>,
    max_edge: Option<f32>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct ProceduralSection {
    #[serde(rename = "type")]
    kind: String,
    noise: Option<String>,
    seed: Option<u64>,
    mapping: Option<String>,
    contrast: Option<f32>,
    width: Option<f32>,
    octaves: Option<u32>,
    k1: Option<f32>,
    k2: Option<f32>,
    colors: Option<[[f32; 3]; 2]>,
    dimension: Option<String>,
    space: Option<String>,
    scale: Option<f32>,
    matrix: Option<[[f32; 4]; 4]>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct ObjectSection {
    shape: Option<String>,
    file: Option<String>,
    radius: Option<f32>,
    segments: Option<u32>,
    rings: Option<u32>,
    major: Option<f32>,
    minor: Option<f32>,
    size: Option<f32>,
    divisions: Option<u32>,
    uv_scale: Option<f32>,
    translate: Option<[f32; 3]>,
    rotate_deg: Option<[f32; 3]>,
    scale: Option<Scale>,
    material: Option<String>,
    /// Merge vertices closer than this (0: only identical positions).
    weld: Option<f32>,
    /// Assign UV set 0 from a coordinate function: spherical, cylindrical or planar.
    uv: Option<String>,
    /// Rows of that function's matrix (default: the identity; spherical and cylindrical maps
    /// have their pole along z).
    uv_matrix: Option<[[f32; 4]; 4]>,
    /// "fixed" (default) duplicates vertices along the seam; "broken" keeps them shared.
    uv_seams: Option<String>,
    /// bumpy_sphere: grid size and UV repeats; quad: half side; screen_stack: quad count, the
    /// camera's aspect, vertical field of view and z.
    slices: Option<u32>,
    stacks: Option<u32>,
    repeat: Option<[f32; 2]>,
    half: Option<f32>,
    count: Option<u32>,
    aspect: Option<f32>,
    fov_deg: Option<f32>,
    eye_z: Option<f32>,
    /// Displacement map (§11.4.3): a texture section (or `procedural`) with `strength`,
    /// `subdivide` levels or `max_edge`.
    displacement: Option<TextureSection>,
}

#[derive(Deserialize, Debug, Clone, Copy)]
#[serde(untagged)]
enum Scale {
    Uniform(f32),
    Axes([f32; 3]),
}

fn parse_enum<T: std::str::FromStr<Err = crate::mode::ModeError>>(
    v: &Option<String>,
    what: &str,
    file: &Path,
) -> Result<Option<T>> {
    match v {
        None => Ok(None),
        Some(s) => s
            .parse::<T>()
            .map(Some)
            .map_err(|e| Error::invalid(file, what, e.to_string())),
    }
}

/// Reads a scene file.
pub fn load_scene_file(path: &Path, limits: &Limits) -> Result<SceneDescription> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    parse_scene(&text, path, &base, limits)
}

/// Parses scene-file text; `name` names it in errors, `base` resolves relative paths.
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
    let mut warnings = Vec::new();

    // Render settings over the defaults.
    let r = &f.render;
    let mut s = RenderSettings::default();
    if let Some(w) = r.width {
        s.width = w;
    }
    if let Some(h) = r.height {
        s.height = h;
    }
    if let Some(n) = r.spp {
        s.spp = n;
    }
    if let Some(n) = parse_enum::<NormalMode>(&r.normals, "render.normals", name)? {
        s.normals = n;
    }
    if let Some(i) = parse_enum::<Interpolation>(&r.interpolation, "render.interpolation", name)? {
        s.interpolation = i;
    }
    if let Some(c) = parse_enum::<Cull>(&r.cull, "render.cull", name)? {
        s.cull = c;
    }
    s.shading_override = parse_enum::<ShadingModel>(&r.shading, "render.shading", name)?;
    s.filter_override = parse_enum::<Filter>(&r.filter, "render.filter", name)?;
    if let Some(b) = r.background {
        s.background = Vec3::from_array(b);
    }
    if let Some(a) = r.ambient {
        s.ambient = Vec3::from_array(a);
    }
    s.shadows = shadow_settings(r.shadows.as_ref(), "render", name)?;
    if let Some(l) = &r.lines {
        let d = crate::raster::lines::LineSettings::default();
        s.lines = crate::raster::lines::LineSettings {
            silhouettes: l.silhouettes.unwrap_or(false),
            creases: l.creases.unwrap_or(false),
            crease_angle_deg: l.crease_angle_deg.unwrap_or(d.crease_angle_deg),
            boundaries: l.boundaries.unwrap_or(false),
            wireframe: l.wireframe.unwrap_or(false),
            width: l.width.unwrap_or(d.width).clamp(0.0, 64.0),
            color: l.color.map(Vec3::from_array).unwrap_or(d.color),
            depth_tolerance: l.depth_tolerance.unwrap_or(d.depth_tolerance).max(0.0),
        };
    }
    let color_space =
        parse_enum::<ColorSpace>(&r.color_space, "render.color_space", name)?.unwrap_or_default();
    let srgb = color_space == ColorSpace::Srgb;

    // Materials by name.
    let mut materials: HashMap<String, Arc<Material>> = HashMap::new();
    for (i, m) in f.materials.iter().enumerate() {
        let el = format!("material {i} ('{}')", m.name);
        let mut mat = Material {
            name: m.name.clone(),
            ..Default::default()
        };
        if let Some(model) = parse_enum::<ShadingModel>(&m.model, &el, name)? {
            mat.model = model;
        }
        if let Some(c) = &m.base_color {
            mat.base_color = match c.as_slice() {
                [r, g, b] => Vec4::new(*r, *g, *b, 1.0),
                [r, g, b, a] => Vec4::new(*r, *g, *b, *a),
                _ => return Err(Error::invalid(name, &el, "base_color needs 3 or 4 numbers")),
            };
        }
        if let Some(sp) = m.specular {
            mat.specular = sp.rgb();
        }
        if let Some(p) = m.shininess {
            mat.shininess = p;
        }
        mat.metal = m.metal.unwrap_or(false);
        mat.normals = parse_enum::<NormalMode>(&m.normals, &el, name)?;
        mat.lines = m.lines.unwrap_or(true);
        if let Some(c) = m.cool {
            mat.cool = Vec3::from_array(c);
        }
        if let Some(c) = m.warm {
            mat.warm = Vec3::from_array(c);
        }
        mat.gooch_alpha = m.gooch_alpha.unwrap_or(0.0);
        mat.gooch_beta = m.gooch_beta.unwrap_or(0.0);
        mat.bands = m.bands.unwrap_or(3).clamp(2, 64);
        if let Some(t) = &m.texture {
            mat.base_color_texture = Some(texture_binding(t, &el, name, base, srgb, limits)?);
            if m.base_color.is_none() {
                mat.base_color = Vec4::ONE;
            }
        }
        if let Some(pr) = &m.procedural {
            mat.base_color_procedural = Some(procedural_binding(pr, &el, name)?);
            if m.base_color.is_none() {
                mat.base_color = Vec4::ONE;
            }
        }
        let map = |t: &TextureSection, what: &str, srgb_map: bool| {
            param_map(
                t,
                &format!("{el} {what}"),
                name,
                base,
                srgb_map && srgb,
                limits,
            )
        };
        if let Some(t) = &m.specular_map {
            mat.specular_map = Some(map(t, "specular_map", true)?);
        }
        if let Some(t) = &m.shininess_map {
            let pm = map(t, "shininess_map", false)?;
            let mapping = match (t.range, t.roughness) {
                (Some(_), Some(_)) => {
                    return Err(Error::invalid(
                        name,
                        &el,
                        "shininess_map takes 'range' or 'roughness', not both",
                    ))
                }
                (_, Some(f)) => ShininessMapping::Roughness { factor: f },
                (r, None) => {
                    let [lo, hi] = r.unwrap_or([1.0, mat.shininess]);
                    if !(lo > 0.0 && hi > 0.0) {
                        return Err(Error::invalid(
                            name,
                            &el,
                            "shininess_map range must be positive",
                        ));
                    }
                    ShininessMapping::Range { lo, hi }
                }
            };
            mat.shininess_map = Some((pm, mapping));
        }
        if let Some(t) = &m.occlusion_map {
            mat.occlusion_map = Some((map(t, "occlusion_map", false)?, t.strength.unwrap_or(1.0)));
        }
        if let Some(e) = m.emission {
            mat.emission = Vec3::from_array(e);
        }
        if let Some(t) = &m.emission_map {
            mat.emission_map = Some(map(t, "emission_map", true)?);
            if m.emission.is_none() {
                mat.emission = Vec3::ONE;
            }
        }
        if let Some(t) = &m.normal_map {
            let el = format!("{el} normal_map");
            if t.procedural.is_some() {
                return Err(Error::invalid(
                    name,
                    &el,
                    "a normal map is an image; use bump_map for a procedural height",
                ));
            }
            let space = match t.normal_space.as_deref().unwrap_or("tangent") {
                "tangent" => NormalSpace::Tangent,
                "object" => NormalSpace::Object,
                other => {
                    return Err(Error::invalid(
                        name,
                        &el,
                        format!("unknown normal_space '{other}' (expected tangent or object)"),
                    ))
                }
            };
            mat.normal_map = Some(NormalMap {
                texture: texture_binding(t, &el, name, base, false, limits)?,
                space,
                scale: t.strength.unwrap_or(1.0),
            });
        }
        if let Some(t) = &m.bump_map {
            let height = map(t, "bump_map", false)?;
            mat.bump_map = Some(BumpMap {
                height,
                strength: t.strength.unwrap_or(0.05),
            });
        }
        if let Some(k) = m.reflectivity {
            mat.reflectivity = k.rgb();
        }
        mat.glossy_reflection = m.glossy.unwrap_or(false);
        if materials.insert(m.name.clone(), Arc::new(mat)).is_some() {
            return Err(Error::invalid(
                name,
                &el,
                "a material of this name is already defined",
            ));
        }
    }

    // Objects.
    let mut draw = DrawList::default();
    for (i, o) in f.objects.iter().enumerate() {
        let el = format!("object {i}");
        let override_mat = match &o.material {
            Some(m) => Some(materials.get(m).cloned().ok_or_else(|| {
                Error::invalid(name, &el, format!("material '{m}' is not defined"))
            })?),
            None => None,
        };
        let mut scene = match (&o.shape, &o.file) {
            (Some(shape), None) => {
                // Triangles the generator will make, checked against the element limit before
                // it allocates (a scene file is text: `segments = 4000000000` is one line).
                let tris: u64 = {
                    let seg = |d: u32| o.segments.unwrap_or(d).max(3) as u64;
                    let rings = |d: u32| o.rings.unwrap_or(d).max(2) as u64;
                    match shape.as_str() {
                        "sphere" => 2 * seg(64) * rings(32),
                        "torus" => 2 * seg(96) * rings(48),
                        "plane" => 2 * (o.divisions.unwrap_or(1).max(1) as u64).pow(2),
                        "cylinder" | "tube" => 4 * seg(48),
                        "mobius" => 4 * seg(64),
                        "bumpy_sphere" => {
                            2 * o.slices.unwrap_or(1000) as u64 * o.stacks.unwrap_or(501) as u64
                        }
                        _ => 0,
                    }
                };
                if tris > limits.max_elements {
                    return Err(Error::limit(
                        name,
                        format!("{el}: shape '{shape}' of {tris} triangles"),
                        limits.max_elements,
                    ));
                }
                let mesh = match shape.as_str() {
                    "sphere" => generate::uv_sphere(
                        o.radius.unwrap_or(1.0),
                        o.segments.unwrap_or(64),
                        o.rings.unwrap_or(32),
                    ),
                    "torus" => generate::torus(
                        o.major.unwrap_or(1.0),
                        o.minor.unwrap_or(0.3),
                        o.segments.unwrap_or(96),
                        o.rings.unwrap_or(48),
                    ),
                    "plane" => generate::plane(
                        o.size.unwrap_or(2.0),
                        o.divisions.unwrap_or(1),
                        o.uv_scale.unwrap_or(1.0),
                    ),
                    "cube" => generate::cube(o.size.unwrap_or(1.0)),
                    "icosphere" => generate::icosphere_textured(o.radius.unwrap_or(1.0), o.divisions.unwrap_or(3).min(7)),
                    "cylinder" => generate::cylinder_textured(o.radius.unwrap_or(1.0), o.size.unwrap_or(2.0), o.segments.unwrap_or(48), true),
                    "tube" => generate::cylinder_textured(o.radius.unwrap_or(1.0), o.size.unwrap_or(2.0), o.segments.unwrap_or(48), false),
                    "mobius" => generate::mobius_textured(o.radius.unwrap_or(1.0), o.size.unwrap_or(0.5), o.segments.unwrap_or(64)),
                    // The benchmark workloads' generators (issue 7; the peer's make_assets.py).
                    "bumpy_sphere" => {
                        let (sl, st) = (o.slices.unwrap_or(1000), o.stacks.unwrap_or(501));
                        if sl as u64 * st as u64 > 16_000_000 {
                            return Err(Error::invalid(name, &el, "slices × stacks is more than 16 million"));
                        }
                        let [u, v] = o.repeat.unwrap_or([8.0, 4.0]);
                        crate::mesh::workloads::bumpy_sphere(sl, st, u, v)
                    }
                    "quad" => crate::mesh::workloads::quad(o.half.unwrap_or(1.0), 0.0, o.uv_scale.unwrap_or(0.25)),
                    "screen_stack" => crate::mesh::workloads::screen_stack(
                        o.count.unwrap_or(64).min(4096),
                        o.aspect.unwrap_or(16.0 / 9.0),
                        o.fov_deg.unwrap_or(60.0),
                        o.eye_z.unwrap_or(5.0),
                    ),
                    other => {
                        return Err(Error::invalid(
                            name,
                            &el,
                            format!(
                                "unknown shape '{other}' (expected sphere, torus, plane, cube, icosphere, cylinder, tube, mobius, bumpy_sphere, quad or screen_stack)"
                            ),
                        ))
                    }
                };
                io::single_scene(mesh)
            }
            (None, Some(file)) => {
                let p = resolve(base, file);
                let loaded = io::load_model(&p, limits)?;
                warnings.extend(loaded.warnings);
                loaded.scene
            }
            _ => {
                return Err(Error::invalid(
                    name,
                    &el,
                    "needs exactly one of 'shape' or 'file'",
                ))
            }
        };
        if o.weld.is_some() || o.uv.is_some() {
            let func = match o.uv.as_deref() {
                None => None,
                Some(kind) => {
                    let m = o
                        .uv_matrix
                        .map(|rows| Mat4::from_cols_array_2d(&rows).transpose())
                        .unwrap_or(Mat4::IDENTITY);
                    Some(match kind {
                        "spherical" => TexCoordFn::Spherical(m),
                        "cylindrical" => TexCoordFn::Cylindrical(m),
                        "planar" => TexCoordFn::Planar(m),
                        other => {
                            return Err(Error::invalid(
                                name,
                                &el,
                                format!(
                                "unknown uv '{other}' (expected spherical, cylindrical or planar)"
                            ),
                            ))
                        }
                    })
                }
            };
            let fix = match o.uv_seams.as_deref().unwrap_or("fixed") {
                "fixed" => true,
                "broken" => false,
                other => {
                    return Err(Error::invalid(
                        name,
                        &el,
                        format!("unknown uv_seams '{other}' (expected fixed or broken)"),
                    ))
                }
            };
            for n in &mut scene.nodes {
                for p in &mut n.primitives {
                    let mut mesh = (*p.mesh).clone();
                    if let Some(eps) = o.weld {
                        mesh = crate::mesh::weld::weld_positions(&mesh, eps.max(0.0)).0;
                    }
                    if let Some(f) = &func {
                        let r = crate::mesh::uv::assign_uvs(&mut mesh, f, fix);
                        if r.seam_triangles > 0 {
                            warnings.push(format!(
                                "{el}: {} triangles cross the uv seam{}",
                                r.seam_triangles,
                                if fix {
                                    format!(" ({} vertices duplicated)", r.added_vertices)
                                } else {
                                    " (left broken)".into()
                                }
                            ));
                        }
                    }
                    p.mesh = Arc::new(mesh);
                }
            }
        }
        if let Some(t) = &o.displacement {
            let el = format!("{el} displacement");
            let height = param_map(t, &el, name, base, false, limits)?;
            let strength = t.strength.unwrap_or(0.1);
            for n in &mut scene.nodes {
                for p in &mut n.primitives {
                    let mut mesh = (*p.mesh).clone();
                    let levels = match (t.subdivide, t.max_edge) {
                        (Some(l), _) => l,
                        (None, Some(e)) => crate::mesh::displace::levels_for_edge(&mesh, e),
                        (None, None) => 0,
                    };
                    let out = (mesh.indices.len() as u128) << (2 * levels.min(32));
                    if out > limits.max_elements as u128 {
                        return Err(Error::limit(
                            name,
                            format!("{el}: tessellation to {out} triangles"),
                            limits.max_elements,
                        ));
                    }
                    mesh = crate::mesh::displace::subdivide(&mesh, levels)
                        .map_err(|e| Error::limit(name, format!("{el}: tessellation"), e))?;
                    crate::mesh::displace::displace(&mut mesh, |_, pos, uv| {
                        strength * displacement_height(&height, pos, uv)
                    });
                    p.mesh = Arc::new(mesh);
                }
            }
        }
        if let Some(m) = &override_mat {
            for n in &mut scene.nodes {
                for p in &mut n.primitives {
                    p.material = m.clone();
                }
            }
        }
        let mut dl = scene
            .flatten()
            .map_err(|e| Error::invalid(name, &el, e.to_string()))?;
        dl.transform(&object_transform(o));
        draw.extend(dl);
    }

    // Lights from the file come after those the models bring.
    for (i, l) in f.lights.iter().enumerate() {
        draw.lights.push(light(l, &format!("light {i}"), name)?);
    }
    let aspect = s.width as f32 / s.height as f32;
    let camera = match &f.camera {
        Some(c) => camera(c, &draw, name)?,
        None => match draw.cameras.first() {
            Some(c) => c.clone(),
            None => auto_camera(&draw, aspect),
        },
    };
    if draw.lights.is_empty() && r.default_lights.unwrap_or(true) {
        draw.lights = default_lights(&camera);
    }
    if let Some(e) = &f.environment {
        draw.environment = Some(Arc::new(environment(e, name, base, srgb, limits)?));
    }
    draw.prepare_tangents();
    Ok(SceneDescription {
        draw,
        camera,
        settings: s,
        color_space,
        warnings,
    })
}

/// A model file given directly: its own camera (the first) or one framing its bounds, its own
/// lights or the default ones.
/// With `auto_camera` the file's cameras are ignored.
pub fn scene_from_model(
    path: &Path,
    settings: RenderSettings,
    limits: &Limits,
    auto: bool,
) -> Result<SceneDescription> {
    let loaded = io::load_model(path, limits)?;
    let mut draw = loaded
        .scene
        .flatten()
        .map_err(|e| Error::invalid(path, "node hierarchy", e.to_string()))?;
    if draw.instances.is_empty() {
        return Err(Error::invalid(path, "scene", "has nothing to draw"));
    }
    let aspect = settings.width as f32 / settings.height as f32;
    let camera = match draw.cameras.first() {
        Some(c) if !auto => c.clone(),
        _ => auto_camera(&draw, aspect),
    };
    if draw.lights.is_empty() {
        draw.lights = default_lights(&camera);
    }
    draw.prepare_tangents();
    Ok(SceneDescription {
        draw,
        camera,
        settings,
        color_space: ColorSpace::Srgb,
        warnings: loaded.warnings,
    })
}

fn resolve(base: &Path, file: &str) -> PathBuf {
    let p = Path::new(file);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}

/// The side of a built-in texture: `size` or `default`, at least 1 and at most the image limit.
fn builtin_size(
    t: &TextureSection,
    default: u32,
    limits: &Limits,
    name: &Path,
    el: &str,
) -> Result<u32> {
    let size = t.size.unwrap_or(default);
    let bytes = size as u64 * size as u64 * 16;
    if bytes > limits.max_image_bytes {
        return Err(Error::limit(
            name,
            format!("{el}: a built-in {size}×{size} texture ({bytes} bytes)"),
            limits.max_image_bytes,
        ));
    }
    if size == 0 || size > limits.max_image_side {
        return Err(Error::invalid(
            name,
            el,
            format!(
                "size {size} is outside 1..={} (the image side limit)",
                limits.max_image_side
            ),
        ));
    }
    Ok(size)
}

fn texture_binding(
    t: &TextureSection,
    el: &str,
    name: &Path,
    base: &Path,
    srgb: bool,
    limits: &Limits,
) -> Result<TextureBinding> {
    let el = format!("{el} texture");
    if t.cube.is_some() || t.cube_faces.is_some() || t.builtin.as_deref() == Some("test-cube") {
        return cube_binding(t, &el, name, base, srgb, limits);
    }
    let texture: Texture = match (&t.file, &t.builtin) {
        (Some(file), None) => io::image::read_texture(&resolve(base, file), srgb, limits)?,
        (None, Some(b)) => match b.as_str() {
            "test-image" => test_image::numbered_test_image(
                builtin_size(t, 512, limits, name, &el)?,
                t.squares.unwrap_or(10).max(1),
            ),
            "checker" | "checkerboard" => {
                let [a, b] = t.colors.unwrap_or([[1.0; 3], [0.0; 3]]);
                let size = builtin_size(t, 512, limits, name, &el)?;
                test_image::checkerboard(
                    size,
                    t.squares.unwrap_or(8),
                    Vec3::from_array(a).extend(1.0),
                    Vec3::from_array(b).extend(1.0),
                )
            }
            "tiles" => {
                let size = builtin_size(t, 1024, limits, name, &el)?;
                test_image::tiles(size, t.squares.unwrap_or(16), t.sub.unwrap_or(8))
            }
            "sky" => {
                let size = builtin_size(t, 1024, limits, name, &el)?;
                test_image::sky(size)
            }
            "bumps-height" | "bumps-normal" => {
                let size = builtin_size(t, 512, limits, name, &el)?;
                let f = t.squares.unwrap_or(8) as f32;
                if t.builtin.as_deref() == Some("bumps-height") {
                    test_image::bumps_height_texture(size, f)
                } else {
                    test_image::bumps_normal_texture(size, f, t.depth.unwrap_or(0.02))
                }
            }
            other => {
                return Err(Error::invalid(
                    name,
                    &el,
                    format!("unknown builtin '{other}' (expected test-image, checker, tiles, sky, bumps-height or bumps-normal)"),
                ))
            }
        },
        _ => {
            return Err(Error::invalid(
                name,
                &el,
                "needs exactly one of 'file' or 'builtin'",
            ))
        }
    };
    let sampler = sampler_of(t, &el, name)?;
    let mip_filter = parse_enum::<DownsampleFilter>(&t.mip_filter, &el, name)?.unwrap_or_default();
    let layout = match t.layout.as_deref() {
        Some("tiled") => Layout::Tiled,
        None | Some("row-major") | Some("rows") => Layout::RowMajor,
        Some(other) => {
            return Err(Error::invalid(
                name,
                &el,
                format!("unknown layout '{other}' (expected tiled or row-major)"),
            ))
        }
    };
    // Exactly 8-bit images (linear 8-bit files, data maps, the built-in checkers and tiles) are
    // held as RGBA8, a quarter of the memory; others stay float.
    let mip = MipMap::new(texture, mip_filter, (sampler.wrap_u, sampler.wrap_v))
        .compact8_if_exact()
        .with_layout(layout);
    let mut b = TextureBinding::new(Arc::new(mip), sampler);
    let m = t
        .matrix
        .map(|rows| Mat4::from_cols_array_2d(&rows).transpose())
        .unwrap_or(Mat4::IDENTITY);
    b.coords = match t.coords.as_deref().unwrap_or("uv") {
        "uv" => TexCoordFn::Uv(t.uv_set.unwrap_or(0)),
        "planar" => TexCoordFn::Planar(m),
        "projective" => TexCoordFn::Projective(m),
        "spherical" => TexCoordFn::Spherical(m),
        "cylindrical" => TexCoordFn::Cylindrical(m),
        "cube" => {
            return Err(Error::invalid(name, &el, "coords = \"cube\" needs a cube texture ('cube', 'cube_faces' or builtin = \"test-cube\")"))
        }
        other => {
            return Err(Error::invalid(name, &el, format!("unknown coords '{other}' (expected uv, planar, projective, spherical or cylindrical)")))
        }
    };
    b.space = match t.space.as_deref().unwrap_or("object") {
        "object" => Space::Object,
        "world" => Space::World,
        other => {
            return Err(Error::invalid(
                name,
                &el,
                format!("unknown space '{other}' (expected object or world)"),
            ))
        }
    };
    // M_T = T(offset) · R(rotation) · S(scale), acting on (u, v, 1) in our v-up space.
    let [ox, oy] = t.offset.unwrap_or([0.0, 0.0]);
    let [sx, sy] = t.scale.unwrap_or([1.0, 1.0]);
    let rot = t.rotation_deg.unwrap_or(0.0).to_radians();
    b.transform = Mat3::from_translation(crate::math::Vec2::new(ox, oy))
        * Mat3::from_angle(rot)
        * Mat3::from_scale(crate::math::Vec2::new(sx, sy));
    Ok(b)
}

/// The sampler settings of a texture section.
/// A displacement map's height at an object-space vertex: the texture at its UVs (level 0,
/// bilinear, after M_T) or the procedural at M·p (solid) or M·(u, v, 0).
fn displacement_height(pm: &ParamMap, pos: Vec3, uv: crate::math::Vec2) -> f32 {
    use crate::scene::material::MapSource;
    let c = match &pm.source {
        MapSource::Texture(tb) => match tb.flat() {
            Some(mip) => {
                let mut s = tb.sampler;
                s.filter = Filter::Bilinear;
                s.sample(mip, tb.transform_uv(uv), &Default::default())
            }
            None => Vec4::ZERO,
        },
        MapSource::Procedural(pb) => {
            let q = if pb.solid {
                pos
            } else {
                Vec3::new(uv.x, uv.y, 0.0)
            };
            pb.texture.eval(pb.matrix.transform_point3(q)).extend(1.0)
        }
    };
    ParamMap::scalar(pm.apply(c))
}

/// A parameter map: an image texture (decoded from sRGB if `srgb`) or, with `procedural`, a
/// procedural texture; `channel` and `invert` select what is read.
fn param_map(
    t: &TextureSection,
    el: &str,
    name: &Path,
    base: &Path,
    srgb: bool,
    limits: &Limits,
) -> Result<ParamMap> {
    let source = match &t.procedural {
        Some(p) => {
            if t.file.is_some() || t.builtin.is_some() {
                return Err(Error::invalid(
                    name,
                    el,
                    "takes an image ('file' or 'builtin') or 'procedural', not both",
                ));
            }
            MapSource::Procedural(procedural_binding(p, el, name)?)
        }
        None => MapSource::Texture(texture_binding(t, el, name, base, srgb, limits)?),
    };
    Ok(ParamMap {
        source,
        channel: parse_enum::<Channel>(&t.channel, el, name)?.unwrap_or_default(),
        invert: t.invert.unwrap_or(false),
    })
}

fn sampler_of(t: &TextureSection, el: &str, name: &Path) -> Result<Sampler> {
    let filter = parse_enum::<Filter>(&t.filter, el, name)?.unwrap_or(Filter::Trilinear);
    let wrap = parse_enum::<Wrap>(&t.wrap, el, name)?.unwrap_or_default();
    let d = Sampler::default();
    Ok(Sampler {
        filter,
        wrap_u: parse_enum::<Wrap>(&t.wrap_u, el, name)?.unwrap_or(wrap),
        wrap_v: parse_enum::<Wrap>(&t.wrap_v, el, name)?.unwrap_or(wrap),
        border: t.border.map(Vec4::from_array).unwrap_or(d.border),
        max_aniso: t.max_aniso.unwrap_or(d.max_aniso).max(1.0),
        lod_bias: t.lod_bias.unwrap_or(d.lod_bias),
        min_lod: t.min_lod.unwrap_or(d.min_lod),
        max_lod: t.max_lod.unwrap_or(d.max_lod),
        lod_metric: match t.lod_metric.as_deref() {
            None | Some("norm") => LodMetric::ColumnNorm,
            Some("component-max") => LodMetric::ComponentMax,
            Some(other) => {
                return Err(Error::invalid(
                    name,
                    el,
                    format!("unknown lod_metric '{other}' (expected norm or component-max)"),
                ))
            }
        },
    })
}

/// A cubemap texture: from one image in a cross or strip layout, six face images, or the
/// built-in test cube; looked up by the direction M·p (coords "cube", M from `matrix`).
fn cube_binding(
    t: &TextureSection,
    el: &str,
    name: &Path,
    base: &Path,
    srgb: bool,
    limits: &Limits,
) -> Result<TextureBinding> {
    use crate::texture::CubeLayout;
    let mip_filter = parse_enum::<DownsampleFilter>(&t.mip_filter, el, name)?.unwrap_or_default();
    let cube = match (&t.cube, &t.cube_faces, t.builtin.as_deref()) {
        (Some(file), None, None) => {
            let img = io::image::read_texture(&resolve(base, file), srgb, limits)?;
            let layout = parse_enum::<CubeLayout>(&t.cube_layout, el, name)?
                .unwrap_or(CubeLayout::HorizontalCross);
            crate::texture::CubeMap::from_layout(&img, layout, mip_filter)
                .map_err(|e| Error::invalid(resolve(base, file), el, e))?
        }
        (None, Some(files), None) => {
            if files.len() != 6 {
                return Err(Error::invalid(
                    name,
                    el,
                    format!(
                        "cube_faces needs 6 images (+x −x +y −y +z −z), got {}",
                        files.len()
                    ),
                ));
            }
            let faces = files
                .iter()
                .map(|f| io::image::read_texture(&resolve(base, f), srgb, limits))
                .collect::<Result<Vec<_>>>()?;
            crate::texture::CubeMap::from_faces(faces, mip_filter)
                .map_err(|e| Error::invalid(name, el, e))?
        }
        (None, None, Some("test-cube")) => {
            crate::texture::cubemap::test_cube(builtin_size(t, 256, limits, name, el)?)
                .map_err(|e| Error::invalid(name, el, e))?
        }
        _ => return Err(Error::invalid(
            name,
            el,
            "a cube texture needs exactly one of 'cube', 'cube_faces' or builtin = \"test-cube\"",
        )),
    };
    if let Some(c) = t.coords.as_deref() {
        if c != "cube" {
            return Err(Error::invalid(
                name,
                el,
                format!("a cube texture is read with coords = \"cube\", not '{c}'"),
            ));
        }
    }
    let frame = t
        .matrix
        .map(|rows| Mat4::from_cols_array_2d(&rows).transpose())
        .unwrap_or(Mat4::IDENTITY);
    let mut b = TextureBinding::cube(Arc::new(cube), sampler_of(t, el, name)?, frame);
    b.space = match t.space.as_deref().unwrap_or("object") {
        "object" => Space::Object,
        "world" => Space::World,
        other => {
            return Err(Error::invalid(
                name,
                el,
                format!("unknown space '{other}' (expected object or world)"),
            ))
        }
    };
    Ok(b)
}

fn procedural_binding(
    p: &ProceduralSection,
    el: &str,
    name: &Path,
) -> Result<crate::scene::ProceduralBinding> {
    use crate::texture::noise::{Noise, SolidNoise};
    use crate::texture::procedural::{NoiseMapping, Procedural, ProceduralTexture};
    let el = format!("{el} procedural");
    let noise = match p.noise.as_deref().unwrap_or("improved") {
        "improved" | "perlin" => Noise::Improved,
        "solid" | "text" => Noise::Solid(Arc::new(SolidNoise::new(p.seed.unwrap_or(0)))),
        other => {
            return Err(Error::invalid(
                name,
                &el,
                format!("unknown noise '{other}' (expected improved or solid)"),
            ))
        }
    };
    let w = p.width.unwrap_or(1.0);
    if !(w > 0.0) {
        return Err(Error::invalid(name, &el, "width must be positive"));
    }
    let octaves = p.octaves.unwrap_or(6).clamp(1, 24);
    let kind = match p.kind.as_str() {
        "stripes-sine" => Procedural::StripesSine,
        "stripes" => Procedural::StripesWidth { w },
        "stripes-smooth" => Procedural::StripesSmooth { w },
        "noise" => Procedural::Noise {
            noise,
            mapping: match p.mapping.as_deref().unwrap_or("scaled") {
                "abs" => NoiseMapping::Abs,
                "scaled" => NoiseMapping::Scaled(p.contrast.unwrap_or(0.5)),
                other => return Err(Error::invalid(name, &el, format!("unknown mapping '{other}' (expected abs or scaled)"))),
            },
        },
        "turbulence" => Procedural::Turbulence { noise, octaves },
        "marble" => Procedural::Marble { noise, octaves, k1: p.k1.unwrap_or(1.0), k2: p.k2.unwrap_or(1.0), w },
        other => {
            return Err(Error::invalid(name, &el, format!("unknown type '{other}' (expected stripes-sine, stripes, stripes-smooth, noise, turbulence or marble)")))
        }
    };
    let [c0, c1] = p.colors.unwrap_or([[1.0; 3], [0.0; 3]]);
    let solid = match p.dimension.as_deref().unwrap_or("3d") {
        "3d" | "solid" => true,
        "2d" | "uv" => false,
        other => {
            return Err(Error::invalid(
                name,
                &el,
                format!("unknown dimension '{other}' (expected 3d or 2d)"),
            ))
        }
    };
    let space = match p.space.as_deref().unwrap_or("object") {
        "object" => Space::Object,
        "world" => Space::World,
        other => {
            return Err(Error::invalid(
                name,
                &el,
                format!("unknown space '{other}' (expected object or world)"),
            ))
        }
    };
    let matrix = match (p.matrix, p.scale) {
        (Some(rows), _) => Mat4::from_cols_array_2d(&rows).transpose(),
        (None, Some(s)) => Mat4::from_scale(Vec3::splat(s)),
        (None, None) => Mat4::IDENTITY,
    };
    Ok(crate::scene::ProceduralBinding {
        texture: ProceduralTexture {
            kind,
            c0: Vec3::from_array(c0),
            c1: Vec3::from_array(c1),
        },
        solid,
        space,
        matrix,
    })
}

/// T · Rz · Ry · Rx · S: scale first, then rotate about X, Y, Z in that order, then translate.
fn object_transform(o: &ObjectSection) -> Mat4 {
    let t = Vec3::from_array(o.translate.unwrap_or([0.0; 3]));
    let [rx, ry, rz] = o.rotate_deg.unwrap_or([0.0; 3]).map(f32::to_radians);
    let s = match o.scale {
        None => Vec3::ONE,
        Some(Scale::Uniform(k)) => Vec3::splat(k),
        Some(Scale::Axes(a)) => Vec3::from_array(a),
    };
    Mat4::from_translation(t)
        * Mat4::from_rotation_z(rz)
        * Mat4::from_rotation_y(ry)
        * Mat4::from_rotation_x(rx)
        * Mat4::from_scale(s)
}

fn light(l: &LightSection, el: &str, name: &Path) -> Result<Light> {
    let color = Vec3::from_array(l.color.unwrap_or([1.0; 3]));
    let intensity = l.intensity.unwrap_or(1.0);
    let kind = match l.kind.as_str() {
        "directional" | "sun" => LightKind::Directional,
        "point" => LightKind::Point,
        "spot" => LightKind::Spot {
            inner: l.inner_cone_deg.unwrap_or(0.0).to_radians(),
            outer: l.outer_cone_deg.unwrap_or(45.0).to_radians(),
        },
        other => {
            return Err(Error::invalid(
                name,
                el,
                format!("unknown light type '{other}' (expected directional, point or spot)"),
            ))
        }
    };
    let need_dir = !matches!(kind, LightKind::Point);
    let need_pos = !matches!(kind, LightKind::Directional);
    let direction = match l.direction {
        Some(d) => Vec3::from_array(d)
            .try_normalize()
            .ok_or_else(|| Error::invalid(name, el, "direction has zero length"))?,
        None if need_dir => {
            return Err(Error::invalid(
                name,
                el,
                "needs a 'direction' (the way the light travels)",
            ))
        }
        None => -Vec3::Z,
    };
    let position = match l.position {
        Some(p) => Vec3::from_array(p),
        None if need_pos => return Err(Error::invalid(name, el, "needs a 'position'")),
        None => Vec3::ZERO,
    };
    Ok(Light {
        name: String::new(),
        kind,
        color,
        intensity,
        position,
        direction,
        range: l.range,
        shadow: shadow_settings(l.shadow.as_ref(), el, name)?,
    })
}

/// An environment from the command line: a latitude–longitude image file (PNG/JPEG decoded
/// from sRGB, HDR/EXR linear) or `sky` for the built-in sky, trilinear-filtered.
pub fn environment_from_image(
    spec: &str,
    intensity: f32,
    limits: &Limits,
) -> Result<crate::texture::Environment> {
    let image = if spec == "sky" {
        TextureSection {
            builtin: Some("sky".into()),
            filter: Some("trilinear".into()),
            ..Default::default()
        }
    } else {
        TextureSection {
            file: Some(spec.into()),
            filter: Some("trilinear".into()),
            ..Default::default()
        }
    };
    let e = EnvironmentSection {
        image,
        intensity: Some(intensity),
        rotate_deg: None,
        background: None,
        diffuse: None,
        mirror_x: None,
    };
    environment(&e, Path::new("--environment"), Path::new("."), true, limits)
}

/// An environment from its section (§11.4.5).
fn environment(
    e: &EnvironmentSection,
    name: &Path,
    base: &Path,
    srgb: bool,
    limits: &Limits,
) -> Result<crate::texture::Environment> {
    use crate::scene::material::TextureImage;
    use crate::texture::{EnvImage, Environment};
    let el = "environment";
    let b = texture_binding(&e.image, el, name, base, srgb, limits)?;
    let mut sampler = b.sampler;
    let image = match b.texture {
        TextureImage::Flat(mip) => {
            // Around the horizon the map wraps; over the poles it does not.
            sampler.wrap_u = Wrap::Repeat;
            sampler.wrap_v = Wrap::ClampToEdge;
            EnvImage::LatLong(mip)
        }
        TextureImage::Cube(c) => EnvImage::Cube(c),
    };
    let intensity = e.intensity.unwrap_or(1.0);
    if !(intensity.is_finite() && intensity >= 0.0) {
        return Err(Error::invalid(
            name,
            el,
            "intensity must be a finite number ≥ 0",
        ));
    }
    // rotate_deg turns the environment about +Y: world → map is the inverse rotation.
    let mut rotation = Mat3::from_rotation_y(-e.rotate_deg.unwrap_or(0.0).to_radians());
    if e.mirror_x.unwrap_or(false) {
        rotation = Mat3::from_diagonal(Vec3::new(-1.0, 1.0, 1.0)) * rotation;
    }
    let mut env = Environment::new(image, sampler, rotation, intensity);
    env.background = e.background.unwrap_or(true);
    env.diffuse = e.diffuse.unwrap_or(true);
    Ok(env)
}

/// A shadow-map set-up from `shadow = true | { … }` (false or absent: None).
fn shadow_settings(
    spec: Option<&ShadowSpec>,
    el: &str,
    name: &Path,
) -> Result<Option<ShadowSettings>> {
    let t = match spec {
        None | Some(ShadowSpec::On(false)) => return Ok(None),
        Some(ShadowSpec::On(true)) => ShadowSection::default(),
        Some(ShadowSpec::Table(t)) => t.clone(),
    };
    let el = format!("{el} shadow");
    let d = ShadowSettings::default();
    let pcf = match &t.pcf {
        None => match t.taps {
            Some(taps) => Pcf::Poisson {
                taps,
                radius: t.radius.unwrap_or(1.5),
            },
            None => d.pcf,
        },
        Some(PcfSpec::Size(k)) => Pcf::Box(*k),
        Some(PcfSpec::Name(n)) if n == "poisson" => Pcf::Poisson {
            taps: t.taps.unwrap_or(16),
            radius: t.radius.unwrap_or(1.5),
        },
        Some(PcfSpec::Name(n)) if n == "none" => Pcf::Box(1),
        Some(PcfSpec::Name(other)) => {
            return Err(Error::invalid(
                name,
                &el,
                format!(
                    "unknown pcf '{other}' (expected an odd kernel size, \"poisson\" or \"none\")"
                ),
            ))
        }
    };
    let fit = match t.fit.as_deref() {
        None if t.center.is_none() => ShadowFit::Scene,
        Some("scene") => ShadowFit::Scene,
        Some("view") => ShadowFit::View,
        None | Some("explicit") => {
            let (Some(c), Some(e), Some(dist), Some(n), Some(f)) =
                (t.center, t.half_extent, t.distance, t.near, t.far)
            else {
                return Err(Error::invalid(
                    name,
                    &el,
                    "an explicit fit needs center, half_extent, distance, near and far",
                ));
            };
            if !(e > 0.0 && n < f) {
                return Err(Error::invalid(
                    name,
                    &el,
                    "needs half_extent > 0 and near < far",
                ));
            }
            ShadowFit::Explicit {
                center: Vec3::from_array(c),
                half_extent: e,
                distance: dist,
                near: n,
                far: f,
            }
        }
        Some(other) => {
            return Err(Error::invalid(
                name,
                &el,
                format!("unknown fit '{other}' (expected scene, view or explicit)"),
            ))
        }
    };
    let st = ShadowSettings {
        resolution: t.resolution.unwrap_or(d.resolution),
        bias: t.bias,
        slope_bias: t.slope_bias.unwrap_or(d.slope_bias),
        pcf,
        fit,
    };
    st.validate()
        .map_err(|e| Error::invalid(name, &el, e.to_string()))?;
    Ok(Some(st))
}

fn camera(c: &CameraSection, draw: &DrawList, name: &Path) -> Result<PlacedCamera> {
    if let Some(i) = c.model {
        return draw.cameras.get(i).cloned().ok_or_else(|| {
            Error::invalid(
                name,
                "camera",
                format!(
                    "camera.model = {i}, but the models bring {} cameras",
                    draw.cameras.len()
                ),
            )
        });
    }
    let (Some(eye), Some(target)) = (c.eye, c.target) else {
        return Err(Error::invalid(
            name,
            "camera",
            "needs 'eye' and 'target' (or 'model')",
        ));
    };
    let eye = Vec3::from_array(eye);
    let target = Vec3::from_array(target);
    let up = Vec3::from_array(c.up.unwrap_or([0.0, 1.0, 0.0]));
    let fwd = target - eye;
    if fwd.length_squared() == 0.0 || fwd.cross(up).length_squared() < 1e-12 {
        return Err(Error::invalid(
            name,
            "camera",
            "eye equals target, or 'up' is parallel to the view direction",
        ));
    }
    let znear = c.znear.unwrap_or(0.1);
    let projection = match c.projection.as_deref().unwrap_or("perspective") {
        "perspective" => Projection::Perspective {
            yfov: c.yfov_deg.unwrap_or(45.0).to_radians(),
            aspect: c.aspect,
            znear,
            zfar: c.zfar,
        },
        "orthographic" => {
            let ymag = c.ymag.unwrap_or(1.0);
            Projection::Orthographic {
                xmag: c.xmag.unwrap_or(ymag),
                ymag,
                znear,
                zfar: c.zfar.unwrap_or(1000.0),
            }
        }
        other => {
            return Err(Error::invalid(
                name,
                "camera",
                format!("unknown projection '{other}'"),
            ))
        }
    };
    let valid = match projection {
        Projection::Perspective {
            yfov, znear, zfar, ..
        } => {
            yfov > 0.0
                && yfov < std::f32::consts::PI
                && znear > 0.0
                && zfar.is_none_or(|f| f > znear)
        }
        Projection::Orthographic {
            xmag,
            ymag,
            znear,
            zfar,
        } => xmag > 0.0 && ymag > 0.0 && zfar > znear,
    };
    if !valid {
        return Err(Error::invalid(
            name,
            "camera",
            "needs 0 < yfov < 180°, 0 < znear < zfar (and positive xmag, ymag)",
        ));
    }
    Ok(PlacedCamera {
        camera: Camera {
            name: "scene file".into(),
            projection,
        },
        world_from_camera: look_at(eye, target, up),
    })
}

/// A camera that frames everything drawn, seen from the front, right and above: 40° vertical
/// field of view, aimed at the centre of the bounding box, backed off until every vertex lies
/// inside the view (with a 5% margin) for the image's aspect ratio.
pub fn auto_camera(draw: &DrawList, aspect: f32) -> PlacedCamera {
    let b = draw.bounds();
    let ok = !b.is_empty() && b.min.is_finite() && b.max.is_finite();
    let (center, radius) = if ok {
        (b.center(), b.radius().max(1e-6))
    } else {
        (Vec3::ZERO, 1.0)
    };
    let yfov = 40f32.to_radians();
    let tan_v = (yfov / 2.0).tan() / 1.05;
    let tan_h = tan_v * aspect;
    let back = Vec3::new(0.55, 0.45, 1.0).normalize();
    let right = Vec3::Y.cross(back).normalize();
    let up = back.cross(right);
    // A vertex at offset q from the centre is in view from distance d along `back` when
    // |q·right| ≤ (d − q·back)·tan_h and |q·up| ≤ (d − q·back)·tan_v.
    let mut dist = 0.0f32;
    // The extent of the vertices along `back`, for the near and far planes.
    let (mut zmin, mut zmax) = (f32::INFINITY, f32::NEG_INFINITY);
    for inst in &draw.instances {
        for &p in &inst.mesh.positions {
            let q = inst.model.transform_point3(p) - center;
            if !q.is_finite() {
                continue;
            }
            let z = q.dot(back);
            dist = dist
                .max(z + q.dot(right).abs() / tan_h)
                .max(z + q.dot(up).abs() / tan_v);
            zmin = zmin.min(z);
            zmax = zmax.max(z);
        }
    }
    if dist.is_nan() || dist <= 0.0 || !dist.is_finite() || zmin > zmax {
        dist = radius / (yfov / 2.0).sin();
        (zmin, zmax) = (-radius, radius);
    }
    let eye = center + back * dist;
    PlacedCamera {
        camera: Camera {
            name: "auto".into(),
            projection: Projection::Perspective {
                yfov,
                aspect: None,
                znear: ((dist - zmax) * 0.9).max(dist * 1e-4),
                zfar: Some((dist - zmin) * 1.1),
            },
        },
        world_from_camera: look_at(eye, center, Vec3::Y),
    }
}

/// A key light from above-left of the camera and a dim fill from the right.
pub fn default_lights(camera: &PlacedCamera) -> Vec<Light> {
    let m = &camera.world_from_camera;
    let right = m.transform_vector3(Vec3::X).normalize_or(Vec3::X);
    let up = m.transform_vector3(Vec3::Y).normalize_or(Vec3::Y);
    let back = m.transform_vector3(Vec3::Z).normalize_or(Vec3::Z);
    let key = (-0.45 * right + 0.8 * up + 0.55 * back).normalize();
    let fill = (0.7 * right + 0.1 * up + 0.5 * back).normalize();
    vec![
        Light::directional(-key, Vec3::ONE, 0.9),
        Light::directional(-fill, Vec3::ONE, 0.25),
    ]
}
