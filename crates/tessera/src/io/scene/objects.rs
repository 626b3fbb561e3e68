//! The scene file's objects: generated shapes and model files, their UVs, welding and
//! displacement, placed in the world.

use super::schema::*;
use crate::io::{self, Limits};
use crate::math::{Mat4, Vec3, Vec4};
use crate::scene::material::ParamMap;
use crate::scene::{DrawList, Material};
use crate::texture::{Filter, TexCoordFn};
use crate::{Error, Result};
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use super::materials::param_map;
use super::resolve;
use super::shapes::{shape_keys, Seams, Shape, UvMap};

/// The `[[object]]` sections: shapes and model files, placed, with their materials.
pub(super) fn objects(
    sections: &[ObjectSection],
    materials: &HashMap<String, Arc<Material>>,
    name: &Path,
    base: &Path,
    limits: &Limits,
    warnings: &mut Vec<String>,
) -> Result<DrawList> {
    let mut draw = DrawList::default();
    for (i, o) in sections.iter().enumerate() {
        let el = format!("object {i}");
        let override_mat = match &o.material {
            Some(m) => Some(materials.get(m).cloned().ok_or_else(|| {
                Error::invalid(name, &el, format!("material '{m}' is not defined"))
            })?),
            None => None,
        };
        let mut scene = match (&o.shape, &o.file) {
            (Some(shape), None) => {
                let shape: Shape = shape.parse().map_err(|e: crate::mode::ModeError| {
                    Error::invalid(name, &el, e.to_string())
                })?;
                // Triangles the generator will make, checked against the element limit before
                // it allocates (a scene file is text: `segments = 4000000000` is one line).
                let tris = shape.triangles(o);
                if tris > limits.element_cap() {
                    return Err(Error::limit(
                        name,
                        format!("{el}: shape '{shape}' of {tris} triangles"),
                        limits.element_limit(),
                    ));
                }
                let mesh = shape.build(o).map_err(|e| Error::invalid(name, &el, e))?;
                let unused: Vec<&str> = shape_keys(o)
                    .into_iter()
                    .filter(|&(k, set)| set && !shape.reads().contains(&k))
                    .map(|(k, _)| k)
                    .collect();
                if !unused.is_empty() {
                    warnings.push(format!(
                        "{}: {el}: shape '{shape}' does not use {}",
                        name.display(),
                        unused.join(", ")
                    ));
                }
                io::single_scene(mesh)
            }
            (None, Some(file)) => {
                let unused: Vec<&str> = shape_keys(o)
                    .into_iter()
                    .filter(|&(_, set)| set)
                    .map(|(k, _)| k)
                    .collect();
                if !unused.is_empty() {
                    warnings.push(format!(
                        "{}: {el}: {} apply to generated shapes, not to a model file: ignored",
                        name.display(),
                        unused.join(", ")
                    ));
                }
                let p = resolve(base, file);
                let loaded = io::load_model(&p, limits).map_err(|e| e.named_by(name, &el))?;
                warnings.extend(loaded.warnings);
                loaded.scene
            }
            _ => {
                return Err(Error::invalid(
                    name,
                    &el,
                    "needs exactly one of 'shape' or 'file'",
                ))
            }
        };
        if o.weld.is_some() || o.uv.is_some() {
            let func = match o.uv.as_deref() {
                None => None,
                Some(kind) => {
                    let m = o
                        .uv_matrix
                        .map(|rows| Mat4::from_cols_array_2d(&rows).transpose())
                        .unwrap_or(Mat4::IDENTITY);
                    let kind: UvMap = kind.parse().map_err(|e: crate::mode::ModeError| {
                        Error::invalid(name, &el, e.to_string())
                    })?;
                    Some(match kind {
                        UvMap::Spherical => TexCoordFn::Spherical(m),
                        UvMap::Cylindrical => TexCoordFn::Cylindrical(m),
                        UvMap::Planar => TexCoordFn::Planar(m),
                    })
                }
            };
            let seams: Seams =
                o.uv_seams.as_deref().unwrap_or("fixed").parse().map_err(
                    |e: crate::mode::ModeError| Error::invalid(name, &el, e.to_string()),
                )?;
            let fix = seams == Seams::Fixed;
            for n in &mut scene.nodes {
                for p in &mut n.primitives {
                    let mut mesh = (*p.mesh).clone();
                    if let Some(eps) = o.weld {
                        mesh = crate::mesh::weld::weld_positions(&mesh, eps.max(0.0)).0;
                    }
                    if let Some(f) = &func {
                        let r = crate::mesh::uv::assign_uvs(&mut mesh, f, fix);
                        if r.seam_triangles > 0 {
                            warnings.push(format!(
                                "{el}: {} triangles cross the uv seam{}",
                                r.seam_triangles,
                                if fix {
                                    format!(" ({} vertices duplicated)", r.added_vertices)
                                } else {
                                    " (left broken)".into()
                                }
                            ));
                        }
                    }
                    p.mesh = Arc::new(mesh);
                }
            }
        }
        if let Some(t) = &o.displacement {
            let el = format!("{el} displacement");
            let height = param_map(t, &el, name, base, false, limits, warnings)?;
            let strength = t.strength.unwrap_or(0.1);
            for n in &mut scene.nodes {
                for p in &mut n.primitives {
                    let mut mesh = (*p.mesh).clone();
                    let levels = match (t.subdivide, t.max_edge) {
                        (Some(l), _) => l,
                        (None, Some(e)) => crate::mesh::displace::levels_for_edge(&mesh, e),
                        (None, None) => 0,
                    };
                    let out = (mesh.indices.len() as u128) << (2 * levels.min(32));
                    if out > limits.element_cap() as u128 {
                        return Err(Error::limit(
                            name,
                            format!("{el}: tessellation to {out} triangles"),
                            limits.element_limit(),
                        ));
                    }
                    mesh = crate::mesh::displace::subdivide(&mesh, levels)
                        .map_err(|e| Error::limit(name, format!("{el}: tessellation"), e))?;
                    crate::mesh::displace::displace(&mut mesh, |_, pos, uv| {
                        strength * displacement_height(&height, pos, uv)
                    });
                    p.mesh = Arc::new(mesh);
                }
            }
        }
        if let Some(m) = &override_mat {
            for n in &mut scene.nodes {
                for p in &mut n.primitives {
                    p.material = m.clone();
                }
            }
        }
        let mut dl = scene
            .flatten()
            .map_err(|e| Error::invalid(name, &el, e.to_string()))?;
        dl.transform(&object_transform(o));
        draw.extend(dl);
    }
    Ok(draw)
}

/// The sampler settings of a texture section.
/// A displacement map's height at an object-space vertex: the texture at its UVs (level 0,
/// bilinear, after M_T) or the procedural at M·p (solid) or M·(u, v, 0).
pub(super) fn displacement_height(pm: &ParamMap, pos: Vec3, uv: crate::math::Vec2) -> f32 {
    use crate::scene::material::MapSource;
    let c = match &pm.source {
        MapSource::Texture(tb) => match tb.flat() {
            Some(mip) => {
                let mut s = tb.sampler;
                s.filter = Filter::Bilinear;
                s.sample(mip, tb.transform_uv(uv), &Default::default())
            }
            None => Vec4::ZERO,
        },
        MapSource::Procedural(pb) => {
            let q = if pb.solid {
                pos
            } else {
                Vec3::new(uv.x, uv.y, 0.0)
            };
            pb.texture.eval(pb.matrix.transform_point3(q)).extend(1.0)
        }
    };
    ParamMap::scalar(pm.apply(c))
}

/// T · Rz · Ry · Rx · S: scale first, then rotate about X, Y, Z in that order, then translate.
pub(super) fn object_transform(o: &ObjectSection) -> Mat4 {
    let t = Vec3::from_array(o.translate.unwrap_or([0.0; 3]));
    let [rx, ry, rz] = o.rotate_deg.unwrap_or([0.0; 3]).map(f32::to_radians);
    let s = match o.scale {
        None => Vec3::ONE,
        Some(Scale::Uniform(k)) => Vec3::splat(k),
        Some(Scale::Axes(a)) => Vec3::from_array(a),
    };
    Mat4::from_translation(t)
        * Mat4::from_rotation_z(rz)
        * Mat4::from_rotation_y(ry)
        * Mat4::from_rotation_x(rx)
        * Mat4::from_scale(s)
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    fn warnings(toml: &str) -> Vec<String> {
        super::super::parse_scene(
            toml,
            Path::new("t.toml"),
            Path::new("."),
            &Default::default(),
        )
        .unwrap()
        .warnings
    }

    /// A key that sizes a shape other than the object's is named, once per object; keys the
    /// shape reads are not.
    #[test]
    fn keys_a_shape_does_not_use_are_named() {
        let w = warnings("[[object]]\nshape = \"cube\"\nradius = 2\nsegments = 8\nsize = 3\n");
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].contains("object 0") && w[0].contains("'cube' does not use radius, segments"),
            "{w:?}"
        );
        assert!(warnings("[[object]]\nshape = \"sphere\"\nradius = 2\nsegments = 8\n").is_empty());
    }
}
