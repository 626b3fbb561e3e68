//! Traversal: one ray, a node's four boxes tested at once (the slab test, near planes chosen
//! by the signs of the ray's direction), the children it enters visited nearest first, and
//! subtrees skipped once they begin beyond the nearest hit found.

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

/// Pushes the entered children of a node (mask bits of `entered`) so that the nearest is
/// popped first.
#[inline(always)]
fn push_children<const N: usize>(
    stack: &mut [(u32, f32); N],
    sp: &mut usize,
    child: &[u32; 4],
    tnear: f32x4,
    entered: u32,
) -> Result<(), Overflow> {
    let t = tnear.to_array();
    let mut order = [(0u32, 0.0f32); 4];
    let mut n = 0;
    let mut m = entered;
    while m != 0 {
        let k = m.trailing_zeros() as usize;
        m &= m - 1;
        // Insertion by decreasing distance: the farthest goes on the stack first.
        let mut i = n;
        while i > 0 && order[i - 1].1 < t[k] {
            order[i] = order[i - 1];
            i -= 1;
        }
        order[i] = (child[k], t[k]);
        n += 1;
    }
    if *sp + n > N {
        return Err(Overflow);
    }
    for &e in &order[..n] {
        stack[*sp] = e;
        *sp += 1;
    }
    Ok(())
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

pub(super) fn closest_with<const N: usize>(bvh: &Bvh, ray: &Ray) -> Result<Option<Hit>, Overflow> {
    if bvh.root == Child::EMPTY {
        return Ok(None);
    }
    let slab = SlabRay::new(ray);
    let sheared = ShearedRay::new(ray.origin, ray.dir);
    let mut t_best = ray.tmax;
    let mut best: Option<(usize, [f32; 3])> = None;
    let mut stack = [(0u32, 0.0f32); N];
    stack[0] = (bvh.root, ray.tmin);
    let mut sp = 1;
    while sp > 0 {
        sp -= 1;
        let (c, t_enter) = stack[sp];
        if t_enter > t_best {
            continue;
        }
        if Child::is_leaf(c) {
            let (first, count) = Child::range(c);
            for (i, t) in bvh.tris[first..first + count].iter().enumerate() {
                if let Some((th, w)) = sheared.intersect(t[0], t[1], t[2], ray.tmin, t_best) {
                    t_best = th;
                    best = Some((first + i, w));
                }
            }
            continue;
        }
        let node = &bvh.nodes[c as usize];
        let (tnear, entered) = slab.enter(&node.bounds, ray.tmin, t_best);
        push_children(&mut stack, &mut sp, &node.child, tnear, entered)?;
    }
    Ok(best.map(|(i, weights)| Hit {
        t: t_best,
        triangle: bvh.ids[i],
        weights,
    }))
}

fn occluded_with<const N: usize>(bvh: &Bvh, ray: &Ray) -> Result<bool, Overflow> {
    if bvh.root == Child::EMPTY {
        return Ok(false);
    }
    let slab = SlabRay::new(ray);
    let sheared = ShearedRay::new(ray.origin, ray.dir);
    let mut stack = [(0u32, 0.0f32); N];
    stack[0] = (bvh.root, ray.tmin);
    let mut sp = 1;
    while sp > 0 {
        sp -= 1;
        let c = stack[sp].0;
        if Child::is_leaf(c) {
            let (first, count) = Child::range(c);
            if bvh.tris[first..first + count].iter().any(|t| {
                sheared
                    .intersect(t[0], t[1], t[2], ray.tmin, ray.tmax)
                    .is_some()
            }) {
                return Ok(true);
            }
            continue;
        }
        let node = &bvh.nodes[c as usize];
        let (tnear, entered) = slab.enter(&node.bounds, ray.tmin, ray.tmax);
        push_children(&mut stack, &mut sp, &node.child, tnear, entered)?;
    }
    Ok(false)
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
            let (first, count) = Child::range(c);
            for i in first..first + count {
                let t = &bvh.tris[i];
                let (tl, th) = (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2]));
                if tl.cmple(query.max).all() && th.cmpge(query.min).all() {
                    visit(i);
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
