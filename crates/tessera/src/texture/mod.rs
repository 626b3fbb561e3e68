//! Textures (§11.1–11.3): texel storage ([`Texture`]), how it is read ([`Sampler`]: wrap modes and
//! reconstruction filters) and the built-in images ([`test_image`]).
//!
//! Texture space: u to the right, v up, (0,0) at the image's bottom-left (Figure 11.4). Texel
//! (i, j) covers u ∈ [i/W, (i+1)/W], v ∈ [j/H, (j+1)/H]; its centre is at ((i+½)/W, (j+½)/H).
//! Storage row j = 0 is therefore the *bottom* row of the picture: images read from files (top row
//! first) are flipped on load.

pub mod sampler;
pub mod test_image;

pub use sampler::{Filter, Sampler, Wrap};

use crate::math::Vec4;

/// A 2D texture of linear RGBA texels, row j = 0 at v = 0 (the bottom of the picture).
#[derive(Clone, Debug)]
pub struct Texture {
    width: u32,
    height: u32,
    texels: Vec<Vec4>,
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
            texels,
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
    #[inline]
    pub fn texel(&self, i: u32, j: u32) -> Vec4 {
        debug_assert!(i < self.width && j < self.height);
        self.texels[j as usize * self.width as usize + i as usize]
    }

    pub fn texels(&self) -> &[Vec4] {
        &self.texels
    }
}
