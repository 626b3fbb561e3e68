//! The run shaders ([`super::fast`]) against the general per-sample path: the lit shader
//! (Lambert, Phong, Blinn-Phong and glTF's BRDF) bit for bit, the unlit one to rounding.

use super::*;
use crate::scene::ShadingModel;

/// The render settings, camera and lights both lit scenes share: a shadow-casting sun, a point
/// light with a range and a spot light, at 2×2 samples per pixel.
macro_rules! lit_scene_lights {
    () => {
        r#"[render]
width = 160
height = 96
spp = 4
background = [0.05, 0.05, 0.08]
ambient = [0.15, 0.12, 0.1]
color_space = "linear"

[camera]
eye = [0.5, 3.0, 6.0]
target = [0, 1.0, 0]
yfov_deg = 45

[[light]]
type = "directional"
direction = [0.4, -1.0, -0.35]
color = [0.85, 0.8, 0.75]
shadow = { resolution = 256, bias = 0.1, pcf = 3, fit = "explicit", center = [0, 0.5, 0], half_extent = 8.5, distance = 15, near = 5, far = 25 }

[[light]]
type = "point"
position = [-2.0, 2.5, 1.5]
color = [0.4, 0.5, 0.9]
intensity = 6.0
range = 8.0

[[light]]
type = "spot"
position = [2.0, 4.0, 2.0]
direction = [-0.4, -1.0, -0.4]
color = [0.9, 0.6, 0.3]
intensity = 12.0
inner_cone_deg = 15
outer_cone_deg = 30
"#
    };
}

/// The objects both lit scenes draw: a textured bumpy sphere (material "tiles"), a small
/// one, a dense one (most of its runs a sample or two long) and the ground quad, with the
/// materials named for the last three.
macro_rules! lit_scene_objects {
    ($small:literal, $dense:literal, $ground:literal) => {
        concat!(
            r#"
[[object]]
shape = "bumpy_sphere"
slices = 48
stacks = 24
repeat = [8.0, 4.0]
translate = [0, 1.6, 0]
material = "tiles"

[[object]]
shape = "bumpy_sphere"
slices = 24
stacks = 12
scale = 0.5
translate = [1.8, 0.5, 1.0]
material = ""#,
            $small,
            r#""

[[object]]
shape = "bumpy_sphere"
slices = 200
stacks = 100
scale = 0.45
translate = [-1.9, 0.6, 1.2]
material = ""#,
            $dense,
            r#""

[[object]]
shape = "quad"
half = 6.0
uv_scale = 0.25
material = ""#,
            $ground,
            "\"\n"
        )
    };
}

/// A lit scene that takes the run shaders: Phong, Blinn-Phong (metal) and Lambert, textured
/// and not, under a shadow-casting sun, a point light with a range and a spot light, with a
/// non-integer exponent and an emissive surface, at 2×2 samples per pixel (rendered with each
/// normal mode); one sphere is dense enough that most of its runs are a sample or two long,
/// shaded several triangles to a vector.
const RUN_SHADER_SCENE: &str = concat!(
    lit_scene_lights!(),
    r#"
[[material]]
name = "tiles"
model = "phong"
specular = [0.35, 0.35, 0.35]
shininess = 37.5
texture = { builtin = "tiles", size = 128, squares = 8, sub = 4, filter = "trilinear", wrap = "repeat" }

[[material]]
name = "ground"
model = "blinn-phong"
metal = true
shininess = 16
emission = [0.01, 0.0, 0.02]
texture = { builtin = "checker", size = 64, squares = 8, filter = "aniso", wrap = "mirrored-repeat" }

[[material]]
name = "plain"
model = "lambert"
base_color = [0.3, 0.7, 0.4, 1.0]
"#,
    lit_scene_objects!("plain", "tiles", "ground")
);

/// glTF's BRDF through the lit run shader: a textured dielectric, a copper metal with
/// emission, a half-metallic rough surface, and a `pbr` material without metalness and
/// roughness (a metal by its flag, its roughness from its exponent), under the same lights
/// as [`RUN_SHADER_SCENE`], one of them shadowed.
const PBR_RUN_SHADER_SCENE: &str = concat!(
    lit_scene_lights!(),
    r#"
[[material]]
name = "tiles"
model = "pbr"
metallic = 0.0
roughness = 0.35
texture = { builtin = "tiles", size = 128, squares = 8, sub = 4, filter = "trilinear", wrap = "repeat" }

[[material]]
name = "copper"
model = "pbr"
base_color = [0.95, 0.64, 0.54, 1.0]
metallic = 1.0
roughness = 0.2
emission = [0.01, 0.0, 0.02]

[[material]]
name = "half"
model = "pbr"
base_color = [0.3, 0.7, 0.4, 1.0]
metallic = 0.5
roughness = 0.8

[[material]]
name = "flagged"
model = "pbr"
metal = true
shininess = 16
texture = { builtin = "checker", size = 64, squares = 8, filter = "aniso", wrap = "mirrored-repeat" }
"#,
    lit_scene_objects!("copper", "half", "flagged")
);

/// Renders `text` with each normal mode (and the shading model `model` for every material,
/// if given) through the run shaders and through the general path, and compares the bits.
fn assert_run_shaders_match(text: &str, model: Option<ShadingModel>) {
    let d = crate::io::scene::parse_scene(
        text,
        std::path::Path::new("run-shaders.toml"),
        std::path::Path::new("."),
        &Default::default(),
    )
    .unwrap();
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
    for normals in NormalMode::ALL {
        let s = &RenderSettings {
            normals: *normals,
            shading_override: model,
            ..d.settings.clone()
        };
        // Every instance takes the lit run shader (else the comparison would be of one path
        // with itself).
        let materials = resolve_materials(&d.draw, s);
        for (inst, mat) in d.draw.instances.iter().zip(&materials) {
            let shader = fast::RunShader::for_instance(inst, mat, &d.draw);
            assert!(
                matches!(shader, Some(fast::RunShader::Lit(_))),
                "{}",
                mat.model
            );
        }
        let (fast, _) = render(&d.draw, &d.camera, s, None).unwrap();
        let general = RenderSettings {
            run_shaders: false,
            ..s.clone()
        };
        let (slow, _) = render(&d.draw, &d.camera, &general, None).unwrap();
        let lit = fast.pixels.iter().filter(|c| c.max_element() > 0.2).count();
        assert!(
            lit > fast.pixels.len() / 4,
            "{normals}: {lit} of {} lit",
            fast.pixels.len()
        );
        for (i, (a, b)) in fast.pixels.iter().zip(&slow.pixels).enumerate() {
            assert_eq!(
                a.to_array().map(f32::to_bits),
                b.to_array().map(f32::to_bits),
                "{model:?}, {normals} normals, pixel {i}: {a} (run shader) vs {b} (general path)"
            );
        }
    }
}

#[test]
fn run_shaders_give_the_general_paths_image() {
    assert_run_shaders_match(RUN_SHADER_SCENE, None);
}

#[test]
fn the_brdf_run_shader_gives_the_general_paths_image() {
    assert_run_shaders_match(PBR_RUN_SHADER_SCENE, None);
    // Phong, Blinn-Phong and Lambert materials shaded with the BRDF.
    assert_run_shaders_match(RUN_SHADER_SCENE, Some(ShadingModel::Pbr));
}

#[test]
fn unlit_run_shader_matches_the_general_path_to_rounding() {
    // The grazing plane (trilinear and anisotropic), small: the unlit run shader steps its
    // interpolants where the general path evaluates them per sample, so the two agree to
    // float rounding (a level of detail a few ulps apart moves a trilinear blend by as much).
    for filter in ["trilinear", "aniso"] {
        let text = format!(
            r#"
[render]
width = 320
height = 180
background = [0, 0, 0]
color_space = "linear"
default_lights = false
[camera]
eye = [0, 2, 10]
target = [0, 0, -50]
yfov_deg = 60
znear = 0.1
zfar = 1000
[[material]]
name = "checker"
model = "unlit"
texture = {{ builtin = "checker", size = 512, squares = 8, filter = "{filter}", wrap = "repeat" }}
[[object]]
shape = "quad"
half = 200.0
uv_scale = 0.25
material = "checker"
"#
        );
        let d = crate::io::scene::parse_scene(
            &text,
            std::path::Path::new("grazing.toml"),
            std::path::Path::new("."),
            &Default::default(),
        )
        .unwrap();
        let s = &d.settings;
        let materials = resolve_materials(&d.draw, s);
        assert!(matches!(
            fast::RunShader::for_instance(&d.draw.instances[0], &materials[0], &d.draw),
            Some(fast::RunShader::Unlit(_))
        ));
        let (fast, _) = render(&d.draw, &d.camera, s, None).unwrap();
        let general = RenderSettings {
            run_shaders: false,
            ..s.clone()
        };
        let (slow, _) = render(&d.draw, &d.camera, &general, None).unwrap();
        let (mut sum, mut worst) = (0.0f64, 0.0f32);
        for (a, b) in fast.pixels.iter().zip(&slow.pixels) {
            let e = (*a - *b).abs().max_element();
            sum += e as f64;
            worst = worst.max(e);
        }
        let mean = sum / fast.pixels.len() as f64;
        let textured = slow.pixels.iter().filter(|c| c.max_element() > 0.0).count();
        assert!(
            textured > fast.pixels.len() / 3,
            "{filter}: {textured} plane pixels"
        );
        assert!(
            mean < 1e-5 && worst < 1e-3,
            "{filter}: mean {mean:e}, worst {worst:e}"
        );
    }
}
