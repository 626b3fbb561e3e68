use super::*;
use crate::accel::tests::{brute_closest, Rng};
use crate::mesh::generate;

fn soup(n: usize, seed: u64) -> Vec<[Vec3; 3]> {
    let mut r = Rng(seed);
    (0..n)
        .map(|_| {
            let c = r.vec(10.0);
            let size = 0.05 + r.unit() * 1.5;
            [c + r.vec(size), c + r.vec(size), c + r.vec(size)]
        })
        .collect()
}

fn random_rays(n: usize, seed: u64) -> Vec<Ray> {
    let mut r = Rng(seed);
    (0..n)
        .map(|_| {
            let o = r.vec(30.0);
            let target = r.vec(8.0);
            let mut ray = Ray::new(o, (target - o) * (0.2 + r.unit()));
            if r.unit() < 0.3 {
                ray.tmax = 0.5 + r.unit();
            }
            ray
        })
        .collect()
}

#[test]
fn closest_and_any_hit_agree_with_testing_every_triangle() {
    // Large enough to be built in parallel and binned in parallel.
    for (n, seed) in [(1, 1), (5, 2), (300, 3), (70_000, 4)] {
        let tris = soup(n, seed);
        let bvh = Bvh::build(&tris).unwrap();
        let rays = random_rays(if n > 1000 { 400 } else { 2000 }, seed + 10);
        let mut hits = 0;
        for ray in &rays {
            let want = brute_closest(&tris, ray);
            let got = bvh.closest(ray);
            assert_eq!(
                got.map(|h| (h.t, h.triangle)),
                want,
                "{n} triangles, {ray:?}"
            );
            assert_eq!(bvh.occluded(ray), want.is_some(), "{n} triangles, {ray:?}");
            if let Some(h) = got {
                hits += 1;
                let t = tris[h.triangle as usize];
                let p = t[0] * h.weights[0] + t[1] * h.weights[1] + t[2] * h.weights[2];
                let d = (p - ray.at(h.t)).length();
                assert!(d < 1e-3, "weights give a point {d} away from the hit");
            }
        }
        if n >= 300 {
            assert!(hits > rays.len() / 20, "{hits} hits of {} rays", rays.len());
        }
    }
}

#[test]
fn a_closed_mesh_is_never_missed_from_inside() {
    // Rays from inside a closed sphere hit it whatever their direction: no ray leaves
    // through a shared edge or vertex.
    let mesh = generate::uv_sphere(1.0, 48, 24);
    let tris: Vec<[Vec3; 3]> = mesh
        .indices
        .iter()
        .map(|t| t.map(|i| mesh.positions[i as usize]))
        .collect();
    let bvh = Bvh::build(&tris).unwrap();
    let mut r = Rng(99);
    for _ in 0..20_000 {
        let o = r.vec(0.5);
        let ray = Ray::new(o, r.vec(1.0));
        assert!(bvh.closest(&ray).is_some(), "{ray:?} left the sphere");
    }
    // Rays aimed at the vertices themselves (where several triangles meet).
    for p in &mesh.positions {
        let ray = Ray::new(Vec3::new(0.01, -0.02, 0.015), *p);
        assert!(
            bvh.closest(&ray).is_some(),
            "the ray to vertex {p} left the sphere"
        );
    }
}

#[test]
fn degenerate_input_builds_and_is_bounded() {
    // Many identical triangles (one centroid), non-finite ones (left out), and triangles
    // whose sizes grow geometrically (the heuristic's worst case for depth).
    let one = [Vec3::ZERO, Vec3::X, Vec3::Y];
    let mut tris = vec![one; 1000];
    tris.push([Vec3::splat(f32::NAN), Vec3::X, Vec3::Y]);
    let bvh = Bvh::build(&tris).unwrap();
    let h = bvh
        .closest(&Ray::new(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z))
        .unwrap();
    assert!(h.triangle < 1000);
    let nested: Vec<[Vec3; 3]> = (0..4000)
        .map(|i| {
            let s = 1.01f32.powi(i);
            [
                Vec3::new(s, 0.0, 0.0),
                Vec3::new(0.0, s, 0.0),
                Vec3::new(0.0, 0.0, s),
            ]
        })
        .collect();
    let bvh = Bvh::build(&nested).unwrap();
    assert!(bvh.depth() <= MAX_DEPTH, "depth {}", bvh.depth());
    // A stack too small for the tree makes a traversal start again with the full one.
    let ray = Ray::new(Vec3::splat(-1.0), Vec3::ONE);
    assert!(super::traverse::closest_with::<2>(&bvh, &ray).is_err());
    assert_eq!(
        bvh.closest(&ray).map(|h| h.triangle),
        brute_closest(&nested, &ray).map(|b| b.1)
    );
    let empty = Bvh::build(&[]).unwrap();
    assert!(empty.closest(&ray).is_none() && !empty.occluded(&ray));
}

#[test]
fn the_heuristic_gives_shallow_small_trees() {
    let tris = soup(20_000, 7);
    let bvh = Bvh::build(&tris).unwrap();
    // Four children a node, at most eight triangles a leaf: a balanced tree of 20 000
    // triangles is about 7 levels deep; the heuristic may go deeper, but not by far.
    assert!(bvh.depth() <= 16, "depth {}", bvh.depth());
    assert!(bvh.node_count() < 20_000 / 2, "{} nodes", bvh.node_count());
    // Every triangle in exactly one lane of one leaf.
    let mut ids: Vec<u32> = bvh.ids.iter().copied().filter(|&i| i != u32::MAX).collect();
    ids.sort();
    assert_eq!(ids.len(), 20_000);
    assert!(ids.iter().enumerate().all(|(i, &id)| id == i as u32));
}
