use super::*;
use crate::math::Vec3;
use crate::mesh::generate;
use std::collections::HashMap;

fn mesh(positions: Vec<Vec3>, indices: Vec<[u32; 3]>) -> Mesh {
    Mesh {
        positions,
        indices,
        ..Default::default()
    }
}

fn tetrahedron() -> Mesh {
    mesh(
        vec![Vec3::new(0.0, 0.0, 0.0), Vec3::X, Vec3::Y, Vec3::Z],
        vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    )
}

#[test]
fn tetrahedron_is_a_sphere() {
    let r = report(&tetrahedron(), false);
    assert_eq!(
        (
            r.vertices,
            r.edges,
            r.faces,
            r.euler_characteristic,
            r.genus
        ),
        (4, 6, 4, 2, Some(0))
    );
    assert!(r.is_manifold && r.is_watertight && r.is_consistently_oriented && r.is_orientable);
    assert_eq!(r.boundary_loops, Some(0));
}

#[test]
fn welded_cube_and_torus() {
    let r = report(&generate::cube(1.0), true);
    assert_eq!(
        (r.vertices, r.edges, r.faces, r.genus),
        (8, 18, 12, Some(0))
    );
    assert!(r.is_manifold && r.is_consistently_oriented);
    // Unwelded, the cube is six separate squares with boundaries.
    let u = report(&generate::cube(1.0), false);
    assert_eq!(
        (u.components, u.boundary_loops, u.is_watertight),
        (6, Some(6), false)
    );
    let t = report(&generate::torus(1.0, 0.3, 24, 12), true);
    assert_eq!((t.euler_characteristic, t.genus), (0, Some(1)));
    assert!(t.is_manifold);
}

/// The boundary surface of a set of unit voxels: a quad (two triangles, outward) for every
/// voxel face with no voxel behind it, vertices shared on the integer grid.
fn voxel_surface(voxels: &[(i32, i32, i32)]) -> Mesh {
    let set: std::collections::HashSet<_> = voxels.iter().copied().collect();
    let mut ids: HashMap<(i32, i32, i32), u32> = HashMap::new();
    let mut m = Mesh::default();
    let mut id = |p: (i32, i32, i32), m: &mut Mesh| {
        *ids.entry(p).or_insert_with(|| {
            m.positions
                .push(Vec3::new(p.0 as f32, p.1 as f32, p.2 as f32));
            m.positions.len() as u32 - 1
        })
    };
    for &(x, y, z) in voxels {
        // (neighbour offset, the face's four corners counter-clockwise seen from outside)
        type Cell = (i32, i32, i32);
        let faces: [(Cell, [Cell; 4]); 6] = [
            ((1, 0, 0), [(1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1)]),
            ((-1, 0, 0), [(0, 0, 0), (0, 0, 1), (0, 1, 1), (0, 1, 0)]),
            ((0, 1, 0), [(0, 1, 0), (0, 1, 1), (1, 1, 1), (1, 1, 0)]),
            ((0, -1, 0), [(0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)]),
            ((0, 0, 1), [(0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]),
            ((0, 0, -1), [(0, 0, 0), (0, 1, 0), (1, 1, 0), (1, 0, 0)]),
        ];
        for (d, corners) in faces {
            if set.contains(&(x + d.0, y + d.1, z + d.2)) {
                continue;
            }
            let c = corners.map(|(a, b, c)| id((x + a, y + b, z + c), &mut m));
            m.indices.push([c[0], c[1], c[2]]);
            m.indices.push([c[0], c[2], c[3]]);
        }
    }
    m
}

#[test]
fn genus_two_surface() {
    // A 3 × 5 × 1 slab of voxels with two holes: a double torus.
    let voxels: Vec<(i32, i32, i32)> = (0..3)
        .flat_map(|x| (0..5).map(move |y| (x, y, 0)))
        .filter(|&(x, y, _)| !(x == 1 && (y == 1 || y == 3)))
        .collect();
    let r = report(&voxel_surface(&voxels), false);
    assert!(r.is_manifold && r.is_consistently_oriented, "{r:?}");
    assert_eq!((r.euler_characteristic, r.genus), (-2, Some(2)));
    // One hole: a torus; a solid block: a sphere.
    let one: Vec<_> = voxels.iter().copied().chain([(1, 3, 0)]).collect();
    assert_eq!(report(&voxel_surface(&one), false).genus, Some(1));
    let solid: Vec<_> = (0..3)
        .flat_map(|x| (0..5).map(move |y| (x, y, 0)))
        .collect();
    assert_eq!(report(&voxel_surface(&solid), false).genus, Some(0));
}

#[test]
fn mobius_band_is_not_orientable() {
    // The generator's band: a strip of quads whose ends are joined with a half twist.
    let r = report(&generate::mobius(1.0, 0.6, 12), false);
    assert!(!r.is_orientable && !r.is_consistently_oriented);
    assert!(r.is_manifold_with_boundary && !r.is_watertight);
    assert_eq!(
        r.boundary_loops,
        Some(1),
        "a Möbius band has one boundary curve"
    );
    assert_eq!(r.genus, None);
    assert_eq!(r.euler_characteristic, 0);
}

#[test]
fn bowtie_and_fin_are_non_manifold() {
    // Two triangles sharing only a vertex.
    let bow = mesh(
        vec![
            Vec3::ZERO,
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::new(-1.0, -1.0, 0.0),
        ],
        vec![[0, 1, 2], [0, 3, 4]],
    );
    let r = report(&bow, false);
    assert_eq!(
        (r.nonmanifold_vertices, r.nonmanifold_edges, r.components),
        (1, 0, 2)
    );
    assert!(!r.is_manifold_with_boundary && r.boundary_loops.is_none());
    // Three triangles on one edge.
    let fin = mesh(
        vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec3::Z,
            Vec3::new(0.0, -1.0, 0.0),
        ],
        vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
    );
    let r = report(&fin, false);
    assert_eq!((r.nonmanifold_edges, r.nonmanifold_vertices), (1, 2));
    assert!(!r.is_manifold_with_boundary && !r.is_watertight);
}

#[test]
fn flipped_face_and_open_cylinder() {
    let mut t = tetrahedron();
    t.indices[3] = [1, 3, 2];
    let r = report(&t, false);
    assert!(!r.is_consistently_oriented && r.is_orientable && r.is_manifold);
    // An open cylinder: 2 boundary loops, χ = 0, genus 0.
    let r = report(&generate::cylinder(1.0, 1.0, 16, false), false);
    assert_eq!(
        (r.boundary_loops, r.euler_characteristic, r.genus),
        (Some(2), 0, Some(0))
    );
    assert!(r.is_manifold_with_boundary && r.is_consistently_oriented);
}

#[test]
fn degenerate_zero_area_and_duplicates_are_counted() {
    let m = mesh(
        vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(2.0, 0.0, 0.0)],
        vec![[0, 1, 2], [0, 0, 1], [0, 1, 3], [2, 0, 1]],
    );
    let r = report(&m, false);
    assert_eq!(
        (
            r.degenerate_faces,
            r.zero_area_faces,
            r.duplicate_faces,
            r.faces
        ),
        (1, 1, 1, 3)
    );
    let j = serde_json::to_value(r).unwrap();
    assert!(j["degenerate_faces"] == 1 && j["genus"].is_null(), "{j}");
}

#[test]
fn the_report_agrees_with_the_plain_one_on_random_meshes() {
    let mut r = crate::test_rng::Rng(0x2545_F491_4F6C_DD1D);
    let mut cases = 0;
    // Random triangles over a few vertices: fins, bowties, duplicates, degenerate
    // triangles and mixed orientations, with some positions repeated for welding.
    for _ in 0..400 {
        let nv = 4 + r.below(30);
        let positions: Vec<Vec3> = (0..nv)
            .map(|_| Vec3::new(r.below(4) as f32, r.below(4) as f32, r.below(3) as f32))
            .collect();
        let nt = 1 + r.below(60);
        let indices = (0..nt)
            .map(|_| [r.below(nv), r.below(nv), r.below(nv)])
            .collect();
        let m = mesh(positions, indices);
        for weld in [false, true] {
            assert_eq!(
                report(&m, weld),
                reference::report(&m, weld),
                "{m:?} {weld}"
            );
            cases += 1;
        }
    }
    // Closed and open surfaces with faces removed, flipped and repeated.
    for base in [
        generate::torus(1.0, 0.3, 12, 8),
        generate::uv_sphere(1.0, 10, 6),
        generate::cube(1.0),
    ] {
        for _ in 0..60 {
            let mut m = base.clone();
            let n = m.indices.len() as u32;
            for _ in 0..r.below(4) {
                m.indices
                    .swap_remove(r.below(m.indices.len() as u32) as usize);
            }
            for _ in 0..r.below(4) {
                let k = r.below(m.indices.len() as u32) as usize;
                m.indices[k].swap(0, 1);
            }
            if r.below(3) == 0 {
                let k = r.below(n.min(m.indices.len() as u32)) as usize;
                let t = m.indices[k];
                m.indices.push([t[1], t[2], t[0]]);
            }
            for weld in [false, true] {
                assert_eq!(report(&m, weld), reference::report(&m, weld), "{weld}");
                cases += 1;
            }
        }
    }
    assert_eq!(cases, 800 + 360);
}
