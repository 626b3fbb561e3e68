//! Procedural solid textures (§11.5): colour as a function of a 3D point (or of (u, v, 0) for a
//! 2D use), blending two colours c₀ and c₁.

use super::noise::Noise;
use crate::math::{Color, Vec3};
use std::f32::consts::PI;

/// The colour mapping of a noise value n (Figures 11.27–11.28).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NoiseMapping {
    /// t = |n| (Figure 11.27: dark curves where n changes sign).
    Abs,
    /// t = k (n + 1) (Figure 11.28: k = ½ gives (n + 1)/2, larger k more contrast), clamped.
    Scaled(f32),
}

#[derive(Clone, Debug)]
pub enum Procedural {
    /// The sin(x) switch: c₀ where sin x_p > 0, else c₁.
    StripesSine,
    /// Width-controlled switch: c₀ where sin(π x_p / w) > 0.
    StripesWidth { w: f32 },
    /// Smooth blend: t = (1 + sin(π x_p / w)) / 2, colour (1 − t) c₀ + t c₁.
    StripesSmooth { w: f32 },
    /// Solid noise mapped to t, colour (1 − t) c₀ + t c₁.
    Noise { noise: Noise, mapping: NoiseMapping },
    /// Turbulence with `octaves` terms, t = n_t clamped to [0, 1].
    Turbulence { noise: Noise, octaves: u32 },
    /// Turbulent stripes (marble): t = (1 + sin(π (k₁ z_p + n_t(k₂ p)) / w)) / 2, colour
    /// t c₀ + (1 − t) c₁ as in the text's `turbstripe`. The text prints
    /// sin(k₁ z_p + turbulence(k₂ p))/w, dividing the sine rather than its argument; we divide
    /// the argument, so w is the stripe width as in the width-controlled stripes above.
    Marble {
        noise: Noise,
        octaves: u32,
        k1: f32,
        k2: f32,
        w: f32,
    },
}

/// A procedural texture with its two colours.
#[derive(Clone, Debug)]
pub struct ProceduralTexture {
    pub kind: Procedural,
    pub c0: Color,
    pub c1: Color,
}

impl ProceduralTexture {
    /// The colour at point p.
    pub fn eval(&self, p: Vec3) -> Color {
        let (c0, c1) = (self.c0, self.c1);
        let mix = |t: f32| c0 * (1.0 - t) + c1 * t;
        match &self.kind {
            Procedural::StripesSine => {
                if p.x.sin() > 0.0 {
                    c0
                } else {
                    c1
                }
            }
            Procedural::StripesWidth { w } => {
                if (PI * p.x / w).sin() > 0.0 {
                    c0
                } else {
                    c1
                }
            }
            Procedural::StripesSmooth { w } => mix((1.0 + (PI * p.x / w).sin()) / 2.0),
            Procedural::Noise { noise, mapping } => {
                let n = noise.at(p.x, p.y, p.z);
                mix(match mapping {
                    NoiseMapping::Abs => n.abs(),
                    NoiseMapping::Scaled(k) => (k * (n + 1.0)).clamp(0.0, 1.0),
                })
            }
            Procedural::Turbulence { noise, octaves } => {
                mix(noise.turbulence(p.x, p.y, p.z, *octaves).clamp(0.0, 1.0))
            }
            Procedural::Marble {
                noise,
                octaves,
                k1,
                k2,
                w,
            } => {
                let q = p * *k2;
                let t = (1.0
                    + (PI * (k1 * p.z + noise.turbulence(q.x, q.y, q.z, *octaves)) / w).sin())
                    / 2.0;
                c0 * t + c1 * (1.0 - t)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tex(kind: Procedural) -> ProceduralTexture {
        ProceduralTexture {
            kind,
            c0: Vec3::ONE,
            c1: Vec3::ZERO,
        }
    }

    #[test]
    fn stripes_follow_the_text() {
        let s = tex(Procedural::StripesSine);
        assert_eq!(s.eval(Vec3::new(1.0, 0.0, 0.0)), Vec3::ONE);
        assert_eq!(s.eval(Vec3::new(4.0, 0.0, 0.0)), Vec3::ZERO);
        let w = tex(Procedural::StripesWidth { w: 0.5 });
        // Stripes of width w: [0, w) is c₀, [w, 2w) is c₁.
        assert_eq!(w.eval(Vec3::new(0.25, 9.0, 9.0)), Vec3::ONE);
        assert_eq!(w.eval(Vec3::new(0.75, 9.0, 9.0)), Vec3::ZERO);
        let sm = tex(Procedural::StripesSmooth { w: 1.0 });
        // t = (1 + sin(π/2))/2 = 1 at x = ½: all c₁; t = ½ at x = 0.
        assert!((sm.eval(Vec3::new(0.5, 0.0, 0.0)) - Vec3::ZERO).length() < 1e-6);
        assert!((sm.eval(Vec3::ZERO) - Vec3::splat(0.5)).length() < 1e-6);
    }

    #[test]
    fn noise_mappings() {
        let n = tex(Procedural::Noise {
            noise: Noise::Improved,
            mapping: NoiseMapping::Scaled(0.5),
        });
        // Zero noise on the lattice maps to (0 + 1)/2.
        assert!((n.eval(Vec3::new(2.0, 3.0, 4.0)) - Vec3::splat(0.5)).length() < 1e-6);
        let a = tex(Procedural::Noise {
            noise: Noise::Improved,
            mapping: NoiseMapping::Abs,
        });
        assert_eq!(a.eval(Vec3::new(2.0, 3.0, 4.0)), Vec3::ONE);
    }
}
