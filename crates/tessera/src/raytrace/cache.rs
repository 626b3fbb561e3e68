//! The last frame's spatial structure, kept for the next frame of the same geometry.
//!
//! A structure depends only on the world-space triangles: the instances' meshes and model
//! matrices, and the structure's kind. Frames that change only the camera, the lights, the
//! materials or the settings (a benchmark's frames, a turntable, many views of one model)
//! reuse it instead of building it again. Meshes are recognised by their `Arc`'s allocation,
//! held through a `Weak`: while the cache holds one, `Arc::get_mut` refuses to hand out the
//! mesh for changing and `Arc::make_mut` moves it to a new allocation, so a mesh with the
//! same allocation, still alive, is the same mesh. One structure is kept (the last built);
//! [`clear`] drops it.

use crate::accel::{AccelKind, RayQuery};
use crate::mesh::Mesh;
use crate::scene::DrawList;
use std::sync::{Arc, Mutex, Weak};

struct Entry {
    kind: AccelKind,
    instances: Vec<(Weak<Mesh>, [u32; 16])>,
    accel: Arc<dyn RayQuery>,
}

/// A cache of one structure.
pub(crate) struct Cache(Mutex<Option<Entry>>);

/// The renderer's cache.
static LAST: Cache = Cache(Mutex::new(None));

fn same(e: &Entry, kind: AccelKind, dl: &DrawList) -> bool {
    e.kind == kind
        && e.instances.len() == dl.instances.len()
        && e.instances.iter().zip(&dl.instances).all(|((w, m), inst)| {
            std::ptr::eq(w.as_ptr(), Arc::as_ptr(&inst.mesh))
                && w.strong_count() > 0
                && *m == matrix_bits(&inst.model)
        })
}

fn matrix_bits(m: &crate::math::Mat4) -> [u32; 16] {
    m.to_cols_array().map(f32::to_bits)
}

impl Cache {
    /// The structure of kind `kind` over `dl`'s triangles: the cached one when it was built
    /// for the same meshes and matrices, else `build()`'s, which is then cached.
    pub(crate) fn structure(
        &self,
        kind: AccelKind,
        dl: &DrawList,
        build: impl FnOnce() -> crate::Result<Box<dyn RayQuery>>,
    ) -> crate::Result<Arc<dyn RayQuery>> {
        let mut last = self.0.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(e) = last.as_ref().filter(|e| same(e, kind, dl)) {
            return Ok(e.accel.clone());
        }
        // Drop the old structure before building the new one: both need not fit at once.
        *last = None;
        let accel: Arc<dyn RayQuery> = Arc::from(build()?);
        *last = Some(Entry {
            kind,
            instances: dl
                .instances
                .iter()
                .map(|i| (Arc::downgrade(&i.mesh), matrix_bits(&i.model)))
                .collect(),
            accel: accel.clone(),
        });
        Ok(accel)
    }

    fn clear(&self) {
        *self.0.lock().unwrap_or_else(|p| p.into_inner()) = None;
    }
}

/// [`Cache::structure`] of the renderer's cache.
pub(crate) fn structure(
    kind: AccelKind,
    dl: &DrawList,
    build: impl FnOnce() -> crate::Result<Box<dyn RayQuery>>,
) -> crate::Result<Arc<dyn RayQuery>> {
    LAST.structure(kind, dl, build)
}

/// Drops the structure the ray tracer keeps from its last frame (about 50 bytes a triangle
/// for the BVH).
pub fn clear() {
    LAST.clear();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Mat4, Vec3};
    use crate::scene::{Instance, Material};

    fn list(mesh: &Arc<Mesh>, at: f32) -> DrawList {
        DrawList {
            instances: vec![Instance::new(
                mesh.clone(),
                Arc::new(Material::default()),
                Mat4::from_translation(Vec3::X * at),
            )],
            ..Default::default()
        }
    }

    /// The same meshes and matrices reuse the structure; another matrix, kind or mesh builds
    /// anew, and so does a mesh changed through `Arc::make_mut`.
    #[test]
    fn reused_only_for_the_same_geometry() {
        let cache = Cache(Mutex::new(None));
        let structure = |k, dl: &DrawList, b| cache.structure(k, dl, b);
        let mut mesh = Arc::new(crate::mesh::generate::cube(1.0));
        let builds = std::cell::Cell::new(0);
        let build = || {
            builds.set(builds.get() + 1);
            crate::accel::build(AccelKind::Bvh, &[[Vec3::ZERO, Vec3::X, Vec3::Y]])
        };
        let a = structure(AccelKind::Bvh, &list(&mesh, 0.0), build).unwrap();
        let b = structure(AccelKind::Bvh, &list(&mesh, 0.0), build).unwrap();
        assert!(Arc::ptr_eq(&a, &b));
        assert_eq!(builds.get(), 1);
        structure(AccelKind::Bvh, &list(&mesh, 1.0), build).unwrap();
        assert_eq!(builds.get(), 2);
        structure(AccelKind::Grid, &list(&mesh, 1.0), build).unwrap();
        assert_eq!(builds.get(), 3);
        Arc::make_mut(&mut mesh).positions[0] = Vec3::splat(9.0);
        structure(AccelKind::Grid, &list(&mesh, 1.0), build).unwrap();
        assert_eq!(builds.get(), 4);
        cache.clear();
        structure(AccelKind::Grid, &list(&mesh, 1.0), build).unwrap();
        assert_eq!(builds.get(), 5);
    }
}
