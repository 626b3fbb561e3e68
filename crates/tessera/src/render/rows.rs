//! The tiles' rows of the frame's pixels: float colours or 8-bit RGB, written by the tiles in
//! parallel (each owns its rows).

use super::display::Display;
use super::TILE;
use crate::math::Color;
use crate::output::ColorSpace;
use rayon::prelude::*;

/// The memory a frame's pixels go to (resized to the image).
pub(crate) enum FramePixels<'a> {
    Float(&'a mut Vec<Color>),
    /// Three bytes a pixel, encoded in the colour space after the display transform.
    Rgb8(&'a mut Vec<u8>, ColorSpace, Display),
}

/// One tile's rows of the frame (disjoint from every other tile's).
pub(crate) enum TileRows<'a> {
    Float(Vec<&'a mut [Color]>),
    Rgb8(Vec<&'a mut [u8]>, ColorSpace, Display),
}

impl<'a> TileRows<'a> {
    /// The frame's pixels (resized to `width`×`height`) cut into the rows of each of its
    /// `tiles` tiles.
    pub(crate) fn of_frame(
        pixels: FramePixels<'a>,
        width: usize,
        height: usize,
        tiles: usize,
    ) -> Vec<TileRows<'a>> {
        fn sized<T: Copy + Default>(v: &mut Vec<T>, len: usize) -> &mut Vec<T> {
            if v.len() != len {
                v.clear();
                v.resize(len, T::default());
            }
            v
        }
        let t = TILE as usize;
        match pixels {
            FramePixels::Float(v) => split_into_tiles(sized(v, width * height), width, 1, t, tiles)
                .into_iter()
                .map(TileRows::Float)
                .collect(),
            FramePixels::Rgb8(v, cs, d) => {
                split_into_tiles(sized(v, 3 * width * height), width, 3, t, tiles)
                    .into_iter()
                    .map(|r| TileRows::Rgb8(r, cs, d))
                    .collect()
            }
        }
    }

    /// The tile's rows as colours, when the frame stores colours (samples are then shaded
    /// straight into it).
    pub(crate) fn colors(&mut self) -> Option<&mut [&'a mut [Color]]> {
        match self {
            TileRows::Float(rows) => Some(rows),
            TileRows::Rgb8(..) => None,
        }
    }

    /// Sets every pixel of the tile to `c`.
    pub(crate) fn fill(&mut self, c: Color) {
        match self {
            TileRows::Float(rows) => rows.iter_mut().for_each(|r| r.fill(c)),
            TileRows::Rgb8(rows, cs, d) => {
                // One row's bytes made once, then copied into every row.
                let mut px = [0u8; 3];
                crate::output::encode_rgb8(&[d.apply(c)], &mut px, *cs);
                let mut pattern = [0u8; 3 * TILE as usize];
                for d in pattern.chunks_exact_mut(3) {
                    d.copy_from_slice(&px);
                }
                for r in rows.iter_mut() {
                    let k = r.len().min(pattern.len());
                    r[..k].copy_from_slice(&pattern[..k]);
                }
            }
        }
    }

    /// Stores row `y` of the tile's resolved pixels.
    pub(crate) fn put_row(&mut self, y: usize, row: &[Color]) {
        match self {
            TileRows::Float(rows) => rows[y].copy_from_slice(row),
            TileRows::Rgb8(rows, cs, d) if d.is_identity() => {
                crate::output::encode_rgb8(row, rows[y], *cs)
            }
            TileRows::Rgb8(rows, cs, d) => {
                let mut shown = [Color::ZERO; TILE as usize];
                d.apply_all(row, &mut shown);
                crate::output::encode_rgb8(&shown[..row.len().min(TILE as usize)], rows[y], *cs)
            }
        }
    }
}

/// Each tile's rows of a row-major image `width` pixels wide cut into `tile`×`tile` tiles
/// (disjoint slices, so tiles can write their pixels in parallel), tile ty·tiles_x + tx at
/// index `ty·⌈width/tile⌉ + tx`; `tiles` is the number of tiles. A pixel is `per_pixel`
/// elements of the slice.
fn split_into_tiles<T: Send>(
    image: &mut [T],
    width: usize,
    per_pixel: usize,
    tile: usize,
    tiles: usize,
) -> Vec<Vec<&mut [T]>> {
    let tiles_x = width.div_ceil(tile);
    let band = width * per_pixel * tile;
    if band == 0 {
        return (0..tiles).map(|_| Vec::new()).collect();
    }
    // A band of `tile` rows at a time, the bands in parallel (cutting a 1080p frame's rows
    // into its tiles' pieces took a quarter of a millisecond on one thread); the tiles come
    // out in order, band by band.
    let mut out: Vec<Vec<&mut [T]>> = image
        .par_chunks_mut(band)
        .flat_map_iter(|rows| {
            let mut band_tiles: Vec<Vec<&mut [T]>> =
                (0..tiles_x).map(|_| Vec::with_capacity(tile)).collect();
            for row in rows.chunks_mut(width * per_pixel) {
                for (t, seg) in band_tiles.iter_mut().zip(row.chunks_mut(tile * per_pixel)) {
                    t.push(seg);
                }
            }
            band_tiles
        })
        .collect();
    out.truncate(tiles);
    while out.len() < tiles {
        out.push(Vec::new());
    }
    out
}
