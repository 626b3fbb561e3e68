//! Property tests of the topology report and repair on generated closed manifolds.

use proptest::prelude::*;
use tessera::math::{Mat4, Quat, Vec3};
use tessera::mesh::{generate, repair, topology, weld, Mesh};

/// A closed manifold from the generators with its genus.
fn closed_manifold() -> impl Strategy<Value = (Mesh, i64)> {
    prop_oneof![
        (0u32..4).prop_map(|l| (generate::icosphere(1.0, l), 0)),
        (3u32..40, 2u32..20).prop_map(|(s, r)| (
            weld::weld_positions(&generate::uv_sphere(1.0, s, r), 0.0).0,
            0
        )),
        (3u32..40, 3u32..20).prop_map(|(s, d)| (
            weld::weld_positions(&generate::torus(1.0, 0.3, s, d), 0.0).0,
            1
        )),
        (3u32..40).prop_map(|s| (generate::cylinder(1.0, 2.0, s, true), 0)),
    ]
}

fn transform() -> impl Strategy<Value = Mat4> {
    (
        prop::array::uniform3(-10f32..10.0),
        prop::array::uniform4(-1f32..1.0),
        prop::array::uniform3(0.1f32..5.0),
    )
        .prop_map(|(t, q, s)| {
            let q = Quat::from_xyzw(q[0], q[1], q[2], q[3] + 1e-3).normalize();
            Mat4::from_scale_rotation_translation(Vec3::from_array(s), q, Vec3::from_array(t))
        })
}

fn transformed(m: &Mesh, t: &Mat4) -> Mesh {
    Mesh {
        positions: m.positions.iter().map(|&p| t.transform_point3(p)).collect(),
        indices: m.indices.clone(),
        ..Default::default()
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn euler_characteristic_is_two_minus_twice_the_genus((m, g) in closed_manifold(), t in transform()) {
        let r = topology::report(&transformed(&m, &t), true);
        prop_assert!(r.is_manifold);
        prop_assert_eq!(r.euler_characteristic, 2 - 2 * g);
        prop_assert_eq!(r.genus, Some(g));
        prop_assert_eq!(r.components, 1);
    }

    #[test]
    fn repair_restores_orientation_after_random_flips((m, _) in closed_manifold(), t in transform(), flips in prop::collection::vec(any::<prop::sample::Index>(), 1..20)) {
        let mut m = transformed(&m, &t);
        for f in &flips {
            let k = f.index(m.indices.len());
            m.indices[k].swap(1, 2);
        }
        let (fixed, _) = repair::repair(&m, false);
        let r = topology::report(&fixed, false);
        prop_assert!(r.is_consistently_oriented);
        // Outward: the enclosed volume is positive (a mirroring transform flips it, and repair
        // turns the mesh outward again).
        let vol: f64 = fixed.indices.iter().map(|t| {
            let [a, b, c] = t.map(|i| fixed.positions[i as usize].as_dvec3());
            a.dot(b.cross(c))
        }).sum();
        prop_assert!(vol > 0.0);
    }
}
