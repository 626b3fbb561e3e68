//! The tiles' rows of the frame's pixels: float colours or 8-bit RGB, written by the tiles in
//! parallel (each owns its rows).

use super::display::Display;
use super::TILE;
use crate::math::Color;
use crate::output::ColorSpace;

/// The memory a frame's pixels go to (resized to the image).
pub(crate) enum FramePixels<'a> {
    Float(&'a mut Vec<Color>),
    /// Three bytes a pixel, encoded in the colour space after the display transform.
    Rgb8(&'a mut Vec<u8>, ColorSpace, Display),
}

/// The frame's pixels cut into rows of tiles: every tile's row pieces in one list, tile after
/// tile (so that handing them to the tiles makes no allocation per tile).
pub(crate) enum FrameRows<'a> {
    Float(Vec<&'a mut [Color]>, Tiling),
    Rgb8(Vec<&'a mut [u8]>, Tiling, ColorSpace, Display),
}

/// How a frame is cut into tiles: its height and number of tiles across.
#[derive(Clone, Copy)]
pub(crate) struct Tiling {
    height: usize,
    tiles_x: usize,
}

/// One tile's rows of the frame (disjoint from every other tile's).
pub(crate) enum TileRows<'b, 'a> {
    Float(&'b mut [&'a mut [Color]]),
    Rgb8(&'b mut [&'a mut [u8]], ColorSpace, Display),
}

impl<'a> FrameRows<'a> {
    /// The frame's pixels (resized to `width`×`height`) cut into its tiles' rows.
    pub(crate) fn of_frame(pixels: FramePixels<'a>, width: usize, height: usize) -> FrameRows<'a> {
        fn sized<T: Copy + Default>(v: &mut Vec<T>, len: usize) -> &mut Vec<T> {
            if v.len() != len {
                v.clear();
                v.resize(len, T::default());
            }
            v
        }
        let t = TILE as usize;
        let tiling = Tiling {
            height,
            tiles_x: width.div_ceil(t),
        };
        match pixels {
            FramePixels::Float(v) => FrameRows::Float(
                split_into_tiles(sized(v, width * height), width, 1, t),
                tiling,
            ),
            FramePixels::Rgb8(v, cs, d) => FrameRows::Rgb8(
                split_into_tiles(sized(v, 3 * width * height), width, 3, t),
                tiling,
                cs,
                d,
            ),
        }
    }

    /// Each of the frame's `tiles` tiles' rows, tile ty·tiles_x + tx at that index (a tile
    /// beyond the frame has none).
    pub(crate) fn tiles(&mut self, tiles: usize) -> Vec<TileRows<'_, 'a>> {
        fn cut<'b, T, R>(
            mut rest: &'b mut [T],
            tiling: Tiling,
            tiles: usize,
            mut wrap: impl FnMut(&'b mut [T]) -> R,
        ) -> Vec<R> {
            let t = TILE as usize;
            (0..tiles)
                .map(|ti| {
                    let y0 = (ti / tiling.tiles_x.max(1)) * t;
                    let n = tiling.height.saturating_sub(y0).min(t).min(rest.len());
                    let (mine, after) = std::mem::take(&mut rest).split_at_mut(n);
                    rest = after;
                    wrap(mine)
                })
                .collect()
        }
        match self {
            FrameRows::Float(rows, tiling) => cut(rows, *tiling, tiles, TileRows::Float),
            FrameRows::Rgb8(rows, tiling, cs, d) => {
                let (cs, d) = (*cs, *d);
                cut(rows, *tiling, tiles, |r| TileRows::Rgb8(r, cs, d))
            }
        }
    }
}

impl<'b, 'a> TileRows<'b, 'a> {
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

/// The row pieces of a row-major image `width` pixels wide cut into `tile`×`tile` tiles
/// (disjoint slices, so tiles can write their pixels in parallel): band after band of `tile`
/// rows, and within a band tile after tile, each tile's pieces top to bottom. A pixel is
/// `per_pixel` elements of the slice.
fn split_into_tiles<T>(
    image: &mut [T],
    width: usize,
    per_pixel: usize,
    tile: usize,
) -> Vec<&mut [T]> {
    let row = width * per_pixel;
    if row == 0 {
        return Vec::new();
    }
    let tiles_x = width.div_ceil(tile);
    let mut out: Vec<&mut [T]> = Vec::new();
    out.resize_with(image.len() / row * tiles_x, Default::default);
    // Each row's pieces straight to their places: row r of a band of n rows, tile tx of it,
    // goes to the band's start + tx·n + r.
    let mut base = 0;
    for band in image.chunks_mut(row * tile) {
        let n = band.len() / row;
        for (r, line) in band.chunks_mut(row).enumerate() {
            for (tx, piece) in line.chunks_mut(tile * per_pixel).enumerate() {
                out[base + tx * n + r] = piece;
            }
        }
        base += n * tiles_x;
    }
    out
}
