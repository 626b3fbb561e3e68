//! Arbitrary output variables: what the camera sees at each pixel besides its colour, for
//! compositing and for datasets (depth, normals, positions, texture coordinates, which object
//! and which material, and coverage). They come from rays through the scene's BVH, whichever
//! backend shades the colour: the pixel centre's ray for the surface values, and one ray at
//! each sample of the pixel's N×N grid (the places the rasterizer samples) for coverage.
//!
//! Where no surface is: depth +∞, ids −1, the vectors 0, coverage 0.

use super::scene::TraceScene;
use crate::math::{Vec2, Vec3};
use crate::mode::modes;
use crate::raster::vertex::var;
use crate::render::view::View;
use crate::render::RenderSettings;
use crate::scene::{DrawList, PlacedCamera};
use crate::Result;
use rayon::prelude::*;

modes! {
    /// One output variable, by the name `--aov` and the scene file give it.
    pub enum Aov ("AOV") {
        /// Distance along the view axis to the surface (EXR channel `Z`).
        Depth = "depth" | "z",
        /// The interpolated vertex normal (the plane's where the mesh has none), world space,
        /// unit length, facing the camera (`N.X N.Y N.Z`).
        Normal = "normal" | "n",
        /// The surface point in world space (`P.X P.Y P.Z`).
        Position = "position" | "p",
        /// UV set 0 (`uv.U uv.V`).
        Uv = "uv",
        /// The index of the instance in the draw list (`id.instance`).
        Instance = "instance",
        /// The index of the material, in the order of first use (`id.material`).
        Material = "material",
        /// The share of the pixel's samples that see a surface (`A`).
        Coverage = "coverage" | "alpha" | "mask",
    }
}

impl Aov {
    /// The EXR channel names, in order.
    pub fn channels(self) -> &'static [&'static str] {
        match self {
            Aov::Depth => &["Z"],
            Aov::Normal => &["N.X", "N.Y", "N.Z"],
            Aov::Position => &["P.X", "P.Y", "P.Z"],
            Aov::Uv => &["uv.U", "uv.V"],
            Aov::Instance => &["id.instance"],
            Aov::Material => &["id.material"],
            Aov::Coverage => &["A"],
        }
    }
}

/// The output variables of one frame: per AOV, its channels, each a row-major image (row 0
/// at the top, as the colour frame).
#[derive(Clone, Debug, Default)]
pub struct AovImage {
    pub width: u32,
    pub height: u32,
    pub layers: Vec<(Aov, Vec<Vec<f32>>)>,
}

impl AovImage {
    /// The channels of `aov`, if it was asked for.
    pub fn get(&self, aov: Aov) -> Option<&[Vec<f32>]> {
        self.layers
            .iter()
            .find(|(a, _)| *a == aov)
            .map(|(_, c)| c.as_slice())
    }
}

/// What the centre ray of one pixel found.
#[derive(Clone, Copy, Default)]
struct PixelValues {
    depth: f32,
    normal: Vec3,
    position: Vec3,
    uv: Vec2,
    instance: f32,
    material: f32,
    coverage: f32,
}

/// Renders the AOVs `aovs` of the frame `dl` seen from `camera` with settings `s` (its size
/// and sample grid).
pub fn render_aovs(
    dl: &DrawList,
    camera: &PlacedCamera,
    s: &RenderSettings,
    aovs: &[Aov],
) -> Result<AovImage> {
    let n = s.grid()?;
    let (view, _) = View::of_frame(camera, s, n);
    let scene = TraceScene::new(dl, s, view)?;
    // Materials numbered by first use (instances share an Arc when they share a material).
    let mut seen: Vec<*const crate::scene::Material> = Vec::new();
    let material_id: Vec<f32> = dl
        .instances
        .iter()
        .map(|inst| {
            let key = std::sync::Arc::as_ptr(&inst.material);
            let i = seen.iter().position(|&p| p == key).unwrap_or_else(|| {
                seen.push(key);
                seen.len() - 1
            });
            i as f32
        })
        .collect();
    let forward = camera
        .world_from_camera
        .transform_vector3(-Vec3::Z)
        .normalize_or(-Vec3::Z);
    let eye = camera.world_from_camera.transform_point3(Vec3::ZERO);
    let want_coverage = aovs.contains(&Aov::Coverage);
    let (w, h) = (s.width as usize, s.height as usize);
    let pixels: Vec<PixelValues> = (0..w * h)
        .into_par_iter()
        .map(|k| {
            let (px, py) = ((k % w) as u32, (k / w) as u32);
            let centre = ((px as f32 + 0.5) * n as f32, (py as f32 + 0.5) * n as f32);
            let mut v = PixelValues {
                depth: f32::INFINITY,
                instance: -1.0,
                material: -1.0,
                ..Default::default()
            };
            let rd = scene.view.camera_ray(centre.0, centre.1);
            if let Some(hit) = scene.accel.closest(&rd.ray) {
                let tri = &scene.tris[hit.triangle as usize];
                let c = scene.pool.corners(tri.v);
                let wts = hit.weights;
                let interp = |at: usize| {
                    c[0].get3(at) * wts[0] + c[1].get3(at) * wts[1] + c[2].get3(at) * wts[2]
                };
                let p = interp(var::POS);
                let (p0, p1, p2) = (
                    c[0].get3(var::POS),
                    c[1].get3(var::POS),
                    c[2].get3(var::POS),
                );
                let g = (p1 - p0).cross(p2 - p0).normalize_or_zero();
                let mut nrm = interp(var::NORMAL).try_normalize().unwrap_or(g);
                let d = rd.ray.dir;
                if nrm.dot(d) > 0.0 {
                    nrm = -nrm;
                }
                let uv = |at: usize| {
                    c[0].var[at] * wts[0] + c[1].var[at] * wts[1] + c[2].var[at] * wts[2]
                };
                v.depth = (p - eye).dot(forward);
                v.normal = nrm;
                v.position = p;
                v.uv = Vec2::new(uv(var::UV0), uv(var::UV0 + 1));
                v.instance = tri.instance as f32;
                v.material = material_id[tri.instance as usize];
            }
            if want_coverage {
                let mut hits = 0u32;
                for j in 0..n {
                    for i in 0..n {
                        let (sx, sy) = ((px * n + i) as f32 + 0.5, (py * n + j) as f32 + 0.5);
                        let rd = scene.view.camera_ray(sx, sy);
                        hits += u32::from(scene.accel.closest(&rd.ray).is_some());
                    }
                }
                v.coverage = hits as f32 / (n * n) as f32;
            }
            v
        })
        .collect();
    let layers = aovs
        .iter()
        .map(|&aov| {
            let take = |f: &dyn Fn(&PixelValues) -> f32| pixels.iter().map(f).collect::<Vec<f32>>();
            let channels = match aov {
                Aov::Depth => vec![take(&|p| p.depth)],
                Aov::Normal => vec![
                    take(&|p| p.normal.x),
                    take(&|p| p.normal.y),
                    take(&|p| p.normal.z),
                ],
                Aov::Position => vec![
                    take(&|p| p.position.x),
                    take(&|p| p.position.y),
                    take(&|p| p.position.z),
                ],
                Aov::Uv => vec![take(&|p| p.uv.x), take(&|p| p.uv.y)],
                Aov::Instance => vec![take(&|p| p.instance)],
                Aov::Material => vec![take(&|p| p.material)],
                Aov::Coverage => vec![take(&|p| p.coverage)],
            };
            (aov, channels)
        })
        .collect();
    Ok(AovImage {
        width: s.width,
        height: s.height,
        layers,
    })
}
