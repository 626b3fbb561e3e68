//! STL, binary and ASCII. Binary when the size is exactly 84 + 50·n for the count n in the
//! header; otherwise ASCII if it starts with `solid`. ASCII files with several solids are read
//! whole. Each facet becomes its own three vertices (STL shares none); normals are made from
//! the vertices, since files' stored normals are often wrong: smooth across edges gentler than
//! the crease angle, hard across the others ([`crate::mesh::normals`]).

use super::{named, Limits, Loaded};
use crate::math::Vec3;
use crate::mesh::Mesh;
use crate::{Error, Result};
use std::path::Path;

pub fn load(path: &Path, limits: &Limits) -> Result<Loaded> {
    let bytes = super::read_file(path, 1 << 32)?;
    let mesh = parse(&bytes, path, limits)?;
    Ok(Loaded {
        scene: super::single_scene(named(mesh, path, "stl")),
        warnings: Vec::new(),
    })
}

pub fn parse(bytes: &[u8], path: &Path, limits: &Limits) -> Result<Mesh> {
    let binary_count = (bytes.len() >= 84)
        .then(|| u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64);
    let looks_ascii = bytes
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .is_some_and(|i| bytes[i..].starts_with(b"solid"));
    let mut positions = Vec::new();
    match binary_count {
        Some(n) if 84 + 50 * n == bytes.len() as u64 => {
            if n > limits.element_cap() {
                return Err(Error::limit(
                    path,
                    format!("{n} triangles"),
                    limits.element_limit(),
                ));
            }
            positions.reserve(3 * n as usize);
            for f in bytes[84..].chunks_exact(50) {
                for k in 0..3 {
                    let o = 12 + 12 * k;
                    let c = |j: usize| {
                        f32::from_le_bytes([f[o + j], f[o + j + 1], f[o + j + 2], f[o + j + 3]])
                    };
                    positions.push(Vec3::new(c(0), c(4), c(8)));
                }
            }
        }
        _ if looks_ascii => {
            positions = parse_ascii(bytes, path)?;
            let n = positions.len() as u64 / 3;
            if n > limits.element_cap() {
                return Err(Error::limit(
                    path,
                    format!("{n} triangles"),
                    limits.element_limit(),
                ));
            }
        }
        Some(n) => {
            return Err(Error::invalid(
                path,
                "header",
                format!(
                    "binary STL header says {n} triangles ({} bytes) but the file has {} bytes",
                    84 + 50 * n,
                    bytes.len()
                ),
            ))
        }
        None => {
            return Err(Error::invalid(
                path,
                "file",
                "too short for binary STL and does not start with 'solid'",
            ))
        }
    }
    if positions.is_empty() {
        return Err(Error::invalid(path, "file", "contains no facets"));
    }
    let indices = (0..positions.len() as u32 / 3)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    let mut m = Mesh {
        name: String::new(),
        positions,
        indices,
        ..Default::default()
    };
    m.validate()
        .map_err(|p| Error::invalid(path, "facets", p.to_string()))?;
    if limits.make_normals {
        m.ensure_creased_normals(limits.crease_angle_deg);
    }
    Ok(m)
}

/// ASCII STL: `solid … facet normal … outer loop vertex x y z … endloop endfacet … endsolid`,
/// any number of solids. A loop with more than three vertices is fan-triangulated.
fn parse_ascii(bytes: &[u8], path: &Path) -> Result<Vec<Vec3>> {
    let text = String::from_utf8_lossy(bytes);
    let mut positions = Vec::new();
    let mut lp: Vec<Vec3> = Vec::new();
    let mut in_loop = false;
    for (n, line) in text.lines().enumerate() {
        let mut tok = line.split_whitespace();
        let Some(key) = tok.next() else { continue };
        let err = |what: &str| Error::invalid(path, format!("line {}", n + 1), what.to_string());
        match key.to_ascii_lowercase().as_str() {
            "vertex" => {
                if !in_loop {
                    return Err(err("'vertex' outside 'outer loop'"));
                }
                let c: Vec<f32> = tok
                    .take(3)
                    .map(|s| s.parse::<f32>())
                    .collect::<std::result::Result<_, _>>()
                    .map_err(|_| err("malformed vertex coordinate"))?;
                if c.len() != 3 {
                    return Err(err("a vertex needs three coordinates"));
                }
                lp.push(Vec3::new(c[0], c[1], c[2]));
            }
            "outer" => {
                in_loop = true;
                lp.clear();
            }
            "endloop" => {
                if lp.len() < 3 {
                    return Err(err("a facet loop needs at least three vertices"));
                }
                for i in 1..lp.len() - 1 {
                    positions.extend_from_slice(&[lp[0], lp[i], lp[i + 1]]);
                }
                in_loop = false;
            }
            "solid" | "endsolid" | "facet" | "endfacet" => {}
            other => {
                return Err(err(&format!("unexpected keyword '{other}'")));
            }
        }
    }
    if in_loop {
        return Err(Error::invalid(
            path,
            "end of file",
            "inside an unfinished facet loop",
        ));
    }
    Ok(positions)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ascii_with_tabs_and_two_solids() {
        let one = "solid\ta\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 1 0\n  endloop\n endfacet\nendsolid a\n";
        let two = format!("{one}{}", one.replace("solid\ta", "solid b"));
        let m = parse(two.as_bytes(), Path::new("t.stl"), &Limits::default()).unwrap();
        // The element limit holds for ASCII files too.
        let one_triangle = Limits {
            max_elements: 1,
            ..Limits::default()
        };
        let e = parse(two.as_bytes(), Path::new("t.stl"), &one_triangle).unwrap_err();
        assert!(e.to_string().contains("2 triangles"), "{e}");
        assert_eq!(m.triangle_count(), 2);
        assert!((m.normals.unwrap()[0] - Vec3::Z).length() < 1e-6);
    }

    /// An STL cube keeps its hard edges (each face's corners have the face's normal), and a
    /// fine STL sphere shades smoothly although no two facets share a vertex; a crease angle
    /// of 180° smooths the cube too.
    #[test]
    fn normals_are_smooth_within_the_crease_angle_and_hard_beyond() {
        let ascii = |m: &Mesh| {
            let mut s = String::from("solid t\n");
            for t in &m.indices {
                s += " facet normal 0 0 0\n  outer loop\n";
                for &i in t {
                    let p = m.positions[i as usize];
                    s += &format!("   vertex {} {} {}\n", p.x, p.y, p.z);
                }
                s += "  endloop\n endfacet\n";
            }
            s + "endsolid t\n"
        };
        let cube = ascii(&crate::mesh::generate::cube(2.0));
        let m = parse(cube.as_bytes(), Path::new("cube.stl"), &Limits::default()).unwrap();
        let n = m.normals.as_ref().unwrap();
        for t in &m.indices {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            let face = (b - a).cross(c - a).normalize();
            assert!(t.iter().all(|&i| (n[i as usize] - face).length() < 1e-6));
        }
        let smooth = Limits {
            crease_angle_deg: 180.0,
            ..Limits::default()
        };
        let m = parse(cube.as_bytes(), Path::new("cube.stl"), &smooth).unwrap();
        for (p, n) in m.positions.iter().zip(m.normals.as_ref().unwrap()) {
            assert!((*n - p.normalize()).length() < 1e-5, "{p}: {n}");
        }
        let sphere = ascii(&crate::mesh::generate::uv_sphere(1.0, 64, 32));
        let m = parse(
            sphere.as_bytes(),
            Path::new("sphere.stl"),
            &Limits::default(),
        )
        .unwrap();
        for (p, n) in m.positions.iter().zip(m.normals.as_ref().unwrap()) {
            assert!(n.dot(p.normalize()) > 1f32.to_radians().cos(), "{p}: {n}");
        }
    }

    #[test]
    fn binary_size_must_match_header() {
        let mut b = vec![0u8; 84 + 50];
        b[80] = 1;
        let m = parse(&b, Path::new("b.stl"), &Limits::default()).unwrap();
        assert_eq!(m.triangle_count(), 1);
        b[80] = 2;
        let e = parse(&b, Path::new("b.stl"), &Limits::default()).unwrap_err();
        assert!(e.to_string().contains("says 2 triangles"), "{e}");
    }
}
