//! `check` and `repair` judge a file's own vertices: a file without normals is not cut apart
//! along its creases by the normals a render would make for it.

mod common;

use common::*;

/// A unit cube as a PLY file gives it: eight shared vertices, six quads, no normals.
fn cube_ply(name: &str) -> std::path::PathBuf {
    let d = scratch(name);
    let path = d.join("cube.ply");
    std::fs::write(
        &path,
        "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\n\
         property float z\nelement face 6\nproperty list uchar int vertex_indices\nend_header\n\
         0 0 0\n0 0 1\n0 1 1\n0 1 0\n1 0 0\n1 0 1\n1 1 1\n1 1 0\n\
         4 0 1 2 3\n4 7 6 5 4\n4 0 4 5 1\n4 1 5 6 2\n4 2 6 7 3\n4 3 7 4 0\n",
    )
    .unwrap();
    path
}

/// Without welding, the cube is one closed genus-0 surface: V − E + F = 8 − 18 + 12 = 2
/// (its 90° edges are creases, where a render's normals would split every vertex in three).
#[test]
fn a_cube_without_normals_is_checked_on_its_own_vertices() {
    let cube = cube_ply("check-own-vertices");
    let o = tessera(&["check", cube.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for (key, want) in [
        ("vertices", serde_json::json!(8)),
        ("edges", serde_json::json!(18)),
        ("faces", serde_json::json!(12)),
        ("components", serde_json::json!(1)),
        ("boundary_edges", serde_json::json!(0)),
        ("euler_characteristic", serde_json::json!(2)),
        ("is_watertight", serde_json::json!(true)),
    ] {
        assert_eq!(j[key], want, "{key}");
    }
}

/// `repair` writes the cube with its eight vertices, not twenty-four.
#[test]
fn a_cube_without_normals_is_repaired_on_its_own_vertices() {
    let cube = cube_ply("repair-own-vertices");
    let out = cube.with_file_name("fixed.ply");
    let o = tessera(&[
        "repair",
        cube.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read(&out).unwrap();
    let header = String::from_utf8_lossy(&text[..text.len().min(400)]).into_owned();
    assert!(header.contains("element vertex 8\n"), "{header}");
}
