//! Real files from `assimp-testmodels`: load, check what was read, render, compare with golden
//! images (regression guards; the analytic tests live beside the code).

mod common;

use common::{check_golden, model};
use tessera::io::scene::scene_from_model;
use tessera::io::{load_model, Limits};
use tessera::render::{render, RenderSettings};

fn settings() -> RenderSettings {
    RenderSettings {
        width: 160,
        height: 120,
        spp: 4,
        ..Default::default()
    }
}

fn render_model(rel: &str, auto: bool) -> (tessera::render::Frame, usize) {
    let scene = scene_from_model(&model(rel), settings(), &Limits::default(), auto).unwrap();
    let (frame, stats) = render(&scene.draw, &scene.camera, &scene.settings, None).unwrap();
    assert!(
        frame.pixels.iter().all(|c| c.is_finite()),
        "{rel}: non-finite pixel"
    );
    (frame, stats.triangles)
}

/// Fraction of pixels that differ from the background: the model is in view and not tiny.
fn coverage(frame: &tessera::render::Frame) -> f32 {
    let bg = RenderSettings::default().background;
    frame
        .pixels
        .iter()
        .filter(|&&c| (c - bg).abs().max_element() > 1e-4)
        .count() as f32
        / frame.pixels.len() as f32
}

#[test]
fn box_textured_gltf() {
    let l = load_model(
        &model("glTF2/BoxTextured-glTF/BoxTextured.gltf"),
        &Limits::default(),
    )
    .unwrap();
    let dl = l.scene.flatten().unwrap();
    assert_eq!(dl.instances.len(), 1);
    let inst = &dl.instances[0];
    assert_eq!(
        (inst.mesh.vertex_count(), inst.mesh.triangle_count()),
        (24, 12)
    );
    let tex = inst
        .material
        .base_color_texture
        .as_ref()
        .expect("base colour texture");
    assert_eq!(
        (
            tex.flat().unwrap().base().width(),
            tex.flat().unwrap().base().height()
        ),
        (211, 211)
    );
    assert_eq!(
        tex.flat().unwrap().levels(),
        8,
        "211 → 105 → 52 → 26 → 13 → 6 → 3 → 1"
    );
    let (frame, tris) = render_model("glTF2/BoxTextured-glTF/BoxTextured.gltf", false);
    assert_eq!(tris, 12);
    assert!(coverage(&frame) > 0.2);
    check_golden("box_textured", &frame);
}

#[test]
fn box_textured_variants_agree() {
    // The .glb and the data-URI variants hold the same box and render identically. The
    // .gltf + .bin variant differs only in its sampler (assimp's copy sets wrapS =
    // MIRRORED_REPEAT, wrapT = CLAMP_TO_EDGE), which must be honoured.
    let rgb = |f: &tessera::render::Frame| tessera::output::to_rgb8(f, Default::default());
    let (a, _) = render_model("glTF2/BoxTextured-glTF/BoxTextured.gltf", false);
    let (b, _) = render_model("glTF2/BoxTextured-glTF-Binary/BoxTextured.glb", false);
    let (c, _) = render_model("glTF2/BoxTextured-glTF-Embedded/BoxTextured.gltf", false);
    assert_eq!(
        common::psnr(&rgb(&b), &rgb(&c)),
        f64::INFINITY,
        "glb vs embedded"
    );
    assert!(
        common::psnr(&rgb(&a), &rgb(&b)) < 40.0,
        "the mirrored sampler changes the image"
    );
    let l = load_model(
        &model("glTF2/BoxTextured-glTF/BoxTextured.gltf"),
        &Limits::default(),
    )
    .unwrap();
    let dl = l.scene.flatten().unwrap();
    let s = dl.instances[0]
        .material
        .base_color_texture
        .as_ref()
        .unwrap()
        .sampler;
    assert_eq!(
        (s.wrap_u, s.wrap_v),
        (
            tessera::texture::Wrap::MirroredRepeat,
            tessera::texture::Wrap::ClampToEdge
        )
    );
}

#[test]
fn two_cylinder_engine_glb() {
    let (frame, tris) = render_model(
        "glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb",
        true,
    );
    assert_eq!(tris, 121_496);
    assert!(coverage(&frame) > 0.1);
    check_golden("2cylinder_engine", &frame);
}

#[test]
fn spider_obj() {
    let l = load_model(&model("OBJ/spider.obj"), &Limits::default()).unwrap();
    let dl = l.scene.flatten().unwrap();
    assert_eq!(dl.instances.len(), 19);
    assert_eq!(dl.triangle_count(), 1368);
    assert!(
        dl.instances
            .iter()
            .any(|i| i.material.base_color_texture.is_some()),
        "map_Kd textures"
    );
    let (frame, _) = render_model("OBJ/spider.obj", false);
    assert!(coverage(&frame) > 0.05);
    check_golden("spider_obj", &frame);
}

#[test]
fn wuson_ply() {
    let l = load_model(&model("PLY/Wuson.ply"), &Limits::default()).unwrap();
    assert!(!l.warnings.is_empty(), "the stray header line is reported");
    let dl = l.scene.flatten().unwrap();
    let m = &dl.instances[0].mesh;
    assert_eq!(m.vertex_count(), 11184);
    assert_eq!(m.triangle_count(), 3732);
    assert_eq!(m.uvs.len(), 1, "s/t texture coordinates");
    let (frame, _) = render_model("PLY/Wuson.ply", false);
    check_golden("wuson_ply", &frame);
}

#[test]
fn spider_stl_binary_and_ascii_agree() {
    let (frame, tris) = render_model("STL/Spider_binary.stl", false);
    assert_eq!(tris, 1368);
    check_golden("spider_stl", &frame);
    let (ascii, tris) = render_model("STL/Spider_ascii.stl", false);
    assert_eq!(tris, 1368);
    assert!(
        common::psnr(
            &tessera::output::to_rgb8(&frame, Default::default()),
            &tessera::output::to_rgb8(&ascii, Default::default())
        ) > 40.0
    );
}

#[test]
fn khronos_texture_transform_test() {
    // Khronos' TextureTransformTest: every arrow must point at a green check mark when offset,
    // rotation, scale and the texCoord override of KHR_texture_transform are right (looked at;
    // the golden image guards it).
    let scene = scene_from_model(
        &model("glTF2/textureTransform/TextureTransformTest.gltf"),
        settings(),
        &Limits::default(),
        false,
    )
    .unwrap();
    let mut s = scene.settings.clone();
    s.shading_override = Some(tessera::scene::ShadingModel::Unlit);
    let (frame, stats) = render(&scene.draw, &scene.camera, &s, None).unwrap();
    assert_eq!(stats.triangles, 24);
    check_golden("texture_transform", &frame);
}

#[test]
fn stl_with_two_solids_reads_both() {
    let l = load_model(
        &model("STL/triangle_with_two_solids.stl"),
        &Limits::default(),
    )
    .unwrap();
    assert_eq!(l.scene.flatten().unwrap().triangle_count(), 2);
}

#[test]
fn off_cube() {
    let l = load_model(&model("OFF/Cube.off"), &Limits::default()).unwrap();
    let dl = l.scene.flatten().unwrap();
    assert_eq!(dl.triangle_count(), 12, "6 quads fan-triangulated");
}

#[test]
fn demo_scene() {
    let mut d = tessera::demo::demo_scene().unwrap();
    d.settings.width = 240;
    d.settings.height = 135;
    let (frame, stats) = render(&d.draw, &d.camera, &d.settings, None).unwrap();
    assert!(stats.triangles > 10_000);
    check_golden("demo", &frame);
}

/// Every file in `invalid/` and the malformed glTF files: a clear error naming the file, no
/// panic.
#[test]
fn malformed_files_give_clear_errors() {
    let mut files: Vec<std::path::PathBuf> = std::fs::read_dir(model("invalid"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    for rel in [
        "glTF2/IndexOutOfRange/IndexOutOfRange.gltf",
        "glTF2/IndexOutOfRange/AllIndicesOutOfRange.gltf",
        "glTF2/MissingBin/BoxTextured.gltf",
        "glTF2/SchemaFailures/sceneWrongType.gltf",
        "glTF2/BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb",
        "glTF2/IncorrectVertexArrays/Cube.gltf",
        "glTF2/wrongTypes/badArray.gltf",
        "glTF2/wrongTypes/badExtension.gltf",
        "glTF2/wrongTypes/badNumber.gltf",
        "glTF2/wrongTypes/badObject.gltf",
        "glTF2/wrongTypes/badString.gltf",
        "glTF2/wrongTypes/badUint.gltf",
    ] {
        files.push(model(rel));
    }
    files.sort();
    assert!(files.len() >= 25);
    for f in &files {
        let r = load_model(f, &Limits::default()).and_then(|l| l.scene.flatten().map(|_| ()));
        let e = r
            .expect_err(&format!("{} should be refused", f.display()))
            .to_string();
        assert!(
            e.contains(&*f.to_string_lossy()),
            "error names the file: {e}"
        );
        assert!(!e.contains("panic"), "{}: {e}", f.display());
    }
}

#[test]
fn recursive_nodes_are_refused_not_followed() {
    let f = model("glTF2/RecursiveNodes/RecursiveNodes.gltf");
    if !f.exists() {
        return;
    }
    let l = load_model(&f, &Limits::default()).unwrap();
    let e = l.scene.flatten().unwrap_err().to_string();
    assert!(e.contains("cycle"), "{e}");
}

/// The odd-but-valid and malformed files the reliability issue lists, each with the outcome
/// it must have: rendered (with something in view), or refused with a message naming the file
/// and the problem.
#[test]
fn listed_oddities_render_or_fail_cleanly() {
    enum Want {
        Renders,
        /// Renders, and covers at least this share of the frame.
        Covers(f32),
        Fails(&'static str),
    }
    use Want::*;
    let cases = [
        ("glTF2/BoxBadNormals-glTF-Binary/BoxBadNormals.glb", Renders),
        // "scene": 0 with no scenes array; a scene with no "nodes" (required by the schema).
        (
            "glTF2/TestNoRootNode/NoScene.gltf",
            Fails("scene: Index out of bounds"),
        ),
        (
            "glTF2/TestNoRootNode/SceneWithoutNodes.gltf",
            Fails("missing field `nodes`"),
        ),
        ("OBJ/box_UTF16BE.obj", Renders),
        ("OBJ/box_longline.obj", Renders),
        ("OBJ/box_without_lineending.obj", Renders),
        ("OBJ/concave_polygon.obj", Renders),
        ("OBJ/testline.obj", Renders),
        // "3.1+e2" is not a number: the line is named.
        (
            "OBJ/number_formats.obj",
            Fails("line 11: a position needs three numbers"),
        ),
        // Points: a few dots.
        ("OBJ/point_cloud.obj", Covers(1e-4)),
        ("OBJ/testpoints.obj", Covers(1e-4)),
    ];
    for (rel, want) in cases {
        let path = model(rel);
        let r = scene_from_model(&path, settings(), &Limits::default(), true)
            .and_then(|s| render(&s.draw, &s.camera, &s.settings, None).map(|(f, _)| f));
        match (want, r) {
            (Renders, Ok(frame)) => {
                assert!(frame.pixels.iter().all(|c| c.is_finite()), "{rel}");
                assert!(coverage(&frame) > 0.01, "{rel}: nothing in view");
            }
            (Covers(share), Ok(frame)) => {
                assert!(frame.pixels.iter().all(|c| c.is_finite()), "{rel}");
                assert!(
                    coverage(&frame) > share,
                    "{rel}: {} covered",
                    coverage(&frame)
                );
            }
            (Fails(what), Err(e)) => {
                let e = e.to_string();
                assert!(
                    e.contains(&*path.to_string_lossy()) && e.contains(what),
                    "{rel}: {e}"
                );
            }
            (Renders | Covers(_), Err(e)) => panic!("{rel} should render: {e}"),
            (Fails(what), Ok(_)) => panic!("{rel} should fail with '{what}'"),
        }
    }
}

/// OBJ `l` and `p` elements are polylines and points, not faces: `testline.obj` (only `l`)
/// has no triangles, `testmixed.obj` its six quads (12 triangles, closed once welded) besides
/// its 6 polylines and 24 points, and `point_cloud.obj` (vertices alone) 3 points.
#[test]
fn obj_lines_and_points_are_not_faces() {
    for (rel, triangles, polylines, points) in [
        ("OBJ/testline.obj", 0, 6, 0),
        ("OBJ/testmixed.obj", 12, 6, 24),
        ("OBJ/testpoints.obj", 0, 0, 24),
        ("OBJ/point_cloud.obj", 0, 0, 3),
    ] {
        let loaded = tessera::io::load_model(&model(rel), &Limits::default()).unwrap();
        assert_eq!(loaded.scene.polylines.len(), polylines, "{rel}");
        assert_eq!(loaded.scene.points.len(), points, "{rel}");
        let dl = loaded.scene.flatten().unwrap();
        assert_eq!(dl.triangle_count(), triangles, "{rel}");
        // Each polyline of testline and testmixed is a closed square of 4 vertices: 3
        // segments; a point is a segment of length 0.
        assert_eq!(dl.lines.len(), 3 * polylines + points, "{rel}");
    }
    let mut mixed = tessera::mesh::Mesh::default();
    let dl = tessera::io::load_model(&model("OBJ/testmixed.obj"), &Limits::default())
        .unwrap()
        .scene
        .flatten()
        .unwrap();
    for inst in &dl.instances {
        let base = mixed.positions.len() as u32;
        mixed.positions.extend(&inst.mesh.positions);
        mixed
            .indices
            .extend(inst.mesh.indices.iter().map(|t| t.map(|i| i + base)));
    }
    let r = tessera::mesh::topology::report(&mixed, true);
    assert!(r.is_watertight && r.duplicate_faces == 0, "{r:?}");
}

/// `concave_polygon.obj` is one 66-corner face: a ring closed through a bridge to its hole.
/// Ear clipping covers exactly the polygon's area (the shoelace formula over the face's
/// corners, read here from the file), where a fan covered the hole too.
#[test]
fn a_concave_obj_face_covers_its_own_area() {
    let path = model("OBJ/concave_polygon.obj");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut v: Vec<[f64; 3]> = Vec::new();
    let mut face: Vec<usize> = Vec::new();
    for line in text.lines() {
        let t: Vec<&str> = line.split_whitespace().collect();
        match t.first() {
            Some(&"v") => v.push([1, 2, 3].map(|k| t[k].parse().unwrap())),
            Some(&"f") => {
                face = t[1..]
                    .iter()
                    .map(|c| c.split('/').next().unwrap().parse::<usize>().unwrap() - 1)
                    .collect()
            }
            _ => {}
        }
    }
    assert_eq!(face.len(), 66);
    // The face lies in a plane x = const: its area is the shoelace formula in (y, z).
    let p: Vec<[f64; 3]> = face.iter().map(|&i| v[i]).collect();
    assert!(p.iter().all(|q| q[0] == p[0][0]));
    let n = p.len();
    let shoelace: f64 = (0..n)
        .map(|i| p[i][1] * p[(i + 1) % n][2] - p[(i + 1) % n][1] * p[i][2])
        .sum::<f64>()
        .abs()
        / 2.0;
    let dl = tessera::io::load_model(&path, &Limits::default())
        .unwrap()
        .scene
        .flatten()
        .unwrap();
    let mut area = 0.0f64;
    let mut triangles = 0;
    for inst in &dl.instances {
        for t in &inst.mesh.indices {
            let [a, b, c] = t.map(|i| inst.mesh.positions[i as usize].as_dvec3());
            area += (b - a).cross(c - a).length() / 2.0;
            triangles += 1;
        }
    }
    assert_eq!(triangles, 64);
    assert!(
        (area - shoelace).abs() < 1e-6 * shoelace.max(1.0),
        "triangles cover {area}, the polygon {shoelace}"
    );
}

/// A JPEG cut short decodes (the decoder fills the rest with grey) but is reported: a
/// warning naming the file; the whole file gives none.
#[test]
fn a_jpeg_cut_short_is_reported() {
    let path = model("LWO/LWO2/MappingModes/earthSpherical.jpg");
    let bytes = std::fs::read(&path).unwrap();
    let mut warnings = Vec::new();
    tessera::io::image::decode_texture(&bytes, &path, true, &Limits::default(), &mut warnings)
        .unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    let half = std::path::Path::new("half.jpg");
    tessera::io::image::decode_texture(
        &bytes[..bytes.len() / 2],
        half,
        true,
        &Limits::default(),
        &mut warnings,
    )
    .unwrap();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0].contains("half.jpg") && warnings[0].contains("cut short"));
}

/// Every model file of a supported kind in the whole corpus: it loads and renders to finite
/// pixels, or it is refused with a message that names it — and never through the panic guard
/// of `load_model` (that guard is a last resort, not a way of handling input).
#[test]
fn every_corpus_model_renders_or_fails_cleanly() {
    let files = tessera::io::model_files_under(&common::models());
    assert!(files.len() >= 90, "{} model files", files.len());
    let small = RenderSettings {
        width: 32,
        height: 24,
        threads: Some(2),
        ..Default::default()
    };
    let (mut ok, mut refused) = (0, 0);
    for f in &files {
        let r = scene_from_model(f, small.clone(), &Limits::default(), true)
            .and_then(|s| render(&s.draw, &s.camera, &s.settings, None));
        match r {
            Ok((frame, _)) => {
                assert!(
                    frame.pixels.iter().all(|c| c.is_finite()),
                    "{}",
                    f.display()
                );
                ok += 1;
            }
            Err(e) => {
                let e = e.to_string();
                assert!(
                    e.contains(&*f.to_string_lossy()),
                    "error names the file: {e}"
                );
                assert!(!e.contains("panic"), "{e}");
                refused += 1;
            }
        }
    }
    // assimp-testmodels 5.2.5: 57 of its 100 files render. The rest are glTF 1.0, files
    // requiring Draco or KHR_technique_webgl, point sets of other formats, and files
    // malformed on purpose. A loader that refused more would fail here.
    assert!(ok >= 57, "{ok} rendered, {refused} refused");
}
