//! How a texture is read at a point: the wrap mode per axis (§11.2.3) and the reconstruction
//! filter (§11.1 nearest, §11.3.2 bilinear). The conventions are the OpenGL 4.6 specification's
//! (§8.14 "Texture minification", §8.14.2 "Coordinate wrapping and texel selection").

use super::Texture;
use crate::math::{Vec2, Vec4};
use std::fmt;
use std::str::FromStr;

/// What happens to texel indices outside the image (§11.2.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Wrap {
    /// Tiling: the index is taken modulo the size (the text's `texture_lookup_wrap`, first form;
    /// GL's `REPEAT`).
    #[default]
    Repeat,
    /// Clamped to the first and last texel (the text's second lookup, printed with the name
    /// `texture_lookup_wrap` by mistake; it clamps; GL's `CLAMP_TO_EDGE`).
    ClampToEdge,
    /// Reflected every other repetition (GL's `MIRRORED_REPEAT`).
    MirroredRepeat,
}

/// The reconstruction filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Filter {
    /// The texel whose square contains the point (§11.1 `texture_lookup`).
    Nearest,
    /// Bilinear interpolation of the four nearest texel centres (§11.3.2 `tex_sample_bilinear`).
    #[default]
    Bilinear,
}

/// One description of how to read a texture, shared by every caller.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Sampler {
    pub filter: Filter,
    pub wrap_u: Wrap,
    pub wrap_v: Wrap,
}

impl Wrap {
    /// Maps an integer texel index into [0, size) (GL 4.6 Table 8.20's wrap functions).
    #[inline]
    pub fn apply(self, i: i64, size: u32) -> u32 {
        let n = size as i64;
        match self {
            Wrap::Repeat => i.rem_euclid(n) as u32,
            Wrap::ClampToEdge => i.clamp(0, n - 1) as u32,
            Wrap::MirroredRepeat => {
                let m = i.rem_euclid(2 * n);
                (if m < n { m } else { 2 * n - 1 - m }) as u32
            }
        }
    }
}

/// Float texel coordinate → integer for lookups: NaN and huge values become a finite index, so
/// any coordinate is safe (wrapping then brings it into the image).
#[inline]
fn floor_index(x: f32) -> i64 {
    if x.is_nan() {
        0
    } else {
        x.floor().clamp(-(1i64 << 40) as f32, (1i64 << 40) as f32) as i64
    }
}

impl Sampler {
    pub fn new(filter: Filter, wrap: Wrap) -> Self {
        Sampler {
            filter,
            wrap_u: wrap,
            wrap_v: wrap,
        }
    }

    /// Reads texture `t` at texture-space point `uv`.
    #[inline]
    pub fn sample(&self, t: &Texture, uv: Vec2) -> Vec4 {
        match self.filter {
            Filter::Nearest => self.nearest(t, uv),
            Filter::Bilinear => self.bilinear(t, uv),
        }
    }

    /// §11.1: the texel containing (u, v). The text writes i = round(u·W − ½); we use
    /// i = ⌊u·W⌋ as GL does, which is the same index except exactly on texel borders, where GL's
    /// rule picks the texel to the right/above consistently (also for negative u).
    #[inline]
    pub fn nearest(&self, t: &Texture, uv: Vec2) -> Vec4 {
        let i = self
            .wrap_u
            .apply(floor_index(uv.x * t.width() as f32), t.width());
        let j = self
            .wrap_v
            .apply(floor_index(uv.y * t.height() as f32), t.height());
        t.texel(i, j)
    }

    /// §11.3.2 `tex_sample_bilinear`: texel centres at half-texel offsets, weights from the
    /// distances to the four surrounding centres; each of the four indices wrapped separately.
    #[inline]
    pub fn bilinear(&self, t: &Texture, uv: Vec2) -> Vec4 {
        let up = uv.x * t.width() as f32 - 0.5;
        let vp = uv.y * t.height() as f32 - 0.5;
        let iu0 = floor_index(up);
        let iv0 = floor_index(vp);
        // Fractions: b = distance past texel centre iu0 (the text's b_u = 1 − a_u).
        let bu = if up.is_finite() { up - up.floor() } else { 0.0 };
        let bv = if vp.is_finite() { vp - vp.floor() } else { 0.0 };
        let (au, av) = (1.0 - bu, 1.0 - bv);
        let u0 = self.wrap_u.apply(iu0, t.width());
        let u1 = self.wrap_u.apply(iu0 + 1, t.width());
        let v0 = self.wrap_v.apply(iv0, t.height());
        let v1 = self.wrap_v.apply(iv0 + 1, t.height());
        t.texel(u0, v0) * (au * av)
            + t.texel(u0, v1) * (au * bv)
            + t.texel(u1, v0) * (bu * av)
            + t.texel(u1, v1) * (bu * bv)
    }
}

impl fmt::Display for Wrap {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Wrap::Repeat => "repeat",
            Wrap::ClampToEdge => "clamp",
            Wrap::MirroredRepeat => "mirror",
        })
    }
}

impl FromStr for Wrap {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "repeat" | "tile" => Ok(Wrap::Repeat),
            "clamp" | "clamp-to-edge" => Ok(Wrap::ClampToEdge),
            "mirror" | "mirrored-repeat" => Ok(Wrap::MirroredRepeat),
            _ => Err(format!(
                "unknown wrap mode '{s}' (expected repeat, clamp or mirror)"
            )),
        }
    }
}

impl fmt::Display for Filter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Filter::Nearest => "nearest",
            Filter::Bilinear => "bilinear",
        })
    }
}

impl FromStr for Filter {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "nearest" => Ok(Filter::Nearest),
            "bilinear" | "linear" => Ok(Filter::Bilinear),
            _ => Err(format!(
                "unknown filter '{s}' (expected nearest or bilinear)"
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4×2 texture whose texel (i, j) holds (i, j, 0, 1).
    fn index_texture() -> Texture {
        let mut t = Vec::new();
        for j in 0..2 {
            for i in 0..4 {
                t.push(Vec4::new(i as f32, j as f32, 0.0, 1.0));
            }
        }
        Texture::new(4, 2, t)
    }

    #[test]
    fn nearest_picks_the_containing_texel() {
        let t = index_texture();
        let s = Sampler::new(Filter::Nearest, Wrap::Repeat);
        assert_eq!(
            s.sample(&t, Vec2::new(0.1, 0.1)).truncate().truncate(),
            Vec2::new(0.0, 0.0)
        );
        assert_eq!(
            s.sample(&t, Vec2::new(0.9, 0.9)).truncate().truncate(),
            Vec2::new(3.0, 1.0)
        );
        // Texel 1 covers u ∈ [0.25, 0.5).
        assert_eq!(s.sample(&t, Vec2::new(0.25, 0.2)).x, 1.0);
        assert_eq!(s.sample(&t, Vec2::new(0.2499, 0.2)).x, 0.0);
    }

    #[test]
    fn wrap_modes_follow_gl() {
        assert_eq!(Wrap::Repeat.apply(-1, 4), 3);
        assert_eq!(Wrap::Repeat.apply(9, 4), 1);
        assert_eq!(Wrap::ClampToEdge.apply(-7, 4), 0);
        assert_eq!(Wrap::ClampToEdge.apply(9, 4), 3);
        let mirrored: Vec<u32> = (-4..8).map(|i| Wrap::MirroredRepeat.apply(i, 4)).collect();
        assert_eq!(mirrored, vec![3, 2, 1, 0, 0, 1, 2, 3, 3, 2, 1, 0]);
    }

    #[test]
    fn bilinear_is_exact_at_centres_and_between() {
        let t = index_texture();
        let s = Sampler::new(Filter::Bilinear, Wrap::ClampToEdge);
        // At the centre of texel (2, 1): exactly that texel.
        let c = s.sample(&t, Vec2::new(2.5 / 4.0, 1.5 / 2.0));
        assert_eq!((c.x, c.y), (2.0, 1.0));
        // A quarter of the way from centre (1,0) to centre (2,0): i = 1.25; midway in v: j = 0.5.
        let c = s.sample(&t, Vec2::new(1.75 / 4.0, 1.0 / 2.0));
        assert!((c.x - 1.25).abs() < 1e-6 && (c.y - 0.5).abs() < 1e-6, "{c}");
        // Clamp: beyond the edge the edge texel.
        assert_eq!(s.sample(&t, Vec2::new(-3.0, 0.0)).x, 0.0);
        // Repeat: halfway between the last and the first texel centre in u.
        let r = Sampler::new(Filter::Bilinear, Wrap::Repeat);
        assert!((r.sample(&t, Vec2::new(1.0, 0.25)).x - 1.5).abs() < 1e-6);
    }

    #[test]
    fn any_coordinate_is_safe() {
        let t = index_texture();
        for f in [Filter::Nearest, Filter::Bilinear] {
            for w in [Wrap::Repeat, Wrap::ClampToEdge, Wrap::MirroredRepeat] {
                let s = Sampler::new(f, w);
                for uv in [f32::NAN, f32::INFINITY, -1e30, 1e30, 1.0 + 1e-7, -1e-7] {
                    let c = s.sample(&t, Vec2::new(uv, uv));
                    assert!(c.is_finite(), "{f} {w} {uv}");
                }
            }
        }
    }

    #[test]
    fn modes_parse_and_print() {
        for w in [Wrap::Repeat, Wrap::ClampToEdge, Wrap::MirroredRepeat] {
            assert_eq!(w.to_string().parse::<Wrap>().unwrap(), w);
        }
        for f in [Filter::Nearest, Filter::Bilinear] {
            assert_eq!(f.to_string().parse::<Filter>().unwrap(), f);
        }
        assert!("cubic".parse::<Filter>().is_err());
    }
}
