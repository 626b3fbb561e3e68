//! Normal and bump maps (§11.4.2) against the exact normals of a known height field, and the
//! identity map against the unmapped image.

use std::path::Path;
use tessera::io::scene::parse_scene;
use tessera::io::Limits;
use tessera::render::{render, Frame};
use tessera::texture::test_image::bumps_height;

const W: u32 = 200;
const L: f32 = 4.0; // plane size
const F: f32 = 3.0; // bumps per unit of u and v
const D: f32 = 0.06; // relief depth per unit of (u, v)

fn render_toml(text: &str) -> Frame {
    let d = parse_scene(
        text,
        Path::new("test.toml"),
        Path::new("."),
        &Limits::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    render(&d.draw, &d.camera, &d.settings, None).unwrap().0
}

fn light_dir() -> [f32; 3] {
    let l = [0.5f32, 0.8, 0.3];
    let n = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
    l.map(|x| x / n)
}

/// A white Lambert plane of side L seen from straight above (orthographic, covering it
/// exactly), lit from `light_dir()`, with the material's extra keys `maps`.
fn plane_scene(maps: &str) -> String {
    let l = light_dir();
    format!(
        r#"
[render]
width = {W}
height = {W}
ambient = [0, 0, 0]
[camera]
projection = "orthographic"
xmag = {h}
ymag = {h}
eye = [0, 10, 0]
target = [0, 0, 0]
up = [0, 0, -1]
znear = 1
zfar = 20
[[light]]
type = "directional"
direction = [{}, {}, {}]
[[material]]
name = "m"
model = "lambert"
base_color = [1, 1, 1]
{maps}
[[object]]
shape = "plane"
size = {L}
material = "m"
"#,
        -l[0],
        -l[1],
        -l[2],
        h = L / 2.0
    )
}

/// n·l of the surface y = L·D·h(u, v) at the ground point under pixel (px, py), with
/// u = x/L + ½ and v = ½ − z/L (the plane generator's layout): n ∝ (−D h_u, 1, D h_v).
fn exact(px: u32, py: u32) -> f32 {
    let x = (px as f32 + 0.5) / W as f32 * L - L / 2.0;
    let z = (py as f32 + 0.5) / W as f32 * L - L / 2.0;
    let (u, v) = (x / L + 0.5, 0.5 - z / L);
    let e = 1e-3;
    let hu = (bumps_height(u + e, v, F) - bumps_height(u - e, v, F)) / (2.0 * e);
    let hv = (bumps_height(u, v + e, F) - bumps_height(u, v - e, F)) / (2.0 * e);
    let n = [-D * hu, 1.0, D * hv];
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let l = light_dir();
    ((n[0] * l[0] + n[1] * l[1] + n[2] * l[2]) / len).max(0.0)
}

fn errors(f: &Frame) -> (f32, f32) {
    let (mut sum, mut max) = (0.0f32, 0.0f32);
    for py in 0..W {
        for px in 0..W {
            let d = (f.pixel(px, py).x - exact(px, py)).abs();
            sum += d;
            max = max.max(d);
        }
    }
    (sum / (W * W) as f32, max)
}

#[test]
fn normal_map_of_a_height_field_shades_like_the_height_field() {
    let f = render_toml(&plane_scene(&format!(
        "normal_map = {{ builtin = \"bumps-normal\", size = 1024, squares = {F}, depth = {D}, filter = \"bilinear\" }}"
    )));
    let (mean, max) = errors(&f);
    eprintln!("normal map vs exact: mean |Δ(n·l)| {mean:.5}, max {max:.5}");
    assert!(mean < 2e-3 && max < 1e-2, "mean {mean}, max {max}");
    // And the relief is really there: the flat plane is far off.
    let flat = render_toml(&plane_scene(""));
    let (flat_mean, _) = errors(&flat);
    assert!(flat_mean > 20.0 * mean, "flat {flat_mean} vs mapped {mean}");
}

#[test]
fn bump_map_of_the_same_height_field_shades_like_it_too() {
    // The bump map displaces by strength·h; the normal map above shows a height L·D·h.
    let f = render_toml(&plane_scene(&format!(
        "bump_map = {{ builtin = \"bumps-height\", size = 1024, squares = {F}, filter = \"bilinear\", strength = {} }}",
        L * D
    )));
    let (mean, max) = errors(&f);
    eprintln!("bump map vs exact: mean |Δ(n·l)| {mean:.5}, max {max:.5}");
    assert!(mean < 3e-3 && max < 2e-2, "mean {mean}, max {max}");
}

#[test]
fn derivative_frame_matches_mikktspace_on_the_plane() {
    // A planar coordinate function equal to the plane's UVs has no vertex tangents to use: its
    // frame comes from the screen derivatives, and must give the same image.
    let uv = render_toml(&plane_scene(&format!(
        "normal_map = {{ builtin = \"bumps-normal\", size = 1024, squares = {F}, depth = {D}, filter = \"bilinear\" }}"
    )));
    // u = x/L + ½, v = −z/L + ½ as rows of a 4×4 matrix on (x, y, z, 1).
    let planar = render_toml(&plane_scene(&format!(
        "normal_map = {{ builtin = \"bumps-normal\", size = 1024, squares = {F}, depth = {D}, filter = \"bilinear\", coords = \"planar\", space = \"world\", matrix = [[{a}, 0, 0, 0.5], [0, 0, {b}, 0.5], [0, 1, 0, 0], [0, 0, 0, 1]] }}",
        a = 1.0 / L,
        b = -1.0 / L
    )));
    let max = uv
        .pixels
        .iter()
        .zip(&planar.pixels)
        .map(|(a, b)| (a.x - b.x).abs())
        .fold(0.0f32, f32::max);
    assert!(max < 1e-3, "{max}");
}

#[test]
fn flat_tangent_space_map_reproduces_the_unmapped_image_exactly() {
    // A sphere with MikkTSpace tangents, seen in perspective, Blinn-Phong: the map (0, 0, 1)
    // everywhere (depth 0) must change nothing.
    let scene = |maps: &str| {
        format!(
            r#"
[render]
width = 160
height = 120
[camera]
eye = [0.5, 1, 4]
target = [0, 0, 0]
[[light]]
type = "directional"
direction = [-0.3, -0.5, -1]
[[material]]
name = "m"
base_color = [0.7, 0.4, 0.2]
specular = 0.5
shininess = 40
{maps}
[[object]]
shape = "sphere"
material = "m"
"#
        )
    };
    let plain = render_toml(&scene(""));
    let mapped = render_toml(&scene(
        "normal_map = { builtin = \"bumps-normal\", size = 64, depth = 0.0 }",
    ));
    let differ = plain
        .pixels
        .iter()
        .zip(&mapped.pixels)
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(differ, 0, "{differ} pixels differ");
    // A real map does change it.
    let bumpy = render_toml(&scene(
        "normal_map = { builtin = \"bumps-normal\", size = 256, depth = 0.05 }",
    ));
    assert!(
        plain.pixels != bumpy.pixels,
        "the bumpy map changed nothing"
    );
}
