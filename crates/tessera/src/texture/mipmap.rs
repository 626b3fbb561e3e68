//! Mipmaps (§11.3.3): the image pyramid, level 0 the texture itself, level k+1 half the size
//! of level k on each side (rounded down, at least 1, as OpenGL 4.6 §8.14.3 sizes levels), down
//! to 1×1.
//!
//! Downsampling filters:
//! - [`DownsampleFilter::Box`]: each texel of level k+1 is the exact area average of the level-k
//!   texels under its square. For even sizes that is the 2×2 average of the text; for odd sizes
//!   the square spans 2 + 1/⌊n/2⌋ texels and the texels it cuts count by the fraction covered,
//!   so every level keeps the exact mean of the image.
//! - [`DownsampleFilter::Lanczos`]: a separable Lanczos-2 windowed sinc scaled to the level's
//!   texel size (support ±2 texels of the new level), which keeps detail sharper and aliases
//!   less than the box; negative lobes are clamped so colours stay ≥ 0. Taps outside the image
//!   follow the texture's wrap modes.

use super::{Texture, Wrap};
use crate::math::Vec4;
use crate::mode::modes;

modes! {
    #[derive(Default)]
    pub enum DownsampleFilter ("mipmap filter") {
        #[default]
        Box = "box",
        Lanczos = "lanczos" | "lanczos2",
    }
}

/// A texture and its pyramid of downsampled levels.
#[derive(Clone, Debug)]
pub struct MipMap {
    levels: Vec<Texture>,
    /// Every level's 8-bit texels in one array, for the eight-lane kernels
    /// ([`super::lanes`]); built on first use (None when the levels are not 8-bit row-major).
    packed: std::sync::OnceLock<Option<super::lanes::Packed8>>,
}

impl MipMap {
    /// Builds the full pyramid down to 1×1. `wrap` gives the boundary rule for filters whose
    /// taps reach past the edge.
    ///
    /// # Example
    ///
    /// ```
    /// use tessera::math::Vec4;
    /// use tessera::texture::{DownsampleFilter, MipMap, Texture, Wrap};
    ///
    /// // A 4×2 texture: its pyramid is 4×2, 2×1, 1×1, each level the exact box average.
    /// let texels = vec![Vec4::ONE, Vec4::ZERO, Vec4::ONE, Vec4::ZERO, Vec4::ZERO, Vec4::ONE, Vec4::ZERO, Vec4::ONE];
    /// let mip = MipMap::new(Texture::new(4, 2, texels), DownsampleFilter::Box, (Wrap::Repeat, Wrap::Repeat));
    /// assert_eq!(mip.levels(), 3);
    /// assert_eq!((mip.level(1).width(), mip.level(1).height()), (2, 1));
    /// assert_eq!(mip.level(2).texel(0, 0), Vec4::splat(0.5));
    /// ```
    pub fn new(base: Texture, filter: DownsampleFilter, wrap: (Wrap, Wrap)) -> MipMap {
        let mut levels = vec![base];
        while let Some(last) = levels.last() {
            if last.width() == 1 && last.height() == 1 {
                break;
            }
            let next = downsample(last, filter, wrap);
            levels.push(next);
        }
        MipMap::of_levels(levels)
    }

    /// A pyramid given level by level (for diagnostic chains): each level must be half the
    /// previous one (rounded down, at least 1) and the last 1×1.
    pub fn from_levels(levels: Vec<Texture>) -> Result<MipMap, String> {
        if levels.is_empty() {
            return Err("a mipmap needs at least one level".into());
        }
        for k in 1..levels.len() {
            let (a, b) = (&levels[k - 1], &levels[k]);
            if b.width() != (a.width() / 2).max(1) || b.height() != (a.height() / 2).max(1) {
                return Err(format!(
                    "level {k} is {}×{}, expected half of level {}",
                    b.width(),
                    b.height(),
                    k - 1
                ));
            }
        }
        if levels
            .last()
            .is_none_or(|last| last.width() != 1 || last.height() != 1)
        {
            return Err("the last level must be 1×1".into());
        }
        Ok(MipMap::of_levels(levels))
    }

    /// Only level 0: for textures that are never minified.
    pub fn single(base: Texture) -> MipMap {
        MipMap::of_levels(vec![base])
    }

    fn of_levels(levels: Vec<Texture>) -> MipMap {
        MipMap {
            levels,
            packed: std::sync::OnceLock::new(),
        }
    }

    /// The levels packed for the eight-lane kernels, if every level is 8-bit and row-major.
    pub(crate) fn packed8(&self) -> Option<&super::lanes::Packed8> {
        self.packed
            .get_or_init(|| super::lanes::Packed8::new(&self.levels))
            .as_ref()
    }

    pub fn levels(&self) -> usize {
        self.levels.len()
    }

    /// Level k, clamped to the last level.
    #[inline]
    pub fn level(&self, k: usize) -> &Texture {
        &self.levels[k.min(self.levels.len() - 1)]
    }

    pub fn base(&self) -> &Texture {
        &self.levels[0]
    }

    /// Stores every level in the given layout.
    /// Every level stored as 8-bit values ([`Texture::compact8`]), when the base level is
    /// exactly 8-bit (a linear 8-bit image, a built-in image of k/255 values): the base level
    /// unchanged, the smaller levels rounded to the nearest k/255 as an RGBA8 OpenGL texture's
    /// mipmaps are. Other textures (HDR, sRGB-decoded colours) are kept in float.
    pub fn compact8_if_exact(self) -> MipMap {
        if !self.levels[0].is_exactly_8bit() {
            return self;
        }
        MipMap::of_levels(self.levels.into_iter().map(Texture::compact8).collect())
    }

    pub fn with_layout(self, layout: super::Layout) -> MipMap {
        MipMap::of_levels(
            self.levels
                .into_iter()
                .map(|t| t.with_layout(layout))
                .collect(),
        )
    }
}

/// Per output index, the input indices and weights along one axis.
fn weights_1d(n_in: u32, n_out: u32, filter: DownsampleFilter, wrap: Wrap) -> Vec<Vec<(u32, f32)>> {
    let s = n_in as f64 / n_out as f64;
    (0..n_out)
        .map(|i| {
            let mut w: Vec<(u32, f32)> = Vec::new();
            match filter {
                DownsampleFilter::Box => {
                    let (a, b) = (i as f64 * s, (i + 1) as f64 * s);
                    let mut j = a.floor() as u32;
                    while (j as f64) < b && j < n_in {
                        let overlap = (b.min(j as f64 + 1.0) - a.max(j as f64)).max(0.0);
                        if overlap > 0.0 {
                            w.push((j, (overlap / s) as f32));
                        }
                        j += 1;
                    }
                }
                DownsampleFilter::Lanczos => {
                    let c = (i as f64 + 0.5) * s;
                    let radius = 2.0 * s;
                    let j0 = (c - radius).floor() as i64;
                    let j1 = (c + radius).ceil() as i64;
                    let mut total = 0.0;
                    let mut raw = Vec::new();
                    for j in j0..=j1 {
                        let x = (j as f64 + 0.5 - c) / s;
                        let k = lanczos2(x);
                        if k != 0.0 {
                            raw.push((wrap.apply_index(j, n_in), k));
                            total += k;
                        }
                    }
                    for (j, k) in raw {
                        w.push((j, (k / total) as f32));
                    }
                }
            }
            w
        })
        .collect()
}

fn lanczos2(x: f64) -> f64 {
    let x = x.abs();
    if x >= 2.0 {
        0.0
    } else if x < 1e-9 {
        1.0
    } else {
        let px = std::f64::consts::PI * x;
        2.0 * px.sin() * (px / 2.0).sin() / (px * px)
    }
}

/// Level k → level k+1: separable, horizontal pass then vertical pass.
fn downsample(t: &Texture, filter: DownsampleFilter, wrap: (Wrap, Wrap)) -> Texture {
    let (w, h) = (t.width(), t.height());
    let (w2, h2) = ((w / 2).max(1), (h / 2).max(1));
    let wx = weights_1d(w, w2, filter, wrap.0);
    let wy = weights_1d(h, h2, filter, wrap.1);
    let mut tmp = vec![Vec4::ZERO; (w2 * h) as usize];
    for j in 0..h {
        for (i, taps) in wx.iter().enumerate() {
            let mut acc = Vec4::ZERO;
            for &(src, k) in taps {
                acc += t.texel(src, j) * k;
            }
            tmp[(j * w2) as usize + i] = acc;
        }
    }
    let mut out = vec![Vec4::ZERO; (w2 * h2) as usize];
    for (j, taps) in wy.iter().enumerate() {
        for i in 0..w2 as usize {
            let mut acc = Vec4::ZERO;
            for &(src, k) in taps {
                acc += tmp[src as usize * w2 as usize + i] * k;
            }
            out[j * w2 as usize + i] = if filter == DownsampleFilter::Lanczos {
                acc.max(Vec4::ZERO)
            } else {
                acc
            };
        }
    }
    Texture::new(w2, h2, out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mean(t: &Texture) -> f64 {
        let mut s = 0.0;
        for j in 0..t.height() {
            for i in 0..t.width() {
                s += t.texel(i, j).x as f64;
            }
        }
        s / (t.width() * t.height()) as f64
    }

    #[test]
    fn pyramid_sizes_follow_gl() {
        let m = MipMap::new(
            Texture::solid(Vec4::ONE),
            DownsampleFilter::Box,
            (Wrap::Repeat, Wrap::Repeat),
        );
        assert_eq!(m.levels(), 1);
        let t = Texture::new(13, 5, vec![Vec4::ONE; 65]);
        let m = MipMap::new(t, DownsampleFilter::Box, (Wrap::Repeat, Wrap::Repeat));
        let sizes: Vec<_> = (0..m.levels())
            .map(|k| (m.level(k).width(), m.level(k).height()))
            .collect();
        assert_eq!(sizes, vec![(13, 5), (6, 2), (3, 1), (1, 1)]);
    }

    #[test]
    fn box_levels_keep_the_exact_mean_even_for_odd_sizes() {
        // A ramp on a 7×3 texture: every level has the same mean.
        let mut tex = Vec::new();
        for j in 0..3 {
            for i in 0..7 {
                tex.push(Vec4::splat((i * 3 + j * 7) as f32));
            }
        }
        let m = MipMap::new(
            Texture::new(7, 3, tex),
            DownsampleFilter::Box,
            (Wrap::ClampToEdge, Wrap::ClampToEdge),
        );
        let m0 = mean(m.level(0));
        for k in 1..m.levels() {
            assert!((mean(m.level(k)) - m0).abs() < 1e-4, "level {k}");
        }
    }

    #[test]
    fn checkerboard_levels_are_exact_averages() {
        // 8×8 squares of 8 texels: levels 1–3 stay pure black/white, level 4 is a 4×4 checker of
        // 1-texel squares... level 3 has squares of one texel, level 4 averages to 0.5 exactly.
        let t = super::super::test_image::checkerboard(64, 8, Vec4::ONE, Vec4::ZERO);
        let m = MipMap::new(t, DownsampleFilter::Box, (Wrap::Repeat, Wrap::Repeat));
        assert_eq!(m.level(3).width(), 8);
        assert_eq!(m.level(3).texel(0, 0).x, 1.0);
        assert_eq!(m.level(3).texel(1, 0).x, 0.0);
        for k in 4..m.levels() {
            assert_eq!(m.level(k).texel(0, 0).x, 0.5, "level {k}");
        }
    }

    #[test]
    fn lanczos_preserves_constants_and_means() {
        let m = MipMap::new(
            Texture::new(16, 16, vec![Vec4::splat(0.25); 256]),
            DownsampleFilter::Lanczos,
            (Wrap::Repeat, Wrap::Repeat),
        );
        for k in 0..m.levels() {
            assert!((m.level(k).texel(0, 0).x - 0.25).abs() < 1e-6);
        }
        // A smooth periodic pattern (no clamped lobes): the mean is kept on every level.
        let mut tex = Vec::new();
        for j in 0..64 {
            for i in 0..64 {
                let (x, y) = (
                    i as f32 / 64.0 * std::f32::consts::TAU,
                    j as f32 / 64.0 * std::f32::consts::TAU,
                );
                tex.push(Vec4::splat(0.5 + 0.3 * (3.0 * x).sin() * (2.0 * y).cos()));
            }
        }
        let m = MipMap::new(
            Texture::new(64, 64, tex),
            DownsampleFilter::Lanczos,
            (Wrap::Repeat, Wrap::Repeat),
        );
        for k in 0..m.levels() {
            assert!(
                (mean(m.level(k)) - 0.5).abs() < 1e-4,
                "level {k}: {}",
                mean(m.level(k))
            );
        }
        // A hard checkerboard rings; the clamp keeps every texel non-negative.
        let t = super::super::test_image::checkerboard(64, 4, Vec4::ONE, Vec4::ZERO);
        let m = MipMap::new(t, DownsampleFilter::Lanczos, (Wrap::Repeat, Wrap::Repeat));
        for k in 0..m.levels() {
            let l = m.level(k);
            for j in 0..l.height() {
                for i in 0..l.width() {
                    assert!(l.texel(i, j).x >= 0.0);
                }
            }
        }
    }
}
