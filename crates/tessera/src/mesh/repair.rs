//! Mesh repair: remove degenerate and duplicate triangles, orient every orientable component
//! consistently (flipping its minority of triangles), turn closed components outward (by the
//! sign of their enclosed volume), and optionally split non-manifold vertices and close holes.
//! Each step reports what it changed.
//!
//! Topology is judged on positions (welded ones with `weld`), attributes are kept per corner:
//! a vertex's normal, texture coordinates, colour and tangent travel with it, so a UV seam or
//! a hard edge survives a weld. Where the repaired surface's winding and a vertex's normal
//! disagree (a flipped face whose file normals pointed the old way), the normal is turned.

use super::Mesh;
use crate::math::Vec3;
use std::collections::HashMap;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RepairReport {
    pub vertices_merged: usize,
    pub degenerate_removed: usize,
    pub duplicates_removed: usize,
    /// Triangles flipped to make their component consistently oriented.
    pub flipped_for_consistency: usize,
    /// Triangles flipped because their closed component faced inward.
    pub flipped_outward: usize,
    /// Components that cannot be oriented (left as they were, e.g. a Möbius band).
    pub non_orientable_components: usize,
    /// Vertex copies made to give each fan of a non-manifold vertex its own vertex.
    pub vertices_split: usize,
    /// Positions no triangle used (any the file had, and those of removed triangles), dropped.
    pub unused_removed: usize,
    /// Vertex normals turned to agree with the repaired winding.
    pub normals_flipped: usize,
    /// Boundary loops closed ([`RepairOptions::fill_holes`]) and the triangles that took.
    pub holes_filled: usize,
    pub hole_triangles: usize,
    /// Boundary loops left open: longer than [`RepairOptions::max_hole_edges`].
    pub holes_left: usize,
}

/// What [`repair_with`] does besides removing degenerate and duplicate triangles and orienting.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RepairOptions {
    /// Merge vertices with exactly equal positions (−0 = +0) first.
    pub weld: bool,
    /// Give each extra fan of a non-manifold vertex its own copy of the vertex.
    pub split_nonmanifold: bool,
    /// Close boundary loops with triangles ([`super::holes`]).
    pub fill_holes: bool,
    /// Leave loops of more edges than this open (None: close every loop).
    pub max_hole_edges: Option<usize>,
}

/// A repaired mesh: the triangles with their attributes, and how its vertices share positions.
#[derive(Clone, Debug, Default)]
pub struct Repaired {
    /// Vertices carry the input's attributes; vertices of one position whose attributes
    /// differ (a seam) stay apart, so `mesh` renders as the input did.
    pub mesh: Mesh,
    /// For each vertex of `mesh`, the index of its position in `positions` (shared by the
    /// vertices a weld merged): OBJ writes these as separate position indices.
    pub position_of: Vec<u32>,
    pub positions: Vec<Vec3>,
    /// Each triangle's group (of the caller's `face_groups`; a filled hole's triangles take
    /// the group of a triangle on the hole's rim).
    pub face_groups: Vec<u32>,
    pub report: RepairReport,
}

/// Repairs a copy of `mesh`; with `weld`, exactly coincident vertices are merged first.
pub fn repair(mesh: &Mesh, weld: bool) -> (Mesh, RepairReport) {
    let r = repair_with(
        mesh,
        None,
        &RepairOptions {
            weld,
            ..Default::default()
        },
    );
    (r.mesh, r.report)
}

/// Gives every fan of a vertex after the first its own copy of the vertex (all attributes), so
/// that vertices where surfaces only touch (a bowtie's pinch) become manifold. Returns the
/// number of copies made.
pub fn split_nonmanifold_vertices(m: &mut Mesh) -> usize {
    use super::topology::Csr;
    let nv = m.positions.len();
    let mut inc = Vec::new();
    for (ti, t) in m.indices.iter().enumerate() {
        for &v in t {
            inc.push((v, ti as u32));
        }
    }
    let incident: Csr<u32> = Csr::new(nv, &inc);
    let mut copies = 0;
    for vert in 0..nv as u32 {
        let list: Vec<u32> = incident.of(vert).to_vec();
        if list.len() < 2 {
            continue;
        }
        let mut buf = Vec::new();
        let (labels, _) = super::topology::fans(vert, &list, &m.indices, &mut buf);
        let first_root = labels[0];
        let mut copy_of_root: HashMap<u32, u32> = HashMap::new();
        for (li, &t) in list.iter().enumerate() {
            let root = labels[li];
            if root == first_root {
                continue;
            }
            let c = *copy_of_root.entry(root).or_insert_with(|| {
                copies += 1;
                m.duplicate_vertex(vert)
            });
            for v in &mut m.indices[t as usize] {
                if *v == vert {
                    *v = c;
                }
            }
        }
    }
    copies
}

/// Repairs a copy of `mesh` as `options` say. `face_groups` (one entry per triangle: an
/// object, a material) is carried along with the triangles; None puts every triangle in group 0.
pub fn repair_with(mesh: &Mesh, face_groups: Option<&[u32]>, options: &RepairOptions) -> Repaired {
    let mut r = RepairReport::default();
    // The working corners: `topo` indexes positions (welded or not), `corners` the vertices
    // whose attributes each corner keeps; `work` gains the vertices that filled holes need.
    let (class, kept) = if options.weld {
        super::weld::position_classes(&mesh.positions, 0.0)
    } else {
        let n = mesh.positions.len() as u32;
        ((0..n).collect(), (0..n).collect())
    };
    r.vertices_merged = mesh.positions.len() - kept.len();
    let mut positions: Vec<Vec3> = kept.iter().map(|&i| mesh.positions[i as usize]).collect();
    let mut work = mesh.clone();
    let mut topo: Vec<[u32; 3]> = mesh
        .indices
        .iter()
        .map(|t| t.map(|i| class[i as usize]))
        .collect();
    let mut corners = mesh.indices.clone();
    let mut groups: Vec<u32> = match face_groups {
        Some(g) if g.len() == mesh.indices.len() => g.to_vec(),
        _ => vec![0; mesh.indices.len()],
    };

    // Degenerate and duplicate triangles.
    let mut seen = std::collections::HashSet::new();
    let mut keep = Vec::with_capacity(topo.len());
    for t in &topo {
        let degenerate = t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
        let mut k = *t;
        k.sort_unstable();
        if degenerate {
            r.degenerate_removed += 1;
            keep.push(false);
        } else if !seen.insert(k) {
            r.duplicates_removed += 1;
            keep.push(false);
        } else {
            keep.push(true);
        }
    }
    retain_by(&mut topo, &keep);
    retain_by(&mut corners, &keep);
    retain_by(&mut groups, &keep);

    if options.split_nonmanifold {
        let mut m = Mesh {
            positions,
            indices: topo,
            ..Default::default()
        };
        r.vertices_split = split_nonmanifold_vertices(&mut m);
        (positions, topo) = (m.positions, m.indices);
    }

    let o = orient(&mut topo, &mut corners, &positions);
    r.flipped_for_consistency = o.0;
    r.flipped_outward = o.1;
    r.non_orientable_components = o.2;
    if options.fill_holes {
        let f = super::holes::fill(
            &mut topo,
            &mut corners,
            &mut groups,
            &positions,
            &mut work,
            options.max_hole_edges.unwrap_or(usize::MAX),
        );
        r.holes_filled = f.filled;
        r.hole_triangles = f.triangles;
        r.holes_left = f.left;
        // Components the fill closed may face inward now that they have a volume.
        let o = orient(&mut topo, &mut corners, &positions);
        r.flipped_for_consistency += o.0;
        r.flipped_outward += o.1;
        r.non_orientable_components = o.2;
    }
    r.normals_flipped = turn_normals(&mut work, &topo, &corners, &positions);
    let (mesh, position_of, positions, unused) = assemble(&work, &topo, &corners, &positions);
    r.unused_removed = unused;
    Repaired {
        mesh,
        position_of,
        positions,
        face_groups: groups,
        report: r,
    }
}

fn retain_by<T>(v: &mut Vec<T>, keep: &[bool]) {
    let mut k = keep.iter();
    v.retain(|_| k.next().copied().unwrap_or(false));
}

/// A closed component whose volume is below this times its area^{3/2} has no inside to speak
/// of (a sphere's ratio is 1/(6√π) ≈ 0.094).
const FLAT_VOLUME: f64 = 1e-3;

/// Orients each component consistently and turns closed ones outward, flipping a triangle
/// in `topo` and `corners` alike. Returns the triangles flipped for consistency and outward,
/// and the components that cannot be oriented.
fn orient(
    topo: &mut [[u32; 3]],
    corners: &mut [[u32; 3]],
    positions: &[Vec3],
) -> (usize, usize, usize) {
    let (mut consistency, mut outward, mut non_orientable) = (0, 0, 0);
    // Over valence-2 edges, neighbours must traverse their edge in opposite directions;
    // flips propagate component by component.
    let f = topo.len();
    let (sides, runs) = super::topology::sorted_sides(topo);
    let nbrs = super::topology::flip_constraints(f, &sides, &runs);
    // Any shared edge links triangles into components; edges of valence ≠ 2 make them open.
    let mut open = vec![false; f];
    let mut pairs = Vec::new();
    for w in runs.windows(2) {
        let run = &sides[w[0] as usize..w[1] as usize];
        if run.len() != 2 {
            for s in run {
                open[s.2 as usize] = true;
            }
        }
        for p in run.windows(2) {
            pairs.push((p[0].2, p[1].2));
            pairs.push((p[1].2, p[0].2));
        }
    }
    let all_nbrs = super::topology::Csr::new(f, &pairs);
    let mut flip: Vec<Option<bool>> = vec![None; f];
    let mut visited = vec![false; f];
    let mut flip_triangle = |topo: &mut [[u32; 3]], t: usize| {
        topo[t].swap(1, 2);
        corners[t].swap(1, 2);
    };
    for start in 0..f {
        if visited[start] {
            continue;
        }
        // The component (by any shared edge).
        let mut comp = vec![start as u32];
        visited[start] = true;
        let mut i = 0;
        while i < comp.len() {
            for &o in all_nbrs.of(comp[i]) {
                if !visited[o as usize] {
                    visited[o as usize] = true;
                    comp.push(o);
                }
            }
            i += 1;
        }
        // 2-colouring by flips (valence-2 edges only; a component may split into several
        // pieces here when joined only through non-manifold edges).
        let mut ok = true;
        for &s in &comp {
            if flip[s as usize].is_some() {
                continue;
            }
            let (piece, piece_ok) = super::topology::propagate_flips(&nbrs, &mut flip, s);
            ok &= piece_ok;
            // Flip the minority of the piece.
            let flips = piece
                .iter()
                .filter(|&&t| flip[t as usize] == Some(true))
                .count();
            if flips * 2 > piece.len() {
                for &t in &piece {
                    flip[t as usize] = flip[t as usize].map(|x| !x);
                }
            }
        }
        if !ok {
            non_orientable += 1;
            for &t in &comp {
                flip[t as usize] = Some(false);
            }
            continue;
        }
        for &t in &comp {
            if flip[t as usize] == Some(true) {
                flip_triangle(topo, t as usize);
                consistency += 1;
            }
        }
        // Closed component: outward by the sign of its volume Σ p0·(p1 × p2) / 6, unless the
        // volume is negligible for its area (a closed sheet, such as a card whose rim a hole
        // fill closed: its inside and outside are the same).
        if comp.iter().all(|&t| !open[t as usize]) {
            let (mut vol, mut area) = (0.0f64, 0.0f64);
            for &t in &comp {
                let [a, b, c] = topo[t as usize].map(|i| positions[i as usize].as_dvec3());
                vol += a.dot(b.cross(c)) / 6.0;
                area += (b - a).cross(c - a).length() / 2.0;
            }
            if vol < -FLAT_VOLUME * area.powf(1.5) {
                for &t in &comp {
                    flip_triangle(topo, t as usize);
                }
                outward += comp.len();
            }
        }
    }
    (consistency, outward, non_orientable)
}

/// Turns each vertex normal that points against the triangles using it (their area-weighted
/// normal), with its tangent's handedness so that the bitangent stays. Returns how many turned.
fn turn_normals(
    work: &mut Mesh,
    topo: &[[u32; 3]],
    corners: &[[u32; 3]],
    positions: &[Vec3],
) -> usize {
    let Some(normals) = &mut work.normals else {
        return 0;
    };
    let mut acc = vec![Vec3::ZERO; normals.len()];
    for (t, c) in topo.iter().zip(corners) {
        let [a, b, d] = t.map(|i| positions[i as usize]);
        let n = (b - a).cross(d - a);
        for &v in c {
            acc[v as usize] += n;
        }
    }
    let mut turned = 0;
    for (v, (n, a)) in normals.iter_mut().zip(&acc).enumerate() {
        if n.dot(*a) < 0.0 {
            *n = -*n;
            if let Some(t) = &mut work.tangents {
                t[v].w = -t[v].w;
            }
            turned += 1;
        }
    }
    turned
}

/// The output mesh: one vertex per position and set of attribute values the corners use
/// (vertices that only a weld made equal merge), the used positions, each vertex's position
/// among them, and the count of positions no triangle uses.
fn assemble(
    work: &Mesh,
    topo: &[[u32; 3]],
    corners: &[[u32; 3]],
    positions: &[Vec3],
) -> (Mesh, Vec<u32>, Vec<Vec3>, usize) {
    let bits = |v: usize| -> Vec<u32> {
        let mut k = Vec::new();
        let mut put =
            |x: &[f32]| k.extend(x.iter().map(|&f| if f == 0.0 { 0 } else { f.to_bits() }));
        if let Some(n) = &work.normals {
            put(&n[v].to_array());
        }
        for set in &work.uvs {
            put(&set[v].to_array());
        }
        if let Some(c) = &work.colors {
            put(&c[v].to_array());
        }
        if let Some(t) = &work.tangents {
            put(&t[v].to_array());
        }
        k
    };
    let mut new_position = vec![u32::MAX; positions.len()];
    let mut used: Vec<Vec3> = Vec::new();
    let mut of_pair: HashMap<(u32, u32), u32> = HashMap::new();
    let mut of_values: HashMap<(u32, Vec<u32>), u32> = HashMap::new();
    let mut source: Vec<u32> = Vec::new();
    let mut position_of: Vec<u32> = Vec::new();
    let mut indices = Vec::with_capacity(topo.len());
    for (t, c) in topo.iter().zip(corners) {
        let mut tri = [0u32; 3];
        for k in 0..3 {
            let (p, v) = (t[k], c[k]);
            tri[k] = *of_pair.entry((p, v)).or_insert_with(|| {
                if new_position[p as usize] == u32::MAX {
                    new_position[p as usize] = used.len() as u32;
                    used.push(positions[p as usize]);
                }
                let np = new_position[p as usize];
                *of_values.entry((np, bits(v as usize))).or_insert_with(|| {
                    source.push(v);
                    position_of.push(np);
                    source.len() as u32 - 1
                })
            });
        }
        indices.push(tri);
    }
    fn pick<T: Copy>(v: &[T], source: &[u32]) -> Vec<T> {
        source.iter().map(|&i| v[i as usize]).collect()
    }
    let mesh = Mesh {
        name: work.name.clone(),
        positions: position_of.iter().map(|&p| used[p as usize]).collect(),
        normals: work.normals.as_ref().map(|n| pick(n, &source)),
        uvs: work.uvs.iter().map(|set| pick(set, &source)).collect(),
        colors: work.colors.as_ref().map(|c| pick(c, &source)),
        tangents: work.tangents.as_ref().map(|t| pick(t, &source)),
        indices,
    };
    let unused = positions.len() - used.len();
    (mesh, position_of, used, unused)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{generate, topology};

    #[test]
    fn flipped_faces_are_restored_and_closed_meshes_face_out() {
        let (mut m, _) = crate::mesh::weld::weld_positions(&generate::uv_sphere(1.0, 16, 8), 0.0);
        // Flip a few faces, and turn everything inside out for good measure.
        for t in [0usize, 5, 17, 40] {
            m.indices[t].swap(1, 2);
        }
        let inside_out: Vec<[u32; 3]> = m.indices.iter().map(|t| [t[0], t[2], t[1]]).collect();
        for mesh in [
            m.clone(),
            Mesh {
                indices: inside_out,
                ..m.clone()
            },
        ] {
            assert!(!topology::report(&mesh, false).is_consistently_oriented);
            let (fixed, rep) = repair(&mesh, false);
            let t = topology::report(&fixed, false);
            assert!(t.is_consistently_oriented && t.is_manifold, "{rep:?}");
            // Outward: positive volume.
            let vol: f32 = fixed
                .indices
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|i| fixed.positions[i as usize]);
                    a.dot(b.cross(c))
                })
                .sum();
            assert!(vol > 0.0);
        }
    }

    #[test]
    fn bowtie_vertex_is_split() {
        use crate::math::Vec3;
        let bow = Mesh {
            positions: vec![
                Vec3::ZERO,
                Vec3::X,
                Vec3::new(1.0, 1.0, 0.0),
                -Vec3::X,
                Vec3::new(-1.0, -1.0, 0.0),
            ],
            indices: vec![[0, 1, 2], [0, 3, 4]],
            ..Default::default()
        };
        assert_eq!(topology::report(&bow, false).nonmanifold_vertices, 1);
        let fixed = repair_with(
            &bow,
            None,
            &RepairOptions {
                split_nonmanifold: true,
                ..Default::default()
            },
        );
        let (fixed, r) = (fixed.mesh, fixed.report);
        assert_eq!(r.vertices_split, 1);
        let t = topology::report(&fixed, false);
        assert_eq!((t.nonmanifold_vertices, t.vertices), (0, 6));
        assert!(t.is_manifold_with_boundary);
    }

    #[test]
    fn degenerate_and_duplicates_are_removed() {
        let mut m = generate::cube(1.0);
        m.indices.push(m.indices[0]);
        m.indices.push([0, 0, 1]);
        let (fixed, r) = repair(&m, true);
        assert_eq!(
            (
                r.degenerate_removed,
                r.duplicates_removed,
                r.vertices_merged
            ),
            (1, 1, 16)
        );
        assert_eq!(fixed.indices.len(), 12);
    }

    #[test]
    fn attributes_survive_a_weld_and_normals_follow_the_winding() {
        let cube = generate::cube(1.0);
        let options = RepairOptions {
            weld: true,
            ..Default::default()
        };
        // Welded for topology, the 24 vertices stay apart (their normals differ), but share
        // 8 positions; texture coordinates come through unchanged.
        let r = repair_with(&cube, None, &options);
        assert_eq!((r.mesh.positions.len(), r.positions.len()), (24, 8));
        assert_eq!(r.report.vertices_merged, 16);
        assert_eq!(r.mesh.uvs.len(), 1);
        assert!(topology::report(&r.mesh, true).is_watertight);
        for (v, &p) in r.position_of.iter().enumerate() {
            assert_eq!(r.mesh.positions[v], r.positions[p as usize]);
        }
        // Normals pointing in while the winding faces out are turned; an inside-out winding
        // with outward normals is turned itself, the normals left.
        let mut inward = cube.clone();
        for n in inward.normals.as_mut().unwrap() {
            *n = -*n;
        }
        let r = repair_with(&inward, None, &options);
        assert_eq!(
            (r.report.normals_flipped, r.report.flipped_outward),
            (24, 0)
        );
        let mut inside_out = cube.clone();
        for t in &mut inside_out.indices {
            t.swap(1, 2);
        }
        let groups: Vec<u32> = (0..12).map(|t| t / 2).collect();
        let r = repair_with(&inside_out, Some(&groups), &options);
        assert_eq!(
            (r.report.normals_flipped, r.report.flipped_outward),
            (0, 12)
        );
        assert_eq!(r.face_groups, groups);
        for (t, g) in r.mesh.indices.iter().zip(&r.face_groups) {
            let [a, b, c] = t.map(|i| r.mesh.positions[i as usize]);
            let n = r.mesh.normals.as_ref().unwrap()[t[0] as usize];
            assert!((b - a).cross(c - a).dot(n) > 0.0, "group {g}");
        }
    }
}
