//! Fragments: the perspective-correct interpolation weights of a sample and their exact
//! screen derivatives (§11.2.4, §11.3.1), and the surface point they give.

use super::view::View;
use crate::math::{Vec2, Vec3, Vec4};
use crate::raster::setup::SetupTri;
use crate::raster::vertex::var;
use crate::raster::vertex_pool::PoolVertex;
use crate::scene::{Instance, Material};
use crate::shading::{LightTerms, SurfaceNeeds, SurfacePoint, UvSet};
use crate::texture::Footprint;

/// Interpolated attributes at a sample and the screen-space derivatives of its texture
/// coordinates (the Jacobian of §11.3.1, per sample step).
#[derive(Clone, Copy, Debug)]
pub struct Fragment {
    /// Interpolation weights b_k: perspective-correct (λ_k/w_k)/Σ(λ_j/w_j), or λ_k.
    pub weights: [f32; 3],
    /// ∂b_k/∂x and ∂b_k/∂y.
    pub dweights_dx: [f32; 3],
    pub dweights_dy: [f32; 3],
}

impl Fragment {
    /// §11.2.4: with screen-space barycentrics λ, interpolating a/w and 1/w linearly and
    /// dividing is the same as weighting the vertex values by b_k = (λ_k/w_k) / Σ_j(λ_j/w_j).
    /// (The text's loop writes 2/w_2 in the sum for 1/w; the intended term is 1/w_2.)
    /// The derivatives follow from the quotient rule: ∂b_k = (∂λ_k/w_k − b_k ∂q)/q with
    /// q = Σ λ_j/w_j.
    #[inline]
    pub fn new(tri: &SetupTri, sx: i32, sy: i32) -> Fragment {
        Self::with_derivatives(tri, sx, sy, true)
    }

    /// [`Fragment::new`]; without `derivatives` the ∂b_k are left zero (for surfaces that read
    /// no texture, which need none).
    #[inline]
    pub fn with_derivatives(tri: &SetupTri, sx: i32, sy: i32, derivatives: bool) -> Fragment {
        let e = tri.edges_at(sx, sy);
        let lam = tri.barycentrics(&e);
        let (dlx, dly) = tri.barycentric_steps();
        let iw = tri.inv_w;
        let q = lam[0] * iw[0] + lam[1] * iw[1] + lam[2] * iw[2];
        let inv_q = 1.0 / q;
        let weights = [
            lam[0] * iw[0] * inv_q,
            lam[1] * iw[1] * inv_q,
            lam[2] * iw[2] * inv_q,
        ];
        if !derivatives {
            return Fragment {
                weights,
                dweights_dx: [0.0; 3],
                dweights_dy: [0.0; 3],
            };
        }
        let dqx = dlx[0] * iw[0] + dlx[1] * iw[1] + dlx[2] * iw[2];
        let dqy = dly[0] * iw[0] + dly[1] * iw[1] + dly[2] * iw[2];
        let mut dweights_dx = [0.0; 3];
        let mut dweights_dy = [0.0; 3];
        for k in 0..3 {
            dweights_dx[k] = (dlx[k] * iw[k] - weights[k] * dqx) * inv_q;
            dweights_dy[k] = (dly[k] * iw[k] - weights[k] * dqy) * inv_q;
        }
        Fragment {
            weights,
            dweights_dx,
            dweights_dy,
        }
    }

    #[inline(always)]
    pub fn interp(&self, v: [PoolVertex<'_>; 3], at: usize) -> f32 {
        self.weights[0] * v[0].var[at]
            + self.weights[1] * v[1].var[at]
            + self.weights[2] * v[2].var[at]
    }

    #[inline(always)]
    pub fn interp3(&self, v: [PoolVertex<'_>; 3], at: usize) -> Vec3 {
        Self::weigh3(&self.weights, v, at)
    }

    /// The world position and its derivatives with respect to screen x and y.
    #[inline(always)]
    pub fn pos_with_derivatives(&self, v: [PoolVertex<'_>; 3]) -> (Vec3, Vec3, Vec3) {
        let d = |w: &[f32; 3]| Self::weigh3(w, v, var::POS);
        (d(&self.weights), d(&self.dweights_dx), d(&self.dweights_dy))
    }

    /// The texture coordinates at `at` and their derivatives (du/dx, dv/dx), (du/dy, dv/dy).
    #[inline(always)]
    pub fn uv_with_derivatives(&self, v: [PoolVertex<'_>; 3], at: usize) -> (Vec2, Vec2, Vec2) {
        // Each corner's pair once, bounds-checked once.
        let (a, b, c): (&[f32], &[f32], &[f32]) = (
            &v[0].var[at..at + 2],
            &v[1].var[at..at + 2],
            &v[2].var[at..at + 2],
        );
        let d = |w: &[f32; 3], k: usize| w[0] * a[k] + w[1] * b[k] + w[2] * c[k];
        (
            Vec2::new(d(&self.weights, 0), d(&self.weights, 1)),
            Vec2::new(d(&self.dweights_dx, 0), d(&self.dweights_dx, 1)),
            Vec2::new(d(&self.dweights_dy, 0), d(&self.dweights_dy, 1)),
        )
    }

    /// The UV set at `at` with its footprint, when `wanted` (else the default, unread).
    #[inline(always)]
    fn uv_set(&self, v: [PoolVertex<'_>; 3], wanted: bool, at: usize) -> UvSet {
        if !wanted {
            return UvSet::default();
        }
        let (uv, dx, dy) = self.uv_with_derivatives(v, at);
        UvSet {
            uv,
            footprint: Footprint { dx, dy },
        }
    }

    /// w₀a₀ + w₁a₁ + w₂a₂ for the three components of the attribute at `at`, with weights
    /// `w` (the weights themselves or their derivatives).
    #[inline(always)]
    fn weigh3(w: &[f32; 3], v: [PoolVertex<'_>; 3], at: usize) -> Vec3 {
        // Each corner's three once, bounds-checked once.
        let (a, b, c): (&[f32], &[f32], &[f32]) = (
            &v[0].var[at..at + 3],
            &v[1].var[at..at + 3],
            &v[2].var[at..at + 3],
        );
        Vec3::new(
            w[0] * a[0] + w[1] * b[0] + w[2] * c[0],
            w[0] * a[1] + w[1] * b[1] + w[2] * c[1],
            w[0] * a[2] + w[1] * b[2] + w[2] * c[2],
        )
    }

    /// The surface point this fragment of the triangle with vertices `v` sees: what
    /// [`crate::shading::shade`] reads, interpolated perspective-correctly, with the
    /// derivatives of the weights carried through (zero when they were not computed), and as
    /// much as `needs` asks beyond that.
    #[inline(always)]
    pub(crate) fn surface_point<'a>(
        &self,
        v: [PoolVertex<'_>; 3],
        instance: &'a Instance,
        material: &'a Material,
        needs: &SurfaceNeeds,
        view: &View,
    ) -> SurfacePoint<'a> {
        let (p, dpdx, dpdy) = if needs.derivatives {
            self.pos_with_derivatives(v)
        } else {
            (self.interp3(v, var::POS), Vec3::ZERO, Vec3::ZERO)
        };
        let mesh = &instance.mesh;
        let tangent = (needs.tangent && mesh.tangents.is_some()).then(|| {
            self.interp3(v, var::TANGENT)
                .extend(self.interp(v, var::TANGENT + 3))
        });
        let color = mesh.colors.is_some().then(|| {
            Vec4::new(
                self.interp(v, var::COLOR),
                self.interp(v, var::COLOR + 1),
                self.interp(v, var::COLOR + 2),
                self.interp(v, var::COLOR + 3),
            )
        });
        let vertex_light = needs.vertex_light.then(|| LightTerms {
            diffuse: self.interp3(v, var::DIFFUSE),
            specular: self.interp3(v, var::SPECULAR),
        });
        let normal = if needs.normal {
            self.interp3(v, var::NORMAL)
        } else {
            Vec3::ZERO
        };
        let geometric_normal = if needs.geometric_normal {
            geometric_normal(v)
        } else {
            Vec3::ZERO
        };
        let e = if needs.eye { view.e(p) } else { Vec3::ZERO };
        // With a perspective eye, e = (eye − p)/|eye − p| changes as p does:
        // de = −(dp − e(e·dp))/|eye − p|; an orthographic e is constant.
        let (mut dedx, mut dedy, mut dndx, mut dndy) =
            (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO, Vec3::ZERO);
        if needs.view_derivatives {
            if !view.orthographic {
                let dist = (view.eye - p).length().max(1e-12);
                let de = |dp: Vec3| -(dp - e * e.dot(dp)) / dist;
                (dedx, dedy) = (de(dpdx), de(dpdy));
            }
            dndx = Self::weigh3(&self.dweights_dx, v, var::NORMAL);
            dndy = Self::weigh3(&self.dweights_dy, v, var::NORMAL);
        }
        SurfacePoint {
            instance,
            material,
            p,
            dpdx,
            dpdy,
            geometric_normal,
            normal,
            dndx,
            dndy,
            uv: [
                self.uv_set(v, needs.uv[0], var::UV0),
                self.uv_set(v, needs.uv[1], var::UV1),
            ],
            tangent,
            color,
            e,
            dedx,
            dedy,
            vertex_light,
        }
    }
}

/// The unit normal of the triangle's plane (either orientation).
#[inline]
pub(crate) fn geometric_normal(v: [PoolVertex<'_>; 3]) -> Vec3 {
    let p = |k: usize| v[k].get3(var::POS);
    plane_normal([p(0), p(1), p(2)])
}

/// The unit normal of the plane through `p` (either orientation).
#[inline(always)]
pub(crate) fn plane_normal(p: [Vec3; 3]) -> Vec3 {
    (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero()
}
