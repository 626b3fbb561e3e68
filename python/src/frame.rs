//! `render`: a scene to 8-bit sRGB bytes (exactly what `tessera render` writes to a PNG for
//! the same settings), linear float32, and output variables.

use crate::build::NativeScene;
use crate::{py_err, value_err};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use tessera::math::{Mat4, Vec3};
use tessera::raytrace::aov::Aov;
use tessera::render::RenderSettings;
use tessera::scene::{Camera, PlacedCamera, Projection};

/// A camera as the Python side describes it: its kind, its camera → world matrix (row-major)
/// and its numbers (perspective: yfov in radians, znear, zfar or +inf; orthographic: ymag,
/// znear, zfar; intrinsics: fx, fy, cx, cy, width, height, znear, zfar).
type CameraSpec = (String, [f32; 16], Vec<f32>);

fn camera(spec: &CameraSpec, width: u32, height: u32) -> PyResult<PlacedCamera> {
    let (kind, m, p) = spec;
    if !m.iter().chain(p.iter()).all(|x| !x.is_nan()) {
        return Err(value_err("camera: NaN in its values"));
    }
    let world_from_camera = Mat4::from_cols_array(m).transpose();
    let far = |z: f32| z.is_finite().then_some(z);
    let projection = match (kind.as_str(), p.as_slice()) {
        ("perspective", &[yfov, znear, zfar]) => {
            if !(yfov > 0.0 && yfov < std::f32::consts::PI && znear > 0.0 && zfar > znear) {
                return Err(value_err("camera: needs 0 < yfov < 180°, 0 < znear < zfar"));
            }
            Projection::Perspective {
                yfov,
                aspect: None,
                znear,
                zfar: far(zfar),
            }
        }
        ("orthographic", &[ymag, znear, zfar]) => {
            if !(ymag > 0.0 && zfar > znear && zfar.is_finite()) {
                return Err(value_err(
                    "camera: needs ymag > 0 and znear < zfar (finite)",
                ));
            }
            Projection::Orthographic {
                xmag: ymag,
                ymag,
                znear,
                zfar,
            }
        }
        ("intrinsics", &[fx, fy, cx, cy, w, h, znear, zfar]) => {
            if (w as u32, h as u32) != (width, height) {
                return Err(value_err(format!(
                    "camera: its intrinsics are for {w}×{h}, the render is {width}×{height}"
                )));
            }
            if !(fx > 0.0 && fy > 0.0 && znear > 0.0 && zfar > znear) {
                return Err(value_err("camera: needs fx, fy > 0 and 0 < znear < zfar"));
            }
            Projection::Intrinsics {
                fx,
                fy,
                cx,
                cy,
                width: w,
                height: h,
                znear,
                zfar: far(zfar),
            }
        }
        _ => return Err(value_err(format!("camera: unknown kind '{kind}'"))),
    };
    if !world_from_camera.is_finite() || world_from_camera.determinant().abs() < 1e-12 {
        return Err(value_err(
            "camera: its pose is not an invertible finite matrix",
        ));
    }
    Ok(PlacedCamera {
        camera: Camera {
            name: String::new(),
            projection,
        },
        world_from_camera,
    })
}

fn parse<T: std::str::FromStr>(word: &str) -> PyResult<T>
where
    T::Err: std::fmt::Display,
{
    word.parse::<T>().map_err(|e| value_err(e.to_string()))
}

/// Applies the keyword options a render takes beyond the named ones.
fn apply_options(s: &mut RenderSettings, options: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
    let Some(options) = options else {
        return Ok(());
    };
    for (key, value) in options.iter() {
        let key: String = key.extract()?;
        match key.as_str() {
            "exposure" => s.display.exposure_ev = value.extract()?,
            "tonemap" => s.display.tonemap = parse(&value.extract::<String>()?)?,
            "normals" => s.normals = parse(&value.extract::<String>()?)?,
            "interpolation" => s.interpolation = parse(&value.extract::<String>()?)?,
            "cull" => s.cull = parse(&value.extract::<String>()?)?,
            "max_aniso" => s.max_aniso = Some(value.extract()?),
            "background" => s.background = Vec3::from_array(value.extract::<[f32; 3]>()?),
            "ambient" => s.ambient = Vec3::from_array(value.extract::<[f32; 3]>()?),
            "threads" => s.threads = Some(value.extract()?),
            "seed" => s.seed = value.extract()?,
            "max_depth" => s.max_depth = value.extract()?,
            "env_samples" => s.env_samples = value.extract()?,
            "line_width" => s.lines.width = value.extract()?,
            "crease_angle" => s.lines.crease_angle_deg = value.extract()?,
            "shadows" => {
                s.shadows = value
                    .extract::<bool>()?
                    .then(|| s.shadows.unwrap_or_default())
            }
            "shadow_resolution" => {
                let mut st = s.shadows.unwrap_or_default();
                st.resolution = value.extract()?;
                s.shadows = Some(st);
            }
            "lines" => {
                let words: Vec<String> = match value.extract::<String>() {
                    Ok(one) => one.split(',').map(|w| w.trim().to_string()).collect(),
                    Err(_) => value.extract()?,
                };
                let l = &mut s.lines;
                (l.silhouettes, l.creases, l.boundaries, l.wireframe) =
                    (false, false, false, false);
                for w in &words {
                    match w.as_str() {
                        "silhouettes" => l.silhouettes = true,
                        "creases" => l.creases = true,
                        "boundaries" => l.boundaries = true,
                        "wireframe" => l.wireframe = true,
                        "drawing" => (l.silhouettes, l.creases, l.boundaries) = (true, true, true),
                        "none" | "" => {}
                        other => {
                            return Err(value_err(format!(
                                "lines: unknown '{other}' (silhouettes, creases, boundaries, wireframe, drawing, none)"
                            )))
                        }
                    }
                }
            }
            other => {
                return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                    "render() got an unexpected keyword argument '{other}'"
                )))
            }
        }
    }
    Ok(())
}

/// Renders; returns the colour bytes (uint8 H × W × 3, or float32 with `linear`) and, when
/// AOVs are asked for, each as (name, float32 bytes, channels).
#[pyfunction]
#[pyo3(signature = (scene, width, height, camera=None, spp=1, shading=None, filter=None,
    backend=None, aov=None, linear=false, options=None))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
pub(crate) fn render(
    py: Python<'_>,
    scene: PyRef<'_, NativeScene>,
    width: u32,
    height: u32,
    camera: Option<CameraSpec>,
    spp: u32,
    shading: Option<&str>,
    filter: Option<&str>,
    backend: Option<&str>,
    aov: Option<Vec<String>>,
    linear: bool,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<(Py<PyBytes>, Vec<(String, Py<PyBytes>, usize)>)> {
    if width == 0 || height == 0 || width > 16384 || height > 16384 {
        return Err(value_err("width and height must be within 1 and 16384"));
    }
    let root = (spp as f64).sqrt().round() as u32;
    if spp == 0 || root * root != spp {
        return Err(value_err(format!(
            "spp = {spp}: samples lie on an N×N grid, so spp is 1, 4, 9, 16, …"
        )));
    }
    let mut s = scene.scene.settings.clone();
    (s.width, s.height, s.spp) = (width, height, spp);
    if let Some(m) = shading {
        s.shading_override = Some(parse(m)?);
    }
    if let Some(f) = filter {
        s.filter_override = Some(parse(f)?);
    }
    if let Some(b) = backend {
        s.backend = parse(b)?;
    }
    apply_options(&mut s, options)?;
    s.validate().map_err(py_err)?;
    let mut aovs = Vec::new();
    for name in aov.iter().flatten() {
        let a = match name.as_str() {
            "mask" => Aov::Coverage,
            other => parse::<Aov>(other)?,
        };
        aovs.push((name.clone(), a));
    }
    let placed = match &camera {
        Some(spec) => self::camera(spec, width, height)?,
        None if scene.own_camera => scene.scene.camera.clone(),
        None => tessera::io::scene::auto_camera(&scene.scene.draw, width as f32 / height as f32),
    };
    let inner = &scene.scene;
    let cs = inner.color_space;
    let (color, layers) = py
        .detach(
            || -> Result<(Vec<u8>, Vec<(String, Vec<f32>, usize)>), tessera::Error> {
                // Default lights follow the camera, as they do for a model on the command line.
                let relit;
                let draw = if inner.default_lights {
                    let mut d = inner.draw.clone();
                    d.lights = tessera::io::scene::default_lights(&placed);
                    relit = d;
                    &relit
                } else {
                    &inner.draw
                };
                let color = if linear {
                    let (frame, _) = tessera::render::render(draw, &placed, &s, None)?;
                    frame
                        .pixels
                        .iter()
                        .flat_map(|p| p.to_array())
                        .flat_map(f32::to_le_bytes)
                        .collect()
                } else {
                    let mut f8 = tessera::output::Rgb8Frame::default();
                    tessera::render::render_rgb8_into(draw, &placed, &s, cs, None, &mut f8)?;
                    f8.rgb
                };
                let mut layers = Vec::new();
                if !aovs.is_empty() {
                    let wanted: Vec<Aov> = aovs.iter().map(|(_, a)| *a).collect();
                    let image = tessera::raytrace::aov::render_aovs(draw, &placed, &s, &wanted)?;
                    for (name, a) in &aovs {
                        let channels = image.get(*a).unwrap_or_default();
                        let n = channels.len();
                        let mut interleaved = Vec::with_capacity((width * height) as usize * n);
                        for i in 0..(width * height) as usize {
                            for c in channels {
                                interleaved.push(c[i]);
                            }
                        }
                        layers.push((name.clone(), interleaved, n));
                    }
                }
                Ok((color, layers))
            },
        )
        .map_err(py_err)?;
    let out = layers
        .into_iter()
        .map(|(name, v, n)| {
            let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
            (name, PyBytes::new(py, &bytes).unbind(), n)
        })
        .collect();
    Ok((PyBytes::new(py, &color).unbind(), out))
}
