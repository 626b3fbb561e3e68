//! Maths at the bottom: glam re-exported, plus colour-space curves and small helpers.
//! Nothing here knows about meshes, textures or rendering.

pub use glam::{Mat3, Mat4, Quat, Vec2, Vec3, Vec4};

/// Linear RGB colour.
pub type Color = Vec3;

/// The sRGB electro-optical transfer function (IEC 61966-2-1): encoded value in [0,1] → linear.
#[inline]
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Inverse of [`srgb_to_linear`]: linear value (clamped to [0,1]) → encoded value in [0,1].
#[inline]
pub fn linear_to_srgb(c: f32) -> f32 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// Lookup table from an 8-bit sRGB code to linear (decoding textures fast and identically).
pub fn srgb8_to_linear_table() -> &'static [f32; 256] {
    use std::sync::OnceLock;
    static TABLE: OnceLock<[f32; 256]> = OnceLock::new();
    TABLE.get_or_init(|| {
        let mut t = [0.0; 256];
        for (i, v) in t.iter_mut().enumerate() {
            *v = srgb_to_linear(i as f32 / 255.0);
        }
        t
    })
}

/// Linear value → 8-bit sRGB code, rounded to nearest exactly as `to_u8(linear_to_srgb(c))`
/// would be, without a `powf` per value: a 4096-entry table gives the code at the start of the
/// value's 1/4096 bin, and the exact code boundaries (decoded once) settle the rest.
#[inline]
pub fn linear_to_srgb8(c: f32) -> u8 {
    use std::sync::OnceLock;
    struct Tables {
        bounds: [f32; 255],
        start: Vec<u8>,
    }
    static T: OnceLock<Tables> = OnceLock::new();
    let t = T.get_or_init(|| {
        // Code k+1 begins where the encoded value reaches (k + ½)/255.
        let mut bounds = [0.0; 255];
        for (k, v) in bounds.iter_mut().enumerate() {
            *v = srgb_to_linear((k as f32 + 0.5) / 255.0);
        }
        let start = (0..=4096)
            .map(|i| bounds.partition_point(|&b| b <= i as f32 / 4096.0) as u8)
            .collect();
        Tables { bounds, start }
    });
    if c.is_nan() || c <= 0.0 {
        return 0;
    }
    if c >= 1.0 {
        return 255;
    }
    let mut code = t.start[(c * 4096.0) as usize] as usize;
    while code < 255 && t.bounds[code] <= c {
        code += 1;
    }
    code as u8
}

/// Quantise a value in [0,1] to 8 bits with rounding (NaN → 0).
#[inline]
pub fn to_u8(c: f32) -> u8 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    (c * 255.0 + 0.5) as u8
}

/// An axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    /// The empty box (min = +∞, max = −∞); growing it by any point gives that point.
    pub const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    pub fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x
    }

    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Half the diagonal: the radius of a sphere around [`Aabb::center`] that holds the box.
    pub fn radius(&self) -> f32 {
        (self.max - self.min).length() * 0.5
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trip_all_codes() {
        for i in 0..=255u8 {
            let lin = srgb_to_linear(i as f32 / 255.0);
            assert_eq!(to_u8(linear_to_srgb(lin)), i, "code {i}");
        }
    }

    #[test]
    fn srgb_known_values() {
        // Mid-grey code 188 is about 50% linear (0.5029); linear 0.5 encodes to 0.7354.
        assert!((srgb_to_linear(188.0 / 255.0) - 0.5029).abs() < 1e-3);
        assert!((linear_to_srgb(0.5) - 0.7354).abs() < 1e-3);
        assert_eq!(linear_to_srgb(0.0), 0.0);
        assert!((linear_to_srgb(1.0) - 1.0).abs() < 1e-6);
        // The two pieces of the curve meet: continuity at the threshold.
        let a = 0.04045f32;
        assert!((a / 12.92 - ((a + 0.055) / 1.055).powf(2.4)).abs() < 1e-6);
    }

    #[test]
    fn srgb8_table_agrees_with_the_curve() {
        for i in 0..=255u8 {
            assert_eq!(linear_to_srgb8(srgb_to_linear(i as f32 / 255.0)), i);
        }
        let mut disagreements = 0;
        for k in 0..100_000 {
            let v = k as f32 / 100_000.0;
            if linear_to_srgb8(v) != to_u8(linear_to_srgb(v)) {
                disagreements += 1; // only possible within float rounding of a boundary
            }
        }
        assert!(disagreements <= 2, "{disagreements}");
        assert_eq!(linear_to_srgb8(-1.0), 0);
        assert_eq!(linear_to_srgb8(5.0), 255);
        assert_eq!(linear_to_srgb8(f32::NAN), 0);
    }

    #[test]
    fn nan_and_out_of_range_are_safe() {
        assert_eq!(to_u8(f32::NAN), 0);
        assert_eq!(to_u8(2.0), 255);
        assert_eq!(to_u8(-1.0), 0);
        assert_eq!(linear_to_srgb(f32::NAN), 0.0);
    }
}
