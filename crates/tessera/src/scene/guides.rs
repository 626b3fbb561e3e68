//! Guides drawn with a model, as viewers draw them: a ground grid under it and the world's
//! axes. Both are line segments ([`DrawList::lines`]), drawn by the rasterizer's line
//! renderer, depth-tested against the surfaces.

use crate::math::{Color, Vec3};
use crate::scene::{DrawList, PlacedCamera, Projection};

/// The grid's colour and its axis lines' colours (X red, Y green, Z blue, as every viewer
/// colours them), linear.
const GRID: Color = Vec3::new(0.25, 0.25, 0.25);
const AXES: [Color; 3] = [
    Vec3::new(0.9, 0.1, 0.1),
    Vec3::new(0.1, 0.8, 0.1),
    Vec3::new(0.15, 0.3, 1.0),
];

/// A square grid on the plane perpendicular to `up` through the lowest point of what `draw`
/// holds, centred under it and half as wide again; its spacing is 1, 2 or 5 times a power of
/// ten, the largest that gives at least ten cells across, so the lines fall on round
/// coordinates.
pub fn ground_grid(draw: &DrawList, up: Vec3) -> Vec<(Vec3, Vec3, Color)> {
    let b = draw.bounds();
    if b.is_empty() || !b.min.is_finite() || !b.max.is_finite() {
        return Vec::new();
    }
    let up = up.normalize_or(Vec3::Y);
    let u = up.any_orthonormal_vector();
    let v = up.cross(u);
    // The box's corners: the lowest height along up and the extent across it.
    let corners = (0..8).map(|k| {
        Vec3::new(
            if k & 1 == 0 { b.min.x } else { b.max.x },
            if k & 2 == 0 { b.min.y } else { b.max.y },
            if k & 4 == 0 { b.min.z } else { b.max.z },
        )
    });
    let (mut low, mut half) = (f32::INFINITY, 0.0f32);
    let c = b.center();
    for p in corners {
        low = low.min(p.dot(up));
        half = half.max((p - c).dot(u).abs()).max((p - c).dot(v).abs());
    }
    let half = (half * 1.5).max(1e-6);
    // The largest of 1, 2, 5 × 10^k that gives at least ten cells across.
    let decade = 10f32.powf((2.0 * half / 10.0).log10().floor());
    let step = [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * decade)
        .find(|&s| 2.0 * half / s >= 10.0)
        .unwrap_or(decade);
    let n = (half / step).ceil() as i32;
    // The grid's centre on round coordinates, in the plane.
    let origin =
        up * low + u * ((c.dot(u) / step).round() * step) + v * ((c.dot(v) / step).round() * step);
    let extent = n as f32 * step;
    let mut lines = Vec::with_capacity(2 * (2 * n as usize + 1));
    for i in -n..=n {
        let t = i as f32 * step;
        lines.push((
            origin + u * t - v * extent,
            origin + u * t + v * extent,
            GRID,
        ));
        lines.push((
            origin + v * t - u * extent,
            origin + v * t + u * extent,
            GRID,
        ));
    }
    lines
}

/// The world's axes from the origin, each `length` long.
pub fn axes(length: f32) -> Vec<(Vec3, Vec3, Color)> {
    [Vec3::X, Vec3::Y, Vec3::Z]
        .into_iter()
        .zip(AXES)
        .map(|(d, c)| (Vec3::ZERO, d * length, c))
        .collect()
}

/// Widens a perspective camera's near and far planes to take in `points` too (guides added
/// after the camera was fitted to the model).
pub fn fit_depth_range(camera: &mut PlacedCamera, points: impl Iterator<Item = Vec3>) {
    let eye = camera.world_from_camera.transform_point3(Vec3::ZERO);
    let forward = camera
        .world_from_camera
        .transform_vector3(-Vec3::Z)
        .normalize_or(-Vec3::Z);
    let (mut near, mut far) = (f32::INFINITY, 0.0f32);
    for p in points {
        let z = (p - eye).dot(forward);
        if z > 0.0 && z.is_finite() {
            near = near.min(z);
            far = far.max(z);
        }
    }
    if let Projection::Perspective { znear, zfar, .. } = &mut camera.camera.projection {
        if let Some(f) = zfar {
            *f = f.max(far * 1.1);
        }
        if near.is_finite() {
            // Not closer than a ten-thousandth of the far plane, for depth precision.
            let floor = zfar.unwrap_or(far) * 1e-4;
            *znear = znear.min(near * 0.9).max(floor.min(*znear));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Mat4;
    use crate::scene::{Instance, Material};
    use std::sync::Arc;

    #[test]
    fn the_grid_lies_under_the_model_on_round_lines() {
        let mesh = Arc::new(crate::mesh::generate::cube(2.0));
        let dl = DrawList {
            instances: vec![Instance::new(
                mesh,
                Arc::new(Material::default()),
                Mat4::from_translation(Vec3::new(0.3, 5.0, 0.0)),
            )],
            ..Default::default()
        };
        let g = ground_grid(&dl, Vec3::Y);
        assert!(!g.is_empty());
        // The cube spans y ∈ [4, 6]: the grid is at y = 4.
        assert!(g
            .iter()
            .all(|(a, b, _)| (a.y - 4.0).abs() < 1e-5 && (b.y - 4.0).abs() < 1e-5));
        // Spacing: a 2-unit cube, 3 wide with the margin, gives 0.2 (at least ten cells).
        let xs: Vec<f32> = g
            .iter()
            .filter(|(a, b, _)| (a.x - b.x).abs() < 1e-6)
            .map(|(a, _, _)| a.x)
            .collect();
        let mut d: Vec<f32> = xs
            .windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .filter(|d| *d > 1e-6)
            .collect();
        d.sort_by(f32::total_cmp);
        assert!((d[0] - 0.2).abs() < 1e-4, "{:?}", &d[..3]);
    }
}
