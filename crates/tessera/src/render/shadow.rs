//! Shadow maps (§11.4.4): the scene's depth seen from a light, rendered by the same rasterizer
//! with no shading, and the lookup that decides whether a surface point is lit.
//!
//! - Directional lights get an orthographic map, spot lights a perspective one covering their
//!   cone, point lights a cube of six 90° perspective maps (faces chosen by the OpenGL cubemap
//!   rule of §11.2.1: the largest-magnitude coordinate of the direction from the light).
//! - Each texel stores the distance from the light's image plane to the nearest surface, along
//!   the light's view axis, so the text's test "lit if d − d_map < ε" is made in world units
//!   whatever the projection.
//! - Depths are reconstructed with nearest-neighbour lookups, as the text prescribes: one 0/1
//!   test per tap; percentage-closer filtering averages the 0/1 results of several taps.
//! - The shadow bias ε is a constant plus a slope-scaled term:
//!   ε = bias + slope_bias · t · tan θ · (1 + r), with t the world size of one shadow texel at
//!   the point, θ the angle between the surface normal and the direction to the light (tan θ
//!   capped at 10) and r the PCF kernel's reach in texels. A surface tilted away from the light
//!   spans more depth within one texel, and a PCF tap r texels away sees the receiver itself
//!   that much nearer the light, so both need a larger tolerance.

use super::shadow_lanes::box_count;
use super::{bin_triangles, setup_triangles, RenderStats};
use crate::math::{Aabb, Mat4, Vec2, Vec3, Vec4};
use crate::raster::clip::ClipVolume;
use crate::raster::setup::{DepthKey, Viewport};
use crate::raster::tile::rasterize_depth;
use crate::raster::vertex::{ClipVertex, NV};
use crate::raster::vertex_pool::Width;
use crate::scene::{DrawList, Light, LightKind, PlacedCamera};
use crate::shading::ShadowQuery;
use crate::Result;
use rayon::prelude::*;

pub use crate::scene::light::{Pcf, ShadowFit, ShadowSettings, MAX_SHADOW_RESOLUTION};

/// One depth image from the light.
#[derive(Clone, Debug)]
pub struct ShadowFace {
    /// World → the light's clip space (z/w ∈ [0, 1]).
    pub view_proj: Mat4,
    /// World → the light's view space (looking down −Z).
    pub view: Mat4,
    pub resolution: u32,
    /// Distance along the view axis of the nearest surface per texel, row 0 at the top
    /// (+∞ where nothing was drawn).
    pub depth: Vec<f32>,
    /// World size of one texel: at unit distance for a perspective face, everywhere for an
    /// orthographic one.
    pub texel: f32,
    pub perspective: bool,
}

/// A light's shadow map: one face, or six for a point light.
#[derive(Clone, Debug)]
pub struct ShadowMap {
    pub faces: Vec<ShadowFace>,
    pub settings: ShadowSettings,
    /// Point lights: the light's position (faces chosen by direction from it).
    pub cube_center: Option<Vec3>,
}

/// The bounding box of everything drawn, in world space.
pub fn scene_bounds(dl: &DrawList) -> Aabb {
    let mut b = Aabb::EMPTY;
    for inst in &dl.instances {
        let ib = inst.mesh.bounds_transformed(&inst.model);
        if !ib.is_empty() && ib.min.is_finite() && ib.max.is_finite() {
            b.grow_box(&ib);
        }
    }
    b
}

fn corners(b: &Aabb) -> [Vec3; 8] {
    std::array::from_fn(|k| {
        Vec3::new(
            if k & 1 == 0 { b.min.x } else { b.max.x },
            if k & 2 == 0 { b.min.y } else { b.max.y },
            if k & 4 == 0 { b.min.z } else { b.max.z },
        )
    })
}

/// An "up" vector not parallel to `dir`.
fn up_for(dir: Vec3) -> Vec3 {
    if dir.normalize_or_zero().y.abs() > 0.99 {
        Vec3::Z
    } else {
        Vec3::Y
    }
}

/// The six cube faces' view directions and up vectors, in the OpenGL face order +x −x +y −y
/// +z −z (the ups are those of OpenGL's cubemap convention; any fixed choice would do, since
/// a point is looked up through the same matrices it was rendered with).
const CUBE_FACES: [(Vec3, Vec3); 6] = [
    (Vec3::X, Vec3::NEG_Y),
    (Vec3::NEG_X, Vec3::NEG_Y),
    (Vec3::Y, Vec3::Z),
    (Vec3::NEG_Y, Vec3::NEG_Z),
    (Vec3::Z, Vec3::NEG_Y),
    (Vec3::NEG_Z, Vec3::NEG_Y),
];

/// The cube face a direction falls on (the largest-magnitude coordinate, §11.2.1).
#[inline]
fn cube_face(d: Vec3) -> usize {
    let a = d.abs();
    if a.x >= a.y && a.x >= a.z {
        usize::from(d.x < 0.0)
    } else if a.y >= a.z {
        2 + usize::from(d.y < 0.0)
    } else {
        4 + usize::from(d.z < 0.0)
    }
}

/// Depth range [near, far] along `forward` from `eye` that holds the box, padded a little.
fn depth_range(eye: Vec3, forward: Vec3, b: &Aabb) -> (f32, f32) {
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for c in corners(b) {
        let d = (c - eye).dot(forward);
        lo = lo.min(d);
        hi = hi.max(d);
    }
    let pad = (hi - lo).max(1e-3) * 0.01;
    (lo - pad, hi + pad)
}

/// The light's projections: (view, projection, perspective) per face.
fn light_projections(
    light: &Light,
    st: &ShadowSettings,
    bounds: &Aabb,
    camera: Option<(&PlacedCamera, f32)>,
) -> Vec<(Mat4, Mat4, bool)> {
    match light.kind {
        LightKind::Directional => {
            let l = -light.direction.normalize_or(Vec3::NEG_Y);
            let (center, half, dist, near, far) = match st.fit {
                ShadowFit::Explicit {
                    center,
                    half_extent,
                    distance,
                    near,
                    far,
                } => (center, half_extent, distance, near, far),
                ShadowFit::Scene => {
                    let c = bounds.center();
                    let r = bounds.radius().max(1e-3);
                    (c, r * 1.01, r * 2.0, r * 0.98, r * 3.02)
                }
                ShadowFit::View => {
                    let clipped = camera
                        .map(|(cam, aspect)| view_part(bounds, cam, aspect))
                        .unwrap_or(*bounds);
                    // A square around the visible box's corners, in the light's frame.
                    let c = clipped.center();
                    let r = bounds.radius().max(1e-3);
                    let eye = c + l * r * 2.0;
                    let view = Mat4::look_at_rh(eye, c, up_for(l));
                    let mut half = 0.0f32;
                    for k in corners(&clipped) {
                        let q = view.transform_point3(k);
                        half = half.max(q.x.abs()).max(q.y.abs());
                    }
                    let (n, f) = depth_range(eye, -l, bounds);
                    (c, half.max(1e-3) * 1.01, r * 2.0, n, f)
                }
            };
            let eye = center + l * dist;
            let view = Mat4::look_at_rh(eye, center, up_for(l));
            let proj = Mat4::orthographic_rh(-half, half, -half, half, near, far);
            vec![(view, proj, false)]
        }
        LightKind::Spot { outer, .. } => {
            let fwd = light.direction.normalize_or(Vec3::NEG_Y);
            let view = Mat4::look_at_rh(light.position, light.position + fwd, up_for(fwd));
            let (n, f) = depth_range(light.position, fwd, bounds);
            let far = f.max(1e-2);
            let near = n.max(far * 1e-4);
            let fov = (2.0 * outer + 0.02).min(3.0);
            vec![(view, Mat4::perspective_rh(fov, 1.0, near, far), true)]
        }
        LightKind::Point => {
            let p = light.position;
            let mut far = 1e-2f32;
            for c in corners(bounds) {
                far = far.max((c - p).length() * 1.01);
            }
            let near = (far * 1e-4).max(1e-4);
            CUBE_FACES
                .iter()
                .map(|&(dir, up)| {
                    let view = Mat4::look_at_rh(p, p + dir, up);
                    (
                        view,
                        Mat4::perspective_rh(std::f32::consts::FRAC_PI_2, 1.0, near, far),
                        true,
                    )
                })
                .collect()
        }
    }
}

/// The part of box `b` the camera can see: the box of b's corners and the camera frustum's
/// corners (far plane pulled in to the box), clipped to b.
fn view_part(b: &Aabb, cam: &PlacedCamera, aspect: f32) -> Aabb {
    let proj = cam.camera.projection_matrix(aspect);
    let inv = (proj * cam.world_from_camera.inverse()).inverse();
    if !inv.is_finite() {
        return *b;
    }
    let mut out = Aabb::EMPTY;
    for k in 0..8 {
        let ndc = Vec4::new(
            if k & 1 == 0 { -1.0 } else { 1.0 },
            if k & 2 == 0 { -1.0 } else { 1.0 },
            if k & 4 == 0 { 0.0 } else { 0.999_999 },
            1.0,
        );
        let w = inv * ndc;
        if w.w.abs() < 1e-12 {
            return *b;
        }
        let p = (w / w.w).truncate();
        out.grow(p.clamp(b.min, b.max));
    }
    if out.is_empty() {
        *b
    } else {
        out
    }
}

/// Renders the shadow map of `light` (the depth pass: vertex transform, clipping, setup,
/// binning and depth test of the frame's rasterizer, with no shading).
pub fn render_shadow_map(
    dl: &DrawList,
    light: &Light,
    st: &ShadowSettings,
    camera: Option<(&PlacedCamera, f32)>,
) -> Result<ShadowMap> {
    st.validate()?;
    let bounds = scene_bounds(dl);
    let res = st.resolution;
    let faces = if bounds.is_empty() {
        Vec::new()
    } else {
        light_projections(light, st, &bounds, camera)
            .into_iter()
            .map(|(view, proj, perspective)| depth_pass(dl, view, proj, perspective, res))
            .collect::<Result<_>>()?
    };
    Ok(ShadowMap {
        faces,
        settings: *st,
        cube_center: (light.kind == LightKind::Point).then_some(light.position),
    })
}

/// Tile side of the depth pass, in texels.
const SHADOW_TILE: i32 = 64;

fn depth_pass(
    dl: &DrawList,
    view: Mat4,
    proj: Mat4,
    perspective: bool,
    res: u32,
) -> Result<ShadowFace> {
    let view_proj = proj * view;
    let vp = Viewport {
        width: res,
        height: res,
        depth: DepthKey::for_view(!perspective),
    };
    let vol = ClipVolume {
        gx: (res as f32 + 8192.0) / res as f32,
        gy: (res as f32 + 8192.0) / res as f32,
    };
    let mut pool = super::take_scratch(&super::SHADOW_SCRATCH, Width::Clip);
    let mut screen = super::take_screen();
    let mut offsets = Vec::with_capacity(dl.instances.len());
    let mut runs = Vec::with_capacity(dl.instances.len());
    let mut len = 0;
    for (k, inst) in dl.instances.iter().enumerate() {
        offsets.push(len as u32);
        let n = inst.mesh.positions.len();
        runs.push(super::VertexRun {
            instance: k,
            ids: 0..n,
            at: len,
        });
        len += n;
    }
    let models: Vec<_> = dl.instances.iter().map(|i| view_proj * i.model).collect();
    let stage = |k: usize, i: usize| ClipVertex {
        clip: models[k] * dl.instances[k].mesh.positions[i].extend(1.0),
        var: [0.0; NV],
    };
    super::vertex_pass(&mut pool, &mut screen, &runs, len, stage, &vp, &vol);
    let mut stats = RenderStats::default();
    // Every caster counts, in the light's view or not (its frustum is fitted to the scene).
    let all = vec![true; dl.instances.len()];
    let none: Vec<Option<super::cull::KeptClusters>> = dl.instances.iter().map(|_| None).collect();
    let tris = setup_triangles(
        &dl.instances,
        &all,
        &none,
        &mut pool,
        screen,
        &offsets,
        &vp,
        &vol,
        false,
        false,
        &mut stats,
    )?;
    let tiles = res.div_ceil(SHADOW_TILE as u32) as usize;
    let bins = bin_triangles(&tris, SHADOW_TILE, tiles, tiles);
    // The depth key back to distance along the view axis.
    let m = proj.to_cols_array_2d();
    let (a, b) = (m[2][2], m[3][2]);
    // (Branch-free over a row of keys, +∞ kept for empty texels, so that it runs in lanes.)
    let to_distance = move |row: &mut [f32]| {
        if perspective {
            // The key is −1/w, with w = −z_v = d.
            for z in row {
                let d = -1.0 / *z;
                *z = if z.is_finite() { d } else { *z };
            }
        } else {
            // z/w = a·z_v + b: d = (b − z)/a.
            for z in row {
                let d = (b - *z) / a;
                *z = if z.is_finite() { d } else { *z };
            }
        }
    };
    // Each band of tile rows is rasterized in place, depth only, and then turned from keys
    // into distances; every texel of a band is written, so the map needs no clearing first. Its
    // memory is the previous frame's, when there was one of this size.
    let mut depth = DEPTH_SCRATCH
        .with(|s| s.borrow_mut().pop())
        .unwrap_or_default();
    let len = (res * res) as usize;
    if depth.len() != len {
        depth.clear();
        depth.resize(len, f32::INFINITY);
    }
    let w = res as usize;
    depth
        .par_chunks_mut(w * SHADOW_TILE as usize)
        .enumerate()
        .for_each(|(band, rows)| {
            rows.fill(f32::INFINITY);
            let mut drawn = false;
            for tx in 0..tiles {
                let ti = band * tiles + tx;
                let bin = &bins[ti];
                if bin.is_empty() {
                    continue;
                }
                drawn = true;
                let r = super::tile_rect(ti, tiles, SHADOW_TILE, (res, res));
                rasterize_depth(r, &tris, bin, &mut rows[r.x0 as usize..], w);
            }
            if drawn {
                to_distance(rows);
            }
        });
    tris.recycle();
    super::put_scratch(&super::SHADOW_SCRATCH, pool);
    // World size of one texel: 2/(res·P00) at unit distance (perspective) or everywhere
    // (orthographic: P00 = 2/(right − left)).
    let texel = 2.0 / (res as f32 * m[0][0]);
    Ok(ShadowFace {
        view_proj,
        view,
        resolution: res,
        depth,
        texel,
        perspective,
    })
}

thread_local! {
    /// Depth images of the last frame's shadow maps, kept for their memory.
    pub(crate) static DEPTH_SCRATCH: std::cell::RefCell<Vec<Vec<f32>>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

/// A frame's shadow maps, one per light (None for a light that casts no shadow), as the
/// shading code's [`ShadowQuery`].
#[derive(Clone, Copy)]
pub(crate) struct ShadowMaps<'a>(pub(crate) &'a [Option<ShadowMap>]);

impl<'a> ShadowMaps<'a> {
    /// Light k's map, if it has one.
    #[inline]
    pub(crate) fn get(&self, k: usize) -> Option<&'a ShadowMap> {
        self.0.get(k).and_then(Option::as_ref)
    }
}

impl ShadowQuery for ShadowMaps<'_> {
    #[inline]
    fn visibility(&self, light: usize, p: Vec3, g: Vec3, l: Vec3) -> f32 {
        match self.get(light) {
            Some(m) => m.visibility(p, g, l),
            None => 1.0,
        }
    }
    #[inline]
    fn casts_shadows(&self, light: usize) -> bool {
        self.get(light).is_some()
    }
}

/// Gives the maps' depth images back for the next frame's shadow pass.
pub(crate) fn recycle(maps: Vec<Option<ShadowMap>>) {
    DEPTH_SCRATCH.with(|s| {
        let mut s = s.borrow_mut();
        for face in maps.into_iter().flatten().flat_map(|m| m.faces) {
            if s.len() < 12 {
                s.push(face.depth);
            }
        }
    });
}

/// A fixed 64-point Poisson-disk pattern in the unit disk (points at least ~0.2 apart), made
/// once by dart throwing with a fixed-seed generator, so results are deterministic.
fn poisson_disk() -> &'static [Vec2] {
    use std::sync::OnceLock;
    static DISK: OnceLock<Vec<Vec2>> = OnceLock::new();
    DISK.get_or_init(|| {
        let mut pts: Vec<Vec2> = Vec::with_capacity(64);
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = move || {
            // SplitMix64.
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
        };
        let mut min_d = 0.22f32;
        let mut tries = 0;
        while pts.len() < 64 {
            let c = Vec2::new(next() * 2.0 - 1.0, next() * 2.0 - 1.0);
            tries += 1;
            if tries > 20000 {
                min_d *= 0.9;
                tries = 0;
            }
            if c.length_squared() > 1.0 || pts.iter().any(|q| q.distance(c) < min_d) {
                continue;
            }
            pts.push(c);
        }
        pts
    })
}

impl ShadowMap {
    /// The fraction of the light reaching world point `p` with geometric normal `n` (unit,
    /// any side), `l` the unit vector toward the light: 1 lit, 0 shadowed, in between at a
    /// PCF-filtered boundary.
    #[inline]
    pub fn visibility(&self, p: Vec3, n: Vec3, l: Vec3) -> f32 {
        let face = match self.cube_center {
            Some(c) => match self.faces.get(cube_face(p - c)) {
                Some(f) => f,
                None => return 1.0,
            },
            None => match self.faces.first() {
                Some(f) => f,
                None => return 1.0,
            },
        };
        let clip = face.view_proj * p.extend(1.0);
        if clip.w <= 0.0 {
            return 1.0;
        }
        let ndc = clip.truncate() / clip.w;
        // Outside the map or beyond its far plane: lit (nothing there was rendered).
        if !(ndc.x >= -1.0 && ndc.x <= 1.0 && ndc.y >= -1.0 && ndc.y <= 1.0 && ndc.z <= 1.0) {
            return 1.0;
        }
        // Distance along the light's axis: minus the view-space z (the third row of the view
        // matrix dotted with p).
        let v = &face.view;
        let d = -(v.x_axis.z * p.x + v.y_axis.z * p.y + v.z_axis.z * p.z + v.w_axis.z);
        let st = &self.settings;
        let texel = if face.perspective {
            face.texel * d
        } else {
            face.texel
        };
        let tan_t = if st.slope_bias == 0.0 {
            0.0
        } else {
            let cos_t = n.dot(l).abs().clamp(1e-4, 1.0);
            ((1.0 - cos_t * cos_t).sqrt() / cos_t).min(10.0)
        };
        // A tap r texels away from the projected point sees the receiver itself up to
        // r·t·tan θ nearer the light, so the slope term grows with the kernel's reach.
        let reach = match st.pcf {
            Pcf::Box(k) => (k / 2) as f32,
            Pcf::Poisson { radius, .. } => radius,
        };
        let eps = st.bias.unwrap_or(texel) + st.slope_bias * texel * tan_t * (1.0 + reach);
        let res = face.resolution as f32;
        // Sample space: x right, y down (row 0 at the top), texel centres at half-integers.
        let sx = (ndc.x + 1.0) * 0.5 * res;
        let sy = (1.0 - ndc.y) * 0.5 * res;
        let last = face.resolution as i32 - 1;
        let test = |ix: i32, iy: i32| -> f32 {
            let (ix, iy) = (ix.clamp(0, last), iy.clamp(0, last));
            let d_map = face.depth[(iy * face.resolution as i32 + ix) as usize];
            // The text's test: lit if d − d_map < ε (written so that an empty texel, +∞, is lit).
            if d - eps <= d_map {
                1.0
            } else {
                0.0
            }
        };
        match st.pcf {
            Pcf::Box(k) => {
                let (cx, cy) = (sx.floor() as i32, sy.floor() as i32);
                box_count(face, k, (cx, cy), d - eps) as f32 / (k * k) as f32
            }
            Pcf::Poisson { taps, radius } => {
                let disk = poisson_disk();
                let mut lit = 0.0;
                for q in &disk[..taps as usize] {
                    let (x, y) = (sx + q.x * radius, sy + q.y * radius);
                    lit += test(x.floor() as i32, y.floor() as i32);
                }
                lit / taps as f32
            }
        }
    }
}

/// The shadow maps of a frame's lights (None for a light without shadows).
pub fn render_shadow_maps(
    dl: &DrawList,
    default: Option<&ShadowSettings>,
    camera: Option<(&PlacedCamera, f32)>,
) -> Result<Vec<Option<ShadowMap>>> {
    dl.lights
        .iter()
        .map(|light| match light.shadow.as_ref().or(default) {
            Some(st) => render_shadow_map(dl, light, st, camera).map(Some),
            None => Ok(None),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_face_follows_the_largest_coordinate() {
        assert_eq!(cube_face(Vec3::new(2.0, 1.0, -1.0)), 0);
        assert_eq!(cube_face(Vec3::new(-2.0, 1.0, -1.0)), 1);
        assert_eq!(cube_face(Vec3::new(0.1, 1.0, -0.5)), 2);
        assert_eq!(cube_face(Vec3::new(0.1, -1.0, -0.5)), 3);
        assert_eq!(cube_face(Vec3::new(0.1, 0.2, 0.5)), 4);
        assert_eq!(cube_face(Vec3::new(0.1, 0.2, -0.5)), 5);
        // Each face's view direction lands on that face.
        for (k, (dir, _)) in CUBE_FACES.iter().enumerate() {
            assert_eq!(cube_face(*dir), k);
        }
    }

    #[test]
    fn poisson_disk_points_are_spread() {
        let d = poisson_disk();
        assert_eq!(d.len(), 64);
        for (i, a) in d.iter().enumerate() {
            assert!(a.length() <= 1.0);
            for b in &d[i + 1..] {
                assert!(a.distance(*b) > 0.1, "{a} {b}");
            }
        }
    }
}
