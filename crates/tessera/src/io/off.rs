//! OFF (Object File Format): `OFF` (or `COFF`, `NOFF`, `CNOFF`) header, counts, vertices, then
//! polygons as `n i_0 … i_{n−1}`, fan-triangulated. Comments start with '#'.

use super::{named, Limits, Loaded};
use crate::math::{Vec3, Vec4};
use crate::mesh::Mesh;
use crate::{Error, Result};
use std::path::Path;

pub fn load(path: &Path, limits: &Limits) -> Result<Loaded> {
    let bytes = super::read_file(path, 1 << 32)?;
    let text = std::str::from_utf8(&bytes)
        .map_err(|e| Error::invalid(path, "file", format!("not UTF-8 text: {e}")))?;
    let mesh = parse(text, path, limits)?;
    Ok(Loaded {
        scene: super::single_scene(named(mesh, path, "off")),
        warnings: Vec::new(),
    })
}

/// Tokens with their line numbers, comments removed.
struct Tokens<'a> {
    lines: std::iter::Enumerate<std::str::Lines<'a>>,
    current: std::str::SplitWhitespace<'a>,
    line: usize,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str) -> Self {
        Tokens {
            lines: text.lines().enumerate(),
            current: "".split_whitespace(),
            line: 0,
        }
    }

    /// The rest of the current line's tokens, moving to the next non-empty line first if the
    /// current one is used up.
    fn next_line(&mut self) -> Option<Vec<&'a str>> {
        loop {
            let rest: Vec<&str> = self.current.by_ref().collect();
            if !rest.is_empty() {
                return Some(rest);
            }
            let (n, l) = self.lines.next()?;
            self.line = n + 1;
            let l = l.split('#').next().unwrap_or("");
            self.current = l.split_whitespace();
        }
    }
}

fn parse(text: &str, path: &Path, limits: &Limits) -> Result<Mesh> {
    let mut t = Tokens::new(text);
    let bad = |line: usize, what: String| Error::invalid(path, format!("line {line}"), what);
    let mut first = t
        .next_line()
        .ok_or_else(|| Error::invalid(path, "header", "the file is empty"))?;
    let head = first.remove(0);
    if !head.ends_with("OFF") {
        return Err(bad(
            t.line,
            format!("expected an OFF header, found '{head}'"),
        ));
    }
    let has_normals = head.contains('N');
    let has_colors = head.contains('C');
    // The counts may follow the keyword on the same line.
    let counts = if first.is_empty() {
        t.next_line()
            .ok_or_else(|| bad(t.line, "missing vertex and face counts".into()))?
    } else {
        first
    };
    let num = |s: &str, line: usize| -> Result<u64> {
        s.parse::<u64>()
            .map_err(|_| bad(line, format!("'{s}' is not a count")))
    };
    if counts.len() < 2 {
        return Err(bad(t.line, "expected 'vertices faces [edges]'".into()));
    }
    let nv = num(counts[0], t.line)?;
    let nf = num(counts[1], t.line)?;
    // Each vertex needs at least "0 0 0\n" (6 bytes) and each face "3 0 0 0\n" (8 bytes).
    let room = text.len() as u64;
    let needs = nv.saturating_mul(6).saturating_add(nf.saturating_mul(8));
    if nv > limits.element_cap() || nf > limits.element_cap() || needs > room.saturating_add(16) {
        return Err(Error::limit(
            path,
            format!("header counts ({nv} vertices, {nf} faces) for a file of {room} bytes"),
            "what the file can hold",
        ));
    }
    let mut positions = Vec::with_capacity(nv as usize);
    let mut normals = Vec::new();
    let mut colors = Vec::new();
    for i in 0..nv {
        let l = t
            .next_line()
            .ok_or_else(|| bad(t.line, format!("file ends before vertex {i}")))?;
        let f: Vec<f32> = l
            .iter()
            .map(|s| s.parse::<f32>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| bad(t.line, format!("vertex {i} has a malformed number")))?;
        if f.len() < 3 {
            return Err(bad(
                t.line,
                format!("vertex {i} has fewer than 3 coordinates"),
            ));
        }
        positions.push(Vec3::new(f[0], f[1], f[2]));
        let mut k = 3;
        if has_normals && f.len() >= k + 3 {
            normals.push(Vec3::new(f[k], f[k + 1], f[k + 2]));
            k += 3;
        }
        if has_colors && f.len() >= k + 3 {
            let scale = if f[k..].iter().any(|&c| c > 1.0) {
                1.0 / 255.0
            } else {
                1.0
            };
            let a = f.get(k + 3).copied().unwrap_or(1.0 / scale) * scale;
            colors.push(Vec4::new(
                f[k] * scale,
                f[k + 1] * scale,
                f[k + 2] * scale,
                a,
            ));
        }
    }
    let mut indices = Vec::new();
    let mut fanned = super::polygon::Fanned::default();
    for i in 0..nf {
        let l = t
            .next_line()
            .ok_or_else(|| bad(t.line, format!("file ends before face {i}")))?;
        let n = num(l[0], t.line)?;
        // Compared as declared (a count near 2^64 must not wrap when one is added).
        if n >= l.len() as u64 {
            return Err(bad(
                t.line,
                format!("face {i} lists fewer than its {n} vertices"),
            ));
        }
        let poly: Vec<u32> = l[1..=n as usize]
            .iter()
            .map(|s| s.parse::<u32>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| bad(t.line, format!("face {i} has a malformed vertex index")))?;
        fanned.fan(&poly, &mut indices);
        // The limit counts what the faces become: a face of n vertices is n − 2 triangles.
        if indices.len() as u64 > limits.element_cap() {
            return Err(Error::limit(
                path,
                format!("more than {} triangles (face {i})", limits.element_cap()),
                limits.element_limit(),
            ));
        }
    }
    if indices.is_empty() {
        return Err(Error::invalid(path, "file", "contains no faces"));
    }
    // Concave faces (fanned as they were read) ear-clipped in their planes.
    fanned.reclip(&positions, &mut indices);
    let mut m = Mesh {
        name: String::new(),
        positions,
        normals: (normals.len() == nv as usize).then_some(normals),
        uvs: Vec::new(),
        colors: (colors.len() == nv as usize && nv > 0).then_some(colors),
        tangents: None,
        indices,
    };
    m.validate()
        .map_err(|p| Error::invalid(path, "faces", p.to_string()))?;
    if limits.make_normals {
        m.ensure_creased_normals(limits.crease_angle_deg);
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A concave L-shaped face (area 3) is ear-clipped: its triangles cover 3, where the fan
    /// from its first corner (the reflex one's neighbour) would have covered more.
    #[test]
    fn a_concave_face_is_ear_clipped() {
        let off = "OFF\n6 1 0\n1 2 0\n0 2 0\n0 0 0\n2 0 0\n2 1 0\n1 1 0\n6 0 1 2 3 4 5\n";
        let m = parse(off, Path::new("l.off"), &Limits::default()).unwrap();
        let area: f32 = m
            .indices
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| m.positions[i as usize]);
                (b - a).cross(c - a).length() / 2.0
            })
            .sum();
        assert_eq!(m.indices.len(), 4);
        assert!((area - 3.0).abs() < 1e-6, "{area}");
    }

    #[test]
    fn parses_a_square_and_rejects_bad_counts() {
        let l = Limits::default();
        let m = parse(
            "OFF\n# a square\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n",
            Path::new("sq.off"),
            &l,
        )
        .unwrap();
        assert_eq!(m.indices, vec![[0, 1, 2], [0, 2, 3]]);
        let e = parse("OFF\n4000000000 1 0\n", Path::new("x.off"), &l).unwrap_err();
        assert!(e.to_string().contains("limit"), "{e}");
        let e = parse(
            "OFF\n3 1 0\n0 0 0\n1 0 0\n1 1 0\n3 0 1 7\n",
            Path::new("x.off"),
            &l,
        )
        .unwrap_err();
        assert!(e.to_string().contains("vertex index 7"), "{e}");
        assert!(parse("", Path::new("e.off"), &l).is_err());
        // A face count of 2^64 − 1 is an error, not an index past the line.
        let e = parse(
            "OFF\n3 1 0\n0 0 0\n1 0 0\n1 1 0\n18446744073709551615 0 1 2\n",
            Path::new("x.off"),
            &l,
        )
        .unwrap_err();
        assert!(e.to_string().contains("fewer than its"), "{e}");
        // Two hexagons are eight triangles: over a limit of six, though the file has six
        // vertices and two faces.
        let small = Limits {
            max_elements: 6,
            ..Limits::default()
        };
        let hex =
            "OFF\n6 2 0\n0 0 0\n1 0 0\n2 1 0\n1 2 0\n0 2 0\n-1 1 0\n6 0 1 2 3 4 5\n6 5 4 3 2 1 0\n";
        let e = parse(hex, Path::new("h.off"), &small).unwrap_err();
        assert!(e.to_string().contains("more than 6 triangles"), "{e}");
        assert_eq!(parse(hex, Path::new("h.off"), &l).unwrap().indices.len(), 8);
    }
}
