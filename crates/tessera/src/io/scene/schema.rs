//! The scene file's schema: what serde reads the TOML into, one section a struct. Unknown
//! keys are refused (`deny_unknown_fields`).

use crate::math::Vec3;
use crate::{Error, Result};
use serde::Deserialize;
use std::path::Path;

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct SceneFile {
    #[serde(default)]
    pub(super) render: RenderSection,
    pub(super) camera: Option<CameraSection>,
    #[serde(default, rename = "light")]
    pub(super) lights: Vec<LightSection>,
    #[serde(default, rename = "material")]
    pub(super) materials: Vec<MaterialSection>,
    #[serde(default, rename = "object")]
    pub(super) objects: Vec<ObjectSection>,
    pub(super) environment: Option<EnvironmentSection>,
}

/// `[environment]`: the map (`image`, a texture section: a latitude–longitude `file` or
/// `builtin = "sky"`, or a cube), its intensity, rotation about +Y and uses.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct EnvironmentSection {
    pub(super) image: TextureSection,
    pub(super) intensity: Option<f32>,
    pub(super) rotate_deg: Option<f32>,
    pub(super) background: Option<bool>,
    pub(super) diffuse: Option<bool>,
    /// Mirror the map left–right (default: true for cube images, false for
    /// latitude–longitude ones). OpenGL's face table is left-handed: seen from inside, in our
    /// right-handed world, its images read mirrored. Skyboxes are made to be read the way
    /// three.js reads them, flipping x before the lookup, so that is the default.
    pub(super) mirror_x: Option<bool>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RenderSection {
    pub(super) width: Option<u32>,
    pub(super) height: Option<u32>,
    pub(super) spp: Option<u32>,
    pub(super) normals: Option<String>,
    pub(super) interpolation: Option<String>,
    pub(super) cull: Option<String>,
    pub(super) shading: Option<String>,
    pub(super) filter: Option<String>,
    pub(super) background: Option<[f32; 3]>,
    pub(super) ambient: Option<[f32; 3]>,
    pub(super) color_space: Option<String>,
    pub(super) default_lights: Option<bool>,
    pub(super) lines: Option<LinesSection>,
    /// Shadow maps for every light without its own `shadow` set-up.
    pub(super) shadows: Option<ShadowSpec>,
    /// "raster" or "raytrace".
    pub(super) backend: Option<String>,
    /// The ray tracer's deepest chain of mirror reflections.
    pub(super) max_depth: Option<u32>,
    /// "zbuffer" or "bsp".
    pub(super) visibility: Option<String>,
    /// "bvh", "grid" or "kdtree".
    pub(super) accel: Option<String>,
    /// The ray tracer's environment samples a shading point (0: SH irradiance).
    pub(super) env_samples: Option<u32>,
    /// The ray tracer's jitter seed.
    pub(super) seed: Option<u64>,
    /// Exposure in stops (pixels × 2^EV) and the tone map ("none", "aces", "khronos-neutral").
    pub(super) exposure: Option<f32>,
    pub(super) tonemap: Option<String>,
    /// What a front end draws besides the scene and how it writes it (`OutputRequest`).
    pub(super) grid: Option<bool>,
    pub(super) axes: Option<bool>,
    pub(super) transparent: Option<bool>,
    pub(super) turntable: Option<u32>,
    pub(super) aov: Option<Vec<String>>,
    pub(super) quality: Option<u8>,
}

/// `shadow = true` (defaults) or a table of settings.
#[derive(Deserialize, Debug, Clone)]
#[serde(untagged)]
pub(super) enum ShadowSpec {
    On(bool),
    Table(ShadowSection),
}

#[derive(Deserialize, Debug, Clone, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct ShadowSection {
    pub(super) resolution: Option<u32>,
    pub(super) bias: Option<f32>,
    pub(super) slope_bias: Option<f32>,
    /// An odd kernel size (box PCF) or "poisson".
    pub(super) pcf: Option<PcfSpec>,
    pub(super) taps: Option<u32>,
    pub(super) radius: Option<f32>,
    /// "scene" (default), "view", or "explicit" with center/half_extent/distance/near/far.
    pub(super) fit: Option<String>,
    pub(super) center: Option<[f32; 3]>,
    pub(super) half_extent: Option<f32>,
    pub(super) distance: Option<f32>,
    pub(super) near: Option<f32>,
    pub(super) far: Option<f32>,
}

#[derive(Deserialize, Debug, Clone)]
#[serde(untagged)]
pub(super) enum PcfSpec {
    Size(u32),
    Name(String),
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct LinesSection {
    pub(super) silhouettes: Option<bool>,
    pub(super) creases: Option<bool>,
    pub(super) crease_angle_deg: Option<f32>,
    pub(super) boundaries: Option<bool>,
    pub(super) wireframe: Option<bool>,
    pub(super) width: Option<f32>,
    pub(super) color: Option<[f32; 3]>,
    pub(super) depth_tolerance: Option<f32>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct CameraSection {
    /// Use the n-th camera found in the scene's models instead of eye/target.
    pub(super) model: Option<usize>,
    pub(super) eye: Option<[f32; 3]>,
    pub(super) target: Option<[f32; 3]>,
    pub(super) up: Option<[f32; 3]>,
    pub(super) projection: Option<String>,
    pub(super) yfov_deg: Option<f32>,
    pub(super) aspect: Option<f32>,
    pub(super) znear: Option<f32>,
    pub(super) zfar: Option<f32>,
    pub(super) xmag: Option<f32>,
    pub(super) ymag: Option<f32>,
    /// Framed automatically and orbited about the target (see `CameraControls`).
    pub(super) azimuth_deg: Option<f32>,
    pub(super) elevation_deg: Option<f32>,
    pub(super) distance: Option<f32>,
    pub(super) up_axis: Option<String>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct LightSection {
    #[serde(rename = "type")]
    pub(super) kind: String,
    pub(super) direction: Option<[f32; 3]>,
    pub(super) position: Option<[f32; 3]>,
    pub(super) color: Option<[f32; 3]>,
    pub(super) intensity: Option<f32>,
    pub(super) range: Option<f32>,
    pub(super) inner_cone_deg: Option<f32>,
    pub(super) outer_cone_deg: Option<f32>,
    pub(super) shadow: Option<ShadowSpec>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct MaterialSection {
    pub(super) name: String,
    pub(super) model: Option<String>,
    pub(super) base_color: Option<Vec<f32>>,
    pub(super) specular: Option<Spec>,
    pub(super) shininess: Option<f32>,
    pub(super) metal: Option<bool>,
    /// glTF's metallic-roughness parameters, for the `pbr` model (and mapped for the others).
    pub(super) metallic: Option<f32>,
    pub(super) roughness: Option<f32>,
    /// Metalness in blue and roughness in green, times the two factors, as glTF stores them.
    pub(super) metallic_roughness_map: Option<TextureSection>,
    pub(super) normals: Option<String>,
    pub(super) texture: Option<TextureSection>,
    pub(super) procedural: Option<ProceduralSection>,
    /// Maps of §11.4.1–11.4.2 (a texture section, or `procedural = { … }` inside it).
    pub(super) specular_map: Option<TextureSection>,
    pub(super) shininess_map: Option<TextureSection>,
    pub(super) occlusion_map: Option<TextureSection>,
    pub(super) emission: Option<[f32; 3]>,
    pub(super) emission_map: Option<TextureSection>,
    pub(super) normal_map: Option<TextureSection>,
    pub(super) bump_map: Option<TextureSection>,
    /// Mirror reflection k_m of the environment (§11.4.5).
    pub(super) reflectivity: Option<Spec>,
    /// Environment reflection blurred to the material's exponent instead of a mirror.
    pub(super) glossy: Option<bool>,
    pub(super) lines: Option<bool>,
    pub(super) cool: Option<[f32; 3]>,
    pub(super) warm: Option<[f32; 3]>,
    pub(super) gooch_alpha: Option<f32>,
    pub(super) gooch_beta: Option<f32>,
    pub(super) bands: Option<u32>,
}

/// A colour given as one number (grey) or RGB.
#[derive(Deserialize, Debug, Clone, Copy)]
#[serde(untagged)]
pub(super) enum Spec {
    Grey(f32),
    Rgb([f32; 3]),
}

impl Spec {
    pub(super) fn rgb(self) -> Vec3 {
        match self {
            Spec::Grey(g) => Vec3::splat(g),
            Spec::Rgb(c) => Vec3::from_array(c),
        }
    }
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct TextureSection {
    pub(super) file: Option<String>,
    /// One image holding six cube faces (see `cube_layout`).
    pub(super) cube: Option<String>,
    pub(super) cube_layout: Option<String>,
    /// Six face images in GL order: +x −x +y −y +z −z.
    pub(super) cube_faces: Option<Vec<String>>,
    pub(super) builtin: Option<String>,
    pub(super) size: Option<u32>,
    pub(super) squares: Option<u32>,
    pub(super) colors: Option<[[f32; 3]; 2]>,
    pub(super) filter: Option<String>,
    pub(super) wrap: Option<String>,
    pub(super) wrap_u: Option<String>,
    pub(super) wrap_v: Option<String>,
    pub(super) uv_set: Option<usize>,
    pub(super) coords: Option<String>,
    pub(super) space: Option<String>,
    /// Rows of the 4×4 matrix of a geometric coordinate function.
    pub(super) matrix: Option<[[f32; 4]; 4]>,
    pub(super) mip_filter: Option<String>,
    pub(super) layout: Option<String>,
    pub(super) max_aniso: Option<f32>,
    pub(super) lod_bias: Option<f32>,
    pub(super) min_lod: Option<f32>,
    pub(super) max_lod: Option<f32>,
    pub(super) border: Option<[f32; 4]>,
    pub(super) lod_metric: Option<String>,
    pub(super) offset: Option<[f32; 2]>,
    pub(super) scale: Option<[f32; 2]>,
    pub(super) rotation_deg: Option<f32>,
    // Parameter maps (§11.4): which channel, inverted, or a procedural source instead of an
    // image; the bump/occlusion strength or normal-map scale; the exponent range.
    pub(super) channel: Option<String>,
    pub(super) invert: Option<bool>,
    pub(super) procedural: Option<ProceduralSection>,
    pub(super) strength: Option<f32>,
    pub(super) normal_space: Option<String>,
    pub(super) range: Option<[f32; 2]>,
    pub(super) roughness: Option<f32>,
    /// builtin = "bumps-normal": the relief depth per unit of (u, v).
    pub(super) depth: Option<f32>,
    /// builtin = "tiles": fine checks per tile.
    pub(super) sub: Option<u32>,
    /// Displacement: subdivision levels, or the longest edge wanted (object units).
    pub(super) subdivide: Option<u32>,
    pub(super) max_edge: Option<f32>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct ProceduralSection {
    #[serde(rename = "type")]
    pub(super) kind: String,
    pub(super) noise: Option<String>,
    pub(super) seed: Option<u64>,
    pub(super) mapping: Option<String>,
    pub(super) contrast: Option<f32>,
    pub(super) width: Option<f32>,
    pub(super) octaves: Option<u32>,
    pub(super) k1: Option<f32>,
    pub(super) k2: Option<f32>,
    pub(super) colors: Option<[[f32; 3]; 2]>,
    pub(super) dimension: Option<String>,
    pub(super) space: Option<String>,
    pub(super) scale: Option<f32>,
    pub(super) matrix: Option<[[f32; 4]; 4]>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct ObjectSection {
    pub(super) shape: Option<String>,
    pub(super) file: Option<String>,
    pub(super) radius: Option<f32>,
    pub(super) segments: Option<u32>,
    pub(super) rings: Option<u32>,
    pub(super) major: Option<f32>,
    pub(super) minor: Option<f32>,
    pub(super) size: Option<f32>,
    pub(super) divisions: Option<u32>,
    pub(super) uv_scale: Option<f32>,
    pub(super) translate: Option<[f32; 3]>,
    pub(super) rotate_deg: Option<[f32; 3]>,
    pub(super) scale: Option<Scale>,
    pub(super) material: Option<String>,
    /// Merge vertices closer than this (0: only identical positions).
    pub(super) weld: Option<f32>,
    /// Assign UV set 0 from a coordinate function: spherical, cylindrical or planar.
    pub(super) uv: Option<String>,
    /// Rows of that function's matrix (default: the identity; spherical and cylindrical maps
    /// have their pole along z).
    pub(super) uv_matrix: Option<[[f32; 4]; 4]>,
    /// "fixed" (default) duplicates vertices along the seam; "broken" keeps them shared.
    pub(super) uv_seams: Option<String>,
    /// bumpy_sphere: grid size and UV repeats; quad: half side; screen_stack: quad count, the
    /// camera's aspect, vertical field of view and z.
    pub(super) slices: Option<u32>,
    pub(super) stacks: Option<u32>,
    pub(super) repeat: Option<[f32; 2]>,
    pub(super) half: Option<f32>,
    pub(super) count: Option<u32>,
    pub(super) aspect: Option<f32>,
    pub(super) fov_deg: Option<f32>,
    pub(super) eye_z: Option<f32>,
    /// Displacement map (§11.4.3): a texture section (or `procedural`) with `strength`,
    /// `subdivide` levels or `max_edge`.
    pub(super) displacement: Option<TextureSection>,
}

#[derive(Deserialize, Debug, Clone, Copy)]
#[serde(untagged)]
pub(super) enum Scale {
    Uniform(f32),
    Axes([f32; 3]),
}

/// A mode word that must be there: `word` parsed, the error naming `what` in `file`.
pub(super) fn parse_mode<T: std::str::FromStr<Err = crate::mode::ModeError>>(
    word: &str,
    what: &str,
    file: &Path,
) -> Result<T> {
    word.parse::<T>()
        .map_err(|e| Error::invalid(file, what, e.to_string()))
}

pub(super) fn parse_enum<T: std::str::FromStr<Err = crate::mode::ModeError>>(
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
