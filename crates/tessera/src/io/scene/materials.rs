//! The scene file's materials and textures: `[[material]]`, texture and procedural bindings,
//! parameter maps, cubemaps.

use super::kinds::*;
use super::schema::*;
use crate::io::{self, Limits};
use crate::math::{Mat3, Mat4, Vec3, Vec4};
use crate::scene::material::{
    metallic_roughness_to_phong, BumpMap, Channel, MapSource, MetallicRoughness, NormalMap,
    NormalSpace, ParamMap, ShininessMapping,
};
use crate::scene::{Material, TextureBinding};
use crate::shading::{NormalMode, ShadingModel};
use crate::texture::{
    test_image, DownsampleFilter, Filter, Layout, LodMetric, MipMap, Sampler, Space, TexCoordFn,
    Texture, Wrap,
};
use crate::{Error, Result};
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use super::resolve;

/// The `[[material]]` sections, by name.
pub(super) fn materials(
    sections: &[MaterialSection],
    name: &Path,
    base: &Path,
    srgb: bool,
    limits: &Limits,
    warnings: &mut Vec<String>,
) -> Result<HashMap<String, Arc<Material>>> {
    let mut materials: HashMap<String, Arc<Material>> = HashMap::new();
    for (i, m) in sections.iter().enumerate() {
        let el = format!("material {i} ('{}')", m.name);
        let mut mat = Material {
            name: m.name.clone(),
            ..Default::default()
        };
        if let Some(model) = parse_enum::<ShadingModel>(&m.model, &el, name)? {
            mat.model = model;
        }
        if let Some(c) = &m.base_color {
            mat.base_color = match c.as_slice() {
                [r, g, b] => Vec4::new(*r, *g, *b, 1.0),
                [r, g, b, a] => Vec4::new(*r, *g, *b, *a),
                _ => return Err(Error::invalid(name, &el, "base_color needs 3 or 4 numbers")),
            };
        }
        if let Some(sp) = m.specular {
            mat.specular = sp.rgb();
        }
        if let Some(p) = m.shininess {
            mat.shininess = p;
        }
        mat.metal = m.metal.unwrap_or(false);
        mat.normals = parse_enum::<NormalMode>(&m.normals, &el, name)?;
        mat.lines = m.lines.unwrap_or(true);
        if let Some(c) = m.cool {
            mat.cool = Vec3::from_array(c);
        }
        if let Some(c) = m.warm {
            mat.warm = Vec3::from_array(c);
        }
        mat.gooch_alpha = m.gooch_alpha.unwrap_or(0.0);
        mat.gooch_beta = m.gooch_beta.unwrap_or(0.0);
        mat.bands = m.bands.unwrap_or(3).clamp(2, 64);
        if let Some(t) = &m.texture {
            mat.base_color_texture =
                Some(texture_binding(t, &el, name, base, srgb, limits, warnings)?);
            if m.base_color.is_none() {
                mat.base_color = Vec4::ONE;
            }
        }
        if let Some(pr) = &m.procedural {
            mat.base_color_procedural = Some(procedural_binding(pr, &el, name)?);
            if m.base_color.is_none() {
                mat.base_color = Vec4::ONE;
            }
        }
        let map = |t: &TextureSection, what: &str, srgb_map: bool, warnings: &mut Vec<String>| {
            param_map(
                t,
                &format!("{el} {what}"),
                name,
                base,
                srgb_map && srgb,
                limits,
                warnings,
            )
        };
        if m.metallic.is_some() || m.roughness.is_some() || m.metallic_roughness_map.is_some() {
            let (metallic, roughness) = (m.metallic.unwrap_or(0.0), m.roughness.unwrap_or(0.5));
            if !(0.0..=1.0).contains(&metallic) || !(0.0..=1.0).contains(&roughness) {
                return Err(Error::invalid(
                    name,
                    &el,
                    "metallic and roughness must be numbers in [0, 1]",
                ));
            }
            let texture = match &m.metallic_roughness_map {
                Some(t) => Some(texture_binding(
                    t,
                    &format!("{el} metallic_roughness_map"),
                    name,
                    base,
                    false,
                    limits,
                    warnings,
                )?),
                None => None,
            };
            let (_, c_p, p) =
                metallic_roughness_to_phong(mat.base_color.truncate(), metallic, roughness);
            if m.specular.is_none() {
                mat.specular = c_p;
            }
            if m.shininess.is_none() {
                mat.shininess = p;
            }
            mat.metallic_roughness = Some(MetallicRoughness {
                metallic,
                roughness,
                texture,
            });
        }
        if let Some(t) = &m.specular_map {
            mat.specular_map = Some(map(t, "specular_map", true, warnings)?);
        }
        if let Some(t) = &m.shininess_map {
            let pm = map(t, "shininess_map", false, warnings)?;
            let mapping = match (t.range, t.roughness) {
                (Some(_), Some(_)) => {
                    return Err(Error::invalid(
                        name,
                        &el,
                        "shininess_map takes 'range' or 'roughness', not both",
                    ))
                }
                (_, Some(f)) => ShininessMapping::Roughness { factor: f },
                (r, None) => {
                    let [lo, hi] = r.unwrap_or([1.0, mat.shininess]);
                    if !(lo > 0.0 && hi > 0.0) {
                        return Err(Error::invalid(
                            name,
                            &el,
                            "shininess_map range must be positive",
                        ));
                    }
                    ShininessMapping::Range { lo, hi }
                }
            };
            mat.shininess_map = Some((pm, mapping));
        }
        if let Some(t) = &m.occlusion_map {
            mat.occlusion_map = Some((
                map(t, "occlusion_map", false, warnings)?,
                t.strength.unwrap_or(1.0),
            ));
        }
        if let Some(e) = m.emission {
            mat.emission = Vec3::from_array(e);
        }
        if let Some(t) = &m.emission_map {
            mat.emission_map = Some(map(t, "emission_map", true, warnings)?);
            if m.emission.is_none() {
                mat.emission = Vec3::ONE;
            }
        }
        if let Some(t) = &m.normal_map {
            let el = format!("{el} normal_map");
            if t.procedural.is_some() {
                return Err(Error::invalid(
                    name,
                    &el,
                    "a normal map is an image; use bump_map for a procedural height",
                ));
            }
            let space: NormalSpace =
                parse_mode(t.normal_space.as_deref().unwrap_or("tangent"), &el, name)?;
            mat.normal_map = Some(NormalMap {
                texture: texture_binding(t, &el, name, base, false, limits, warnings)?,
                space,
                scale: t.strength.unwrap_or(1.0),
            });
        }
        if let Some(t) = &m.bump_map {
            let height = map(t, "bump_map", false, warnings)?;
            mat.bump_map = Some(BumpMap {
                height,
                strength: t.strength.unwrap_or(0.05),
            });
        }
        if let Some(k) = m.reflectivity {
            mat.reflectivity = k.rgb();
        }
        mat.glossy_reflection = m.glossy.unwrap_or(false);
        if materials.insert(m.name.clone(), Arc::new(mat)).is_some() {
            return Err(Error::invalid(
                name,
                &el,
                "a material of this name is already defined",
            ));
        }
    }
    Ok(materials)
}

/// The side of a built-in texture: `size` or `default`, at least 1 and at most the image limit.
pub(super) fn builtin_size(
    t: &TextureSection,
    default: u32,
    limits: &Limits,
    name: &Path,
    el: &str,
) -> Result<u32> {
    let size = t.size.unwrap_or(default);
    let bytes = size as u64 * size as u64 * 16;
    if bytes > limits.max_image_bytes {
        return Err(Error::limit(
            name,
            format!("{el}: a built-in {size}×{size} texture ({bytes} bytes)"),
            limits.max_image_bytes,
        ));
    }
    if size == 0 || size > limits.max_image_side {
        return Err(Error::invalid(
            name,
            el,
            format!(
                "size {size} is outside 1..={} (the image side limit)",
                limits.max_image_side
            ),
        ));
    }
    Ok(size)
}

pub(super) fn texture_binding(
    t: &TextureSection,
    el: &str,
    name: &Path,
    base: &Path,
    srgb: bool,
    limits: &Limits,
    warnings: &mut Vec<String>,
) -> Result<TextureBinding> {
    let el = format!("{el} texture");
    let builtin: Option<Builtin> = match &t.builtin {
        Some(b) => Some(parse_mode(b, &el, name)?),
        None => None,
    };
    if t.cube.is_some() || t.cube_faces.is_some() || builtin == Some(Builtin::TestCube) {
        return cube_binding(t, &el, name, base, srgb, limits, warnings);
    }
    let texture: Texture = match (&t.file, &t.builtin) {
        (Some(file), None) => io::image::read_texture(&resolve(base, file), srgb, limits, warnings)
            .map_err(|e| e.named_by(name, &el))?,
        (None, Some(_)) => match builtin {
            Some(Builtin::TestImage) => test_image::numbered_test_image(
                builtin_size(t, 512, limits, name, &el)?,
                t.squares.unwrap_or(10).max(1),
            ),
            Some(Builtin::Checker) => {
                let [a, b] = t.colors.unwrap_or([[1.0; 3], [0.0; 3]]);
                let size = builtin_size(t, 512, limits, name, &el)?;
                test_image::checkerboard(
                    size,
                    t.squares.unwrap_or(8),
                    Vec3::from_array(a).extend(1.0),
                    Vec3::from_array(b).extend(1.0),
                )
            }
            Some(Builtin::Tiles) => {
                let size = builtin_size(t, 1024, limits, name, &el)?;
                test_image::tiles(size, t.squares.unwrap_or(16), t.sub.unwrap_or(8))
            }
            Some(Builtin::Sky) => {
                let size = builtin_size(t, 1024, limits, name, &el)?;
                test_image::sky(size)
            }
            Some(b @ (Builtin::BumpsHeight | Builtin::BumpsNormal)) => {
                let size = builtin_size(t, 512, limits, name, &el)?;
                let f = t.squares.unwrap_or(8) as f32;
                if b == Builtin::BumpsHeight {
                    test_image::bumps_height_texture(size, f)
                } else {
                    test_image::bumps_normal_texture(size, f, t.depth.unwrap_or(0.02))
                }
            }
            Some(Builtin::TestCube) | None => {
                return Err(Error::invalid(
                    name,
                    &el,
                    "builtin = \"test-cube\" is a cube texture",
                ))
            }
        },
        _ => {
            return Err(Error::invalid(
                name,
                &el,
                "needs exactly one of 'file' or 'builtin'",
            ))
        }
    };
    let sampler = sampler_of(t, &el, name)?;
    let mip_filter = parse_enum::<DownsampleFilter>(&t.mip_filter, &el, name)?.unwrap_or_default();
    let layout = parse_enum::<Layout>(&t.layout, &el, name)?.unwrap_or_default();
    // Exactly 8-bit images (linear 8-bit files, data maps, the built-in checkers and tiles) are
    // held as RGBA8, a quarter of the memory; others stay float.
    let mip = MipMap::new(texture, mip_filter, (sampler.wrap_u, sampler.wrap_v))
        .compact8_if_exact()
        .with_layout(layout);
    let mut b = TextureBinding::new(Arc::new(mip), sampler);
    b.source = t.file.as_ref().map(|f| resolve(base, f));
    let m = t
        .matrix
        .map(|rows| Mat4::from_cols_array_2d(&rows).transpose())
        .unwrap_or(Mat4::IDENTITY);
    b.coords = match parse_mode(t.coords.as_deref().unwrap_or("uv"), &el, name)? {
        Coords::Uv => TexCoordFn::Uv(t.uv_set.unwrap_or(0)),
        Coords::Planar => TexCoordFn::Planar(m),
        Coords::Projective => TexCoordFn::Projective(m),
        Coords::Spherical => TexCoordFn::Spherical(m),
        Coords::Cylindrical => TexCoordFn::Cylindrical(m),
        Coords::Cube => {
            return Err(Error::invalid(name, &el, "coords = \"cube\" needs a cube texture ('cube', 'cube_faces' or builtin = \"test-cube\")"))
        }
    };
    b.space = parse_enum::<Space>(&t.space, &el, name)?.unwrap_or_default();
    // M_T = T(offset) · R(rotation) · S(scale), acting on (u, v, 1) in our v-up space.
    let [ox, oy] = t.offset.unwrap_or([0.0, 0.0]);
    let [sx, sy] = t.scale.unwrap_or([1.0, 1.0]);
    let rot = t.rotation_deg.unwrap_or(0.0).to_radians();
    b.transform = Mat3::from_translation(crate::math::Vec2::new(ox, oy))
        * Mat3::from_angle(rot)
        * Mat3::from_scale(crate::math::Vec2::new(sx, sy));
    Ok(b)
}

/// A parameter map: an image texture (decoded from sRGB if `srgb`) or, with `procedural`, a
/// procedural texture; `channel` and `invert` select what is read.
pub(super) fn param_map(
    t: &TextureSection,
    el: &str,
    name: &Path,
    base: &Path,
    srgb: bool,
    limits: &Limits,
    warnings: &mut Vec<String>,
) -> Result<ParamMap> {
    let source = match &t.procedural {
        Some(p) => {
            if t.file.is_some() || t.builtin.is_some() {
                return Err(Error::invalid(
                    name,
                    el,
                    "takes an image ('file' or 'builtin') or 'procedural', not both",
                ));
            }
            MapSource::Procedural(procedural_binding(p, el, name)?)
        }
        None => MapSource::Texture(texture_binding(t, el, name, base, srgb, limits, warnings)?),
    };
    Ok(ParamMap {
        source,
        channel: parse_enum::<Channel>(&t.channel, el, name)?.unwrap_or_default(),
        invert: t.invert.unwrap_or(false),
    })
}

pub(super) fn sampler_of(t: &TextureSection, el: &str, name: &Path) -> Result<Sampler> {
    let filter = parse_enum::<Filter>(&t.filter, el, name)?.unwrap_or(Filter::Trilinear);
    let wrap = parse_enum::<Wrap>(&t.wrap, el, name)?.unwrap_or_default();
    let d = Sampler::default();
    Ok(Sampler {
        filter,
        wrap_u: parse_enum::<Wrap>(&t.wrap_u, el, name)?.unwrap_or(wrap),
        wrap_v: parse_enum::<Wrap>(&t.wrap_v, el, name)?.unwrap_or(wrap),
        border: t.border.map(Vec4::from_array).unwrap_or(d.border),
        max_aniso: t.max_aniso.unwrap_or(d.max_aniso).max(1.0),
        lod_bias: t.lod_bias.unwrap_or(d.lod_bias),
        min_lod: t.min_lod.unwrap_or(d.min_lod),
        max_lod: t.max_lod.unwrap_or(d.max_lod),
        lod_metric: parse_enum::<LodMetric>(&t.lod_metric, el, name)?.unwrap_or_default(),
    })
}

/// A cubemap texture: from one image in a cross or strip layout, six face images, or the
/// built-in test cube; looked up by the direction M·p (coords "cube", M from `matrix`).
pub(super) fn cube_binding(
    t: &TextureSection,
    el: &str,
    name: &Path,
    base: &Path,
    srgb: bool,
    limits: &Limits,
    warnings: &mut Vec<String>,
) -> Result<TextureBinding> {
    use crate::texture::CubeLayout;
    let mip_filter = parse_enum::<DownsampleFilter>(&t.mip_filter, el, name)?.unwrap_or_default();
    let test_cube = match &t.builtin {
        Some(word) => Some(parse_mode::<Builtin>(word, el, name)? == Builtin::TestCube),
        None => None,
    };
    let cube = match (&t.cube, &t.cube_faces, test_cube) {
        (Some(file), None, None) => {
            let img = io::image::read_texture(&resolve(base, file), srgb, limits, warnings)
                .map_err(|e| e.named_by(name, el))?;
            let layout = parse_enum::<CubeLayout>(&t.cube_layout, el, name)?
                .unwrap_or(CubeLayout::HorizontalCross);
            crate::texture::CubeMap::from_layout(&img, layout, mip_filter)
                .map_err(|e| Error::invalid(resolve(base, file), el, e))?
        }
        (None, Some(files), None) => {
            if files.len() != 6 {
                return Err(Error::invalid(
                    name,
                    el,
                    format!(
                        "cube_faces needs 6 images (+x −x +y −y +z −z), got {}",
                        files.len()
                    ),
                ));
            }
            let faces = files
                .iter()
                .map(|f| {
                    io::image::read_texture(&resolve(base, f), srgb, limits, warnings)
                        .map_err(|e| e.named_by(name, el))
                })
                .collect::<Result<Vec<_>>>()?;
            crate::texture::CubeMap::from_faces(faces, mip_filter)
                .map_err(|e| Error::invalid(name, el, e))?
        }
        (None, None, Some(true)) => {
            crate::texture::cubemap::test_cube(builtin_size(t, 256, limits, name, el)?)
                .map_err(|e| Error::invalid(name, el, e))?
        }
        _ => return Err(Error::invalid(
            name,
            el,
            "a cube texture needs exactly one of 'cube', 'cube_faces' or builtin = \"test-cube\"",
        )),
    };
    if let Some(c) = t.coords.as_deref() {
        if c != "cube" {
            return Err(Error::invalid(
                name,
                el,
                format!("a cube texture is read with coords = \"cube\", not '{c}'"),
            ));
        }
    }
    let frame = t
        .matrix
        .map(|rows| Mat4::from_cols_array_2d(&rows).transpose())
        .unwrap_or(Mat4::IDENTITY);
    let mut b = TextureBinding::cube(Arc::new(cube), sampler_of(t, el, name)?, frame);
    b.space = parse_enum::<Space>(&t.space, el, name)?.unwrap_or_default();
    Ok(b)
}

pub(super) fn procedural_binding(
    p: &ProceduralSection,
    el: &str,
    name: &Path,
) -> Result<crate::scene::ProceduralBinding> {
    use crate::texture::noise::{Noise, SolidNoise};
    use crate::texture::procedural::{NoiseMapping, Procedural, ProceduralTexture};
    let el = format!("{el} procedural");
    let noise = match parse_mode(p.noise.as_deref().unwrap_or("improved"), &el, name)? {
        NoiseKind::Improved => Noise::Improved,
        NoiseKind::Solid => Noise::Solid(Arc::new(SolidNoise::new(p.seed.unwrap_or(0)))),
    };
    let w = p.width.unwrap_or(1.0);
    if !(w > 0.0) {
        return Err(Error::invalid(name, &el, "width must be positive"));
    }
    let octaves = p.octaves.unwrap_or(6).clamp(1, 24);
    let kind = match parse_mode(&p.kind, &el, name)? {
        ProceduralKind::StripesSine => Procedural::StripesSine,
        ProceduralKind::Stripes => Procedural::StripesWidth { w },
        ProceduralKind::StripesSmooth => Procedural::StripesSmooth { w },
        ProceduralKind::Noise => Procedural::Noise {
            noise,
            mapping: match parse_mode(p.mapping.as_deref().unwrap_or("scaled"), &el, name)? {
                MappingKind::Abs => NoiseMapping::Abs,
                MappingKind::Scaled => NoiseMapping::Scaled(p.contrast.unwrap_or(0.5)),
            },
        },
        ProceduralKind::Turbulence => Procedural::Turbulence { noise, octaves },
        ProceduralKind::Marble => Procedural::Marble {
            noise,
            octaves,
            k1: p.k1.unwrap_or(1.0),
            k2: p.k2.unwrap_or(1.0),
            w,
        },
    };
    let [c0, c1] = p.colors.unwrap_or([[1.0; 3], [0.0; 3]]);
    let solid = parse_mode::<Dimension>(p.dimension.as_deref().unwrap_or("3d"), &el, name)?
        == Dimension::Solid;
    let space = parse_enum::<Space>(&p.space, &el, name)?.unwrap_or_default();
    let matrix = match (p.matrix, p.scale) {
        (Some(rows), _) => Mat4::from_cols_array_2d(&rows).transpose(),
        (None, Some(s)) => Mat4::from_scale(Vec3::splat(s)),
        (None, None) => Mat4::IDENTITY,
    };
    Ok(crate::scene::ProceduralBinding {
        texture: ProceduralTexture {
            kind,
            c0: Vec3::from_array(c0),
            c1: Vec3::from_array(c1),
        },
        solid,
        space,
        matrix,
    })
}
