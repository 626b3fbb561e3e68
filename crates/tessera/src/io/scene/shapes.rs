//! The generated shapes a scene file's `shape = "…"` names: one table of their names, the
//! triangles each will make (checked against the limits before anything is allocated) and
//! their generators with the keys they read and those keys' defaults; the UV maps objects
//! can be given.

use super::schema::ObjectSection;
use crate::mesh::{generate, workloads, Mesh};
use crate::mode::modes;

modes! {
    /// A generated shape.
    pub(super) enum Shape ("shape") {
        /// UV sphere: `radius` (1), `segments` (64), `rings` (32).
        Sphere = "sphere",
        /// Torus: `major` (1), `minor` (0.3), `segments` (96), `rings` (48).
        Torus = "torus",
        /// Square in the xz-plane: `size` (2), `divisions` (1), `uv_scale` (1).
        Plane = "plane",
        /// Cube of side `size` (1).
        Cube = "cube",
        /// Subdivided icosahedron: `radius` (1), `divisions` (3, at most 7).
        Icosphere = "icosphere",
        /// Capped cylinder: `radius` (1), height `size` (2), `segments` (48).
        Cylinder = "cylinder",
        /// Open cylinder, as `cylinder` without caps.
        Tube = "tube",
        /// Möbius band: `radius` (1), width `size` (0.5), `segments` (64).
        Mobius = "mobius",
        /// The benchmark's bumpy sphere: `slices` (1000), `stacks` (501), `repeat` ([8, 4]).
        BumpySphere = "bumpy_sphere",
        /// The benchmark's ground quad: `half` (1), `uv_scale` (0.25).
        Quad = "quad",
        /// The fill benchmark's stack of screen-filling quads: `count` (64, at most 4096),
        /// `aspect` (16/9), `fov_deg` (60), `eye_z` (5).
        ScreenStack = "screen_stack",
    }
}

modes! {
    /// The UV maps an object's `uv` key assigns (§11.2.5).
    pub(super) enum UvMap ("uv map") {
        Spherical = "spherical",
        Cylindrical = "cylindrical",
        Planar = "planar",
    }
}

modes! {
    /// What `uv_seams` does where a UV map wraps around (Figure 11.17).
    pub(super) enum Seams ("uv_seams") {
        /// Seam vertices duplicated, so every triangle's UVs are continuous.
        Fixed = "fixed",
        /// Left as they are: the triangles across the seam show the whole texture squeezed.
        Broken = "broken",
    }
}

/// The most slices × stacks a bumpy sphere may have.
const MAX_BUMPY: u64 = 16_000_000;

/// The keys that size and tessellate a generated shape, each with whether object `o` sets it.
pub(super) fn shape_keys(o: &ObjectSection) -> [(&'static str, bool); 16] {
    [
        ("radius", o.radius.is_some()),
        ("segments", o.segments.is_some()),
        ("rings", o.rings.is_some()),
        ("major", o.major.is_some()),
        ("minor", o.minor.is_some()),
        ("size", o.size.is_some()),
        ("divisions", o.divisions.is_some()),
        ("uv_scale", o.uv_scale.is_some()),
        ("slices", o.slices.is_some()),
        ("stacks", o.stacks.is_some()),
        ("repeat", o.repeat.is_some()),
        ("half", o.half.is_some()),
        ("count", o.count.is_some()),
        ("aspect", o.aspect.is_some()),
        ("fov_deg", o.fov_deg.is_some()),
        ("eye_z", o.eye_z.is_some()),
    ]
}

impl Shape {
    /// The keys of [`shape_keys`] this shape's generator reads.
    pub(super) fn reads(self) -> &'static [&'static str] {
        match self {
            Shape::Sphere => &["radius", "segments", "rings"],
            Shape::Torus => &["major", "minor", "segments", "rings"],
            Shape::Plane => &["size", "divisions", "uv_scale"],
            Shape::Cube => &["size"],
            Shape::Icosphere => &["radius", "divisions"],
            Shape::Cylinder | Shape::Tube | Shape::Mobius => &["radius", "size", "segments"],
            Shape::BumpySphere => &["slices", "stacks", "repeat"],
            Shape::Quad => &["half", "uv_scale"],
            Shape::ScreenStack => &["count", "aspect", "fov_deg", "eye_z"],
        }
    }

    /// The triangles the generator will make for object `o` (an upper bound where the
    /// generator caps its parameters itself).
    pub(super) fn triangles(self, o: &ObjectSection) -> u64 {
        let seg = |d: u32| o.segments.unwrap_or(d).max(3) as u64;
        let rings = |d: u32| o.rings.unwrap_or(d).max(2) as u64;
        match self {
            Shape::Sphere => 2 * seg(64) * rings(32),
            Shape::Torus => 2 * seg(96) * rings(48),
            Shape::Plane => 2 * (o.divisions.unwrap_or(1).max(1) as u64).pow(2),
            Shape::Cube => 12,
            Shape::Icosphere => 20 << (2 * o.divisions.unwrap_or(3).min(7)),
            Shape::Cylinder | Shape::Tube => 4 * seg(48),
            Shape::Mobius => 4 * seg(64),
            Shape::BumpySphere => {
                2 * o.slices.unwrap_or(1000) as u64 * o.stacks.unwrap_or(501) as u64
            }
            Shape::Quad => 2,
            Shape::ScreenStack => 2 * o.count.unwrap_or(64).min(4096) as u64,
        }
    }

    /// The shape's mesh for object `o`, or what is wrong with its keys.
    pub(super) fn build(self, o: &ObjectSection) -> Result<Mesh, String> {
        let radius = o.radius.unwrap_or(1.0);
        Ok(match self {
            Shape::Sphere => {
                generate::uv_sphere(radius, o.segments.unwrap_or(64), o.rings.unwrap_or(32))
            }
            Shape::Torus => generate::torus(
                o.major.unwrap_or(1.0),
                o.minor.unwrap_or(0.3),
                o.segments.unwrap_or(96),
                o.rings.unwrap_or(48),
            ),
            Shape::Plane => generate::plane(
                o.size.unwrap_or(2.0),
                o.divisions.unwrap_or(1),
                o.uv_scale.unwrap_or(1.0),
            ),
            Shape::Cube => generate::cube(o.size.unwrap_or(1.0)),
            Shape::Icosphere => {
                generate::icosphere_textured(radius, o.divisions.unwrap_or(3).min(7))
            }
            Shape::Cylinder | Shape::Tube => generate::cylinder_textured(
                radius,
                o.size.unwrap_or(2.0),
                o.segments.unwrap_or(48),
                self == Shape::Cylinder,
            ),
            Shape::Mobius => {
                generate::mobius_textured(radius, o.size.unwrap_or(0.5), o.segments.unwrap_or(64))
            }
            Shape::BumpySphere => {
                let (sl, st) = (o.slices.unwrap_or(1000), o.stacks.unwrap_or(501));
                if sl as u64 * st as u64 > MAX_BUMPY {
                    return Err(format!("slices × stacks is more than {MAX_BUMPY}"));
                }
                let [u, v] = o.repeat.unwrap_or([8.0, 4.0]);
                workloads::bumpy_sphere(sl, st, u, v)
            }
            Shape::Quad => workloads::quad(o.half.unwrap_or(1.0), 0.0, o.uv_scale.unwrap_or(0.25)),
            Shape::ScreenStack => workloads::screen_stack(
                o.count.unwrap_or(64).min(4096),
                o.aspect.unwrap_or(16.0 / 9.0),
                o.fov_deg.unwrap_or(60.0),
                o.eye_z.unwrap_or(5.0),
            ),
        })
    }
}
