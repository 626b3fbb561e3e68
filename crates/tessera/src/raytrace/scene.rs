//! The scene as the ray tracer sees it: every instance's vertices through the same vertex
//! stage as the rasterizer's (world positions, normals, UVs, tangents, colours, Gouraud's
//! vertex light), its triangles in one spatial structure, and each instance's material as the frame
//! resolves it.

use crate::accel::RayQuery;
use crate::math::Vec3;
use crate::raster::vertex_pool::VertexPool;
use crate::render::view::View;
use crate::render::RenderSettings;
use crate::scene::{DrawList, Material};
use crate::shading::SurfaceNeeds;
use crate::Result;
use rayon::prelude::*;

/// A triangle of the scene: its corners in the vertex pool and its instance.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TriRef {
    pub(crate) v: [u32; 3],
    pub(crate) instance: u32,
}

pub(crate) struct TraceScene<'a> {
    pub(crate) dl: &'a DrawList,
    pub(crate) s: &'a RenderSettings,
    pub(crate) view: View,
    /// Every instance's vertices after the vertex stage, one instance after another.
    pub(crate) pool: VertexPool,
    /// Every instance's triangles, in the order the BVH numbers them.
    pub(crate) tris: Vec<TriRef>,
    /// The spatial structure over `tris` (the frame's choice of BVH, grid or k-d tree).
    pub(crate) accel: std::sync::Arc<dyn RayQuery>,
    /// Per instance, its material with the frame's overrides applied, and what its surface
    /// points need.
    pub(crate) materials: Vec<Material>,
    pub(crate) needs: Vec<SurfaceNeeds>,
    /// Per light, whether it casts shadows (its own shadow set-up, or the frame's).
    pub(crate) shadowed: Vec<bool>,
    /// The scene's size (the radius of its bounds), for offsetting rays off surfaces.
    pub(crate) scale: f32,
    /// The environment's luminance distribution, when its light is integrated by sampling.
    pub(crate) env_sampler: Option<super::environment::EnvSampler>,
}

impl<'a> TraceScene<'a> {
    pub(crate) fn new(dl: &'a DrawList, s: &'a RenderSettings, view: View) -> Result<Self> {
        let materials = crate::render::resolve_materials(dl, s);
        let needs: Vec<SurfaceNeeds> = materials
            .iter()
            .map(|m| SurfaceNeeds::of(m, dl.environment.as_deref(), true))
            .collect();
        // The vertex stage's clip position is not used: any matrix does.
        let proj = crate::math::Mat4::IDENTITY;
        let width = dl
            .instances
            .iter()
            .zip(&needs)
            .map(|(inst, needs)| crate::render::pool_width(inst, needs))
            .max()
            .unwrap_or(crate::raster::Width::Surface)
            // The uv output (`--aov uv`) reads UV set 0 of every hit.
            .max(crate::raster::Width::Surface);
        let mut pool = VertexPool::new(width);
        let mut tris: Vec<TriRef> = Vec::new();
        for (k, inst) in dl.instances.iter().enumerate() {
            let base = pool.len() as u32;
            let (mat, gouraud) = (&materials[k], needs[k].vertex_light);
            pool.par_extend(inst.mesh.positions.len(), |i| {
                crate::render::vertex::vertex_stage(
                    inst, mat, i, &proj, &view, gouraud, &dl.lights, s.ambient,
                )
            });
            tris.par_extend(inst.mesh.indices.par_iter().map(|t| TriRef {
                v: t.map(|i| base + i),
                instance: k as u32,
            }));
        }
        // The structure over the world-space triangles, or the last frame's when it was built
        // over the same ones.
        let accel = super::cache::structure(s.accel, dl, || {
            let corners: Vec<[Vec3; 3]> = tris
                .par_iter()
                .map(|t| t.v.map(|i| pool.position(i as usize)))
                .collect();
            crate::accel::build(s.accel, &corners)
        })?;
        let shadowed = dl
            .lights
            .iter()
            .map(|l| l.shadow.is_some() || s.shadows.is_some())
            .collect();
        let b = accel.bounds();
        let scale = if b.is_empty() {
            1.0
        } else {
            b.radius().max(1e-20)
        };
        let env_sampler = match dl.environment.as_deref() {
            Some(env) if env.diffuse && s.env_samples > 0 => {
                Some(super::environment::EnvSampler::new(env))
            }
            _ => None,
        };
        Ok(TraceScene {
            env_sampler,
            dl,
            s,
            view,
            pool,
            tris,
            accel,
            materials,
            needs,
            shadowed,
            scale,
        })
    }

    /// How far a ray leaving a surface at p starts off it: a millionth of the scene's size
    /// plus a few float steps of p's own coordinates, so that it does not hit the surface it
    /// leaves through rounding.
    #[inline]
    pub(crate) fn offset(&self, p: Vec3) -> f32 {
        self.scale * 1e-6 + p.abs().max_element() * 4e-7
    }
}
