//! Self-intersections: pairs of triangles of a mesh that share no corner and yet meet (cross,
//! touch or overlap), found as collision detection finds them (§12.3's other use of bounding
//! volumes): a broad phase lists the pairs whose bounding boxes meet (`boxes`, a linear BVH
//! over the triangles' boxes), and a narrow phase tests each such pair exactly (`pair`).
//! Triangles sharing a corner position (even through different vertex indices, as in an
//! unwelded STL) are neighbours and not tested.

mod boxes;
mod pair;

pub use pair::triangles_meet;

use super::Mesh;
use crate::math::Vec3;
use rayon::prelude::*;

/// The pairs (i, j), i < j, of triangles that meet without sharing a corner, in order.
/// Degenerate triangles (zero area) and triangles with a corner that is not finite (or an
/// index out of range) are left out.
pub fn self_intersections(mesh: &Mesh) -> crate::Result<Vec<[u32; 2]>> {
    self_intersections_by(mesh, None)
}

/// [`self_intersections`], the corners told apart by `class` where given: `class[v]` names
/// vertex v's position, equal for equal positions and different for different ones (the
/// exact classes of [`super::weld::position_classes`], or their leads). Without it the
/// broad phase tells neighbours by vertex index, and a pair that shares a corner position
/// through two different indices (an unwelded seam) is dropped before its exact test, by
/// comparing the corners: the same pairs, without finding every position's class first.
pub(crate) fn self_intersections_by(
    mesh: &Mesh,
    class: Option<&[u32]>,
) -> crate::Result<Vec<[u32; 2]>> {
    let tree = boxes::BoxTree::build(&Triangles { mesh, class });
    let pos = |i: u32| mesh.positions.get(i as usize).copied().unwrap_or(Vec3::NAN);
    // Without classes a triangle's tags are its vertex indices: its corners are at hand.
    let corners = |(t, tags): boxes::Item| match class {
        Some(_) => mesh.indices[t as usize].map(pos),
        None => tags.map(pos),
    };
    let mut pairs: Vec<[u32; 2]> = (0..tree.groups())
        .into_par_iter()
        .with_min_len(32)
        .flat_map_iter(|g| {
            let mut found = Vec::new();
            tree.pairs_from_group(g, |a, b| {
                let (ca, cb) = (corners(a), corners(b));
                let (a, b) = (a.0, b.0);
                // Without classes: two of the corners at one position (−0 = +0, as the
                // classes have it) make neighbours too.
                let shared = class.is_none() && ca.iter().any(|p| cb.contains(p));
                if !shared && triangles_meet(&ca.map(|p| p.as_dvec3()), &cb.map(|p| p.as_dvec3())) {
                    found.push([a.min(b), a.max(b)]);
                }
            });
            found
        })
        .collect();
    pairs.sort_unstable();
    Ok(pairs)
}

/// A mesh's triangles as the broad phase's boxes, read from the mesh as they are asked for
/// (no array of boxes): a degenerate triangle, or one with a corner that is not finite or not
/// there, has none; the tags are the corners' position classes, or without them their vertex
/// indices.
struct Triangles<'a> {
    mesh: &'a Mesh,
    class: Option<&'a [u32]>,
}

impl Triangles<'_> {
    /// Triangle `i`'s corners (None for an index out of range).
    #[inline(always)]
    fn corners(&self, i: usize) -> [Option<Vec3>; 3] {
        self.mesh.indices[i].map(|v| self.mesh.positions.get(v as usize).copied())
    }
}

impl boxes::BoxSource for Triangles<'_> {
    fn len(&self) -> usize {
        self.mesh.indices.len()
    }

    #[inline]
    fn get(&self, i: usize) -> Option<(Vec3, Vec3)> {
        let [a, b, c] = self.corners(i);
        let (a, b, c) = (a?, b?, c?);
        let area = (b - a).cross(c - a).length_squared();
        (area > 0.0 && a.is_finite() && b.is_finite() && c.is_finite())
            .then(|| (a.min(b).min(c), a.max(b).max(c)))
    }

    /// The box alone: the corners are there and finite, as `get` found.
    #[inline]
    fn get_known(&self, i: usize) -> (Vec3, Vec3) {
        let [a, b, c] = self.corners(i).map(|p| p.unwrap_or(Vec3::NAN));
        (a.min(b).min(c), a.max(b).max(c))
    }

    #[inline]
    fn tags(&self, i: usize) -> [u32; 3] {
        let t = self.mesh.indices[i];
        match self.class {
            Some(class) => t.map(|v| class.get(v as usize).copied().unwrap_or(u32::MAX)),
            None => t,
        }
    }

    /// Twice the bounds of the finite positions (a triangle's box lies within them).
    fn centre_bounds(&self) -> (Vec3, Vec3) {
        let (lo, hi) = self
            .mesh
            .positions
            .par_iter()
            .filter(|p| p.is_finite())
            .fold(
                || (Vec3::INFINITY, Vec3::NEG_INFINITY),
                |(l, h), &p| (l.min(p), h.max(p)),
            )
            .reduce(
                || (Vec3::INFINITY, Vec3::NEG_INFINITY),
                |a, b| (a.0.min(b.0), a.1.max(b.1)),
            );
        (2.0 * lo, 2.0 * hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate;
    use glam::DVec3;

    fn join(a: &Mesh, b: &Mesh, shift: Vec3) -> Mesh {
        let mut m = a.clone();
        let base = m.positions.len() as u32;
        m.positions.extend(b.positions.iter().map(|&p| p + shift));
        m.indices
            .extend(b.indices.iter().map(|t| t.map(|i| i + base)));
        m.normals = None;
        m.uvs.clear();
        m
    }

    #[test]
    fn closed_meshes_do_not_intersect_themselves() {
        for m in [
            generate::uv_sphere(1.0, 32, 16),
            generate::torus(1.0, 0.3, 40, 20),
            generate::cube(1.0),
        ] {
            assert_eq!(
                self_intersections(&m).unwrap(),
                Vec::<[u32; 2]>::new(),
                "{}",
                m.name
            );
        }
    }

    #[test]
    fn interpenetrating_spheres_intersect_along_their_circle() {
        let s = generate::uv_sphere(1.0, 24, 12);
        let m = join(&s, &s, Vec3::new(1.0, 0.1, 0.05));
        let pairs = self_intersections(&m).unwrap();
        // Against testing every pair of non-neighbouring triangles.
        let n = s.indices.len();
        let d = |p: Vec3| DVec3::new(p.x as f64, p.y as f64, p.z as f64);
        let tri = |k: usize| m.indices[k].map(|i| d(m.positions[i as usize]));
        let mut brute = Vec::new();
        for i in 0..n {
            for j in n..2 * n {
                if triangles_meet(&tri(i), &tri(j)) {
                    brute.push([i as u32, j as u32]);
                }
            }
        }
        assert!(!brute.is_empty());
        assert_eq!(pairs, brute);
        // Moved apart, they do not meet.
        assert!(self_intersections(&join(&s, &s, Vec3::new(2.5, 0.0, 0.0)))
            .unwrap()
            .is_empty());
    }

    #[test]
    fn a_soup_of_triangles_gives_what_testing_every_pair_gives() {
        // Small random triangles in a box, some sharing corner positions through their own
        // vertices (as an unwelded STL does), some degenerate.
        let mut g = crate::test_rng::Rng(0x9E37_79B9_7F4A_7C15);
        let mut r = move || g.unit();
        let mut m = Mesh::default();
        for k in 0..600u32 {
            let c = Vec3::new(r(), r(), r()) * 4.0;
            for _ in 0..3 {
                m.positions.push(c + (Vec3::new(r(), r(), r()) - 0.5) * 0.8);
            }
            m.indices.push([3 * k, 3 * k + 1, 3 * k + 2]);
        }
        for k in 0..40 {
            let (a, b) = (m.indices[2 * k][0], m.indices[2 * k + 1][1]);
            m.positions[b as usize] = m.positions[a as usize]; // a shared corner position
        }
        m.positions[m.indices[100][1] as usize] = m.positions[m.indices[100][0] as usize];
        let got = self_intersections(&m).unwrap();
        let d = |p: Vec3| DVec3::new(p.x as f64, p.y as f64, p.z as f64);
        let tri = |k: usize| m.indices[k].map(|i| m.positions[i as usize]);
        let mut want = Vec::new();
        for i in 0..m.indices.len() {
            for j in i + 1..m.indices.len() {
                let (a, b) = (tri(i), tri(j));
                let area = |t: [Vec3; 3]| (t[1] - t[0]).cross(t[2] - t[0]).length_squared();
                if area(a) > 0.0
                    && area(b) > 0.0
                    && !a.iter().any(|p| b.contains(p))
                    && triangles_meet(&a.map(d), &b.map(d))
                {
                    want.push([i as u32, j as u32]);
                }
            }
        }
        assert!(want.len() > 100, "{}", want.len());
        assert_eq!(got, want);
    }
}
