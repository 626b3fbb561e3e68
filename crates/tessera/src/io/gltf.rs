//! glTF 2.0 (.gltf with external or data-URI buffers, .glb): the node hierarchy as a scene graph,
//! meshes, cameras, `pbrMetallicRoughness` base colour, `KHR_materials_unlit`,
//! `KHR_lights_punctual` and `KHR_texture_transform`.
//!
//! The `gltf` crate parses and validates the JSON; we check what it does not: accessor ranges
//! against the buffers, index values against the vertex count, attribute counts, finite
//! positions, and (in [`crate::scene::Scene::flatten`]) cycles in the node graph.
//! UVs: glTF puts (0,0) at the image's top-left; we flip v (v ↦ 1 − v) on load, and conjugate
//! texture transforms by the same flip.

use super::{Limits, Loaded};
use crate::math::{Mat3, Mat4, Vec2, Vec3, Vec4};
use crate::mesh::Mesh;
use crate::scene::material::{
    Channel, MapSource, MetallicRoughness, NormalMap, NormalSpace, ParamMap,
};
use crate::scene::{
    Camera, Light, LightKind, Material, Node, Primitive, Projection, Scene, ShadingModel,
    TextureBinding,
};
use crate::texture::{DownsampleFilter, Filter, MipMap, Sampler, TexCoordFn, Wrap};
use crate::{Error, Result};
use base64::Engine;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Largest .gltf/.glb file we read (2 GiB).
const MAX_FILE: u64 = 1 << 31;

pub fn load(path: &Path, limits: &Limits) -> Result<Loaded> {
    let bytes = super::read_file(path, MAX_FILE)?;
    preflight(&bytes, path)?;
    let gltf = gltf::Gltf::from_slice(&bytes)
        .map_err(|e| Error::invalid(path, "document", e.to_string()))?;
    let doc = gltf.document;
    let buffers = load_buffers(&doc, gltf.blob, path, limits)?;
    let mut ctx = Ctx {
        doc: &doc,
        path,
        limits,
        buffers: &buffers,
        textures: HashMap::new(),
        warnings: Vec::new(),
    };

    // Materials (index None = glTF's default material).
    let mut materials = Vec::new();
    for m in doc.materials() {
        materials.push(Arc::new(ctx.material(&m)?));
    }
    let default_material = Arc::new(Material::from_metallic_roughness(Vec4::ONE, 1.0, 1.0));

    // Meshes: one of ours per primitive.
    let mut meshes: Vec<Vec<Primitive>> = Vec::new();
    for mesh in doc.meshes() {
        let mut prims = Vec::new();
        for prim in mesh.primitives() {
            let Some(m) = ctx.primitive(&mesh, &prim)? else {
                continue;
            };
            let material = match prim.material().index() {
                Some(i) => materials[i].clone(),
                None => default_material.clone(),
            };
            prims.push(Primitive {
                mesh: Arc::new(m),
                material,
            });
        }
        meshes.push(prims);
    }

    // Nodes, one of ours per glTF node, same indices.
    let mut scene = Scene::default();
    for node in doc.nodes() {
        let local = Mat4::from_cols_array_2d(&node.transform().matrix());
        if !local.is_finite() {
            return Err(Error::invalid(
                path,
                format!("node {}", node.index()),
                "transform has a non-finite value",
            ));
        }
        scene.add_node(Node {
            name: node.name().unwrap_or("").to_string(),
            local,
            children: node.children().map(|c| c.index()).collect(),
            primitives: node
                .mesh()
                .map(|m| meshes[m.index()].clone())
                .unwrap_or_default(),
            camera: node.camera().map(|c| camera(&c)),
            light: node.light().map(|l| light(&l)),
        });
    }
    // glTF's node hierarchy is a forest: no node has two parents (or one parent twice). A file
    // that breaks this can name one subtree through exponentially many paths (ten levels of ten
    // references each is 10^10 instances), so it is refused here, before it is walked.
    let mut parent: Vec<Option<usize>> = vec![None; scene.nodes.len()];
    for (i, n) in scene.nodes.iter().enumerate() {
        for &c in &n.children {
            if let Some(slot) = parent.get_mut(c) {
                if let Some(first) = *slot {
                    return Err(Error::invalid(
                        path,
                        format!("node {c}"),
                        format!(
                            "is a child of node {first} and again of node {i} (glTF allows one parent)"
                        ),
                    ));
                }
                *slot = Some(i);
            }
        }
    }
    scene.roots = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(s) => s.nodes().map(|n| n.index()).collect(),
        None => {
            // No scene: draw every node that is nobody's child.
            let mut is_child = vec![false; scene.nodes.len()];
            for n in &scene.nodes {
                for &c in &n.children {
                    if let Some(x) = is_child.get_mut(c) {
                        *x = true;
                    }
                }
            }
            ctx.warnings.push(format!(
                "{}: no scene defined; drawing all root nodes",
                path.display()
            ));
            (0..scene.nodes.len()).filter(|&i| !is_child[i]).collect()
        }
    };
    Ok(Loaded {
        scene,
        warnings: ctx.warnings,
    })
}

struct Ctx<'a> {
    doc: &'a gltf::Document,
    path: &'a Path,
    limits: &'a Limits,
    buffers: &'a [Vec<u8>],
    /// Decoded images by (image index, sRGB).
    textures: HashMap<(usize, bool), Arc<MipMap>>,
    warnings: Vec<String>,
}

fn camera(c: &gltf::Camera) -> Camera {
    let projection = match c.projection() {
        gltf::camera::Projection::Perspective(p) => Projection::Perspective {
            yfov: p.yfov(),
            aspect: p.aspect_ratio().filter(|a| *a > 0.0 && a.is_finite()),
            znear: p.znear(),
            zfar: p.zfar(),
        },
        gltf::camera::Projection::Orthographic(o) => Projection::Orthographic {
            xmag: o.xmag(),
            ymag: o.ymag(),
            znear: o.znear(),
            zfar: o.zfar(),
        },
    };
    Camera {
        name: c.name().unwrap_or("").to_string(),
        projection,
    }
}

fn light(l: &gltf::khr_lights_punctual::Light) -> Light {
    use gltf::khr_lights_punctual::Kind;
    let kind = match l.kind() {
        Kind::Directional => LightKind::Directional,
        Kind::Point => LightKind::Point,
        Kind::Spot {
            inner_cone_angle,
            outer_cone_angle,
        } => LightKind::Spot {
            inner: inner_cone_angle,
            outer: outer_cone_angle,
        },
    };
    Light {
        name: l.name().unwrap_or("").to_string(),
        kind,
        color: Vec3::from_array(l.color()),
        intensity: l.intensity(),
        position: Vec3::ZERO,
        direction: -Vec3::Z,
        range: l.range(),
        shadow: None,
    }
}

fn wrap(w: gltf::texture::WrappingMode) -> Wrap {
    match w {
        gltf::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
        gltf::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
    }
}

/// KHR_texture_transform's matrix T·R·S in glTF UV space, conjugated by the v flip F so that it
/// acts on our coordinates: M = F · (T R S) · F, F(u, v) = (u, 1 − v).
fn texture_transform(offset: [f32; 2], rotation: f32, scale: [f32; 2]) -> Mat3 {
    let (s, c) = rotation.sin_cos();
    // Column-major: the spec's rotation matrix rows are (c, s, 0), (−s, c, 0).
    let t = Mat3::from_cols(Vec3::X, Vec3::Y, Vec3::new(offset[0], offset[1], 1.0));
    let r = Mat3::from_cols(Vec3::new(c, -s, 0.0), Vec3::new(s, c, 0.0), Vec3::Z);
    let sc = Mat3::from_diagonal(Vec3::new(scale[0], scale[1], 1.0));
    let f = Mat3::from_cols(Vec3::X, Vec3::new(0.0, -1.0, 0.0), Vec3::new(0.0, 1.0, 1.0));
    f * t * r * sc * f
}

impl<'a> Ctx<'a> {
    fn material(&mut self, m: &gltf::Material) -> Result<Material> {
        let pbr = m.pbr_metallic_roughness();
        let mut mat = Material::from_metallic_roughness(
            Vec4::from_array(pbr.base_color_factor()),
            pbr.metallic_factor(),
            pbr.roughness_factor(),
        );
        mat.name = m.name().unwrap_or("").to_string();
        if m.unlit() {
            mat.model = ShadingModel::Unlit;
            mat.base_color = Vec4::from_array(pbr.base_color_factor());
        }
        if let Some(info) = pbr.base_color_texture() {
            let b = self.binding(
                &info.texture(),
                info.tex_coord(),
                info.texture_transform(),
                true,
            )?;
            mat.base_color_texture = Some(b);
        }
        // §11.4.1–11.4.2 maps as glTF defines them: metalness (B) and roughness (G) per
        // sample, the normal map in the tangent frame with its scale, occlusion (R) with its
        // strength on the ambient term, emission = factor × texture.
        if let Some(info) = pbr.metallic_roughness_texture() {
            let texture = self.binding(
                &info.texture(),
                info.tex_coord(),
                info.texture_transform(),
                false,
            )?;
            if !m.unlit() {
                mat.base_color = Vec4::from_array(pbr.base_color_factor());
                mat.metallic_roughness = Some(MetallicRoughness {
                    metallic: pbr.metallic_factor(),
                    roughness: pbr.roughness_factor(),
                    texture,
                });
            }
        }
        if let Some(nt) = m.normal_texture() {
            let texture = self.binding(&nt.texture(), nt.tex_coord(), None, false)?;
            mat.normal_map = Some(NormalMap {
                texture,
                space: NormalSpace::Tangent,
                scale: nt.scale(),
            });
        }
        if let Some(ot) = m.occlusion_texture() {
            let texture = self.binding(&ot.texture(), ot.tex_coord(), None, false)?;
            mat.occlusion_map = Some((
                ParamMap {
                    source: MapSource::Texture(texture),
                    channel: Channel::R,
                    invert: false,
                },
                ot.strength(),
            ));
        }
        mat.emission = Vec3::from_array(m.emissive_factor());
        if let Some(info) = m.emissive_texture() {
            let texture = self.binding(
                &info.texture(),
                info.tex_coord(),
                info.texture_transform(),
                true,
            )?;
            mat.emission_map = Some(ParamMap {
                source: MapSource::Texture(texture),
                channel: Channel::Rgb,
                invert: false,
            });
        }
        Ok(mat)
    }

    /// A binding of texture `tex` through UV set `tex_coord` (KHR_texture_transform applied),
    /// decoded from sRGB for colour data.
    fn binding(
        &mut self,
        tex: &gltf::Texture,
        tex_coord: u32,
        transform: Option<gltf::texture::TextureTransform>,
        srgb: bool,
    ) -> Result<TextureBinding> {
        let texture = self.image(tex.source().index(), srgb)?;
        let s = tex.sampler();
        // glTF's minification filter picks ours (its magnification filter is then the level-0
        // lookup of the same family).
        use gltf::texture::{MagFilter, MinFilter};
        let filter = match (s.min_filter(), s.mag_filter()) {
            (Some(MinFilter::Nearest), _) => Filter::Nearest,
            (Some(MinFilter::Linear), _) => Filter::Bilinear,
            (Some(MinFilter::NearestMipmapNearest | MinFilter::LinearMipmapNearest), _) => {
                Filter::NearestLevel
            }
            (None, Some(MagFilter::Nearest)) => Filter::Nearest,
            _ => Filter::Trilinear,
        };
        let mut b = TextureBinding::new(
            texture,
            Sampler {
                filter,
                wrap_u: wrap(s.wrap_s()),
                wrap_v: wrap(s.wrap_t()),
                ..Default::default()
            },
        );
        b.coords = TexCoordFn::Uv(tex_coord as usize);
        if let Some(tt) = transform {
            b.transform = texture_transform(tt.offset(), tt.rotation(), tt.scale());
            if let Some(set) = tt.tex_coord() {
                b.coords = TexCoordFn::Uv(set as usize);
            }
        }
        Ok(b)
    }

    /// Decodes image `index` (once per colour space).
    fn image(&mut self, index: usize, srgb: bool) -> Result<Arc<MipMap>> {
        if let Some(t) = self.textures.get(&(index, srgb)) {
            return Ok(t.clone());
        }
        let element = format!("image {index}");
        let doc_img = self.doc_image(index)?;
        let (bytes, name): (Vec<u8>, PathBuf) = match doc_img.source() {
            gltf::image::Source::View { view, .. } => {
                let data = self.view_bytes(&view, &element)?;
                (data.to_vec(), self.path.to_path_buf())
            }
            gltf::image::Source::Uri { uri, .. } => {
                if uri.starts_with("data:") {
                    (
                        decode_data_uri(uri, self.path, &element, self.limits.max_image_bytes)?,
                        self.path.to_path_buf(),
                    )
                } else {
                    let file = super::refs::resolve(
                        self.path,
                        &element,
                        &percent_decode(uri),
                        self.limits,
                    )?;
                    let bytes = super::read_file(&file, self.limits.max_image_bytes)
                        .map_err(|e| Error::invalid(self.path, &element, e.to_string()))?;
                    (bytes, file)
                }
            }
        };
        let t = super::image::decode_texture(&bytes, &name, srgb, self.limits)?;
        let t = Arc::new(
            MipMap::new(t, DownsampleFilter::Box, (Wrap::Repeat, Wrap::Repeat)).compact8_if_exact(),
        );
        self.textures.insert((index, srgb), t.clone());
        Ok(t)
    }

    fn doc_image(&self, index: usize) -> Result<gltf::Image<'a>> {
        self.doc
            .images()
            .nth(index)
            .ok_or_else(|| Error::invalid(self.path, format!("image {index}"), "no such image"))
    }

    /// The bytes of a buffer view, checked against its buffer.
    fn view_bytes<'b>(&'b self, view: &gltf::buffer::View, element: &str) -> Result<&'b [u8]> {
        let buf = &self.buffers[view.buffer().index()];
        let (o, l) = (view.offset(), view.length());
        buf.get(o..o.saturating_add(l)).ok_or_else(|| {
            Error::invalid(
                self.path,
                element,
                format!(
                    "buffer view {} (bytes {o}..{}) runs past the end of buffer {} ({} bytes)",
                    view.index(),
                    o.saturating_add(l),
                    view.buffer().index(),
                    buf.len()
                ),
            )
        })
    }

    /// Checks that an accessor's elements fit in its buffer view and buffer, and that its count
    /// is within the limits.
    fn check_accessor(&self, a: &gltf::Accessor, element: &str) -> Result<()> {
        let count = a.count() as u64;
        if count > self.limits.max_elements {
            return Err(Error::limit(
                self.path,
                format!("{element}: accessor {} count {count}", a.index()),
                self.limits.max_elements,
            ));
        }
        if a.sparse().is_some() {
            return Err(Error::unsupported(
                self.path,
                format!("{element}: sparse accessor {}", a.index()),
            ));
        }
        let Some(view) = a.view() else {
            return Ok(()); // all zeros
        };
        let bytes = self.view_bytes(&view, element)?;
        let elem = a.size() as u64;
        let stride = view.stride().map(|s| s as u64).unwrap_or(elem);
        // The spec asks byteStride ≥ the element size; the gltf crate's readers assert it
        // (a fuzzer-found panic when it is smaller).
        if stride < elem {
            return Err(Error::invalid(
                self.path,
                format!("{element}: accessor {}", a.index()),
                format!(
                    "buffer view {} has byteStride {stride}, less than the {elem}-byte elements",
                    view.index()
                ),
            ));
        }
        let need = if count == 0 {
            0
        } else {
            a.offset() as u64 + stride * (count - 1) + elem
        };
        if need > bytes.len() as u64 {
            return Err(Error::invalid(
                self.path,
                format!("{element}: accessor {}", a.index()),
                format!(
                    "{count} elements of {elem} bytes (stride {stride}, offset {}) need {need} bytes, but buffer view {} has {}",
                    a.offset(),
                    view.index(),
                    bytes.len()
                ),
            ));
        }
        Ok(())
    }

    fn primitive(&mut self, mesh: &gltf::Mesh, prim: &gltf::Primitive) -> Result<Option<Mesh>> {
        use gltf::mesh::Mode;
        let element = format!("mesh {} primitive {}", mesh.index(), prim.index());
        let mode = prim.mode();
        if matches!(
            mode,
            Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip
        ) {
            self.warnings.push(format!(
                "{}: {element}: {mode:?} primitives are not drawn",
                self.path.display()
            ));
            return Ok(None);
        }
        for (semantic, a) in prim.attributes() {
            self.check_accessor(&a, &element)?;
            check_type(&semantic, &a, self.path, &element)?;
        }
        if let Some(a) = prim.indices() {
            self.check_accessor(&a, &element)?;
            use gltf::accessor::{DataType as T, Dimensions as D};
            if !matches!(
                (a.data_type(), a.dimensions()),
                (T::U8 | T::U16 | T::U32, D::Scalar)
            ) {
                return Err(type_error(
                    &a,
                    "indices",
                    "an unsigned integer scalar",
                    self.path,
                    &element,
                ));
            }
        }
        let reader = prim.reader(|b| self.buffers.get(b.index()).map(|d| d.as_slice()));
        let positions: Vec<Vec3> = reader
            .read_positions()
            .ok_or_else(|| Error::invalid(self.path, &element, "has no POSITION attribute"))?
            .map(Vec3::from_array)
            .collect();
        let n = positions.len();
        let normals = reader
            .read_normals()
            .map(|it| it.map(Vec3::from_array).collect::<Vec<_>>());
        let mut uvs = Vec::new();
        for set in 0..2 {
            match reader.read_tex_coords(set) {
                Some(t) => uvs.push(
                    t.into_f32()
                        .map(|[u, v]| Vec2::new(u, 1.0 - v))
                        .collect::<Vec<_>>(),
                ),
                None => break,
            }
        }
        // TANGENT: xyz along +u (unchanged by our v flip) and w the handedness; glTF's bitangent
        // w·(n × t) points up the image, which is +v in our convention too.
        let tangents = reader
            .read_tangents()
            .map(|it| it.map(Vec4::from_array).collect::<Vec<_>>());
        let colors = reader
            .read_colors(0)
            .map(|c| c.into_rgba_f32().map(Vec4::from_array).collect::<Vec<_>>());
        let flat: Vec<u32> = match reader.read_indices() {
            Some(i) => i.into_u32().collect(),
            None => (0..n as u32).collect(),
        };
        let mut indices = Vec::with_capacity(flat.len() / 3);
        match mode {
            Mode::Triangles => {
                if !flat.len().is_multiple_of(3) {
                    self.warnings.push(format!(
                        "{}: {element}: {} indices is not a multiple of 3; the rest is ignored",
                        self.path.display(),
                        flat.len()
                    ));
                }
                indices.extend(flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
            }
            Mode::TriangleStrip => {
                for i in 2..flat.len() {
                    // Every other triangle swaps two vertices to keep the winding.
                    indices.push(if i % 2 == 0 {
                        [flat[i - 2], flat[i - 1], flat[i]]
                    } else {
                        [flat[i - 1], flat[i - 2], flat[i]]
                    });
                }
            }
            Mode::TriangleFan => super::fan(&flat, &mut indices),
            _ => {}
        }
        let mut m = Mesh {
            name: mesh.name().unwrap_or("").to_string(),
            positions,
            normals,
            uvs,
            colors,
            tangents,
            indices,
        };
        m.validate()
            .map_err(|p| Error::invalid(self.path, &element, p.to_string()))?;
        if let Some(nr) = &mut m.normals {
            // glTF requires unit normals; zero or NaN ones are replaced by computed ones below.
            if nr
                .iter()
                .any(|v| !v.is_finite() || v.length_squared() < 1e-12)
            {
                self.warnings.push(format!(
                    "{}: {element}: invalid normals replaced by computed ones",
                    self.path.display()
                ));
                m.normals = None;
            }
        }
        m.ensure_normals();
        Ok(Some(m))
    }
}

/// Checks that an attribute we read has a component type and dimension glTF allows for it. The
/// gltf crate's readers assume so (`unreachable!()` otherwise: a fuzzer-found panic) and its
/// validation does not check it.
fn check_type(
    semantic: &gltf::Semantic,
    a: &gltf::Accessor,
    path: &Path,
    element: &str,
) -> Result<()> {
    use gltf::accessor::{DataType as T, Dimensions as D};
    use gltf::Semantic as S;
    let (t, d) = (a.data_type(), a.dimensions());
    let (ok, want) = match semantic {
        S::Positions | S::Normals => (matches!((t, d), (T::F32, D::Vec3)), "float VEC3"),
        S::Tangents => (matches!((t, d), (T::F32, D::Vec4)), "float VEC4"),
        S::TexCoords(_) => (
            matches!((t, d), (T::F32 | T::U8 | T::U16, D::Vec2)),
            "float, unsigned byte or unsigned short VEC2",
        ),
        S::Colors(_) => (
            matches!((t, d), (T::F32 | T::U8 | T::U16, D::Vec3 | D::Vec4)),
            "float, unsigned byte or unsigned short VEC3 or VEC4",
        ),
        _ => (true, ""), // not read
    };
    if ok {
        Ok(())
    } else {
        Err(type_error(a, &format!("{semantic:?}"), want, path, element))
    }
}

fn type_error(a: &gltf::Accessor, what: &str, want: &str, path: &Path, element: &str) -> Error {
    Error::invalid(
        path,
        format!("{element}: accessor {}", a.index()),
        format!(
            "{what} must be {want}, but the accessor is {:?} {:?}",
            a.data_type(),
            a.dimensions()
        ),
    )
}

/// The extensions tessera implements; a file that requires any other is refused by name.
const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_materials_unlit",
    "KHR_lights_punctual",
    "KHR_texture_transform",
];

/// Checks, before the full parse, what the gltf crate would report only as a schema error deep
/// in the file: a glTF 1.0 document (a different schema), a binary container of another
/// version, an extension the file requires that we do not implement (Draco compression, …).
fn preflight(bytes: &[u8], path: &Path) -> Result<()> {
    let u32_at = |o: usize| {
        bytes
            .get(o..o + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let json = if bytes.starts_with(b"glTF") {
        match u32_at(4) {
            Some(2) => {}
            Some(v) => {
                return Err(Error::unsupported(
                    path,
                    format!("binary glTF version {v} (tessera reads glTF 2.0)"),
                ))
            }
            None => return Ok(()),
        }
        let Some(len) = u32_at(12) else { return Ok(()) };
        match bytes.get(20..20usize.saturating_add(len as usize)) {
            Some(j) => j,
            None => return Ok(()), // the full parse names the truncation
        }
    } else {
        bytes
    };
    let Ok(doc) = serde_json::from_slice::<serde_json::Value>(json) else {
        return Ok(()); // the full parse gives the syntax error with its position
    };
    let version = doc.pointer("/asset/version").and_then(|v| v.as_str());
    // glTF 1.0 keeps its objects in maps keyed by name, 2.0 in arrays.
    let v1_maps = ["accessors", "meshes", "nodes"]
        .iter()
        .any(|k| doc.get(*k).is_some_and(|v| v.is_object()));
    match version {
        Some(v) if !v.starts_with("2.") => {
            return Err(Error::unsupported(
                path,
                format!("glTF version {v} (tessera reads glTF 2.0)"),
            ))
        }
        None if v1_maps => {
            return Err(Error::unsupported(
                path,
                "glTF 1.0 (objects keyed by name; tessera reads glTF 2.0)",
            ))
        }
        _ => {}
    }
    // gltf-json 1.4.1's validation indexes the accessor array with a primitive's POSITION
    // index unchecked (mesh.rs, `primitive_validate_hook`): an index past the end panics
    // inside the crate. Check every accessor index a primitive names first (found by the
    // fuzzer; fuzz/regressions/gltf/).
    let accessors = doc
        .get("accessors")
        .and_then(|a| a.as_array())
        .map_or(0, |a| a.len());
    let meshes = doc.get("meshes").and_then(|m| m.as_array());
    for (mi, mesh) in meshes.into_iter().flatten().enumerate() {
        let prims = mesh.get("primitives").and_then(|p| p.as_array());
        for (pi, prim) in prims.into_iter().flatten().enumerate() {
            let attributes = prim.get("attributes").and_then(|a| a.as_object());
            let named = attributes
                .into_iter()
                .flatten()
                .map(|(k, v)| (k.as_str(), v))
                .chain(prim.get("indices").map(|v| ("indices", v)));
            for (what, v) in named {
                if let Some(a) = v.as_u64().filter(|&a| a >= accessors as u64) {
                    return Err(Error::invalid(
                        path,
                        format!("mesh {mi} primitive {pi}"),
                        format!(
                            "{what} refers to accessor {a}, but there are {accessors} accessors"
                        ),
                    ));
                }
            }
        }
    }
    if let Some(req) = doc.get("extensionsRequired").and_then(|r| r.as_array()) {
        let missing: Vec<&str> = req
            .iter()
            .filter_map(|e| e.as_str())
            .filter(|e| !SUPPORTED_EXTENSIONS.contains(e))
            .collect();
        if !missing.is_empty() {
            return Err(Error::unsupported(
                path,
                format!(
                    "required extension{} {} (tessera implements {})",
                    if missing.len() > 1 { "s" } else { "" },
                    missing.join(", "),
                    SUPPORTED_EXTENSIONS.join(", ")
                ),
            ));
        }
    }
    Ok(())
}

/// Every buffer's bytes: the GLB binary chunk, a `data:` URI, or a file beside the model
/// (confined to its folder, see [`super::refs`]), each checked against its `byteLength` (a
/// shorter buffer is an error; a longer one is cut to `byteLength`, as the spec's padding rule
/// allows).
fn load_buffers(
    doc: &gltf::Document,
    mut blob: Option<Vec<u8>>,
    path: &Path,
    limits: &Limits,
) -> Result<Vec<Vec<u8>>> {
    let mut out = Vec::new();
    for b in doc.buffers() {
        let element = format!("buffer {}", b.index());
        let mut data = match b.source() {
            gltf::buffer::Source::Bin => blob.take().ok_or_else(|| {
                Error::invalid(
                    path,
                    &element,
                    "has no uri, but the file has no GLB binary chunk (or it is used twice)",
                )
            })?,
            gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                decode_data_uri(uri, path, &element, b.length() as u64)?
            }
            gltf::buffer::Source::Uri(uri) => {
                let file = super::refs::resolve(path, &element, &percent_decode(uri), limits)?;
                super::read_file(&file, MAX_FILE)
                    .map_err(|e| Error::invalid(path, &element, format!("cannot read it: {e}")))?
            }
        };
        let want = b.length();
        if data.len() < want {
            return Err(Error::invalid(
                path,
                &element,
                format!(
                    "byteLength is {want}, but the data has only {} bytes",
                    data.len()
                ),
            ));
        }
        data.truncate(want);
        out.push(data);
    }
    Ok(out)
}

/// Decodes `data:[<mime>][;base64],<data>`, refusing (before decoding) data that would
/// decode to more than `max` bytes.
fn decode_data_uri(uri: &str, path: &Path, element: &str, max: u64) -> Result<Vec<u8>> {
    let rest = uri.get(5..).unwrap_or("");
    let (meta, data) = rest
        .split_once(',')
        .ok_or_else(|| Error::invalid(path, element, "data URI has no ','"))?;
    // Base64 decodes 4 characters to 3 bytes; percent-encoding never grows.
    let decoded = if meta.ends_with(";base64") {
        data.len() as u64 / 4 * 3
    } else {
        data.len() as u64
    };
    if decoded > max.saturating_add(3) {
        return Err(Error::limit(
            path,
            format!("{element}: data URI of about {decoded} bytes"),
            max,
        ));
    }
    if meta.ends_with(";base64") {
        base64::engine::general_purpose::STANDARD
            .decode(data.trim())
            .map_err(|e| {
                Error::invalid(path, element, format!("data URI is not valid base64: {e}"))
            })
    } else {
        Ok(percent_decode(data).into_bytes())
    }
}

/// Decodes %XX escapes in a URI (glTF URIs are RFC 3986).
fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            let hex = |c: u8| (c as char).to_digit(16);
            if let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texture_transform_offset_moves_down_in_our_v() {
        // A glTF offset of +0.25 in v (downward in the image) is −0.25 in our v-up space.
        let m = texture_transform([0.0, 0.25], 0.0, [1.0, 1.0]);
        let p = m * Vec3::new(0.5, 0.5, 1.0);
        assert!((p.truncate() - Vec2::new(0.5, 0.25)).length() < 1e-6);
        // Scale about glTF's origin (our (0,1)): the top-left corner stays put.
        let m = texture_transform([0.0, 0.0], 0.0, [2.0, 2.0]);
        let p = m * Vec3::new(0.0, 1.0, 1.0);
        assert!((p.truncate() - Vec2::new(0.0, 1.0)).length() < 1e-6);
    }

    /// A small glTF written by hand: one triangle without indices (data-URI buffer), a node
    /// hierarchy with TRS and matrix transforms, a camera, a spot light, an unlit material.
    const HAND_MADE: &str = r#"{
      "asset": {"version": "2.0"},
      "extensionsUsed": ["KHR_lights_punctual", "KHR_materials_unlit"],
      "extensions": {"KHR_lights_punctual": {"lights": [
        {"type": "spot", "color": [1, 0.5, 0.25], "intensity": 3, "spot": {"innerConeAngle": 0.1, "outerConeAngle": 0.5}}
      ]}},
      "scene": 0,
      "scenes": [{"nodes": [0, 3]}],
      "nodes": [
        {"translation": [10, 0, 0], "rotation": [0, 0.7071068, 0, 0.7071068], "children": [1]},
        {"scale": [2, 2, 2], "translation": [0, 0, 1], "mesh": 0, "children": [2]},
        {"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,5,0,1], "extensions": {"KHR_lights_punctual": {"light": 0}}},
        {"translation": [0, 1, 8], "camera": 0}
      ],
      "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.05, "aspectRatio": 1.5}}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "material": 0}]}],
      "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.4, 0.6, 1]}, "extensions": {"KHR_materials_unlit": {}}}],
      "accessors": [
        {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
        {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}
      ],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 24}],
      "buffers": [{"byteLength": 60, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAAAAAAAAAAAAIA/AAAAAAAAAAAAAIA/"}]
    }"#;

    fn load_str(json: &str, name: &str) -> Result<Loaded> {
        let dir = std::env::temp_dir().join(format!("tessera-gltf-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join(format!("{name}.gltf"));
        std::fs::write(&f, json).unwrap();
        let r = load(&f, &Limits::default());
        std::fs::remove_dir_all(&dir).unwrap();
        r
    }

    #[test]
    fn hand_made_gltf_hierarchy_camera_light_material() {
        let l = load_str(HAND_MADE, "hand").unwrap();
        let dl = l.scene.flatten().unwrap();
        assert_eq!(dl.instances.len(), 1);
        let inst = &dl.instances[0];
        // Non-indexed: three vertices, one triangle; v flipped.
        assert_eq!(inst.mesh.indices, vec![[0, 1, 2]]);
        assert_eq!(
            inst.mesh.uvs[0],
            vec![
                Vec2::new(0.0, 1.0),
                Vec2::new(1.0, 1.0),
                Vec2::new(0.0, 0.0)
            ]
        );
        // world = T(10,0,0) · R_y(90°) · T(0,0,1) · S(2): object (1,0,0) → (2,0,1) → rotated
        // about Y by +90° (x → −z, z → x) → (1,0,−2) → (11,0,−2).
        let p = inst.model.transform_point3(Vec3::X);
        assert!((p - Vec3::new(11.0, 0.0, -2.0)).length() < 1e-5, "{p}");
        assert_eq!(inst.material.model, ShadingModel::Unlit);
        assert!((inst.material.base_color - Vec4::new(0.2, 0.4, 0.6, 1.0)).length() < 1e-6);
        // The light is a child of the mesh node: its matrix adds (0,5,0) in the scaled frame.
        assert_eq!(dl.lights.len(), 1);
        let light = &dl.lights[0];
        assert!(
            (light.position - Vec3::new(11.0, 10.0, 0.0)).length() < 1e-4,
            "{}",
            light.position
        );
        assert!(matches!(light.kind, LightKind::Spot { .. }));
        assert!((light.intensity - 3.0).abs() < 1e-6);
        // Camera: infinite far plane, aspect from the file, placed at (0,1,8).
        let cam = &dl.cameras[0];
        assert_eq!(cam.camera.aspect(), Some(1.5));
        assert!(matches!(
            cam.camera.projection,
            Projection::Perspective { zfar: None, .. }
        ));
        assert!(
            (cam.world_from_camera.transform_point3(Vec3::ZERO) - Vec3::new(0.0, 1.0, 8.0))
                .length()
                < 1e-6
        );
    }

    #[test]
    fn accessor_past_its_buffer_view_is_refused() {
        let bad = HAND_MADE.replace(
            r#""count": 3, "type": "VEC2""#,
            r#""count": 4, "type": "VEC2""#,
        );
        let e = load_str(&bad, "overrun")
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(e.contains("accessor 1") && e.contains("need"), "{e}");
    }

    #[test]
    fn percent_and_data_uris() {
        assert_eq!(percent_decode("a%20b.png"), "a b.png");
        assert_eq!(percent_decode("100%"), "100%");
        let d = decode_data_uri(
            "data:application/octet-stream;base64,AAEC",
            Path::new("x"),
            "b",
            3,
        )
        .unwrap();
        assert_eq!(d, vec![0, 1, 2]);
        assert!(decode_data_uri("data:;base64,@@@", Path::new("x"), "b", 100).is_err());
        // Refused by size before decoding.
        let big = format!("data:;base64,{}", "AAAA".repeat(1000));
        let e = decode_data_uri(&big, Path::new("x"), "buffer 0", 30).unwrap_err();
        assert!(e.to_string().contains("exceeds the limit"), "{e}");
    }

    #[test]
    fn accessor_of_2_pow_31_elements_is_refused_before_allocating() {
        let bad = HAND_MADE.replace(
            r#""count": 3, "type": "VEC3""#,
            r#""count": 2147483648, "type": "VEC3""#,
        );
        let e = load_str(&bad, "huge").map(|_| ()).unwrap_err().to_string();
        assert!(e.contains("accessor 0") && e.contains("limit"), "{e}");
        // Within the element limit but not within the 36-byte buffer view.
        let bad = HAND_MADE.replace(
            r#""count": 3, "type": "VEC3""#,
            r#""count": 1000000, "type": "VEC3""#,
        );
        let e = load_str(&bad, "long").map(|_| ()).unwrap_err().to_string();
        assert!(
            e.contains("accessor 0") && e.contains("need 12000000 bytes"),
            "{e}"
        );
    }

    #[test]
    fn buffer_shorter_than_its_byte_length_is_refused() {
        let bad = HAND_MADE.replace(r#""byteLength": 60,"#, r#""byteLength": 6000,"#);
        let e = load_str(&bad, "short").map(|_| ()).unwrap_err().to_string();
        assert!(e.contains("buffer 0") && e.contains("only 60 bytes"), "{e}");
    }

    #[test]
    fn buffer_uri_outside_the_folder_is_refused() {
        for uri in ["../secret.bin", "/etc/passwd", "file:///etc/passwd"] {
            let bad = HAND_MADE.replace(
                r#""uri": "data:application/octet-stream;base64,"#,
                &format!(r#""uri": "{uri}", "x": ""#),
            );
            let e = load_str(&bad, "outside")
                .map(|_| ())
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("buffer 0") && e.contains("--allow-outside-paths"),
                "{uri}: {e}"
            );
        }
        // A missing file inside the folder names the buffer and the file.
        let bad = HAND_MADE.replace(
            r#""uri": "data:application/octet-stream;base64,"#,
            r#""uri": "missing.bin", "x": ""#,
        );
        let e = load_str(&bad, "missing")
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(e.contains("buffer 0") && e.contains("missing.bin"), "{e}");
    }
}
