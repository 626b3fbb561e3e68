//! Tracing a ray (§11.4.5's `trace_ray`): the nearest hit's surface point, filled from the hit
//! and the ray's differentials and shaded by [`crate::shading::shade`] like a rasterized
//! sample, with shadow rays answering its shadow queries and traced rays its mirror
//! reflections; a ray that hits nothing sees the environment, or the background.

use super::camera::RayDiff;
use super::scene::TraceScene;
use crate::accel::{Hit, Ray};
use crate::math::{Color, Vec3};
use crate::raster::vertex::var;
use crate::render::fragment::Fragment;
use crate::scene::light::LightKind;
use crate::shading::{shade, EnvironmentQuery, Lighting, ShadowQuery, SurfacePoint};

impl TraceScene<'_> {
    /// The light arriving along `rd` (a camera ray if `depth` is 0, else a reflected one);
    /// `key` identifies the sample, for the random choices made along the way.
    pub(crate) fn radiance(&self, rd: &RayDiff, depth: u32, key: u64, texels: &mut u64) -> Color {
        match self.accel.closest(&rd.ray) {
            Some(hit) => {
                let sp = self.surface_point(rd, &hit);
                let lighting = Lighting {
                    lights: &self.dl.lights,
                    ambient: self.s.ambient,
                    environment: self.dl.environment.as_deref(),
                    shadows: &ShadowRays(self),
                    environment_query: &Traced {
                        scene: self,
                        depth,
                        key,
                    },
                };
                shade(&sp, &lighting, texels)
            }
            None => self.miss(rd, depth, texels),
        }
    }

    /// What a ray that hits nothing sees: the environment (behind the scene only where it is
    /// drawn as the background; always in reflections), else the background colour.
    fn miss(&self, rd: &RayDiff, depth: u32, texels: &mut u64) -> Color {
        match self.dl.environment.as_deref() {
            Some(env) if depth > 0 || env.background => {
                let (d, ddx, ddy) = rd.unit_direction();
                env.lookup(d, ddx, ddy, texels)
            }
            _ => self.s.background,
        }
    }

    /// The surface point of `hit`: the hit's barycentric weights and their derivatives along
    /// the ray's differentials, through the same interpolation of the vertex stage's
    /// attributes as a rasterized fragment; the eye vector is the ray's own.
    pub(crate) fn surface_point(&self, rd: &RayDiff, hit: &Hit) -> SurfacePoint<'_> {
        let tri = &self.tris[hit.triangle as usize];
        let k = tri.instance as usize;
        let v = self.pool.corners(tri.v);
        let needs = &self.needs[k];
        let (dweights_dx, dweights_dy) = if needs.derivatives {
            let p = v.map(|c| c.get3(var::POS));
            weight_differentials(p, rd, hit.t)
        } else {
            ([0.0; 3], [0.0; 3])
        };
        let f = Fragment {
            weights: hit.weights,
            dweights_dx,
            dweights_dy,
        };
        let mut sp = f.surface_point(
            v,
            &self.dl.instances[k],
            &self.materials[k],
            needs,
            &self.view,
        );
        if needs.eye {
            let (d, ddx, ddy) = rd.unit_direction();
            sp.e = -d;
            if needs.view_derivatives {
                (sp.dedx, sp.dedy) = (-ddx, -ddy);
            }
        }
        sp
    }
}

/// The derivatives of a hit's barycentric weights per sample step. The hit point's
/// derivative follows the ray's differentials to the triangle's plane (Igehy's transfer:
/// ∂p = ∂o + t ∂d + ∂t d, with ∂t = −(∂o + t ∂d)·N / (d·N)); the weights of p − p₀ =
/// b₁e₁ + b₂e₂ are read off with the dual vectors of the edges, b₁ = (p − p₀)·(e₂ × N)/|N|²
/// and b₂ = (p − p₀)·(N × e₁)/|N|², N = e₁ × e₂; b₀ = 1 − b₁ − b₂.
fn weight_differentials(p: [Vec3; 3], rd: &RayDiff, t: f32) -> ([f32; 3], [f32; 3]) {
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let n = e1.cross(e2);
    let nn = n.length_squared();
    let dn = rd.ray.dir.dot(n);
    if !(nn > 0.0) || dn == 0.0 {
        return ([0.0; 3], [0.0; 3]);
    }
    let (du, dv) = (e2.cross(n) / nn, n.cross(e1) / nn);
    let weights = |dorigin: Vec3, ddir: Vec3| {
        let q = dorigin + ddir * t;
        let dp = q - rd.ray.dir * (q.dot(n) / dn);
        let (b1, b2) = (dp.dot(du), dp.dot(dv));
        [-b1 - b2, b1, b2]
    };
    (weights(rd.dodx, rd.dddx), weights(rd.dody, rd.dddy))
}

/// Shadows by shadow rays: a light reaches p if nothing lies between them (exact, hard
/// shadows).
struct ShadowRays<'a>(&'a TraceScene<'a>);

impl ShadowQuery for ShadowRays<'_> {
    #[inline]
    fn visibility(&self, light: usize, p: Vec3, g: Vec3, l: Vec3) -> f32 {
        let scene = self.0;
        let light = &scene.dl.lights[light];
        let side = if g.dot(l) >= 0.0 { g } else { -g };
        let origin = p + side * scene.offset(p);
        let tmax = match light.kind {
            LightKind::Directional => f32::INFINITY,
            _ => (light.position - origin).length() * (1.0 - 1e-6),
        };
        let ray = Ray {
            origin,
            dir: l,
            tmin: 0.0,
            tmax,
        };
        if scene.accel.occluded(&ray) {
            0.0
        } else {
            1.0
        }
    }

    #[inline]
    fn casts_shadows(&self, light: usize) -> bool {
        self.0.shadowed[light]
    }
}

/// Mirror reflections by recursive rays, up to the frame's depth (past it the reflection
/// falls back on the environment, as in the rasterizer), and the environment's irradiance by
/// Monte Carlo integration with shadow rays when the frame asks for samples.
struct Traced<'a> {
    scene: &'a TraceScene<'a>,
    depth: u32,
    key: u64,
}

impl EnvironmentQuery for Traced<'_> {
    fn reflected(
        &self,
        sp: &SurfacePoint,
        r: Vec3,
        drx: Vec3,
        dry: Vec3,
        texels: &mut u64,
    ) -> Option<Color> {
        let scene = self.scene;
        if self.depth >= scene.s.max_depth {
            return None;
        }
        let g = sp.geometric_normal;
        let side = if g.dot(r) >= 0.0 { g } else { -g };
        let rd = RayDiff {
            ray: Ray {
                origin: sp.p + side * scene.offset(sp.p),
                dir: r,
                tmin: 0.0,
                tmax: f32::INFINITY,
            },
            dodx: sp.dpdx,
            dody: sp.dpdy,
            dddx: drx,
            dddy: dry,
        };
        let key = self.key.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ (self.depth as u64 + 1);
        Some(scene.radiance(&rd, self.depth + 1, key, texels))
    }

    fn irradiance(&self, sp: &SurfacePoint, n: Vec3) -> Option<Color> {
        let scene = self.scene;
        let (env, sampler) = (
            scene.dl.environment.as_deref()?,
            scene.env_sampler.as_ref()?,
        );
        let g = sp.geometric_normal;
        let offset = scene.offset(sp.p);
        let key = self.key ^ (0xE7A1_u64 << 48) ^ self.depth as u64;
        Some(super::environment::irradiance(
            env,
            sampler,
            n,
            scene.s.env_samples,
            key,
            |d| {
                let side = if g.dot(d) >= 0.0 { g } else { -g };
                let ray = Ray {
                    origin: sp.p + side * offset,
                    dir: d,
                    tmin: 0.0,
                    tmax: f32::INFINITY,
                };
                !scene.accel.occluded(&ray)
            },
        ))
    }

    #[inline]
    fn traces(&self) -> bool {
        self.depth < self.scene.s.max_depth
    }
}
