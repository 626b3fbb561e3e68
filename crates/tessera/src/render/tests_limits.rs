//! Frames at the limits: many small instances, progress weighting, and colours that overflow.

use super::tests::{colour_mesh, origin_camera, settings};
use super::*;
use crate::math::{Mat4, Vec3, Vec4};
use crate::mesh::Mesh;
use crate::scene::{Instance, Material, ShadingModel};
use std::sync::Arc;

/// 70 000 instances of one triangle, most outside the view: their setup chunks (one an
/// instance, most empty) join up, so the frame is drawn rather than refused for running out
/// of chunk ids (65 536).
#[test]
fn many_small_instances_do_not_run_out_of_chunk_ids() {
    let mesh = Arc::new(Mesh {
        positions: vec![Vec3::ZERO, Vec3::X * 0.1, Vec3::Y * 0.1],
        indices: vec![[0, 1, 2]],
        ..Default::default()
    });
    let material = Arc::new(Material::default());
    let instances: Vec<Instance> = (0..70_000)
        .map(|k| {
            // 700 rows of 100 in the plane z = −5: a few in view.
            let (x, y) = ((k % 100) as f32 * 0.2 - 10.0, (k / 100) as f32 * 0.2 - 70.0);
            Instance::new(
                mesh.clone(),
                material.clone(),
                Mat4::from_translation(Vec3::new(x, y, -5.0)),
            )
        })
        .collect();
    let dl = DrawList {
        instances,
        ..Default::default()
    };
    let s = settings(64, 64, Interpolation::Perspective);
    for culling in [true, false] {
        let (frame, stats) = render(
            &dl,
            &origin_camera(None),
            &RenderSettings {
                frustum_culling: culling,
                ..s.clone()
            },
            None,
        )
        .unwrap();
        assert!(
            stats.rasterized > 0 && stats.rasterized < 70_000,
            "{}",
            stats.rasterized
        );
        assert!(frame.pixels.iter().any(|p| p.x >= 0.0), "nothing drawn");
    }
}

#[test]
fn progress_counts_the_work_of_each_tile_not_tiles() {
    // A dense sphere in one corner of a 256×256 frame: the tile holding it carries most of the
    // work, so progress jumps there instead of moving one tile's share per tile.
    let mut sphere = crate::mesh::generate::uv_sphere(0.3, 64, 32);
    sphere.normals = None;
    let dl = DrawList {
        instances: vec![Instance::new(
            Arc::new(sphere),
            Arc::new(Material::default()),
            Mat4::from_translation(Vec3::new(-3.2, 3.2, -4.0)),
        )],
        ..Default::default()
    };
    let calls = std::sync::Mutex::new(Vec::new());
    let progress = |done: usize, total: usize| calls.lock().unwrap().push((done, total));
    let s = settings(256, 256, Interpolation::Perspective);
    render(&dl, &origin_camera(None), &s, Some(&progress)).unwrap();
    let mut calls = calls.into_inner().unwrap();
    calls.sort();
    let tiles = (256 / TILE as usize).pow(2);
    assert_eq!(calls.len(), tiles);
    let total = calls[0].1;
    assert!(calls.iter().all(|c| c.1 == total));
    assert_eq!(calls.last().unwrap().0, total);
    // Empty tiles weigh a thirty-second of their samples; the sphere's tile outweighs all
    // the empty ones together.
    let steps: Vec<usize> = std::iter::once(calls[0].0)
        .chain(calls.windows(2).map(|w| w[1].0 - w[0].0))
        .collect();
    let empty = (TILE * TILE) as usize / 32 + 1;
    assert!(
        steps.iter().filter(|&&w| w == empty).count() >= tiles - 4,
        "{steps:?}"
    );
    let big = *steps.iter().max().unwrap();
    assert!(big * 2 > total, "{big} of {total}");
}

#[test]
fn colours_that_overflow_in_shading_leave_finite_pixels() {
    // Finite inputs whose product overflows f32: the pixel guard clamps what comes out.
    let mut dl = colour_mesh(
        vec![
            Vec3::new(-1.0, -1.0, -2.0),
            Vec3::new(1.0, -1.0, -2.0),
            Vec3::new(0.0, 1.0, -2.0),
        ],
        vec![[0, 1, 2]],
    );
    let mut mat = (*dl.instances[0].material).clone();
    mat.model = ShadingModel::Lambert;
    mat.base_color = Vec4::new(3e38, 3e38, 3e38, 1.0);
    dl.instances[0].material = Arc::new(mat);
    dl.instances[0].mesh = Arc::new(Mesh {
        colors: None,
        ..(*dl.instances[0].mesh).clone()
    });
    dl.lights = vec![crate::scene::Light {
        intensity: 3e38,
        direction: -Vec3::Z,
        ..Default::default()
    }];
    let (frame, stats) = render(
        &dl,
        &origin_camera(None),
        &settings(16, 16, Interpolation::Perspective),
        None,
    )
    .unwrap();
    assert!(stats.non_finite_pixels > 0);
    assert!(frame.pixels.iter().all(|p| p.is_finite()));
    assert!(frame.pixels.iter().any(|p| p.x == 65504.0));
}
