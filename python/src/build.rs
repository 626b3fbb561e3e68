//! `NativeScene`: a tessera scene built from a file or from buffers, added to piece by piece.

use crate::{py_err, value_err};
use pyo3::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use tessera::io::scene::{self, CameraChoice, SceneDescription};
use tessera::io::Limits;
use tessera::math::{Mat4, Vec2, Vec3, Vec4};
use tessera::mesh::Mesh;
use tessera::render::RenderSettings;
use tessera::scene::{
    DrawList, Instance, Light, LightKind, Material, ShadingModel, TextureBinding,
};
use tessera::texture::{DownsampleFilter, Filter, MipMap, Sampler, Texture, Wrap};

/// A scene and what the Python side needs to know of it.
#[pyclass(module = "tessera._tessera")]
pub struct NativeScene {
    pub(crate) scene: SceneDescription,
    /// The camera came with the scene (a scene file's, a model's own): used when the render
    /// names none. Otherwise the automatic camera frames the scene for the image's shape.
    pub(crate) own_camera: bool,
    pub(crate) limits: Limits,
    /// The meshes added from arrays as they were given (positions and triangles, before
    /// normals are made, which may split vertices at creases), each with its transform:
    /// what `check` and `repair` judge, after the instances a file brought.
    pub(crate) given: Vec<(Mesh, Mat4)>,
    /// How many of the draw list's instances came from the file.
    pub(crate) loaded_instances: usize,
    /// The file they came from.
    pub(crate) source: Option<PathBuf>,
}

/// A scene file or a model file as a scene, and whether its camera came with it.
pub(crate) fn read(path: &Path, limits: &Limits) -> PyResult<(SceneDescription, bool)> {
    let is_toml = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    if is_toml {
        let scene = scene::load_scene_file(path, limits).map_err(py_err)?;
        Ok((scene, true))
    } else if tessera::io::is_model_file(path) {
        let scene = scene::scene_from_model_with(
            path,
            RenderSettings::default(),
            limits,
            &CameraChoice::default(),
        )
        .map_err(py_err)?;
        let own_camera = !scene.draw.cameras.is_empty();
        Ok((scene, own_camera))
    } else {
        Err(value_err(format!(
            "{}: not a scene file (.toml) or a model ({})",
            path.display(),
            tessera::io::MODEL_EXTENSIONS.join(", ")
        )))
    }
}

/// The little-endian f32s of a buffer, `width` to a row, checked against the expected count.
fn floats(bytes: &[u8], width: usize, rows: usize, what: &str) -> PyResult<Vec<f32>> {
    if bytes.len() != 4 * width * rows {
        return Err(value_err(format!(
            "{what}: {} bytes, expected {rows} × {width} float32 values",
            bytes.len()
        )));
    }
    let v: Vec<f32> = bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(value_err(format!(
            "{what}: value {i} (row {}) is not finite",
            i / width.max(1)
        )));
    }
    Ok(v)
}

fn vec3s(v: &[f32]) -> Vec<Vec3> {
    v.chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect()
}

/// A texture from 8-bit or float32 pixels, rows top first (as numpy and image files hold
/// them), 1 to 4 channels; 8-bit colour is sRGB-decoded.
fn texture(bytes: &[u8], width: u32, height: u32, channels: u32, float: bool) -> PyResult<Texture> {
    let (w, h, c) = (width as usize, height as usize, channels as usize);
    if !(1..=4).contains(&c) || w == 0 || h == 0 || w > 16384 || h > 16384 {
        return Err(value_err(format!(
            "texture: {width}×{height} with {channels} channels (1 to 4 channels, sides 1 to 16384)"
        )));
    }
    let n = w * h;
    let expand = |px: &[f32]| -> Vec4 {
        match c {
            1 => Vec4::new(px[0], px[0], px[0], 1.0),
            2 => Vec4::new(px[0], px[0], px[0], px[1]),
            3 => Vec4::new(px[0], px[1], px[2], 1.0),
            _ => Vec4::new(px[0], px[1], px[2], px[3]),
        }
    };
    if float {
        let v = floats(bytes, c, n, "texture")?;
        // Texture rows run bottom first (v up): flip the image's rows.
        let mut texels = Vec::with_capacity(n);
        for row in (0..h).rev() {
            for x in 0..w {
                let at = (row * w + x) * c;
                texels.push(expand(&v[at..at + c]));
            }
        }
        Ok(Texture::new(width, height, texels))
    } else {
        if bytes.len() != n * c {
            return Err(value_err(format!(
                "texture: {} bytes, expected {height} × {width} × {channels}",
                bytes.len()
            )));
        }
        let mut rgba = Vec::with_capacity(n * 4);
        for px in bytes.chunks_exact(c) {
            let p = match c {
                1 => [px[0], px[0], px[0], 255],
                2 => [px[0], px[0], px[0], px[1]],
                3 => [px[0], px[1], px[2], 255],
                _ => [px[0], px[1], px[2], px[3]],
            };
            rgba.extend_from_slice(&p);
        }
        Ok(Texture::from_rgba8_top_down(width, height, &rgba, true))
    }
}

fn empty_scene() -> SceneDescription {
    let draw = DrawList::default();
    SceneDescription {
        camera: scene::auto_camera(&draw, 1.0),
        draw,
        settings: RenderSettings::default(),
        color_space: tessera::output::ColorSpace::Srgb,
        warnings: Vec::new(),
        default_lights: true,
        output: Default::default(),
        controls: Default::default(),
    }
}

#[pymethods]
impl NativeScene {
    /// Reads a scene file (.toml) or a model (.gltf, .glb, .obj, .ply, .off, .stl).
    #[staticmethod]
    #[pyo3(signature = (path, allow_outside_paths=false, crease_angle_deg=None))]
    fn load(
        py: Python<'_>,
        path: PathBuf,
        allow_outside_paths: bool,
        crease_angle_deg: Option<f32>,
    ) -> PyResult<NativeScene> {
        let mut limits = Limits {
            allow_outside_paths,
            ..Limits::default()
        };
        if let Some(a) = crease_angle_deg {
            limits.crease_angle_deg = a;
        }
        py.detach(|| {
            let (scene, own_camera) = read(&path, &limits)?;
            Ok(NativeScene {
                loaded_instances: scene.draw.instances.len(),
                scene,
                own_camera,
                limits,
                given: Vec::new(),
                source: Some(path),
            })
        })
    }

    /// A scene with nothing in it.
    #[staticmethod]
    fn empty() -> NativeScene {
        NativeScene {
            scene: empty_scene(),
            own_camera: false,
            limits: Limits::default(),
            given: Vec::new(),
            loaded_instances: 0,
            source: None,
        }
    }

    /// Adds a mesh: `positions` n × 3 and `faces` m × 3 (uint32) as little-endian bytes;
    /// optional normals (n × 3), UVs (n × 2, v up), colours (n × 3 or 4, linear) and a
    /// texture; `transform` a row-major 4 × 4 object → world matrix; the material as plain
    /// values (see tessera.Material).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (positions, faces, normals=None, uvs=None, colors=None, color_channels=3,
        texture=None, transform=None, model="blinn-phong", base_color=[0.8, 0.8, 0.8, 1.0],
        metallic=None, roughness=None, specular=0.25, shininess=32.0, emission=[0.0, 0.0, 0.0],
        name="mesh"))]
    fn add_mesh(
        &mut self,
        positions: &[u8],
        faces: &[u8],
        normals: Option<&[u8]>,
        uvs: Option<&[u8]>,
        colors: Option<&[u8]>,
        color_channels: usize,
        texture: Option<(Vec<u8>, u32, u32, u32, bool)>,
        transform: Option<[f32; 16]>,
        model: &str,
        base_color: [f32; 4],
        metallic: Option<f32>,
        roughness: Option<f32>,
        specular: f32,
        shininess: f32,
        emission: [f32; 3],
        name: &str,
    ) -> PyResult<()> {
        if !positions.len().is_multiple_of(12) || !faces.len().is_multiple_of(12) {
            return Err(value_err(
                "vertices must be n × 3 floats and faces m × 3 integers",
            ));
        }
        let n = positions.len() / 12;
        let m = faces.len() / 12;
        let cap = self.limits.max_elements as usize;
        if n > cap || m > cap {
            return Err(pyo3::exceptions::PyMemoryError::new_err(format!(
                "{n} vertices and {m} faces: at most {cap} each"
            )));
        }
        let p = vec3s(&floats(positions, 3, n, "vertices")?);
        let mut indices = Vec::with_capacity(m);
        for (k, c) in faces.chunks_exact(12).enumerate() {
            let t = [0, 4, 8].map(|o| u32::from_le_bytes([c[o], c[o + 1], c[o + 2], c[o + 3]]));
            if let Some(&bad) = t.iter().find(|&&i| i as usize >= n) {
                return Err(value_err(format!(
                    "faces: face {k} names vertex {bad}, but there are {n} vertices"
                )));
            }
            indices.push(t);
        }
        let mut mesh = Mesh {
            name: name.to_string(),
            positions: p,
            indices,
            ..Default::default()
        };
        if let Some(b) = normals {
            mesh.normals = Some(vec3s(&floats(b, 3, n, "normals")?));
        }
        if let Some(b) = uvs {
            let v = floats(b, 2, n, "uvs")?;
            mesh.uvs = vec![v.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])).collect()];
        }
        if let Some(b) = colors {
            if !(3..=4).contains(&color_channels) {
                return Err(value_err("colors must be n × 3 or n × 4"));
            }
            let v = floats(b, color_channels, n, "colors")?;
            mesh.colors = Some(
                v.chunks_exact(color_channels)
                    .map(|c| Vec4::new(c[0], c[1], c[2], c.get(3).copied().unwrap_or(1.0)))
                    .collect(),
            );
        }
        let as_given = Mesh {
            positions: mesh.positions.clone(),
            indices: mesh.indices.clone(),
            ..Default::default()
        };
        if mesh.normals.is_none() {
            mesh.ensure_creased_normals(self.limits.crease_angle_deg);
        }
        let shading: ShadingModel = model.parse().map_err(|e| value_err(format!("{e}")))?;
        let base = Vec4::from_array(base_color);
        let mut material = match (shading, metallic, roughness) {
            (ShadingModel::Pbr, _, _) | (_, Some(_), _) | (_, _, Some(_)) => {
                let (mt, r) = (metallic.unwrap_or(0.0), roughness.unwrap_or(0.5));
                if !((0.0..=1.0).contains(&mt) && (0.0..=1.0).contains(&r)) {
                    return Err(value_err("metallic and roughness must be within 0 and 1"));
                }
                let mut mat = Material::from_metallic_roughness(base, mt, r);
                mat.model = shading;
                mat
            }
            _ => Material {
                model: shading,
                base_color: base,
                specular: Vec3::splat(specular),
                shininess,
                ..Default::default()
            },
        };
        material.name = name.to_string();
        material.emission = Vec3::from_array(emission);
        if let Some((bytes, w, h, c, float)) = texture {
            if mesh.uvs.is_empty() {
                return Err(value_err("a texture needs uvs"));
            }
            let t = self::texture(&bytes, w, h, c, float)?;
            let mip = MipMap::new(t, DownsampleFilter::Box, (Wrap::Repeat, Wrap::Repeat));
            material.base_color_texture = Some(TextureBinding::new(
                Arc::new(mip),
                Sampler::new(Filter::Trilinear, Wrap::Repeat),
            ));
        }
        let model_matrix = match transform {
            Some(t) => {
                if !t.iter().all(|x| x.is_finite()) {
                    return Err(value_err("transform: not finite"));
                }
                Mat4::from_cols_array(&t).transpose()
            }
            None => Mat4::IDENTITY,
        };
        self.scene.draw.instances.push(Instance::new(
            Arc::new(mesh),
            Arc::new(material),
            model_matrix,
        ));
        self.given.push((as_given, model_matrix));
        self.scene.draw.prepare_tangents();
        Ok(())
    }

    /// Adds a light: `kind` directional, point or spot (cone angles in degrees). The first
    /// light given replaces the default key and fill light.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (kind, position=[0.0, 0.0, 0.0], direction=[0.0, -1.0, 0.0],
        color=[1.0, 1.0, 1.0], intensity=1.0, range=None, inner_cone_deg=0.0, outer_cone_deg=45.0))]
    fn add_light(
        &mut self,
        kind: &str,
        position: [f32; 3],
        direction: [f32; 3],
        color: [f32; 3],
        intensity: f32,
        range: Option<f32>,
        inner_cone_deg: f32,
        outer_cone_deg: f32,
    ) -> PyResult<()> {
        let kind = match kind {
            "directional" => LightKind::Directional,
            "point" => LightKind::Point,
            "spot" => {
                if !(0.0 <= inner_cone_deg
                    && inner_cone_deg < outer_cone_deg
                    && outer_cone_deg <= 90.0)
                {
                    return Err(value_err(
                        "spot light: 0 ≤ inner_cone_deg < outer_cone_deg ≤ 90",
                    ));
                }
                LightKind::Spot {
                    inner: inner_cone_deg.to_radians(),
                    outer: outer_cone_deg.to_radians(),
                }
            }
            other => {
                return Err(value_err(format!(
                    "unknown light '{other}' (expected directional, point or spot)"
                )))
            }
        };
        let all = position
            .iter()
            .chain(&direction)
            .chain(&color)
            .chain(std::iter::once(&intensity));
        if !all.clone().all(|x| x.is_finite()) || intensity < 0.0 {
            return Err(value_err("light: values must be finite, intensity ≥ 0"));
        }
        let d = Vec3::from_array(direction);
        if d.length_squared() == 0.0 {
            return Err(value_err("light: the direction must not be zero"));
        }
        if self.scene.default_lights {
            self.scene.draw.lights.clear();
            self.scene.default_lights = false;
        }
        self.scene.draw.lights.push(Light {
            kind,
            position: Vec3::from_array(position),
            direction: d.normalize(),
            color: Vec3::from_array(color),
            intensity,
            range,
            ..Default::default()
        });
        Ok(())
    }

    /// Sets the environment: a latitude–longitude image's path, or "sky".
    fn set_environment(&mut self, py: Python<'_>, spec: &str, intensity: f32) -> PyResult<()> {
        let limits = self.limits;
        let env = py
            .detach(|| {
                let mut warnings = Vec::new();
                scene::environment_from_image(spec, intensity, &limits, &mut warnings)
            })
            .map_err(py_err)?;
        self.scene.draw.environment = Some(Arc::new(env));
        Ok(())
    }

    /// Triangles in the scene (over every instance).
    fn triangle_count(&self) -> usize {
        self.scene.draw.triangle_count()
    }

    /// The world-space bounding box as (min, max), or None when empty.
    fn bounds(&self) -> Option<([f32; 3], [f32; 3])> {
        let b = self.scene.draw.bounds();
        (!b.is_empty()).then(|| (b.min.to_array(), b.max.to_array()))
    }

    /// Cameras the scene's files bring.
    fn camera_count(&self) -> usize {
        self.scene.draw.cameras.len()
    }

    /// Warnings from loading (a texture not found, …).
    fn warnings(&self) -> Vec<String> {
        self.scene.warnings.clone()
    }
}
