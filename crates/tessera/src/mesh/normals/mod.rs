//! Vertex normals for meshes whose file has none, smoothed across gentle edges and kept hard
//! across creases (as Blender's auto-smooth and three.js's `toCreasedNormals` do).
//!
//! The normal at a corner of triangle f is the sum of the plane normals of the triangles
//! around the corner's position whose planes are within the crease angle θ of f's
//! (n_f · n_g ≥ cos θ), each weighted by its angle at that position (Thürmer and Wüthrich:
//! a quad gives the same normal however it was cut into triangles), normalised. Triangles
//! around a *position* count, not around a vertex index, so files that repeat a position for
//! each face (STL) or at a texture seam still shade smoothly across it. Where the corners of
//! one vertex end up with different normals (a crease passes through it), the vertex is
//! split, its other attributes copied. θ = 180° smooths everything; θ = 0 gives each plane
//! its own normal (faceted).
//!
//! Most positions of a real mesh have no crease through them, and there every corner's normal
//! is the same angle-weighted sum of all the planes around it. So the sum over all planes is
//! made for every position first (each thread passing once over the triangles for its own
//! range of positions, no lists of neighbours), and a
//! position is *easy* when every plane around it is within θ/2 − δ of that sum's direction:
//! then any two of them are within θ − 2δ of each other (the triangle inequality on the
//! sphere), every plane passes every other's test, and the rule above gives each corner the
//! sum. Only the other positions (a crease, a cone tip, a degenerate fan) gather their
//! triangles and group their planes. δ = 10⁻³ rad keeps the test clear of rounding; below a
//! crease angle of 2° every position takes the full rule.

mod faces;

use super::Mesh;
use crate::math::Vec3;
use faces::{faces, Face};
use rayon::prelude::*;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};

/// The default crease angle, in degrees: edges whose faces meet at more than this stay hard.
pub const DEFAULT_CREASE_ANGLE_DEG: f32 = 30.0;

impl Mesh {
    /// Fills in normals, smoothed within `crease_angle_deg` (see the module), when the mesh has
    /// none; a mesh that has normals is left as it is.
    pub fn ensure_creased_normals(&mut self, crease_angle_deg: f32) {
        if self.normals.is_some() {
            return;
        }
        let theta = crease_angle_deg.clamp(0.0, 180.0).to_radians();
        let mut sums = PlaneSums::new(self, theta);
        // An easy position's vertices all take its sum. Positions are named by their first
        // vertex, so the sums are already the normals of those vertices, and each other
        // vertex copies its first's.
        let mut normals = std::mem::take(&mut sums.smooth);
        if let Some(ids) = &sums.same.0 {
            for (v, &p) in ids.iter().enumerate() {
                if p as usize != v {
                    normals[v] = normals[p as usize];
                }
            }
        }
        if !sums.hard.is_empty() {
            let corners = hard_corner_normals(self, &sums, theta.cos());
            self.split_by_corner_normals(&mut normals, &corners);
        }
        self.normals = Some(normals);
    }

    /// Gives each vertex of a hard position the normal of its corners (`corners`: triangle,
    /// corner and normal, the corners of one position together and in triangle order),
    /// splitting a vertex whose corners have different normals into one vertex per normal
    /// (other attributes copied).
    fn split_by_corner_normals(&mut self, normals: &mut Vec<Vec3>, corners: &[(u32, u8, Vec3)]) {
        let n = self.positions.len();
        let bits = |v: Vec3| v.to_array().map(f32::to_bits);
        let mut first: HashMap<u32, [u32; 3]> = HashMap::new();
        let mut extra: HashMap<(u32, [u32; 3]), u32> = HashMap::new();
        let mut copies: Vec<u32> = Vec::new();
        for &(t, k, nc) in corners {
            let v = &mut self.indices[t as usize][k as usize];
            match first.get(v) {
                None => {
                    first.insert(*v, bits(nc));
                    normals[*v as usize] = nc;
                }
                Some(&b) if b == bits(nc) => {}
                Some(_) => {
                    let next = (n + copies.len()) as u32;
                    let id = *extra.entry((*v, bits(nc))).or_insert_with(|| {
                        copies.push(*v);
                        normals.push(nc);
                        next
                    });
                    *v = id;
                }
            }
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
    }
}

/// The angle-weighted sum of all the planes around each position, and which positions are
/// not easy (see the module).
struct PlaneSums {
    faces: Vec<Face>,
    /// Vertices with the same position (−0 and +0 alike) share one id.
    same: Ids,
    /// Each position's normalised sum (+Z where the sum is zero).
    smooth: Vec<Vec3>,
    /// The positions that are not easy, in increasing order.
    hard: Vec<u32>,
}

impl PlaneSums {
    fn new(m: &Mesh, theta: f32) -> PlaneSums {
        // The planes and the position ids do not depend on each other: side by side (the
        // ids' radix sort is serial, the planes are not).
        let (faces, same) = rayon::join(|| faces(m), || Ids(position_ids(&m.positions)));
        let positions = m.positions.len();
        let acc = corner_sums(m, &faces, &same, positions);
        // A position is hard when its corners' sum is zero, it has more corners than
        // MAX_PLANES, or a plane around it is farther than θ/2 − δ from the sum's direction.
        // A position whose sum is zero (+Z stands in for its direction) is hard already when
        // a corner is there, so the corners' test below need not know it.
        let (smooth, hard): (Vec<Vec3>, Vec<AtomicBool>) = acc
            .par_iter()
            .map(|a| {
                let dir = a.sum.try_normalize();
                let hard = (dir.is_none() && a.corners > 0) || a.corners as usize > MAX_PLANES;
                (dir.unwrap_or(Vec3::Z), AtomicBool::new(hard))
            })
            .unzip();
        drop(acc);
        let easy_test = (theta >= EASY_MIN_CREASE).then(|| (0.5 * theta - EASY_MARGIN).cos());
        m.indices.par_iter().zip(&faces).for_each(|(t, f)| {
            for &v in t {
                let p = same.of(v);
                let within = match easy_test {
                    Some(cos_half) => f.unit == Vec3::ZERO || f.unit.dot(smooth[p]) >= cos_half,
                    None => false,
                };
                if !within {
                    hard[p].store(true, Ordering::Relaxed);
                }
            }
        });
        let hard = (0..positions as u32)
            .filter(|&p| hard[p as usize].load(Ordering::Relaxed))
            .collect();
        PlaneSums {
            faces,
            same,
            smooth,
            hard,
        }
    }
}

/// A position's sum of its corners' angle-weighted planes, and how many corners it has.
#[derive(Clone, Copy, Default)]
struct CornerSum {
    sum: Vec3,
    corners: u32,
}

/// Each position's [`CornerSum`], every position's corners added in triangle order, so the
/// sums are the same numbers for any thread count: the positions are split into ranges, one
/// a thread, and each range's thread reads all the triangles and adds the corners at its own
/// positions.
fn corner_sums(m: &Mesh, faces: &[Face], same: &Ids, positions: usize) -> Vec<CornerSum> {
    let mut acc = vec![CornerSum::default(); positions];
    // More ranges than threads would only read the triangles more often.
    let parts = rayon::current_num_threads().clamp(1, MAX_SUM_PARTS);
    let span = positions.div_ceil(parts).max(1);
    acc.par_chunks_mut(span).enumerate().for_each(|(j, own)| {
        let lo = j * span;
        match &same.0 {
            Some(ids) => add_corners(m, faces, own, lo, |v| ids[v as usize] as usize),
            None => add_corners(m, faces, own, lo, |v| v as usize),
        }
    });
    acc
}

/// Adds the corners at positions lo.. to `own` (see [`corner_sums`]); `of` gives a vertex's
/// position (generic, so that each kind of id gets a loop of its own).
#[inline]
fn add_corners(
    m: &Mesh,
    faces: &[Face],
    own: &mut [CornerSum],
    lo: usize,
    of: impl Fn(u32) -> usize,
) {
    for (t, f) in m.indices.iter().zip(faces) {
        for (k, &v) in t.iter().enumerate() {
            if let Some(a) = own.get_mut(of(v).wrapping_sub(lo)) {
                a.sum += f.unit * f.angles[k];
                a.corners += 1;
            }
        }
    }
}

/// The id of each vertex's position (see [`position_ids`]).
struct Ids(Option<Vec<u32>>);

impl Ids {
    #[inline(always)]
    fn of(&self, v: u32) -> usize {
        self.0.as_ref().map_or(v, |s| s[v as usize]) as usize
    }
}

/// The id of each vertex's position: the first vertex with its position
/// ([`super::weld::position_leads`]), or, where no position repeats, the vertex index itself
/// (`None`).
fn position_ids(positions: &[Vec3]) -> Option<Vec<u32>> {
    let (lead, repeats) = super::weld::position_leads(positions);
    repeats.then_some(lead)
}

/// The creased normal at each corner of the hard positions, as (triangle, corner, normal), the
/// corners of one position together and in triangle order.
fn hard_corner_normals(m: &Mesh, sums: &PlaneSums, cos_crease: f32) -> Vec<(u32, u8, Vec3)> {
    let PlaneSums {
        faces, same, hard, ..
    } = sums;
    // Which positions are hard, a bit each (a mesh's worth fits a cache where a slot per
    // position would not); a hit's slot is its place in the sorted `hard`.
    let mut is_hard = vec![0u64; m.positions.len().div_ceil(64)];
    for &p in hard {
        is_hard[p as usize / 64] |= 1 << (p % 64);
    }
    // The same a bit per vertex, so that the pass over the corners below reads one bit a
    // corner rather than its position id first.
    let vertices = m.positions.len();
    let vertex_hard: Vec<u64> = (0..vertices.div_ceil(64))
        .into_par_iter()
        .map(|w| {
            (0..64.min(vertices - 64 * w)).fold(0u64, |bits, j| {
                let p = same.of((64 * w + j) as u32);
                bits | (is_hard[p / 64] >> (p % 64) & 1) << j
            })
        })
        .collect();
    // The corners at hard positions, in triangle order: (triangle, corner, position's slot).
    let at_hard: Vec<(u32, u8, u32)> = m
        .indices
        .par_chunks(1 << 12)
        .enumerate()
        .map(|(c, tris)| {
            let mut found = Vec::new();
            for (i, tri) in tris.iter().enumerate() {
                for (k, &v) in tri.iter().enumerate() {
                    if vertex_hard[v as usize / 64] >> (v % 64) & 1 != 0 {
                        let p = same.of(v);
                        let slot = hard.partition_point(|&h| (h as usize) < p) as u32;
                        found.push((((c << 12) + i) as u32, k as u8, slot));
                    }
                }
            }
            found
        })
        .collect::<Vec<_>>()
        .concat();
    // Triangles around each hard position, in index order (compressed rows).
    let mut start = vec![0u32; hard.len() + 1];
    for &(_, _, s) in &at_hard {
        start[s as usize + 1] += 1;
    }
    for i in 0..hard.len() {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    // Each entry: a triangle and which of its corners is at the position.
    let mut around = vec![(0u32, 0u8); at_hard.len()];
    for &(t, k, s) in &at_hard {
        around[fill[s as usize] as usize] = (t, k);
        fill[s as usize] += 1;
    }
    drop(at_hard);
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
    let positions = hard.len();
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
    let unit = |g: u32| faces[g as usize].unit;
    let bits = |g: u32| unit(g).to_array().map(f32::to_bits);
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
                    groups.push((unit(g), Vec3::ZERO));
                }
                let last = groups.len() - 1;
                groups[last].1 += unit(g) * faces[g as usize].angles[k as usize];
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
    around
        .iter()
        .zip(&out)
        .map(|(&(f, k), &n)| (f, k, n))
        .collect()
}

/// Most position ranges the corner sums are split into (each range's thread reads every
/// triangle).
const MAX_SUM_PARTS: usize = 4;

/// Distinct planes around one position past which its corners keep their own plane's normal.
const MAX_PLANES: usize = 512;

/// δ of the easy-position test (radians; see the module).
const EASY_MARGIN: f32 = 1e-3;

/// Below this crease angle (2°, in radians) every position takes the full rule.
const EASY_MIN_CREASE: f32 = 0.034_906_6;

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

    /// The rule of the module evaluated corner by corner in f64, by brute force over the
    /// triangles at the corner's position (no easy/hard split, no grouping).
    fn reference_corner_normal(m: &Mesh, t: usize, k: usize, cos_crease: f64) -> [f64; 3] {
        let p64 = |i: u32| m.positions[i as usize].to_array().map(f64::from);
        let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let cross = |a: [f64; 3], b: [f64; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let unit = |a: [f64; 3]| {
            let l = dot(a, a).sqrt();
            if l > 0.0 {
                a.map(|x| x / l)
            } else {
                [0.0; 3]
            }
        };
        let plane =
            |g: &[u32; 3]| unit(cross(sub(p64(g[1]), p64(g[0])), sub(p64(g[2]), p64(g[0]))));
        let here = m.positions[m.indices[t][k] as usize];
        let nf = plane(&m.indices[t]);
        let mut sum = [0.0; 3];
        for g in &m.indices {
            for j in 0..3 {
                if m.positions[g[j] as usize] != here {
                    continue;
                }
                let ng = plane(g);
                if nf != [0.0; 3] && dot(nf, ng) < cos_crease {
                    continue;
                }
                let (u, v) = (
                    sub(p64(g[(j + 1) % 3]), p64(g[j])),
                    sub(p64(g[(j + 2) % 3]), p64(g[j])),
                );
                let angle = dot(cross(u, v), cross(u, v)).sqrt().atan2(dot(u, v));
                for c in 0..3 {
                    sum[c] += angle * ng[c];
                }
            }
        }
        unit(sum)
    }

    /// Meshes with creases, cone tips, seams and smooth stretches, unwelded and welded: every
    /// corner's normal agrees with the brute-force evaluation of the rule within 2·10⁻⁶.
    #[test]
    fn every_corner_follows_the_rule() {
        let mut bumpy = generate::uv_sphere(1.0, 24, 12);
        for (i, p) in bumpy.positions.iter_mut().enumerate() {
            *p *= 1.0 + 0.2 * ((i * 7919) % 13) as f32 / 13.0;
        }
        let meshes = [
            unwelded(&generate::cube(1.0)),
            unwelded(&generate::cylinder(1.0, 2.0, 16, true)),
            generate::cylinder(1.0, 2.0, 16, true),
            unwelded(&bumpy),
            bumpy,
            generate::torus(1.0, 0.3, 12, 6),
        ];
        for deg in [10.0f32, 30.0, 60.0, 120.0, 180.0] {
            for base in &meshes {
                let mut m = base.clone();
                m.normals = None;
                let before = m.clone();
                m.ensure_creased_normals(deg);
                let n = m.normals.as_ref().unwrap();
                let cos = f64::from(deg.to_radians()).cos();
                for (t, tri) in m.indices.iter().enumerate() {
                    for (k, &v) in tri.iter().enumerate() {
                        assert_eq!(
                            m.positions[v as usize],
                            before.positions[before.indices[t][k] as usize]
                        );
                        let want = reference_corner_normal(&before, t, k, cos);
                        let got = n[v as usize].to_array().map(f64::from);
                        let err = (0..3).map(|c| (got[c] - want[c]).abs()).fold(0.0, f64::max);
                        assert!(
                            err < 2e-6,
                            "{deg}°, triangle {t} corner {k}: {got:?} vs {want:?}"
                        );
                    }
                }
            }
        }
    }

    /// The corner sums are split among the threads by position: the normals are the same
    /// bits with one thread, two or three, on meshes whose positions repeat and do not.
    #[test]
    fn the_normals_do_not_depend_on_the_thread_count() {
        let mut bumpy = generate::uv_sphere(1.0, 40, 20);
        for (i, p) in bumpy.positions.iter_mut().enumerate() {
            *p *= 1.0 + 0.3 * ((i * 7919) % 13) as f32 / 13.0;
        }
        for base in [unwelded(&bumpy), bumpy] {
            let with = |threads: usize| {
                let mut m = base.clone();
                m.normals = None;
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                pool.install(|| m.ensure_creased_normals(30.0));
                let bits = |v: &Vec3| v.to_array().map(f32::to_bits);
                (
                    m.indices,
                    m.normals.unwrap().iter().map(bits).collect::<Vec<_>>(),
                )
            };
            let one = with(1);
            assert_eq!(with(2), one);
            assert_eq!(with(3), one);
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
