//! Hostile input: non-finite and degenerate geometry, crafted files that lie about
//! their sizes, text encodings and malformed lines. Each test writes its own files.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use tessera::io::Limits;
use tessera::math::{Mat4, Vec2, Vec3, Vec4};
use tessera::mesh::Mesh;
use tessera::render::{render, RenderSettings};
use tessera::scene::camera::look_at;
use tessera::scene::{
    Camera, DrawList, Instance, Material, PlacedCamera, ShadingModel, TextureBinding,
};
use tessera::texture::{test_image, DownsampleFilter, Filter, MipMap, Sampler, Wrap};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tessera-hostile-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Triangles that each break something: NaN, ±∞, zero area, slivers, behind the eye,
/// straddling the eye plane (w = 0), zero-length and NaN normals, UVs of 1e30 and NaN.
fn nasty_mesh() -> (Mesh, usize) {
    let nan = f32::NAN;
    let inf = f32::INFINITY;
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    let mut indices = Vec::new();
    let mut tri = |p: [Vec3; 3], n: [Vec3; 3], t: [Vec2; 3]| {
        let b = positions.len() as u32;
        positions.extend(p);
        normals.extend(n);
        uvs.extend(t);
        indices.push([b, b + 1, b + 2]);
    };
    let z = Vec3::Z;
    let (nz, uv0) = ([z; 3], [Vec2::ZERO, Vec2::X, Vec2::Y]);
    let v = |x: f32, y: f32, zz: f32| Vec3::new(x, y, zz);
    // Non-finite positions: each of these three must be skipped and counted.
    tri(
        [v(nan, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0)],
        nz,
        uv0,
    );
    tri(
        [v(inf, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0)],
        nz,
        uv0,
    );
    tri(
        [v(0.0, -inf, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, inf)],
        nz,
        uv0,
    );
    let skipped = 3;
    // Zero area (a repeated vertex, and three collinear points) and a sliver.
    tri(
        [v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0), v(1.0, 1.0, 0.0)],
        nz,
        uv0,
    );
    tri(
        [v(-1.0, -1.0, 0.0), v(0.0, 0.0, 0.0), v(1.0, 1.0, 0.0)],
        nz,
        uv0,
    );
    tri(
        [v(-2.0, 0.0, 0.0), v(2.0, 1e-7, 0.0), v(2.0, 0.0, 0.0)],
        nz,
        uv0,
    );
    // Behind the camera (eye at z = 5 looking at −z), and straddling its plane.
    tri(
        [v(-1.0, 0.0, 9.0), v(1.0, 0.0, 9.0), v(0.0, 1.0, 9.0)],
        nz,
        uv0,
    );
    tri(
        [v(-1.0, -0.5, 4.0), v(1.0, -0.5, 6.0), v(0.0, 0.5, 5.0)],
        nz,
        uv0,
    );
    tri(
        [v(-3.0, -1.0, -2.0), v(3.0, -1.0, 20.0), v(0.0, 2.0, 5.0)],
        nz,
        uv0,
    );
    // Zero-length and NaN normals on a good triangle; infinite normals on another.
    tri(
        [v(-1.5, -1.5, 0.0), v(-0.5, -1.5, 0.0), v(-1.0, -0.5, 0.0)],
        [Vec3::ZERO, Vec3::splat(nan), z],
        uv0,
    );
    tri(
        [v(0.5, -1.5, 0.0), v(1.5, -1.5, 0.0), v(1.0, -0.5, 0.0)],
        [Vec3::splat(inf), -z, Vec3::ZERO],
        uv0,
    );
    // Huge and NaN texture coordinates.
    tri(
        [v(-1.5, 0.5, 0.0), v(-0.5, 0.5, 0.0), v(-1.0, 1.5, 0.0)],
        nz,
        [Vec2::splat(1e30), Vec2::new(-1e30, 3.0), Vec2::ZERO],
    );
    tri(
        [v(0.5, 0.5, 0.0), v(1.5, 0.5, 0.0), v(1.0, 1.5, 0.0)],
        nz,
        [Vec2::splat(nan), Vec2::new(inf, 0.0), Vec2::new(0.0, -inf)],
    );
    // A big, fine triangle so there is something normal to see as well.
    tri(
        [v(-4.0, -4.0, -1.0), v(4.0, -4.0, -1.0), v(0.0, 4.0, -1.0)],
        nz,
        uv0,
    );
    let mesh = Mesh {
        name: "nasty".into(),
        positions,
        normals: Some(normals),
        uvs: vec![uvs],
        colors: None,
        tangents: None,
        indices,
    };
    (mesh, skipped)
}

#[test]
fn non_finite_and_degenerate_geometry_never_makes_a_non_finite_pixel() {
    let (mesh, skipped) = nasty_mesh();
    let mesh = Arc::new(mesh);
    let tex = Arc::new(MipMap::new(
        test_image::checkerboard(64, 8, Vec4::ONE, Vec4::new(0.0, 0.0, 0.0, 1.0)),
        DownsampleFilter::Box,
        (Wrap::Repeat, Wrap::Repeat),
    ));
    let cam = PlacedCamera {
        camera: Camera::perspective(1.2, 0.1, Some(100.0)),
        world_from_camera: look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y),
    };
    let models = [
        ShadingModel::Unlit,
        ShadingModel::Lambert,
        ShadingModel::Phong,
        ShadingModel::BlinnPhong,
        ShadingModel::Gooch,
        ShadingModel::Toon,
    ];
    let filters = [
        Filter::Nearest,
        Filter::Bilinear,
        Filter::NearestLevel,
        Filter::Trilinear,
        Filter::Anisotropic,
        Filter::Ewa,
    ];
    for (i, &model) in models.iter().enumerate() {
        let filter = filters[i % filters.len()];
        let material = Arc::new(Material {
            model,
            base_color: Vec4::ONE,
            specular: Vec3::splat(0.5),
            shininess: 40.0,
            base_color_texture: Some(TextureBinding::new(
                tex.clone(),
                Sampler::new(filter, Wrap::Repeat),
            )),
            ..Default::default()
        });
        let mut dl = DrawList {
            instances: vec![Instance::new(mesh.clone(), material, Mat4::IDENTITY)],
            ..Default::default()
        };
        dl.lights = tessera::io::scene::default_lights(&cam);
        let mut settings = RenderSettings {
            width: 96,
            height: 64,
            spp: 4,
            filter_override: Some(filter),
            threads: Some(2),
            ..Default::default()
        };
        settings.lines.silhouettes = true;
        settings.lines.creases = true;
        settings.lines.wireframe = i % 2 == 0;
        if i == 3 {
            settings.shadows = Some(Default::default());
        }
        let (frame, stats) = render(&dl, &cam, &settings, None).unwrap();
        let bad = frame.pixels.iter().filter(|p| !p.is_finite()).count();
        assert_eq!(bad, 0, "{model:?} / {filter:?}: {bad} non-finite pixels");
        assert_eq!(
            stats.non_finite, skipped,
            "{model:?}: skipped triangles counted"
        );
        // The good triangle is drawn: the centre pixel is not background.
        let c = frame.pixel(48, 40);
        assert!(
            c != settings.background,
            "{model:?}: nothing drawn at the centre"
        );
    }
}

/// CRC-32 (IEEE), for writing PNG chunks by hand.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &b in bytes {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

fn png_header(w: u32, h: u32) -> Vec<u8> {
    let mut v = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend(w.to_be_bytes());
    ihdr.extend(h.to_be_bytes());
    ihdr.extend([8, 2, 0, 0, 0]); // 8-bit RGB
    v.extend(13u32.to_be_bytes());
    v.extend(&ihdr);
    v.extend(crc32(&ihdr).to_be_bytes());
    // A token IDAT and IEND: the decoder must refuse before it gets here.
    for (name, data) in [
        (&b"IDAT"[..], &[0x78u8, 0x9c, 0x03, 0, 0, 0, 0, 1][..]),
        (b"IEND", &[]),
    ] {
        let mut chunk = name.to_vec();
        chunk.extend(data);
        v.extend((data.len() as u32).to_be_bytes());
        v.extend(&chunk);
        v.extend(crc32(&chunk).to_be_bytes());
    }
    v
}

#[test]
fn png_claiming_100000_squared_is_refused_before_allocating() {
    let d = scratch("png");
    let p = d.join("huge.png");
    std::fs::write(&p, png_header(100_000, 100_000)).unwrap();
    let e = tessera::io::image::read_texture(&p, true, &Limits::default(), &mut Vec::new())
        .unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("huge.png") && msg.contains("limit"), "{msg}");
    // The same header within the side limit but over the byte limit.
    let p = d.join("wide.png");
    std::fs::write(&p, png_header(16000, 16000)).unwrap();
    let small = Limits {
        max_image_bytes: 64 << 20,
        ..Limits::default()
    };
    let msg = tessera::io::image::read_texture(&p, true, &small, &mut Vec::new())
        .unwrap_err()
        .to_string();
    assert!(msg.contains("limit"), "{msg}");
    // A correct tiny header is accepted as far as the header goes (the data is garbage).
    let p = d.join("tiny.png");
    std::fs::write(&p, png_header(1, 1)).unwrap();
    let r = tessera::io::image::read_texture(&p, true, &Limits::default(), &mut Vec::new());
    if let Err(e) = r {
        assert!(!e.to_string().contains("limit"), "{e}");
    }
}

#[test]
fn ply_and_stl_counts_are_checked_against_the_file_length() {
    let d = scratch("counts");
    let ply = d.join("liar.ply");
    std::fs::write(
        &ply,
        "ply\nformat binary_little_endian 1.0\nelement vertex 10000000\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\0\0\0\0",
    )
    .unwrap();
    let msg = tessera::io::load_model(&ply, &Limits::default())
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("liar.ply") && msg.contains("element counts") && msg.contains("15 bytes"),
        "{msg}"
    );
    // Over the element limit.
    let few = Limits {
        max_elements: 1000,
        ..Limits::default()
    };
    std::fs::write(
        &ply,
        "ply\nformat ascii 1.0\nelement vertex 5000\nproperty float x\nend_header\n",
    )
    .unwrap();
    let msg = tessera::io::load_model(&ply, &few)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("count 5000") && msg.contains("limit of 1000"),
        "{msg}"
    );

    // Binary STL: an 80-byte header, then a triangle count of 2^31 with no triangles after it.
    let stl = d.join("liar.stl");
    let mut b = vec![0u8; 80];
    b.extend((1u32 << 31).to_le_bytes());
    b.extend([0u8; 50]);
    std::fs::write(&stl, &b).unwrap();
    let msg = tessera::io::load_model(&stl, &Limits::default())
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("liar.stl") && msg.contains("says 2147483648 triangles"),
        "{msg}"
    );
}

fn load_obj(dir: &Path, name: &str, bytes: &[u8]) -> tessera::Result<tessera::io::Loaded> {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    tessera::io::load_model(&p, &Limits::default())
}

#[test]
fn obj_errors_name_the_line_and_utf16_is_read() {
    let d = scratch("obj");
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    // UTF-16 with a byte-order mark, both byte orders, gives the same triangle as UTF-8.
    let mut be = vec![0xFE, 0xFF];
    let mut le = vec![0xFF, 0xFE];
    for u in text.encode_utf16() {
        be.extend(u.to_be_bytes());
        le.extend(u.to_le_bytes());
    }
    for (name, bytes) in [("be.obj", be), ("le.obj", le)] {
        let l = load_obj(&d, name, &bytes).unwrap();
        let dl = l.scene.flatten().unwrap();
        assert_eq!(dl.instances[0].mesh.indices.len(), 1, "{name}");
    }
    let bom8 = [&[0xEF, 0xBB, 0xBF][..], text.as_bytes()].concat();
    assert!(load_obj(&d, "bom8.obj", &bom8).is_ok());
    // Malformed lines: the error names the line.
    for (body, line, what) in [
        ("v 0 0 0\nv 1 0 x\nv 0 1 0\nf 1 2 3\n", 2, "three numbers"),
        (
            "v 0 0 0\nv 1 0 0\n\nv 0 1 0\nvt 0.5\nf 1 2 3\n",
            5,
            "texture coordinate",
        ),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n", 4, "vertex 7"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n", 4, "vertex -4"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3/a\n", 4, "whole number"),
        ("v 0 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", 1, "non-zero"),
    ] {
        let e = load_obj(&d, "bad.obj", body.as_bytes())
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(&format!("line {line}")) && e.contains(what),
            "{body:?}: {e}"
        );
    }
    // Latin-1 names (legacy exporters) are read, with a warning naming the first such line.
    let latin1 = b"v 0 0 0\nv 1 0 0\nv 0 1 0\ng Terraind\xe6k\nf 1 2 3\n";
    let l = load_obj(&d, "latin1.obj", latin1).unwrap();
    let w = l.warnings.join("\n");
    assert!(
        w.contains("line 4 is not UTF-8") && w.contains("Latin-1"),
        "{w}"
    );
    // A nameless `usemtl` means the default material, not an error.
    let l = load_obj(
        &d,
        "nameless.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl\nf 1 2 3\n",
    )
    .unwrap();
    assert!(l.warnings.join("\n").contains("without a name"));
    // ... or the MTL's nameless material, when it has one (Blender writes such a pair).
    std::fs::write(d.join("n.mtl"), "newmtl \nKd 0.5 0.25 0.125\nKs 0\n").unwrap();
    let l = load_obj(
        &d,
        "nameless2.obj",
        b"mtllib n.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl\nf 1 2 3\n",
    )
    .unwrap();
    let dl = l.scene.flatten().unwrap();
    assert_eq!(
        dl.instances[0].material.base_color,
        Vec4::new(0.5, 0.25, 0.125, 1.0)
    );
    // Binary junk is refused.
    let e = load_obj(&d, "junk.obj", b"v 0 0 0\n\x00\xff\xfe")
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.contains("binary data"), "{e}");
}

#[test]
fn malformed_mtl_is_a_warning_with_its_line_not_a_panic() {
    let d = scratch("mtl");
    // tobj panics on a colour with fewer than three numbers; we must not reach it.
    std::fs::write(
        d.join("m.mtl"),
        "newmtl a\nKd 0.5 0.5 0.5\nnewmtl b\nKs 1 1\n",
    )
    .unwrap();
    let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl b\nf 1 2 3\n";
    let l = load_obj(&d, "t.obj", obj.as_bytes()).unwrap();
    let w = l.warnings.join("\n");
    assert!(
        w.contains("m.mtl") && w.contains("line 4") && w.contains("'Ks'"),
        "{w}"
    );
    // One number is r = g = b, as the MTL definition allows (tobj alone panics on it).
    std::fs::write(d.join("m.mtl"), "newmtl b\nKd 0.25\n").unwrap();
    let l = load_obj(&d, "t1.obj", obj.as_bytes()).unwrap();
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
    let dl = l.scene.flatten().unwrap();
    assert_eq!(
        dl.instances[0].material.base_color,
        Vec4::new(0.25, 0.25, 0.25, 1.0)
    );
    // An MTL texture outside the folder is refused (a warning), inside it is used.
    std::fs::write(d.join("m.mtl"), "newmtl a\nKd 1 1 1\nmap_Kd /etc/passwd\n").unwrap();
    let l = load_obj(&d, "t2.obj", obj.replace("usemtl b", "usemtl a").as_bytes()).unwrap();
    let w = l.warnings.join("\n");
    assert!(
        w.contains("map_Kd") && w.contains("--allow-outside-paths"),
        "{w}"
    );
}

#[test]
fn gltf_node_with_two_parents_is_refused_before_it_multiplies() {
    // Nine levels of nodes naming the next one ten times each, then a mesh: 10^9 instances if
    // walked. glTF requires a forest, so the loader refuses it with the node named.
    let d = scratch("laughs");
    let mut nodes: Vec<String> = (1..10)
        .map(|i| format!("{{\"children\": [{}]}}", vec![i.to_string(); 10].join(",")))
        .collect();
    nodes.push("{\"mesh\": 0}".into());
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
        "nodes": [{}],
        "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}}}]}}],
        "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}}],
        "bufferViews": [{{"buffer": 0, "byteLength": 36}}],
        "buffers": [{{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}}]}}"#,
        nodes.join(",")
    );
    let p = d.join("laughs.gltf");
    std::fs::write(&p, json).unwrap();
    let e = tessera::io::load_model(&p, &Limits::default())
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.contains("node 1") && e.contains("one parent"), "{e}");
}

/// Replays `fuzz/regressions/TARGET/*` (inputs that once crashed, hung or exhausted memory, or
/// that were written to reach a known panic in a dependency) the way the fuzz target of that
/// name feeds them: each must load or fail with an error naming the file.
#[test]
fn fuzz_regressions_load_or_fail_cleanly() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/regressions");
    let d = scratch("regressions");
    let mut n = 0;
    for target in std::fs::read_dir(&root).unwrap().flatten() {
        let t = target.file_name().to_string_lossy().into_owned();
        for f in std::fs::read_dir(target.path()).unwrap().flatten() {
            let bytes = std::fs::read(f.path()).unwrap();
            let name = f.file_name().to_string_lossy().into_owned();
            let r: tessera::Result<()> = match t.as_str() {
                "obj" | "ply" | "stl" | "gltf" => {
                    let ext = if t == "gltf" && bytes.starts_with(b"glTF") {
                        "glb"
                    } else {
                        &t
                    };
                    let p = d.join(format!("{name}.{ext}"));
                    std::fs::write(&p, &bytes).unwrap();
                    tessera::io::load_model(&p, &Limits::default())
                        .and_then(|l| l.scene.flatten().map(|_| ()))
                }
                "mtl" => {
                    std::fs::write(d.join("f.mtl"), &bytes).unwrap();
                    let obj = b"mtllib f.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n";
                    load_obj(&d, "m.obj", obj).map(|_| ())
                }
                "image" => {
                    let p = d.join(format!("{name}.png"));
                    std::fs::write(&p, &bytes).unwrap();
                    tessera::io::image::read_texture(&p, true, &Limits::default(), &mut Vec::new())
                        .map(|_| ())
                }
                "scene" => {
                    let p = d.join(format!("{name}.toml"));
                    std::fs::write(&p, &bytes).unwrap();
                    tessera::io::scene::load_scene_file(&p, &Limits::default()).map(|_| ())
                }
                other => panic!("unknown fuzz target folder '{other}'"),
            };
            if let Err(e) = r {
                let e = e.to_string();
                assert!(!e.contains("panic"), "{t}/{name}: {e}");
                assert!(e.contains(&name) || e.contains("m.obj"), "{t}/{name}: {e}");
            }
            n += 1;
        }
    }
    assert!(n >= 3, "{n} regression inputs");
}

#[test]
fn obj_indices_past_any_vertex_count_are_errors_not_wrapped_reads() {
    // 6148914691236517206 ≈ 2^64/3: multiplied by a component count it wraps past the bounds
    // check; it must be refused, naming the line, for vertices, texture coordinates and normals.
    let d = scratch("obj-huge-index");
    let head = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n";
    for face in [
        "f 1 2 6148914691236517206",
        "f 1/1/6148914691236517206 2/1/1 3/1/1",
        "f 1/99999999999999999999 2 3",
    ] {
        let e = load_obj(&d, "huge.obj", format!("{head}{face}\n").as_bytes())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 6") && e.contains("past any vertex count"),
            "{face}: {e}"
        );
    }
    assert!(load_obj(
        &d,
        "ok.obj",
        format!("{head}f 1/1/1 2/1/1 -1/1/1\n").as_bytes()
    )
    .is_ok());
}

/// Every channel of every pixel of a float render of `input` (a model or a scene file), and
/// the load's warnings.
fn render_float(input: &Path) -> (Vec<f32>, Vec<String>) {
    let s = RenderSettings {
        width: 48,
        height: 32,
        ..Default::default()
    };
    let sc = if input.extension().is_some_and(|e| e == "toml") {
        tessera::io::scene::load_scene_file(input, &Limits::default()).map(|mut d| {
            d.settings.width = 48;
            d.settings.height = 32;
            d
        })
    } else {
        tessera::io::scene::scene_from_model(input, s, &Limits::default(), true)
    }
    .unwrap();
    let (frame, _) = render(&sc.draw, &sc.camera, &sc.settings, None).unwrap();
    let px = frame.pixels.iter().flat_map(|p| p.to_array()).collect();
    (px, sc.warnings)
}

#[test]
fn values_too_large_for_f32_never_reach_the_pixels() {
    let d = scratch("non-finite-values");
    // An MTL colour past f32's range, and vertex colours of NaN (OBJ's `v x y z r g b`).
    std::fs::write(
        d.join("k.mtl"),
        "newmtl hot\nKd 1e39 1e39 1e39\nKs 1e39 0 0\n",
    )
    .unwrap();
    std::fs::write(
        d.join("k.obj"),
        "mtllib k.mtl\nv 0 0 0 nan 0 0\nv 1 0 0 1 1 1\nv 0 1 0 1 1 1\nusemtl hot\nf 1 2 3\n",
    )
    .unwrap();
    // A glTF light of intensity 1e39 (infinite once read as f32).
    let tri = "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA";
    std::fs::write(
        d.join("l.gltf"),
        format!(
            r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0, 1]}}],
            "extensionsUsed": ["KHR_lights_punctual"],
            "extensions": {{"KHR_lights_punctual": {{"lights": [{{"type": "point", "intensity": 1e39}}]}}}},
            "nodes": [{{"mesh": 0}}, {{"translation": [0, 0, 2], "extensions": {{"KHR_lights_punctual": {{"light": 0}}}}}}],
            "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}}}]}}],
            "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}}],
            "bufferViews": [{{"buffer": 0, "byteLength": 36}}],
            "buffers": [{{"byteLength": 36, "uri": "data:application/octet-stream;base64,{tri}"}}]}}"#
        ),
    )
    .unwrap();
    for (file, says) in [
        ("k.obj", "material 'hot': specular colour, base colour"),
        ("l.gltf", "light 0"),
    ] {
        let (px, warnings) = render_float(&d.join(file));
        assert!(
            px.iter().all(|c| c.is_finite()),
            "{file}: a pixel is not finite"
        );
        assert!(
            warnings
                .iter()
                .any(|w| w.contains(says) && w.contains("not finite")),
            "{file}: {warnings:?}"
        );
    }
    // A scene file's nan, inf or 1e39 is an error naming the key.
    for (text, key) in [
        ("[render]\nambient = [nan, 0, 0]\n", "render.ambient[0]"),
        (
            "[[light]]\ntype = \"point\"\nposition = [0, 1, 2]\nintensity = 1e39\n",
            "light 0.intensity",
        ),
        (
            "[[object]]\nshape = \"cube\"\ntranslate = [0, -inf, 0]\n",
            "object 0.translate[1]",
        ),
    ] {
        let p = d.join("s.toml");
        std::fs::write(&p, text).unwrap();
        let e = tessera::io::scene::load_scene_file(&p, &Limits::default()).unwrap_err();
        assert!(e.to_string().contains(key), "{e}");
    }
}

#[test]
fn exr_textures_with_nan_or_infinite_texels_are_made_finite() {
    let d = scratch("exr-texels");
    let p = d.join("t.exr");
    exr::prelude::write_rgba_file(&p, 4, 4, |x, y| {
        let v = match (x, y) {
            (0, 0) => f32::NAN,
            (1, 0) => f32::INFINITY,
            _ => 0.5,
        };
        (v, v, v, 1.0f32)
    })
    .unwrap();
    let mut warnings = Vec::new();
    let t = tessera::io::image::read_texture(&p, false, &Limits::default(), &mut warnings).unwrap();
    assert!(t.texels().iter().all(|c| c.is_finite()));
    assert_eq!(t.texel(0, 3).x, 0.0, "NaN → 0 (EXR rows run top down)");
    assert_eq!(t.texel(1, 3).x, 65504.0);
    assert!(
        warnings.len() == 1 && warnings[0].contains("2 texels"),
        "{warnings:?}"
    );
}

/// A GLB of `json` (its "BIN" chunk `bin`).
fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
    let mut j = json.as_bytes().to_vec();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while !b.len().is_multiple_of(4) {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = Vec::new();
    for w in [0x4654_6C67u32, 2, total as u32, j.len() as u32, 0x4E4F_534A] {
        out.extend(w.to_le_bytes());
    }
    out.extend(&j);
    for w in [b.len() as u32, 0x004E_4942] {
        out.extend(w.to_le_bytes());
    }
    out.extend(&b);
    out
}

#[test]
fn repeated_images_and_primitives_are_read_once_and_instances_are_budgeted() {
    let d = scratch("amplified");
    // One triangle with UVs, and one 64×64 PNG that twelve images name (one buffer view).
    let mut bin: Vec<u8> = [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
        .iter()
        .chain(&[0.0f32, 0.0, 1.0, 0.0, 0.0, 1.0])
        .flat_map(|f| f.to_le_bytes())
        .collect();
    let mut png = Vec::new();
    image::RgbaImage::from_pixel(64, 64, image::Rgba([200, 100, 50, 255]))
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    bin.extend(&png);
    let k = 12;
    let list = |f: &dyn Fn(usize) -> String| (0..k).map(f).collect::<Vec<_>>().join(",");
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [{nodes}]}}],
        "nodes": [{node}], "meshes": [{meshes}], "materials": [{materials}],
        "textures": [{textures}], "images": [{images}],
        "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}},
                      {{"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}}],
        "bufferViews": [{{"buffer": 0, "byteLength": 36}}, {{"buffer": 0, "byteOffset": 36, "byteLength": 24}},
                        {{"buffer": 0, "byteOffset": 60, "byteLength": {png}}}],
        "buffers": [{{"byteLength": {all}}}]}}"#,
        nodes = list(&|i| i.to_string()),
        node = list(&|i| format!(r#"{{"mesh": {i}, "translation": [{i}, 0, 0]}}"#)),
        meshes = list(&|i| format!(
            r#"{{"primitives": [{{"attributes": {{"POSITION": 0, "TEXCOORD_0": 1}}, "material": {i}}}, {{"attributes": {{"TEXCOORD_0": 1, "POSITION": 0}}, "material": {i}}}]}}"#
        )),
        materials = list(&|i| format!(
            r#"{{"pbrMetallicRoughness": {{"baseColorTexture": {{"index": {i}}}}}}}"#
        )),
        textures = list(&|i| format!(r#"{{"source": {i}}}"#)),
        images = list(&|_| r#"{"bufferView": 2, "mimeType": "image/png"}"#.to_string()),
        png = png.len(),
        all = bin.len(),
    );
    let p = d.join("repeats.glb");
    std::fs::write(&p, glb(&json, &bin)).unwrap();
    let l = tessera::io::load_model(&p, &Limits::default()).unwrap();
    let dl = l.scene.flatten().unwrap();
    assert_eq!(dl.instances.len(), 2 * k);
    let first = &dl.instances[0];
    let tex = |i: &Instance| match &i.material.base_color_texture.as_ref().unwrap().texture {
        tessera::scene::material::TextureImage::Flat(m) => Arc::as_ptr(m),
        _ => unreachable!(),
    };
    for inst in &dl.instances {
        // Twelve images of one buffer view: one decode. 24 primitives of the same
        // accessors: one mesh.
        assert_eq!(tex(inst), tex(first));
        assert!(Arc::ptr_eq(&inst.mesh, &first.mesh));
    }
    // Instances multiply what a frame sets up: the budget refuses before allocating.
    let mut dl = dl;
    let one = dl.instances[0].clone();
    dl.instances = (0..40_000)
        .map(|i| {
            let mut c = one.clone();
            c.set_model(Mat4::from_translation(Vec3::new(
                0.0,
                0.0,
                -(i as f32) * 1e-4,
            )));
            c
        })
        .collect();
    let cam = PlacedCamera {
        camera: Camera::perspective(1.0, 0.1, None),
        world_from_camera: look_at(Vec3::new(0.5, 0.5, 3.0), Vec3::new(0.5, 0.5, 0.0), Vec3::Y),
    };
    let tight = RenderSettings {
        width: 32,
        height: 32,
        max_memory: 4 << 20,
        ..Default::default()
    };
    let e = render(&dl, &cam, &tight, None).unwrap_err().to_string();
    assert!(
        e.contains("40000 triangles set up") && e.contains("memory budget of 4 MiB"),
        "{e}"
    );
    let roomy = RenderSettings {
        max_memory: 64 << 20,
        ..tight
    };
    assert!(render(&dl, &cam, &roomy, None).is_ok());
}

#[test]
fn polygons_fanned_around_one_corner_many_times_load_in_linear_time() {
    // 2000 copies of one 255-gon: every triangle of every fan meets at the first corner
    // (half a million triangles around one position). Creased normals group the corners
    // there by plane instead of comparing each with each.
    let d = scratch("fans");
    let n = 255;
    let mut text = format!(
        "ply\nformat ascii 1.0\nelement vertex {n}\nproperty float x\nproperty float y\nproperty float z\nelement face 2000\nproperty list uchar int vertex_indices\nend_header\n"
    );
    for i in 0..n {
        let a = i as f32 * std::f32::consts::TAU / n as f32;
        text += &format!("{} {} 0\n", a.cos(), a.sin());
    }
    let face = format!(
        "{n} {}\n",
        (0..n).map(|i| i.to_string()).collect::<Vec<_>>().join(" ")
    );
    for _ in 0..2000 {
        text += &face;
    }
    let p = d.join("fans.ply");
    std::fs::write(&p, text).unwrap();
    let l = tessera::io::load_model(&p, &Limits::default()).unwrap();
    let dl = l.scene.flatten().unwrap();
    let m = &dl.instances[0].mesh;
    assert_eq!(m.indices.len(), 2000 * (n - 2));
    let normals = m.normals.as_ref().unwrap();
    assert!(
        normals.iter().all(|v| (v.z.abs() - 1.0).abs() < 1e-5),
        "a flat disk's normals are ±z"
    );
    // The memory budget caps what a file may become.
    let small = Limits {
        max_memory: 16 << 20,
        ..Limits::default()
    };
    let e = tessera::io::load_model(&p, &small)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.contains("memory budget of 16 MiB"), "{e}");
}
