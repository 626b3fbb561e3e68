//! The scene file's camera, and the automatic camera that frames a scene.

use super::kinds::*;
use super::schema::*;
use crate::math::Vec3;
use crate::mode::modes;
use crate::scene::camera::look_at;
use crate::scene::{Camera, DrawList, PlacedCamera, Projection};
use crate::{Error, Result};
use std::path::Path;

/// The section's camera as orbit controls about its target, without an eye (an eye and
/// target given become the azimuth, elevation and distance that place the same eye): where a
/// turntable of the scene starts.
pub(super) fn controls(c: &CameraSection, name: &Path) -> Result<CameraControls> {
    let up_axis = parse_enum::<UpAxis>(&c.up_axis, "camera.up_axis", name)?;
    let mut k = CameraControls {
        eye: None,
        target: c.target.map(Vec3::from_array),
        up: c.up.map(Vec3::from_array),
        yfov_deg: c.yfov_deg,
        azimuth_deg: c.azimuth_deg,
        elevation_deg: c.elevation_deg,
        distance: c.distance,
        up_axis,
    };
    if let (Some(eye), Some(target)) = (c.eye, c.target) {
        let d = Vec3::from_array(eye) - Vec3::from_array(target);
        if d.length_squared() > 0.0 && d.is_finite() {
            let axis = up_axis.unwrap_or_default();
            let (u, f) = (axis.up(), axis.front());
            let b = d.normalize();
            k.azimuth_deg = Some(b.dot(u.cross(f)).atan2(b.dot(f)).to_degrees());
            k.elevation_deg = Some(b.dot(u).clamp(-1.0, 1.0).asin().to_degrees());
            k.distance = Some(d.length());
        }
    }
    Ok(k)
}

pub(super) fn camera(
    c: &CameraSection,
    draw: &DrawList,
    name: &Path,
    aspect: f32,
) -> Result<PlacedCamera> {
    let orbit = c.azimuth_deg.is_some()
        || c.elevation_deg.is_some()
        || c.distance.is_some()
        || c.up_axis.is_some();
    if c.model.is_none() && (orbit || c.eye.is_none() || c.target.is_none()) {
        // Framed automatically, with what the section gives.
        if c.projection
            .as_deref()
            .is_some_and(|p| !crate::mode::same(p, "perspective"))
        {
            return Err(Error::invalid(
                name,
                "camera",
                "an orthographic camera needs 'eye' and 'target' (and no orbit keys)",
            ));
        }
        let controls = CameraControls {
            eye: c.eye.map(Vec3::from_array),
            ..controls(c, name)?
        };
        return frame_camera(draw, aspect, &controls)
            .map_err(|e| Error::invalid(name, "camera", e));
    }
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
        // The scene file makes no intrinsics camera.
        Projection::Intrinsics { .. } => true,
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

modes! {
    /// Which world axis points up, for models authored other than glTF's +Y up (STL and many
    /// CAD files are +Z up). The automatic camera and the orbit controls turn about it.
    #[derive(Default)]
    pub enum UpAxis ("up axis") {
        PosX = "+x" | "x",
        NegX = "-x",
        #[default]
        PosY = "+y" | "y",
        NegY = "-y",
        PosZ = "+z" | "z",
        NegZ = "-z",
    }
}

impl UpAxis {
    /// The unit vector up.
    pub fn up(self) -> Vec3 {
        match self {
            UpAxis::PosX => Vec3::X,
            UpAxis::NegX => Vec3::NEG_X,
            UpAxis::PosY => Vec3::Y,
            UpAxis::NegY => Vec3::NEG_Y,
            UpAxis::PosZ => Vec3::Z,
            UpAxis::NegZ => Vec3::NEG_Z,
        }
    }

    /// The automatic camera's direction from the target toward the eye: in front, to the
    /// right and above.
    fn default_view(self) -> Vec3 {
        let (u, f) = (self.up(), self.front());
        (0.55 * u.cross(f) + 0.45 * u + f).normalize()
    }

    /// That direction's azimuth and elevation, in radians.
    fn default_angles(self) -> (f32, f32) {
        let (u, f, d) = (self.up(), self.front(), self.default_view());
        (d.dot(u.cross(f)).atan2(d.dot(f)), d.dot(u).asin())
    }

    /// The unit vector from the target toward a viewer in front of it, perpendicular to up:
    /// +Z for a Y-up or X-up world (glTF's front), −Y for a Z-up one (Blender's front view).
    pub fn front(self) -> Vec3 {
        match self {
            UpAxis::PosZ | UpAxis::NegZ => Vec3::NEG_Y,
            _ => Vec3::Z,
        }
    }
}

/// How a user places the camera on top of the automatic one, each part optional: an eye, a
/// target and an up vector, a vertical field of view, or an orbit about the target (azimuth
/// about the up axis from the front, positive toward the right; elevation above the horizon;
/// distance from the target). What is not given comes from the automatic camera: the target
/// is the centre of the bounds, the direction the default view's (azimuth 28.8°, elevation
/// 21.5°), the distance the one that frames everything.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CameraControls {
    pub eye: Option<Vec3>,
    pub target: Option<Vec3>,
    pub up: Option<Vec3>,
    pub yfov_deg: Option<f32>,
    pub azimuth_deg: Option<f32>,
    pub elevation_deg: Option<f32>,
    pub distance: Option<f32>,
    pub up_axis: Option<UpAxis>,
}

impl CameraControls {
    /// Whether any control places the camera (all but the field of view do).
    pub fn places(&self) -> bool {
        let c = self;
        c.eye.is_some()
            || c.target.is_some()
            || c.up.is_some()
            || c.azimuth_deg.is_some()
            || c.elevation_deg.is_some()
            || c.distance.is_some()
            || c.up_axis.is_some()
    }

    /// `camera` with the field of view replaced, if one is given (a perspective camera).
    pub fn with_fov(&self, mut camera: PlacedCamera) -> Result<PlacedCamera, String> {
        if let Some(deg) = self.yfov_deg {
            let y = check_fov(deg)?;
            if let Projection::Perspective { yfov, .. } = &mut camera.camera.projection {
                *yfov = y;
            } else {
                return Err("the field of view applies to a perspective camera, and this one is orthographic".into());
            }
        }
        Ok(camera)
    }
}

/// `n` views around the target for a turntable: the automatic camera with `controls`, its
/// azimuth stepped by 360°/n from the given one (or the default view's), all at one distance
/// (the given one, or the largest that any of the views needs to frame everything), so that
/// the model keeps its size from view to view.
pub fn turntable(
    draw: &DrawList,
    aspect: f32,
    controls: &CameraControls,
    n: u32,
) -> Result<Vec<PlacedCamera>, String> {
    if controls.eye.is_some() {
        return Err("a turntable orbits the target: give --azimuth, not --eye".into());
    }
    let axis = controls.up_axis.unwrap_or_default();
    let (az_default, el_default) = axis.default_angles();
    let az0 = controls.azimuth_deg.unwrap_or(az_default.to_degrees());
    let el = controls.elevation_deg.unwrap_or(el_default.to_degrees());
    let view = |k: u32, distance: Option<f32>| {
        let c = CameraControls {
            azimuth_deg: Some(az0 + 360.0 * k as f32 / n.max(1) as f32),
            elevation_deg: Some(el),
            distance,
            ..*controls
        };
        frame_camera(draw, aspect, &c)
    };
    let distance = match controls.distance {
        Some(d) => d,
        None => {
            let mut far = 0.0f32;
            for k in 0..n {
                let c = view(k, None)?;
                let eye = c.world_from_camera.transform_point3(Vec3::ZERO);
                let target = controls.target.unwrap_or_else(|| framing_sphere(draw).0);
                far = far.max((eye - target).length());
            }
            far
        }
    };
    (0..n).map(|k| view(k, Some(distance))).collect()
}

/// The centre and radius of the bounds (the origin and 1 for empty or non-finite ones).
fn framing_sphere(draw: &DrawList) -> (Vec3, f32) {
    let b = draw.bounds();
    if !b.is_empty() && b.min.is_finite() && b.max.is_finite() {
        (b.center(), b.radius().max(1e-6))
    } else {
        (Vec3::ZERO, 1.0)
    }
}

fn check_fov(deg: f32) -> Result<f32, String> {
    if deg > 0.0 && deg < 180.0 {
        Ok(deg.to_radians())
    } else {
        Err(format!(
            "the vertical field of view must lie between 0° and 180°, got {deg}°"
        ))
    }
}

fn finite(v: Vec3, what: &str) -> Result<Vec3, String> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{what} must be finite, got {v}"))
    }
}

/// A camera that frames everything drawn, seen from the front, right and above: 40° vertical
/// field of view, aimed at the centre of the bounding box, backed off until every vertex lies
/// inside the view (with a 5% margin) for the image's aspect ratio.
pub fn auto_camera(draw: &DrawList, aspect: f32) -> PlacedCamera {
    match frame_camera(draw, aspect, &CameraControls::default()) {
        Ok(c) => c,
        // The default controls place nothing that can fail; a camera at +Z all the same.
        Err(_) => PlacedCamera {
            camera: Camera::perspective(40f32.to_radians(), 0.1, None),
            world_from_camera: look_at(Vec3::Z * 5.0, Vec3::ZERO, Vec3::Y),
        },
    }
}

/// The automatic camera with `controls` applied (see [`CameraControls`]); the near and far
/// planes are fitted to what is drawn as seen from the resulting eye. Errors say which
/// control is wrong: an eye on the target, an up vector along the view, a field of view out
/// of range, a distance that is not positive.
pub fn frame_camera(
    draw: &DrawList,
    aspect: f32,
    controls: &CameraControls,
) -> Result<PlacedCamera, String> {
    let c = controls;
    let (center, radius) = framing_sphere(draw);
    let axis = c.up_axis.unwrap_or_default();
    let target = match c.target {
        Some(t) => finite(t, "the target")?,
        None => center,
    };
    let world_up = match c.up {
        Some(u) if finite(u, "the up vector")?.length_squared() > 0.0 => u.normalize(),
        Some(_) => return Err("the up vector must not be zero".into()),
        None => axis.up(),
    };
    let yfov = match c.yfov_deg {
        Some(d) => check_fov(d)?,
        None => 40f32.to_radians(),
    };
    let tan_v = (yfov / 2.0).tan() / 1.05;
    let tan_h = tan_v * aspect;
    // The direction from the target toward the eye.
    let back = match c.eye {
        Some(eye) => {
            let d = finite(eye, "the eye")? - target;
            if d.length_squared() == 0.0 {
                return Err("the eye is on the target".into());
            }
            d.normalize()
        }
        None => {
            let (u, f) = (axis.up(), axis.front());
            let r = u.cross(f);
            if c.azimuth_deg.is_none() && c.elevation_deg.is_none() {
                axis.default_view()
            } else {
                let (az_default, el_default) = axis.default_angles();
                let az = c.azimuth_deg.map_or(az_default, f32::to_radians);
                let el = c.elevation_deg.map_or(el_default, f32::to_radians);
                if !(az.is_finite() && el.is_finite()) {
                    return Err("the azimuth and elevation must be finite".into());
                }
                (el.cos() * (az.cos() * f + az.sin() * r) + el.sin() * u).normalize()
            }
        }
    };
    // Screen up: the world's up, or, looking straight along it (a top or bottom view, when
    // no up vector was given), the front direction.
    let up = if back.cross(world_up).length_squared() > 1e-10 {
        world_up
    } else if c.up.is_some() {
        return Err("the up vector is parallel to the view direction".into());
    } else if back.dot(world_up) > 0.0 {
        -axis.front()
    } else {
        axis.front()
    };
    let right = up.cross(back).normalize();
    let up_s = back.cross(right);
    // A vertex at offset q from the target is in view from distance d along `back` when
    // |q·right| ≤ (d − q·back)·tan_h and |q·up| ≤ (d − q·back)·tan_v.
    // The distance needed, and the extent of the vertices along `back` (for the near and
    // far planes): maxima and minima, the same whatever the order the points come in.
    let visit = |(dist, zmin, zmax): &mut (f32, f32, f32), p: Vec3| {
        let q = p - target;
        if !q.is_finite() {
            return;
        }
        let z = q.dot(back);
        *dist = dist
            .max(z + q.dot(right).abs() / tan_h)
            .max(z + q.dot(up_s).abs() / tan_v);
        *zmin = zmin.min(z);
        *zmax = zmax.max(z);
    };
    let mut fit =
        draw.fold_framing_points((0.0f32, f32::INFINITY, f32::NEG_INFINITY), visit, |a, b| {
            *a = (a.0.max(b.0), a.1.min(b.1), a.2.max(b.2))
        });
    for &(a, b, _) in &draw.lines {
        visit(&mut fit, a);
        visit(&mut fit, b);
    }
    let (mut dist, mut zmin, mut zmax) = fit;
    if dist.is_nan() || dist <= 0.0 || !dist.is_finite() || zmin > zmax {
        dist = radius / (yfov / 2.0).sin();
        (zmin, zmax) = (-radius, radius);
    }
    if let Some(eye) = c.eye {
        dist = (eye - target).length();
    } else if let Some(d) = c.distance {
        if !(d > 0.0 && d.is_finite()) {
            return Err(format!("the distance must be a positive number, got {d}"));
        }
        dist = d;
    }
    let eye = target + back * dist;
    // Near and far around what lies in front of the eye (everything behind it: a near
    // plane a ten-thousandth of the distance, and no far plane).
    let far = dist - zmin;
    let (znear, zfar) = if far > 0.0 {
        (((dist - zmax) * 0.9).max(dist * 1e-4), Some(far * 1.1))
    } else {
        (dist * 1e-4, None)
    };
    Ok(PlacedCamera {
        camera: Camera {
            name: "auto".into(),
            projection: Projection::Perspective {
                yfov,
                aspect: None,
                znear,
                zfar,
            },
        },
        world_from_camera: look_at(eye, target, up),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Mat4, Vec4};
    use crate::scene::{Instance, Material};
    use std::sync::Arc;

    /// A box from (−1, −2, −3) to (3, 2, 1) (centre (1, 0, −1)).
    fn scene() -> DrawList {
        let mesh = Arc::new(crate::mesh::generate::cube(2.0));
        let model = Mat4::from_translation(Vec3::new(1.0, 0.0, -1.0))
            * Mat4::from_scale(Vec3::new(2.0, 2.0, 2.0));
        DrawList {
            instances: vec![Instance::new(mesh, Arc::new(Material::default()), model)],
            ..Default::default()
        }
    }

    fn eye_of(c: &PlacedCamera) -> Vec3 {
        c.world_from_camera.transform_point3(Vec3::ZERO)
    }

    /// Every corner of the box lies inside the view volume.
    fn frames_everything(d: &DrawList, c: &PlacedCamera, aspect: f32) -> bool {
        let vp = c.camera.projection_matrix(aspect) * c.world_from_camera.inverse();
        d.fold_framing_points(
            true,
            |ok, p: Vec3| {
                let q: Vec4 = vp * p.extend(1.0);
                let n = q.truncate() / q.w;
                *ok &=
                    q.w > 0.0 && n.x.abs() <= 1.0 && n.y.abs() <= 1.0 && (0.0..=1.0).contains(&n.z);
            },
            |ok, o| *ok &= o,
        )
    }

    #[test]
    fn orbit_places_the_eye_on_the_asked_direction() {
        let d = scene();
        let target = Vec3::new(1.0, 0.0, -1.0);
        for (axis, az, el, want) in [
            (UpAxis::PosY, 90.0, 0.0, Vec3::X),
            (UpAxis::PosY, 0.0, 0.0, Vec3::Z),
            (
                UpAxis::PosY,
                180.0,
                45.0,
                Vec3::new(0.0, 1.0, -1.0).normalize(),
            ),
            (UpAxis::PosZ, 0.0, 0.0, Vec3::NEG_Y),
            (
                UpAxis::PosZ,
                90.0,
                30.0,
                Vec3::new(3f32.sqrt() / 2.0, 0.0, 0.5),
            ),
        ] {
            let controls = CameraControls {
                azimuth_deg: Some(az),
                elevation_deg: Some(el),
                up_axis: Some(axis),
                ..Default::default()
            };
            let c = frame_camera(&d, 1.5, &controls).unwrap();
            let dir = (eye_of(&c) - target).normalize();
            assert!((dir - want).length() < 1e-5, "{axis} {az} {el}: {dir}");
            assert!(frames_everything(&d, &c, 1.5), "{axis} {az} {el}");
            // Screen up is the up axis' side.
            let up = c.world_from_camera.transform_vector3(Vec3::Y);
            assert!(up.dot(axis.up()) > 0.0, "{axis} {az} {el}");
        }
    }

    #[test]
    fn default_controls_are_the_automatic_camera_and_frame_everything() {
        let d = scene();
        let auto = auto_camera(&d, 1.0);
        let framed = frame_camera(&d, 1.0, &CameraControls::default()).unwrap();
        assert_eq!(auto.world_from_camera, framed.world_from_camera);
        assert!(frames_everything(&d, &auto, 1.0));
        assert!(frames_everything(&d, &auto_camera(&d, 0.3), 0.3));
    }

    #[test]
    fn eye_target_distance_and_fov() {
        let d = scene();
        let c = frame_camera(
            &d,
            1.0,
            &CameraControls {
                eye: Some(Vec3::new(0.0, 5.0, 20.0)),
                target: Some(Vec3::new(0.0, 5.0, 0.0)),
                yfov_deg: Some(30.0),
                ..Default::default()
            },
        )
        .unwrap();
        assert!((eye_of(&c) - Vec3::new(0.0, 5.0, 20.0)).length() < 1e-5);
        let fwd = c.world_from_camera.transform_vector3(Vec3::NEG_Z);
        assert!((fwd - Vec3::NEG_Z).length() < 1e-6);
        assert!(
            matches!(c.camera.projection, Projection::Perspective { yfov, .. } if (yfov - 30f32.to_radians()).abs() < 1e-6)
        );
        let c = frame_camera(
            &d,
            1.0,
            &CameraControls {
                distance: Some(50.0),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(((eye_of(&c) - Vec3::new(1.0, 0.0, -1.0)).length() - 50.0).abs() < 1e-3);
        // Straight down, with no up vector given: the front is at the bottom of the image.
        let top = frame_camera(
            &d,
            1.0,
            &CameraControls {
                elevation_deg: Some(90.0),
                ..Default::default()
            },
        )
        .unwrap();
        let up = top.world_from_camera.transform_vector3(Vec3::Y);
        assert!((up - Vec3::NEG_Z).length() < 1e-5, "{up}");
        assert!(frames_everything(&d, &top, 1.0));
    }

    #[test]
    fn impossible_placements_are_errors() {
        let d = scene();
        let on_target = CameraControls {
            eye: Some(Vec3::ONE),
            target: Some(Vec3::ONE),
            ..Default::default()
        };
        assert!(frame_camera(&d, 1.0, &on_target)
            .unwrap_err()
            .contains("on the target"));
        let parallel = CameraControls {
            eye: Some(Vec3::new(0.0, 10.0, 0.0)),
            target: Some(Vec3::ZERO),
            up: Some(Vec3::Y),
            ..Default::default()
        };
        assert!(frame_camera(&d, 1.0, &parallel)
            .unwrap_err()
            .contains("parallel"));
        let fov = CameraControls {
            yfov_deg: Some(180.0),
            ..Default::default()
        };
        assert!(frame_camera(&d, 1.0, &fov).is_err());
        assert!(fov.with_fov(auto_camera(&d, 1.0)).is_err());
    }
}
