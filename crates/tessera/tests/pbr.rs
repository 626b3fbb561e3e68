//! The `pbr` model (glTF 2.0's metallic-roughness BRDF, its Appendix B) rendered on a sphere
//! under one directional light, against an evaluation of Appendix B written here in f64 from
//! D and G as the specification prints them, at the exact sphere normal of each pixel.

use std::f64::consts::PI;
use std::path::Path;
use tessera::io::scene::parse_scene;
use tessera::io::Limits;
use tessera::render::render;

const SIZE: u32 = 129;
/// The orthographic half-height of the view (the sphere's radius is 1).
const MAG: f64 = 1.05;

fn scene(base: [f64; 3], metallic: f64, roughness: f64, light: [f64; 3]) -> String {
    format!(
        r#"
[render]
width = {SIZE}
height = {SIZE}
ambient = [0, 0, 0]
default_lights = false
[camera]
projection = "orthographic"
xmag = {MAG}
ymag = {MAG}
eye = [0, 0, 5]
target = [0, 0, 0]
[[light]]
type = "directional"
direction = [{}, {}, {}]
intensity = 1.0
[[material]]
name = "m"
model = "pbr"
base_color = [{}, {}, {}]
metallic = {metallic}
roughness = {roughness}
[[object]]
shape = "sphere"
radius = 1.0
segments = 512
rings = 256
material = "m"
"#,
        -light[0], -light[1], -light[2], base[0], base[1], base[2]
    )
}

/// Appendix B's BRDF, from D and G (not the simplified visibility term), per channel.
fn appendix_b(
    base: [f64; 3],
    metallic: f64,
    roughness: f64,
    n: [f64; 3],
    v: [f64; 3],
    l: [f64; 3],
) -> [f64; 3] {
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let hv = [l[0] + v[0], l[1] + v[1], l[2] + v[2]];
    let len = dot(hv, hv).sqrt();
    let h = hv.map(|c| c / len);
    // tessera keeps α above 0.045² (the specification asks for a small positive floor).
    let alpha = (roughness * roughness).max(0.045 * 0.045);
    let a2 = alpha * alpha;
    let (nl, nv, nh, vh) = (dot(n, l), dot(n, v), dot(n, h), dot(v, h));
    let chi = |x: f64| if x > 0.0 { 1.0 } else { 0.0 };
    let d = a2 * chi(nh) / (PI * (nh * nh * (a2 - 1.0) + 1.0).powi(2));
    let g = 2.0 * nl.abs() * nv.abs() * chi(vh) * chi(vh)
        / (nv.abs() * (a2 + (1.0 - a2) * nl * nl).sqrt()
            + nl.abs() * (a2 + (1.0 - a2) * nv * nv).sqrt());
    let specular = g * d / (4.0 * nl.abs() * nv.abs());
    let w = (1.0 - vh.abs()).powi(5);
    base.map(|c| {
        let fd = 0.04 + 0.96 * w;
        let dielectric = (1.0 - fd) * c / PI + fd * specular;
        let metal = (c + (1.0 - c) * w) * specular;
        (1.0 - metallic) * dielectric + metallic * metal
    })
}

/// Renders the sphere and compares each pixel whose normal faces the eye by n·v ≥ 0.3 and
/// the light by n·l ≥ 0.05 with π f c_l (n·l) (tessera's light convention, see
/// `tessera::shading::pbr`): (mean, worst) relative error.
fn compare(base: [f64; 3], metallic: f64, roughness: f64) -> (f64, f64) {
    let light = {
        let l = [0.4, 0.5, 0.766_f64];
        let len = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
        l.map(|c| c / len)
    };
    let d = parse_scene(
        &scene(base, metallic, roughness, light),
        Path::new("pbr.toml"),
        Path::new("."),
        &Limits::default(),
    )
    .unwrap();
    let (frame, _) = render(&d.draw, &d.camera, &d.settings, None).unwrap();
    let (mut sum, mut worst, mut count) = (0.0f64, 0.0f64, 0usize);
    for j in 0..SIZE {
        for i in 0..SIZE {
            // Pixel centres; image rows run down.
            let x = ((i as f64 + 0.5) / SIZE as f64 * 2.0 - 1.0) * MAG;
            let y = (1.0 - (j as f64 + 0.5) / SIZE as f64 * 2.0) * MAG;
            let z2 = 1.0 - x * x - y * y;
            if z2 < 0.09 {
                continue;
            }
            let n = [x, y, z2.sqrt()];
            let nl = n[0] * light[0] + n[1] * light[1] + n[2] * light[2];
            if nl < 0.05 {
                continue;
            }
            let f = appendix_b(base, metallic, roughness, n, [0.0, 0.0, 1.0], light);
            let got = frame.pixel(i, j);
            for (g, w) in [got.x, got.y, got.z]
                .into_iter()
                .zip(f.map(|c| PI * c * nl))
            {
                let rel = (f64::from(g) - w).abs() / w.max(0.01);
                sum += rel;
                worst = worst.max(rel);
                count += 1;
            }
        }
    }
    (sum / count as f64, worst)
}

#[test]
fn pbr_sphere_matches_appendix_b() {
    for (what, base, metallic) in [
        ("dielectric", [0.8, 0.3, 0.1], 0.0),
        ("metal", [0.95, 0.64, 0.54], 1.0),
    ] {
        for roughness in [0.3, 0.7] {
            let (mean, worst) = compare(base, metallic, roughness);
            eprintln!(
                "{what}, roughness {roughness}: relative error mean {:.4} %, worst {:.3} %",
                mean * 100.0,
                worst * 100.0
            );
            // What is left is the mesh: its interpolated normals and positions differ from the
            // sphere's by less than 1e-4 (512 segments), and the highlight of roughness 0.3
            // magnifies that.
            assert!(
                mean < 2e-3 && worst < 0.02,
                "{what} {roughness}: {mean} {worst}"
            );
        }
    }
}
