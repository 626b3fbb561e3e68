//! Shadow maps (§11.4.4) against exact answers: acne without bias, none with a sensible bias,
//! the peter-panning gap a large bias opens (ε·sin θ exactly), the width PCF gives a shadow
//! edge, and the fraction of wrongly classified pixels against the exact shadow of simple
//! casters for directional, spot and point lights.
//!
//! Every scene is seen from straight above by an orthographic camera, so pixel (px, py) is the
//! ground point x = (px + ½)/W·2m − m, z = (py + ½)/H·2m − m (m = xmag = ymag).

use std::path::Path;
use tessera::io::scene::parse_scene;
use tessera::io::Limits;
use tessera::render::{render, Frame};

const W: u32 = 256;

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

/// The top-down scene: render settings, camera of half-size `m`, one light, a white Lambert
/// ground and the given extra objects (all white Lambert).
fn scene(m: f32, light: &str, objects: &str) -> String {
    format!(
        r#"
[render]
width = {W}
height = {W}
ambient = [0, 0, 0]
background = [0, 0, 0]
[camera]
projection = "orthographic"
xmag = {m}
ymag = {m}
eye = [0, 10, 0]
target = [0, 0, 0]
up = [0, 0, -1]
znear = 1
zfar = 20
[[material]]
name = "white"
model = "lambert"
base_color = [1, 1, 1]
[[object]]
shape = "plane"
size = 10
material = "white"
{objects}
{light}
"#
    )
}

/// Ground point under pixel (px, py).
fn ground(px: u32, py: u32, m: f32) -> (f32, f32) {
    let x = (px as f32 + 0.5) / W as f32 * 2.0 * m - m;
    let z = (py as f32 + 0.5) / W as f32 * 2.0 * m - m;
    (x, z)
}

/// A directional light travelling at angle θ from straight down, toward +x.
fn sun(theta_deg: f32, shadow: &str) -> String {
    let t = theta_deg.to_radians();
    format!(
        "[[light]]\ntype = \"directional\"\ndirection = [{}, {}, 0]\nshadow = {shadow}\n",
        t.sin(),
        -t.cos()
    )
}

#[test]
fn zero_bias_gives_acne_and_a_sensible_bias_none() {
    let theta = 50f32;
    let lit = theta.to_radians().cos();
    let fraction_dark = |shadow: &str| {
        let f = render_toml(&scene(4.0, &sun(theta, shadow), ""));
        let dark = f.pixels.iter().filter(|c| c.x < 0.5 * lit).count();
        dark as f64 / f.pixels.len() as f64
    };
    let acne = fraction_dark("{ resolution = 512, bias = 0.0, slope_bias = 0.0, pcf = 1 }");
    let clean = fraction_dark("{ resolution = 512, pcf = 1 }");
    eprintln!(
        "acne: {:.1} % of a bare lit plane in shadow with ε = 0; {:.3} % with the default bias",
        acne * 100.0,
        clean * 100.0
    );
    assert!(
        acne > 0.2,
        "expected shadow acne with zero bias, got {acne}"
    );
    assert_eq!(clean, 0.0, "the default bias must remove the acne");
}

/// Distance from a wall standing at x = 0.5 to where its shadow starts, along the row z ≈ 0.
fn contact_gap(shadow: &str, theta: f32) -> f32 {
    let m = 2.0;
    // A one-sided vertical wall at x = 0.5 (a unit plane stood on edge): the surface nearest
    // the light above a ground point s beyond it is the wall itself, s/sin θ away along the
    // light, so the point is lit while s/sin θ < ε: a gap of exactly ε·sin θ. (A solid cube
    // would hide this: its top, nearer the light, is what the map holds.)
    let wall = "[[object]]\nshape = \"plane\"\nsize = 1.0\nrotate_deg = [0, 0, 90]\ntranslate = [0.5, 0.5, 0]\nmaterial = \"white\"\n";
    let f = render_toml(&scene(m, &sun(theta, shadow), wall));
    let lit = theta.to_radians().cos();
    let py = W / 2;
    for px in 0..W {
        let (x, _) = ground(px, py, m);
        if x > 0.5 && f.pixel(px, py).x < 0.5 * lit {
            return x - 0.5;
        }
    }
    panic!("no shadow found");
}

#[test]
fn large_bias_detaches_the_shadow_by_eps_sin_theta() {
    let theta = 45f32;
    let px = 4.0 / W as f32;
    let fit = "fit = \"explicit\", center = [0, 0, 0], half_extent = 3, distance = 10, near = 1, far = 20";
    for eps in [0.02f32, 0.2, 0.4] {
        let gap = contact_gap(
            &format!("{{ resolution = 1024, bias = {eps}, slope_bias = 0, pcf = 1, {fit} }}"),
            theta,
        );
        let exact = eps * theta.to_radians().sin();
        eprintln!("ε = {eps}: gap {gap:.4} (exact ε·sin θ = {exact:.4}, one pixel = {px:.4})");
        assert!(
            (gap - exact).abs() <= 1.5 * px,
            "ε = {eps}: gap {gap}, expected {exact}"
        );
    }
}

/// Pixels strictly between 10 % and 90 % of the lit value across the shadow's far edge.
fn edge_width(pcf: &str) -> usize {
    let m = 2.0;
    let theta = 45f32;
    let cube =
        "[[object]]\nshape = \"cube\"\nsize = 1.0\ntranslate = [0, 0.5, 0]\nmaterial = \"white\"\n";
    let shadow = format!(
        "{{ resolution = 256, {pcf}, fit = \"explicit\", center = [0, 0, 0], half_extent = 3, distance = 10, near = 1, far = 20 }}"
    );
    let f = render_toml(&scene(m, &sun(theta, &shadow), cube));
    let lit = theta.to_radians().cos();
    let py = W / 2;
    (0..W)
        .filter(|&px| {
            let (x, _) = ground(px, py, m);
            let v = f.pixel(px, py).x / lit;
            x > 1.0 && x < 2.0 && v > 0.1 && v < 0.9
        })
        .count()
}

#[test]
fn pcf_widens_the_shadow_edge_by_its_kernel() {
    let texel_px = (6.0 / 256.0) / (4.0 / W as f32); // shadow texel in image pixels: 1.5
    let hard = edge_width("pcf = 1");
    let k = 9.0;
    let soft = edge_width("pcf = 9");
    let poisson = edge_width("pcf = \"poisson\", taps = 32, radius = 4.5");
    eprintln!(
        "edge width (10–90 %): 1 tap {hard} px, 9×9 box {soft} px (kernel {:.1} px on the ground), Poisson r = 4.5 texels {poisson} px",
        k * texel_px / 45f32.to_radians().cos()
    );
    assert_eq!(hard, 0, "a single 0/1 test has no intermediate values");
    // A box of k texels gives a linear ramp k texels wide across the light's image plane,
    // stretched by 1/cos θ on the ground the light meets at θ; 80 % of it lies within 10–90 %.
    let expected = 0.8 * k * texel_px / 45f32.to_radians().cos();
    assert!(
        (soft as f32 - expected).abs() <= 3.0,
        "9×9 PCF edge {soft} px, expected about {expected}"
    );
    assert!(poisson >= 5, "Poisson PCF should soften too: {poisson} px");
}

/// Fraction of ground pixels (outside the caster's own footprint) classified differently from
/// the exact answer `in_shadow(x, z)`.
fn misclassified(
    f: &Frame,
    unshadowed: &Frame,
    m: f32,
    skip: impl Fn(f32, f32) -> bool,
    in_shadow: impl Fn(f32, f32) -> bool,
) -> f64 {
    let (mut wrong, mut total) = (0usize, 0usize);
    for py in 0..W {
        for px in 0..W {
            let (x, z) = ground(px, py, m);
            let reference = unshadowed.pixel(px, py).x;
            if skip(x, z) || reference < 1e-3 {
                continue;
            }
            total += 1;
            let dark = f.pixel(px, py).x < 0.5 * reference;
            wrong += usize::from(dark != in_shadow(x, z));
        }
    }
    assert!(total > 1000);
    wrong as f64 / total as f64
}

#[test]
fn directional_shadow_of_a_plate_converges_to_the_exact_region() {
    let (m, theta) = (2.0f32, 30f32);
    let t = theta.to_radians().tan();
    let plate = "[[object]]\nshape = \"cube\"\nsize = 1.0\nscale = [1, 0.02, 1]\ntranslate = [0, 1, 0]\nmaterial = \"white\"\n";
    let unshadowed = render_toml(&scene(m, &sun(theta, "false"), plate));
    let mut last = 1.0;
    let mut table = Vec::new();
    for res in [64, 128, 256, 512, 1024] {
        let shadow = format!(
            "{{ resolution = {res}, pcf = 1, fit = \"explicit\", center = [0, 0, 0], half_extent = 3, distance = 10, near = 1, far = 20 }}"
        );
        let f = render_toml(&scene(m, &sun(theta, &shadow), plate));
        // The plate spans heights 0.99–1.01: its shadow is the union of its faces' projections.
        let frac = misclassified(
            &f,
            &unshadowed,
            m,
            |x, z| x.abs() <= 0.51 && z.abs() <= 0.51,
            |x, z| z.abs() < 0.5 && x > -0.5 + 0.99 * t && x < 0.5 + 1.01 * t,
        );
        table.push((res, frac));
        assert!(frac <= last, "resolution {res}: {frac} > {last}");
        last = frac;
    }
    eprintln!("directional, misclassified fraction by map resolution: {table:?}");
    assert!(last < 0.005, "{table:?}");
    assert!(table[0].1 > 2.0 * last, "{table:?}");
}

/// Whether the segment from ground point q to light position l passes through the sphere.
fn segment_hits_sphere(q: [f32; 3], l: [f32; 3], c: [f32; 3], r: f32) -> bool {
    let d: Vec<f32> = (0..3).map(|k| l[k] - q[k]).collect();
    let f: Vec<f32> = (0..3).map(|k| q[k] - c[k]).collect();
    let a: f32 = d.iter().map(|x| x * x).sum();
    let b: f32 = 2.0 * d.iter().zip(&f).map(|(x, y)| x * y).sum::<f32>();
    let cc: f32 = f.iter().map(|x| x * x).sum::<f32>() - r * r;
    let disc = b * b - 4.0 * a * cc;
    if disc < 0.0 {
        return false;
    }
    let s = disc.sqrt();
    let (t0, t1) = ((-b - s) / (2.0 * a), (-b + s) / (2.0 * a));
    (0.0..=1.0).contains(&t0) || (0.0..=1.0).contains(&t1)
}

fn spheres(list: &[([f32; 3], f32)]) -> String {
    list.iter()
        .map(|(c, r)| {
            format!(
                "[[object]]\nshape = \"sphere\"\nradius = {r}\nsegments = 96\nrings = 48\ntranslate = [{}, {}, {}]\nmaterial = \"white\"\n",
                c[0], c[1], c[2]
            )
        })
        .collect()
}

#[test]
fn point_light_cube_shadow_matches_the_exact_region() {
    // One sphere below the light (the −y face), one beside it (the +x face), one across the
    // boundary between the −z and −y faces.
    let m = 3.0;
    let light_pos = [0.0, 2.0, 0.0];
    let casters = [
        ([0.0, 1.0, 0.2], 0.3),
        ([1.5, 1.2, 0.0], 0.3),
        ([0.3, 0.9, -1.1], 0.25),
    ];
    let objs = spheres(&casters);
    let light = |shadow: &str| {
        format!(
            "[[light]]\ntype = \"point\"\nposition = [0, 2, 0]\nintensity = 4\nshadow = {shadow}\n"
        )
    };
    let unshadowed = render_toml(&scene(m, &light("false"), &objs));
    let f = render_toml(&scene(m, &light("{ resolution = 1024, pcf = 1 }"), &objs));
    let frac = misclassified(
        &f,
        &unshadowed,
        m,
        |x, z| {
            casters
                .iter()
                .any(|(c, r)| (x - c[0]).hypot(z - c[2]) <= r + 0.02)
        },
        |x, z| {
            casters
                .iter()
                .any(|(c, r)| segment_hits_sphere([x, 0.0, z], light_pos, *c, *r))
        },
    );
    eprintln!(
        "point light (cube map, 1024² per face): {:.3} % misclassified",
        frac * 100.0
    );
    assert!(frac < 0.01, "{frac}");
}

#[test]
fn spot_light_shadow_matches_the_exact_region() {
    let m = 2.0;
    let light_pos = [0.0, 3.0, 0.0];
    let casters = [([0.5, 1.0, 0.3], 0.3)];
    let objs = spheres(&casters);
    let light = |shadow: &str| {
        format!("[[light]]\ntype = \"spot\"\nposition = [0, 3, 0]\ndirection = [0, -1, 0]\ninner_cone_deg = 40\nouter_cone_deg = 45\nintensity = 9\nshadow = {shadow}\n")
    };
    let unshadowed = render_toml(&scene(m, &light("false"), &objs));
    let f = render_toml(&scene(m, &light("{ resolution = 1024, pcf = 1 }"), &objs));
    let frac = misclassified(
        &f,
        &unshadowed,
        m,
        |x, z| {
            let (c, r) = casters[0];
            (x - c[0]).hypot(z - c[2]) <= r + 0.02 || x.hypot(z) > 3.0 * 38f32.to_radians().tan()
        },
        |x, z| segment_hits_sphere([x, 0.0, z], light_pos, casters[0].0, casters[0].1),
    );
    eprintln!("spot light (1024²): {:.3} % misclassified", frac * 100.0);
    assert!(frac < 0.01, "{frac}");
}

/// The scene rendered by the ray tracer (shadow rays for every light with a shadow set-up).
fn raytraced(text: &str) -> String {
    text.replacen("[render]\n", "[render]\nbackend = \"raytrace\"\n", 1)
}

/// Share of lit-able ground pixels (outside `skip`) that `f` and `reference` classify
/// differently (dark: below half the unshadowed value).
fn disagreement(
    f: &Frame,
    reference: &Frame,
    unshadowed: &Frame,
    m: f32,
    skip: impl Fn(f32, f32) -> bool,
) -> f64 {
    let (mut wrong, mut total) = (0usize, 0usize);
    for py in 0..W {
        for px in 0..W {
            let (x, z) = ground(px, py, m);
            let u = unshadowed.pixel(px, py).x;
            if skip(x, z) || u < 1e-3 {
                continue;
            }
            total += 1;
            let dark = |g: &Frame| g.pixel(px, py).x < 0.5 * u;
            wrong += usize::from(dark(f) != dark(reference));
        }
    }
    wrong as f64 / total as f64
}

#[test]
fn shadow_rays_give_the_exact_region_and_measure_the_shadow_maps() {
    // The ray tracer's shadows are the exact region (to the pixels whose centres lie on its
    // edge); as the reference they restate the shadow maps' error by resolution and PCF.
    let (m, theta) = (2.0f32, 30f32);
    let t = theta.to_radians().tan();
    let plate = "[[object]]\nshape = \"cube\"\nsize = 1.0\nscale = [1, 0.02, 1]\ntranslate = [0, 1, 0]\nmaterial = \"white\"\n";
    let unshadowed = render_toml(&scene(m, &sun(theta, "false"), plate));
    let skip = |x: f32, z: f32| x.abs() <= 0.51 && z.abs() <= 0.51;
    let exact = |x: f32, z: f32| z.abs() < 0.5 && x > -0.5 + 0.99 * t && x < 0.5 + 1.01 * t;
    let rt = render_toml(&raytraced(&scene(m, &sun(theta, "true"), plate)));
    let rt_wrong = misclassified(&rt, &unshadowed, m, skip, exact);
    eprintln!("ray-traced shadow: {:.4} % misclassified", rt_wrong * 100.0);
    assert!(rt_wrong < 0.0005, "{rt_wrong}");
    let mut table = Vec::new();
    for pcf in [1, 3] {
        for res in [64, 256, 1024] {
            let shadow = format!(
                "{{ resolution = {res}, pcf = {pcf}, fit = \"explicit\", center = [0, 0, 0], half_extent = 3, distance = 10, near = 1, far = 20 }}"
            );
            let f = render_toml(&scene(m, &sun(theta, &shadow), plate));
            table.push((pcf, res, disagreement(&f, &rt, &unshadowed, m, skip)));
        }
    }
    eprintln!("shadow maps against shadow rays, (pcf, resolution, share of pixels classified otherwise): {table:?}");
    // Finer maps agree better, and at 1024² nearly every pixel agrees.
    assert!(
        table[0].2 > table[2].2 && table[3].2 > table[5].2,
        "{table:?}"
    );
    assert!(table[2].2 < 0.003, "{table:?}");

    // A point light's cube shadow and a spot light's, against their shadow rays.
    let light_pos = [0.0, 2.0, 0.0];
    let casters = [
        ([0.0, 1.0, 0.2], 0.3),
        ([1.5, 1.2, 0.0], 0.3),
        ([0.3, 0.9, -1.1], 0.25),
    ];
    let objs = spheres(&casters);
    let light = |shadow: &str| {
        format!(
            "[[light]]\ntype = \"point\"\nposition = [0, 2, 0]\nintensity = 4\nshadow = {shadow}\n"
        )
    };
    let unshadowed = render_toml(&scene(m, &light("false"), &objs));
    let rt = render_toml(&raytraced(&scene(m, &light("true"), &objs)));
    let on_caster = |x: f32, z: f32| {
        casters
            .iter()
            .any(|(c, r)| (x - c[0]).hypot(z - c[2]) <= r + 0.02)
    };
    let rt_wrong = misclassified(&rt, &unshadowed, m, on_caster, |x, z| {
        casters
            .iter()
            .any(|(c, r)| segment_hits_sphere([x, 0.0, z], light_pos, *c, *r))
    });
    let map = render_toml(&scene(m, &light("{ resolution = 1024, pcf = 1 }"), &objs));
    let map_wrong = disagreement(&map, &rt, &unshadowed, m, on_caster);
    eprintln!(
        "point light: shadow rays {:.4} % misclassified (the spheres are 96×48 facets, the exact region round); cube map 1024² {:.4} % classified otherwise than the rays",
        rt_wrong * 100.0,
        map_wrong * 100.0
    );
    assert!(
        rt_wrong < 0.005 && map_wrong < 0.01,
        "{rt_wrong} {map_wrong}"
    );
}
