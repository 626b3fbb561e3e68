//! Finite values only: a number a file gives that is not finite (NaN, an infinity, or a value
//! past f32's range that became one when read) would spread to every pixel it touches. Before
//! a draw list is rendered, such values in materials, lights and vertex attributes are
//! replaced by their defaults, each with a warning naming what was replaced; positions are
//! left to the rasterizer, which skips triangles with a non-finite corner and counts them.

use super::{DrawList, Light, Material};
use crate::math::{Vec3, Vec4};
use crate::mesh::Mesh;
use std::collections::HashMap;
use std::sync::Arc;

fn finite3(v: Vec3) -> bool {
    v.is_finite()
}

/// Replaces each non-finite colour or number of `m` by the default's, naming each in `what`.
fn material(m: &Material, what: &mut Vec<&'static str>) -> Option<Material> {
    let d = Material::default();
    let mut out = m.clone();
    let mut fix3 = |v: &mut Vec3, def: Vec3, name: &'static str| {
        if !finite3(*v) {
            *v = def;
            what.push(name);
        }
    };
    fix3(&mut out.specular, d.specular, "specular colour");
    fix3(&mut out.emission, Vec3::ZERO, "emission");
    fix3(&mut out.cool, d.cool, "cool colour");
    fix3(&mut out.warm, d.warm, "warm colour");
    fix3(&mut out.reflectivity, Vec3::ZERO, "reflectivity");
    if !out.base_color.is_finite() {
        out.base_color = d.base_color;
        what.push("base colour");
    }
    let mut fix1 = |v: &mut f32, def: f32, name: &'static str| {
        if !v.is_finite() {
            *v = def;
            what.push(name);
        }
    };
    fix1(&mut out.shininess, d.shininess, "shininess");
    fix1(&mut out.gooch_alpha, d.gooch_alpha, "Gooch alpha");
    fix1(&mut out.gooch_beta, d.gooch_beta, "Gooch beta");
    (!what.is_empty()).then_some(out)
}

/// A light with a non-finite colour, intensity, position, direction or range cannot light
/// anything sensibly: it is left out.
fn light_is_finite(l: &Light) -> bool {
    finite3(l.color)
        && l.intensity.is_finite()
        && finite3(l.position)
        && finite3(l.direction)
        && l.range.is_none_or(|r| !r.is_nan())
}

/// Replaces the non-finite entries of `m`'s attributes: normals are made again from the
/// triangles, texture coordinates become 0, colours white, and tangents are dropped (made
/// again where a normal map needs them). Returns the attributes replaced.
fn mesh(m: &Mesh) -> Option<(Mesh, Vec<&'static str>)> {
    // Almost every mesh is finite: looked at first (in parallel), copied only to be fixed.
    use rayon::prelude::*;
    fn all_finite<T: Sync>(a: &[T], ok: impl Fn(&T) -> bool + Sync) -> bool {
        a.par_chunks(4096).all(|c| c.iter().all(&ok))
    }
    let finite = m
        .normals
        .as_deref()
        .is_none_or(|n| all_finite(n, |v| v.is_finite()))
        && m.tangents
            .as_deref()
            .is_none_or(|t| all_finite(t, |v| v.is_finite()))
        && m.uvs.iter().all(|set| all_finite(set, |q| q.is_finite()))
        && m.colors
            .as_deref()
            .is_none_or(|c| all_finite(c, |v| v.is_finite()));
    if finite {
        return None;
    }
    let mut what = Vec::new();
    let mut out = m.clone();
    if out
        .normals
        .as_ref()
        .is_some_and(|n| !n.iter().all(|v| v.is_finite()))
    {
        out.normals = None;
        out.ensure_normals();
        what.push("normals");
    }
    let mut uv_bad = false;
    for set in &mut out.uvs {
        for q in set.iter_mut().filter(|q| !q.is_finite()) {
            *q = crate::math::Vec2::ZERO;
            uv_bad = true;
        }
    }
    if uv_bad {
        what.push("texture coordinates");
    }
    if let Some(c) = &mut out.colors {
        let mut bad = false;
        for v in c.iter_mut().filter(|v| !v.is_finite()) {
            *v = Vec4::ONE;
            bad = true;
        }
        if bad {
            what.push("vertex colours");
        }
    }
    if out
        .tangents
        .as_ref()
        .is_some_and(|t| !t.iter().all(|v| v.is_finite()))
    {
        out.tangents = None;
        what.push("tangents");
    }
    (!what.is_empty()).then_some((out, what))
}

impl DrawList {
    /// Replaces the non-finite values of materials, lights and vertex attributes (see the
    /// module notes); each shared material or mesh is fixed once. Returns a warning for each.
    pub fn make_finite(&mut self) -> Vec<String> {
        let mut warnings = Vec::new();
        let mut k = 0;
        self.lights.retain(|l| {
            let ok = light_is_finite(l);
            if !ok {
                let name = if l.name.is_empty() {
                    format!("light {k}")
                } else {
                    format!("light {k} ('{}')", l.name)
                };
                warnings.push(format!(
                    "{name}: a colour, intensity, position, direction or range is not finite (NaN, or too large for f32): left out"
                ));
            }
            k += 1;
            ok
        });
        let mut materials: HashMap<*const Material, Arc<Material>> = HashMap::new();
        let mut meshes: HashMap<*const Mesh, Arc<Mesh>> = HashMap::new();
        for inst in &mut self.instances {
            let mp = Arc::as_ptr(&inst.material);
            let fixed = materials.entry(mp).or_insert_with(|| {
                let mut what = Vec::new();
                match material(&inst.material, &mut what) {
                    Some(m) => {
                        warnings.push(format!(
                            "material '{}': {} not finite (NaN, or too large for f32): the default used",
                            inst.material.name,
                            what.join(", ")
                        ));
                        Arc::new(m)
                    }
                    None => inst.material.clone(),
                }
            });
            inst.material = fixed.clone();
            let mp = Arc::as_ptr(&inst.mesh);
            let fixed = meshes.entry(mp).or_insert_with(|| match mesh(&inst.mesh) {
                Some((m, what)) => {
                    let name = if inst.mesh.name.is_empty() {
                        "a mesh".to_string()
                    } else {
                        format!("mesh '{}'", inst.mesh.name)
                    };
                    warnings.push(format!(
                        "{name}: {} not finite (NaN, or too large for f32): replaced",
                        what.join(", ")
                    ));
                    Arc::new(m)
                }
                None => inst.mesh.clone(),
            });
            inst.mesh = fixed.clone();
        }
        warnings
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Mat4;
    use crate::mesh::generate;
    use crate::scene::Instance;

    #[test]
    fn non_finite_values_are_replaced_once_with_a_warning_each() {
        let mut cube = generate::cube(1.0);
        cube.colors = Some(vec![Vec4::ONE; cube.positions.len()]);
        cube.colors.as_mut().unwrap()[3] = Vec4::splat(f32::NAN);
        cube.normals.as_mut().unwrap()[0] = Vec3::splat(f32::INFINITY);
        let mesh = Arc::new(cube);
        let mat = Arc::new(Material {
            name: "hot".into(),
            base_color: Vec4::new(f32::INFINITY, 0.0, 0.0, 1.0),
            ..Default::default()
        });
        let inst = Instance::new(mesh.clone(), mat.clone(), Mat4::IDENTITY);
        let mut dl = DrawList {
            instances: vec![inst.clone(), inst],
            lights: vec![
                Light {
                    intensity: f32::INFINITY,
                    ..Default::default()
                },
                Light::default(),
            ],
            ..Default::default()
        };
        let w = dl.make_finite();
        assert_eq!(w.len(), 3, "{w:?}");
        assert!(w[0].starts_with("light 0:"), "{w:?}");
        assert!(w[1].contains("'hot': base colour"), "{w:?}");
        assert!(w[2].contains("normals, vertex colours"), "{w:?}");
        assert_eq!(dl.lights.len(), 1);
        // Both instances share the one fixed mesh and material.
        assert!(Arc::ptr_eq(&dl.instances[0].mesh, &dl.instances[1].mesh));
        let m = &dl.instances[0].mesh;
        assert!(m.normals.as_ref().unwrap().iter().all(|n| n.is_finite()));
        assert_eq!(m.colors.as_ref().unwrap()[3], Vec4::ONE);
        assert_eq!(
            dl.instances[1].material.base_color,
            Material::default().base_color
        );
        // Nothing left to fix.
        assert!(dl.make_finite().is_empty());
    }
}
