//! The command line as a user meets it: exit codes, messages, files written or not.

mod common;

use common::*;
use std::path::Path;
use std::process::Command;

#[test]
fn demo_renders_with_no_files() {
    let d = scratch("demo");
    let out = d.join("demo.png");
    let o = tessera(&[
        "render",
        "-o",
        out.to_str().unwrap(),
        "--width",
        "320",
        "--height",
        "180",
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (320, 180));
    assert_eq!(files_in(&d), vec!["demo.png"], "no temporary file left");
}

#[test]
fn exr_output_is_float() {
    let d = scratch("exr");
    let out = d.join("demo.exr");
    let o = tessera(&[
        "render",
        "-o",
        out.to_str().unwrap(),
        "--width",
        "64",
        "--height",
        "36",
        "--spp",
        "1",
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The image crate here is built without EXR (the library tests read EXR back with the exr
    // crate): check the magic number and that it holds 4-byte floats for 3 channels.
    let bytes = std::fs::read(&out).unwrap();
    assert_eq!(&bytes[..4], &[0x76, 0x2f, 0x31, 0x01], "OpenEXR magic");
    assert!(bytes.len() > 64 * 36 * 3 * 4 / 4, "{} bytes", bytes.len());
}

#[test]
fn bad_model_exits_1_with_a_message_and_writes_nothing() {
    let d = scratch("bad");
    let out = d.join("out.png");
    std::fs::write(&out, b"previous contents").unwrap();
    let bad = models().join("glTF2/IndexOutOfRange/IndexOutOfRange.gltf");
    let o = tessera(&["render", bad.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.starts_with("error: "), "{e}");
    assert!(
        e.contains("IndexOutOfRange.gltf") && e.contains("vertex index"),
        "{e}"
    );
    assert!(!e.contains("panicked"), "{e}");
    assert_eq!(std::fs::read(&out).unwrap(), b"previous contents");
    assert_eq!(files_in(&d), vec!["out.png"]);
}

#[test]
fn missing_input_and_unknown_format_are_errors() {
    let o = tessera(&["render", "/nonexistent/model.obj", "-o", "/tmp/x.png"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("/nonexistent/model.obj"));
    // An output format tessera cannot write is a usage error.
    let o = tessera(&["render", "-o", "/tmp/x.bmp"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains(".png, .jpg or .exr"), "{}", stderr(&o));
}

#[test]
fn usage_errors_exit_2() {
    for args in [
        vec!["render", "--spp", "3"],
        vec!["render", "--spp", "many"],
        vec!["render", "--shading", "toon-ish"],
        vec!["render", "--frobnicate"],
        vec!["paint"],
        vec!["render", "--width", "0"],
        vec!["render", "--height", "0"],
        vec!["render", "--threads", "0"],
        vec!["bench", "x.toml", "--threads", "0"],
        vec!["render", "--pcf", "4"],
        vec!["render", "--lines", "silhouette"],
        vec!["render", "--crease-angle", "400"],
        vec!["render", "--line-width", "0"],
        vec!["render", "--max-aniso", "0.5"],
        vec!["render", "--env-intensity", "-1"],
        vec!["render", "--shadow-bias", "-0.5"],
        vec!["render", "--shadow-resolution", "0"],
        vec!["render", "--filter", "sharpest"],
        vec!["render", "-o", "x.bmp"],
        vec!["bench", "x.toml", "-o", "x.gif"],
        vec!["uv-layout", "m.obj", "-o", "x.tga"],
        vec!["figure", "foo"],
    ] {
        let o = tessera(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn negative_numbers_are_values() {
    // A negative number is read as the option's value and refused for its range, not taken
    // for an unknown flag.
    for (args, what) in [
        (
            vec!["render", "--height", "-5"],
            "invalid value '-5' for '--height",
        ),
        (
            vec!["render", "--env-intensity", "-1"],
            "must be at least 0, got -1",
        ),
        (
            vec!["bench", "x.toml", "--frames", "-2"],
            "invalid value '-2' for '--frames",
        ),
    ] {
        let o = tessera(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains(what), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn help_lists_every_option() {
    let o = tessera(&["render", "--help"]);
    assert!(o.status.success());
    let h = String::from_utf8_lossy(&o.stdout);
    for opt in [
        "--output",
        "--width",
        "--height",
        "--spp",
        "--shading",
        "--normals",
        "--interpolation",
        "--filter",
        "--cull",
        "--color-space",
        "--auto-camera",
        "--threads",
        "--quiet",
    ] {
        assert!(h.contains(opt), "render --help lacks {opt}");
    }
    let o = tessera(&["--help"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("render"));
}

#[test]
fn bad_scene_file_names_the_problem() {
    let d = scratch("scene");
    let f = d.join("s.toml");
    std::fs::write(
        &f,
        "[[object]]\nshape = \"sphere\"\nradius = 1\nmaterial = \"nope\"\n",
    )
    .unwrap();
    let o = render_to(&f, &d.join("o.png"), &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("material 'nope' is not defined"),
        "{}",
        stderr(&o)
    );
    std::fs::write(&f, "[render]\nwidht = 3\n").unwrap();
    let o = render_to(&f, &d.join("o.png"), &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("widht"), "{}", stderr(&o));
    assert_eq!(files_in(&d), vec!["s.toml"]);
}

#[test]
fn uv_layout_draws_and_reports() {
    let d = scratch("uv");
    let out = d.join("layout.png");
    let model = models().join("glTF2/BoxTextured-glTF/BoxTextured.gltf");
    let o = tessera(&[
        "uv-layout",
        model.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--size",
        "128",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("| Mesh | Texture | 12 | 0 | 4 |"), "{table}");
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (128, 128));
    // Spherical UVs on a mesh without texture coordinates (the STL spider), seams fixed.
    let stl = models().join("STL/Spider_binary.stl");
    let o = tessera(&[
        "uv-layout",
        stl.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--size",
        "64",
        "--uv",
        "spherical",
        "--weld",
        "0",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Without --uv it says what is missing.
    let o = tessera(&[
        "uv-layout",
        stl.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("no texture coordinates"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn example_scenes_render() {
    let d = scratch("scenes");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    for s in [
        "shading",
        "perspective",
        "phong_exponents",
        "procedural",
        "cubemap",
        "seams",
        "grazing_plane",
        "pbr",
    ] {
        let out = d.join(format!("{s}.png"));
        let scene = root.join(format!("{s}.toml"));
        let o = tessera(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--width",
            "160",
            "--height",
            "90",
            "--spp",
            "1",
            "-q",
        ]);
        assert!(o.status.success(), "{s}: {}", stderr(&o));
        assert!(out.exists(), "{s}");
    }
}

#[test]
fn check_counts_self_intersections() {
    // Two unit cubes (OFF), the second moved by half its size: they cross along a square
    // ring; each face pair that meets is one self-intersection.
    let d = scratch("selfx");
    let cube = |s: f32| -> Vec<String> {
        (0..8)
            .map(|k| {
                let c = |b: usize| if k & b != 0 { 1.0 + s } else { s };
                format!("{} {} {}", c(1), c(2), c(4))
            })
            .collect()
    };
    let faces = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let mut off = String::from("OFF\n16 12 0\n");
    for v in cube(0.0).into_iter().chain(cube(0.5)) {
        off += &v;
        off += "\n";
    }
    for base in [0, 8] {
        for f in faces {
            off += &format!(
                "4 {} {} {} {}\n",
                f[0] + base,
                f[1] + base,
                f[2] + base,
                f[3] + base
            );
        }
    }
    let path = d.join("two_cubes.off");
    std::fs::write(&path, off).unwrap();
    let o = tessera(&["check", path.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let n = j["self_intersections"].as_u64().unwrap();
    // Three faces of each cube pass through the other, each a quad of two triangles, and
    // each meets two or more triangles of the other cube.
    assert!(n >= 12, "{j}");
    let png = d.join("selfx.png");
    let o = tessera(&[
        "check",
        path.to_str().unwrap(),
        "--render",
        png.to_str().unwrap(),
    ]);
    assert!(
        stderr(&o).contains(&format!("self-intersecting pairs (cyan faces) {n}")),
        "{}",
        stderr(&o)
    );
}

#[test]
fn check_reports_topology_as_json() {
    let cube = models().join("OFF/Cube.off");
    let o = tessera(&["check", cube.to_str().unwrap(), "--weld", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for (field, value) in [
        ("vertices", serde_json::json!(8)),
        ("faces", 12.into()),
        ("edges", 18.into()),
        ("euler_characteristic", 2.into()),
        ("genus", 0.into()),
        ("is_manifold", true.into()),
        ("is_watertight", true.into()),
        ("boundary_loops", 0.into()),
        ("self_intersections", 0.into()),
        ("path", cube.to_str().unwrap().into()),
    ] {
        assert_eq!(j[field], value, "{field} in {j}");
    }
    assert!(
        j["memory_indexed_bytes"].as_u64().is_some_and(|b| b > 0),
        "{j}"
    );
    let o = tessera(&["check", "/nonexistent.ply"]);
    assert_eq!(o.status.code(), Some(1));
    // --render draws the problems (Wuson: 412 boundary edges, 6 non-manifold vertices).
    let d = scratch("check");
    let png = d.join("problems.png");
    let wuson = models().join("PLY/Wuson.ply");
    let o = tessera(&[
        "check",
        wuson.to_str().unwrap(),
        "--weld",
        "--render",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("boundary edges (red) 412")
            && stderr(&o).contains("non-manifold vertices (yellow) 6"),
        "{}",
        stderr(&o)
    );
    assert_eq!(image::open(&png).unwrap().width(), 960);
}

#[test]
fn repair_writes_a_consistently_oriented_mesh() {
    let d = scratch("repair");
    let out = d.join("spider.ply");
    let model = models().join("OBJ/spider.obj");
    let o = tessera(&[
        "repair",
        model.to_str().unwrap(),
        "--weld",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("removed 56 degenerate"));
    let o = tessera(&["check", out.to_str().unwrap(), "--weld", "--json"]);
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        j["is_consistently_oriented"] == true && j["degenerate_faces"] == 0,
        "{j}"
    );
}

#[test]
fn uv_layout_shows_the_whole_extent_one_image_per_material_and_json() {
    let d = scratch("uv-layout-json");
    // BoxTextured's six faces lie side by side on u in [0, 6]; two faces are mirrored.
    let out = d.join("box.png");
    let model = models().join("glTF2/BoxTextured-glTF/BoxTextured.gltf");
    let o = tessera(&[
        "uv-layout",
        model.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--size",
        "120",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["path"], model.to_str().unwrap());
    let m = &j["meshes"][0];
    assert_eq!(
        (m["uv_min"][0].as_f64(), m["uv_max"][0].as_f64()),
        (Some(0.0), Some(6.0))
    );
    // Faces side by side share edges but do not overlap; four triangles are mirrored.
    assert_eq!(
        (m["overlapping"].as_u64(), m["flipped"].as_u64()),
        (Some(0), Some(4))
    );
    // Flipped triangles are filled magenta.
    let img = image::open(&out).unwrap().to_rgb8();
    let magenta = img
        .pixels()
        .filter(|p| p[0] > 150 && p[1] < 120 && p[2] > 150)
        .count();
    assert!(magenta > 100, "{magenta} magenta pixels");
    // The spider has four materials: four images, named after them.
    let out = d.join("spider.png");
    let o = tessera(&[
        "uv-layout",
        models().join("OBJ/spider.obj").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--size",
        "32",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for name in [
        "spider-HLeibTex.png",
        "spider-Skin.png",
        "spider-BeinTex.png",
        "spider-Augentex.png",
    ] {
        assert!(d.join(name).exists(), "{name}: {:?}", files_in(&d));
    }
    assert!(!out.exists());
    // Usage errors: a size out of range, an unknown coordinate function.
    for bad in [&["--size", "0"][..], &["--uv", "conical"]] {
        let mut args = vec!["uv-layout", "m.obj"];
        args.extend_from_slice(bad);
        assert_eq!(tessera(&args).status.code(), Some(2), "{bad:?}");
    }
}

#[test]
fn repair_keeps_textures_normals_groups_and_materials() {
    let d = scratch("repair-keeps");
    let out = d.join("fixed.obj");
    let model = models().join("OBJ/spider.obj");
    let o = tessera(&[
        "repair",
        model.to_str().unwrap(),
        "--weld",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The MTL beside it names the four textures, copied beside it (tessera, like other
    // readers, refuses references that leave a model's folder).
    let mtl = std::fs::read_to_string(d.join("fixed.mtl")).unwrap();
    assert_eq!(mtl.matches("map_Kd fixed_").count(), 4, "{mtl}");
    let obj = std::fs::read_to_string(&out).unwrap();
    for line in ["mtllib fixed.mtl", "\nvt ", "\nvn ", "\ng ", "\nusemtl "] {
        assert!(obj.contains(line), "{line}");
    }
    // Positions, texture coordinates and normals have their own indices (f p/t/n), so a
    // position is written once however many seams meet at it.
    let separate = obj
        .lines()
        .filter(|l| l.starts_with("f "))
        .flat_map(|l| l.split_whitespace().skip(1))
        .any(|c| {
            let i: Vec<&str> = c.split('/').collect();
            i.len() == 3 && i[0] != i[1]
        });
    assert!(separate);
    // It renders as the original does, pixel for pixel.
    let (a, b) = (d.join("a.png"), d.join("b.png"));
    for (input, png) in [(&model, &a), (&out, &b)] {
        let o = render_to(input, png, &["--width", "160", "--height", "120", "-q"]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(
        image::open(&a).unwrap().to_rgb8(),
        image::open(&b).unwrap().to_rgb8()
    );
}

#[test]
fn repair_fills_holes_with_flat_caps() {
    let d = scratch("repair-fill");
    // An open cylinder: 24 quads around, both ends open.
    let mut text = String::new();
    for j in 0..2 {
        for i in 0..24 {
            let a = i as f32 * std::f32::consts::TAU / 24.0;
            text += &format!("v {} {} {}\n", a.cos(), 2 * j - 1, a.sin());
        }
    }
    for i in 0..24 {
        let (a, b) = (i + 1, (i + 1) % 24 + 1);
        text += &format!("f {a} {} {} {b}\n", a + 24, b + 24);
    }
    let open = d.join("open.obj");
    std::fs::write(&open, text).unwrap();
    let out = d.join("closed.ply");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "repair",
            open.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        tessera(&args)
    };
    let o = run(&["--fill-holes", "--max-hole-edges", "12"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("filled 0 holes with 0 triangles, left 2 open"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let o = run(&["--fill-holes"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("filled 2 holes with 44 triangles"));
    let o = tessera(&["check", out.to_str().unwrap(), "--weld", "--json"]);
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        j["is_watertight"] == true && j["is_consistently_oriented"] == true && j["genus"] == 0,
        "{j}"
    );
    // The caps are flat: their area is two unit-ish 24-gons (24·sin(2π/24)/2 each).
    let cap = 12.0 * (std::f64::consts::TAU / 24.0).sin();
    let side = 24.0 * 2.0 * 2.0 * (std::f64::consts::PI / 24.0).sin();
    let area = j["surface_area"].as_f64().unwrap();
    assert!((area - (side + 2.0 * cap)).abs() < 1e-4, "{area}");
    // A limit below a triangle is a usage error.
    assert_eq!(
        run(&["--fill-holes", "--max-hole-edges", "2"])
            .status
            .code(),
        Some(2)
    );
}

#[test]
fn shadows_and_environment_from_the_command_line() {
    let d = scratch("shadow-env");
    let plain = d.join("plain.png");
    let lit = d.join("lit.png");
    let base = ["render", "--width", "160", "--height", "90", "-q"];
    let o = tessera(&[&base[..], &["-o", plain.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let o = tessera(
        &[
            &base[..],
            &[
                "--shadows",
                "--pcf",
                "5",
                "--environment",
                "sky",
                "-o",
                lit.to_str().unwrap(),
            ],
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let (a, b) = (
        image::open(&plain).unwrap().to_rgb8(),
        image::open(&lit).unwrap().to_rgb8(),
    );
    // The sky replaces the flat background at the top of the image.
    assert_ne!(a.get_pixel(80, 2), b.get_pixel(80, 2));
    // Bad settings are usage errors with a message, and write nothing.
    let bad = d.join("bad.png");
    let o = tessera(&[&base[..], &["--pcf", "4", "-o", bad.to_str().unwrap()]].concat());
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("odd"), "{}", stderr(&o));
    let o = tessera(
        &[
            &base[..],
            &[
                "--environment",
                "/nonexistent.hdr",
                "-o",
                bad.to_str().unwrap(),
            ],
        ]
        .concat(),
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("nonexistent.hdr"), "{}", stderr(&o));
    assert!(!bad.exists());
}

// ---- Nothing lost, limits and confinement (hostile input) ----

#[test]
fn no_clobber_refuses_before_rendering_and_keeps_the_file() {
    let d = scratch("noclobber");
    let out = d.join("keep.png");
    std::fs::write(&out, b"precious").unwrap();
    let o = tessera(&[
        "render",
        "--no-clobber",
        "-q",
        "--width",
        "32",
        "--height",
        "32",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("already exists"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&out).unwrap(), b"precious");
    assert_eq!(files_in(&d), vec!["keep.png"]);
    // Without the flag the same command replaces it.
    let o = tessera(&[
        "render",
        "-q",
        "--width",
        "32",
        "--height",
        "32",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_ne!(std::fs::read(&out).unwrap(), b"precious");
}

#[cfg(unix)]
#[test]
fn read_only_folder_gives_a_clear_error_and_keeps_the_old_file() {
    use std::os::unix::fs::PermissionsExt;
    let d = scratch("readonly");
    let out = d.join("old.png");
    std::fs::write(&out, b"old image").unwrap();
    std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o555)).unwrap();
    // root ignores permissions: then there is nothing to test.
    let writable = std::fs::write(d.join("probe"), b"x").is_ok();
    if !writable {
        let o = tessera(&[
            "render",
            "-q",
            "--width",
            "16",
            "--height",
            "16",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains("cannot write") && e.contains("old.png"), "{e}");
        assert!(!e.contains("panicked"), "{e}");
        assert_eq!(std::fs::read(&out).unwrap(), b"old image");
        assert_eq!(files_in(&d), vec!["old.png"]);
    }
    std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o755)).unwrap();
    // A folder no one may create files in, root included (/proc), is a clear error too.
    if Path::new("/proc/self").exists() {
        let o = tessera(&[
            "render",
            "-q",
            "--width",
            "16",
            "--height",
            "16",
            "-o",
            "/proc/tessera-test.png",
        ]);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains("cannot write") && e.contains("/proc/tessera-test.png"),
            "{e}"
        );
        assert!(!e.contains("panicked"), "{e}");
    }
    // Writing into a path whose folder is a file (or missing) is the same kind of error,
    // and this one holds for root too.
    let o = tessera(&[
        "render",
        "-q",
        "--width",
        "16",
        "--height",
        "16",
        "-o",
        out.join("x.png").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("cannot write"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&out).unwrap(), b"old image");
}

#[cfg(unix)]
#[test]
fn output_cut_off_by_a_file_size_limit_leaves_the_old_file() {
    // A quota that runs out part-way through the write (the shell's `ulimit -f`, in 512- or
    // 1024-byte blocks): past 8 blocks the kernel sends SIGXFSZ, which would kill tessera and
    // leave its temporary file. The write must fail instead: status 1, a message, the old file
    // under the output name intact, and no temporary left.
    let d = scratch("quota");
    let out = d.join("out.png");
    std::fs::write(&out, b"old").unwrap();
    let cmd = format!(
        "ulimit -f 8 && exec '{}' render -q --width 256 --height 256 -o '{}'",
        env!("CARGO_BIN_EXE_tessera"),
        out.display()
    );
    let o = Command::new("sh").args(["-c", &cmd]).output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(1),
        "a 256×256 demo PNG is larger than 4 KiB"
    );
    assert!(stderr(&o).contains("File too large"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&out).unwrap(), b"old");
    assert_eq!(files_in(&d), vec!["out.png"]);
}

#[test]
fn killed_render_leaves_the_old_file_intact() {
    let d = scratch("kill");
    let out = d.join("frame.png");
    std::fs::write(&out, b"good old frame").unwrap();
    // A big, slow frame: 4096×4096 at 16 spp of the demo scene.
    let mut child = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args([
            "render", "-q", "--width", "4096", "--height", "4096", "--spp", "16", "-o",
        ])
        .arg(&out)
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(700));
    let finished = child.try_wait().unwrap().is_some();
    child.kill().unwrap();
    let _ = child.wait();
    if !finished {
        assert_eq!(std::fs::read(&out).unwrap(), b"good old frame");
    }
    // Whatever was left besides it is a hidden temporary, never the output name.
    for f in files_in(&d) {
        assert!(
            f == "frame.png" || (f.starts_with(".frame.png.") && f.contains(".tmp.")),
            "{f}"
        );
    }
}

#[test]
fn output_resolution_times_samples_is_limited() {
    let d = scratch("samples");
    let out = d.join("huge.png");
    let o = tessera(&[
        "render",
        "-q",
        "--width",
        "100000",
        "--height",
        "100000",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("more than the limit"), "{}", stderr(&o));
    let o = tessera(&[
        "render",
        "-q",
        "--width",
        "64",
        "--height",
        "64",
        "--spp",
        "16",
        "--max-samples",
        "10000",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("65536 samples") && stderr(&o).contains("--max-samples"),
        "{}",
        stderr(&o)
    );
    assert!(files_in(&d).is_empty());
}

#[test]
fn references_outside_the_model_folder_need_a_flag() {
    let d = scratch("outside");
    let inner = d.join("model");
    std::fs::create_dir_all(&inner).unwrap();
    // The material library sits one folder up: a model from elsewhere must not reach it.
    std::fs::write(d.join("up.mtl"), "newmtl red\nKd 1 0 0\n").unwrap();
    std::fs::write(
        inner.join("tri.obj"),
        "mtllib ../up.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n",
    )
    .unwrap();
    let obj = inner.join("tri.obj");
    let out = d.join("o.png");
    let args = [
        "render",
        obj.to_str().unwrap(),
        "--width",
        "16",
        "--height",
        "16",
        "-o",
        out.to_str().unwrap(),
    ];
    let o = tessera(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("materials not loaded") && e.contains("--allow-outside-paths"),
        "{e}"
    );
    let mut with = args.to_vec();
    with.push("--allow-outside-paths");
    let o = tessera(&with);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        !stderr(&o).contains("materials not loaded"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn image_limit_is_configurable() {
    let d = scratch("imglimit");
    let scene = d.join("s.toml");
    std::fs::write(
        &scene,
        "[[material]]\nname = \"c\"\n[material.texture]\nbuiltin = \"checker\"\nsize = 1024\n",
    )
    .unwrap();
    let o = render_to(&scene, &d.join("o.png"), &["--max-image-side", "512", "-q"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("image side limit"), "{}", stderr(&o));
}

#[test]
fn element_limit_covers_generated_shapes_and_tessellation() {
    let d = scratch("elements");
    let scene = d.join("s.toml");
    std::fs::write(
        &scene,
        "[[object]]\nshape = \"plane\"\ndivisions = 4\ndisplacement = { builtin = \"bumps-height\", size = 64, subdivide = 6 }\n",
    )
    .unwrap();
    let out = d.join("o.png");
    let run = |limit: &str| {
        let extra = [
            "-q",
            "--width",
            "32",
            "--height",
            "32",
            "--max-elements",
            limit,
        ];
        render_to(&scene, &out, &extra)
    };
    // 32 triangles subdivided 6 times: 32 · 4^6 = 131072.
    let o = run("100000");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("tessellation to 131072 triangles"),
        "{}",
        stderr(&o)
    );
    let o = run("20");
    assert!(
        stderr(&o).contains("shape 'plane' of 32 triangles"),
        "{}",
        stderr(&o)
    );
    let o = run("200000");
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn bench_json_is_valid_for_any_path() {
    // A quote, a backslash and a tab in the scene's name must not break the JSON.
    let d = scratch("bench-json");
    let scene = d.join("a \"quoted\"\\ \tname.toml");
    std::fs::write(
        &scene,
        "[render]\nwidth = 32\nheight = 24\n\n[[object]]\nshape = \"cube\"\n",
    )
    .unwrap();
    let s = scene.to_str().unwrap();
    let o = tessera(&["bench", s, "--frames", "2", "--warmup", "0", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["path"], s);
    assert_eq!(j["frames"], 2);
    assert_eq!(j["frame_ms"].as_array().map(Vec::len), Some(2));
    assert!(j["median_ms"].as_f64().is_some_and(|t| t > 0.0), "{j}");
    assert_eq!(
        (j["width"].clone(), j["filter"].clone()),
        (32.into(), "scene".into())
    );
}

#[test]
fn a_missing_or_special_input_is_named_once() {
    let o = tessera(&["render", "/nonexistent/model.obj", "-o", "/tmp/never.png"]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert_eq!(e.matches("No such file or directory").count(), 1, "{e}");
    assert!(e.contains("/nonexistent/model.obj"), "{e}");
    // A FIFO named as the input is refused at once, not waited on.
    let d = scratch("fifo-input");
    let fifo = d.join("pipe.obj");
    let _ = std::fs::remove_file(&fifo);
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        let o = tessera(&[
            "render",
            fifo.to_str().unwrap(),
            "-o",
            d.join("x.png").to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(1));
        assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));
        assert!(!d.join("x.png").exists());
    }
}

#[test]
fn jpeg_output_is_the_png_image_compressed() {
    let d = scratch("jpeg-out");
    let (png, jpg) = (d.join("a.png"), d.join("a.jpg"));
    for out in [&png, &jpg] {
        let o = tessera(&[
            "render",
            "--width",
            "96",
            "--height",
            "64",
            "-q",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let bytes = std::fs::read(&jpg).unwrap();
    assert_eq!(&bytes[..3], &[0xff, 0xd8, 0xff], "a JPEG starts with SOI");
    let (a, b) = (
        image::open(&png).unwrap().to_rgb8(),
        image::open(&jpg).unwrap().to_rgb8(),
    );
    assert_eq!(b.dimensions(), (96, 64));
    // Lossy, but the same picture: mean absolute difference of a few levels.
    let diff: u64 = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(&x, &y)| (x as i64 - y as i64).unsigned_abs())
        .sum();
    let mean = diff as f64 / a.as_raw().len() as f64;
    assert!(mean < 4.0, "mean difference {mean}");
}

#[test]
fn help_states_each_default_once_and_lists_mode_values() {
    for cmd in ["render", "bench", "figure", "uv-layout", "check", "repair"] {
        let o = tessera(&[cmd, "--help"]);
        assert!(o.status.success());
        let help = String::from_utf8_lossy(&o.stdout);
        for line in help.lines() {
            assert!(line.matches("[default:").count() <= 1, "{cmd}: {line}");
        }
        if cmd == "render" {
            for name in ["gooch", "toon", "nearest-level", "ewa", "gouraud", "srgb"] {
                assert!(help.contains(name), "render --help lacks {name}");
            }
        }
    }
}

#[test]
fn a_file_a_scene_names_is_reported_with_the_scene_and_the_object() {
    let d = scratch("scene-refs");
    let scene = d.join("s.toml");
    std::fs::write(&scene, "[[object]]\nfile = \"missing.obj\"\n").unwrap();
    let o = tessera(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        d.join("x.png").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("s.toml: object 0: ") && e.contains("missing.obj"),
        "{e}"
    );
    assert_eq!(e.matches("No such file or directory").count(), 1, "{e}");
    std::fs::write(
        &scene,
        "[[material]]\nname = \"m\"\ntexture = { file = \"nope.png\" }\n[[object]]\nshape = \"cube\"\nmaterial = \"m\"\n",
    )
    .unwrap();
    let o = tessera(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        d.join("x.png").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("s.toml: material 0 ('m')") && e.contains("nope.png"),
        "{e}"
    );
}

/// STL stores no shared vertices, so `check` welds it unless told not to, and says which;
/// a reader that stops reading ends tessera quietly (status 141, as SIGPIPE would).
#[test]
fn check_welds_stl_by_default_and_says_so() {
    let stl = models().join("STL/Wuson.stl");
    let json = |extra: &[&str]| {
        let mut args = vec!["check", stl.to_str().unwrap(), "--json"];
        args.extend_from_slice(extra);
        let o = tessera(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let welded = json(&[]);
    assert_eq!(welded["welded"], true);
    // Wuson as the PLY gives it welded: 412 boundary edges of a mesh otherwise closed.
    assert_eq!(welded["boundary_edges"], 412, "{welded}");
    let own = json(&["--no-weld"]);
    assert_eq!(own["welded"], false);
    assert_eq!(own["boundary_edges"], own["edges"], "{own}");
    let o = tessera(&["check", stl.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("welded: STL stores no shared vertices"));
    let o = tessera(&["check", stl.to_str().unwrap(), "--weld", "--no-weld"]);
    assert_eq!(o.status.code(), Some(2));
    // Output into a pipe closed at once.
    let mut child = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["check", stl.to_str().unwrap(), "--json"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert!(
        matches!(out.status.code(), Some(141) | Some(0)),
        "{:?}: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!String::from_utf8_lossy(&out.stderr).contains("internal error"));
}

/// A texture cut short is a warning naming it; with --strict an error (exit 1, no image).
#[test]
fn a_texture_cut_short_warns_and_strict_refuses() {
    let d = scratch("cut-short");
    let jpeg = std::fs::read(models().join("LWO/LWO2/MappingModes/earthSpherical.jpg")).unwrap();
    std::fs::write(d.join("half.jpg"), &jpeg[..jpeg.len() / 2]).unwrap();
    let scene = d.join("s.toml");
    std::fs::write(
        &scene,
        "[render]\nwidth = 32\nheight = 24\n[[material]]\nname = \"m\"\ntexture = { file = \"half.jpg\" }\n[[object]]\nshape = \"sphere\"\nmaterial = \"m\"\n",
    )
    .unwrap();
    let out = d.join("out.png");
    let o = render_to(&scene, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("half.jpg") && stderr(&o).contains("cut short"),
        "{}",
        stderr(&o)
    );
    std::fs::remove_file(&out).unwrap();
    let o = render_to(&scene, &out, &["--strict"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("cut short"), "{}", stderr(&o));
    assert!(!out.exists());
}

/// Ctrl-C during a render: one line saying the output was not written, exit 130, and
/// neither the output nor its temporary file left behind.
#[test]
fn an_interrupted_render_says_so_and_leaves_nothing() {
    let d = scratch("interrupt");
    let out = d.join("big.png");
    let child = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args([
            "render", "--width", "3840", "--height", "2160", "--spp", "16", "-o",
        ])
        .arg(&out)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(700));
    // The shell's own kill: no kill binary needed.
    let killed = Command::new("sh")
        .args(["-c", &format!("kill -INT {}", child.id())])
        .status()
        .unwrap();
    assert!(killed.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let msg = stderr(&o);
    assert_eq!(msg.matches("not written").count(), 1, "{msg}");
    assert!(msg.contains("interrupted;"), "{msg}");
    assert!(files_in(&d).is_empty(), "{:?}", files_in(&d));
}

/// `repair` writes nothing `check` would refuse: a mesh whose triangles are all degenerate
/// leaves nothing, and a transform that overflows leaves non-finite positions: both are
/// errors naming the input, with no output file.
#[test]
fn repair_refuses_to_write_what_check_would_refuse() {
    let d = scratch("repair-refuses");
    let flat = d.join("flat.obj");
    std::fs::write(&flat, "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 1 2\nf 2 3 3\n").unwrap();
    let out = d.join("out.obj");
    let o = tessera(&[
        "repair",
        flat.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("no triangle is left"), "{}", stderr(&o));
    assert!(!out.exists());
    // One triangle under two scales whose product overflows f32.
    let gltf = d.join("huge.gltf");
    std::fs::write(
        &gltf,
        r#"{"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
            "nodes": [{"scale": [10, 10, 10], "children": [1]}, {"scale": [1e38, 1e38, 1e38], "mesh": 0}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
            "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}],
            "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}],
            "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}]}"#,
    )
    .unwrap();
    let o = tessera(&[
        "repair",
        gltf.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("not valid") && stderr(&o).contains("huge.gltf"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
    // A good mesh still repairs, its unused vertices dropped.
    let spare = d.join("spare.off");
    std::fs::write(&spare, "OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n5 5 5\n3 0 1 2\n").unwrap();
    let o = tessera(&[
        "repair",
        spare.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("1 unused positions"));
}
