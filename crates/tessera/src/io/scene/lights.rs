//! The scene file's lights and environment, and the default lights.

use super::kinds::*;
use super::schema::*;
use crate::io::Limits;
use crate::math::{Mat3, Vec3};
use crate::scene::{Light, LightKind, PlacedCamera};
use crate::texture::Wrap;
use crate::{Error, Result};
use std::path::Path;

use super::materials::texture_binding;
use super::settings::shadow_settings;

pub(super) fn light(l: &LightSection, el: &str, name: &Path) -> Result<Light> {
    let color = Vec3::from_array(l.color.unwrap_or([1.0; 3]));
    let intensity = l.intensity.unwrap_or(1.0);
    let kind = match parse_mode::<LightType>(&l.kind, el, name)? {
        LightType::Directional => LightKind::Directional,
        LightType::Point => LightKind::Point,
        LightType::Spot => LightKind::Spot {
            inner: l.inner_cone_deg.unwrap_or(0.0).to_radians(),
            outer: l.outer_cone_deg.unwrap_or(45.0).to_radians(),
        },
    };
    let need_dir = !matches!(kind, LightKind::Point);
    let need_pos = !matches!(kind, LightKind::Directional);
    let direction = match l.direction {
        Some(d) => Vec3::from_array(d)
            .try_normalize()
            .ok_or_else(|| Error::invalid(name, el, "direction has zero length"))?,
        None if need_dir => {
            return Err(Error::invalid(
                name,
                el,
                "needs a 'direction' (the way the light travels)",
            ))
        }
        None => -Vec3::Z,
    };
    let position = match l.position {
        Some(p) => Vec3::from_array(p),
        None if need_pos => return Err(Error::invalid(name, el, "needs a 'position'")),
        None => Vec3::ZERO,
    };
    Ok(Light {
        name: String::new(),
        kind,
        color,
        intensity,
        position,
        direction,
        range: l.range,
        shadow: shadow_settings(l.shadow.as_ref(), el, name)?,
    })
}

/// An environment from the command line: a latitude–longitude image file (PNG/JPEG decoded
/// from sRGB, HDR/EXR linear) or `sky` for the built-in sky, trilinear-filtered.
pub fn environment_from_image(
    spec: &str,
    intensity: f32,
    limits: &Limits,
    warnings: &mut Vec<String>,
) -> Result<crate::texture::Environment> {
    let image = if spec == "sky" {
        TextureSection {
            builtin: Some("sky".into()),
            filter: Some("trilinear".into()),
            ..Default::default()
        }
    } else {
        TextureSection {
            file: Some(spec.into()),
            filter: Some("trilinear".into()),
            ..Default::default()
        }
    };
    let e = EnvironmentSection {
        image,
        intensity: Some(intensity),
        rotate_deg: None,
        background: None,
        diffuse: None,
        mirror_x: None,
    };
    environment(
        &e,
        Path::new("--environment"),
        Path::new("."),
        true,
        limits,
        warnings,
    )
}

/// An environment from its section (§11.4.5).
pub(super) fn environment(
    e: &EnvironmentSection,
    name: &Path,
    base: &Path,
    srgb: bool,
    limits: &Limits,
    warnings: &mut Vec<String>,
) -> Result<crate::texture::Environment> {
    use crate::scene::material::TextureImage;
    use crate::texture::{EnvImage, Environment};
    let el = "environment";
    let b = texture_binding(&e.image, el, name, base, srgb, limits, warnings)?;
    let mut sampler = b.sampler;
    let image = match b.texture {
        TextureImage::Flat(mip) => {
            // Around the horizon the map wraps; over the poles it does not.
            sampler.wrap_u = Wrap::Repeat;
            sampler.wrap_v = Wrap::ClampToEdge;
            EnvImage::LatLong(mip)
        }
        TextureImage::Cube(c) => EnvImage::Cube(c),
    };
    let intensity = e.intensity.unwrap_or(1.0);
    if !(intensity.is_finite() && intensity >= 0.0) {
        return Err(Error::invalid(
            name,
            el,
            "intensity must be a finite number ≥ 0",
        ));
    }
    // rotate_deg turns the environment about +Y: world → map is the inverse rotation.
    let mut rotation = Mat3::from_rotation_y(-e.rotate_deg.unwrap_or(0.0).to_radians());
    // Cube images are read as three.js reads skyboxes, x flipped (see `mirror_x`).
    if e.mirror_x.unwrap_or(matches!(image, EnvImage::Cube(_))) {
        rotation = Mat3::from_diagonal(Vec3::new(-1.0, 1.0, 1.0)) * rotation;
    }
    let mut env = Environment::new(image, sampler, rotation, intensity);
    env.background = e.background.unwrap_or(true);
    env.diffuse = e.diffuse.unwrap_or(true);
    Ok(env)
}

/// A key light from above-left of the camera and a dim fill from the right.
pub fn default_lights(camera: &PlacedCamera) -> Vec<Light> {
    let m = &camera.world_from_camera;
    let right = m.transform_vector3(Vec3::X).normalize_or(Vec3::X);
    let up = m.transform_vector3(Vec3::Y).normalize_or(Vec3::Y);
    let back = m.transform_vector3(Vec3::Z).normalize_or(Vec3::Z);
    let key = (-0.45 * right + 0.8 * up + 0.55 * back).normalize();
    let fill = (0.7 * right + 0.1 * up + 0.5 * back).normalize();
    vec![
        Light::directional(-key, Vec3::ONE, 0.9),
        Light::directional(-fill, Vec3::ONE, 0.25),
    ]
}
