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

/// Whether the report of `m` (welded or not) takes the closed-manifold path.
fn quick(m: &Mesh, weld: bool) -> bool {
    let class = weld.then(|| crate::mesh::weld::position_classes(&m.positions, 0.0).0);
    let tris: Vec<[u32; 3]> = m
        .indices
        .iter()
        .map(|t| t.map(|i| class.as_ref().map_or(i, |c| c[i as usize])))
        .filter(|v| v[0] != v[1] && v[1] != v[2] && v[0] != v[2])
        .collect();
    closed::closed_manifold(&tris, m.positions.len()).is_some()
}

/// A cone of `n` sides (its apex has n corners) closed by a fan cap, vertices from `base`:
/// the apex, the cap's centre, then the rim.
fn cone(n: u32, base: u32) -> Vec<[u32; 3]> {
    let rim = |k: u32| base + 2 + k % n;
    (0..n)
        .flat_map(|k| [[base, rim(k + 1), rim(k)], [base + 1, rim(k), rim(k + 1)]])
        .collect()
}

fn cone_positions(n: u32, up: f32) -> Vec<Vec3> {
    let mut p = vec![Vec3::new(0.0, up, 0.0), Vec3::ZERO];
    p.extend((0..n).map(|k| {
        let a = k as f32 / n as f32 * std::f32::consts::TAU;
        Vec3::new(a.cos(), 0.0, a.sin())
    }));
    p
}

#[test]
fn the_closed_manifold_path_takes_exactly_the_closed_manifolds() {
    let shift = |m: &Mesh, by: Vec3| -> Mesh {
        let mut s = m.clone();
        s.positions.iter_mut().for_each(|p| *p += by);
        s
    };
    let join = |a: &Mesh, b: &Mesh| -> Mesh {
        let mut m = a.clone();
        let n = m.positions.len() as u32;
        m.positions.extend(&b.positions);
        m.indices.extend(b.indices.iter().map(|t| t.map(|i| i + n)));
        m
    };
    let tet = tetrahedron();
    let torus = generate::torus(1.0, 0.3, 24, 12);
    let big_cone = mesh(cone_positions(40, 1.0), cone(40, 0));
    let pillow = mesh(
        vec![Vec3::ZERO, Vec3::X, Vec3::Y],
        vec![[0, 1, 2], [0, 2, 1]],
    );
    // Two cones with one apex: 80 corners in two fans.
    let mut pinched = big_cone.clone();
    pinched
        .positions
        .extend(cone_positions(40, -1.0).into_iter().skip(1));
    pinched.indices.extend(
        cone(40, 41)
            .into_iter()
            .map(|t| t.map(|i| if i == 41 { 0 } else { i - 1 })),
    );
    let mut open = tet.clone();
    open.indices.pop();
    let mut flipped = tet.clone();
    flipped.indices[1].swap(0, 1);
    let mut twice = tet.clone();
    twice.indices.push(tet.indices[2]);
    let mut fin = tet.clone();
    fin.positions.push(Vec3::new(1.0, 1.0, 1.0));
    fin.indices.push([0, 1, 4]);
    let tets_at_a_vertex = {
        let mut m = join(&tet, &shift(&tet, Vec3::new(-1.0, -1.0, -1.0)));
        m.indices.iter_mut().flatten().for_each(|i| {
            if *i == 4 + 1 {
                *i = 0; // the second tetrahedron's vertex 1 is the first's vertex 0
            }
        });
        m
    };
    let voxels: Vec<(i32, i32, i32)> = (0..3)
        .flat_map(|x| (0..5).map(move |y| (x, y, 0)))
        .filter(|&(x, y, _)| !(x == 1 && (y == 1 || y == 3)))
        .collect();
    let cases: [(&str, Mesh, bool, bool); 13] = [
        ("tetrahedron", tet.clone(), false, true),
        ("welded cube", generate::cube(1.0), true, true),
        ("welded torus", torus.clone(), true, true),
        (
            "two tori",
            join(&torus, &shift(&torus, Vec3::X * 5.0)),
            true,
            true,
        ),
        ("double torus", voxel_surface(&voxels), false, true),
        ("cone of 40", big_cone.clone(), false, true),
        (
            "pillow and tetrahedron",
            join(&pillow, &shift(&tet, Vec3::Z * 3.0)),
            false,
            true,
        ),
        ("pinched cones", pinched, false, false),
        ("open tetrahedron", open, false, false),
        ("flipped face", flipped, false, false),
        ("a face twice", twice, false, false),
        ("fin", fin, false, false),
        ("tetrahedra at a vertex", tets_at_a_vertex, false, false),
    ];
    for (name, m, weld, closed) in cases {
        assert_eq!(quick(&m, weld), closed, "{name}");
        let r = report(&m, weld);
        assert_eq!(r, reference::report(&m, weld), "{name}");
        assert_eq!(
            r.is_manifold && r.is_consistently_oriented,
            closed,
            "{name}: {r:?}"
        );
    }
    let p = report(&join(&pillow, &shift(&tet, Vec3::Z * 3.0)), false);
    assert_eq!((p.duplicate_faces, p.components, p.genus), (1, 2, Some(0)));
    let t = report(&join(&torus, &shift(&torus, Vec3::X * 5.0)), true);
    assert_eq!(
        (t.components, t.euler_characteristic, t.genus),
        (2, 0, Some(2))
    );
}
