//! Displacement maps (§11.4.3) change the silhouette; bump maps do not.

use std::path::Path;
use tessera::io::scene::parse_scene;
use tessera::io::Limits;
use tessera::render::render;

/// Which pixels the sphere covers, with the given material keys and object keys.
fn coverage(material: &str, object: &str) -> Vec<bool> {
    let text = format!(
        r#"
[render]
width = 160
height = 160
background = [0, 0, 0]
ambient = [0.5, 0.5, 0.5]
[camera]
eye = [0, 0, 4]
target = [0, 0, 0]
yfov_deg = 40
[[material]]
name = "m"
model = "unlit"
base_color = [1, 1, 1]
{material}
[[object]]
shape = "icosphere"
radius = 1.0
divisions = 4
material = "m"
{object}
"#
    );
    let d = parse_scene(
        &text,
        Path::new("t.toml"),
        Path::new("."),
        &Limits::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let (f, _) = render(&d.draw, &d.camera, &d.settings, None).unwrap();
    f.pixels.iter().map(|c| c.x > 0.5).collect()
}

#[test]
fn displacement_changes_the_silhouette_and_bump_does_not() {
    let noise = "procedural = { type = \"noise\", mapping = \"abs\", scale = 3.0 }";
    let plain = coverage("", "");
    let bumped = coverage(&format!("bump_map = {{ {noise}, strength = 0.15 }}"), "");
    let displaced = coverage(
        "",
        &format!("displacement = {{ {noise}, strength = 0.15, subdivide = 1 }}"),
    );
    let differ = |a: &[bool], b: &[bool]| a.iter().zip(b).filter(|(x, y)| x != y).count();
    assert_eq!(
        differ(&plain, &bumped),
        0,
        "a bump map must not move the silhouette"
    );
    let moved = differ(&plain, &displaced);
    eprintln!("silhouette pixels moved by displacement: {moved}");
    assert!(
        moved > 200,
        "displacement should move the silhouette: {moved} pixels"
    );
    // Only outward (heights ≥ 0): the displaced sphere covers everything the plain one does.
    assert!(plain.iter().zip(&displaced).all(|(p, d)| !p || *d));
}

#[test]
fn tessellation_limit_is_an_error_not_an_allocation() {
    let text = r#"
[[material]]
name = "m"
[[object]]
shape = "icosphere"
divisions = 4
material = "m"
displacement = { procedural = { type = "noise" }, subdivide = 9 }
"#;
    let e = parse_scene(
        text,
        Path::new("t.toml"),
        Path::new("."),
        &Limits::default(),
    )
    .unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("tessellation") && msg.contains("limit"),
        "{msg}"
    );
}
