//! The output variables against analytic answers: a sphere's depth along the view axis, its
//! normals and positions, coverage and ids.

use std::path::Path;
use tessera::io::scene::parse_scene;
use tessera::io::Limits;
use tessera::math::Vec3;
use tessera::raytrace::aov::{render_aovs, Aov};

#[test]
fn sphere_depth_normal_and_coverage_are_the_analytic_ones() {
    let text = r#"
[render]
width = 64
height = 64
spp = 4
[camera]
eye = [0, 0, 5]
target = [0, 0, 0]
yfov_deg = 30
[[object]]
shape = "sphere"
radius = 1.0
segments = 256
rings = 128
[[object]]
shape = "sphere"
radius = 0.2
translate = [0.9, 0.9, 0.5]
"#;
    let d = parse_scene(
        text,
        Path::new("aov.toml"),
        Path::new("."),
        &Limits::default(),
    )
    .unwrap();
    let all = [
        Aov::Depth,
        Aov::Normal,
        Aov::Position,
        Aov::Instance,
        Aov::Material,
        Aov::Coverage,
    ];
    let img = render_aovs(&d.draw, &d.camera, &d.settings, &all).unwrap();
    let depth = &img.get(Aov::Depth).unwrap()[0];
    let normal = img.get(Aov::Normal).unwrap();
    let position = img.get(Aov::Position).unwrap();
    let instance = &img.get(Aov::Instance).unwrap()[0];
    let coverage = &img.get(Aov::Coverage).unwrap()[0];
    let eye = Vec3::new(0.0, 0.0, 5.0);
    let tan = (15f32).to_radians().tan();
    let (mut worst_depth, mut worst_normal, mut hits) = (0.0f32, 0.0f32, 0);
    for py in 0..64u32 {
        for px in 0..64u32 {
            let k = (py * 64 + px) as usize;
            // The centre ray, and where it meets the unit sphere (if it does).
            let x = ((px as f32 + 0.5) / 32.0 - 1.0) * tan;
            let y = (1.0 - (py as f32 + 0.5) / 32.0) * tan;
            let dir = Vec3::new(x, y, -1.0).normalize();
            let b = eye.dot(dir);
            let disc = b * b - (eye.length_squared() - 1.0);
            if instance[k] == 1.0 {
                continue; // the small sphere in front
            }
            if disc < 0.0 {
                if disc < -0.02 {
                    assert_eq!(depth[k], f32::INFINITY, "({px}, {py})");
                    assert_eq!(instance[k], -1.0);
                }
                // Well away from the silhouette (and from the small sphere, top right) no
                // sample of the pixel sees a surface.
                if disc < -0.3 && (px < 32 || py > 32) {
                    assert_eq!(coverage[k], 0.0, "({px}, {py})");
                }
                continue;
            }
            let t = -b - disc.sqrt();
            let p = eye + dir * t;
            // Pixels well inside the silhouette: exact answers up to the mesh's faceting.
            if disc > 0.05 {
                hits += 1;
                assert_eq!(instance[k], 0.0);
                assert_eq!(coverage[k], 1.0);
                // Depth is along the view axis (−z), not along the ray.
                worst_depth = worst_depth.max((depth[k] - (5.0 - p.z)).abs());
                let n = Vec3::new(normal[0][k], normal[1][k], normal[2][k]);
                worst_normal = worst_normal.max((n - p).length());
                let q = Vec3::new(position[0][k], position[1][k], position[2][k]);
                assert!((q - p).length() < 2e-3, "({px}, {py}): {q} vs {p}");
            }
        }
    }
    assert!(hits > 1000, "{hits}");
    assert!(worst_depth < 2e-3, "depth off by {worst_depth}");
    assert!(worst_normal < 1e-3, "normal off by {worst_normal}");
    // Edge pixels are partly covered, in quarters (four samples a pixel).
    assert!(coverage.iter().any(|&c| c > 0.0 && c < 1.0));
    assert!(coverage
        .iter()
        .all(|&c| [0.0, 0.25, 0.5, 0.75, 1.0].contains(&c)));
    // Materials are numbered by first use: the big sphere's is 0; none where nothing is.
    let material = &img.get(Aov::Material).unwrap()[0];
    for (m, i) in material.iter().zip(instance) {
        assert_eq!(*i == -1.0, *m == -1.0);
        if *i == 0.0 {
            assert_eq!(*m, 0.0);
        }
    }
}
