//! The ray tracer against the rasterizer and against analytic answers.

use crate::math::{Mat4, Vec3, Vec4};
use crate::mesh::generate;
use crate::render::{render, Backend, RenderSettings};
use crate::scene::light::{Light, ShadowSettings};
use crate::scene::{
    camera::look_at, Camera, DrawList, Instance, Material, PlacedCamera, Projection, ShadingModel,
};
use std::sync::Arc;

fn raytraced(s: &RenderSettings) -> RenderSettings {
    RenderSettings {
        backend: Backend::Raytrace,
        ..s.clone()
    }
}

/// PSNR (dB) of two frames' sRGB bytes, and the share of pixels differing by more than 2/255.
fn agreement(a: &crate::output::Frame, b: &crate::output::Frame) -> (f64, f64) {
    let cs = crate::output::ColorSpace::Srgb;
    let (a, b) = (crate::output::to_rgb8(a, cs), crate::output::to_rgb8(b, cs));
    let (mut se, mut over) = (0f64, 0usize);
    for (p, q) in a.chunks(3).zip(b.chunks(3)) {
        let d: Vec<i32> = (0..3).map(|c| (p[c] as i32 - q[c] as i32).abs()).collect();
        se += d.iter().map(|&x| (x * x) as f64).sum::<f64>();
        over += (d.iter().max() > Some(&2)) as usize;
    }
    let mse = se / a.len() as f64;
    let psnr = 10.0 * (255.0f64 * 255.0 / mse.max(1e-12)).log10();
    (psnr, over as f64 / (a.len() / 3) as f64)
}

#[test]
fn both_backends_render_the_demo_alike() {
    // Textured (mipmapped), lit, several instances: the footprints from ray differentials
    // and the surface points from hits give the rasterizer's image within rounding.
    let mut scene = crate::demo::demo_scene().unwrap();
    let s = &mut scene.settings;
    (s.width, s.height, s.spp) = (240, 135, 1);
    let (a, _) = render(&scene.draw, &scene.camera, &scene.settings, None).unwrap();
    let (b, stats) = render(
        &scene.draw,
        &scene.camera,
        &raytraced(&scene.settings),
        None,
    )
    .unwrap();
    assert_eq!(stats.samples_shaded, 240 * 135);
    let (psnr, over) = agreement(&a, &b);
    assert!(psnr > 70.0, "PSNR {psnr:.2} dB");
    assert!(
        over < 0.0002,
        "{:.3}% of pixels differ by more than 2/255",
        over * 100.0
    );
}

#[test]
fn the_image_is_the_same_for_any_thread_count_and_seed_matters() {
    let mut scene = crate::demo::demo_scene().unwrap();
    let s = &mut scene.settings;
    (s.width, s.height, s.spp) = (96, 54, 4);
    let s = raytraced(&scene.settings);
    let one = RenderSettings {
        threads: Some(1),
        ..s.clone()
    };
    let two = RenderSettings {
        threads: Some(2),
        ..s.clone()
    };
    let (a, _) = render(&scene.draw, &scene.camera, &one, None).unwrap();
    let (b, _) = render(&scene.draw, &scene.camera, &two, None).unwrap();
    assert_eq!(a.pixels, b.pixels);
    let other = RenderSettings { seed: 7, ..two };
    let (c, _) = render(&scene.draw, &scene.camera, &other, None).unwrap();
    assert_ne!(a.pixels, c.pixels, "the jitter should follow the seed");
}

/// A floor (y = 0) and a unit square card at height 1 above it, lit by a directional light
/// at 45° in x, seen from straight above by an orthographic camera of half-size `half`.
fn shadow_scene(half: f32) -> (DrawList, PlacedCamera) {
    let lambert = |c: Vec4| {
        Arc::new(Material {
            model: ShadingModel::Lambert,
            base_color: c,
            ..Default::default()
        })
    };
    let floor = Instance::new(
        Arc::new(generate::plane(8.0, 1, 1.0)),
        lambert(Vec4::ONE),
        Mat4::IDENTITY,
    );
    let card = Instance::new(
        Arc::new(generate::plane(1.0, 1, 1.0)),
        lambert(Vec4::new(0.0, 0.0, 1.0, 1.0)),
        Mat4::from_translation(Vec3::new(-1.5, 1.0, 0.0)),
    );
    let mut light = Light::directional(Vec3::new(1.0, -1.0, 0.0), Vec3::ONE, 1.0);
    light.shadow = Some(ShadowSettings::default());
    let dl = DrawList {
        instances: vec![floor, card],
        lights: vec![light],
        ..Default::default()
    };
    let camera = PlacedCamera {
        camera: Camera {
            name: String::new(),
            projection: Projection::Orthographic {
                xmag: half,
                ymag: half,
                znear: 0.1,
                zfar: 10.0,
            },
        },
        world_from_camera: look_at(Vec3::new(0.0, 5.0, 0.0), Vec3::ZERO, -Vec3::Z),
    };
    (dl, camera)
}

#[test]
fn shadow_rays_put_the_shadow_exactly_where_it_falls() {
    // The card (x in [−2, −1], z in [−½, ½], height 1) casts its shadow one unit along +x:
    // x in [−1, 0] on the floor. Every pixel whose centre is more than half a pixel from that
    // square's edge is lit or dark exactly as the geometry says.
    let half = 3.0;
    let (dl, camera) = shadow_scene(half);
    let s = RenderSettings {
        width: 120,
        height: 120,
        ambient: Vec3::ZERO,
        backend: Backend::Raytrace,
        ..Default::default()
    };
    let (frame, _) = render(&dl, &camera, &s, None).unwrap();
    let px = 2.0 * half / 120.0;
    let lit = std::f32::consts::FRAC_1_SQRT_2; // n·l = cos 45°
    let (mut checked, mut shadowed) = (0, 0);
    for y in 0..120 {
        for x in 0..120 {
            // The floor point under the pixel centre (x right, −z up in the image).
            let (wx, wz) = (-half + (x as f32 + 0.5) * px, -half + (y as f32 + 0.5) * px);
            let c = frame.pixel(x, y);
            let on_card = (-2.0..=-1.0).contains(&wx) && (-0.5..=0.5).contains(&wz);
            let margin = |a: f32, lo: f32, hi: f32| (a - lo).abs().min((a - hi).abs());
            let near_edge = margin(wx, -1.0, 0.0).min(margin(wx, -2.0, -1.0)) < px
                || margin(wz, -0.5, 0.5) < px;
            if on_card || near_edge {
                continue;
            }
            let in_shadow = (-1.0..=0.0).contains(&wx) && (-0.5..=0.5).contains(&wz);
            let want = if in_shadow { 0.0 } else { lit };
            assert!(
                (c.x - want).abs() < 1e-4,
                "pixel ({x}, {y}) at ({wx}, {wz}) is {c}, not {want}"
            );
            checked += 1;
            shadowed += in_shadow as usize;
        }
    }
    assert!(
        checked > 10_000 && shadowed > 200,
        "{checked} checked, {shadowed} in shadow"
    );
}

#[test]
fn mirrors_reflect_the_scene_up_to_the_depth_limit() {
    // A black mirror floor (k_m = 1) seen at 45° reflects an unlit red wall behind it; with
    // no bounces allowed (and no environment) it reflects nothing.
    let mirror = Arc::new(Material {
        model: ShadingModel::Lambert,
        base_color: Vec4::new(0.0, 0.0, 0.0, 1.0),
        reflectivity: Vec3::ONE,
        ..Default::default()
    });
    let red = Arc::new(Material {
        model: ShadingModel::Unlit,
        base_color: Vec4::new(1.0, 0.0, 0.0, 1.0),
        ..Default::default()
    });
    let floor = Instance::new(
        Arc::new(generate::plane(4.0, 1, 1.0)),
        mirror,
        Mat4::IDENTITY,
    );
    // The wall: a plane stood up facing +z at z = −5.
    let wall = Instance::new(
        Arc::new(generate::plane(40.0, 1, 1.0)),
        red,
        Mat4::from_translation(Vec3::new(0.0, 0.0, -5.0))
            * Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2),
    );
    let dl = DrawList {
        instances: vec![floor, wall],
        ..Default::default()
    };
    let camera = PlacedCamera {
        camera: Camera::perspective(0.2, 0.1, None),
        world_from_camera: look_at(Vec3::new(0.0, 1.0, 1.0), Vec3::ZERO, Vec3::Y),
    };
    let s = RenderSettings {
        width: 16,
        height: 16,
        ambient: Vec3::ZERO,
        background: Vec3::ZERO,
        backend: Backend::Raytrace,
        ..Default::default()
    };
    let (frame, _) = render(&dl, &camera, &s, None).unwrap();
    let c = frame.pixel(8, 8);
    assert!(
        (c - Vec3::X).abs().max_element() < 1e-5,
        "the mirror shows {c}"
    );
    let flat = RenderSettings { max_depth: 0, ..s };
    let (frame, _) = render(&dl, &camera, &flat, None).unwrap();
    assert_eq!(frame.pixel(8, 8), Vec3::ZERO);
}

#[test]
fn lines_are_refused_clearly() {
    let mut scene = crate::demo::demo_scene().unwrap();
    scene.settings.lines.silhouettes = true;
    let err = render(
        &scene.draw,
        &scene.camera,
        &raytraced(&scene.settings),
        None,
    )
    .unwrap_err();
    assert!(err.to_string().contains("rasterizer only"), "{err}");
}

#[test]
fn every_spatial_structure_gives_the_same_image() {
    let mut scene = crate::demo::demo_scene().unwrap();
    let s = &mut scene.settings;
    (s.width, s.height, s.spp) = (160, 90, 1);
    s.shadows = Some(ShadowSettings::default());
    let base = raytraced(&scene.settings);
    let (want, _) = render(&scene.draw, &scene.camera, &base, None).unwrap();
    for accel in [
        crate::accel::AccelKind::Grid,
        crate::accel::AccelKind::Kdtree,
    ] {
        let s = RenderSettings {
            accel,
            ..base.clone()
        };
        let (got, _) = render(&scene.draw, &scene.camera, &s, None).unwrap();
        assert!(got.pixels == want.pixels, "{accel} gives another image");
    }
}

/// A uniform white environment of radiance 1, lighting diffusely, not drawn behind.
fn white_environment() -> crate::texture::Environment {
    use crate::texture::{DownsampleFilter, EnvImage, Environment, MipMap, Sampler, Texture, Wrap};
    let tex = Texture::new(16, 8, vec![Vec4::ONE; 16 * 8]);
    let mip = MipMap::new(
        tex,
        DownsampleFilter::Box,
        (Wrap::Repeat, Wrap::ClampToEdge),
    );
    let mut env = Environment::new(
        EnvImage::LatLong(Arc::new(mip)),
        Sampler::default(),
        crate::math::Mat3::IDENTITY,
        1.0,
    );
    env.background = false;
    env
}

#[test]
fn monte_carlo_environment_light_sees_what_hides_the_sky() {
    // A white Lambert floor under a uniform sky of radiance 1 has E = π, so its colour is 1;
    // a sphere of radius r floating with its centre at height h straight above a floor point
    // hides a cap of the sky whose cosine-weighted share is (r/h)² (the form factor of a
    // sphere over a facing patch), leaving 1 − (r/h)² there. The SH irradiance knows no
    // occlusion: 1 everywhere.
    let (r, h) = (0.5f32, 1.0f32);
    let white = Arc::new(Material {
        model: ShadingModel::Lambert,
        base_color: Vec4::ONE,
        ..Default::default()
    });
    let floor = Instance::new(
        Arc::new(generate::plane(200.0, 1, 1.0)),
        white.clone(),
        Mat4::IDENTITY,
    );
    let ball = Instance::new(
        Arc::new(generate::uv_sphere(r, 192, 96)),
        white,
        Mat4::from_translation(Vec3::new(0.0, h, 0.0)),
    );
    let dl = DrawList {
        instances: vec![floor, ball],
        environment: Some(Arc::new(white_environment())),
        ..Default::default()
    };
    // Looking straight up at the floor point under the ball would need a camera under the
    // floor; look down from beside, at the floor point below the ball's centre, through the
    // gap below the ball (a narrow view, so the centre pixel is that point).
    let eye = Vec3::new(3.0, 0.05, 0.0);
    let camera = PlacedCamera {
        camera: Camera::perspective(0.01, 0.01, None),
        world_from_camera: look_at(eye, Vec3::ZERO, Vec3::Y),
    };
    let s = RenderSettings {
        width: 9,
        height: 9,
        ambient: Vec3::ZERO,
        background: Vec3::ZERO,
        backend: Backend::Raytrace,
        env_samples: 4096,
        ..Default::default()
    };
    let (frame, _) = render(&dl, &camera, &s, None).unwrap();
    let under = frame.pixel(4, 4).x;
    let want = 1.0 - (r / h).powi(2);
    assert!(
        (under - want).abs() < 0.02,
        "under the ball {under}, expected {want}"
    );
    // Far from the ball the whole sky is seen.
    let far = PlacedCamera {
        camera: Camera::perspective(0.01, 0.01, None),
        world_from_camera: look_at(
            Vec3::new(40.0, 2.0, 30.0),
            Vec3::new(40.0, 0.0, 31.0),
            Vec3::Y,
        ),
    };
    let (frame, _) = render(&dl, &far, &s, None).unwrap();
    assert!(
        (frame.pixel(4, 4).x - 1.0).abs() < 0.02,
        "open floor {}",
        frame.pixel(4, 4)
    );
    // Without samples, the SH irradiance: 1 under the ball too.
    let sh = RenderSettings {
        env_samples: 0,
        ..s
    };
    let (frame, _) = render(&dl, &camera, &sh, None).unwrap();
    assert!(
        (frame.pixel(4, 4).x - 1.0).abs() < 0.01,
        "SH under the ball {}",
        frame.pixel(4, 4)
    );
}
