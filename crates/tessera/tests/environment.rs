//! Environment lighting (§11.4.5): the nine-coefficient spherical-harmonic irradiance against a
//! brute-force (stratified Monte Carlo) integral of the same map, and the background and
//! reflections through a scene file.

use std::f32::consts::PI;
use std::path::Path;
use std::sync::Arc;
use tessera::io::scene::parse_scene;
use tessera::io::Limits;
use tessera::math::{Mat3, Vec3};
use tessera::render::render;
use tessera::texture::{
    test_image, DownsampleFilter, EnvImage, Environment, MipMap, Sampler, Wrap,
};

/// The frame a scene file's text renders.
fn render_text(text: &str) -> tessera::output::Frame {
    let d = parse_scene(
        text,
        Path::new("t.toml"),
        Path::new("."),
        &Limits::default(),
    )
    .unwrap();
    render(&d.draw, &d.camera, &d.settings, None).unwrap().0
}

/// E(n) = ∫ L(ω) max(0, n·ω) dω by stratified sampling: one jittered direction in each cell
/// of a `w`×`h` grid in (φ, cos θ) (equal-area cells, so each weighs 4π/(w h)).
fn brute_force_irradiance(env: &Environment, n: Vec3, w: u32, h: u32) -> Vec3 {
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut rnd = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let mut sum = Vec3::ZERO;
    for j in 0..h {
        for i in 0..w {
            let z = -1.0 + 2.0 * (j as f32 + rnd()) / h as f32;
            let phi = 2.0 * PI * (i as f32 + rnd()) / w as f32;
            let s = (1.0 - z * z).max(0.0).sqrt();
            let d = Vec3::new(s * phi.cos(), z, s * phi.sin());
            let c = n.dot(d);
            if c > 0.0 {
                sum += env.radiance(d) * c;
            }
        }
    }
    sum * (4.0 * PI / (w * h) as f32)
}

#[test]
fn sh9_irradiance_of_the_sky_matches_a_brute_force_integral() {
    let mip = MipMap::new(
        test_image::sky(512),
        DownsampleFilter::Box,
        (Wrap::Repeat, Wrap::ClampToEdge),
    );
    let sampler = Sampler {
        wrap_u: Wrap::Repeat,
        wrap_v: Wrap::ClampToEdge,
        ..Default::default()
    };
    let env = Environment::new(
        EnvImage::LatLong(Arc::new(mip)),
        sampler,
        Mat3::IDENTITY,
        1.0,
    );
    let sun = Vec3::new(0.5, 0.574, -0.65).normalize();
    let normals = [
        Vec3::Y,
        Vec3::NEG_Y,
        Vec3::X,
        Vec3::NEG_Z,
        Vec3::Z,
        sun,
        -sun,
        Vec3::new(-0.4, 0.3, 0.87).normalize(),
    ];
    let results: Vec<(Vec3, Vec3, Vec3)> = normals
        .iter()
        .map(|&n| {
            (
                n,
                env.irradiance(n),
                brute_force_irradiance(&env, n, 1024, 512),
            )
        })
        .collect();
    let peak = results.iter().map(|r| r.2.length()).fold(0.0f32, f32::max);
    let (mut worst_rel, mut worst_peak, mut mean_rel) = (0.0f32, 0.0f32, 0.0f32);
    for (n, sh, mc) in &results {
        let rel = (*sh - *mc).length() / mc.length();
        eprintln!(
            "n = {n:.2}: SH9 {sh:.3}, brute force {mc:.3}, error {:.2} % of E(n)",
            rel * 100.0
        );
        worst_rel = worst_rel.max(rel);
        worst_peak = worst_peak.max((*sh - *mc).length() / peak);
        mean_rel += rel / results.len() as f32;
    }
    eprintln!(
        "SH9 vs brute force: mean {:.2} %, worst {:.2} % of E(n); worst {:.2} % of the brightest E",
        mean_rel * 100.0,
        worst_rel * 100.0,
        worst_peak * 100.0
    );
    // Nine coefficients cannot hold the sun's sharp cosine lobe exactly: the truncation rings
    // most on the side facing away from the sun.
    assert!(
        mean_rel < 0.05 && worst_rel < 0.12 && worst_peak < 0.04,
        "{mean_rel} {worst_rel} {worst_peak}"
    );
}

#[test]
fn background_shows_the_environment_and_a_mirror_reflects_it() {
    let scene = |k: f32| {
        format!(
            r#"
[render]
width = 65
height = 65
ambient = [0, 0, 0]
default_lights = false
[camera]
eye = [0, 0.5, 3]
target = [0, 0, 0]
yfov_deg = 40
[environment]
image = {{ builtin = "sky", size = 256 }}
diffuse = false
[[material]]
name = "m"
base_color = [0, 0, 0]
specular = 0
reflectivity = {k}
[[object]]
shape = "sphere"
radius = 0.5
segments = 64
rings = 32
material = "m"
"#
        )
    };
    let d = parse_scene(
        &scene(1.0),
        Path::new("t.toml"),
        Path::new("."),
        &Limits::default(),
    )
    .unwrap();
    let (f, _) = render(&d.draw, &d.camera, &d.settings, None).unwrap();
    let env = d.draw.environment.clone().unwrap();
    // A corner pixel sees the sky along its view ray.
    let corner = f.pixel(1, 1);
    let want = env.radiance(Vec3::new(-0.35, 0.35 - 0.5 / 3.0, -1.0).normalize());
    assert!((corner - want).length() < 0.1, "{corner} vs {want}");
    // The centre pixel (exactly the image centre: 65 pixels) looks straight at the sphere:
    // the mirror sends the ray back toward the eye.
    let centre = f.pixel(32, 32);
    let back = env.radiance(Vec3::new(0.0, 0.5, 3.0).normalize());
    assert!((centre - back).length() < 0.05, "{centre} vs {back}");
    // Without reflectivity the black sphere is black.
    let d0 = parse_scene(
        &scene(0.0),
        Path::new("t.toml"),
        Path::new("."),
        &Limits::default(),
    )
    .unwrap();
    let (f0, _) = render(&d0.draw, &d0.camera, &d0.settings, None).unwrap();
    assert!(f0.pixel(32, 32).length() < 1e-6);
}

#[test]
fn cube_environment_background_follows_the_gl_faces() {
    // With mirror_x = false, looking down +X, −X, +Y (… ) the background must show that
    // face's tint: the test cube
    // tints +x red, −x cyan, +y green, −y magenta, +z blue, −z yellow.
    type Case = ([f32; 3], [f32; 3], fn(Vec3) -> bool);
    let dirs: [Case; 4] = [
        ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], |c| c.x > c.y && c.x > c.z),
        ([-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], |c| {
            c.y > c.x && c.z > c.x
        }),
        ([0.0, 1.0, 0.0], [0.0, 0.0, -1.0], |c| {
            c.y > c.x && c.y > c.z
        }),
        ([0.0, 0.0, -1.0], [0.0, 1.0, 0.0], |c| {
            c.x > c.z && c.y > c.z
        }),
    ];
    for (dir, up, tint) in dirs {
        let text = format!(
            "[render]\nwidth = 9\nheight = 9\ndefault_lights = false\n[camera]\neye = [0, 0, 0]\ntarget = [{}, {}, {}]\nup = [{}, {}, {}]\nyfov_deg = 10\n[environment]\nimage = {{ builtin = \"test-cube\" }}\nmirror_x = false\n",
            dir[0], dir[1], dir[2], up[0], up[1], up[2]
        );
        let f = render_text(&text);
        // Average the view: the face's numbers are white, its background tinted.
        let mean = f.pixels.iter().copied().sum::<Vec3>() / f.pixels.len() as f32;
        assert!(tint(mean), "looking along {dir:?}: {mean}");
    }
}

/// A skybox of six labelled faces, read as three.js reads one: looking toward +X shows the
/// nx image, −X px, +Z pz and −Z nz, each the right way round (a mark in the image's top-left
/// corner is at the view's top-left).
#[test]
fn cube_skyboxes_read_the_right_way_round() {
    let dir = std::env::temp_dir().join(format!("tessera-skybox-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let names = ["px", "nx", "py", "ny", "pz", "nz"];
    let tints: [[u8; 3]; 6] = [
        [200, 0, 0],
        [0, 200, 200],
        [0, 200, 0],
        [200, 0, 200],
        [0, 0, 200],
        [200, 200, 0],
    ];
    for (name, tint) in names.iter().zip(tints) {
        let img = image::RgbImage::from_fn(32, 32, |x, y| {
            if x < 8 && y < 8 {
                image::Rgb([255, 255, 255])
            } else {
                image::Rgb(tint)
            }
        });
        img.save(dir.join(format!("{name}.png"))).unwrap();
    }
    let faces = names.map(|n| format!("\"{}\"", dir.join(format!("{n}.png")).display()));
    for (look, face) in [
        ([1.0, 0.0, 0.0], 1),
        ([-1.0, 0.0, 0.0], 0),
        ([0.0, 0.0, 1.0], 4),
        ([0.0, 0.0, -1.0], 5),
    ] {
        let text = format!(
            "[render]\nwidth = 41\nheight = 41\ndefault_lights = false\n[camera]\neye = [0, 0, 0]\n\
             target = [{}, {}, {}]\nyfov_deg = 80\n[environment]\nimage = {{ cube_faces = [{}], filter = \"nearest\" }}\n",
            look[0],
            look[1],
            look[2],
            faces.join(", ")
        );
        let f = render_text(&text);
        // The face seen: the tint at the view's centre.
        let c = f.pixel(20, 20);
        let want = tints[face].map(|v| tessera::math::srgb_to_linear(f32::from(v) / 255.0));
        assert!(
            (c - Vec3::from_array(want)).length() < 0.02,
            "looking along {look:?}: {c}, expected the {} image",
            names[face]
        );
        // The mark: white pixels, all in the view's top-left quarter.
        let white: Vec<(u32, u32)> = (0..41)
            .flat_map(|y| (0..41).map(move |x| (x, y)))
            .filter(|&(x, y)| f.pixel(x, y).min_element() > 0.9)
            .collect();
        assert!(!white.is_empty(), "looking along {look:?}: no mark");
        assert!(
            white.iter().all(|&(x, y)| x < 20 && y < 20),
            "looking along {look:?}: the mark is not at the top left: {white:?}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
