//! The command line's view and output options: exposure and tone maps, the `pbr` model,
//! camera placement, turntables, AOVs and transparency.

mod common;

use common::*;
use std::path::Path;

#[test]
fn exposure_doubles_per_stop_and_tone_maps_keep_highlights() {
    let d = scratch("exposure");
    let run = |name: &str, extra: &[&str]| {
        let out = d.join(name);
        let mut args = vec![
            "render",
            "-q",
            "--width",
            "64",
            "--height",
            "36",
            "--color-space",
            "linear",
            "-o",
        ];
        let o = out.to_str().unwrap().to_string();
        args.push(&o);
        args.extend_from_slice(extra);
        let r = tessera(&args);
        assert!(r.status.success(), "{}", stderr(&r));
        image::open(&out).unwrap().to_rgb8()
    };
    let base = run("base.png", &[]);
    let up = run("up.png", &["--exposure", "1"]);
    // Linear 8-bit output: one stop doubles each dim value (to the rounding of both).
    let mut dim = 0;
    for (a, b) in base.as_raw().iter().zip(up.as_raw()) {
        if *a < 100 {
            assert!((*b as i32 - 2 * *a as i32).abs() <= 1, "{a} → {b}");
            dim += 1;
        }
    }
    assert!(dim > 1000);
    // Four stops up: without a tone map most of the frame clips; PBR Neutral and ACES keep
    // it below white.
    let white = |img: &image::RgbImage| img.pixels().filter(|p| p.0 == [255, 255, 255]).count();
    let clipped = white(&run("hot.png", &["--exposure", "4"]));
    for t in ["khronos-neutral", "aces"] {
        let mapped = white(&run(
            &format!("{t}.png"),
            &["--exposure", "4", "--tonemap", t],
        ));
        assert!(
            mapped * 10 < clipped,
            "{t}: {mapped} white pixels against {clipped}"
        );
    }
    assert_eq!(
        tessera(&["render", "--tonemap", "reinhardt"]).status.code(),
        Some(2)
    );
    assert_eq!(
        tessera(&["render", "--exposure", "100"]).status.code(),
        Some(2)
    );
}

#[test]
fn pbr_is_a_shading_model_with_checked_parameters() {
    let d = scratch("pbr");
    let o = tessera(&["render", "--help"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("pbr"));
    let scene = |extra: &str| {
        format!(
            "[render]\nwidth = 48\nheight = 48\n[[material]]\nname = \"m\"\nmodel = \"pbr\"\n{extra}\n\
             [[object]]\nshape = \"sphere\"\nradius = 1\nmaterial = \"m\"\n"
        )
    };
    let f = d.join("s.toml");
    std::fs::write(&f, scene("metallic = 1.0\nroughness = 0.4")).unwrap();
    let metal = d.join("metal.png");
    assert!(render_to(&f, &metal, &["-q"]).status.success());
    // The same surface under the Phong mapping is another image.
    let phong = d.join("phong.png");
    assert!(render_to(&f, &phong, &["-q", "--shading", "blinn-phong"])
        .status
        .success());
    assert_ne!(
        std::fs::read(&metal).unwrap(),
        std::fs::read(&phong).unwrap()
    );
    std::fs::write(&f, scene("roughness = 2")).unwrap();
    let o = render_to(&f, &d.join("bad.png"), &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("material 0 ('m')") && stderr(&o).contains("[0, 1]"),
        "{}",
        stderr(&o)
    );
    assert!(!d.join("bad.png").exists());
}

/// Two unlit spheres of radius 0.5: red at +X and `other` (an RGB triple) at −X.
fn two_spheres(other: &str) -> String {
    format!(
        "[render]\nwidth = 64\nheight = 48\n\
         [[material]]\nname = \"r\"\nmodel = \"unlit\"\nbase_color = [1, 0, 0]\n\
         [[material]]\nname = \"o\"\nmodel = \"unlit\"\nbase_color = {other}\n\
         [[object]]\nshape = \"sphere\"\nradius = 0.5\ntranslate = [2, 0, 0]\nmaterial = \"r\"\n\
         [[object]]\nshape = \"sphere\"\nradius = 0.5\ntranslate = [-2, 0, 0]\nmaterial = \"o\"\n"
    )
}

/// The mean x (in [0, 1] of the width) of the pure red pixels of a PNG, or None.
fn red_x(png: &Path) -> Option<f32> {
    let img = image::open(png).unwrap().to_rgb8();
    let (mut sum, mut n) = (0.0f32, 0u32);
    for (x, _, p) in img.enumerate_pixels() {
        if p[0] > 200 && p[1] < 50 && p[2] < 50 {
            sum += x as f32 / img.width() as f32;
            n += 1;
        }
    }
    (n > 0).then(|| sum / n as f32)
}

#[test]
fn camera_options_place_the_view() {
    let d = scratch("camera");
    let f = d.join("s.toml");
    // A red sphere at +X and a blue one at −X, seen from the front by default.
    std::fs::write(&f, two_spheres("[0, 0, 1]")).unwrap();
    let run = |name: &str, extra: &[&str]| {
        let out = d.join(name);
        let o = render_to(&f, &out, &[&["-q"], extra].concat());
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        out
    };
    // From the front, red (+X) is on the right; from behind (azimuth 180), on the left.
    assert!(red_x(&run("front.png", &["--azimuth", "0", "--elevation", "0"])).unwrap() > 0.6);
    assert!(red_x(&run("back.png", &["--azimuth", "180", "--elevation", "0"])).unwrap() < 0.4);
    // From far out on −X, looking along +X, the blue sphere hides the red one.
    let hidden = run("hidden.png", &["--eye", "-10,0,0", "--target", "0,0,0"]);
    assert_eq!(red_x(&hidden), None);
    // Aimed at the red sphere (with a narrow field of view), it is at the image's centre.
    let zoom = run(
        "zoom.png",
        &["--target", "2,0,0", "--azimuth", "0", "--yfov", "5"],
    );
    assert!((red_x(&zoom).unwrap() - 0.5).abs() < 0.05);
    // Usage errors: a field of view of 0, a malformed vector, --eye with an orbit.
    for bad in [
        &["--yfov", "0"][..],
        &["--eye", "1,2"],
        &["--eye", "1,2,3", "--azimuth", "10"],
        &["--elevation", "91"],
        &["--up-axis", "w"],
    ] {
        let o = render_to(&f, &d.join("bad.png"), bad);
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {}", stderr(&o));
    }
    // An impossible placement names the camera; a camera the file lacks names the count.
    let o = render_to(
        &f,
        &d.join("bad.png"),
        &["--eye", "0,0,0", "--target", "0,0,0"],
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("on the target"), "{}", stderr(&o));
    let o = render_to(&f, &d.join("bad.png"), &["--camera", "3"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("has 0"), "{}", stderr(&o));
    assert!(!d.join("bad.png").exists());
    // The same keys in the scene file's [camera] section.
    let text = std::fs::read_to_string(&f).unwrap();
    std::fs::write(
        &f,
        format!("{text}[camera]\nazimuth_deg = 180\nelevation_deg = 0\n"),
    )
    .unwrap();
    assert!(red_x(&run("scene_back.png", &[])).unwrap() < 0.4);
}

#[test]
fn turntable_writes_numbered_views_around_the_target() {
    let d = scratch("turntable");
    let f = d.join("s.toml");
    // A red sphere at +X: seen from azimuth 0, 90, 180, 270 it is right, centre, left, centre.
    std::fs::write(&f, two_spheres("[0, 1, 0]")).unwrap();
    let o = render_to(
        &f,
        &d.join("t.png"),
        &[
            "-q",
            "--turntable",
            "4",
            "--azimuth",
            "0",
            "--elevation",
            "0",
            "--background",
            "0,0,1",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        files_in(&d),
        vec!["s.toml", "t_000.png", "t_001.png", "t_002.png", "t_003.png"]
    );
    let view = |k: usize| {
        let png = d.join(format!("t_{k:03}.png"));
        // The corner is the background given.
        let img = image::open(&png).unwrap().to_rgb8();
        assert_eq!(img.get_pixel(0, 0).0, [0, 0, 255]);
        red_x(&png)
    };
    assert!(view(0).unwrap() > 0.6);
    // From +X the red sphere is in front of the green one, at the centre.
    assert!((view(1).unwrap() - 0.5).abs() < 0.05);
    assert!(view(2).unwrap() < 0.4);
    // From −X the green one hides it.
    assert_eq!(view(3), None);
    for bad in [&["--turntable", "0"][..], &["--background", "2,0,0"]] {
        let o = render_to(&f, &d.join("bad.png"), bad);
        assert_eq!(o.status.code(), Some(2), "{bad:?}");
    }
}

#[test]
fn aovs_and_transparency_are_written_beside_or_inside_the_image() {
    let d = scratch("aov");
    let f = d.join("s.toml");
    std::fs::write(
        &f,
        "[render]\nwidth = 40\nheight = 30\n[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\n\
         [[object]]\nshape = \"sphere\"\nradius = 1\n",
    )
    .unwrap();
    // Beside a PNG: one EXR per AOV, and the PNG with alpha.
    let o = render_to(
        &f,
        &d.join("a.png"),
        &["-q", "--aov", "depth,coverage", "--transparent"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        files_in(&d),
        vec!["a.coverage.exr", "a.depth.exr", "a.png", "s.toml"]
    );
    let png = image::open(d.join("a.png")).unwrap();
    assert_eq!(png.color(), image::ColorType::Rgba8);
    let rgba = png.to_rgba8();
    assert_eq!(rgba.get_pixel(0, 0)[3], 0);
    assert_eq!(rgba.get_pixel(20, 15)[3], 255);
    // The depth at the centre: the sphere's front at z = 1, 4 from the eye along the axis.
    let depth = exr::prelude::read_first_flat_layer_from_file(d.join("a.depth.exr")).unwrap();
    let z = &depth.layer_data.channel_data.list[0];
    assert_eq!(z.name.to_string(), "Z");
    let at = |x: usize, y: usize| z.sample_data.value_by_flat_index(y * 40 + x).to_f32();
    assert!((at(20, 15) - 4.0).abs() < 0.01, "{}", at(20, 15));
    assert_eq!(at(0, 0), f32::INFINITY);
    // Inside an EXR: the colour's channels and the AOVs' together.
    let o = render_to(
        &f,
        &d.join("b.exr"),
        &["-q", "--aov", "normal,uv", "--transparent"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let img = exr::prelude::read_first_flat_layer_from_file(d.join("b.exr")).unwrap();
    let mut names: Vec<String> = img
        .layer_data
        .channel_data
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["A", "B", "G", "N.X", "N.Y", "N.Z", "R", "uv.U", "uv.V"]
    );
    // Usage errors: an unknown AOV, one named twice, alpha in a JPEG.
    for bad in [&["--aov", "depth,colour"][..], &["--aov", "z,depth"]] {
        let o = render_to(&f, &d.join("bad.png"), bad);
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {}", stderr(&o));
    }
    let o = render_to(&f, &d.join("bad.jpg"), &["--transparent"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!d.join("bad.png").exists() && !d.join("bad.jpg").exists());
}

#[test]
fn grid_and_axes_are_drawn_with_the_model() {
    let d = scratch("grid");
    let f = d.join("s.toml");
    std::fs::write(
        &f,
        "[render]\nwidth = 80\nheight = 60\nbackground = [0, 0, 0]\n\
         [camera]\neye = [0, 3, 6]\ntarget = [0, 0, 0]\n\
         [[object]]\nshape = \"sphere\"\nradius = 1\n",
    )
    .unwrap();
    let lit = |name: &str, extra: &[&str]| {
        let out = d.join(name);
        let o = render_to(&f, &out, &[&["-q"], extra].concat());
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let img = image::open(&out).unwrap().to_rgb8();
        // Pixels that are not the black background.
        img.pixels().filter(|p| p.0 != [0, 0, 0]).count()
    };
    let (plain, grid) = (lit("plain.png", &[]), lit("grid.png", &["--grid"]));
    assert!(grid > plain + 200, "{plain} {grid}");
    // The axes: a red line along +X from the origin, right of the centre.
    let out = d.join("axes.png");
    assert!(render_to(
        &f,
        &out,
        &["-q", "--axes", "--azimuth", "0", "--elevation", "0"]
    )
    .status
    .success());
    let img = image::open(&out).unwrap().to_rgb8();
    let red = img
        .enumerate_pixels()
        .filter(|(_, _, p)| p[0] > 150 && p[1] < 80 && p[2] < 80)
        .count();
    assert!(red > 5, "{red}");
    // The ray tracer draws no lines, and says so.
    let o = render_to(&f, &d.join("rt.png"), &["--grid", "--backend", "raytrace"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("rasterizer"), "{}", stderr(&o));
}

#[test]
fn jpeg_quality_trades_size_for_fidelity() {
    let d = scratch("quality");
    let size = |q: &str| {
        let out = d.join(format!("q{q}.jpg"));
        // The built-in demo scene.
        let o = tessera(&[
            "render",
            "-q",
            "--width",
            "160",
            "--height",
            "90",
            "--quality",
            q,
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{q}: {}", stderr(&o));
        std::fs::metadata(&out).unwrap().len()
    };
    let (low, high) = (size("10"), size("100"));
    assert!(low * 2 < high, "{low} {high}");
    for bad in ["0", "101"] {
        let o = tessera(&[
            "render",
            "--quality",
            bad,
            "-o",
            d.join("x.jpg").to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{bad}");
    }
}

#[test]
fn output_options_are_scene_file_keys_too() {
    let d = scratch("output-keys");
    let f = d.join("s.toml");
    let scene = |render: &str| {
        format!(
            "[render]\nwidth = 40\nheight = 30\n{render}\n\
             [[object]]\nshape = \"sphere\"\nradius = 0.5\n"
        )
    };
    // turntable, transparent and aov, as --turntable 3 --transparent --aov depth would.
    std::fs::write(
        &f,
        scene("turntable = 3\ntransparent = true\naov = [\"depth\"]"),
    )
    .unwrap();
    let o = render_to(&f, &d.join("t.png"), &["-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        files_in(&d),
        vec![
            "s.toml",
            "t_000.depth.exr",
            "t_000.png",
            "t_001.depth.exr",
            "t_001.png",
            "t_002.depth.exr",
            "t_002.png"
        ]
    );
    let img = image::open(d.join("t_001.png")).unwrap();
    assert!(img.color().has_alpha());
    assert_eq!(
        img.to_rgba8().get_pixel(0, 0).0[3],
        0,
        "no surface: alpha 0"
    );

    // grid and axes draw what --grid and --axes draw.
    std::fs::write(&f, scene("grid = true\naxes = true")).unwrap();
    let keys = d.join("keys.png");
    assert!(render_to(&f, &keys, &["-q"]).status.success());
    std::fs::write(&f, scene("")).unwrap();
    let flags = d.join("flags.png");
    let plain = d.join("plain.png");
    assert!(render_to(&f, &flags, &["-q", "--grid", "--axes"])
        .status
        .success());
    assert!(render_to(&f, &plain, &["-q"]).status.success());
    let px = |p: &Path| image::open(p).unwrap().to_rgb8().into_raw();
    assert_eq!(px(&keys), px(&flags));
    assert_ne!(px(&keys), px(&plain));

    // quality: the file's is used for JPEG, and the flag overrides it.
    std::fs::write(&f, scene("quality = 5")).unwrap();
    let low = d.join("low.jpg");
    let high = d.join("high.jpg");
    assert!(render_to(&f, &low, &["-q"]).status.success());
    assert!(render_to(&f, &high, &["-q", "--quality", "100"])
        .status
        .success());
    let size = |p: &Path| std::fs::metadata(p).unwrap().len();
    assert!(
        size(&low) * 2 < size(&high),
        "{} vs {}",
        size(&low),
        size(&high)
    );

    // Values out of range, unknown AOVs and alpha in a JPEG are errors naming the key.
    for (text, key) in [
        ("turntable = 0", "render.turntable"),
        ("quality = 101", "render.quality"),
        ("aov = [\"depth\", \"bogus\"]", "render.aov[1]"),
        ("transparent = true", "render.transparent"),
    ] {
        std::fs::write(&f, scene(text)).unwrap();
        let o = render_to(&f, &d.join("bad.jpg"), &["-q"]);
        assert_eq!(o.status.code(), Some(1), "{text}: {}", stderr(&o));
        assert!(stderr(&o).contains(key), "{text}: {}", stderr(&o));
        assert!(!d.join("bad.jpg").exists());
    }
}

#[test]
fn a_scene_turntable_starts_from_the_scenes_camera() {
    let d = scratch("turntable-camera");
    let f = d.join("s.toml");
    let text = |extra: &str| {
        format!(
            "{}[camera]\neye = [3.0, 1.0, 2.0]\ntarget = [0.0, 0.0, 0.0]\nyfov_deg = 40\n",
            two_spheres("[0, 1, 0]").replace("[render]\n", &format!("[render]\n{extra}"))
        )
    };
    std::fs::write(&f, text("")).unwrap();
    let single = d.join("one.png");
    assert!(render_to(&f, &single, &["-q"]).status.success());
    std::fs::write(&f, text("turntable = 4\n")).unwrap();
    let o = render_to(&f, &d.join("t.png"), &["-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let a = image::open(&single).unwrap().to_rgb8().into_raw();
    let b = image::open(d.join("t_000.png"))
        .unwrap()
        .to_rgb8()
        .into_raw();
    let same = a
        .iter()
        .zip(&b)
        .filter(|(x, y)| x.abs_diff(**y) <= 2)
        .count();
    assert!(
        same as f64 > 0.99 * a.len() as f64,
        "the first view is the scene's camera: {same} of {} values agree",
        a.len()
    );
    let c = image::open(d.join("t_002.png"))
        .unwrap()
        .to_rgb8()
        .into_raw();
    assert_ne!(a, c, "the third view is from the other side");
}
