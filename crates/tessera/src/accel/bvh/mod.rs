//! A bounding volume hierarchy (§12.3) over triangles: four boxes to a node, built top-down by
//! the surface-area heuristic over binned centroids (in parallel), stored flat, and traversed
//! by testing a node's four boxes at once in SIMD lanes, nearest first.
//!
//! Four children a node, one ray at a time, rather than a binary tree or packets of rays: the
//! ray tracer's rays are single (primary rays and their shadow and reflection rays go
//! different ways after the first bounce), a four-wide box test fills a 128-bit lane set that
//! every x86-64 CPU has, and a four-way node roughly halves the tree's depth and the number of
//! stack operations of a binary one. A leaf's triangles (up to eight) are tested at once in
//! eight lanes by the watertight test of [`super::triangle`] (see the `leaf` module), and box tests widen their far distance by a few ulps (Ize's
//! conservative traversal) so that a hit on a box's face is never lost to rounding.

mod build;
mod leaf;
mod traverse;

use super::{Hit, Ray, RayQuery};
use crate::math::{Aabb, Vec3};
use wide::f32x4;

/// Children a node has at most.
pub const WIDTH: usize = 4;
/// Triangles a leaf holds at most.
pub const MAX_LEAF: usize = 8;
/// The most triangles a hierarchy indexes (a leaf's first triangle has 28 bits).
pub const MAX_TRIANGLES: usize = 1 << 28;
/// The deepest a tree gets: 48 levels by the heuristic, then median splits, which halve each
/// part at least, for at most 28 more.
pub const MAX_DEPTH: usize = 48 + 28;

/// A node: its children's boxes as lanes (the x, y, z of the low corners, then of the high
/// ones) and its children, each an inner node, a leaf or empty (see [`Child`]).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(crate) struct Node {
    pub(crate) bounds: [f32x4; 6],
    pub(crate) child: [u32; WIDTH],
}

/// How a node's child slot is encoded in its u32.
pub(crate) struct Child;

impl Child {
    /// An unused slot (its box is empty, so no ray enters it).
    pub(crate) const EMPTY: u32 = u32::MAX;
    const LEAF: u32 = 1 << 31;

    #[inline]
    pub(crate) fn leaf(first: usize, count: usize) -> u32 {
        debug_assert!((1..=MAX_LEAF).contains(&count) && first < MAX_TRIANGLES);
        Self::LEAF | (((count - 1) as u32) << 28) | first as u32
    }

    #[inline]
    pub(crate) fn is_leaf(c: u32) -> bool {
        c & Self::LEAF != 0
    }

    /// A leaf's packet and its number of triangles.
    #[inline]
    pub(crate) fn range(c: u32) -> (usize, usize) {
        ((c & ((1 << 28) - 1)) as usize, ((c >> 28) & 7) as usize + 1)
    }
}

/// A four-wide BVH over a list of triangles.
pub struct Bvh {
    pub(crate) nodes: Vec<Node>,
    /// The leaves' triangles, a packet of lanes each.
    pub(crate) leaves: Vec<leaf::Tri8>,
    /// For each lane of each packet, its triangle's index in the list the hierarchy was built
    /// from (u32::MAX for an unused lane).
    pub(crate) ids: Vec<u32>,
    /// The root's child: a node (0) or, for a scene of a few triangles, a leaf; EMPTY if none.
    pub(crate) root: u32,
    bounds: Aabb,
}

impl Bvh {
    /// Builds the hierarchy over `triangles` (their corners). Triangles with a non-finite
    /// corner are left out (no ray hits them). Fails beyond [`MAX_TRIANGLES`].
    pub fn build(triangles: &[[Vec3; 3]]) -> crate::Result<Bvh> {
        if triangles.len() > MAX_TRIANGLES {
            return Err(crate::Error::Parameter(format!(
                "{} triangles are more than the {MAX_TRIANGLES} a BVH indexes",
                triangles.len()
            )));
        }
        Ok(build::build(triangles))
    }

    /// Calls `visit(i)` for every triangle i (its index in the list the hierarchy was built
    /// from) whose bounding box meets `query`.
    pub fn overlapping(&self, query: &Aabb, mut visit: impl FnMut(u32)) {
        traverse::overlapping(self, query, |k| visit(self.ids[k]))
    }

    /// Inner nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// The depth of the deepest leaf (the root's children are at depth 1).
    pub fn depth(&self) -> usize {
        fn walk(b: &Bvh, c: u32) -> usize {
            if c == Child::EMPTY || Child::is_leaf(c) {
                return 1;
            }
            1 + b.nodes[c as usize]
                .child
                .iter()
                .map(|&k| walk(b, k))
                .max()
                .unwrap_or(0)
        }
        walk(self, self.root)
    }
}

impl RayQuery for Bvh {
    #[inline]
    fn closest(&self, ray: &Ray) -> Option<Hit> {
        traverse::closest(self, ray)
    }

    #[inline]
    fn occluded(&self, ray: &Ray) -> bool {
        traverse::occluded(self, ray)
    }

    fn memory_bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<Node>()
            + self.leaves.len() * std::mem::size_of::<leaf::Tri8>()
            + self.ids.len() * 4
    }

    fn bounds(&self) -> Aabb {
        self.bounds
    }
}

#[cfg(test)]
mod tests;
