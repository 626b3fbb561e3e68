//! From the linear radiance a frame computes to the values an image stores: an exposure
//! (a factor of 2^EV, as a camera's stops) and a tone map that brings high values into [0, 1]
//! the way other viewers do, before the output's encoding (sRGB or linear). With 0 EV and no
//! tone map, nothing changes.

use crate::math::{Color, Mat3, Vec3};
use crate::mode::modes;

modes! {
    /// How radiance above 1 is brought into the displayable range.
    #[derive(Default)]
    pub enum ToneMap ("tone map") {
        /// None: values are clamped at encoding (the default, so images are as they were).
        #[default]
        None = "none" | "linear",
        /// ACES filmic, as three.js applies it: Stephen Hill's fit of the RRT and ODT between
        /// the sRGB-to-AP1 and AP1-to-sRGB matrices, after scaling by 1/0.6.
        Aces = "aces" | "aces-filmic",
        /// Khronos PBR Neutral, as Khronos publishes it (KhronosGroup/ToneMapping): base colours
        /// below 0.76 pass unchanged (bar a small offset near black), highlights are compressed
        /// toward white.
        KhronosNeutral = "khronos-neutral" | "pbr-neutral" | "neutral",
    }
}

/// Exposure and tone map, applied to each resolved pixel.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Display {
    /// Exposure in stops: pixels are scaled by 2^EV first.
    pub exposure_ev: f32,
    pub tonemap: ToneMap,
}

impl Display {
    /// Whether it changes nothing (0 EV, no tone map).
    pub fn is_identity(&self) -> bool {
        self.exposure_ev == 0.0 && self.tonemap == ToneMap::None
    }

    /// The displayed value of linear colour `c`.
    #[inline]
    pub fn apply(&self, c: Color) -> Color {
        self.tone_map(c * self.exposure_ev.exp2())
    }

    /// [`Display::apply`] of each colour of `src` into `dst`, 2^EV computed once.
    #[inline]
    pub fn apply_all(&self, src: &[Color], dst: &mut [Color]) {
        let scale = self.exposure_ev.exp2();
        for (d, &c) in dst.iter_mut().zip(src) {
            *d = self.tone_map(c * scale);
        }
    }

    #[inline]
    fn tone_map(&self, c: Color) -> Color {
        match self.tonemap {
            ToneMap::None => c,
            ToneMap::Aces => aces(c),
            ToneMap::KhronosNeutral => khronos_neutral(c),
        }
    }
}

/// ACES filmic (three.js's `ACESFilmicToneMapping`, from Stephen Hill's BakingLab fit).
pub fn aces(c: Color) -> Color {
    // sRGB → XYZ → D65-to-D60 → AP1 → RRT saturation, by columns.
    let input = Mat3::from_cols(
        Vec3::new(0.59719, 0.07600, 0.02840),
        Vec3::new(0.35458, 0.90834, 0.13383),
        Vec3::new(0.04823, 0.01566, 0.83777),
    );
    // ODT saturation → XYZ → D60-to-D65 → sRGB.
    let output = Mat3::from_cols(
        Vec3::new(1.60475, -0.10208, -0.00327),
        Vec3::new(-0.53108, 1.10813, -0.07276),
        Vec3::new(-0.07367, -0.00605, 1.07602),
    );
    let v = input * (c / 0.6);
    let a = v * (v + 0.0245786) - 0.000090537;
    let b = v * (0.983729 * v + 0.432951) + 0.238081;
    (output * (a / b)).clamp(Vec3::ZERO, Vec3::ONE)
}

/// Khronos PBR Neutral. (The first published version mixed toward 1 rather than toward the new
/// peak in its last line, which the reference later corrected; this is the corrected form.)
pub fn khronos_neutral(c: Color) -> Color {
    const START_COMPRESSION: f32 = 0.8 - 0.04;
    const DESATURATION: f32 = 0.15;
    let x = c.min_element();
    let offset = if x < 0.08 { x - 6.25 * x * x } else { 0.04 };
    let c = c - Vec3::splat(offset);
    let peak = c.max_element();
    if peak < START_COMPRESSION {
        return c;
    }
    let d = 1.0 - START_COMPRESSION;
    let new_peak = 1.0 - d * d / (peak + d - START_COMPRESSION);
    let c = c * (new_peak / peak);
    let g = 1.0 - 1.0 / (DESATURATION * (peak - new_peak) + 1.0);
    c.lerp(Vec3::splat(new_peak), g)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identity_exposure_and_the_operators_reference_values() {
        let d = Display::default();
        assert!(d.is_identity());
        assert_eq!(d.apply(Vec3::new(3.0, 0.5, 0.0)), Vec3::new(3.0, 0.5, 0.0));
        // One stop doubles.
        let up = Display {
            exposure_ev: 1.0,
            ..d
        };
        assert_eq!(up.apply(Vec3::splat(0.25)), Vec3::splat(0.5));
        // PBR Neutral: colours below the compression start only lose the 0.04 offset (here
        // the minimum 0.2 ≥ 0.08); a bright grey maps below 1, keeps order, stays grey.
        let c = khronos_neutral(Vec3::new(0.5, 0.3, 0.2));
        assert!(
            (c - Vec3::new(0.46, 0.26, 0.16)).abs().max_element() < 1e-6,
            "{c}"
        );
        let (a, b) = (
            khronos_neutral(Vec3::splat(2.0)),
            khronos_neutral(Vec3::splat(8.0)),
        );
        assert!(
            a.x < b.x && b.x < 1.0 && (a.x - a.y).abs() < 1e-6,
            "{a} {b}"
        );
        // Near black: offset x − 6.25x², so 0 stays 0.
        assert_eq!(khronos_neutral(Vec3::ZERO), Vec3::ZERO);
        // The PBR Neutral peak by hand for peak 2.0 − 0.04 = 1.96: d = 0.24,
        // new peak = 1 − 0.0576 / (1.96 + 0.24 − 0.76) = 0.96.
        assert!((a.x - 0.96).abs() < 1e-6, "{a}");
        // ACES: black stays black (to the fit's 1e-4), white-ish saturates toward 1, monotone.
        assert!(aces(Vec3::ZERO).max_element() < 1e-3);
        let (g1, g2, g3) = (
            aces(Vec3::splat(0.18)),
            aces(Vec3::splat(1.0)),
            aces(Vec3::splat(16.0)),
        );
        assert!(
            g1.x < g2.x && g2.x < g3.x && g3.x <= 1.0 && g3.x > 0.95,
            "{g1} {g2} {g3}"
        );
    }
}
