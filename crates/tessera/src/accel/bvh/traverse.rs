//! Traversal: one ray, a node's four boxes tested at once (the slab test, near planes chosen
//! by the signs of the ray's direction), the children it enters visited nearest first, and
//! subtrees skipped once they begin beyond the nearest hit found.

use super::leaf::{ShearedRay8, LANES};
use super::{Bvh, Child};
use crate::accel::triangle::ShearedRay;
use crate::accel::{Hit, Ray};
use crate::math::Vec3;
use wide::f32x4;

/// The far distance of a box is scaled by 1 + 2γ₃ (γ₃ = 3ε/(1 − 3ε), ε = 2⁻²⁴) so that the
/// rounding of the slab test never rejects a box the ray touches (Ize 2013; pbrt-v3 §3.9.2).
const ROBUST_FAR: f32 = 1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);
/// Entries the traversal stack holds: a visit pops one entry and pushes at most four, so
/// three per level of the deepest tree, and the root.
const STACK: usize = 3 * super::MAX_DEPTH + 1;

/// A ray prepared for the slab test: origin and reciprocal direction in lanes, and the
/// indices of the near and far planes of a node's bounds on each axis.
struct SlabRay {
    o: [f32x4; 3],
    inv: [f32x4; 3],
    near: [usize; 3],
    far: [usize; 3],
}

impl SlabRay {
    #[inline(always)]
    fn new(ray: &Ray) -> SlabRay {
        // A zero direction component becomes a tiny one of the same sign: its reciprocal is
        // then huge but finite, and (plane − o)·inv never makes 0·∞.
        let safe = |d: f32| {
            if d.abs() < 1e-30 {
                1e-30f32.copysign(d)
            } else {
                d
            }
        };
        let inv = Vec3::new(
            1.0 / safe(ray.dir.x),
            1.0 / safe(ray.dir.y),
            1.0 / safe(ray.dir.z),
        );
        let mut near = [0, 1, 2];
        let mut far = [3, 4, 5];
        for a in 0..3 {
            if inv[a] < 0.0 {
                std::mem::swap(&mut near[a], &mut far[a]);
            }
        }
        SlabRay {
            o: [
                f32x4::splat(ray.origin.x),
                f32x4::splat(ray.origin.y),
                f32x4::splat(ray.origin.z),
            ],
            inv: [
                f32x4::splat(inv.x),
                f32x4::splat(inv.y),
                f32x4::splat(inv.z),
            ],
            near,
            far,
        }
    }

    /// The entry distance into each of the node's four boxes, and which of them the ray
    /// enters within (tmin, tmax).
    #[inline(always)]
    fn enter(&self, b: &[f32x4; 6], tmin: f32, tmax: f32) -> (f32x4, u32) {
        let t = |plane: usize, a: usize| (b[plane] - self.o[a]) * self.inv[a];
        let t0 = t(self.near[0], 0)
            .fast_max(t(self.near[1], 1))
            .fast_max(t(self.near[2], 2))
            .fast_max(f32x4::splat(tmin));
        let t1 = (t(self.far[0], 0)
            .fast_min(t(self.far[1], 1))
            .fast_min(t(self.far[2], 2))
            * f32x4::splat(ROBUST_FAR))
        .fast_min(f32x4::splat(tmax));
        (t0, t0.simd_le(t1).to_bitmask())
    }
}

/// Entries of the stack a traversal starts with: enough for any tree of depth 21, far deeper
/// than the heuristic builds for real scenes; a traversal that needs more starts again with
/// the full [`STACK`]. (Every entry of a stack is written before it is read, but a Rust array
/// is zeroed when made: a small one costs a few nanoseconds a ray, the full one a tenth of
/// the traversal.)
const SMALL_STACK: usize = 64;

/// The stack ran out of room.
pub(super) struct Overflow;

/// The entered children of a node (mask bits of `entered`, at least one): returns the
/// nearest, to be visited next, and pushes the others so that the nearer are popped first.
#[inline(always)]
fn descend<const N: usize>(
    stack: &mut [(u32, f32); N],
    sp: &mut usize,
    child: &[u32; 4],
    tnear: f32x4,
    entered: u32,
) -> Result<u32, Overflow> {
    let t = tnear.to_array();
    let k0 = entered.trailing_zeros() as usize;
    let rest = entered & (entered - 1);
    if rest == 0 {
        // One child entered, the most common case below the top levels: no stack at all.
        return Ok(child[k0]);
    }
    let k1 = rest.trailing_zeros() as usize;
    if rest & (rest - 1) == 0 {
        if *sp >= N {
            return Err(Overflow);
        }
        let (near, far) = if t[k1] < t[k0] { (k1, k0) } else { (k0, k1) };
        stack[*sp] = (child[far], t[far]);
        *sp += 1;
        return Ok(child[near]);
    }
    // Three or four: sorted by decreasing distance, the farthest pushed first.
    let mut order = [(0u32, 0.0f32); 4];
    let mut n = 0;
    let mut m = entered;
    while m != 0 {
        let k = m.trailing_zeros() as usize;
        m &= m - 1;
        let mut i = n;
        while i > 0 && order[i - 1].1 < t[k] {
            order[i] = order[i - 1];
            i -= 1;
        }
        order[i] = (child[k], t[k]);
        n += 1;
    }
    if *sp + n - 1 > N {
        return Err(Overflow);
    }
    for &e in &order[..n - 1] {
        stack[*sp] = e;
        *sp += 1;
    }
    Ok(order[n - 1].0)
}

/// Pops the nearest entry of the stack that begins before `t_best`, if any.
#[inline(always)]
fn pop<const N: usize>(stack: &[(u32, f32); N], sp: &mut usize, t_best: f32) -> Option<u32> {
    while *sp > 0 {
        *sp -= 1;
        let (c, t_enter) = stack[*sp];
        if t_enter <= t_best {
            return Some(c);
        }
    }
    None
}

pub(super) fn closest(bvh: &Bvh, ray: &Ray) -> Option<Hit> {
    match closest_with::<SMALL_STACK>(bvh, ray) {
        Ok(hit) => hit,
        Err(Overflow) => closest_with::<STACK>(bvh, ray).unwrap_or(None),
    }
}

pub(super) fn occluded(bvh: &Bvh, ray: &Ray) -> bool {
    match occluded_with::<SMALL_STACK>(bvh, ray) {
        Ok(hit) => hit,
        Err(Overflow) => occluded_with::<STACK>(bvh, ray).unwrap_or(false),
    }
}

/// The walk both queries share: from the root, the children a node's boxes let the ray
/// enter within (tmin, t_far) are visited nearest first; `leaf(k, &mut t_far)` tests leaf
/// packet k, may shorten t_far (a nearer hit), and returns whether to stop.
#[inline(always)]
fn walk<const N: usize>(
    bvh: &Bvh,
    ray: &Ray,
    mut leaf: impl FnMut(usize, &mut f32) -> bool,
) -> Result<(), Overflow> {
    if bvh.root == Child::EMPTY {
        return Ok(());
    }
    let slab = SlabRay::new(ray);
    let mut t_far = ray.tmax;
    let mut stack = [(0u32, 0.0f32); N];
    let mut sp = 0;
    let mut c = bvh.root;
    loop {
        if !Child::is_leaf(c) {
            let node = &bvh.nodes[c as usize];
            let (tnear, entered) = slab.enter(&node.bounds, ray.tmin, t_far);
            if entered != 0 {
                c = descend(&mut stack, &mut sp, &node.child, tnear, entered)?;
                continue;
            }
        } else if leaf(Child::range(c).0, &mut t_far) {
            return Ok(());
        }
        match pop(&stack, &mut sp, t_far) {
            Some(next) => c = next,
            None => return Ok(()),
        }
    }
}

pub(super) fn closest_with<const N: usize>(bvh: &Bvh, ray: &Ray) -> Result<Option<Hit>, Overflow> {
    let sheared = ShearedRay8::new(&ShearedRay::new(ray.origin, ray.dir));
    let mut best: Option<(usize, f32, [f32; 3])> = None;
    walk::<N>(bvh, ray, |k, t_best| {
        let hits = sheared.intersect(&bvh.leaves[k], ray.tmin, *t_best);
        // Every lane hit is nearer than the best before this leaf; the nearest of them wins
        // (the first of equals).
        let mut m = hits.mask;
        let mut first = true;
        while m != 0 {
            let lane = m.trailing_zeros() as usize;
            m &= m - 1;
            let (th, w) = hits.get(lane);
            if first || th < *t_best {
                *t_best = th;
                best = Some((k * LANES + lane, th, w));
                first = false;
            }
        }
        false
    })?;
    Ok(best.map(|(i, t, weights)| Hit {
        t,
        triangle: bvh.ids[i],
        weights,
    }))
}

fn occluded_with<const N: usize>(bvh: &Bvh, ray: &Ray) -> Result<bool, Overflow> {
    let sheared = ShearedRay8::new(&ShearedRay::new(ray.origin, ray.dir));
    let mut hit = false;
    walk::<N>(bvh, ray, |k, _| {
        hit = sheared.intersect(&bvh.leaves[k], ray.tmin, ray.tmax).mask != 0;
        hit
    })?;
    Ok(hit)
}

/// Calls `visit` with the index of every triangle whose box meets `query` (boxes touching
/// count), in no particular order.
pub(super) fn overlapping(bvh: &Bvh, query: &crate::math::Aabb, mut visit: impl FnMut(usize)) {
    if bvh.root == Child::EMPTY {
        return;
    }
    let lo = [
        f32x4::splat(query.min.x),
        f32x4::splat(query.min.y),
        f32x4::splat(query.min.z),
    ];
    let hi = [
        f32x4::splat(query.max.x),
        f32x4::splat(query.max.y),
        f32x4::splat(query.max.z),
    ];
    let mut stack = [0u32; STACK];
    stack[0] = bvh.root;
    let mut sp = 1;
    while sp > 0 {
        sp -= 1;
        let c = stack[sp];
        if Child::is_leaf(c) {
            let (k, count) = Child::range(c);
            for lane in 0..count {
                let t = bvh.leaves[k].triangle(lane);
                let (tl, th) = (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2]));
                if tl.cmple(query.max).all() && th.cmpge(query.min).all() {
                    visit(k * LANES + lane);
                }
            }
            continue;
        }
        let b = &bvh.nodes[c as usize].bounds;
        let mut m = 0xF;
        for a in 0..3 {
            m &= b[a].simd_le(hi[a]).to_bitmask() & b[a + 3].simd_ge(lo[a]).to_bitmask();
        }
        let child = &bvh.nodes[c as usize].child;
        while m != 0 {
            let k = m.trailing_zeros() as usize;
            m &= m - 1;
            stack[sp] = child[k];
            sp += 1;
        }
    }
}
