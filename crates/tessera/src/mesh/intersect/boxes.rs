//! The broad phase of the self-intersection search: every pair of boxes (one per triangle) that
//! meet, from a linear bounding volume hierarchy (§12.3) with eight children a node.
//!
//! The boxes are put in the order of their centres' Morton codes (a Z-order curve through the
//! mesh's bounds), so boxes near in that order are near in space. The hierarchy is implicit:
//! level 0 is the boxes in that order, in chunks of eight held lane by lane, and each box of
//! level l + 1 is the union of a chunk of level l; the top level is one chunk. Nothing is
//! chosen, so building is two passes over the boxes after the sort, and a query tests eight
//! children with one comparison per axis and side.
//!
//! Each pair is found once: a chunk of level 0 (a cluster of eight boxes) takes the clusters at
//! or after it in the order whose boxes meet its own, and then its boxes are tested against
//! theirs, eight at a time. The hierarchy is walked for eight clusters at once (a group, one
//! chunk of level 1), whose candidates each of them then narrows to its own.
//!
//! Every box carries three tags (a triangle's corners), and pairs that share a tag are not
//! reported: on a surface most meeting boxes are neighbours sharing a corner, and comparing
//! the tags in the same lanes as the boxes drops them before anything is called for them.

use crate::math::Vec3;
use rayon::prelude::*;
use wide::{f32x8, i32x8};

/// Eight boxes, lane by lane: `lo[axis]`, `hi[axis]`. A lane with no box holds the empty box
/// (lo = +∞, hi = −∞), which meets nothing.
#[derive(Clone, Copy)]
struct Chunk {
    lo: [f32x8; 3],
    hi: [f32x8; 3],
}

impl Chunk {
    const EMPTY: Chunk = Chunk {
        lo: [f32x8::INFINITY; 3],
        hi: [f32x8::NEG_INFINITY; 3],
    };

    /// The union of the eight boxes (no lane holds a NaN).
    fn union(&self) -> ([f32; 3], [f32; 3]) {
        // A reduction in halves (wide's own reductions are many times slower here).
        let fold8 = |v: &f32x8, f: fn(f32, f32) -> f32| {
            let a = v.as_array();
            let h = [f(a[0], a[4]), f(a[1], a[5]), f(a[2], a[6]), f(a[3], a[7])];
            f(f(h[0], h[2]), f(h[1], h[3]))
        };
        (
            self.lo.each_ref().map(|v| fold8(v, f32::min)),
            self.hi.each_ref().map(|v| fold8(v, f32::max)),
        )
    }

    /// Lane `k`'s box.
    fn lane(&self, k: usize) -> ([f32; 3], [f32; 3]) {
        (
            self.lo.map(|l| l.as_array()[k]),
            self.hi.map(|h| h.as_array()[k]),
        )
    }

    /// Lane `k`'s box, each side in every lane (read from memory straight into the lanes).
    #[inline(always)]
    fn lane_splat(&self, k: usize) -> ([f32x8; 3], [f32x8; 3]) {
        let at = |v: &[f32x8; 3], a: usize| f32x8::splat(v[a].as_array()[k]);
        (
            [at(&self.lo, 0), at(&self.lo, 1), at(&self.lo, 2)],
            [at(&self.hi, 0), at(&self.hi, 1), at(&self.hi, 2)],
        )
    }

    /// A bit for each lane whose box meets the box `lo`–`hi` (touching counts).
    #[inline(always)]
    fn meets(&self, lo: &[f32x8; 3], hi: &[f32x8; 3]) -> u32 {
        // The six comparisons joined as masks, one bitmask at the end.
        let m = (self.lo[0].simd_le(hi[0]) & self.hi[0].simd_ge(lo[0]))
            & (self.lo[1].simd_le(hi[1]) & self.hi[1].simd_ge(lo[1]))
            & (self.lo[2].simd_le(hi[2]) & self.hi[2].simd_ge(lo[2]));
        m.to_bitmask()
    }
}

/// An item as [`BoxTree::pairs_from_group`] names it: its index in the caller's numbering and
/// its tags.
pub(crate) type Item = (u32, [u32; 3]);

/// The hierarchy over a set of boxes.
pub(crate) struct BoxTree {
    /// `levels[0]` holds the boxes in Morton order; `levels[l + 1]` the unions of the chunks of
    /// `levels[l]`; the last level is one chunk.
    levels: Vec<Vec<Chunk>>,
    /// `order[k]`: the index (in the caller's numbering) of the k-th box in Morton order.
    order: Vec<u32>,
    /// The tags of `levels[0]`'s boxes, chunk by chunk, lane by lane.
    tags: Vec<[i32x8; 3]>,
}

/// Spreads the low ten bits of `x` to every third bit.
const fn spread(x: u32) -> u32 {
    let mut x = x & 0x3FF;
    x = (x | x << 16) & 0x030000FF;
    x = (x | x << 8) & 0x0300F00F;
    x = (x | x << 4) & 0x030C30C3;
    (x | x << 2) & 0x09249249
}

/// [`spread`] of every ten-bit value, for the Morton keys (one load an axis).
const SPREAD: [u32; 1024] = {
    let mut t = [0; 1024];
    let mut i = 0;
    while i < 1024 {
        t[i] = spread(i as u32);
        i += 1;
    }
    t
};

/// What the hierarchy is built over: `len()` items, each a box (or none: it meets nothing)
/// with three tags. The boxes are asked for twice (for the order, then for the chunks), so a
/// mesh's triangles need no array of boxes in between.
pub(crate) trait BoxSource: Sync {
    fn len(&self) -> usize;
    /// Item `i`'s box (lo, hi), finite with lo ≤ hi, or None.
    fn get(&self, i: usize) -> Option<(Vec3, Vec3)>;
    /// Item `i`'s box when [`BoxSource::get`] has found it has one (a source may skip its
    /// tests here).
    fn get_known(&self, i: usize) -> (Vec3, Vec3) {
        self.get(i).unwrap_or((Vec3::INFINITY, Vec3::NEG_INFINITY))
    }
    fn tags(&self, i: usize) -> [u32; 3];
    /// A box holding every item's lo + hi (twice its centre); empty when no item has a box.
    fn centre_bounds(&self) -> (Vec3, Vec3);
}

impl BoxTree {
    /// Builds the hierarchy over the items of `src`.
    pub(crate) fn build(src: &impl BoxSource) -> BoxTree {
        let (lo, hi) = src.centre_bounds();
        // Centres (times two) to cells of a 1024³ grid over their bounds.
        let scale = Vec3::splat(1023.0) / (hi - lo).max(Vec3::splat(f32::MIN_POSITIVE));
        let mut keys: Vec<u64> = (0..src.len())
            .into_par_iter()
            .map(|i| {
                let code = match src.get(i) {
                    Some(b) => {
                        let c = ((b.0 + b.1 - lo) * scale).clamp(Vec3::ZERO, Vec3::splat(1023.0));
                        let s = |x: f32| SPREAD[(x as u32 & 0x3FF) as usize];
                        s(c.x) | s(c.y) << 1 | s(c.z) << 2
                    }
                    None => u32::MAX, // after every valid code (they have 30 bits)
                };
                (code as u64) << 32 | i as u64
            })
            .collect();
        crate::mesh::radix::sort_by_high32(&mut keys);
        // The order alone, and how many have a box (they come first), before the chunks are
        // made: the keys are gone by then, which lowers the search's peak memory.
        let with_box = keys.partition_point(|&k| k >> 32 != u32::MAX as u64);
        let order: Vec<u32> = keys.par_iter().map(|&k| k as u32).collect();
        drop(keys);

        // The boxes and tags in that order, eight to a chunk (one pass of scattered reads).
        let chunks = order.len().div_ceil(8);
        let mut base = vec![Chunk::EMPTY; chunks];
        let mut tags = vec![[i32x8::splat(0); 3]; chunks];
        base.par_iter_mut()
            .zip(tags.par_iter_mut())
            .zip(order.par_chunks(8))
            .enumerate()
            .for_each(|(c, ((chunk, tag), order))| {
                let (mut l, mut h) = ([[f32::INFINITY; 8]; 3], [[f32::NEG_INFINITY; 8]; 3]);
                // Lanes without a box get tags of their own (−1 − lane).
                let mut t: [[i32; 8]; 3] = [std::array::from_fn(|lane| -1 - lane as i32); 3];
                for (lane, &i) in order.iter().enumerate() {
                    if 8 * c + lane < with_box {
                        let b = src.get_known(i as usize);
                        for a in 0..3 {
                            l[a][lane] = b.0[a];
                            h[a][lane] = b.1[a];
                        }
                    }
                    let g = src.tags(i as usize);
                    for a in 0..3 {
                        t[a][lane] = g[a] as i32;
                    }
                }
                *chunk = Chunk {
                    lo: l.map(f32x8::from),
                    hi: h.map(f32x8::from),
                };
                *tag = t.map(i32x8::from);
            });
        let mut levels = vec![base];
        // Always two levels above the clusters, so every cluster and every group of eight
        // has its own box.
        while levels.len() < 3 || levels[levels.len() - 1].len() > 1 {
            let below = &levels[levels.len() - 1];
            let up: Vec<Chunk> = below
                .par_chunks(8)
                .map(|c| {
                    let (mut l, mut h) = ([[f32::INFINITY; 8]; 3], [[f32::NEG_INFINITY; 8]; 3]);
                    for (lane, ch) in c.iter().enumerate() {
                        let (bl, bh) = ch.union();
                        for a in 0..3 {
                            l[a][lane] = bl[a];
                            h[a][lane] = bh[a];
                        }
                    }
                    Chunk {
                        lo: l.map(f32x8::from),
                        hi: h.map(f32x8::from),
                    }
                })
                .collect();
            levels.push(up);
        }
        BoxTree {
            levels,
            order,
            tags,
        }
    }

    /// The number of groups: runs of eight clusters in Morton order (the chunks of level 1).
    pub(crate) fn groups(&self) -> usize {
        self.levels[1].len()
    }

    /// Calls `visit(a, b)` for every pair of boxes that meet and share no tag, `a` of a
    /// cluster `i` of group `g` and `b` of cluster `i` or a later one (each unordered pair from
    /// exactly one cluster, once), each item with its tags (read from the cluster's, so the
    /// caller need not look them up again).
    ///
    /// The hierarchy is walked once for the group's box, down to the clusters that meet it
    /// (neighbouring clusters mostly meet the same ones, so this is an eighth of the walks
    /// one per cluster would make); then each of the group's clusters keeps the candidates
    /// that meet its own box.
    pub(crate) fn pairs_from_group(&self, g: usize, mut visit: impl FnMut(Item, Item)) {
        let (gl, gh) = self.levels[2][g / 8].lane(g % 8);
        if !(gl[0] <= gh[0]) {
            return; // no box in the group
        }
        let first = 8 * g; // the group's first cluster
        let (gl, gh) = (gl.map(f32x8::splat), gh.map(f32x8::splat));
        // Candidates: (chunk c of level 1, its lanes = clusters 8c + k that meet the group's
        // box), c ≥ g. Depth first, each level adding at most eight entries for the one it
        // takes: with at most eleven levels above the clusters the stack holds at most 78.
        let mut candidates: Vec<(usize, u32)> = Vec::with_capacity(16);
        let mut stack = [(0usize, 0usize); 96];
        stack[0] = (self.levels.len() - 1, 0);
        let mut sp = 1;
        while sp > 0 {
            sp -= 1;
            let (l, c) = stack[sp];
            let mut m = self.levels[l][c].meets(&gl, &gh);
            if l == 1 {
                if m != 0 {
                    candidates.push((c, m));
                }
                continue;
            }
            // Lane k of level l's chunk c is level l's box e = 8c + k, the union of chunk e
            // of level l − 1, which covers clusters [e · 8^(l−1), (e + 1) · 8^(l−1)).
            let span = 8u64.pow(l as u32 - 1);
            while m != 0 {
                let k = m.trailing_zeros() as usize;
                m &= m - 1;
                let e = 8 * c + k;
                if (e as u64 + 1) * span > first as u64 {
                    stack[sp] = (l - 1, e);
                    sp += 1;
                }
            }
        }
        let own = &self.levels[1][g];
        for lane in 0..8 {
            let i = first + lane;
            let (ql, qh) = own.lane_splat(lane);
            if !(ql[0].as_array()[0] <= qh[0].as_array()[0]) {
                continue; // no box in the cluster
            }
            for &(c, m) in &candidates {
                // Clusters 8c + k at or after i whose boxes meet cluster i's.
                let mut m = m & self.levels[1][c].meets(&ql, &qh);
                if c == g {
                    m &= !((1u32 << lane) - 1);
                }
                while m != 0 {
                    let k = m.trailing_zeros() as usize;
                    m &= m - 1;
                    let j = 8 * c + k;
                    let near = self.levels[0][j].meets(&ql, &qh);
                    self.cluster_pairs(i, j, near, &mut visit);
                }
            }
        }
    }

    /// The meeting pairs between the boxes of clusters `i` and `j` ≥ i; `near` marks the
    /// lanes of cluster j that meet cluster i's whole box.
    #[inline]
    fn cluster_pairs(&self, i: usize, j: usize, near: u32, visit: &mut impl FnMut(Item, Item)) {
        if j < i || near == 0 {
            return;
        }
        let (a, b) = (&self.levels[0][i], &self.levels[0][j]);
        // Cluster i's lanes that meet cluster j's whole box.
        let (jl, jh) = self.levels[1][j / 8].lane_splat(j % 8);
        let mut lanes = a.meets(&jl, &jh);
        let (ta, tb) = (&self.tags[i], &self.tags[j]);
        // Each lane's pairs as a byte of one mask (lane · 8 + k): the lanes' tests run without
        // a branch on their outcome, which is seldom anything but none.
        let mut hits = 0u64;
        while lanes != 0 {
            let lane = lanes.trailing_zeros() as usize;
            lanes &= lanes - 1;
            let (lo, hi) = a.lane_splat(lane);
            let eq = |t: &i32x8| {
                let x = i32x8::splat(t.as_array()[lane]);
                x.simd_eq(tb[0]) | x.simd_eq(tb[1]) | x.simd_eq(tb[2])
            };
            let mut m = b.meets(&lo, &hi) & near;
            m &= !(eq(&ta[0]) | eq(&ta[1]) | eq(&ta[2])).to_bitmask();
            if j == i {
                m &= !((2u32 << lane) - 1); // only later lanes
            }
            hits |= (m as u64) << (8 * lane);
        }
        let tag = |t: &[i32x8; 3], l: usize| t.map(|v| v.as_array()[l] as u32);
        while hits != 0 {
            let bit = hits.trailing_zeros() as usize;
            hits &= hits - 1;
            let (lane, k) = (bit / 8, bit % 8);
            visit(
                (self.order[8 * i + lane], tag(ta, lane)),
                (self.order[8 * j + k], tag(tb, k)),
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn boxes(n: usize, seed: u64) -> Vec<(Vec3, Vec3)> {
        let mut g = crate::test_rng::Rng(seed);
        let mut r = move || g.unit();
        (0..n)
            .map(|_| {
                let c = Vec3::new(r(), r(), r()) * 10.0;
                let e = Vec3::new(r(), r(), r()) * 0.6;
                (c - e, c + e)
            })
            .collect()
    }

    /// Boxes and tags from lists; a box that is not finite or has lo > hi is none.
    struct Listed<'a>(&'a [(Vec3, Vec3)], &'a [[u32; 3]]);

    impl BoxSource for Listed<'_> {
        fn len(&self) -> usize {
            self.0.len()
        }
        fn get(&self, i: usize) -> Option<(Vec3, Vec3)> {
            let b = self.0[i];
            (b.0.is_finite() && b.1.is_finite() && b.0.cmple(b.1).all()).then_some(b)
        }
        fn tags(&self, i: usize) -> [u32; 3] {
            self.1[i]
        }
        fn centre_bounds(&self) -> (Vec3, Vec3) {
            (0..self.len())
                .filter_map(|i| self.get(i))
                .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(l, h), b| {
                    (l.min(b.0 + b.1), h.max(b.0 + b.1))
                })
        }
    }

    /// Every pair the tree reports, each item's tags checked against the list's.
    fn all_pairs(tree: &BoxTree, tags: &[[u32; 3]]) -> Vec<[u32; 2]> {
        let mut got = Vec::new();
        for g in 0..tree.groups() {
            tree.pairs_from_group(g, |(a, ta), (b, tb)| {
                assert_eq!((ta, tb), (tags[a as usize], tags[b as usize]));
                got.push([a.min(b), a.max(b)])
            });
        }
        got.sort_unstable();
        got
    }

    #[test]
    fn every_meeting_pair_is_found_once() {
        for (n, seed) in [
            (1, 1),
            (7, 2),
            (8, 3),
            (9, 4),
            (64, 5),
            (65, 6),
            (700, 7),
            (3000, 8),
        ] {
            let mut b = boxes(n, seed);
            if n > 5 {
                // Touching boxes count; an empty and a non-finite box meet nothing.
                b[1] = (b[0].1, b[0].1 + Vec3::ONE);
                b[2] = (Vec3::ONE, Vec3::ZERO);
                b[3] = (Vec3::NAN, Vec3::ONE);
            }
            // Tags: box k has k, k + 1 and 5000 + k / 3, so boxes k, k + 1 and those of one
            // triple share a tag.
            let tags: Vec<[u32; 3]> = (0..n as u32).map(|k| [k, k + 1, 5000 + k / 3]).collect();
            let tree = BoxTree::build(&Listed(&b, &tags));
            let got = all_pairs(&tree, &tags);
            let mut want = Vec::new();
            for i in 0..n {
                for j in i + 1..n {
                    let (p, q) = (b[i], b[j]);
                    let ok = |b: (Vec3, Vec3)| b.0.is_finite() && b.0.cmple(b.1).all();
                    let apart = j > i + 1 && i / 3 != j / 3;
                    if apart && ok(p) && ok(q) && p.0.cmple(q.1).all() && q.0.cmple(p.1).all() {
                        want.push([i as u32, j as u32]);
                    }
                }
            }
            assert_eq!(got, want, "{n} boxes");
            if n > 5 {
                b[4] = (b[0].1, b[0].1 + Vec3::ONE); // touches box 0, sharing no tag
                let tree = BoxTree::build(&Listed(&b, &tags));
                assert!(all_pairs(&tree, &tags).contains(&[0, 4]));
            }
        }
    }
}
