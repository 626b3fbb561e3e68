//! The scene file's `[render]` section.

use super::kinds::*;
use super::schema::*;
use crate::math::Vec3;
use crate::output::ColorSpace;
use crate::raster::{Cull, Interpolation};
use crate::render::{Backend, RenderSettings};
use crate::scene::light::{Pcf, ShadowFit, ShadowSettings};
use crate::shading::{NormalMode, ShadingModel};
use crate::texture::Filter;
use crate::{Error, Result};
use std::path::Path;

/// The `[render]` section over the default settings, and the colour space.
pub(super) fn render_settings(
    r: &RenderSection,
    name: &Path,
) -> Result<(RenderSettings, ColorSpace)> {
    let mut s = RenderSettings::default();
    if let Some(w) = r.width {
        s.width = w;
    }
    if let Some(h) = r.height {
        s.height = h;
    }
    if let Some(n) = r.spp {
        s.spp = n;
    }
    if let Some(n) = parse_enum::<NormalMode>(&r.normals, "render.normals", name)? {
        s.normals = n;
    }
    if let Some(i) = parse_enum::<Interpolation>(&r.interpolation, "render.interpolation", name)? {
        s.interpolation = i;
    }
    if let Some(c) = parse_enum::<Cull>(&r.cull, "render.cull", name)? {
        s.cull = c;
    }
    s.shading_override = parse_enum::<ShadingModel>(&r.shading, "render.shading", name)?;
    s.filter_override = parse_enum::<Filter>(&r.filter, "render.filter", name)?;
    if let Some(b) = r.background {
        s.background = Vec3::from_array(b);
    }
    if let Some(a) = r.ambient {
        s.ambient = Vec3::from_array(a);
    }
    s.shadows = shadow_settings(r.shadows.as_ref(), "render", name)?;
    if let Some(b) = parse_enum::<Backend>(&r.backend, "render.backend", name)? {
        s.backend = b;
    }
    if let Some(a) = parse_enum::<crate::accel::AccelKind>(&r.accel, "render.accel", name)? {
        s.accel = a;
    }
    if let Some(v) =
        parse_enum::<crate::render::Visibility>(&r.visibility, "render.visibility", name)?
    {
        s.visibility = v;
    }
    if let Some(d) = r.max_depth {
        if d > crate::render::MAX_DEPTH {
            return Err(Error::Invalid {
                path: name.to_path_buf(),
                element: "render.max_depth".into(),
                problem: format!("is {d}; it is at most {}", crate::render::MAX_DEPTH),
            });
        }
        s.max_depth = d;
    }
    if let Some(n) = r.env_samples {
        if n > crate::render::MAX_ENV_SAMPLES {
            return Err(Error::Invalid {
                path: name.to_path_buf(),
                element: "render.env_samples".into(),
                problem: format!("is {n}; it is at most {}", crate::render::MAX_ENV_SAMPLES),
            });
        }
        s.env_samples = n;
    }
    if let Some(seed) = r.seed {
        s.seed = seed;
    }
    if let Some(ev) = r.exposure {
        if !(-64.0..=64.0).contains(&ev) {
            return Err(Error::Invalid {
                path: name.to_path_buf(),
                element: "render.exposure".into(),
                problem: format!("is {ev} stops; it is between -64 and 64"),
            });
        }
        s.display.exposure_ev = ev;
    }
    if let Some(t) =
        parse_enum::<crate::render::display::ToneMap>(&r.tonemap, "render.tonemap", name)?
    {
        s.display.tonemap = t;
    }
    if let Some(l) = &r.lines {
        let d = crate::raster::lines::LineSettings::default();
        s.lines = crate::raster::lines::LineSettings {
            silhouettes: l.silhouettes.unwrap_or(false),
            creases: l.creases.unwrap_or(false),
            crease_angle_deg: l.crease_angle_deg.unwrap_or(d.crease_angle_deg),
            boundaries: l.boundaries.unwrap_or(false),
            wireframe: l.wireframe.unwrap_or(false),
            width: l.width.unwrap_or(d.width).clamp(0.0, 64.0),
            color: l.color.map(Vec3::from_array).unwrap_or(d.color),
            depth_tolerance: l.depth_tolerance.unwrap_or(d.depth_tolerance).max(0.0),
        };
    }
    let color_space =
        parse_enum::<ColorSpace>(&r.color_space, "render.color_space", name)?.unwrap_or_default();
    let _srgb = color_space == ColorSpace::Srgb;
    Ok((s, color_space))
}

/// A shadow-map set-up from `shadow = true | { … }` (false or absent: None).
pub(super) fn shadow_settings(
    spec: Option<&ShadowSpec>,
    el: &str,
    name: &Path,
) -> Result<Option<ShadowSettings>> {
    let t = match spec {
        None | Some(ShadowSpec::On(false)) => return Ok(None),
        Some(ShadowSpec::On(true)) => ShadowSection::default(),
        Some(ShadowSpec::Table(t)) => t.clone(),
    };
    let el = format!("{el} shadow");
    let d = ShadowSettings::default();
    let pcf = match &t.pcf {
        None => match t.taps {
            Some(taps) => Pcf::Poisson {
                taps,
                radius: t.radius.unwrap_or(1.5),
            },
            None => d.pcf,
        },
        Some(PcfSpec::Size(k)) => Pcf::Box(*k),
        Some(PcfSpec::Name(n)) if n == "poisson" => Pcf::Poisson {
            taps: t.taps.unwrap_or(16),
            radius: t.radius.unwrap_or(1.5),
        },
        Some(PcfSpec::Name(n)) if n == "none" => Pcf::Box(1),
        Some(PcfSpec::Name(other)) => {
            return Err(Error::invalid(
                name,
                &el,
                format!(
                    "unknown pcf '{other}' (expected an odd kernel size, \"poisson\" or \"none\")"
                ),
            ))
        }
    };
    let fit_kind = match &t.fit {
        Some(word) => parse_mode(word, &el, name)?,
        None if t.center.is_none() => FitKind::Scene,
        None => FitKind::Explicit,
    };
    let fit = match fit_kind {
        FitKind::Scene => ShadowFit::Scene,
        FitKind::View => ShadowFit::View,
        FitKind::Explicit => {
            let (Some(c), Some(e), Some(dist), Some(n), Some(f)) =
                (t.center, t.half_extent, t.distance, t.near, t.far)
            else {
                return Err(Error::invalid(
                    name,
                    &el,
                    "an explicit fit needs center, half_extent, distance, near and far",
                ));
            };
            if !(e > 0.0 && n < f) {
                return Err(Error::invalid(
                    name,
                    &el,
                    "needs half_extent > 0 and near < far",
                ));
            }
            ShadowFit::Explicit {
                center: Vec3::from_array(c),
                half_extent: e,
                distance: dist,
                near: n,
                far: f,
            }
        }
    };
    let st = ShadowSettings {
        resolution: t.resolution.unwrap_or(d.resolution),
        bias: t.bias,
        slope_bias: t.slope_bias.unwrap_or(d.slope_bias),
        pcf,
        fit,
    };
    st.validate()
        .map_err(|e| Error::invalid(name, &el, e.to_string()))?;
    Ok(Some(st))
}

/// The `[render]` keys for the front end (see [`super::OutputRequest`]), range-checked.
pub(super) fn output_request(r: &RenderSection, name: &Path) -> Result<super::OutputRequest> {
    if let Some(n) = r.turntable {
        if !(1..=3600).contains(&n) {
            return Err(Error::invalid(
                name,
                "render.turntable",
                format!("is {n}; a turntable has 1 to 3600 views"),
            ));
        }
    }
    if let Some(q) = r.quality {
        if !(1..=100).contains(&q) {
            return Err(Error::invalid(
                name,
                "render.quality",
                format!("is {q}; JPEG quality is 1 to 100"),
            ));
        }
    }
    let mut aovs = Vec::new();
    for (i, word) in r.aov.iter().flatten().enumerate() {
        let a: crate::raytrace::aov::Aov = word.parse().map_err(|e: crate::mode::ModeError| {
            Error::invalid(name, format!("render.aov[{i}]"), e.to_string())
        })?;
        if !aovs.contains(&a) {
            aovs.push(a);
        }
    }
    Ok(super::OutputRequest {
        grid: r.grid.unwrap_or(false),
        axes: r.axes.unwrap_or(false),
        transparent: r.transparent.unwrap_or(false),
        turntable: r.turntable,
        aovs,
        quality: r.quality,
    })
}
