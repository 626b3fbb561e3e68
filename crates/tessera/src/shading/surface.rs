//! The surface point: everything shading needs to know about the point a sample sees, made
//! once per sample by whichever backend found the surface. Texture coordinate functions, maps
//! (§11.4) and procedural textures read it, never a backend's own data.
//!
//! A rasterizer fills it from its perspective-correct interpolation (§11.2.4) and the exact
//! derivatives of the interpolation weights; a ray tracer would fill it from a hit and the
//! ray's differentials. Derivatives are "per sample step": the change across one sample to
//! the right (x) and one sample down (y), which is what the texture footprint of §11.3.1 is
//! measured in.

use super::LightTerms;
use crate::math::{Color, Vec2, Vec3, Vec4};
use crate::scene::light::Light;
use crate::scene::{Instance, Material};
use crate::texture::{Environment, Footprint, Space};

/// One set of texture coordinates and its footprint (the Jacobian of §11.3.1).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UvSet {
    pub uv: Vec2,
    pub footprint: Footprint,
}

/// A surface point and its neighbourhood on the screen.
#[derive(Clone, Copy, Debug)]
pub struct SurfacePoint<'a> {
    /// The instance hit (for object-space coordinates and normals).
    pub instance: &'a Instance,
    /// Its material, with the frame's overrides already applied.
    pub material: &'a Material,
    /// World position p and its screen derivatives.
    pub p: Vec3,
    pub dpdx: Vec3,
    pub dpdy: Vec3,
    /// Unit normal of the triangle's plane (either orientation).
    pub geometric_normal: Vec3,
    /// The interpolated vertex normal as interpolated (not renormalised; zero where the mesh
    /// has none) and its screen derivatives (zero unless the view derivatives were asked for).
    pub normal: Vec3,
    pub dndx: Vec3,
    pub dndy: Vec3,
    /// Texture coordinates of UV sets 0 and 1 (zero where the mesh has none).
    pub uv: [UvSet; 2],
    /// The interpolated tangent (xyz) and handedness (w), where the mesh has tangents.
    pub tangent: Option<Vec4>,
    /// The interpolated vertex colour, where the mesh has colours.
    pub color: Option<Vec4>,
    /// Unit vector from p toward the viewer (the text's e) and its screen derivatives (zero
    /// unless the backend was asked for them: see [`SurfaceNeeds::view_derivatives`]).
    pub e: Vec3,
    pub dedx: Vec3,
    pub dedy: Vec3,
    /// Light terms evaluated at the vertices and interpolated (Gouraud shading, §10.2.2).
    pub vertex_light: Option<LightTerms>,
}

impl SurfacePoint<'_> {
    /// The point and its screen derivatives in the space a coordinate function asks for.
    #[inline]
    pub fn point_in(&self, space: Space) -> (Vec3, Vec3, Vec3) {
        match space {
            Space::World => (self.p, self.dpdx, self.dpdy),
            Space::Object => {
                let m = &self.instance.object_from_world;
                (
                    m.transform_point3(self.p),
                    m.transform_vector3(self.dpdx),
                    m.transform_vector3(self.dpdy),
                )
            }
        }
    }

    /// UV set `set` (sets past the second read the first, as a mesh has at most two).
    #[inline]
    pub fn uv_set(&self, set: usize) -> &UvSet {
        &self.uv[if set == 1 { 1 } else { 0 }]
    }
}

/// What of a [`SurfacePoint`] a material reads beyond its position, decided once per instance
/// and frame so that a backend computes no more than that (what is not needed is left zero
/// or None: shading never reads it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SurfaceNeeds {
    /// Screen derivatives of position, normal and UVs (it reads texture images or bumps the
    /// normal, or an environment is around).
    pub derivatives: bool,
    /// The derivatives of e (a sharp environment reflection, filtered over r's footprint).
    pub view_derivatives: bool,
    /// Light terms at the vertices (Gouraud shading).
    pub vertex_light: bool,
    /// Which UV sets it reads.
    pub uv: [bool; 2],
    /// The mesh's tangents (normal and bump maps).
    pub tangent: bool,
    /// The interpolated vertex normal.
    pub normal: bool,
    /// The plane's normal (every lit model: flat normals, facing, shadow bias).
    pub geometric_normal: bool,
    /// The eye vector e (every lit model but Gouraud's, which lit its vertices).
    pub eye: bool,
}

impl SurfaceNeeds {
    /// What `material` needs with `environment` around it; `traced_reflections`: the backend
    /// traces mirror reflections (a ray tracer), so they need the view derivatives even
    /// without an environment.
    pub fn of(
        material: &Material,
        environment: Option<&Environment>,
        traced_reflections: bool,
    ) -> SurfaceNeeds {
        let gouraud = material.normals == Some(super::NormalMode::Gouraud)
            && !matches!(
                material.model,
                super::ShadingModel::Gooch | super::ShadingModel::Unlit | super::ShadingModel::Pbr
            );
        let lit = material.model != super::ShadingModel::Unlit;
        let eye = lit && !gouraud;
        let view_derivatives = eye
            && (environment.is_some() || traced_reflections)
            && material.reflectivity != Color::ZERO
            && !material.glossy_reflection;
        SurfaceNeeds {
            derivatives: material.reads_footprints() || environment.is_some() || view_derivatives,
            view_derivatives,
            vertex_light: gouraud,
            uv: [material.reads_uv_set(0), material.reads_uv_set(1)],
            tangent: material.needs_tangent_frame(),
            normal: eye && (material.normals != Some(super::NormalMode::Flat) || view_derivatives),
            geometric_normal: lit,
            eye,
        }
    }
}

/// Whether a light reaches a point: the rasterizer answers with shadow maps, a ray tracer
/// would with shadow rays.
pub trait ShadowQuery {
    /// The visible share of light `light` from p (1 lit, 0 in shadow), with g the geometric
    /// normal at p and l the unit vector toward the light.
    fn visibility(&self, light: usize, p: Vec3, g: Vec3, l: Vec3) -> f32;
    /// Whether light `light` casts shadows at all.
    fn casts_shadows(&self, light: usize) -> bool;
}

/// No shadows: every light reaches every point.
pub struct Unshadowed;

impl ShadowQuery for Unshadowed {
    #[inline]
    fn visibility(&self, _: usize, _: Vec3, _: Vec3, _: Vec3) -> f32 {
        1.0
    }
    #[inline]
    fn casts_shadows(&self, _: usize) -> bool {
        false
    }
}

/// How the light that reaches a point along directions (rather than from the lights) is
/// found: what a mirror sees, and the environment's diffuse light. The rasterizer looks both
/// up in the environment (reflection mapping and SH irradiance, §11.4.5); a ray tracer traces
/// the reflected ray into the scene (the text's `trace_ray`) and may integrate the
/// environment's light with shadow rays (Monte Carlo environment lighting).
pub trait EnvironmentQuery {
    /// The light reaching `sp` from direction r (unit, away from the surface), with drx, dry
    /// its derivatives per sample step; None: the environment's, if there is one.
    fn reflected(
        &self,
        sp: &SurfacePoint,
        r: Vec3,
        drx: Vec3,
        dry: Vec3,
        texels: &mut u64,
    ) -> Option<Color>;
    /// The environment's irradiance E(n) at `sp` for the facing normal n, with what hides
    /// the environment taken into account; None: the environment's own (unoccluded) E(n).
    fn irradiance(&self, sp: &SurfacePoint, n: Vec3) -> Option<Color>;
    /// Whether this reflects the scene itself (then reflective materials reflect even with
    /// no environment around).
    fn traces(&self) -> bool;
}

/// The environment only: reflected light is looked up in it, irradiance is its own.
pub struct EnvironmentOnly;

impl EnvironmentQuery for EnvironmentOnly {
    #[inline]
    fn reflected(&self, _: &SurfacePoint, _: Vec3, _: Vec3, _: Vec3, _: &mut u64) -> Option<Color> {
        None
    }
    #[inline]
    fn irradiance(&self, _: &SurfacePoint, _: Vec3) -> Option<Color> {
        None
    }
    #[inline]
    fn traces(&self) -> bool {
        false
    }
}

/// The light a surface point is shaded with.
pub struct Lighting<'a, S: ShadowQuery, R: EnvironmentQuery = EnvironmentOnly> {
    pub lights: &'a [Light],
    /// The ambient light c_a of Eq. 10.9.
    pub ambient: Color,
    pub environment: Option<&'a Environment>,
    pub shadows: &'a S,
    pub environment_query: &'a R,
}
