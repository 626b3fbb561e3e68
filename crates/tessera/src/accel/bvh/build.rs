//! Top-down construction by the surface-area heuristic (MacDonald and Booth; binned as Wald
//! describes): a node's triangles are split in two at the plane, among 16 candidate planes on
//! each axis of their centroids' box, that minimises A_L·N_L + A_R·N_R (the expected cost of
//! a ray through the node, with A a child box's surface area and N its triangle count), and
//! the split is repeated on the largest part until the node has four children. A range
//! becomes a leaf when no split costs less than testing its triangles. Subtrees of more than
//! a few thousand triangles are built in parallel, and large ranges are binned in parallel.

use super::leaf::{Tri8, LANES};
use super::{Bvh, Child, Node, MAX_LEAF, WIDTH};
use crate::math::{Aabb, Vec3, Vec4};
use rayon::prelude::*;
use wide::f32x4;

/// Candidate planes per axis (bins of the centroids' box).
const BINS: usize = 16;
/// Cost of visiting a node (four box tests), in units of one leaf's packet test.
const TRAVERSAL_COST: f32 = 1.0;

/// Packet tests a range of `n` triangles costs as leaves: one per eight.
#[inline]
fn packets(n: u32) -> f32 {
    n.div_ceil(LANES as u32) as f32
}
/// Ranges larger than this build their children in parallel.
const PARALLEL_BUILD: usize = 4096;
/// Ranges larger than this are binned in parallel.
const PARALLEL_BINNING: usize = 65536;
/// From this depth down, nodes split at the median of their centroids rather than by the
/// heuristic, which keeps any tree (even of triangles whose sizes grow geometrically) within
/// [`super::MAX_DEPTH`]: each such level at least halves every part.
const MEDIAN_BELOW: usize = 48;

/// A triangle as the build sees it: its box, in four-lane vectors (so that growing a box is
/// one SIMD min and max), with its index in the fourth lane of `lo` (as bits; the lane is
/// never read as a number, and an index below 2²⁸ is no NaN's bit pattern).
#[derive(Clone, Copy)]
struct PrimRef {
    lo: Vec4,
    hi: Vec4,
}

impl PrimRef {
    #[inline]
    fn new(lo: Vec3, hi: Vec3, id: u32) -> PrimRef {
        PrimRef {
            lo: lo.extend(f32::from_bits(id)),
            hi: hi.extend(0.0),
        }
    }

    #[inline]
    fn id(&self) -> u32 {
        self.lo.w.to_bits()
    }

    /// Twice the centroid (the halving cancels in every comparison); the fourth lane is
    /// meaningless.
    #[inline]
    fn centroid2(&self) -> Vec4 {
        self.lo + self.hi
    }
}

/// A box in four-lane vectors (the fourth lane unused).
#[derive(Clone, Copy)]
struct Box4 {
    min: Vec4,
    max: Vec4,
}

impl Box4 {
    const EMPTY: Box4 = Box4 {
        min: Vec4::splat(f32::INFINITY),
        max: Vec4::splat(f32::NEG_INFINITY),
    };

    #[inline]
    fn aabb(&self) -> Aabb {
        Aabb {
            min: self.min.truncate(),
            max: self.max.truncate(),
        }
    }
}

/// A contiguous range of the references and its boxes.
#[derive(Clone, Copy)]
struct Part {
    start: usize,
    len: usize,
    bounds: Aabb,
    /// The box of the (doubled) centroids.
    centroids: Aabb,
}

fn area(b: &Aabb) -> f32 {
    if b.is_empty() {
        return 0.0;
    }
    let d = b.max - b.min;
    2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
}

/// The boxes of a slice of references: of their boxes, and of their (doubled) centroids.
fn boxes(refs: &[PrimRef]) -> (Aabb, Aabb) {
    let chunk = |ch: &[PrimRef]| {
        let (mut b, mut c) = (Box4::EMPTY, Box4::EMPTY);
        for r in ch {
            b.min = b.min.min(r.lo);
            b.max = b.max.max(r.hi);
            let m = r.centroid2();
            c.min = c.min.min(m);
            c.max = c.max.max(m);
        }
        (b.aabb(), c.aabb())
    };
    if refs.len() > PARALLEL_BINNING {
        refs.par_chunks(8192).map(chunk).reduce(
            || (Aabb::EMPTY, Aabb::EMPTY),
            |a, b| (a.0.union(&b.0), a.1.union(&b.1)),
        )
    } else {
        chunk(refs)
    }
}

pub(super) fn build(triangles: &[[Vec3; 3]]) -> Bvh {
    let mut refs: Vec<PrimRef> = triangles
        .par_iter()
        .enumerate()
        .filter_map(|(i, t)| {
            let finite = t.iter().all(|p| p.is_finite());
            finite
                .then(|| PrimRef::new(t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2]), i as u32))
        })
        .collect();
    let (bounds, centroids) = boxes(&refs);
    let mut nodes = Vec::new();
    let root = if refs.is_empty() {
        Child::EMPTY
    } else {
        let whole = Part {
            start: 0,
            len: refs.len(),
            bounds,
            centroids,
        };
        build_child(&mut refs, whole, &mut nodes, 1)
    };
    let mut root = root;
    let (leaves, ids) = pack(&mut nodes, &mut root, &refs, triangles);
    Bvh {
        nodes,
        leaves,
        ids,
        root,
        bounds,
    }
}

/// Puts each leaf's triangles (a range of `refs`) into a packet of lanes, in the order the
/// nodes hold them, and re-points the leaf at its packet. Returns the packets and, for each
/// lane of each, its triangle's index (u32::MAX where unused).
fn pack(
    nodes: &mut [Node],
    root: &mut u32,
    refs: &[PrimRef],
    triangles: &[[Vec3; 3]],
) -> (Vec<Tri8>, Vec<u32>) {
    let mut ranges = Vec::new();
    let mut repoint = |c: &mut u32| {
        if *c != Child::EMPTY && Child::is_leaf(*c) {
            let (first, count) = Child::range(*c);
            *c = Child::leaf(ranges.len(), count);
            ranges.push((first, count));
        }
    };
    repoint(root);
    for n in nodes.iter_mut() {
        n.child.iter_mut().for_each(&mut repoint);
    }
    let leaves = ranges
        .par_iter()
        .map(|&(first, count)| {
            let tris: Vec<[Vec3; 3]> = refs[first..first + count]
                .iter()
                .map(|r| triangles[r.id() as usize])
                .collect();
            Tri8::new(&tris)
        })
        .collect();
    let ids = ranges
        .par_iter()
        .flat_map_iter(|&(first, count)| {
            (0..LANES).map(move |k| {
                if k < count {
                    refs[first + k].id()
                } else {
                    u32::MAX
                }
            })
        })
        .collect();
    (leaves, ids)
}

/// A split of a part: where its references divide (after partitioning) and the two sides.
struct Split {
    left: Part,
    right: Part,
}

/// The child for `part` (whose references are `refs`, starting at `part.start` of the whole
/// list): a leaf, or a node appended to `nodes` with its subtree.
fn build_child(refs: &mut [PrimRef], part: Part, nodes: &mut Vec<Node>, depth: usize) -> u32 {
    if part.len == 1 {
        return Child::leaf(part.start, 1);
    }
    // Split into up to four parts, always the largest (by area) that is worth splitting.
    let mut parts: Vec<(Part, bool)> = vec![(part, true)];
    while parts.len() < WIDTH {
        let Some(k) = parts
            .iter()
            .enumerate()
            .filter(|(_, (p, open))| *open && p.len > 1)
            .max_by(|a, b| area(&a.1 .0.bounds).total_cmp(&area(&b.1 .0.bounds)))
            .map(|(k, _)| k)
        else {
            break;
        };
        let p = parts[k].0;
        let local = &mut refs[p.start - part.start..p.start - part.start + p.len];
        match split(local, p, depth >= MEDIAN_BELOW) {
            Some(s) => {
                parts[k] = (s.left, true);
                parts.insert(k + 1, (s.right, true));
            }
            None => parts[k].1 = false,
        }
    }
    if parts.len() == 1 {
        // Not worth splitting: a leaf (split always splits a part above MAX_LEAF).
        return Child::leaf(part.start, part.len);
    }
    let node_index = nodes.len();
    nodes.push(Node {
        bounds: [f32x4::splat(f32::INFINITY); 6],
        child: [Child::EMPTY; WIDTH],
    });
    let mut lo = [[f32::INFINITY; WIDTH]; 3];
    let mut hi = [[f32::NEG_INFINITY; WIDTH]; 3];
    for (k, (p, _)) in parts.iter().enumerate() {
        for a in 0..3 {
            lo[a][k] = p.bounds.min[a];
            hi[a][k] = p.bounds.max[a];
        }
    }
    // The parts are contiguous and in order: carve the references into their slices.
    let mut slices: Vec<(&mut [PrimRef], Part, bool)> = Vec::with_capacity(WIDTH);
    let mut rest = refs;
    for &(p, open) in &parts {
        let (a, b) = rest.split_at_mut(p.len);
        slices.push((a, p, open));
        rest = b;
    }
    // A part found not worth splitting is a leaf already.
    let child = |s: &mut [PrimRef], p: Part, open: bool, nodes: &mut Vec<Node>| {
        if open {
            build_child(s, p, nodes, depth + 1)
        } else {
            Child::leaf(p.start, p.len)
        }
    };
    let children: Vec<u32> = if part.len > PARALLEL_BUILD {
        let subtrees: Vec<(u32, Vec<Node>)> = slices
            .into_par_iter()
            .map(|(s, p, open)| {
                let mut sub = Vec::new();
                let c = child(s, p, open, &mut sub);
                (c, sub)
            })
            .collect();
        subtrees
            .into_iter()
            .map(|(c, sub)| append(nodes, c, sub))
            .collect()
    } else {
        slices
            .into_iter()
            .map(|(s, p, open)| child(s, p, open, nodes))
            .collect()
    };
    let n = &mut nodes[node_index];
    for (k, c) in children.into_iter().enumerate() {
        n.child[k] = c;
    }
    n.bounds = [
        f32x4::from(lo[0]),
        f32x4::from(lo[1]),
        f32x4::from(lo[2]),
        f32x4::from(hi[0]),
        f32x4::from(hi[1]),
        f32x4::from(hi[2]),
    ];
    node_index as u32
}

/// Appends a subtree built on its own (node indices from 0) to `nodes`; returns its root's
/// child code there.
fn append(nodes: &mut Vec<Node>, root: u32, mut sub: Vec<Node>) -> u32 {
    if Child::is_leaf(root) || root == Child::EMPTY {
        return root;
    }
    let base = nodes.len() as u32;
    for n in &mut sub {
        for c in &mut n.child {
            if *c != Child::EMPTY && !Child::is_leaf(*c) {
                *c += base;
            }
        }
    }
    nodes.append(&mut sub);
    root + base
}

/// Splits `part` (references `refs`) by the binned surface-area heuristic, partitioning the
/// references in place, or None when a leaf is cheaper (only for parts of at most MAX_LEAF).
/// With `median`, parts above MAX_LEAF split at the median centroid on their longest axis.
fn split(refs: &mut [PrimRef], part: Part, median: bool) -> Option<Split> {
    let n = refs.len();
    if median && n > MAX_LEAF {
        let e = part.centroids.max - part.centroids.min;
        let a = if e.x >= e.y && e.x >= e.z {
            0
        } else if e.y >= e.z {
            1
        } else {
            2
        };
        refs.select_nth_unstable_by(n / 2, |p, q| p.centroid2()[a].total_cmp(&q.centroid2()[a]));
        return Some(sides(refs, part, n / 2));
    }
    let cb = part.centroids;
    let extent = cb.max - cb.min;
    let leaf_cost = packets(n as u32);
    // Bin on every axis with extent.
    #[derive(Clone, Copy)]
    struct Bin {
        bounds: Box4,
        count: u32,
    }
    type Bins = [[Bin; BINS]; 3];
    let empty = Bin {
        bounds: Box4::EMPTY,
        count: 0,
    };
    // As many bins as references, up to BINS: small parts (most of them) bin and sweep
    // fewer planes.
    let nb = n.clamp(2, BINS);
    let scale = Vec3::new(
        bin_scale(extent.x, nb),
        bin_scale(extent.y, nb),
        bin_scale(extent.z, nb),
    );
    let bin_of = |c: Vec4, a: usize| (((c[a] - cb.min[a]) * scale[a]) as usize).min(nb - 1);
    // One pass over a chunk of references into its own bins (a loop, not a fold: the bins are
    // a kilobyte, and moving them per reference would cost more than the binning).
    let fill = |chunk: &[PrimRef]| {
        let mut bins: Bins = [[empty; BINS]; 3];
        for r in chunk {
            let c = r.centroid2();
            for (a, axis) in bins.iter_mut().enumerate() {
                let b = &mut axis[bin_of(c, a)];
                b.bounds.min = b.bounds.min.min(r.lo);
                b.bounds.max = b.bounds.max.max(r.hi);
                b.count += 1;
            }
        }
        bins
    };
    let bins: Bins = if n > PARALLEL_BINNING {
        refs.par_chunks(8192).map(fill).reduce(
            || [[empty; BINS]; 3],
            |mut a, b| {
                for (x, y) in a.iter_mut().zip(&b) {
                    for (p, q) in x.iter_mut().zip(y) {
                        p.bounds.min = p.bounds.min.min(q.bounds.min);
                        p.bounds.max = p.bounds.max.max(q.bounds.max);
                        p.count += q.count;
                    }
                }
                a
            },
        )
    } else {
        fill(refs)
    };
    // Sweep each axis's planes for the least A_L·N_L + A_R·N_R.
    let mut best: Option<(f32, usize, usize)> = None;
    for a in 0..3 {
        if !(extent[a] > 0.0) {
            continue;
        }
        let axis = &bins[a];
        let mut right_cost = [0.0f32; BINS];
        let (mut rb, mut rn) = (Aabb::EMPTY, 0u32);
        for i in (1..nb).rev() {
            rb = rb.union(&axis[i].bounds.aabb());
            rn += axis[i].count;
            right_cost[i] = area(&rb) * packets(rn);
        }
        let (mut lb, mut ln) = (Aabb::EMPTY, 0u32);
        for i in 1..nb {
            lb = lb.union(&axis[i - 1].bounds.aabb());
            ln += axis[i - 1].count;
            if ln == 0 || ln as usize == n {
                continue;
            }
            let cost = area(&lb) * packets(ln) + right_cost[i];
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, a, i));
            }
        }
    }
    let parent_area = area(&part.bounds).max(f32::MIN_POSITIVE);
    let mid = match best {
        Some((cost, a, plane)) => {
            let split_cost = TRAVERSAL_COST + cost / parent_area;
            if n <= MAX_LEAF && split_cost >= leaf_cost {
                return None;
            }
            partition(refs, |r| bin_of(r.centroid2(), a) < plane)
        }
        None => {
            // Every centroid in one place: halves by count, if the part must be split.
            if n <= MAX_LEAF {
                return None;
            }
            n / 2
        }
    };
    Some(sides(refs, part, mid))
}

/// The two sides of `part` split after its first `mid` references.
fn sides(refs: &[PrimRef], part: Part, mid: usize) -> Split {
    let (l, r) = refs.split_at(mid);
    let side = |s: &[PrimRef], start: usize| {
        let (bounds, centroids) = boxes(s);
        Part {
            start,
            len: s.len(),
            bounds,
            centroids,
        }
    };
    Split {
        left: side(l, part.start),
        right: side(r, part.start + mid),
    }
}

/// Bins per unit of a centroid extent (a little under bins / extent, so the far end falls in
/// the last bin).
fn bin_scale(extent: f32, bins: usize) -> f32 {
    if extent > 0.0 {
        bins as f32 * (1.0 - 1e-6) / extent
    } else {
        0.0
    }
}

/// Moves the references for which `left` holds to the front; returns how many there are.
fn partition(refs: &mut [PrimRef], left: impl Fn(&PrimRef) -> bool) -> usize {
    let (mut i, mut j) = (0, refs.len());
    loop {
        while i < j && left(&refs[i]) {
            i += 1;
        }
        while i < j && !left(&refs[j - 1]) {
            j -= 1;
        }
        if i >= j {
            return i;
        }
        refs.swap(i, j - 1);
        i += 1;
        j -= 1;
    }
}
