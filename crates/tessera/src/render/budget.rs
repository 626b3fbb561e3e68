//! The frame's memory budget: the large buffers a frame allocates are estimated from the draw
//! list and the settings before any is allocated, and a frame whose estimate passes
//! [`RenderSettings::max_memory`] is refused with an error naming the parts. A small file can
//! ask for a great deal (two hundred shadowed point lights, one mesh instanced fifty thousand
//! times): it is told so, rather than aborted by a failed allocation.

use super::{Backend, RenderSettings};
use crate::raster::setup::SetupTri;
use crate::raster::vertex_pool::Width;
use crate::scene::{DrawList, LightKind};
use crate::{Error, Result};

/// The most lights a frame may have: every sample evaluates each of them, so the cost grows
/// with their number times the samples (1024 lights at 960×540 is half a billion evaluations).
pub const MAX_LIGHTS: usize = 1024;

/// Bytes per triangle of the ray tracer's structures: the BVH's eight-lane leaf packets and
/// nodes (about 52 bytes for a million-triangle mesh: `bench --rays primary --json`) and the
/// world-space triangles and ids the shading reads.
const TRACE_BYTES_PER_TRIANGLE: u64 = 100;

/// Bytes per set-up triangle: the triangle and its references in the tiles' bins (about two on
/// average for small triangles).
fn setup_bytes() -> u64 {
    std::mem::size_of::<SetupTri>() as u64 + 8
}

/// A human-readable size.
pub(crate) fn bytes(b: u64) -> String {
    const G: f64 = (1u64 << 30) as f64;
    const M: f64 = (1u64 << 20) as f64;
    if b as f64 >= G {
        format!("{:.1} GiB", b as f64 / G)
    } else {
        format!("{:.0} MiB", (b as f64 / M).ceil())
    }
}

/// The frame's large buffers, each with what it is, in bytes. `visible` says which instances
/// the main pass draws (the shadow passes draw every instance), `width` what its vertex pool
/// keeps of each vertex.
pub(crate) fn estimate(
    dl: &DrawList,
    s: &RenderSettings,
    visible: &[bool],
    width: Width,
) -> Vec<(String, u64)> {
    let n = s.grid().unwrap_or(1) as u64;
    let (w, h) = (s.width as u64, s.height as u64);
    let mut parts = vec![(format!("the {w}×{h} frame"), w * h * 16)];
    let geometry = |inst: &crate::scene::Instance, width: Width| {
        inst.mesh.positions.len() as u64 * width.bytes_per_vertex() as u64
            + inst.mesh.indices.len() as u64 * setup_bytes()
    };
    let triangles: u64 = dl
        .instances
        .iter()
        .zip(visible)
        .filter(|(_, v)| **v)
        .map(|(i, _)| i.mesh.indices.len() as u64)
        .sum();
    match s.backend {
        Backend::Raster => {
            let main: u64 = dl
                .instances
                .iter()
                .zip(visible)
                .filter(|(_, v)| **v)
                .map(|(i, _)| geometry(i, width))
                .sum();
            parts.push((
                format!("{triangles} triangles set up for {n}×{n} samples a pixel"),
                main,
            ));
        }
        Backend::Raytrace => {
            let all: u64 = dl
                .instances
                .iter()
                .map(|i| i.mesh.indices.len() as u64)
                .sum();
            parts.push((
                format!("the ray tracer's structure over {all} triangles"),
                all * TRACE_BYTES_PER_TRIANGLE,
            ));
        }
    }
    // Shadow maps: one f32 depth per texel, six faces for a point light; each face's depth
    // pass sets up every instance (one pass at a time).
    let (mut maps, mut faces, mut texels) = (0u64, 0u64, 0u64);
    for l in &dl.lights {
        if let Some(st) = l.shadow.as_ref().or(s.shadows.as_ref()) {
            let f = if l.kind == LightKind::Point { 6 } else { 1 };
            maps += 1;
            faces += f;
            texels += f * st.resolution as u64 * st.resolution as u64;
        }
    }
    if maps > 0 && s.backend == Backend::Raster {
        parts.push((format!("{maps} shadow maps ({faces} faces)"), texels * 4));
        let pass: u64 = dl.instances.iter().map(|i| geometry(i, Width::Clip)).sum();
        parts.push(("a shadow map's depth pass".into(), pass));
    }
    parts
}

/// Refuses a frame whose estimate passes the budget, or that has more than [`MAX_LIGHTS`]
/// lights, before anything is allocated.
pub(crate) fn check(
    dl: &DrawList,
    s: &RenderSettings,
    visible: &[bool],
    width: Width,
) -> Result<()> {
    if dl.lights.len() > MAX_LIGHTS {
        return Err(Error::Parameter(format!(
            "the scene has {} lights; at most {MAX_LIGHTS} are shaded (each sample evaluates every light)",
            dl.lights.len()
        )));
    }
    let parts = estimate(dl, s, visible, width);
    let total: u64 = parts.iter().map(|p| p.1).sum();
    if total > s.max_memory {
        let list: Vec<String> = parts
            .iter()
            .filter(|p| p.1 > 0)
            .map(|(what, b)| format!("{what}: {}", bytes(*b)))
            .collect();
        return Err(Error::Parameter(format!(
            "the frame would need about {} ({}), more than the memory budget of {} (raise it with --max-memory, or ask for less)",
            bytes(total),
            list.join("; "),
            bytes(s.max_memory)
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Mat4, Vec3};
    use crate::mesh::generate;
    use crate::scene::light::ShadowSettings;
    use crate::scene::{Instance, Light, Material};
    use std::sync::Arc;

    #[test]
    fn shadowed_point_lights_and_instances_are_counted_before_allocating() {
        let sphere = Arc::new(generate::uv_sphere(1.0, 64, 32));
        let mat = Arc::new(Material::default());
        let mut dl = DrawList {
            instances: vec![Instance::new(sphere.clone(), mat.clone(), Mat4::IDENTITY)],
            ..Default::default()
        };
        let s = RenderSettings::default();
        assert!(check(&dl, &s, &[true], Width::All).is_ok());
        // 200 shadowed point lights at 2048²: 200 × 6 × 16 MiB.
        dl.lights = (0..200)
            .map(|k| Light {
                kind: LightKind::Point,
                position: Vec3::new(k as f32, 3.0, 0.0),
                shadow: Some(ShadowSettings {
                    resolution: 2048,
                    ..Default::default()
                }),
                ..Default::default()
            })
            .collect();
        let e = check(&dl, &s, &[true], Width::All).unwrap_err().to_string();
        assert!(e.contains("200 shadow maps (1200 faces): 18.8 GiB"), "{e}");
        // Fifty thousand instances of the sphere: 200 million triangles.
        dl.lights.clear();
        let triangles = sphere.indices.len() * 50_000;
        dl.instances = vec![Instance::new(sphere, mat, Mat4::IDENTITY); 50_000];
        let all = vec![true; 50_000];
        let e = check(&dl, &s, &all, Width::All).unwrap_err().to_string();
        assert!(e.contains(&format!("{triangles} triangles set up")), "{e}");
        // Culled instances cost nothing; a larger budget lets it through.
        let few: Vec<bool> = (0..50_000).map(|k| k < 10).collect();
        assert!(check(&dl, &s, &few, Width::All).is_ok());
        let big = RenderSettings {
            max_memory: u64::MAX,
            ..s
        };
        assert!(check(&dl, &big, &all, Width::All).is_ok());
    }
}
