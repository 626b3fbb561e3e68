//! The BRDF against Appendix B written out in f64, its limits, and the lanes against one
//! sample at a time.

use super::*;

/// Appendix B in f64, written from G and D (not ν), for the comparison.
fn reference(s: &PbrSurface, n: Vec3, v: Vec3, l: Vec3) -> [f64; 3] {
    let d = |a: Vec3, b: Vec3| {
        f64::from(a.x) * f64::from(b.x)
            + f64::from(a.y) * f64::from(b.y)
            + f64::from(a.z) * f64::from(b.z)
    };
    let hv = l + v;
    let len = d(hv, hv).sqrt();
    let h = [
        f64::from(hv.x) / len,
        f64::from(hv.y) / len,
        f64::from(hv.z) / len,
    ];
    let dot3 = |a: Vec3, b: [f64; 3]| {
        f64::from(a.x) * b[0] + f64::from(a.y) * b[1] + f64::from(a.z) * b[2]
    };
    let r = f64::from(s.roughness);
    let alpha = (r * r).max(f64::from(MIN_ALPHA));
    let a2 = alpha * alpha;
    let (nl, nv, nh, vh) = (d(n, l), d(n, v), dot3(n, h), dot3(v, h));
    let chi = |x: f64| if x > 0.0 { 1.0 } else { 0.0 };
    let dd = a2 * chi(nh) / (std::f64::consts::PI * (nh * nh * (a2 - 1.0) + 1.0).powi(2));
    let g = 2.0 * nl.abs() * nv.abs() * chi(vh) * chi(vh)
        / (nv.abs() * (a2 + (1.0 - a2) * nl * nl).sqrt()
            + nl.abs() * (a2 + (1.0 - a2) * nv * nv).sqrt());
    let spec = g * dd / (4.0 * nl.abs() * nv.abs());
    let w = (1.0 - vh.abs()).powi(5);
    let m = f64::from(s.metallic);
    let base = [
        f64::from(s.base.x),
        f64::from(s.base.y),
        f64::from(s.base.z),
    ];
    base.map(|c| {
        let fd = 0.04 + 0.96 * w;
        let dielectric = (1.0 - fd) * c / std::f64::consts::PI + fd * spec;
        let metal = (c + (1.0 - c) * w) * spec;
        (1.0 - m) * dielectric + m * metal
    })
}

#[test]
fn brdf_matches_appendix_b() {
    let mut worst = 0.0f64;
    for (metallic, base) in [
        (0.0, Vec3::new(0.8, 0.3, 0.1)),
        (1.0, Vec3::new(0.95, 0.64, 0.54)),
        (0.5, Vec3::splat(0.5)),
    ] {
        for roughness in [0.1f32, 0.3, 0.6, 1.0] {
            let s = PbrSurface {
                base,
                metallic,
                roughness,
            };
            for (i, j) in (0..12).flat_map(|i| (0..12).map(move |j| (i, j))) {
                let l = Vec3::new(-0.7 + 0.12 * i as f32, 0.4, 0.2 + 0.1 * j as f32).normalize();
                let v = Vec3::new(0.3, -0.2 + 0.05 * j as f32, 0.9).normalize();
                let got = brdf(&s, Vec3::Z, v, l);
                let want = reference(&s, Vec3::Z, v, l);
                for (g, w) in [got.x, got.y, got.z].into_iter().zip(want) {
                    worst = worst.max((f64::from(g) - w).abs() / w.abs().max(1e-3));
                }
            }
        }
    }
    assert!(worst < 1e-4, "worst relative error {worst}");
}

#[test]
fn rough_white_dielectric_is_nearly_lambert() {
    // At normal incidence and roughness 1: π f = (1 − 0.04)·1 + π·0.04·Dν.
    let s = PbrSurface {
        base: Vec3::ONE,
        metallic: 0.0,
        roughness: 1.0,
    };
    let c = direct(&s, Vec3::Z, Vec3::Z, std::iter::once((Vec3::Z, Vec3::ONE)));
    let spec = distribution(1.0, 1.0) * visibility(1.0, 1.0, 1.0);
    assert!((c.x - (0.96 + PI * 0.04 * spec)).abs() < 1e-5, "{c}");
    // D = 1/π and ν = 1/4 at α = 1, n = h.
    assert!((spec - 0.25 / PI).abs() < 1e-6);
}

#[test]
fn lights_below_the_surface_do_not_reach_it() {
    let s = PbrSurface {
        base: Vec3::ONE,
        metallic: 1.0,
        roughness: 0.5,
    };
    let c = direct(&s, Vec3::Z, Vec3::Z, std::iter::once((-Vec3::Z, Vec3::ONE)));
    assert_eq!(c, Color::ZERO);
}

#[test]
fn exponent_round_trip() {
    for r in [0.2f32, 0.5, 0.8] {
        let p = crate::scene::material::roughness_to_exponent(r);
        assert!((exponent_to_roughness(p) - r).abs() < 1e-3, "{r}");
    }
}

/// Eight surfaces at a time give each lane the bits one surface at a time gives: the BRDF,
/// the lights' sum and the light from all directions (a lane per direction, including
/// grazing and opposite ones).
#[test]
fn lanes_give_each_lane_the_scalar_bits() {
    use crate::lanes::LIVE;
    use crate::scene::light::Light;
    use wide::f32x8;
    let lanes = |f: &dyn Fn(usize) -> Vec3| {
        let a: [Vec3; 8] = std::array::from_fn(f);
        V3 {
            x: f32x8::from(a.map(|v| v.x)),
            y: f32x8::from(a.map(|v| v.y)),
            z: f32x8::from(a.map(|v| v.z)),
        }
    };
    let dir = |i: usize, k: f32| {
        let t = i as f32 * 0.9 + k;
        Vec3::new(t.cos(), 0.4 * (1.3 * t).sin(), t.sin() - 0.2).normalize()
    };
    let lights = [
        Light::directional(Vec3::new(0.3, -1.0, -0.2), Vec3::new(0.9, 0.8, 0.7), 1.0),
        Light::directional(Vec3::new(-0.6, 0.2, 0.5), Vec3::ONE, 0.5),
    ];
    for (metallic, roughness) in [(0.0, 0.05), (1.0, 0.3), (0.4, 1.0)] {
        let base = |i: usize| Vec3::new(0.2 + 0.1 * i as f32, 0.5, 0.9 - 0.1 * i as f32);
        let (n, v, l) = (
            lanes(&|i| dir(i, 0.0)),
            lanes(&|i| dir(i, 1.1)),
            lanes(&|i| if i == 3 { -dir(i, 1.1) } else { dir(i, 2.5) }),
        );
        let s8 = PbrLanes::new(lanes(&base), metallic, roughness);
        let f8 = brdf_lanes(&s8, n, v, l);
        let d8 = direct_lanes(
            &s8,
            n,
            v,
            V3::splat(Vec3::ZERO),
            &lights,
            LIVE[8],
            |_, _| None,
        );
        let (e, p) = (Vec3::new(0.2, 0.3, 0.1), Vec3::new(0.05, 0.02, 0.0));
        let i8 = indirect_lanes(&s8, n.dot(v), V3::splat(e), V3::splat(p));
        for i in 0..8 {
            let s = PbrSurface {
                base: base(i),
                metallic,
                roughness,
            };
            let (n, v, l) = (n.lane(i), v.lane(i), l.lane(i));
            let bits = |c: Vec3| c.to_array().map(f32::to_bits);
            assert_eq!(bits(f8.lane(i)), bits(brdf(&s, n, v, l)), "brdf, lane {i}");
            let lit = lights.iter().map(|light| light.at(Vec3::ZERO));
            assert_eq!(bits(d8.lane(i)), bits(direct(&s, n, v, lit)), "direct {i}");
            let want = indirect(&s, n.dot(v), e, p);
            assert_eq!(bits(i8.lane(i)), bits(want), "indirect, lane {i}");
        }
        // Lane 3 looks straight back along its light: h is undefined and f = 0.
        assert_eq!(f8.lane(3), Vec3::ZERO);
    }
}
