//! PLY (ASCII and binary, through `ply-rs-bw`): `vertex` elements with x, y, z and optionally
//! nx, ny, nz, texture coordinates (u/v, s/t or texture_u/texture_v) and red/green/blue[/alpha]
//! colours (8-bit values are sRGB-decoded); `face` elements with a `vertex_indices` (or
//! `vertex_index`) list, fan-triangulated.

use super::{Limits, Loaded};
use crate::math::{srgb_to_linear, Vec2, Vec3, Vec4};
use crate::mesh::Mesh;
use crate::{Error, Result};
use ply_rs_bw::ply::{DefaultElement, Property};
use std::path::Path;

pub fn load(path: &Path, limits: &Limits) -> Result<Loaded> {
    let bytes = super::read_file(path, 1 << 32)?;
    check_header_counts(&bytes, path, limits)?;
    let mut warnings = Vec::new();
    let bytes = repair_header(bytes, path, &mut warnings);
    let parser = ply_rs_bw::parser::Parser::<DefaultElement>::new();
    let ply = parser
        .read_ply(&mut std::io::Cursor::new(&bytes))
        .map_err(|e| Error::invalid(path, "PLY data", e.to_string()))?;
    let verts = ply
        .payload
        .get("vertex")
        .ok_or_else(|| Error::invalid(path, "element 'vertex'", "missing"))?;
    let f = |e: &DefaultElement, k: &str| e.get(k).and_then(Property::to_f32_lossy);
    let mut positions = Vec::with_capacity(verts.len());
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    let mut colors = Vec::new();
    for (i, v) in verts.iter().enumerate() {
        let (Some(x), Some(y), Some(z)) = (f(v, "x"), f(v, "y"), f(v, "z")) else {
            return Err(Error::invalid(
                path,
                format!("vertex {i}"),
                "lacks x, y or z",
            ));
        };
        positions.push(Vec3::new(x, y, z));
        if let (Some(a), Some(b), Some(c)) = (f(v, "nx"), f(v, "ny"), f(v, "nz")) {
            normals.push(Vec3::new(a, b, c));
        }
        let uv = [("u", "v"), ("s", "t"), ("texture_u", "texture_v")]
            .iter()
            .find_map(|(a, b)| Some(Vec2::new(f(v, a)?, f(v, b)?)));
        if let Some(uv) = uv {
            uvs.push(uv);
        }
        if let (Some(r), Some(g), Some(b)) = (v.get("red"), v.get("green"), v.get("blue")) {
            let ch = |p: &Property| match p {
                Property::UChar(c) => srgb_to_linear(*c as f32 / 255.0),
                other => other.to_f32_lossy().unwrap_or(1.0),
            };
            let a = v.get("alpha").map(|p| match p {
                Property::UChar(c) => *c as f32 / 255.0,
                other => other.to_f32_lossy().unwrap_or(1.0),
            });
            colors.push(Vec4::new(ch(r), ch(g), ch(b), a.unwrap_or(1.0)));
        }
    }
    let mut indices = Vec::new();
    if let Some(faces) = ply.payload.get("face") {
        for (i, face) in faces.iter().enumerate() {
            let list = face
                .get("vertex_indices")
                .or_else(|| face.get("vertex_index"))
                .and_then(Property::to_u32_list)
                .ok_or_else(|| {
                    Error::invalid(path, format!("face {i}"), "has no vertex_indices list")
                })?;
            super::fan(&list, &mut indices);
        }
    }
    if indices.is_empty() {
        return Err(Error::invalid(
            path,
            "element 'face'",
            "no faces (point clouds are not drawn)",
        ));
    }
    let n = positions.len();
    let mut m = Mesh {
        name: String::new(),
        positions,
        normals: (normals.len() == n).then_some(normals),
        uvs: if uvs.len() == n {
            vec![uvs]
        } else {
            Vec::new()
        },
        colors: (colors.len() == n && n > 0).then_some(colors),
        tangents: None,
        indices,
    };
    m.validate()
        .map_err(|p| Error::invalid(path, "faces", p.to_string()))?;
    m.ensure_normals();
    Ok(Loaded {
        scene: super::single_scene(super::named(m, path, "ply")),
        warnings,
    })
}

/// Header keywords of the PLY format.
const KEYWORDS: &[&str] = &[
    "ply",
    "format",
    "comment",
    "obj_info",
    "element",
    "property",
    "end_header",
];

/// Some exporters write free text in the header without `comment` (Blender 2.47's
/// "Created by Blender3D …" line, for one). Such lines are turned into comments, with a warning,
/// rather than refusing the file.
fn repair_header(bytes: Vec<u8>, path: &Path, warnings: &mut Vec<String>) -> Vec<u8> {
    let Some(end) = bytes.windows(10).position(|w| w == b"end_header") else {
        return bytes;
    };
    let header = String::from_utf8_lossy(&bytes[..end]).into_owned();
    let mut fixed = String::with_capacity(header.len() + 64);
    let mut changed = false;
    for (n, line) in header.split_inclusive('\n').enumerate() {
        let first = line.split_whitespace().next().unwrap_or("");
        if !first.is_empty() && !KEYWORDS.contains(&first) {
            warnings.push(format!(
                "{}: header line {} is not a PLY keyword line; read as a comment",
                path.display(),
                n + 1
            ));
            fixed.push_str("comment ");
            changed = true;
        }
        fixed.push_str(line);
    }
    if !changed {
        return bytes;
    }
    let mut out = fixed.into_bytes();
    out.extend_from_slice(&bytes[end..]);
    out
}

/// Refuses headers whose element counts could not fit in the file (each element takes at least
/// one byte per property in binary and two in ASCII), before the parser sees them.
fn check_header_counts(bytes: &[u8], path: &Path, limits: &Limits) -> Result<()> {
    let end = bytes
        .windows(10)
        .position(|w| w == b"end_header")
        .ok_or_else(|| Error::invalid(path, "header", "no 'end_header' line"))?;
    let header = String::from_utf8_lossy(&bytes[..end]);
    let body = (bytes.len() - end) as u64;
    let mut total: u64 = 0;
    let mut props_of_last = 0u64;
    let mut counts: Vec<(u64, u64)> = Vec::new();
    for line in header.lines() {
        let t: Vec<&str> = line.split_whitespace().collect();
        match t.first().copied() {
            Some("element") => {
                if let Some(c) = t.get(2).and_then(|c| c.parse::<u64>().ok()) {
                    if c > limits.max_elements {
                        return Err(Error::limit(
                            path,
                            format!("element '{}' count {c}", t[1]),
                            limits.max_elements,
                        ));
                    }
                    if let Some(last) = counts.last_mut() {
                        last.1 = props_of_last;
                    }
                    counts.push((c, 0));
                    props_of_last = 0;
                }
            }
            Some("property") => props_of_last += 1,
            _ => {}
        }
    }
    if let Some(last) = counts.last_mut() {
        last.1 = props_of_last;
    }
    for (c, p) in counts {
        total = total.saturating_add(c.saturating_mul(p.max(1)));
    }
    if total > body {
        return Err(Error::limit(
            path,
            format!("header's element counts ({total} values at least) for {body} bytes of data"),
            "what the file can hold",
        ));
    }
    Ok(())
}
