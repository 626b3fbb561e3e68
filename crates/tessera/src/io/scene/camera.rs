//! The scene file's camera, and the automatic camera that frames a scene.

use super::kinds::*;
use super::schema::*;
use crate::math::Vec3;
use crate::scene::camera::look_at;
use crate::scene::{Camera, DrawList, PlacedCamera, Projection};
use crate::{Error, Result};
use std::path::Path;

pub(super) fn camera(c: &CameraSection, draw: &DrawList, name: &Path) -> Result<PlacedCamera> {
    if let Some(i) = c.model {
        return draw.cameras.get(i).cloned().ok_or_else(|| {
            Error::invalid(
                name,
                "camera",
                format!(
                    "camera.model = {i}, but the models bring {} cameras",
                    draw.cameras.len()
                ),
            )
        });
    }
    let (Some(eye), Some(target)) = (c.eye, c.target) else {
        return Err(Error::invalid(
            name,
            "camera",
            "needs 'eye' and 'target' (or 'model')",
        ));
    };
    let eye = Vec3::from_array(eye);
    let target = Vec3::from_array(target);
    let up = Vec3::from_array(c.up.unwrap_or([0.0, 1.0, 0.0]));
    let fwd = target - eye;
    if fwd.length_squared() == 0.0 || fwd.cross(up).length_squared() < 1e-12 {
        return Err(Error::invalid(
            name,
            "camera",
            "eye equals target, or 'up' is parallel to the view direction",
        ));
    }
    let znear = c.znear.unwrap_or(0.1);
    let projection = match parse_mode::<ProjectionKind>(
        c.projection.as_deref().unwrap_or("perspective"),
        "camera",
        name,
    )? {
        ProjectionKind::Perspective => Projection::Perspective {
            yfov: c.yfov_deg.unwrap_or(45.0).to_radians(),
            aspect: c.aspect,
            znear,
            zfar: c.zfar,
        },
        ProjectionKind::Orthographic => {
            let ymag = c.ymag.unwrap_or(1.0);
            Projection::Orthographic {
                xmag: c.xmag.unwrap_or(ymag),
                ymag,
                znear,
                zfar: c.zfar.unwrap_or(1000.0),
            }
        }
    };
    let valid = match projection {
        Projection::Perspective {
            yfov, znear, zfar, ..
        } => {
            yfov > 0.0
                && yfov < std::f32::consts::PI
                && znear > 0.0
                && zfar.is_none_or(|f| f > znear)
        }
        Projection::Orthographic {
            xmag,
            ymag,
            znear,
            zfar,
        } => xmag > 0.0 && ymag > 0.0 && zfar > znear,
    };
    if !valid {
        return Err(Error::invalid(
            name,
            "camera",
            "needs 0 < yfov < 180°, 0 < znear < zfar (and positive xmag, ymag)",
        ));
    }
    Ok(PlacedCamera {
        camera: Camera {
            name: "scene file".into(),
            projection,
        },
        world_from_camera: look_at(eye, target, up),
    })
}

/// A camera that frames everything drawn, seen from the front, right and above: 40° vertical
/// field of view, aimed at the centre of the bounding box, backed off until every vertex lies
/// inside the view (with a 5% margin) for the image's aspect ratio.
pub fn auto_camera(draw: &DrawList, aspect: f32) -> PlacedCamera {
    let b = draw.bounds();
    let ok = !b.is_empty() && b.min.is_finite() && b.max.is_finite();
    let (center, radius) = if ok {
        (b.center(), b.radius().max(1e-6))
    } else {
        (Vec3::ZERO, 1.0)
    };
    let yfov = 40f32.to_radians();
    let tan_v = (yfov / 2.0).tan() / 1.05;
    let tan_h = tan_v * aspect;
    let back = Vec3::new(0.55, 0.45, 1.0).normalize();
    let right = Vec3::Y.cross(back).normalize();
    let up = back.cross(right);
    // A vertex at offset q from the centre is in view from distance d along `back` when
    // |q·right| ≤ (d − q·back)·tan_h and |q·up| ≤ (d − q·back)·tan_v.
    let mut dist = 0.0f32;
    // The extent of the vertices along `back`, for the near and far planes.
    let (mut zmin, mut zmax) = (f32::INFINITY, f32::NEG_INFINITY);
    let mut visit = |p: Vec3| {
        let q = p - center;
        if !q.is_finite() {
            return;
        }
        let z = q.dot(back);
        dist = dist
            .max(z + q.dot(right).abs() / tan_h)
            .max(z + q.dot(up).abs() / tan_v);
        zmin = zmin.min(z);
        zmax = zmax.max(z);
    };
    draw.visit_framing_points(&mut visit);
    for &(a, b, _) in &draw.lines {
        visit(a);
        visit(b);
    }
    if dist.is_nan() || dist <= 0.0 || !dist.is_finite() || zmin > zmax {
        dist = radius / (yfov / 2.0).sin();
        (zmin, zmax) = (-radius, radius);
    }
    let eye = center + back * dist;
    PlacedCamera {
        camera: Camera {
            name: "auto".into(),
            projection: Projection::Perspective {
                yfov,
                aspect: None,
                znear: ((dist - zmax) * 0.9).max(dist * 1e-4),
                zfar: Some((dist - zmin) * 1.1),
            },
        },
        world_from_camera: look_at(eye, center, Vec3::Y),
    }
}
