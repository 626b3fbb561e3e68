//! Primary-ray queries without shading, for measuring the spatial structure alone: the
//! scene's triangles in world space, the camera ray of every pixel centre, and a closest-hit
//! query for each (the throughput `tessera bench --rays primary` reports, and what a
//! comparison with another ray tracer feeds both).

use crate::accel::{Ray, RayQuery};
use crate::math::Vec3;
use crate::render::view::View;
use crate::render::RenderSettings;
use crate::scene::{DrawList, PlacedCamera};
use rayon::prelude::*;

/// Every instance's triangles, their corners in world space, one instance after another.
pub fn world_triangles(dl: &DrawList) -> Vec<[Vec3; 3]> {
    let mut out = Vec::with_capacity(dl.triangle_count());
    for inst in &dl.instances {
        let m = inst.mesh.as_ref();
        out.par_extend(
            m.indices
                .par_iter()
                .map(|t| t.map(|i| inst.model.transform_point3(m.positions[i as usize]))),
        );
    }
    out
}

/// The camera ray through the centre of every pixel of a `s.width`×`s.height` frame, row by
/// row from the top left, from the near plane to the far one.
pub fn camera_rays(camera: &PlacedCamera, s: &RenderSettings) -> Vec<Ray> {
    let (view, _) = View::of_frame(camera, s, 1);
    let w = s.width as usize;
    (0..w * s.height as usize)
        .into_par_iter()
        .map(|i| {
            let (x, y) = ((i % w) as f32 + 0.5, (i / w) as f32 + 0.5);
            view.camera_ray(x, y).ray
        })
        .collect()
}

/// The closest hit of every ray (in parallel chunks on the current thread pool); returns how
/// many hit something.
pub fn trace_closest(query: &dyn RayQuery, rays: &[Ray]) -> usize {
    rays.par_chunks(1024)
        .map(|c| c.iter().filter(|r| query.closest(r).is_some()).count())
        .sum()
}
