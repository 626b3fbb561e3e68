//! A BSP tree for hidden-surface removal (chapter 12's use of hierarchical space
//! subdivision, after Fuchs, Kedem and Naylor 1980): each node holds a triangle's plane and
//! the triangles lying in it, with the triangles in front of the plane in one subtree and
//! those behind in the other; a triangle that straddles a plane is cut along it. Drawn back to
//! front from the eye (the far side of each plane, then the plane's own triangles, then the
//! near side), later triangles correctly cover earlier ones, so no depth buffer is needed:
//! the painter's algorithm, made exact for any scene whose triangles do not intersect.
//!
//! A node's plane is the one, of up to eight of its triangles, that cuts the fewest of a
//! sample of the others (fewer pieces), ties going to the more even split. The tree holds at
//! most [`MAX_PIECES_PER_TRIANGLE`]·N + 2²⁰ pieces; a scene that would need more is refused.

use crate::math::Vec3;
use glam::DVec3;

/// Pieces a triangle may be cut into on average before the tree is refused.
pub const MAX_PIECES_PER_TRIANGLE: usize = 8;

/// A new vertex made by a cut: on the edge from vertex `a` to vertex `b`, at parameter `t`
/// (the point a + t(b − a)); its index is the number of vertices before it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cut {
    pub a: u32,
    pub b: u32,
    pub t: f32,
}

/// A piece of an input triangle: its corners (vertex indices) and the triangle's tag.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Piece {
    pub v: [u32; 3],
    pub tag: u32,
}

/// A parent node and whether the subtree is its front (true) or back one.
type Link = (u32, bool);

struct Node {
    n: DVec3,
    d: f64,
    /// The pieces in the plane: pieces[first..first + count].
    first: u32,
    count: u32,
    front: Option<u32>,
    back: Option<u32>,
}

pub struct BspTree {
    nodes: Vec<Node>,
    pieces: Vec<Piece>,
}

/// Which side of a plane a point lies on (within the tolerance: on it).
#[derive(Clone, Copy, PartialEq)]
enum Side {
    Front,
    Back,
    On,
}

impl BspTree {
    /// Builds the tree over `triangles` (corner indices into `positions`, and a tag each).
    /// Cuts append their new vertices to `positions` and describe them in `cuts`, in order,
    /// so a caller can make the same vertices of its own (with their attributes).
    pub fn build(
        triangles: &[Piece],
        positions: &mut Vec<Vec3>,
        cuts: &mut Vec<Cut>,
    ) -> crate::Result<BspTree> {
        let limit = MAX_PIECES_PER_TRIANGLE * triangles.len() + (1 << 20);
        let scale = positions
            .iter()
            .map(|p| p.abs().max_element())
            .fold(0.0f32, f32::max)
            .max(1e-30) as f64;
        let eps = scale * 1e-6;
        let mut nodes: Vec<Node> = Vec::new();
        let mut pieces: Vec<Piece> = Vec::with_capacity(triangles.len());
        let mut made = triangles.len();
        let pos = |positions: &Vec<Vec3>, i: u32| {
            let p = positions[i as usize];
            DVec3::new(p.x as f64, p.y as f64, p.z as f64)
        };
        // Work: the pieces of a subtree, and the parent's link to fill.
        let mut work: Vec<(Vec<Piece>, Option<Link>)> = vec![(triangles.to_vec(), None)];
        while let Some((list, link)) = work.pop() {
            if list.is_empty() {
                continue;
            }
            // The splitting plane: of up to eight candidates, the one cutting fewest of a
            // sample of the others.
            let plane_of = |p: &Piece, positions: &Vec<Vec3>| {
                let (a, b, c) = (
                    pos(positions, p.v[0]),
                    pos(positions, p.v[1]),
                    pos(positions, p.v[2]),
                );
                let n = (b - a).cross(c - a);
                let len = n.length();
                (len > 0.0).then(|| (n / len, (n / len).dot(a)))
            };
            let sample: Vec<&Piece> = list.iter().step_by((list.len() / 64).max(1)).collect();
            let mut best: Option<((DVec3, f64), (usize, usize))> = None;
            for cand in list.iter().step_by((list.len() / 8).max(1)).take(8) {
                let Some(pl) = plane_of(cand, positions) else {
                    continue;
                };
                let (mut cut, mut front, mut back) = (0usize, 0usize, 0usize);
                for s in &sample {
                    let sides = s.v.map(|i| side(pl, pos(positions, i), eps));
                    let f = sides.contains(&Side::Front);
                    let b = sides.contains(&Side::Back);
                    match (f, b) {
                        (true, true) => cut += 1,
                        (true, false) => front += 1,
                        (false, true) => back += 1,
                        _ => {}
                    }
                }
                let score = (cut, front.abs_diff(back));
                if best.is_none_or(|(_, s)| score < s) {
                    best = Some((pl, score));
                }
            }
            let me = nodes.len() as u32;
            if let Some((node, front)) = link {
                let n = &mut nodes[node as usize];
                if front {
                    n.front = Some(me);
                } else {
                    n.back = Some(me);
                }
            }
            let Some(((n, d), _)) = best else {
                // Only degenerate pieces (no plane): they draw nothing; keep them in a leaf.
                nodes.push(Node {
                    n: DVec3::Z,
                    d: 0.0,
                    first: pieces.len() as u32,
                    count: list.len() as u32,
                    front: None,
                    back: None,
                });
                pieces.extend(list);
                continue;
            };
            let (mut on, mut front, mut back) = (Vec::new(), Vec::new(), Vec::new());
            for p in list {
                let corners = p.v.map(|i| pos(positions, i));
                let dist = corners.map(|c| n.dot(c) - d);
                let sides = dist.map(|s| {
                    if s > eps {
                        Side::Front
                    } else if s < -eps {
                        Side::Back
                    } else {
                        Side::On
                    }
                });
                let f = sides.contains(&Side::Front);
                let b = sides.contains(&Side::Back);
                match (f, b) {
                    (false, false) => on.push(p),
                    (true, false) => front.push(p),
                    (false, true) => back.push(p),
                    (true, true) => {
                        split(p, dist, sides, positions, cuts, &mut front, &mut back);
                        made += 2;
                        if made > limit {
                            return Err(crate::Error::Parameter(format!(
                                "the BSP tree of {} triangles would cut them into more than {limit} pieces",
                                triangles.len()
                            )));
                        }
                    }
                }
            }
            nodes.push(Node {
                n,
                d,
                first: pieces.len() as u32,
                count: on.len() as u32,
                front: None,
                back: None,
            });
            pieces.extend(on);
            work.push((front, Some((me, true))));
            work.push((back, Some((me, false))));
        }
        Ok(BspTree { nodes, pieces })
    }

    /// Every piece, back to front as seen from `eye` (a perspective eye), or along
    /// `forward` (an orthographic view: the eye at infinity behind it).
    pub fn back_to_front(&self, eye: Option<Vec3>, forward: Vec3) -> Vec<Piece> {
        let mut out = Vec::with_capacity(self.pieces.len());
        if self.nodes.is_empty() {
            return out;
        }
        let e = eye.map(|p| DVec3::new(p.x as f64, p.y as f64, p.z as f64));
        let f = DVec3::new(forward.x as f64, forward.y as f64, forward.z as f64);
        // (node, its pieces already drawn?)
        enum Step {
            Visit(u32),
            Draw(u32),
        }
        let mut stack = vec![Step::Visit(0)];
        while let Some(step) = stack.pop() {
            match step {
                Step::Draw(k) => {
                    let n = &self.nodes[k as usize];
                    out.extend_from_slice(
                        &self.pieces[n.first as usize..(n.first + n.count) as usize],
                    );
                }
                Step::Visit(k) => {
                    let n = &self.nodes[k as usize];
                    let eye_in_front = match e {
                        Some(e) => n.n.dot(e) - n.d > 0.0,
                        None => n.n.dot(f) < 0.0,
                    };
                    let (far, near) = if eye_in_front {
                        (n.back, n.front)
                    } else {
                        (n.front, n.back)
                    };
                    // Pushed in reverse: far side, the plane's pieces, near side.
                    if let Some(c) = near {
                        stack.push(Step::Visit(c));
                    }
                    stack.push(Step::Draw(k));
                    if let Some(c) = far {
                        stack.push(Step::Visit(c));
                    }
                }
            }
        }
        out
    }

    pub fn piece_count(&self) -> usize {
        self.pieces.len()
    }
}

fn side((n, d): (DVec3, f64), p: DVec3, eps: f64) -> Side {
    let s = n.dot(p) - d;
    if s > eps {
        Side::Front
    } else if s < -eps {
        Side::Back
    } else {
        Side::On
    }
}

/// Cuts a triangle that has corners on both sides of the plane: each side's polygon (its
/// corners, corners on the plane, and the crossing points of the edges that cross it) fanned
/// into triangles.
fn split(
    p: Piece,
    dist: [f64; 3],
    sides: [Side; 3],
    positions: &mut Vec<Vec3>,
    cuts: &mut Vec<Cut>,
    front: &mut Vec<Piece>,
    back: &mut Vec<Piece>,
) {
    let (mut f, mut b): (Vec<u32>, Vec<u32>) = (Vec::with_capacity(4), Vec::with_capacity(4));
    for k in 0..3 {
        let (i, j) = (k, (k + 1) % 3);
        let (vi, vj) = (p.v[i], p.v[j]);
        match sides[i] {
            Side::Front => f.push(vi),
            Side::Back => b.push(vi),
            Side::On => {
                f.push(vi);
                b.push(vi);
            }
        }
        let crosses = matches!(
            (sides[i], sides[j]),
            (Side::Front, Side::Back) | (Side::Back, Side::Front)
        );
        if crosses {
            let t = (dist[i] / (dist[i] - dist[j])) as f32;
            let (a, c) = (positions[vi as usize], positions[vj as usize]);
            let v = positions.len() as u32;
            positions.push(a + (c - a) * t);
            cuts.push(Cut { a: vi, b: vj, t });
            f.push(v);
            b.push(v);
        }
    }
    for (poly, out) in [(f, front), (b, back)] {
        for k in 1..poly.len().saturating_sub(1) {
            out.push(Piece {
                v: [poly[0], poly[k], poly[k + 1]],
                tag: p.tag,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straddling_triangles_are_cut_and_order_follows_the_eye() {
        // A big triangle in z = 0 and a small one crossing it (x from −1 to 1 in the plane y = 0.2).
        let mut pos = vec![
            Vec3::new(-2.0, -2.0, 0.0),
            Vec3::new(2.0, -2.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
            Vec3::new(-1.0, 0.2, -1.0),
            Vec3::new(1.0, 0.2, -1.0),
            Vec3::new(0.0, 0.2, 1.0),
        ];
        let tris = [
            Piece {
                v: [0, 1, 2],
                tag: 0,
            },
            Piece {
                v: [3, 4, 5],
                tag: 1,
            },
        ];
        let mut cuts = Vec::new();
        let bsp = BspTree::build(&tris, &mut pos, &mut cuts).unwrap();
        // One of the two is cut into three pieces (a triangle on one side, a quad on the other).
        assert_eq!(bsp.piece_count(), 4);
        assert_eq!(cuts.len(), 2);
        for (k, c) in cuts.iter().enumerate() {
            let (a, b) = (pos[c.a as usize], pos[c.b as usize]);
            assert!((pos[6 + k] - (a + (b - a) * c.t)).length() < 1e-6);
        }
        // Every piece keeps its triangle's tag, and the pieces of a tag cover its area.
        let area = |p: &Piece| {
            let [a, b, c] = p.v.map(|i| pos[i as usize]);
            (b - a).cross(c - a).length() * 0.5
        };
        for (tag, want) in [(0u32, 8.0f32), (1, 2.0)] {
            let got: f32 = bsp
                .back_to_front(Some(Vec3::Z * 5.0), -Vec3::Z)
                .iter()
                .filter(|p| p.tag == tag)
                .map(area)
                .sum();
            assert!((got - want).abs() < 1e-4, "tag {tag}: {got}");
        }
        // Seen from +z, pieces of the small triangle behind the plane z = 0 come before the big
        // triangle, and those in front after it.
        let order = bsp.back_to_front(Some(Vec3::new(0.1, 0.3, 5.0)), -Vec3::Z);
        let big = order.iter().position(|p| p.tag == 0).unwrap();
        for (k, p) in order.iter().enumerate() {
            if p.tag == 1 {
                let z: f32 = p.v.iter().map(|&i| pos[i as usize].z).sum::<f32>() / 3.0;
                assert_eq!(k > big, z > 0.0, "piece {k} at mean z {z}");
            }
        }
    }
}
