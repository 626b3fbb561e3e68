//! Line drawing (§10.3.1) on shapes whose right answer is known.

use std::collections::HashMap;
use std::sync::Arc;
use tessera::math::{Mat4, Vec3, Vec4};
use tessera::mesh::adjacency::EdgeFaces;
use tessera::mesh::generate;
use tessera::raster::lines::{feature_edges, EdgeKind, LineSettings};
use tessera::render::{render, RenderSettings};
use tessera::scene::camera::look_at;
use tessera::scene::{Camera, DrawList, Instance, Material, PlacedCamera, ShadingModel};

fn white() -> Arc<Material> {
    Arc::new(Material {
        model: ShadingModel::Unlit,
        base_color: Vec4::ONE,
        ..Default::default()
    })
}

#[test]
fn cube_from_a_corner_draws_exactly_the_visible_feature_edges() {
    let cube = Arc::new(generate::cube(2.0));
    let inst = Instance::new(cube.clone(), white(), Mat4::IDENTITY);
    let eye = Vec3::new(4.0, 4.0, 4.0);
    // Classification: the 6 edges of the hexagonal outline are silhouettes; the 3 edges at the
    // near corner and the 3 at the far corner are 90° creases.
    let s = LineSettings {
        silhouettes: true,
        creases: true,
        ..Default::default()
    };
    let edges = feature_edges(&inst, &EdgeFaces::new(&cube), eye, None, &s);
    let count = |k| edges.iter().filter(|e| e.2 == k).count();
    assert_eq!(
        (count(EdgeKind::Silhouette), count(EdgeKind::Crease)),
        (6, 6)
    );
    // The same with an orthographic camera looking along the diagonal (e = direction to it).
    let ortho = feature_edges(
        &inst,
        &EdgeFaces::new(&cube),
        eye,
        Some(eye.normalize()),
        &s,
    );
    assert_eq!(
        ortho.iter().filter(|e| e.2 == EdgeKind::Silhouette).count(),
        6
    );
    // Seen straight along +z the four side faces are edge-on (e·n = 0, which counts), and every
    // cube edge borders one of them: all 12 are silhouettes, and so are the 4 side faces'
    // diagonals (both triangles edge-on: 0·0 ≤ 0); all 16 project onto the square's outline.
    let front = feature_edges(&inst, &EdgeFaces::new(&cube), eye, Some(Vec3::Z), &s);
    assert_eq!(
        front.iter().filter(|e| e.2 == EdgeKind::Silhouette).count(),
        16
    );

    // Render: white faces, black 2-pixel lines; the far corner's creases must not show.
    let (w, h) = (200u32, 200u32);
    let cam = PlacedCamera {
        camera: Camera::perspective(0.7, 0.1, Some(100.0)),
        world_from_camera: look_at(eye, Vec3::ZERO, Vec3::Y),
    };
    let dl = DrawList {
        instances: vec![inst],
        ..Default::default()
    };
    let settings = RenderSettings {
        width: w,
        height: h,
        spp: 4,
        background: Vec3::ONE,
        lines: LineSettings {
            width: 2.0,
            ..s.clone()
        },
        ..Default::default()
    };
    let (frame, _) = render(&dl, &cam, &settings, None).unwrap();
    let vp = cam.camera.projection_matrix(1.0) * cam.world_from_camera.inverse();
    let to_px = |p: Vec3| {
        let c = vp * p.extend(1.0);
        (
            (c.x / c.w + 1.0) * 0.5 * w as f32,
            (1.0 - c.y / c.w) * 0.5 * h as f32,
        )
    };
    for (a, b, kind) in &edges {
        let far_corner =
            (*a - Vec3::splat(-1.0)).length() < 1e-6 || (*b - Vec3::splat(-1.0)).length() < 1e-6;
        let mut dark = 0;
        let n = 20;
        for i in 0..n {
            let t = 0.2 + 0.6 * i as f32 / (n - 1) as f32;
            let (x, y) = to_px(*a + (*b - *a) * t);
            let c = frame.pixel(x as u32, y as u32);
            if c.max_element() < 0.35 {
                dark += 1;
            }
        }
        if *kind == EdgeKind::Crease && far_corner {
            assert_eq!(dark, 0, "hidden edge {a}–{b} drawn at {dark} of {n} points");
        } else {
            assert_eq!(
                dark, n,
                "visible {kind:?} edge {a}–{b} drawn at only {dark} of {n} points"
            );
        }
    }
}

#[test]
fn sphere_silhouette_is_one_closed_loop_and_has_no_creases() {
    let sphere = Arc::new(generate::uv_sphere(1.0, 96, 48));
    let inst = Instance::new(sphere.clone(), white(), Mat4::IDENTITY);
    let adj = EdgeFaces::new(&sphere);
    let s = LineSettings {
        silhouettes: true,
        creases: true,
        boundaries: true,
        crease_angle_deg: 30.0,
        ..Default::default()
    };
    for eye in [
        Vec3::new(0.0, 0.0, 5.0),
        Vec3::new(2.0, 3.0, -4.0),
        Vec3::new(0.0, 6.0, 0.01),
    ] {
        let edges = feature_edges(&inst, &adj, eye, None, &s);
        assert!(
            edges.iter().all(|e| e.2 == EdgeKind::Silhouette),
            "smooth edges drawn as creases or boundaries"
        );
        // Degree 2 at every vertex of the silhouette graph, and connected: one closed loop.
        let key = |p: Vec3| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
        let mut adjv: HashMap<[u32; 3], Vec<[u32; 3]>> = HashMap::new();
        for (a, b, _) in &edges {
            adjv.entry(key(*a)).or_default().push(key(*b));
            adjv.entry(key(*b)).or_default().push(key(*a));
        }
        assert!(!adjv.is_empty());
        assert!(
            adjv.values().all(|n| n.len() == 2),
            "a silhouette vertex without exactly two silhouette edges (eye {eye})"
        );
        let start = *adjv.keys().next().unwrap();
        let mut seen = std::collections::HashSet::from([start]);
        let mut stack = vec![start];
        while let Some(v) = stack.pop() {
            for n in &adjv[&v] {
                if seen.insert(*n) {
                    stack.push(*n);
                }
            }
        }
        assert_eq!(
            seen.len(),
            adjv.len(),
            "the silhouette splits into several loops (eye {eye})"
        );
    }
}
