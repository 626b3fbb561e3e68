//! Textures (§11.1–11.3): texel storage ([`Texture`]), how it is read ([`Sampler`]: wrap modes and
//! reconstruction filters) and the built-in images ([`test_image`]).
//!
//! Texture space: u to the right, v up, (0,0) at the image's bottom-left (Figure 11.4). Texel
//! (i, j) covers u ∈ [i/W, (i+1)/W], v ∈ [j/H, (j+1)/H]; its centre is at ((i+½)/W, (j+½)/H).
//! Storage row j = 0 is therefore the *bottom* row of the picture: images read from files (top row
//! first) are flipped on load.

pub mod coords;
pub mod cubemap;
pub mod environment;
pub mod filter_math;
pub mod lanes;
pub mod mipmap;
pub mod noise;
pub mod prefilter;
pub mod procedural;
pub mod sampler;
pub mod test_image;

pub use coords::{Space, TexCoordFn};
pub use cubemap::{CubeLayout, CubeMap};
pub use environment::{EnvImage, Environment};
pub use mipmap::{DownsampleFilter, MipMap};
pub use sampler::{Filter, Footprint, LodMetric, Sampler, TexelCounter, Wrap};

use crate::math::Vec4;
use crate::mode::modes;

modes! {
    /// How texels are laid out in memory (chapter 12's tiled multidimensional arrays).
    #[derive(Default)]
    pub enum Layout ("texel layout") {
        /// Row after row (the default: tiles do not pay for these filters, as `tessera figure
        /// grazing-plane --layouts` measures; docs/filters.md).
        #[default]
        RowMajor = "row-major" | "rows",
        /// 8×8-texel tiles, tile after tile, rows inside a tile: a bilinear or EWA footprint
        /// touches one or a few tiles (1 KiB each) instead of several distant rows.
        Tiled = "tiled",
    }
}

/// Tile side of [`Layout::Tiled`] as a shift (8 texels).
const TILE_SHIFT: u32 = 3;
const TILE_MASK: u32 = (1 << TILE_SHIFT) - 1;

/// A 2D texture of linear RGBA texels, row j = 0 at v = 0 (the bottom of the picture).
#[derive(Clone, Debug)]
pub struct Texture {
    width: u32,
    height: u32,
    layout: Layout,
    /// Tiles per row (Tiled layout).
    tiles_x: u32,
    texels: Vec<Vec4>,
    /// The same texels as 8-bit unsigned normalised values (x·255), when the texture holds
    /// them (see [`Texture::compact8`]): a quarter of the memory, read instead of `texels`.
    unorm8: Option<Vec<[u8; 4]>>,
}

impl Texture {
    /// A texture from texels given bottom row first. Panics if the length is not `width*height`
    /// or a side is zero (a programming error: loaders check sizes before calling this).
    pub fn new(width: u32, height: u32, texels: Vec<Vec4>) -> Self {
        assert!(width > 0 && height > 0, "texture sides must be positive");
        assert_eq!(texels.len(), width as usize * height as usize);
        Texture {
            width,
            height,
            layout: Layout::RowMajor,
            tiles_x: 0,
            texels,
            unorm8: None,
        }
    }

    /// Whether every channel of every texel is exactly an 8-bit value k/255 (as a linear 8-bit
    /// image is, texel for texel).
    pub fn is_exactly_8bit(&self) -> bool {
        self.texels.iter().all(|c| {
            c.to_array().iter().all(|&x| {
                let q = (x * 255.0).round();
                (0.0..=255.0).contains(&q) && (q / 255.0 - x).abs() <= 1e-6
            })
        })
    }

    /// Stores the texels as 8-bit unsigned normalised values (rounded to the nearest k/255,
    /// clamped to [0, 1]) and drops the float copy: what an RGBA8 texture in OpenGL holds. For
    /// a texture that [`Texture::is_exactly_8bit`] this changes no texel.
    pub fn compact8(mut self) -> Texture {
        let q = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
        self.unorm8 = Some(
            self.texels
                .iter()
                .map(|c| [q(c.x), q(c.y), q(c.z), q(c.w)])
                .collect(),
        );
        self.texels = Vec::new();
        self
    }

    /// Whether the texels are held as 8-bit values.
    pub fn is_compact8(&self) -> bool {
        self.unorm8.is_some()
    }

    /// The 8-bit texels, bottom row first, when the texture holds them in row-major order.
    pub(crate) fn unorm8_rows(&self) -> Option<&[[u8; 4]]> {
        match self.layout {
            Layout::RowMajor => self.unorm8.as_deref(),
            Layout::Tiled => None,
        }
    }

    /// The same texels in another layout.
    pub fn with_layout(self, layout: Layout) -> Texture {
        if layout == self.layout {
            return self;
        }
        let (w, h) = (self.width, self.height);
        let tiles_x = w.div_ceil(1 << TILE_SHIFT);
        let tiles_y = h.div_ceil(1 << TILE_SHIFT);
        let mut out = Texture {
            width: w,
            height: h,
            layout,
            tiles_x,
            texels: Vec::new(),
            unorm8: None,
        };
        let len = match layout {
            Layout::RowMajor => (w * h) as usize,
            Layout::Tiled => ((tiles_x * tiles_y) as usize) << (2 * TILE_SHIFT),
        };
        if let Some(src) = &self.unorm8 {
            let mut dst = vec![[0u8; 4]; len];
            for j in 0..h {
                for i in 0..w {
                    dst[out.address(i, j)] = src[self.address(i, j)];
                }
            }
            out.unorm8 = Some(dst);
            return out;
        }
        out.texels = vec![Vec4::ZERO; len];
        for j in 0..h {
            for i in 0..w {
                let a = out.address(i, j);
                out.texels[a] = self.texel(i, j);
            }
        }
        out
    }

    pub fn layout(&self) -> Layout {
        self.layout
    }

    #[inline]
    fn address(&self, i: u32, j: u32) -> usize {
        match self.layout {
            Layout::RowMajor => j as usize * self.width as usize + i as usize,
            Layout::Tiled => {
                let tile = (j >> TILE_SHIFT) * self.tiles_x + (i >> TILE_SHIFT);
                ((tile as usize) << (2 * TILE_SHIFT))
                    + (((j & TILE_MASK) << TILE_SHIFT) | (i & TILE_MASK)) as usize
            }
        }
    }

    /// A texture from 8-bit RGBA rows given top row first, as image files store them. With `srgb`
    /// the colour channels are decoded from sRGB to linear (alpha is always linear).
    pub fn from_rgba8_top_down(width: u32, height: u32, rgba: &[u8], srgb: bool) -> Self {
        let table = crate::math::srgb8_to_linear_table();
        let (w, h) = (width as usize, height as usize);
        assert_eq!(rgba.len(), w * h * 4);
        let mut texels = Vec::with_capacity(w * h);
        for j in 0..h {
            let row = &rgba[(h - 1 - j) * w * 4..(h - j) * w * 4];
            for px in row.chunks_exact(4) {
                let c = |k: usize| {
                    if srgb {
                        table[px[k] as usize]
                    } else {
                        px[k] as f32 / 255.0
                    }
                };
                texels.push(Vec4::new(c(0), c(1), c(2), px[3] as f32 / 255.0));
            }
        }
        Texture::new(width, height, texels)
    }

    /// A texture of one colour.
    pub fn solid(c: Vec4) -> Self {
        Texture::new(1, 1, vec![c])
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// The texel at column i, row j (j = 0 at the bottom). Both must be in range.
    #[inline(always)]
    pub fn texel(&self, i: u32, j: u32) -> Vec4 {
        debug_assert!(i < self.width && j < self.height);
        let a = self.address(i, j);
        match &self.unorm8 {
            Some(t) => Vec4::from_array(t[a].map(f32::from)) * (1.0 / 255.0),
            None => self.texels[a],
        }
    }

    /// The texel at column i, row j as stored: an 8-bit texel's channels as the whole numbers
    /// 0…255, a float texel as it is. Times [`Texture::stored_scale`] it is
    /// [`Texture::texel`], bit for bit.
    #[inline(always)]
    pub fn texel_stored(&self, i: u32, j: u32) -> Vec4 {
        debug_assert!(i < self.width && j < self.height);
        let a = self.address(i, j);
        match &self.unorm8 {
            Some(t) => Vec4::from_array(t[a].map(f32::from)),
            None => self.texels[a],
        }
    }

    /// What [`Texture::texel_stored`] values are multiplied by to give [0, 1] values: 1/255
    /// for 8-bit texels, 1 for float ones. Filters sum weighted stored values and scale the
    /// sum once (one multiplication per channel instead of one per texel and channel; for
    /// float texels the scaling by 1 changes nothing).
    #[inline(always)]
    pub fn stored_scale(&self) -> f32 {
        if self.unorm8.is_some() {
            1.0 / 255.0
        } else {
            1.0
        }
    }

    /// All texels, row-major from the bottom row.
    pub fn texels(&self) -> Vec<Vec4> {
        let mut v = Vec::with_capacity((self.width * self.height) as usize);
        for j in 0..self.height {
            for i in 0..self.width {
                v.push(self.texel(i, j));
            }
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stored_texels_times_the_stored_scale_are_the_texels() {
        let (w, h) = (5, 3);
        let texels: Vec<Vec4> = (0..w * h)
            .map(|k| Vec4::new(k as f32 / 255.0, 0.5, 1.0, (3 * k % 256) as f32 / 255.0))
            .collect();
        let float = Texture::new(w, h, texels.clone());
        let eight = Texture::new(w, h, texels).compact8();
        assert_eq!(float.stored_scale(), 1.0);
        assert_eq!(eight.stored_scale(), 1.0 / 255.0);
        for t in [&float, &eight, &eight.clone().with_layout(Layout::Tiled)] {
            for j in 0..h {
                for i in 0..w {
                    let s = t.texel_stored(i, j);
                    assert_eq!(s * t.stored_scale(), t.texel(i, j), "({i}, {j})");
                    if t.is_compact8() {
                        // Whole numbers 0…255.
                        assert!(s.to_array().iter().all(|&c| c == c.round() && c <= 255.0));
                    }
                }
            }
        }
    }

    #[test]
    fn tiled_layout_reads_the_same_texels() {
        // Sizes that are not multiples of the tile side, too.
        for (w, h) in [(1, 1), (8, 8), (13, 29), (64, 3)] {
            let texels: Vec<Vec4> = (0..w * h).map(|k| Vec4::splat(k as f32)).collect();
            let row = Texture::new(w, h, texels.clone());
            let tiled = row.clone().with_layout(Layout::Tiled);
            assert_eq!(tiled.layout(), Layout::Tiled);
            for j in 0..h {
                for i in 0..w {
                    assert_eq!(tiled.texel(i, j), row.texel(i, j));
                }
            }
            assert_eq!(tiled.with_layout(Layout::RowMajor).texels(), texels);
        }
    }

    #[test]
    fn exactly_8bit_textures_compact_without_changing_a_texel() {
        let texels: Vec<Vec4> = (0..64u32)
            .map(|k| Vec4::new(k as f32, (255 - k) as f32, 17.0, 255.0) / 255.0)
            .collect();
        let t = Texture::new(8, 8, texels.clone());
        assert!(t.is_exactly_8bit());
        let c = t.clone().compact8();
        assert!(c.is_compact8());
        for layout in [Layout::RowMajor, Layout::Tiled] {
            let c = c.clone().with_layout(layout);
            for j in 0..8 {
                for i in 0..8 {
                    assert!((c.texel(i, j) - t.texel(i, j)).abs().max_element() < 1e-7);
                }
            }
        }
        // A float texture that is not 8-bit stays float in a mipmap.
        let f = Texture::new(2, 2, vec![Vec4::splat(0.1234); 4]);
        assert!(!f.is_exactly_8bit());
        let m =
            MipMap::new(f, DownsampleFilter::Box, (Wrap::Repeat, Wrap::Repeat)).compact8_if_exact();
        assert!(!m.base().is_compact8());
    }
}
