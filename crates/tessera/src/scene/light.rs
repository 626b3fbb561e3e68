//! Punctual lights (glTF `KHR_lights_punctual`): directional, point and spot. A light's
//! evaluation gives the text's l (unit vector toward the light) and c_l (its colour at the
//! point) for the shading models of §10.2.

use crate::math::{Color, Mat4, Vec3};
use crate::{Error, Result};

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
    pub shadow: Option<ShadowSettings>,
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
    /// zero at `range` as KHR_lights_punctual gives it; spot lights fade between the cone angles with a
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
                    // KHR_lights_punctual's window: max(min(1 − (d/range)⁴, 1), 0).
                    let x = (dist2 / (r * r)).powi(2);
                    att *= (1.0 - x).clamp(0.0, 1.0);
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

/// How the 0/1 shadow tests around the projected point are averaged (percentage-closer
/// filtering).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pcf {
    /// k×k taps at whole-texel offsets around the nearest texel (k odd; 1 is a single test).
    Box(u32),
    /// `taps` points of a fixed Poisson-disk pattern (minimum spacing, deterministic) scaled to
    /// `radius` texels.
    Poisson { taps: u32, radius: f32 },
}

/// Which region a directional light's orthographic map covers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShadowFit {
    /// The bounding sphere of everything drawn (stable as the camera moves; the default).
    Scene,
    /// The part of the scene's bounding box inside the camera's view frustum (sharper when the
    /// camera sees only part of a large scene).
    View,
    /// A square of half-side `half_extent` around `center`, seen from `center + l·distance`
    /// (l toward the light) with depth range [near, far]: the peer's convention.
    Explicit {
        center: Vec3,
        half_extent: f32,
        distance: f32,
        near: f32,
        far: f32,
    },
}

/// A light's shadow-map set-up.
///
/// # Example
///
/// A directional light with a 1024² shadow map and 5×5 percentage-closer filtering, given to
/// every light that has none of its own (`RenderSettings::shadows`, or the scene's `shadows`).
///
/// ```
/// use tessera::scene::light::{Pcf, ShadowSettings};
///
/// let mut s = ShadowSettings { resolution: 1024, pcf: Pcf::Box(5), ..Default::default() };
/// assert!(s.validate().is_ok());
/// s.pcf = Pcf::Box(4); // an even kernel has no centre texel
/// assert!(s.validate().is_err());
/// let settings = tessera::render::RenderSettings { shadows: Some(ShadowSettings::default()), ..Default::default() };
/// assert_eq!(settings.shadows.map(|s| s.resolution), Some(2048));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowSettings {
    /// Texels on a side (per cube face for point lights).
    pub resolution: u32,
    /// Constant part of ε in world units; None: one shadow texel's world size at the point.
    pub bias: Option<f32>,
    /// Slope-scaled part of ε, in shadow texels per unit of tan θ.
    pub slope_bias: f32,
    pub pcf: Pcf,
    pub fit: ShadowFit,
}

impl Default for ShadowSettings {
    fn default() -> Self {
        ShadowSettings {
            resolution: 2048,
            bias: None,
            slope_bias: 1.0,
            pcf: Pcf::Box(3),
            fit: ShadowFit::Scene,
        }
    }
}

/// The largest shadow map side accepted (per face).
pub const MAX_SHADOW_RESOLUTION: u32 = 16384;

impl ShadowSettings {
    pub fn validate(&self) -> Result<()> {
        if self.resolution == 0 || self.resolution > MAX_SHADOW_RESOLUTION {
            return Err(Error::Parameter(format!(
                "shadow map resolution must be in 1..={MAX_SHADOW_RESOLUTION}, got {}",
                self.resolution
            )));
        }
        match self.pcf {
            Pcf::Box(k) if k == 0 || k % 2 == 0 || k > 33 => {
                return Err(Error::Parameter(format!(
                    "PCF kernel size must be odd and at most 33, got {k}"
                )))
            }
            Pcf::Poisson { taps, radius }
                if taps == 0 || taps > 64 || !(radius.is_finite() && radius >= 0.0) =>
            {
                return Err(Error::Parameter(format!(
                    "Poisson PCF needs 1..=64 taps and a radius ≥ 0, got {taps} taps, radius {radius}"
                )))
            }
            _ => {}
        }
        if !self.slope_bias.is_finite() || self.bias.is_some_and(|b| !b.is_finite()) {
            return Err(Error::Parameter("shadow bias must be finite".into()));
        }
        Ok(())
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
