//! glTF 2.0 (.gltf with external or data-URI buffers, .glb): the node hierarchy as a scene graph,
//! meshes, cameras, `pbrMetallicRoughness` base colour, `KHR_materials_unlit`,
//! `KHR_lights_punctual` and `KHR_texture_transform`.
//!
//! The `gltf` crate parses and validates the JSON; we check what it does not: accessor ranges
//! against the buffers, index values against the vertex count, attribute counts, finite
//! positions, and (in [`crate::scene::Scene::flatten`]) cycles in the node graph.
//! UVs: glTF puts (0,0) at the image's top-left; we flip v (v ↦ 1 − v) on load, and conjugate
//! texture transforms by the same flip.

mod buffers;
mod materials;
mod preflight;
mod primitives;
mod read;

use super::{Limits, Loaded};
use crate::math::{Mat4, Vec3, Vec4};
use crate::scene::{Camera, Light, LightKind, Material, Node, Primitive, Projection, Scene};
use crate::texture::MipMap;
use crate::{Error, Result};
use buffers::load_buffers;
use preflight::preflight;
use std::collections::HashMap;

/// What makes two primitives one mesh: their attributes' accessors (by semantic), their
/// indices' accessor and their mode.
type PrimitiveKey = (Vec<(String, usize)>, Option<usize>, u32);

/// Where an image's bytes come from: a buffer view, or a URI (known by its length and hash).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) enum ImageSource {
    View(usize),
    Uri(usize, u64),
}
use std::path::Path;
use std::sync::Arc;

/// Largest .gltf/.glb file we read (2 GiB).
pub(super) const MAX_FILE: u64 = 1 << 31;

pub fn load(path: &Path, limits: &Limits) -> Result<Loaded> {
    let bytes = crate::io::read_file(path, MAX_FILE)?;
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

    ctx.warnings.extend(ignored_features(&doc, path));

    // Materials (index None = glTF's default material).
    let mut materials = Vec::new();
    for m in doc.materials() {
        materials.push(Arc::new(ctx.material(&m)?));
    }
    let default_material = Arc::new(Material::from_metallic_roughness(Vec4::ONE, 1.0, 1.0));

    // Meshes: one of ours per primitive. Primitives that read the same accessors in the same
    // mode are one mesh, read once (a small file can repeat a large primitive many times).
    let mut meshes: Vec<Vec<Primitive>> = Vec::new();
    let mut read: HashMap<PrimitiveKey, Arc<crate::mesh::Mesh>> = HashMap::new();
    for mesh in doc.meshes() {
        let mut prims = Vec::new();
        for prim in mesh.primitives() {
            let mut attributes: Vec<(String, usize)> = prim
                .attributes()
                .map(|(sem, a)| (sem.to_string(), a.index()))
                .collect();
            attributes.sort();
            let key = (
                attributes,
                prim.indices().map(|a| a.index()),
                prim.mode().as_gl_enum(),
            );
            let m = match read.get(&key) {
                Some(m) => m.clone(),
                None => {
                    let Some(m) = ctx.primitive(&mesh, &prim)? else {
                        continue;
                    };
                    let m = Arc::new(m);
                    read.insert(key, m.clone());
                    m
                }
            };
            let material = match prim.material().index() {
                Some(i) => materials[i].clone(),
                None => default_material.clone(),
            };
            prims.push(Primitive { mesh: m, material });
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

/// What the loader of one file works with.
pub(super) struct Ctx<'a> {
    pub(super) doc: &'a gltf::Document,
    pub(super) path: &'a Path,
    pub(super) limits: &'a Limits,
    pub(super) buffers: &'a [Vec<u8>],
    /// Decoded images by (image index, sRGB).
    pub(super) textures: HashMap<(ImageSource, bool), Arc<MipMap>>,
    pub(super) warnings: Vec<String>,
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

/// A `KHR_lights_punctual` light. Its intensity is photometric (lux for a directional light,
/// candela for point and spot lights, so intensity/d² is lux at distance d): an irradiance E,
/// where tessera's light colour is the radiance E/π a white Lambertian surface facing the
/// light reflects ([`crate::shading::pbr`]), hence the division by π. This is how three.js
/// and Filament read the extension: their Lambertian BRDF is base/π under an irradiance of
/// the light's intensity.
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
        intensity: l.intensity() / std::f32::consts::PI,
        position: Vec3::ZERO,
        direction: -Vec3::Z,
        range: l.range(),
        shadow: None,
    }
}

/// One warning for each feature of the file that tessera does not read: animations (the
/// rest pose is drawn), skins (meshes drawn as they are, unskinned), morph targets (the base
/// shapes), and extensions the file uses (but does not require: those are refused) that are
/// not implemented.
fn ignored_features(doc: &gltf::Document, path: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut say = |n: usize, what: &str| {
        if n > 0 {
            out.push(format!("{}: {n} {what}", path.display()));
        }
    };
    say(
        doc.animations().count(),
        "animation(s) not played: the rest pose is drawn",
    );
    say(
        doc.skins().count(),
        "skin(s) not applied: the meshes are drawn unskinned",
    );
    let morphed = doc
        .meshes()
        .flat_map(|m| m.primitives())
        .filter(|p| p.morph_targets().next().is_some())
        .count();
    say(
        morphed,
        "primitive(s) with morph targets: the base shapes are drawn, weights ignored",
    );
    let unread: Vec<&str> = doc
        .extensions_used()
        .filter(|e| !preflight::SUPPORTED_EXTENSIONS.contains(e))
        .collect();
    if !unread.is_empty() {
        out.push(format!(
            "{}: extension(s) not read: {}",
            path.display(),
            unread.join(", ")
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::buffers::{decode_data_uri, percent_decode};
    use super::materials::texture_transform;
    use super::*;
    use crate::math::{Vec2, Vec3};
    use crate::shading::ShadingModel;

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

    /// Animations, skins, morph targets and extensions not read are each named once.
    #[test]
    fn ignored_features_are_named() {
        let json = HAND_MADE
            .replace(
                r#""extensionsUsed": ["KHR_lights_punctual", "KHR_materials_unlit"],"#,
                r#""extensionsUsed": ["KHR_lights_punctual", "KHR_materials_unlit", "KHR_materials_clearcoat"],
                   "animations": [{"channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}],
                                   "samplers": [{"input": 2, "output": 3}]}],"#,
            )
            .replace(
                r#""accessors": ["#,
                r#""accessors": [
        {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},"#,
            )
            .replace(
                r#"{"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}"#,
                r#"{"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"},
        {"bufferView": 0, "componentType": 5126, "count": 1, "type": "SCALAR", "min": [0], "max": [0]},
        {"bufferView": 0, "componentType": 5126, "count": 1, "type": "VEC3"}"#,
            )
            .replace(
                r#""attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "material": 0"#,
                r#""attributes": {"POSITION": 1, "TEXCOORD_0": 2}, "material": 0, "targets": [{"POSITION": 1}]"#,
            );
        let l = load_str(&json, "ignored").unwrap();
        let all = l.warnings.join("\n");
        for what in [
            "1 animation(s) not played",
            "1 primitive(s) with morph targets",
            "extension(s) not read: KHR_materials_clearcoat",
        ] {
            assert!(all.contains(what), "{what} in {all}");
        }
        assert!(!all.contains("skin"), "{all}");
        // The file as it was names nothing.
        let plain = load_str(HAND_MADE, "plain").unwrap();
        assert!(plain.warnings.is_empty(), "{:?}", plain.warnings);
    }

    /// Two triangles folded 90° along a shared edge: four shared vertices, six u16 indices
    /// (their accessor given `index_fields` besides the usual), no NORMAL.
    fn folded_pair(index_fields: &str) -> String {
        use base64::Engine;
        let pos: [[f32; 3]; 4] = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let idx: [u16; 6] = [0, 1, 2, 0, 3, 1];
        let mut bytes: Vec<u8> = pos.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
        bytes.extend(idx.iter().flat_map(|i| i.to_le_bytes()));
        let data = base64::engine::general_purpose::STANDARD.encode(&bytes);
        format!(
            r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
            "nodes": [{{"mesh": 0}}],
            "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1}}]}}],
            "accessors": [
              {{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,1]}},
              {{"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"{index_fields}}}],
            "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 12}}],
            "buffers": [{{"byteLength": {}, "uri": "data:application/octet-stream;base64,{data}"}}]}}"#,
            bytes.len()
        )
    }

    #[test]
    fn an_index_offset_near_2_pow_64_is_an_error_not_a_drawing_without_indices() {
        let e = load_str(
            &folded_pair(r#", "byteOffset": 18446744073709551614"#),
            "wrap",
        )
        .map(|_| ())
        .unwrap_err()
        .to_string();
        assert!(e.contains("accessor 1") && e.contains("need"), "{e}");
    }

    #[test]
    fn a_primitive_without_normals_is_flat_shaded() {
        // Two triangles folded 90° along a shared edge, four shared vertices, no NORMAL: glTF
        // asks for flat normals, so each triangle gets its own vertices with its plane normal
        // (smoothing would tilt both toward the fold).
        let json = folded_pair("");
        let l = load_str(&json, "flat").unwrap();
        let dl = l.scene.flatten().unwrap();
        let m = &dl.instances[0].mesh;
        assert_eq!(m.positions.len(), 6);
        assert_eq!(m.indices, vec![[0, 1, 2], [3, 4, 5]]);
        let n = m.normals.as_ref().unwrap();
        for (k, want) in [Vec3::Z, Vec3::Y].into_iter().enumerate() {
            for v in &n[3 * k..3 * k + 3] {
                assert!((v.abs() - want).length() < 1e-6, "triangle {k}: {v}");
            }
        }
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
        assert!((light.intensity - 3.0 / std::f32::consts::PI).abs() < 1e-6);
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

    #[test]
    fn metallic_roughness_materials_are_pbr_with_their_emissive_strength() {
        let json = HAND_MADE
            .replace(
                r#""materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.4, 0.6, 1]}, "extensions": {"KHR_materials_unlit": {}}}],"#,
                r#""materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.4, 0.6, 1], "metallicFactor": 0.25, "roughnessFactor": 0.5}, "emissiveFactor": [1, 0.5, 0], "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4}}}],"#,
            )
            .replace(
                r#""extensionsUsed": ["KHR_lights_punctual", "KHR_materials_unlit"],"#,
                r#""extensionsUsed": ["KHR_lights_punctual", "KHR_materials_emissive_strength"],"#,
            );
        let l = load_str(&json, "pbr").unwrap();
        assert!(l.warnings.is_empty(), "{:?}", l.warnings);
        let dl = l.scene.flatten().unwrap();
        let m = &dl.instances[0].material;
        assert_eq!(m.model, ShadingModel::Pbr);
        // glTF's base colour, unscaled, and its factors.
        assert!((m.base_color - Vec4::new(0.2, 0.4, 0.6, 1.0)).length() < 1e-6);
        let mr = m.metallic_roughness.as_ref().unwrap();
        assert_eq!((mr.metallic, mr.roughness), (0.25, 0.5));
        assert!(
            (m.emission - Vec3::new(4.0, 2.0, 0.0)).length() < 1e-6,
            "{}",
            m.emission
        );
    }
}
