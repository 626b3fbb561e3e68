//! Vertex normals for meshes whose file has none, smoothed across gentle edges and kept hard
//! across creases (as Blender's auto-smooth and three.js's `toCreasedNormals` do).
//!
//! The normal at a corner of triangle f is the sum of the plane normals of the triangles
//! around the corner's position whose planes are within the crease angle θ of f's
//! (n_f · n_g ≥ cos θ), each weighted by its angle at that position (Thürmer and Wüthrich:
//! a quad gives the same normal however it was cut into triangles), normalised. Triangles around a *position* count, not around a vertex
//! index, so files that repeat a position for each face (STL) or at a texture seam still
//! shade smoothly across it. Where the corners of one vertex end up with different normals
//! (a crease passes through it), the vertex is split, its other attributes copied. θ = 180°
//! smooths everything; θ = 0 gives each plane its own normal (faceted).

use super::Mesh;
use crate::math::Vec3;
use rayon::prelude::*;
use std::collections::HashMap;

/// The default crease angle, in degrees: edges whose faces meet at more than this stay hard.
pub const DEFAULT_CREASE_ANGLE_DEG: f32 = 30.0;

impl Mesh {
    /// Fills in normals, smoothed within `crease_angle_deg` (see the module), when the mesh has
    /// none; a mesh that has normals is left as it is.
    pub fn ensure_creased_normals(&mut self, crease_angle_deg: f32) {
        if self.normals.is_some() {
            return;
        }
        let corner = creased_corner_normals(self, crease_angle_deg);
        self.split_by_corner_normals(&corner);
    }

    /// Gives each vertex the normal of its corners, splitting a vertex whose corners have
    /// different normals into one vertex per normal (other attributes copied).
    fn split_by_corner_normals(&mut self, corner: &[Vec3]) {
        let n = self.positions.len();
        let mut normals: Vec<Option<Vec3>> = vec![None; n];
        let mut extra: HashMap<(u32, [u32; 3]), u32> = HashMap::new();
        let mut copies: Vec<u32> = Vec::new();
        for (t, tri) in self.indices.iter_mut().enumerate() {
            for (k, v) in tri.iter_mut().enumerate() {
                let nc = corner[3 * t + k];
                match normals[*v as usize] {
                    None => normals[*v as usize] = Some(nc),
                    Some(nv)
                        if nv.to_array().map(f32::to_bits) == nc.to_array().map(f32::to_bits) => {}
                    Some(_) => {
                        let key = (*v, nc.to_array().map(f32::to_bits));
                        let next = (n + copies.len()) as u32;
                        let id = *extra.entry(key).or_insert_with(|| {
                            copies.push(*v);
                            next
                        });
                        *v = id;
                    }
                }
            }
        }
        let mut out: Vec<Vec3> = normals.into_iter().map(|n| n.unwrap_or(Vec3::Z)).collect();
        out.resize(n + copies.len(), Vec3::Z);
        for (&(_, bits), &id) in &extra {
            out[id as usize] = Vec3::from_array(bits.map(f32::from_bits));
        }
        if !copies.is_empty() {
            let pick = |i: &u32| *i as usize;
            self.positions.extend(
                copies
                    .iter()
                    .map(|i| self.positions[pick(i)])
                    .collect::<Vec<_>>(),
            );
            for set in &mut self.uvs {
                let more: Vec<_> = copies.iter().map(|i| set[pick(i)]).collect();
                set.extend(more);
            }
            for attr in [&mut self.colors, &mut self.tangents].into_iter().flatten() {
                let more: Vec<_> = copies.iter().map(|i| attr[pick(i)]).collect();
                attr.extend(more);
            }
        }
        self.normals = Some(out);
    }
}

/// The creased normal at each corner (3 per triangle, in index order).
fn creased_corner_normals(m: &Mesh, crease_angle_deg: f32) -> Vec<Vec3> {
    let cos_crease = crease_angle_deg.clamp(0.0, 180.0).to_radians().cos();
    // Unit plane normals (zero for a degenerate triangle), and each triangle's angles at its
    // three corners.
    let unit: Vec<Vec3> = m
        .indices
        .par_iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            (b - a).cross(c - a).normalize_or_zero()
        })
        .collect();
    let angles: Vec<[f32; 3]> = m
        .indices
        .par_iter()
        .map(|t| {
            let p = t.map(|i| m.positions[i as usize]);
            std::array::from_fn(|k| {
                let (u, v) = (p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]);
                u.cross(v).length().atan2(u.dot(v))
            })
        })
        .collect();
    // Vertices with the same position (−0 and +0 alike) share one id.
    let key = |p: Vec3| (p + Vec3::ZERO).to_array().map(f32::to_bits);
    let mut ids: HashMap<[u32; 3], u32> = HashMap::with_capacity(m.positions.len());
    let same: Vec<u32> = m
        .positions
        .iter()
        .map(|&p| {
            let next = ids.len() as u32;
            *ids.entry(key(p)).or_insert(next)
        })
        .collect();
    // Triangles around each position, in index order (compressed rows).
    let mut start = vec![0u32; ids.len() + 1];
    for t in &m.indices {
        for &v in t {
            start[same[v as usize] as usize + 1] += 1;
        }
    }
    for i in 0..ids.len() {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    // Each entry: a triangle and which of its corners is at the position.
    let mut around = vec![(0u32, 0u8); 3 * m.indices.len()];
    for (f, t) in m.indices.iter().enumerate() {
        for (k, &v) in t.iter().enumerate() {
            let p = same[v as usize] as usize;
            around[fill[p] as usize] = (f as u32, k as u8);
            fill[p] += 1;
        }
    }
    // Per position: the distinct plane normals around it, each with the summed angles of its
    // corners there; a corner's normal sums the groups within the crease angle of its own.
    // Corners that share a plane share the sum, so the work is the square of the distinct
    // planes at a position, not of its corners (a polygon fanned from one corner puts all its
    // triangles there, in one plane); past MAX_PLANES distinct planes at one position, the
    // corners there keep their own plane's normal, which bounds the work by a constant per
    // corner.
    //
    // Positions are taken in blocks, in parallel, each block writing the normals of its
    // corners into its own stretch of `out` (laid out as `around`), with one set of scratch
    // buffers per block rather than per position.
    let mut out = vec![Vec3::Z; around.len()];
    let positions = ids.len();
    let mut blocks = Vec::with_capacity(positions / POSITIONS_PER_BLOCK + 1);
    let mut rest: &mut [Vec3] = &mut out;
    let mut p0 = 0;
    while p0 < positions {
        let p1 = (p0 + POSITIONS_PER_BLOCK).min(positions);
        let (head, tail) = rest.split_at_mut((start[p1] - start[p0]) as usize);
        blocks.push((p0, p1, head));
        rest = tail;
        p0 = p1;
    }
    let bits = |g: u32| unit[g as usize].to_array().map(f32::to_bits);
    blocks.into_par_iter().for_each(|(p0, p1, dst)| {
        let base = start[p0] as usize;
        // (triangle, corner, entry in `around`), sorted by the triangle's plane.
        let mut order: Vec<(u32, u8, usize)> = Vec::new();
        // Groups: (plane normal, Σ angle·normal), and each entry's group.
        let mut groups: Vec<(Vec3, Vec3)> = Vec::new();
        let mut of_entry: Vec<(usize, usize)> = Vec::new();
        let mut sums: Vec<Vec3> = Vec::new();
        for p in p0..p1 {
            let (s, e) = (start[p] as usize, start[p + 1] as usize);
            order.clear();
            order.extend((s..e).map(|i| (around[i].0, around[i].1, i)));
            order.sort_unstable_by_key(|&(g, _, _)| bits(g));
            groups.clear();
            of_entry.clear();
            for (j, &(g, k, i)) in order.iter().enumerate() {
                if j == 0 || bits(g) != bits(order[j - 1].0) {
                    groups.push((unit[g as usize], Vec3::ZERO));
                }
                let last = groups.len() - 1;
                groups[last].1 += unit[g as usize] * angles[g as usize][k as usize];
                of_entry.push((i, last));
            }
            sums.clear();
            sums.extend(groups.iter().map(|&(nf, _)| {
                if groups.len() > MAX_PLANES && nf != Vec3::ZERO {
                    return nf;
                }
                let sum: Vec3 = groups
                    .iter()
                    .filter(|(ng, _)| nf == Vec3::ZERO || nf.dot(*ng) >= cos_crease)
                    .map(|g| g.1)
                    .sum();
                sum.try_normalize()
                    .unwrap_or(if nf == Vec3::ZERO { Vec3::Z } else { nf })
            }));
            for &(i, g) in &of_entry {
                dst[i - base] = sums[g];
            }
        }
    });
    let mut corner = vec![Vec3::Z; 3 * m.indices.len()];
    for (&(f, k), &n) in around.iter().zip(&out) {
        corner[3 * f as usize + k as usize] = n;
    }
    corner
}

/// Distinct planes around one position past which its corners keep their own plane's normal.
const MAX_PLANES: usize = 512;

/// Positions a parallel task takes at once (enough to amortise the task, few enough to
/// balance the threads).
const POSITIONS_PER_BLOCK: usize = 4096;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate;

    fn unwelded(m: &Mesh) -> Mesh {
        let mut s = m.clone();
        s.normals = None;
        s.make_flat_normals();
        s.normals = None;
        s
    }

    /// A cube (its faces meet at 90°) keeps hard edges at 30°: every corner's normal is its
    /// face's, and each of the 8 corners becomes 3 vertices; at 180° each corner is one
    /// vertex whose normal points along the diagonal.
    #[test]
    fn a_cube_stays_hard_and_smooths_when_told() {
        let cube = unwelded(&generate::cube(1.0));
        let mut hard = cube.clone();
        hard.ensure_creased_normals(30.0);
        let n = hard.normals.as_ref().unwrap();
        for t in &hard.indices {
            let [a, b, c] = t.map(|i| hard.positions[i as usize]);
            let face = (b - a).cross(c - a).normalize();
            for &i in t {
                assert!((n[i as usize] - face).length() < 1e-6);
            }
        }
        let mut smooth = cube.clone();
        smooth.ensure_creased_normals(180.0);
        let n = smooth.normals.as_ref().unwrap();
        for (p, n) in smooth.positions.iter().zip(n) {
            assert!((*n - p.normalize()).length() < 1e-5, "{p}: {n}");
        }
    }

    /// A fine sphere whose triangles each have their own vertices (as STL stores them) shades
    /// smoothly at 30°: every normal is within a degree of the radial direction, and the
    /// vertices of one position all get the same normal.
    #[test]
    fn a_sphere_of_separate_triangles_shades_smoothly() {
        let mut s = unwelded(&generate::uv_sphere(1.0, 48, 24));
        let before = s.positions.len();
        s.ensure_creased_normals(30.0);
        assert_eq!(s.positions.len(), before, "no vertex needed splitting");
        for (p, n) in s.positions.iter().zip(s.normals.as_ref().unwrap()) {
            assert!(n.dot(p.normalize()) > 1f32.to_radians().cos(), "{p}: {n}");
        }
    }

    /// A mesh that has normals keeps them.
    #[test]
    fn normals_a_file_gives_are_kept() {
        let mut m = generate::cube(1.0);
        let want = m.normals.clone();
        m.ensure_creased_normals(180.0);
        assert_eq!(m.normals, want);
    }
}
