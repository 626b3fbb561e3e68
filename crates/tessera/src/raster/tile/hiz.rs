//! A coarse depth bound per 8×8 block of a tile (a one-level hierarchical depth buffer): the
//! farthest depth stored in the block, or more. A triangle none of whose depths is nearer than
//! that fails the depth test LESS at every sample of the block, so the block is skipped
//! without testing a sample. In a model of many overlapping parts (an engine's) most of what
//! is rasterized lies behind what was drawn before.
//!
//! The bound starts at +∞ and stays valid without being updated, since the depth test only ever lowers stored
//! depths; it is tightened where that is cheap: from the samples themselves after a partly
//! covered block of a larger box is filled, and from the triangle's farthest depth where a
//! triangle covers a whole block. A box of at most one block leaves the bounds as they are:
//! refreshing after it gained nothing measurable, on a dense mesh or on an engine's parts.

use super::{Rect, BLOCK};
use wide::f32x8;

/// The most blocks a tile may have for the bound to be kept (a 128 × 128-sample tile).
const MAX_BLOCKS: usize = 256;

/// The bounds of a tile's blocks, row-major on the tile's 8×8 grid.
pub(super) struct HiZ {
    far: [f32; MAX_BLOCKS],
    cols: usize,
    on: bool,
}

/// A box of samples `(x0, y0, x1, y1)`, inclusive.
type Box4 = (i32, i32, i32, i32);

impl HiZ {
    /// The bounds of the tile `r`, all +∞ to begin with: a bound for whatever depths the
    /// tile holds (a tile's buffer is cleared to +∞ before it is rasterized, so scanning it
    /// would find nothing nearer), tightened as triangles are drawn. `on` false (no depth
    /// test) or a tile of too many blocks keeps no bounds, and hides nothing.
    pub(super) fn new(r: Rect, on: bool) -> HiZ {
        let cols = r.width().div_ceil(BLOCK as usize);
        let rows = r.height().div_ceil(BLOCK as usize);
        HiZ {
            far: [f32::INFINITY; MAX_BLOCKS],
            cols,
            on: on && cols * rows <= MAX_BLOCKS,
        }
    }

    /// The blocks `[bx0, bx1] × [by0, by1]` the box `b` meets.
    #[inline]
    fn blocks(r: Rect, (x0, y0, x1, y1): Box4) -> (usize, usize, usize, usize) {
        // c ≥ c0 inside the tile: a shift.
        let g = |c: i32, c0: i32| ((c - c0) as u32 >> BLOCK.trailing_zeros()) as usize;
        (g(x0, r.x0), g(y0, r.y0), g(x1, r.x0), g(y1, r.y0))
    }

    /// Whether a triangle whose depths are all at least `near` fails the depth test at every
    /// sample of the box `b`: `near` is no nearer than the bound of any block `b` meets.
    ///
    /// `near` is lowered by a millionth first, so that the f64 arithmetic of a sample's depth
    /// (which rounds to the f32 vertex depths' range, but is computed from the row's first
    /// sample, possibly outside the triangle) can never come out nearer than it.
    #[inline]
    pub(super) fn hidden(&self, r: Rect, b: Box4, near: f32) -> bool {
        if !self.on {
            return false;
        }
        let near = near - (near.abs() * 1e-6 + 1e-30);
        let (bx0, by0, bx1, by1) = Self::blocks(r, b);
        (by0..=by1).all(|by| {
            let row = by * self.cols;
            self.far
                .get(row + bx0..=row + bx1)
                .is_some_and(|row| row.iter().all(|&f| near >= f))
        })
    }

    /// Recomputes the bounds of the blocks the box `b` meets from the samples.
    pub(super) fn refresh(&mut self, r: Rect, b: Box4, depth: &[f32], w: usize) {
        if !self.on {
            return;
        }
        let (bx0, by0, bx1, by1) = Self::blocks(r, b);
        let (tw, th) = (r.width(), r.height());
        let side = BLOCK as usize;
        for by in by0..=by1 {
            let rows = by * side..((by + 1) * side).min(th);
            for bx in bx0..=bx1 {
                let (c0, c1) = (bx * side, ((bx + 1) * side).min(tw));
                // The farthest stored depth; NaN (which no depth passes) counts as nearest.
                let far = if c1 - c0 == side {
                    let mut m = f32x8::splat(f32::NEG_INFINITY);
                    for y in rows.clone() {
                        if let Some(row) = depth.get(y * w + c0..).and_then(|d| d.first_chunk()) {
                            // `max` keeps the other lane where one is NaN.
                            m = m.max(f32x8::from(*row));
                        }
                    }
                    m.to_array().into_iter().fold(f32::NEG_INFINITY, f32::max)
                } else {
                    rows.clone()
                        .filter_map(|y| depth.get(y * w + c0..y * w + c1))
                        .flatten()
                        .fold(f32::NEG_INFINITY, |m, &z| m.max(z))
                };
                self.far[by * self.cols + bx] = far;
            }
        }
    }

    /// After a triangle whose depths are all at most `far` covered every sample of the box
    /// `b`: each block wholly inside `b` now holds depths no farther than `far` (raised by a
    /// millionth, as [`HiZ::hidden`] lowers).
    #[inline]
    pub(super) fn covered(&mut self, r: Rect, (x0, y0, x1, y1): Box4, far: f32) {
        if !self.on {
            return;
        }
        let far = far + (far.abs() * 1e-6 + 1e-30);
        let side = BLOCK as usize;
        // Blocks from the first whose start is in the box to the last whose end is.
        let first = |c: i32, c0: i32| ((c - c0) as usize).div_ceil(side);
        let last_end = |c: i32, c0: i32, n: usize| {
            let end = (c - c0 + 1) as usize;
            if end == n {
                n.div_ceil(side)
            } else {
                end / side
            }
        };
        let (bx0, by0) = (first(x0, r.x0), first(y0, r.y0));
        let (bx1, by1) = (
            last_end(x1, r.x0, r.width()),
            last_end(y1, r.y0, r.height()),
        );
        for by in by0..by1 {
            let row = by * self.cols;
            if let Some(row) = self.far.get_mut(row + bx0..row + bx1) {
                for f in row {
                    *f = f.min(far);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 20 × 12 tile at (4, 8): blocks of 8 × 8, the last column 4 wide and the last row 4
    /// high.
    const R: Rect = Rect {
        x0: 4,
        y0: 8,
        x1: 24,
        y1: 20,
    };

    #[test]
    fn the_bounds_are_the_farthest_depths_and_hide_only_what_lies_behind_them() {
        let (w, h) = (R.width(), R.height());
        // Depth 0.5 everywhere, one sample of the middle block farther (0.9), one of the
        // partial corner block NaN.
        let mut depth = vec![0.5f32; w * h];
        depth[3 * w + 12] = 0.9;
        depth[10 * w + 17] = f32::NAN;
        let mut hiz = HiZ::new(R, true);
        // Before any refresh the bounds hide nothing.
        assert!(!hiz.hidden(R, (R.x0, R.y0, R.x1 - 1, R.y1 - 1), 1e30));
        hiz.refresh(R, (R.x0, R.y0, R.x1 - 1, R.y1 - 1), &depth, w);
        let in_block = |bx: i32, by: i32| {
            let (x, y) = (R.x0 + 8 * bx, R.y0 + 8 * by);
            (x, y, x + 1, y + 1)
        };
        // Behind 0.5 is hidden where the block's farthest is 0.5, not where it is 0.9; NaN
        // counts as nearest (nothing passes it).
        assert!(hiz.hidden(R, in_block(0, 0), 0.6));
        assert!(!hiz.hidden(R, in_block(1, 0), 0.6));
        assert!(hiz.hidden(R, in_block(1, 0), 0.95));
        assert!(hiz.hidden(R, in_block(2, 1), 0.6));
        // Nearer than the depths, or equal (within the millionth), is not hidden.
        assert!(!hiz.hidden(R, in_block(0, 0), 0.4));
        assert!(!hiz.hidden(R, in_block(0, 0), 0.5));
        // A box over two blocks is hidden only if it is in both.
        assert!(!hiz.hidden(R, (R.x0 + 6, R.y0, R.x0 + 9, R.y0 + 1), 0.6));
        // Off: nothing hidden.
        assert!(!HiZ::new(R, false).hidden(R, in_block(0, 0), 0.9));

        // A triangle covering from the middle of block 0 to the tile's right edge, at most
        // 0.3 deep: block 0 is not wholly covered, blocks 1 and 2 (partial, at the edge) are.
        hiz.covered(R, (R.x0 + 3, R.y0, R.x1 - 1, R.y0 + 7), 0.3);
        assert!(!hiz.hidden(R, in_block(0, 0), 0.4));
        assert!(hiz.hidden(R, in_block(1, 0), 0.4));
        assert!(hiz.hidden(R, in_block(2, 0), 0.4));
        assert!(!hiz.hidden(R, in_block(1, 1), 0.4));

        // Refreshed from the samples, the bound is what they hold again.
        depth[2 * w + 9] = 0.7;
        hiz.refresh(R, in_block(1, 0), &depth, w);
        assert!(!hiz.hidden(R, in_block(1, 0), 0.6));
        assert!(hiz.hidden(R, in_block(1, 0), 0.95));
    }
}
