//! Wavefront OBJ with MTL materials (through `tobj`): polygons triangulated, one mesh per
//! object/group and material. MTL: `Kd` → diffuse colour, `Ks` → specular colour c_p, `Ns` →
//! Phong exponent p, `map_Kd` → diffuse texture (sRGB), `d` → alpha. OBJ texture coordinates
//! already have v up, as ours do. Kd values are taken as linear.

use super::{Limits, Loaded};
use crate::math::{Vec2, Vec3, Vec4};
use crate::mesh::Mesh;
use crate::scene::{Material, Primitive, ShadingModel, TextureBinding};
use crate::texture::{DownsampleFilter, Filter, MipMap, Sampler, Wrap};
use crate::{Error, Result};
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

/// Largest OBJ file we read (4 GiB).
const MAX_FILE: u64 = 1 << 32;

pub fn load(path: &Path, limits: &Limits) -> Result<Loaded> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.len() > MAX_FILE {
        return Err(Error::limit(
            path,
            format!("file size {} bytes", meta.len()),
            MAX_FILE,
        ));
    }
    let opts = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, mtl) =
        tobj::load_obj(path, &opts).map_err(|e| Error::invalid(path, "OBJ data", obj_error(&e)))?;
    let mut warnings = Vec::new();
    let base = path.parent().unwrap_or(Path::new("."));
    let mats: Vec<tobj::Material> = match mtl {
        Ok(m) => m,
        Err(e) => {
            warnings.push(format!(
                "{}: materials not loaded: {}",
                path.display(),
                obj_error(&e)
            ));
            Vec::new()
        }
    };
    let mut textures: HashMap<String, Option<Arc<MipMap>>> = HashMap::new();
    let mut materials = Vec::new();
    for m in &mats {
        let mut mat = Material {
            name: m.name.clone(),
            model: ShadingModel::BlinnPhong,
            ..Default::default()
        };
        if let Some(kd) = m.diffuse {
            mat.base_color = Vec3::from_array(kd).extend(1.0);
        }
        if let Some(d) = m.dissolve {
            mat.base_color.w = d;
        }
        mat.specular = m.specular.map(Vec3::from_array).unwrap_or(Vec3::ZERO);
        if let Some(ns) = m.shininess {
            mat.shininess = ns.max(1.0);
        }
        if let Some(map) = &m.diffuse_texture {
            let tex = textures.entry(map.clone()).or_insert_with(|| {
                let file = base.join(map.replace('\\', "/"));
                match super::image::read_texture(&file, true, limits) {
                    Ok(t) => Some(Arc::new(MipMap::new(
                        t,
                        DownsampleFilter::Box,
                        (Wrap::Repeat, Wrap::Repeat),
                    ))),
                    Err(e) => {
                        warnings.push(format!("material '{}': texture not loaded: {e}", m.name));
                        None
                    }
                }
            });
            if let Some(t) = tex {
                // A texture replaces Kd rather than tinting it, as most OBJ exporters intend.
                mat.base_color = Vec4::new(1.0, 1.0, 1.0, mat.base_color.w);
                mat.base_color_texture = Some(TextureBinding::new(
                    t.clone(),
                    Sampler::new(Filter::Trilinear, Wrap::Repeat),
                ));
            }
        }
        materials.push(Arc::new(mat));
    }
    let default = Arc::new(Material::default());
    let mut prims = Vec::new();
    for (mi, model) in models.iter().enumerate() {
        let mesh = &model.mesh;
        let element = format!("object {mi} ('{}')", model.name);
        let n = mesh.positions.len() / 3;
        if n as u64 > limits.max_elements || (mesh.indices.len() / 3) as u64 > limits.max_elements {
            return Err(Error::limit(
                path,
                format!("{element} size"),
                limits.max_elements,
            ));
        }
        let positions: Vec<Vec3> = mesh
            .positions
            .chunks_exact(3)
            .map(|p| Vec3::new(p[0], p[1], p[2]))
            .collect();
        let normals = (mesh.normals.len() == mesh.positions.len() && !mesh.normals.is_empty())
            .then(|| {
                mesh.normals
                    .chunks_exact(3)
                    .map(|p| Vec3::new(p[0], p[1], p[2]))
                    .collect()
            });
        let uvs = if mesh.texcoords.len() / 2 == n && n > 0 {
            vec![mesh
                .texcoords
                .chunks_exact(2)
                .map(|t| Vec2::new(t[0], t[1]))
                .collect()]
        } else {
            Vec::new()
        };
        let colors = (mesh.vertex_color.len() == mesh.positions.len() && n > 0).then(|| {
            mesh.vertex_color
                .chunks_exact(3)
                .map(|c| Vec4::new(c[0], c[1], c[2], 1.0))
                .collect()
        });
        let indices: Vec<[u32; 3]> = mesh
            .indices
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        if indices.is_empty() {
            continue;
        }
        let mut m = Mesh {
            name: model.name.clone(),
            positions,
            normals,
            uvs,
            colors,
            tangents: None,
            indices,
        };
        m.validate()
            .map_err(|p| Error::invalid(path, &element, p.to_string()))?;
        m.ensure_normals();
        let material = mesh
            .material_id
            .and_then(|i| materials.get(i).cloned())
            .unwrap_or_else(|| default.clone());
        prims.push(Primitive {
            mesh: Arc::new(m),
            material,
        });
    }
    if prims.is_empty() {
        return Err(Error::invalid(path, "file", "contains no faces"));
    }
    let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("obj");
    Ok(Loaded {
        scene: super::single_node_scene(name, prims),
        warnings,
    })
}

fn obj_error(e: &tobj::LoadError) -> String {
    use tobj::LoadError as E;
    match e {
        E::OpenFileFailed => "cannot open the file".into(),
        E::ReadError => "cannot read the file (not UTF-8 text?)".into(),
        E::UnrecognizedCharacter => "unrecognized character".into(),
        E::PositionParseError => "a 'v' line has a malformed position".into(),
        E::NormalParseError => "a 'vn' line has a malformed normal".into(),
        E::TexcoordParseError => "a 'vt' line has malformed texture coordinates".into(),
        E::FaceParseError => "an 'f' line is malformed".into(),
        E::MaterialParseError => "a material statement is malformed".into(),
        E::InvalidObjectName => "an 'o' line has an invalid name".into(),
        E::FaceVertexOutOfBounds => "a face refers to a vertex that does not exist".into(),
        E::FaceTexCoordOutOfBounds => {
            "a face refers to a texture coordinate that does not exist".into()
        }
        E::FaceNormalOutOfBounds => "a face refers to a normal that does not exist".into(),
        E::FaceColorOutOfBounds => "a face refers to a vertex colour that does not exist".into(),
        E::InvalidLoadOptionConfig => "invalid load options".into(),
        E::GenericFailure => "the file could not be parsed".into(),
        E::InvalidPolygon => "a face has fewer than three vertices".into(),
        #[allow(unreachable_patterns)]
        _ => format!("{e:?}"),
    }
}
