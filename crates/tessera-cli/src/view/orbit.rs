//! The viewer's camera: an orbit about a target point, driven by the mouse as model viewers
//! drive theirs (left drag turns, right or middle drag pans, the wheel zooms).
//!
//! The orbit is the one `tessera render --azimuth --elevation --distance` takes: the eye lies
//! at `target + distance · back`, `back = cos e (cos a · front + sin a · right) + sin e · up`
//! for the up axis's `front` and `right = up × front`, so a view found in the window is the
//! same view on the command line.

use tessera::io::scene::UpAxis;
use tessera::math::{Aabb, Mat4, Vec3};
use tessera::scene::camera::look_at;
use tessera::scene::{Camera, PlacedCamera, Projection};

/// Elevation stays this far (radians) from the poles, where the view direction would be the
/// up vector and the screen's orientation undefined.
const POLE_MARGIN: f32 = 1e-3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Orbit {
    pub target: Vec3,
    pub distance: f32,
    /// About the up axis from the front, positive toward the right (radians).
    pub azimuth: f32,
    /// Above the horizon (radians), inside ±(π/2 − POLE_MARGIN).
    pub elevation: f32,
    /// Vertical field of view (radians).
    pub yfov: f32,
    pub up_axis: UpAxis,
    /// The scene's bounding sphere, for the near and far planes.
    pub center: Vec3,
    pub radius: f32,
}

impl Orbit {
    /// The orbit that sees what `camera` sees, turning about the point of its view axis
    /// nearest the centre of `bounds` (at least a tenth of the scene's size in front of it).
    pub fn from_camera(camera: &PlacedCamera, bounds: Aabb, up_axis: UpAxis) -> Orbit {
        let (center, radius) = sphere(bounds);
        let m = camera.world_from_camera;
        let eye = m.transform_point3(Vec3::ZERO);
        let forward = (-m.z_axis.truncate()).normalize_or(Vec3::NEG_Z);
        let along = (center - eye).dot(forward).max(0.1 * radius);
        let target = eye + forward * along;
        let yfov = match camera.camera.projection {
            Projection::Perspective { yfov, .. } => yfov,
            Projection::Intrinsics { fy, height, .. } => 2.0 * (height / (2.0 * fy)).atan(),
            Projection::Orthographic { .. } => 40f32.to_radians(),
        };
        let back = -forward;
        let (u, f) = (up_axis.up(), up_axis.front());
        let r = u.cross(f);
        let limit = std::f32::consts::FRAC_PI_2 - POLE_MARGIN;
        Orbit {
            target,
            distance: along,
            azimuth: back.dot(r).atan2(back.dot(f)),
            elevation: back.dot(u).clamp(-1.0, 1.0).asin().clamp(-limit, limit),
            yfov,
            up_axis,
            center,
            radius,
        }
    }

    /// The unit vector from the target toward the eye.
    pub fn back(&self) -> Vec3 {
        let (u, f) = (self.up_axis.up(), self.up_axis.front());
        let r = u.cross(f);
        let (a, e) = (self.azimuth, self.elevation);
        (e.cos() * (a.cos() * f + a.sin() * r) + e.sin() * u).normalize()
    }

    pub fn eye(&self) -> Vec3 {
        self.target + self.back() * self.distance
    }

    /// The camera, with near and far planes around the scene's bounding sphere as seen from
    /// the eye (a near plane a ten-thousandth of the distance from inside it).
    pub fn camera(&self) -> PlacedCamera {
        let eye = self.eye();
        let to_center = (self.center - eye).length();
        let near = ((to_center - self.radius) * 0.9).max(self.distance * 1e-4);
        let far = (to_center + self.radius) * 1.1;
        PlacedCamera {
            camera: Camera::perspective(self.yfov, near, Some(far.max(near * 2.0))),
            world_from_camera: look_at(eye, self.target, self.up_axis.up()),
        }
    }

    /// Turns by a drag of (dx, dy) pixels in a window `height` pixels tall: a drag across
    /// the window's height turns half a turn. Dragging right turns the model right (the eye
    /// goes left); dragging down tips it toward the viewer (the eye goes up).
    pub fn turn(&mut self, dx: f32, dy: f32, height: f32) {
        let k = std::f32::consts::PI / height.max(1.0);
        let limit = std::f32::consts::FRAC_PI_2 - POLE_MARGIN;
        self.azimuth = wrap(self.azimuth - dx * k);
        self.elevation = (self.elevation + dy * k).clamp(-limit, limit);
    }

    /// Moves the target (and the eye with it) so that the point under the cursor follows a
    /// drag of (dx, dy) pixels, at the target's depth.
    pub fn pan(&mut self, dx: f32, dy: f32, height: f32) {
        let per_pixel = 2.0 * self.distance * (self.yfov / 2.0).tan() / height.max(1.0);
        let m: Mat4 = self.camera().world_from_camera;
        let right = m.x_axis.truncate();
        let up = m.y_axis.truncate();
        self.target += (-dx * right + dy * up) * per_pixel;
    }

    /// Moves the eye toward the target by 10 % per wheel step (away for negative steps).
    pub fn zoom(&mut self, steps: f32) {
        let d = self.distance * 0.9f32.powf(steps);
        self.distance = d.clamp(self.radius * 1e-4, self.radius * 1e4);
    }

    /// The orbit's view as `tessera render` options.
    pub fn as_options(&self) -> String {
        let t = self.target;
        format!(
            "--target {:.6},{:.6},{:.6} --azimuth {:.4} --elevation {:.4} --distance {:.6} --yfov {:.4} --up-axis {}",
            t.x,
            t.y,
            t.z,
            self.azimuth.to_degrees(),
            self.elevation.to_degrees(),
            self.distance,
            self.yfov.to_degrees(),
            self.up_axis
        )
    }
}

/// The bounding box's centre and half diagonal (the unit sphere for an empty scene).
pub(crate) fn sphere(b: Aabb) -> (Vec3, f32) {
    if b.is_empty() || !(b.min.is_finite() && b.max.is_finite()) {
        return (Vec3::ZERO, 1.0);
    }
    let r = 0.5 * (b.max - b.min).length();
    (0.5 * (b.min + b.max), if r > 0.0 { r } else { 1.0 })
}

/// An angle in (−π, π].
fn wrap(a: f32) -> f32 {
    let t = std::f32::consts::TAU;
    let w = a - t * (a / t).round();
    if w <= -std::f32::consts::PI {
        w + t
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tessera::io::scene::{frame_camera, CameraControls};
    use tessera::scene::DrawList;

    fn unit_box() -> Aabb {
        Aabb {
            min: Vec3::splat(-1.0),
            max: Vec3::splat(1.0),
        }
    }

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-4 * (1.0 + b.length())
    }

    #[test]
    fn the_orbit_is_the_command_lines() {
        // The same angles and distance give the same eye as `render --azimuth … --distance`.
        let controls = CameraControls {
            target: Some(Vec3::ZERO),
            azimuth_deg: Some(40.0),
            elevation_deg: Some(25.0),
            distance: Some(5.0),
            up_axis: Some(UpAxis::PosZ),
            ..Default::default()
        };
        let cam = frame_camera(&DrawList::default(), 1.0, &controls).unwrap();
        let o = Orbit::from_camera(&cam, unit_box(), UpAxis::PosZ);
        assert!(
            (o.azimuth.to_degrees() - 40.0).abs() < 1e-3,
            "{}",
            o.azimuth
        );
        assert!((o.elevation.to_degrees() - 25.0).abs() < 1e-3);
        assert!((o.distance - 5.0).abs() < 1e-4);
        let eye = cam.world_from_camera.transform_point3(Vec3::ZERO);
        assert!(close(o.eye(), eye), "{} vs {eye}", o.eye());
        let m = o.camera().world_from_camera;
        assert!(close(
            m.z_axis.truncate(),
            cam.world_from_camera.z_axis.truncate()
        ));
        assert!(close(
            m.y_axis.truncate(),
            cam.world_from_camera.y_axis.truncate()
        ));
    }

    #[test]
    fn turning_panning_and_zooming() {
        let cam = frame_camera(&DrawList::default(), 1.0, &CameraControls::default()).unwrap();
        let mut o = Orbit::from_camera(&cam, unit_box(), UpAxis::PosY);
        o.target = Vec3::ZERO;
        let (a0, e0, d0) = (o.azimuth, o.elevation, o.distance);
        // A drag across the window's height is half a turn; the poles are never reached.
        o.turn(100.0, 0.0, 100.0);
        assert!((wrap(o.azimuth - a0).abs() - std::f32::consts::PI).abs() < 1e-4);
        o.turn(0.0, 1e6, 100.0);
        assert!(o.elevation < std::f32::consts::FRAC_PI_2 && o.elevation > e0);
        assert!(o.camera().world_from_camera.is_finite());
        // Panning moves the target across the view, not along it, by the pixel's size.
        let before = o.target;
        let back = o.back();
        o.pan(10.0, 0.0, 100.0);
        let moved = o.target - before;
        assert!(moved.dot(back).abs() < 1e-5);
        let expected = 10.0 * 2.0 * o.distance * (o.yfov / 2.0).tan() / 100.0;
        assert!((moved.length() - expected).abs() < 1e-4 * expected);
        // Ten steps in and ten out come back.
        o.zoom(10.0);
        assert!((o.distance - d0 * 0.9f32.powi(10)).abs() < 1e-4 * d0);
        o.zoom(-10.0);
        assert!((o.distance - d0).abs() < 1e-4 * d0);
    }

    #[test]
    fn near_and_far_hold_the_scene() {
        let cam = frame_camera(&DrawList::default(), 1.0, &CameraControls::default()).unwrap();
        let o = Orbit::from_camera(&cam, unit_box(), UpAxis::PosY);
        let Projection::Perspective { znear, zfar, .. } = o.camera().camera.projection else {
            panic!("perspective expected");
        };
        let to_center = (o.center - o.eye()).length();
        assert!(znear > 0.0 && znear < to_center - o.radius);
        assert!(zfar.unwrap() > to_center + o.radius);
    }
}
