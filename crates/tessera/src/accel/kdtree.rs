//! A k-d tree (§12.3's hierarchical space subdivision): space cut in two by axis-aligned
//! planes, recursively, each triangle listed in every leaf its box reaches, and a ray walked
//! through the leaves front to back (as pbrt-v3's `KdTreeAccel`), stopping at the first leaf
//! whose stretch of the ray holds a hit.
//!
//! Planes are chosen by the surface-area heuristic among 32 candidates per axis (binned
//! counts of the triangles' boxes, clipped to the node), then among 32 around the best (a
//! plane close to a small object in a large node is found in two steps, not a dozen), with a
//! bonus for cutting off empty space; splitting stops at 8 + 1.3·log₂ N levels, at a few triangles, or when three splits
//! in a row do not pay. References are capped at [`MAX_REFS_PER_TRIANGLE`]·N + 2²⁰: past
//! that, nodes become leaves, so memory stays proportional to the scene.

use super::triangle::ShearedRay;
use super::{Hit, Ray, RayQuery};
use crate::math::{Aabb, Vec3};

const CANDIDATES: usize = 32;
const TRAVERSAL_COST: f32 = 1.0;
const EMPTY_BONUS: f32 = 0.5;
const LEAF_SIZE: usize = 2;
/// References per triangle (beyond a fixed 2²⁰) past which no node is split further.
pub const MAX_REFS_PER_TRIANGLE: usize = 16;

/// A node: an inner node's split plane and axis, its far child (the near one follows it);
/// a leaf's range of `items`.
#[derive(Clone, Copy, Debug)]
struct KdNode {
    split: f32,
    /// 0, 1, 2: the axis of an inner node; 3: a leaf.
    axis: u32,
    /// Inner: the index of the child above the plane. Leaf: the first item.
    a: u32,
    /// Leaf: the number of items.
    b: u32,
}

pub struct KdTree {
    nodes: Vec<KdNode>,
    items: Vec<u32>,
    tris: Vec<[Vec3; 3]>,
    bounds: Aabb,
}

struct Builder<'a> {
    boxes: &'a [Aabb],
    nodes: Vec<KdNode>,
    items: Vec<u32>,
}

/// Nodes of more than this many references build their two sides in parallel.
const PARALLEL_BUILD: usize = 16384;

fn area(b: &Aabb) -> f32 {
    let d = (b.max - b.min).max(Vec3::ZERO);
    2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
}

impl KdTree {
    /// Builds the tree over `triangles` (those with a non-finite corner are left out).
    pub fn build(triangles: &[[Vec3; 3]]) -> crate::Result<KdTree> {
        if triangles.len() >= u32::MAX as usize / 2 {
            return Err(crate::Error::Parameter(format!(
                "{} triangles are more than a k-d tree indexes",
                triangles.len()
            )));
        }
        let boxes: Vec<Aabb> = triangles
            .iter()
            .map(|t| {
                if t.iter().all(|p| p.is_finite()) {
                    Aabb {
                        min: t[0].min(t[1]).min(t[2]),
                        max: t[0].max(t[1]).max(t[2]),
                    }
                } else {
                    Aabb::EMPTY
                }
            })
            .collect();
        let prims: Vec<u32> = (0..triangles.len() as u32)
            .filter(|&i| !boxes[i as usize].is_empty())
            .collect();
        let mut bounds = Aabb::EMPTY;
        for &i in &prims {
            bounds.grow_box(&boxes[i as usize]);
        }
        let n = prims.len();
        let max_depth = (8.0 + 1.3 * (n.max(1) as f32).log2()).round() as usize;
        let mut b = Builder {
            boxes: &boxes,
            nodes: Vec::new(),
            items: Vec::new(),
        };
        if n > 0 {
            b.node(
                prims,
                bounds,
                max_depth,
                0,
                MAX_REFS_PER_TRIANGLE * n + (1 << 20),
            );
        }
        Ok(KdTree {
            nodes: b.nodes,
            items: b.items,
            tris: triangles.to_vec(),
            bounds,
        })
    }

    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }
}

impl Builder<'_> {
    /// The cheapest of 32 planes evenly inside (lo, hi) on axis `a` of the node `bounds`
    /// (surface area `total`): (cost, position). Boxes starting below a plane count on its
    /// left, boxes ending at or above it on its right.
    fn sweep(
        &self,
        prims: &[u32],
        bounds: &Aabb,
        total: f32,
        a: usize,
        lo: f32,
        hi: f32,
    ) -> Option<(f32, f32)> {
        if !(hi > lo) {
            return None;
        }
        let n = prims.len() as u32;
        // starts[i]: boxes whose low end falls in bin i of (lo, hi), ends[i]: whose high end
        // does; bin 0 also takes what lies below lo, the last bin what lies above hi.
        let mut starts = [0u32; CANDIDATES + 1];
        let mut ends = [0u32; CANDIDATES + 1];
        let scale = (CANDIDATES + 1) as f32 / (hi - lo);
        let bin = |x: f32| (((x - lo) * scale).max(0.0) as usize).min(CANDIDATES);
        for &i in prims {
            let b = &self.boxes[i as usize];
            starts[bin(b.min[a])] += 1;
            ends[bin(b.max[a])] += 1;
        }
        let mut best: Option<(f32, f32)> = None;
        let (mut below, mut ended) = (0u32, 0u32);
        for k in 1..=CANDIDATES {
            below += starts[k - 1];
            ended += ends[k - 1];
            let (nl, nr) = (below, n - ended);
            let pos = lo + k as f32 / scale;
            let (mut l, mut r) = (*bounds, *bounds);
            l.max[a] = pos;
            r.min[a] = pos;
            let bonus = if nl == 0 || nr == 0 {
                1.0 - EMPTY_BONUS
            } else {
                1.0
            };
            let cost =
                TRAVERSAL_COST + bonus * (area(&l) * nl as f32 + area(&r) * nr as f32) / total;
            if best.is_none_or(|(c, _)| cost < c) {
                best = Some((cost, pos));
            }
        }
        best
    }

    fn leaf(&mut self, prims: &[u32]) {
        self.nodes.push(KdNode {
            split: 0.0,
            axis: 3,
            a: self.items.len() as u32,
            b: prims.len() as u32,
        });
        self.items.extend_from_slice(prims);
    }

    /// Builds the subtree of `prims` in `bounds` into this builder, with at most `budget`
    /// references in its leaves.
    fn node(&mut self, prims: Vec<u32>, bounds: Aabb, depth: usize, bad: u32, budget: usize) {
        let n = prims.len();
        if n <= LEAF_SIZE || depth == 0 {
            self.leaf(&prims);
            return;
        }
        let total = area(&bounds).max(f32::MIN_POSITIVE);
        let extent = bounds.max - bounds.min;
        // Best plane: (cost, axis, position): on each axis the best of 32 planes across the
        // node, then of 32 planes around the best of those (so that empty space is cut off
        // close to what it surrounds, however small that is beside the node).
        let mut best: Option<(f32, usize, f32)> = None;
        for a in 0..3 {
            if !(extent[a] > 0.0) {
                continue;
            }
            if let Some((c, pos)) =
                self.sweep(&prims, &bounds, total, a, bounds.min[a], bounds.max[a])
            {
                if best.is_none_or(|(b, _, _)| c < b) {
                    best = Some((c, a, pos));
                }
            }
        }
        let Some((mut cost, axis, mut pos)) = best else {
            self.leaf(&prims);
            return;
        };
        let w = extent[axis] / (CANDIDATES + 1) as f32;
        let (lo, hi) = (
            (pos - w).max(bounds.min[axis]),
            (pos + w).min(bounds.max[axis]),
        );
        if let Some((f, p)) = self.sweep(&prims, &bounds, total, axis, lo, hi) {
            if f < cost {
                (cost, pos) = (f, p);
            }
        }
        let mut bad = bad;
        if cost > n as f32 {
            bad += 1;
        }
        if (cost > 4.0 * n as f32 && n < 16) || bad >= 3 {
            self.leaf(&prims);
            return;
        }
        let (mut below, mut above) = (Vec::new(), Vec::new());
        for &i in &prims {
            let b = &self.boxes[i as usize];
            if b.min[axis] < pos {
                below.push(i);
            }
            if b.max[axis] >= pos {
                above.push(i);
            }
        }
        let (nl, nr) = (below.len(), above.len());
        if nl + nr > budget {
            // The split's references would not fit this subtree's share.
            self.leaf(&prims);
            return;
        }
        drop(prims);
        // Each side's share of the budget, in proportion to its references.
        let budget_l = (budget as u128 * nl as u128 / (nl + nr) as u128) as usize;
        let budget_r = budget - budget_l;
        let me = self.nodes.len();
        self.nodes.push(KdNode {
            split: pos,
            axis: axis as u32,
            a: 0,
            b: 0,
        });
        let (mut lb, mut rb) = (bounds, bounds);
        lb.max[axis] = pos;
        rb.min[axis] = pos;
        if n > PARALLEL_BUILD {
            let sub = |prims: Vec<u32>, b: Aabb, budget: usize| {
                let mut s = Builder {
                    boxes: self.boxes,
                    nodes: Vec::new(),
                    items: Vec::new(),
                };
                s.node(prims, b, depth - 1, bad, budget);
                s
            };
            let (l, r) = rayon::join(|| sub(below, lb, budget_l), || sub(above, rb, budget_r));
            self.append(l);
            self.nodes[me].a = self.nodes.len() as u32;
            self.append(r);
        } else {
            self.node(below, lb, depth - 1, bad, budget_l);
            self.nodes[me].a = self.nodes.len() as u32;
            self.node(above, rb, depth - 1, bad, budget_r);
        }
    }

    /// Appends a subtree built on its own (node and item indices from 0).
    fn append(&mut self, sub: Builder) {
        let (nb, ib) = (self.nodes.len() as u32, self.items.len() as u32);
        self.nodes.extend(sub.nodes.into_iter().map(|mut n| {
            n.a += if n.axis == 3 { ib } else { nb };
            n
        }));
        self.items.extend(sub.items);
    }
}

impl KdTree {
    /// Walks the leaves the ray crosses within (tmin, tmax) front to back; `visit(items,
    /// t_exit)` returns the hit distance that ends the walk once the walk has passed it.
    #[inline]
    fn walk(&self, ray: &Ray, mut visit: impl FnMut(&[u32], f32) -> Option<f32>) {
        if self.nodes.is_empty() {
            return;
        }
        let Some((t0, t1)) = super::span_in(ray, &self.bounds, 1.0 + 4.0 * f32::EPSILON) else {
            return;
        };
        let inv = Vec3::ONE / ray.dir;
        let mut stack: Vec<(usize, f32, f32)> = Vec::with_capacity(64);
        let (mut node, mut tmin, mut tmax) = (0usize, t0, t1);
        let mut found = f32::INFINITY;
        loop {
            if found < tmin {
                return;
            }
            let nd = &self.nodes[node];
            if nd.axis == 3 {
                let items = &self.items[nd.a as usize..(nd.a + nd.b) as usize];
                if let Some(t) = visit(items, tmax) {
                    found = found.min(t);
                    if found <= tmax {
                        return;
                    }
                }
                match stack.pop() {
                    Some((n, a, b)) => (node, tmin, tmax) = (n, a, b),
                    None => return,
                }
                continue;
            }
            let a = nd.axis as usize;
            let t_plane = (nd.split - ray.origin[a]) * inv[a];
            let below_first =
                ray.origin[a] < nd.split || (ray.origin[a] == nd.split && ray.dir[a] <= 0.0);
            let (first, second) = if below_first {
                (node + 1, nd.a as usize)
            } else {
                (nd.a as usize, node + 1)
            };
            if t_plane > tmax || t_plane <= 0.0 || t_plane.is_nan() {
                node = first;
            } else if t_plane < tmin {
                node = second;
            } else {
                stack.push((second, t_plane, tmax));
                node = first;
                tmax = t_plane;
            }
        }
    }
}

impl RayQuery for KdTree {
    fn closest(&self, ray: &Ray) -> Option<Hit> {
        let s = ShearedRay::new(ray.origin, ray.dir);
        let mut best: Option<Hit> = None;
        self.walk(ray, |items, _| {
            super::closest_among(&s, &self.tris, items, ray, &mut best);
            best.map(|h| h.t)
        });
        best
    }

    fn occluded(&self, ray: &Ray) -> bool {
        let s = ShearedRay::new(ray.origin, ray.dir);
        let mut hit = false;
        self.walk(ray, |items, _| {
            hit = super::any_among(&s, &self.tris, items, ray);
            hit.then_some(f32::NEG_INFINITY)
        });
        hit
    }

    fn memory_bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<KdNode>()
            + self.items.len() * 4
            + self.tris.len() * 36
    }

    fn bounds(&self) -> Aabb {
        self.bounds
    }
}
