//! The texture filters' arithmetic written once over a lane type ([`crate::lanes::Lane`]):
//! the scalar [`super::Sampler`] calls it with `f32`, the 8-lane kernels of [`super::lanes`]
//! with `f32x8`, so the two compute the same weights and levels of detail by the same float
//! operations. Only how texels are found and read differs between them.

use crate::lanes::Lane;
use crate::mode::modes;

modes! {
    /// How the footprint's size D for the level of detail is measured.
    #[derive(Default)]
    pub enum LodMetric ("LOD metric") {
        /// D = max(‖u_x‖, ‖u_y‖): the text's choice (§11.3.4) and GL 4.6's ideal ρ (Eq. 8.7).
        #[default]
        ColumnNorm = "norm" | "column-norm",
        /// D = max(|∂u/∂x|, |∂u/∂y|, |∂v/∂x|, |∂v/∂y|) in texels: the smallest approximation GL 4.6
        /// §8.14.1 permits; sharper (lower levels) on diagonal footprints.
        ComponentMax = "component-max",
    }
}

/// The texel-centre coordinate u·W − ½ of texture coordinate u on a side of W texels (texel
/// centres at half-integers, §11.3.2), one multiply-add.
#[inline(always)]
pub fn texel_centre<L: Lane>(u: L, side: L) -> L {
    u.madd(side, L::splat(-0.5))
}

/// Bilinear interpolation's lower texel and weights (§11.3.2): from texel-centre coordinates
/// (u′, v′), the lower texel (⌊u′⌋, ⌊v′⌋) and the weights of the texels (u₀, v₀), (u₀, v₁),
/// (u₁, v₀), (u₁, v₁) in that order: (a_u k) a_v, (a_u k) b_v, (b_u k) a_v, (b_u k) b_v, with
/// b = u′ − ⌊u′⌋, a = 1 − b (the text's weights) and k a factor taken into them (the texture's
/// stored scale times a level's weight in trilinear filtering).
#[inline(always)]
pub fn bilinear_weights<L: Lane>(up: L, vp: L, k: L) -> ((L, L), [L; 4]) {
    let (fu, fv) = (up.floor(), vp.floor());
    let (bu, bv) = (up - fu, vp - fv);
    let one = L::splat(1.0);
    let (au, av) = (one - bu, one - bv);
    let (auk, buk) = (au * k, bu * k);
    ((fu, fv), [auk * av, auk * bv, buk * av, buk * bv])
}

/// log₂ D of a footprint given in texels of level 0 as its two columns (xx, xy) and (yx, yy):
/// with [`LodMetric::ColumnNorm`] D is the larger column norm (the text's, §11.3.4; GL 4.6's ρ,
/// Eq. 8.7), taken as ½ log₂ D² with no square root; with [`LodMetric::ComponentMax`] the
/// largest component (the smallest ρ GL 4.6 §8.14.1 allows).
#[inline(always)]
pub fn log2_footprint<L: Lane>(metric: LodMetric, [xx, xy, yx, yy]: [L; 4]) -> L {
    match metric {
        LodMetric::ColumnNorm => {
            L::splat(0.5) * (xx * xx + xy * xy).max(yx * yx + yy * yy).fast_log2()
        }
        LodMetric::ComponentMax => xx
            .abs()
            .max(xy.abs())
            .max(yx.abs().max(yy.abs()))
            .fast_log2(),
    }
}

/// A level of detail clamped to [min_lod, max_lod]; NaN (a degenerate footprint) becomes the
/// finest level allowed, max(min_lod, 0).
#[inline(always)]
pub fn clamp_lod<L: Lane>(k: L, min_lod: f32, max_lod: f32) -> L {
    L::select(
        k.is_nan(),
        L::splat(min_lod.max(0.0)),
        k.clamp(min_lod, max_lod),
    )
}
