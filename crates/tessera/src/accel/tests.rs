//! Every spatial structure against testing every triangle.

use super::triangle::ShearedRay;
use super::*;
use crate::mesh::generate;

pub(super) use crate::test_rng::Rng;

/// The closest hit by testing every triangle: (t, triangle).
pub(super) fn brute_closest(tris: &[[Vec3; 3]], ray: &Ray) -> Option<(f32, u32)> {
    let s = ShearedRay::new(ray.origin, ray.dir);
    let mut best: Option<(f32, u32)> = None;
    for (i, t) in tris.iter().enumerate() {
        let tmax = best.map_or(ray.tmax, |b| b.0);
        if let Some((th, _)) = s.intersect(t[0], t[1], t[2], ray.tmin, tmax) {
            best = Some((th, i as u32));
        }
    }
    best
}

const KINDS: [AccelKind; 3] = [AccelKind::Bvh, AccelKind::Grid, AccelKind::Kdtree];

/// Random triangles of sizes from `small` to `small + spread`, and a few huge ones (the
/// "teapot in a stadium").
fn soup(n: usize, seed: u64, spread: f32, huge: usize) -> Vec<[Vec3; 3]> {
    let mut r = Rng(seed);
    let mut t: Vec<[Vec3; 3]> = (0..n)
        .map(|_| {
            let c = r.vec(10.0);
            let size = 0.05 + r.unit() * spread;
            [c + r.vec(size), c + r.vec(size), c + r.vec(size)]
        })
        .collect();
    for _ in 0..huge {
        t.push([r.vec(400.0), r.vec(400.0), r.vec(400.0)]);
    }
    t
}

#[test]
fn every_structure_finds_the_closest_hit_of_testing_every_triangle() {
    for kind in KINDS {
        for (n, seed, huge) in [(1, 1, 0), (7, 2, 0), (500, 3, 0), (3000, 4, 3)] {
            let tris = soup(n, seed, 1.5, huge);
            let q = build(kind, &tris).unwrap();
            let mut r = Rng(seed + 100);
            for _ in 0..600 {
                let o = r.vec(30.0);
                let mut ray = Ray::new(o, (r.vec(8.0) - o) * (0.2 + r.unit()));
                if r.unit() < 0.3 {
                    ray.tmax = 0.5 + r.unit();
                }
                let want = brute_closest(&tris, &ray);
                let got = q.closest(&ray).map(|h| (h.t, h.triangle));
                assert_eq!(got, want, "{kind}, {n} triangles, {ray:?}");
                assert_eq!(q.occluded(&ray), want.is_some(), "{kind}, {ray:?}");
            }
        }
    }
}

#[test]
fn no_structure_loses_a_ray_inside_a_closed_mesh() {
    let mesh = generate::uv_sphere(1.0, 48, 24);
    let tris: Vec<[Vec3; 3]> = mesh
        .indices
        .iter()
        .map(|t| t.map(|i| mesh.positions[i as usize]))
        .collect();
    for kind in KINDS {
        let q = build(kind, &tris).unwrap();
        let mut r = Rng(99);
        for _ in 0..5000 {
            let ray = Ray::new(r.vec(0.5), r.vec(1.0));
            assert!(q.closest(&ray).is_some(), "{kind}: {ray:?} left the sphere");
        }
        // Axis-parallel rays (zero direction components) from the centre.
        for d in [Vec3::X, -Vec3::Y, Vec3::Z, Vec3::new(1.0, 1.0, 0.0)] {
            assert!(q.closest(&Ray::new(Vec3::ZERO, d)).is_some(), "{kind}: {d}");
        }
    }
}

#[test]
fn structures_stay_small_for_a_teapot_in_a_stadium() {
    // 20 000 small triangles and 40 that span the whole scene: the grid coarsens and the
    // k-d tree stops splitting before references grow past their caps.
    let tris = soup(20_000, 5, 0.05, 40);
    let n = tris.len();
    for kind in KINDS {
        let q = build(kind, &tris).unwrap();
        // Beyond the copy of the triangles: at most 16 references a triangle plus 2²⁰ (4
        // bytes each) and nodes or cells.
        let own = q.memory_bytes() - n * 36;
        eprintln!("{kind}: {own} bytes besides the triangles");
        assert!(
            own < (16 * n + (1 << 20)) * 4 + 48 * n,
            "{kind}: {own} bytes"
        );
        let ray = Ray::new(Vec3::new(0.0, 0.0, -50.0), Vec3::Z);
        assert_eq!(
            q.closest(&ray).map(|h| h.triangle),
            brute_closest(&tris, &ray).map(|b| b.1),
            "{kind}"
        );
    }
}
