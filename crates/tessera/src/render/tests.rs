//! End-to-end checks of the frame against analytic answers.

use super::*;
use crate::math::{Mat4, Vec3, Vec4};
use crate::mesh::Mesh;
use crate::raster::setup::{setup_triangle, Viewport};
use crate::raster::vertex::{var, NV};
use crate::scene::{camera::look_at, Camera, Instance, Material, PlacedCamera, ShadingModel};
use std::sync::Arc;

const FOV: f32 = std::f32::consts::FRAC_PI_2;

/// Camera at the origin looking down −Z, 90° vertical field of view.
pub(super) fn origin_camera(zfar: Option<f32>) -> PlacedCamera {
    PlacedCamera {
        camera: Camera::perspective(FOV, 0.1, zfar),
        world_from_camera: Mat4::IDENTITY,
    }
}

/// The linear function we put in the vertex colours: any affine function of position.
fn f(p: Vec3) -> Vec3 {
    Vec3::new(
        0.3 * p.x + 0.1 * p.z + 2.0,
        0.2 * p.y - 0.05 * p.z + 1.0,
        0.0,
    )
}

/// A one-mesh draw list whose vertex colours are f(position), drawn unlit.
pub(super) fn colour_mesh(positions: Vec<Vec3>, indices: Vec<[u32; 3]>) -> DrawList {
    let colors = positions.iter().map(|&p| f(p).extend(1.0)).collect();
    let mesh = Mesh {
        positions,
        colors: Some(colors),
        indices,
        ..Default::default()
    };
    let material = Material {
        model: ShadingModel::Unlit,
        base_color: Vec4::ONE,
        ..Default::default()
    };
    DrawList {
        instances: vec![Instance::new(
            Arc::new(mesh),
            Arc::new(material),
            Mat4::IDENTITY,
        )],
        ..Default::default()
    }
}

/// The world point seen through continuous screen position (x, y) (pixels, y down) on the
/// plane n·p = d, for the origin camera.
fn ray_hit(x: f32, y: f32, w: u32, h: u32, n: Vec3, d: f32) -> Vec3 {
    let t = (FOV / 2.0).tan();
    let aspect = w as f32 / h as f32;
    let dir = Vec3::new(
        (x / w as f32 * 2.0 - 1.0) * t * aspect,
        (1.0 - y / h as f32 * 2.0) * t,
        -1.0,
    );
    dir * (d / n.dot(dir))
}

pub(super) fn settings(w: u32, h: u32, interpolation: Interpolation) -> RenderSettings {
    RenderSettings {
        width: w,
        height: h,
        interpolation,
        background: Vec3::splat(-1.0),
        ..Default::default()
    }
}

#[test]
fn perspective_correct_interpolation_matches_the_exact_value() {
    // A slanted triangle spanning depths 1.5 to 12.
    let p = vec![
        Vec3::new(-3.0, -1.0, -1.5),
        Vec3::new(4.0, -1.5, -12.0),
        Vec3::new(-2.0, 5.0, -9.0),
    ];
    let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
    let d = n.dot(p[0]);
    let (w, h) = (96, 64);
    let dl = colour_mesh(p, vec![[0, 1, 2]]);
    let (frame, _) = render(
        &dl,
        &origin_camera(Some(100.0)),
        &settings(w, h, Interpolation::Perspective),
        None,
    )
    .unwrap();
    let (screen, _) = render(
        &dl,
        &origin_camera(Some(100.0)),
        &settings(w, h, Interpolation::Screen),
        None,
    )
    .unwrap();
    let (mut checked, mut max_err, mut max_screen_err) = (0, 0f32, 0f32);
    for y in 0..h {
        for x in 0..w {
            let c = frame.pixel(x, y);
            if c.x < 0.0 {
                continue; // background
            }
            let exact = f(ray_hit(x as f32 + 0.5, y as f32 + 0.5, w, h, n, d));
            max_err = max_err.max((c - exact).abs().max_element());
            max_screen_err = max_screen_err.max((screen.pixel(x, y) - exact).abs().max_element());
            checked += 1;
        }
    }
    assert!(checked > 500, "only {checked} pixels covered");
    assert!(max_err < 2e-4, "perspective-correct error {max_err}");
    // Screen-space interpolation is visibly wrong on the same triangle (Figure 11.15).
    assert!(
        max_screen_err > 0.05,
        "screen-space error only {max_screen_err}"
    );
}

#[test]
fn uv_derivatives_match_finite_differences_of_the_exact_mapping() {
    let p = [
        Vec3::new(-3.0, -1.0, -1.5),
        Vec3::new(4.0, -1.5, -12.0),
        Vec3::new(-2.0, 5.0, -9.0),
    ];
    let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
    let d = n.dot(p[0]);
    let (w, h) = (96u32, 64u32);
    let proj = origin_camera(Some(100.0))
        .camera
        .projection_matrix(w as f32 / h as f32);
    let verts = p.map(|q| {
        let mut v = ClipVertex {
            clip: proj * q.extend(1.0),
            var: [0.0; NV],
        };
        let uv = f(q);
        v.var[var::UV0] = uv.x;
        v.var[var::UV0 + 1] = uv.y;
        v
    });
    let tri = setup_triangle(
        &Viewport {
            width: w,
            height: h,
            depth: crate::raster::setup::DepthKey::ZOverW,
        },
        [0, 1, 2],
        [&verts[0], &verts[1], &verts[2]],
        true,
        false,
        0,
    )
    .unwrap();
    let mut checked = 0;
    for (sx, sy) in [(20, 30), (40, 20), (30, 40), (55, 25)] {
        let e = tri.edges_at(sx, sy);
        if !tri.covers(&e) {
            continue;
        }
        let frag = Fragment::new(&tri, sx, sy);
        // Setup may reorder the vertices to orient the triangle: follow its indices.
        let (uv, dx, dy) =
            frag.uv_with_derivatives(tri.v.map(|i| verts[i as usize].as_pooled()), var::UV0);
        let (cx, cy) = (sx as f32 + 0.5, sy as f32 + 0.5);
        let at = |x: f32, y: f32| f(ray_hit(x, y, w, h, n, d)).truncate();
        let hstep = 1e-2;
        let fdx = (at(cx + hstep, cy) - at(cx - hstep, cy)) / (2.0 * hstep);
        let fdy = (at(cx, cy + hstep) - at(cx, cy - hstep)) / (2.0 * hstep);
        assert!(
            (uv - at(cx, cy)).length() < 2e-4,
            "uv {uv} vs {}",
            at(cx, cy)
        );
        assert!(
            (dx - fdx).length() < 2e-3 * fdx.length().max(1e-3),
            "d/dx {dx} vs {fdx}"
        );
        assert!(
            (dy - fdy).length() < 2e-3 * fdy.length().max(1e-3),
            "d/dy {dy} vs {fdy}"
        );
        checked += 1;
    }
    assert!(checked >= 3);
}

#[test]
fn near_plane_clipping_keeps_attributes_exact() {
    // A ground plane y = −1 reaching from behind the camera to far in front: its triangles cross
    // the near plane and are clipped; the part in view must still be exactly right.
    let p = vec![
        Vec3::new(-50.0, -1.0, 20.0),
        Vec3::new(50.0, -1.0, 20.0),
        Vec3::new(50.0, -1.0, -60.0),
        Vec3::new(-50.0, -1.0, -60.0),
    ];
    let (w, h) = (64, 48);
    let dl = colour_mesh(p, vec![[0, 1, 2], [0, 2, 3]]);
    let (frame, stats) = render(
        &dl,
        &origin_camera(None),
        &settings(w, h, Interpolation::Perspective),
        None,
    )
    .unwrap();
    assert_eq!(stats.clipped, 2, "both triangles cross the near plane");
    let mut checked = 0;
    for y in (h / 2 + 2)..h {
        for x in 0..w {
            let exact = f(ray_hit(x as f32 + 0.5, y as f32 + 0.5, w, h, Vec3::Y, -1.0));
            let c = frame.pixel(x, y);
            if exact.z == 0.0 && c.x >= 0.0 {
                assert!(
                    (c - exact).abs().max_element() < 1e-3,
                    "({x},{y}): {c} vs {exact}"
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 600, "{checked}");
    // Every pixel below the horizon is covered: nothing was dropped.
    for x in 0..w {
        assert!(frame.pixel(x, h - 1).x >= 0.0);
    }
}

#[test]
fn nearer_surface_hides_farther_one_in_either_order() {
    let quad = |z: f32| {
        vec![
            Vec3::new(-1.0, -1.0, z),
            Vec3::new(1.0, -1.0, z),
            Vec3::new(1.0, 1.0, z),
            Vec3::new(-1.0, 1.0, z),
        ]
    };
    for near_first in [true, false] {
        let mut positions = quad(-2.0);
        positions.extend(quad(-3.0));
        let mut idx = vec![[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]];
        if !near_first {
            idx.reverse();
        }
        let dl = colour_mesh(positions, idx);
        let (frame, _) = render(
            &dl,
            &origin_camera(Some(10.0)),
            &settings(16, 16, Interpolation::Perspective),
            None,
        )
        .unwrap();
        // At the centre the near quad (z = −2) shows: f's z-dependence tells them apart.
        let exact = f(Vec3::new(0.0, 0.0, -2.0) + Vec3::new(0.0625, -0.0625, 0.0) * 2.0);
        let c = frame.pixel(8, 8);
        assert!(
            (c - exact).abs().max_element() < 1e-3,
            "near_first={near_first}: {c} vs {exact}"
        );
    }
}

/// With a file's camera of znear = 0.05 and zfar = 10⁶, two surfaces 0.2 apart at a distance
/// of 1500 are told apart everywhere (z/w would resolve only about 2.7 units there, and the
/// farther surface would show through in stripes).
#[test]
fn distant_surfaces_close_together_are_told_apart_with_a_tiny_near_plane() {
    // Two large slanted quads at distance ~1500, the near one 0.2 in front of the far one;
    // the farther drawn first, so that where their depths tie it would stay.
    let quad = |dz: f32| {
        [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .map(|(x, y): (f32, f32)| {
                Vec3::new(x * 4000.0, y * 4000.0, -1500.0 + dz + 0.3 * x * 4000.0)
            })
            .to_vec()
    };
    let mut positions = quad(-0.2);
    positions.extend(quad(0.0));
    let dl = colour_mesh(positions, vec![[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]]);
    let camera = PlacedCamera {
        camera: Camera::perspective(FOV, 0.05, Some(1e6)),
        world_from_camera: Mat4::IDENTITY,
    };
    let (frame, _) = render(
        &dl,
        &camera,
        &settings(64, 64, Interpolation::Perspective),
        None,
    )
    .unwrap();
    // Every pixel has the near quad's exact colour at the point its centre's ray meets it
    // (the far quad's differs by 0.02 in red).
    let mut wrong = 0;
    for y in 0..64 {
        for x in 0..64 {
            let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
            // The near quad's plane: z = −1500 + 0.3 x, i.e. n = (−0.3, 0, 1), d = −1500.
            let n = Vec3::new(-0.3, 0.0, 1.0);
            let want = f(ray_hit(px, py, 64, 64, n, -1500.0));
            let c = frame.pixel(x, y);
            if (c - want).abs().max_element() > 2e-3 {
                if wrong < 3 {
                    let far = f(ray_hit(px, py, 64, 64, n, -1500.2));
                    eprintln!("{x},{y}: {c} want {want} far {far}");
                }
                wrong += 1;
            }
        }
    }
    assert_eq!(wrong, 0, "{wrong} of 4096 pixels show the farther surface");
}

#[test]
fn image_is_bit_identical_whatever_the_thread_count() {
    let mut demo = crate::demo::demo_scene().unwrap();
    demo.settings.width = 200;
    demo.settings.height = 120;
    let mut frames = Vec::new();
    for threads in [1, 2, 3] {
        demo.settings.threads = Some(threads);
        frames.push(
            render(&demo.draw, &demo.camera, &demo.settings, None)
                .unwrap()
                .0,
        );
    }
    assert!(frames[0] == frames[1] && frames[1] == frames[2]);
}

#[test]
fn supersampling_averages_coverage() {
    // A half-plane edge through the middle of a pixel: with a 4×4 grid the pixel is half covered.
    let p = vec![
        Vec3::new(0.0, -10.0, -1.0),
        Vec3::new(10.0, -10.0, -1.0),
        Vec3::new(10.0, 10.0, -1.0),
        Vec3::new(0.0, 10.0, -1.0),
    ];
    let mut dl = colour_mesh(p, vec![[0, 1, 2], [0, 2, 3]]);
    Arc::get_mut(&mut dl.instances[0].mesh).unwrap().colors = Some(vec![Vec4::ONE; 4]);
    let mut s = settings(9, 9, Interpolation::Perspective);
    s.background = Vec3::ZERO;
    s.spp = 16;
    let (frame, _) = render(&dl, &origin_camera(Some(10.0)), &s, None).unwrap();
    // x = 0 projects to the centre of pixel column 4 of 9.
    assert!(
        (frame.pixel(4, 4).x - 0.5).abs() < 1e-6,
        "{}",
        frame.pixel(4, 4).x
    );
    assert_eq!(frame.pixel(6, 4).x, 1.0);
    assert_eq!(frame.pixel(2, 4).x, 0.0);
    assert!(RenderSettings {
        spp: 2,
        ..Default::default()
    }
    .validate()
    .is_err());
}

#[test]
fn camera_from_look_at_sees_its_target() {
    // One small quad at the target, seen from a camera placed with look_at: it lands in the
    // centre of the image.
    let t = Vec3::new(3.0, 1.0, -4.0);
    let e = 0.05;
    let p = vec![
        t + Vec3::new(-e, -e, 0.0),
        t + Vec3::new(e, -e, 0.0),
        t + Vec3::new(e, e, 0.0),
        t + Vec3::new(-e, e, 0.0),
    ];
    let dl = colour_mesh(p, vec![[0, 1, 2], [0, 2, 3]]);
    let cam = PlacedCamera {
        camera: Camera::perspective(0.5, 0.1, Some(100.0)),
        world_from_camera: look_at(Vec3::new(3.0, 1.0, 6.0), t, Vec3::Y),
    };
    let (frame, _) = render(
        &dl,
        &cam,
        &settings(21, 21, Interpolation::Perspective),
        None,
    )
    .unwrap();
    assert!(frame.pixel(10, 10).x >= 0.0);
    assert!(frame.pixel(0, 0).x < 0.0 && frame.pixel(20, 20).x < 0.0);
}

#[test]
fn rgb8_image_is_the_float_frame_encoded() {
    // Straight to bytes (tiles shaded into a scratch buffer, resolved and encoded there) must
    // give exactly the float frame encoded afterwards: one and four samples a pixel, both
    // colour spaces, silhouette lines drawn over the samples, a size that cuts the last tiles
    // short, and one or two threads.
    use crate::output::{to_rgb8, ColorSpace, Rgb8Frame};
    let mut demo = crate::demo::demo_scene().unwrap();
    demo.settings.width = 203;
    demo.settings.height = 77;
    demo.settings.lines.silhouettes = true;
    demo.settings.lines.width = 1.5;
    let mut bytes = Rgb8Frame::default();
    for spp in [1, 4] {
        for cs in [ColorSpace::Srgb, ColorSpace::Linear] {
            for threads in [1, 2] {
                demo.settings.spp = spp;
                demo.settings.threads = Some(threads);
                let (frame, stats) =
                    render(&demo.draw, &demo.camera, &demo.settings, None).unwrap();
                let stats8 = render_rgb8_into(
                    &demo.draw,
                    &demo.camera,
                    &demo.settings,
                    cs,
                    None,
                    &mut bytes,
                )
                .unwrap();
                assert_eq!(stats, stats8);
                assert_eq!((bytes.width, bytes.height), (203, 77));
                let expected = to_rgb8(&frame, cs);
                assert_eq!(bytes.rgb.len(), expected.len());
                let differ = bytes
                    .rgb
                    .iter()
                    .zip(&expected)
                    .filter(|(a, b)| a != b)
                    .count();
                assert_eq!(
                    differ, 0,
                    "spp {spp}, {cs}, {threads} threads: {differ} bytes differ"
                );
                // Not a blank image: the comparison sees shaded pixels and lines.
                let distinct: std::collections::HashSet<_> = expected.chunks(3).collect();
                assert!(distinct.len() > 100, "{} colours", distinct.len());
            }
        }
    }
}

#[test]
fn empty_tiles_are_the_background_as_the_shaded_tiles_resolve_it() {
    // One small triangle in the top-left tile of a 64×64 image (four 32×32 tiles): that tile's
    // uncovered pixels go through rasterization, shading and the resolve; the other three
    // tiles, which nothing reaches, are filled directly. With 3×3 samples a pixel the resolve's
    // sums round (b + b + b ≠ 3b in general), so equality is to the bit, float and 8-bit alike.
    let p = vec![
        Vec3::new(-0.9, 0.9, -1.0),
        Vec3::new(-0.8, 0.9, -1.0),
        Vec3::new(-0.9, 0.8, -1.0),
    ];
    let dl = colour_mesh(p, vec![[0, 1, 2]]);
    let mut s = settings(64, 64, Interpolation::Perspective);
    s.background = Vec3::new(0.1, 0.7, 0.33);
    let cam = origin_camera(Some(10.0));
    for spp in [1, 9] {
        s.spp = spp;
        let (frame, _) = render(&dl, &cam, &s, None).unwrap();
        let shaded_tile = frame.pixel(20, 20);
        let empty_tile = frame.pixel(40, 40);
        assert_eq!(
            shaded_tile.to_array().map(f32::to_bits),
            empty_tile.to_array().map(f32::to_bits),
            "spp {spp}"
        );
        assert_ne!(frame.pixel(4, 4), shaded_tile, "the triangle is drawn");
        for (i, c) in frame.pixels.iter().enumerate() {
            let (x, y) = (i % 64, i / 64);
            if x >= 32 || y >= 32 {
                assert_eq!(
                    c.to_array().map(f32::to_bits),
                    empty_tile.to_array().map(f32::to_bits)
                );
            }
        }
        let mut bytes = crate::output::Rgb8Frame::default();
        let cs = crate::output::ColorSpace::Srgb;
        render_rgb8_into(&dl, &cam, &s, cs, None, &mut bytes).unwrap();
        assert_eq!(bytes.rgb, crate::output::to_rgb8(&frame, cs), "spp {spp}");
    }
}

/// Pixels of two frames that differ by more than 1/255 in some channel.
fn pixels_apart(a: &Frame, b: &Frame) -> usize {
    a.pixels
        .iter()
        .zip(&b.pixels)
        .filter(|(p, q)| (**p - **q).abs().max_element() > 1.0 / 255.0)
        .count()
}

#[test]
fn bsp_painters_order_gives_the_zbuffer_image() {
    // The demo (sphere, torus and floor: no triangles intersect), drawn back to front from a
    // BSP tree without a depth test, is the z-buffer's image; so is an orthographic view.
    let mut scene = crate::demo::demo_scene().unwrap();
    let s = &mut scene.settings;
    (s.width, s.height, s.spp) = (240, 135, 1);
    let z = scene.settings.clone();
    let bsp = RenderSettings {
        visibility: Visibility::Bsp,
        ..z.clone()
    };
    let (a, _) = render(&scene.draw, &scene.camera, &z, None).unwrap();
    let (b, stats) = render(&scene.draw, &scene.camera, &bsp, None).unwrap();
    assert_eq!(stats.triangles, scene.draw.triangle_count());
    let differ = pixels_apart(&a, &b);
    assert!(differ <= 2, "{differ} pixels differ");
    let ortho = PlacedCamera {
        camera: Camera {
            name: String::new(),
            projection: crate::scene::Projection::Orthographic {
                xmag: 3.0,
                ymag: 1.7,
                znear: 0.1,
                zfar: 50.0,
            },
        },
        world_from_camera: look_at(Vec3::new(4.0, 3.0, 6.0), Vec3::ZERO, Vec3::Y),
    };
    let (a, _) = render(&scene.draw, &ortho, &z, None).unwrap();
    let (b, _) = render(&scene.draw, &ortho, &bsp, None).unwrap();
    let differ = pixels_apart(&a, &b);
    assert!(differ <= 2, "orthographic: {differ} pixels differ");
}

#[test]
fn instances_outside_the_view_are_culled_and_change_nothing() {
    let mut scene = crate::demo::demo_scene().unwrap();
    let s = &mut scene.settings;
    (s.width, s.height, s.spp) = (160, 90, 1);
    let (want, stats) = render(&scene.draw, &scene.camera, &scene.settings, None).unwrap();
    assert_eq!(stats.culled_instances, 0);
    // Fifty copies of the first instance behind the camera, beyond its far plane, and off
    // to the sides.
    let eye = scene.camera.world_from_camera.transform_point3(Vec3::ZERO);
    let back = scene.camera.world_from_camera.transform_vector3(Vec3::Z);
    let side = scene.camera.world_from_camera.transform_vector3(Vec3::X);
    let first = scene.draw.instances[0].clone();
    for k in 0..50 {
        let mut copy = first.clone();
        let at = match k % 3 {
            0 => eye + back * (5.0 + k as f32),
            1 => eye - back * 1e6,
            _ => eye + side * (500.0 + 10.0 * k as f32),
        };
        copy.set_model(Mat4::from_translation(at));
        scene.draw.instances.push(copy);
    }
    let (got, stats) = render(&scene.draw, &scene.camera, &scene.settings, None).unwrap();
    assert_eq!(stats.culled_instances, 50);
    assert!(got.pixels == want.pixels, "culling changed the image");
}

/// A large mesh seen close up, most of its triangles outside the view.
const CLOSE_UP_SCENE: &str = r#"
[render]
width = 192
height = 108
normals = "phong"
[camera]
eye = [0.25, 0.35, 1.35]
target = [0.45, 0.05, 0.75]
yfov_deg = 40
znear = 0.01
zfar = 100
[[light]]
type = "directional"
direction = [0.5, -0.8, -0.6]
[[material]]
name = "tiles"
model = "blinn-phong"
texture = { builtin = "tiles", size = 256, squares = 16, sub = 8, filter = "trilinear" }
[[object]]
shape = "bumpy_sphere"
slices = 300
stacks = 151
material = "tiles"
"#;

#[test]
fn clusters_outside_the_view_are_culled_and_change_nothing() {
    let d = crate::io::scene::parse_scene(
        CLOSE_UP_SCENE,
        std::path::Path::new("close-up.toml"),
        std::path::Path::new("."),
        &Default::default(),
    )
    .unwrap();
    let clusters = d.draw.instances[0]
        .mesh
        .indices
        .len()
        .div_ceil(cull::CLUSTER);
    for visibility in [Visibility::Zbuffer, Visibility::Bsp] {
        let s = RenderSettings {
            visibility,
            ..d.settings.clone()
        };
        let (got, stats) = render(&d.draw, &d.camera, &s, None).unwrap();
        // Much of the sphere is outside the view, but not all of it.
        assert!(
            stats.culled_clusters > clusters / 3 && stats.culled_clusters < clusters,
            "{visibility:?}: {} of {clusters} clusters culled",
            stats.culled_clusters
        );
        let all = RenderSettings {
            frustum_culling: false,
            ..s.clone()
        };
        let (want, unculled) = render(&d.draw, &d.camera, &all, None).unwrap();
        assert_eq!(unculled.culled_clusters, 0);
        // Off-screen triangles inside the guard band reach the rasterizer (and give no
        // samples) when not culled.
        assert!(stats.rasterized <= unculled.rasterized);
        assert!(
            got.pixels.iter().any(|p| *p != got.pixels[0]),
            "an empty image"
        );
        if visibility == Visibility::Zbuffer {
            assert!(got.pixels == want.pixels, "culling changed the image");
        } else {
            // A BSP tree over fewer triangles cuts them at other places, so the pieces'
            // edges round differently.
            let differ = pixels_apart(&got, &want);
            assert!(differ <= 20, "bsp: culling changed {differ} pixels");
        }
    }
}
