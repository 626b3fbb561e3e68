//! Punctual lights (glTF `KHR_lights_punctual`): directional, point and spot. A light's
//! evaluation gives the text's l (unit vector toward the light) and c_l (its colour at the
//! point) for the shading models of §10.2.

use crate::math::{Color, Mat4, Vec3};

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    Directional,
    Point,
    /// Cone angles in radians from the axis; full intensity inside `inner`, none past `outer`.
    Spot {
        inner: f32,
        outer: f32,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    pub name: String,
    pub kind: LightKind,
    /// Linear RGB.
    pub color: Color,
    /// Scales the colour: c_l = color · intensity (point and spot: divided by distance²).
    pub intensity: f32,
    /// World position (point, spot).
    pub position: Vec3,
    /// The direction the light travels (directional, spot), unit length. glTF lights point
    /// down their node's −Z.
    pub direction: Vec3,
    /// Distance past which a point or spot light has no effect (None: unlimited).
    pub range: Option<f32>,
    /// Shadow-map set-up (§11.4.4); None: the light casts no shadows (unless the frame asks
    /// for them on every light).
    pub shadow: Option<crate::render::shadow::ShadowSettings>,
}

impl Default for Light {
    fn default() -> Self {
        Light {
            name: String::new(),
            kind: LightKind::Directional,
            color: Vec3::ONE,
            intensity: 1.0,
            position: Vec3::ZERO,
            direction: -Vec3::Z,
            range: None,
            shadow: None,
        }
    }
}

impl Light {
    /// A directional light shining along `direction`.
    pub fn directional(direction: Vec3, color: Color, intensity: f32) -> Self {
        Light {
            direction: direction.try_normalize().unwrap_or(-Vec3::Y),
            color,
            intensity,
            ..Default::default()
        }
    }

    /// A point light at `position`.
    pub fn point(position: Vec3, color: Color, intensity: f32) -> Self {
        Light {
            kind: LightKind::Point,
            position,
            color,
            intensity,
            ..Default::default()
        }
    }

    /// The light placed by a node's world transform (position from the origin, direction from −Z).
    pub fn transformed(&self, world: &Mat4) -> Light {
        let mut l = self.clone();
        l.position = world.transform_point3(self.position);
        l.direction = world
            .transform_vector3(self.direction)
            .try_normalize()
            .unwrap_or(self.direction);
        l
    }

    /// At surface point `p`: (l, c_l), the unit vector toward the light and the light's colour
    /// there. Point and spot lights fall off with the inverse square of distance, windowed to
    /// zero at `range` as glTF recommends; spot lights fade between the cone angles with a
    /// squared linear ramp in cos θ, as in the glTF reference implementation.
    #[inline]
    pub fn at(&self, p: Vec3) -> (Vec3, Color) {
        match self.kind {
            LightKind::Directional => (-self.direction, self.color * self.intensity),
            LightKind::Point | LightKind::Spot { .. } => {
                let d = self.position - p;
                let dist2 = d.length_squared().max(1e-12);
                let l = d / dist2.sqrt();
                let mut att = 1.0 / dist2;
                if let Some(r) = self.range {
                    let x = (dist2 / (r * r)).powi(2);
                    att *= (1.0 - x).clamp(0.0, 1.0).powi(2);
                }
                if let LightKind::Spot { inner, outer } = self.kind {
                    let cos_t = (-l).dot(self.direction);
                    let (ci, co) = (inner.cos(), outer.cos());
                    let t = ((cos_t - co) / (ci - co).max(1e-4)).clamp(0.0, 1.0);
                    att *= t * t;
                }
                (l, self.color * (self.intensity * att))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_light_inverse_square() {
        let l = Light::point(Vec3::new(0.0, 2.0, 0.0), Vec3::ONE, 8.0);
        let (dir, c) = l.at(Vec3::ZERO);
        assert!((dir - Vec3::Y).length() < 1e-6);
        assert!((c.x - 2.0).abs() < 1e-6);
    }

    #[test]
    fn spot_cone() {
        let l = Light {
            kind: LightKind::Spot {
                inner: 0.2,
                outer: 0.4,
            },
            position: Vec3::new(0.0, 1.0, 0.0),
            direction: -Vec3::Y,
            ..Default::default()
        };
        assert!((l.at(Vec3::ZERO).1.x - 1.0).abs() < 1e-6);
        // 0.6 rad off the axis: outside the outer cone.
        assert_eq!(l.at(Vec3::new(0.6f32.tan(), 0.0, 0.0)).1.x, 0.0);
    }

    #[test]
    fn directional_light_follows_node_rotation() {
        let l = Light::default().transformed(&Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2));
        // −Z rotated −90° about X points down (−Y); l points up, toward the light.
        let (dir, _) = l.at(Vec3::ZERO);
        assert!((dir - Vec3::Y).length() < 1e-6, "{dir}");
    }
}
