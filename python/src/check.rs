//! `check` and `repair`: the topology report of `tessera check --json` (§12.1.1), and the
//! repair of `tessera repair`, on a scene's meshes or on arrays.

use crate::build::NativeScene;
use crate::py_err;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use tessera::io::Limits;
use tessera::math::Vec3;
use tessera::mesh::Mesh;

/// Every mesh's triangles in world space, as one mesh: a file's instances with the file's own
/// vertices (read again without the normals a render makes, which split vertices at creases,
/// as `tessera check` reads it), then the meshes added from arrays as they were given.
fn whole(scene: &NativeScene) -> PyResult<Mesh> {
    let mut all = Mesh::default();
    let reread = match &scene.source {
        Some(path) => {
            let limits = Limits {
                make_normals: false,
                ..scene.limits
            };
            Some(crate::build::read(path, &limits)?.0)
        }
        None => None,
    };
    let instances = match &reread {
        Some(s) => &s.draw.instances[..],
        None => &scene.scene.draw.instances[..scene.loaded_instances],
    };
    let loaded = instances.iter().map(|inst| (&*inst.mesh, inst.model));
    let given = scene.given.iter().map(|(m, t)| (m, *t));
    for (mesh, model) in loaded.chain(given) {
        let base = all.positions.len() as u32;
        all.positions
            .extend(mesh.positions.iter().map(|&p| model.transform_point3(p)));
        all.indices
            .extend(mesh.indices.iter().map(|t| t.map(|i| i + base)));
    }
    Ok(all)
}

fn surface_area(m: &Mesh) -> f64 {
    m.indices
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| m.positions[i as usize].as_dvec3());
            0.5 * (b - a).cross(c - a).length()
        })
        .sum()
}

/// The report as JSON text: the fields of `tessera check --json`.
#[pyfunction]
#[pyo3(signature = (scene, weld=false))]
pub(crate) fn check(py: Python<'_>, scene: PyRef<'_, NativeScene>, weld: bool) -> PyResult<String> {
    let all = whole(&scene)?;
    py.detach(|| -> Result<String, tessera::Error> {
        let (r, crossing) = tessera::mesh::check(&all, weld)?;
        let mut j =
            serde_json::to_value(&r).map_err(|e| tessera::Error::Parameter(e.to_string()))?;
        j["welded"] = weld.into();
        j["self_intersections"] = crossing.len().into();
        j["surface_area"] = surface_area(&all).into();
        Ok(j.to_string())
    })
    .map_err(py_err)
}

fn vec3_bytes(v: &[Vec3]) -> Vec<u8> {
    v.iter()
        .flat_map(|p| p.to_array())
        .flat_map(f32::to_le_bytes)
        .collect()
}

/// Repairs the scene's meshes taken as one (weld, drop degenerate and duplicate triangles,
/// orient consistently and outward, optionally split non-manifold vertices and close holes);
/// returns the repaired positions (f32 × 3) and faces (u32 × 3) as bytes, and what was done
/// as JSON text.
#[pyfunction]
#[pyo3(signature = (scene, weld=true, split_nonmanifold=false, fill_holes=false, max_hole_edges=None))]
pub(crate) fn repair(
    py: Python<'_>,
    scene: PyRef<'_, NativeScene>,
    weld: bool,
    split_nonmanifold: bool,
    fill_holes: bool,
    max_hole_edges: Option<usize>,
) -> PyResult<(Py<PyBytes>, Py<PyBytes>, String)> {
    let all = whole(&scene)?;
    let options = tessera::mesh::repair::RepairOptions {
        weld,
        split_nonmanifold,
        fill_holes,
        max_hole_edges,
    };
    let (positions, faces, report) = py.detach(|| {
        let fixed = tessera::mesh::repair::repair_with(&all, None, &options);
        let r = &fixed.report;
        let report = serde_json::json!({
            "vertices_merged": r.vertices_merged,
            "degenerate_removed": r.degenerate_removed,
            "duplicates_removed": r.duplicates_removed,
            "flipped_for_consistency": r.flipped_for_consistency,
            "flipped_outward": r.flipped_outward,
            "non_orientable_components": r.non_orientable_components,
            "vertices_split": r.vertices_split,
            "unused_removed": r.unused_removed,
            "holes_filled": r.holes_filled,
            "hole_triangles": r.hole_triangles,
            "holes_left": r.holes_left,
        });
        // One vertex per position: the faces index the welded positions.
        let faces: Vec<u8> = fixed
            .mesh
            .indices
            .iter()
            .flat_map(|t| t.map(|v| fixed.position_of[v as usize]))
            .flat_map(u32::to_le_bytes)
            .collect();
        (vec3_bytes(&fixed.positions), faces, report.to_string())
    });
    Ok((
        PyBytes::new(py, &positions).unbind(),
        PyBytes::new(py, &faces).unbind(),
        report,
    ))
}
