//! PLY (ASCII, binary little- and big-endian), read by our own parser: `vertex` elements with
//! x, y, z and optionally nx, ny, nz, texture coordinates (u/v, s/t or texture_u/texture_v)
//! and red/green/blue[/alpha] colours (8-bit values are sRGB-decoded); `face` elements with a
//! `vertex_indices` (or `vertex_index`) list, fan-triangulated; other elements are skipped.
//! The header's counts are checked against the file's size before anything is allocated, and
//! every read is bounds-checked: a short or malformed file is an error naming the element.

use super::{Limits, Loaded};
use crate::math::{srgb_to_linear, Vec2, Vec3, Vec4};
use crate::mesh::Mesh;
use crate::{Error, Result};
use rayon::prelude::*;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(Clone, Copy, Debug, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
}

#[derive(Clone, Debug)]
struct Prop {
    name: String,
    /// The count's type for a list property.
    list: Option<Scalar>,
    ty: Scalar,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Prop>,
}

#[derive(Clone, Copy, PartialEq)]
enum Format {
    Ascii,
    Le,
    Be,
}

/// Reads the body one value at a time, in the file's format.
struct Reader<'a> {
    data: &'a [u8],
    at: usize,
    format: Format,
}

impl Reader<'_> {
    /// The next value as f64, or None at the end of the data or on a malformed number.
    #[inline]
    fn next(&mut self, ty: Scalar) -> Option<f64> {
        if self.format == Format::Ascii {
            let d = self.data;
            let mut i = self.at;
            while i < d.len() && d[i].is_ascii_whitespace() {
                i += 1;
            }
            let start = i;
            while i < d.len() && !d[i].is_ascii_whitespace() {
                i += 1;
            }
            self.at = i;
            if start == i {
                return None;
            }
            let tok = std::str::from_utf8(&d[start..i]).ok()?;
            return match ty {
                Scalar::F32 | Scalar::F64 => tok.parse::<f64>().ok(),
                _ => tok
                    .parse::<i64>()
                    .ok()
                    .map(|v| v as f64)
                    .or_else(|| tok.parse::<f64>().ok()),
            };
        }
        let n = ty.size();
        let b = self.data.get(self.at..self.at + n)?;
        self.at += n;
        let le = self.format == Format::Le;
        macro_rules! get {
            ($t:ty, $k:expr) => {{
                let arr: [u8; $k] = b.try_into().ok()?;
                (if le {
                    <$t>::from_le_bytes(arr)
                } else {
                    <$t>::from_be_bytes(arr)
                }) as f64
            }};
        }
        Some(match ty {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => get!(i16, 2),
            Scalar::U16 => get!(u16, 2),
            Scalar::I32 => get!(i32, 4),
            Scalar::U32 => get!(u32, 4),
            Scalar::F32 => get!(f32, 4),
            Scalar::F64 => get!(f64, 8),
        })
    }
}

fn parse_header(text: &str, path: &Path) -> Result<(Format, Vec<Element>)> {
    let bad = |line: usize, what: &str| {
        Error::invalid(path, format!("header line {line}"), what.to_string())
    };
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let t: Vec<&str> = line.split_whitespace().collect();
        match t.first().copied() {
            Some("format") => {
                format = Some(match t.get(1).copied() {
                    Some("ascii") => Format::Ascii,
                    Some("binary_little_endian") => Format::Le,
                    Some("binary_big_endian") => Format::Be,
                    _ => return Err(bad(n + 1, "unknown format")),
                })
            }
            Some("element") => {
                let (Some(name), Some(count)) =
                    (t.get(1), t.get(2).and_then(|c| c.parse::<usize>().ok()))
                else {
                    return Err(bad(n + 1, "an element needs a name and a count"));
                };
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    props: Vec::new(),
                });
            }
            Some("property") => {
                let Some(el) = elements.last_mut() else {
                    return Err(bad(n + 1, "a property before any element"));
                };
                let prop = if t.get(1) == Some(&"list") {
                    match (
                        t.get(2).and_then(|s| Scalar::parse(s)),
                        t.get(3).and_then(|s| Scalar::parse(s)),
                        t.get(4),
                    ) {
                        (Some(c), Some(ty), Some(name)) => Prop {
                            name: name.to_string(),
                            list: Some(c),
                            ty,
                        },
                        _ => return Err(bad(n + 1, "a malformed list property")),
                    }
                } else {
                    match (t.get(1).and_then(|s| Scalar::parse(s)), t.get(2)) {
                        (Some(ty), Some(name)) => Prop {
                            name: name.to_string(),
                            list: None,
                            ty,
                        },
                        _ => return Err(bad(n + 1, "a malformed property")),
                    }
                };
                el.props.push(prop);
            }
            _ => {}
        }
    }
    let format = format.ok_or_else(|| Error::invalid(path, "header", "no 'format' line"))?;
    Ok((format, elements))
}

pub fn load(path: &Path, limits: &Limits) -> Result<Loaded> {
    let bytes = super::read_file(path, 1 << 32)?;
    check_header_counts(&bytes, path, limits)?;
    let mut warnings = Vec::new();
    let bytes = repair_header(bytes, path, &mut warnings);
    if !bytes.starts_with(b"ply") {
        return Err(Error::invalid(path, "header", "does not start with 'ply'"));
    }
    let end = bytes
        .windows(10)
        .position(|w| w == b"end_header")
        .ok_or_else(|| Error::invalid(path, "header", "no 'end_header' line"))?;
    // The body starts after the end_header line's newline (\n or \r\n).
    let mut body = end + 10;
    while body < bytes.len() && (bytes[body] == b'\r' || bytes[body] == b' ') {
        body += 1;
    }
    if body < bytes.len() && bytes[body] == b'\n' {
        body += 1;
    }
    let header = String::from_utf8_lossy(&bytes[..end]).into_owned();
    let (format, elements) = parse_header(&header, path)?;
    let mut r = Reader {
        data: &bytes,
        at: body,
        format,
    };
    let (mut positions, mut normals, mut uvs, mut colors) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut indices: Vec<[u32; 3]> = Vec::new();
    let mut fanned = super::polygon::Fanned::default();
    let mut saw_vertex = false;
    let mut list: Vec<u32> = Vec::new();
    for el in &elements {
        let short = |i: usize| {
            Error::invalid(
                path,
                format!("element '{}' {i}", el.name),
                "the data ends early or a value is malformed",
            )
        };
        let find = |names: &[&str]| {
            el.props
                .iter()
                .position(|p| p.list.is_none() && names.contains(&p.name.as_str()))
        };
        if el.name == "vertex" {
            saw_vertex = true;
            let (Some(ix), Some(iy), Some(iz)) = (find(&["x"]), find(&["y"]), find(&["z"])) else {
                return Err(Error::invalid(path, "element 'vertex'", "lacks x, y or z"));
            };
            let nrm = (find(&["nx"]), find(&["ny"]), find(&["nz"]));
            let uv = [("u", "v"), ("s", "t"), ("texture_u", "texture_v")]
                .iter()
                .find_map(|(a, b)| Some((find(&[a])?, find(&[b])?)));
            let rgb = (find(&["red"]), find(&["green"]), find(&["blue"]));
            let alpha = find(&["alpha"]);
            positions.reserve(el.count);
            let mut vals = vec![0.0f64; el.props.len()];
            // The usual binary layout, every property a little-endian float: read records
            // directly (the same values as the general loop below, faster).
            let all_f32 = format == Format::Le
                && el
                    .props
                    .iter()
                    .all(|p| p.list.is_none() && p.ty == Scalar::F32);
            let rec = el.props.len() * 4;
            if all_f32 {
                // The whole block at once, record by record in parallel.
                let len = el.count.saturating_mul(rec);
                let block = bytes
                    .get(r.at..r.at.saturating_add(len))
                    .ok_or_else(|| short(bytes.len().saturating_sub(r.at) / rec.max(1)))?;
                let f = |b: &[u8], k: usize| {
                    f32::from_le_bytes(b[4 * k..4 * k + 4].try_into().unwrap_or([0; 4]))
                };
                let recs = || block.par_chunks_exact(rec.max(1));
                positions.par_extend(recs().map(|b| Vec3::new(f(b, ix), f(b, iy), f(b, iz))));
                if let (Some(a), Some(b), Some(c)) = nrm {
                    normals.par_extend(recs().map(|r| Vec3::new(f(r, a), f(r, b), f(r, c))));
                }
                if let Some((a, b)) = uv {
                    uvs.par_extend(recs().map(|r| Vec2::new(f(r, a), f(r, b))));
                }
                if let (Some(a), Some(b), Some(c)) = rgb {
                    colors.par_extend(recs().map(|r| {
                        Vec4::new(f(r, a), f(r, b), f(r, c), alpha.map_or(1.0, |k| f(r, k)))
                    }));
                }
                r.at += len;
                continue;
            }
            for i in 0..el.count {
                for (k, p) in el.props.iter().enumerate() {
                    match p.list {
                        None => vals[k] = r.next(p.ty).ok_or_else(|| short(i))?,
                        Some(ct) => {
                            let c = r.next(ct).ok_or_else(|| short(i))?;
                            for _ in 0..(c.clamp(0.0, 1e9) as usize) {
                                r.next(p.ty).ok_or_else(|| short(i))?;
                            }
                        }
                    }
                }
                positions.push(Vec3::new(vals[ix] as f32, vals[iy] as f32, vals[iz] as f32));
                if let (Some(a), Some(b), Some(c)) = nrm {
                    normals.push(Vec3::new(vals[a] as f32, vals[b] as f32, vals[c] as f32));
                }
                if let Some((a, b)) = uv {
                    uvs.push(Vec2::new(vals[a] as f32, vals[b] as f32));
                }
                if let (Some(a), Some(b), Some(c)) = rgb {
                    let ch = |k: usize| {
                        if el.props[k].ty == Scalar::U8 {
                            srgb_to_linear(vals[k] as f32 / 255.0)
                        } else {
                            vals[k] as f32
                        }
                    };
                    let al = alpha.map(|k| {
                        if el.props[k].ty == Scalar::U8 {
                            vals[k] as f32 / 255.0
                        } else {
                            vals[k] as f32
                        }
                    });
                    colors.push(Vec4::new(ch(a), ch(b), ch(c), al.unwrap_or(1.0)));
                }
            }
        } else if el.name == "face" {
            let li = el.props.iter().position(|p| {
                p.list.is_some() && (p.name == "vertex_indices" || p.name == "vertex_index")
            });
            if li.is_none() && el.count > 0 {
                return Err(Error::invalid(path, "face 0", "has no vertex_indices list"));
            }
            indices.reserve(el.count);
            // The usual binary face: one list of a uchar count and 32-bit indices, triangles.
            let tri_fast = format == Format::Le
                && el.props.len() == 1
                && el.props[0].list == Some(Scalar::U8)
                && matches!(el.props[0].ty, Scalar::I32 | Scalar::U32);
            // All of them triangles (every count byte 3): the whole block in parallel, in one
            // pass that converts each record straight into the index array (no intermediate
            // copy) and notes whether a count byte was not 3 or an index negative; only then
            // is the block looked at again.
            let block = bytes.get(r.at..r.at.saturating_add(el.count.saturating_mul(13)));
            if let Some(block) = block.filter(|_| tri_fast) {
                if (indices.len() + el.count) as u64 > limits.element_cap() {
                    return Err(Error::limit(
                        path,
                        format!("more than {} triangles", limits.element_cap()),
                        limits.element_limit(),
                    ));
                }
                let idx = |b: &[u8], k: usize| {
                    u32::from_le_bytes(b[1 + 4 * k..5 + 4 * k].try_into().unwrap_or([0; 4]))
                };
                let signed = el.props[0].ty == Scalar::I32;
                let (not_3, negative) = (AtomicBool::new(false), AtomicBool::new(false));
                let at = indices.len();
                indices.par_extend(block.par_chunks_exact(13).map(|b| {
                    let t = [idx(b, 0), idx(b, 1), idx(b, 2)];
                    if b[0] != 3 {
                        not_3.store(true, Ordering::Relaxed);
                    }
                    if signed && t.iter().any(|&v| v > i32::MAX as u32) {
                        negative.store(true, Ordering::Relaxed);
                    }
                    t
                }));
                if !not_3.into_inner() {
                    if negative.into_inner() {
                        let i = indices[at..]
                            .par_iter()
                            .position_first(|t| t.iter().any(|&v| v > i32::MAX as u32))
                            .unwrap_or(0);
                        return Err(Error::invalid(
                            path,
                            format!("face {i}"),
                            "negative vertex index",
                        ));
                    }
                    r.at += block.len();
                    continue;
                }
                // Not all triangles: the record-by-record loop below reads them.
                indices.truncate(at);
            }
            for i in 0..el.count {
                if tri_fast && bytes.get(r.at) == Some(&3) {
                    let b = bytes.get(r.at + 1..r.at + 13).ok_or_else(|| short(i))?;
                    let idx = |k: usize| {
                        u32::from_le_bytes(b[4 * k..4 * k + 4].try_into().unwrap_or([0; 4]))
                    };
                    let t = [idx(0), idx(1), idx(2)];
                    if el.props[0].ty == Scalar::I32 && t.iter().any(|&v| v > i32::MAX as u32) {
                        return Err(Error::invalid(
                            path,
                            format!("face {i}"),
                            "negative vertex index",
                        ));
                    }
                    indices.push(t);
                    r.at += 13;
                    continue;
                }
                for (k, p) in el.props.iter().enumerate() {
                    match p.list {
                        None => {
                            r.next(p.ty).ok_or_else(|| short(i))?;
                        }
                        Some(ct) => {
                            let c = r.next(ct).ok_or_else(|| short(i))?;
                            if !(0.0..=1e6).contains(&c) {
                                return Err(Error::invalid(
                                    path,
                                    format!("face {i}"),
                                    format!("list length {c}"),
                                ));
                            }
                            list.clear();
                            for _ in 0..c as usize {
                                let v = r.next(p.ty).ok_or_else(|| short(i))?;
                                if Some(k) == li {
                                    if !(0.0..=u32::MAX as f64).contains(&v) {
                                        return Err(Error::invalid(
                                            path,
                                            format!("face {i}"),
                                            format!("vertex index {v}"),
                                        ));
                                    }
                                    list.push(v as u32);
                                }
                            }
                            if Some(k) == li {
                                fanned.fan(&list, &mut indices);
                                // The limit counts what the faces become: a face of n
                                // vertices is n − 2 triangles.
                                if indices.len() as u64 > limits.element_cap() {
                                    return Err(Error::limit(
                                        path,
                                        format!(
                                            "more than {} triangles (face {i})",
                                            limits.element_cap()
                                        ),
                                        limits.element_limit(),
                                    ));
                                }
                            }
                        }
                    }
                }
            }
        } else {
            // Skip other elements value by value.
            for i in 0..el.count {
                for p in &el.props {
                    match p.list {
                        None => {
                            r.next(p.ty).ok_or_else(|| short(i))?;
                        }
                        Some(ct) => {
                            let c = r.next(ct).ok_or_else(|| short(i))?;
                            for _ in 0..(c.clamp(0.0, 1e9) as usize) {
                                r.next(p.ty).ok_or_else(|| short(i))?;
                            }
                        }
                    }
                }
            }
        }
    }
    if !saw_vertex {
        return Err(Error::invalid(path, "element 'vertex'", "missing"));
    }
    if indices.is_empty() {
        return Err(Error::invalid(
            path,
            "element 'face'",
            "no faces (point clouds are not drawn)",
        ));
    }
    let n = positions.len();
    // Concave faces (fanned as they were read) ear-clipped in their planes.
    fanned.reclip(&positions, &mut indices);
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
    if limits.make_normals {
        m.ensure_creased_normals(limits.crease_angle_deg);
    }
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
                    if c > limits.element_cap() {
                        return Err(Error::limit(
                            path,
                            format!("element '{}' count {c}", t[1]),
                            limits.element_limit(),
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

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, bytes: &[u8]) -> std::path::PathBuf {
        let p = std::env::temp_dir().join(format!("tessera-ply-{}-{name}", std::process::id()));
        std::fs::write(&p, bytes).unwrap();
        p
    }

    fn mesh(l: &Loaded) -> &Mesh {
        &l.scene.nodes[l.scene.roots[0]].primitives[0].mesh
    }

    #[test]
    fn ascii_binary_le_and_be_read_the_same_quad() {
        let header = |fmt: &str| {
            format!(
                "ply\nformat {fmt} 1.0\ncomment a quad\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement material 1\nproperty list uchar float values\nelement face 1\nproperty uchar flags\nproperty list uchar int vertex_indices\nend_header\n"
            )
        };
        let verts = [
            [0.0f32, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let mut ascii = header("ascii");
        for v in &verts {
            ascii.push_str(&format!("{} {} {} 255 128 0\n", v[0], v[1], v[2]));
        }
        ascii.push_str("2 0.5 0.25\n7 4 0 1 2 3\n");
        let bin = |le: bool| {
            let mut b = header(if le {
                "binary_little_endian"
            } else {
                "binary_big_endian"
            })
            .into_bytes();
            for v in &verts {
                for c in v {
                    b.extend(if le { c.to_le_bytes() } else { c.to_be_bytes() });
                }
                b.extend([255u8, 128, 0]);
            }
            b.push(2);
            for f in [0.5f32, 0.25] {
                b.extend(if le { f.to_le_bytes() } else { f.to_be_bytes() });
            }
            b.push(7);
            b.push(4);
            for i in [0i32, 1, 2, 3] {
                b.extend(if le { i.to_le_bytes() } else { i.to_be_bytes() });
            }
            b
        };
        for (name, bytes) in [
            ("a.ply", ascii.into_bytes()),
            ("le.ply", bin(true)),
            ("be.ply", bin(false)),
        ] {
            let l = load(&write(name, &bytes), &Limits::default()).unwrap();
            let m = mesh(&l);
            assert_eq!(m.positions.len(), 4, "{name}");
            assert_eq!(m.positions[2], Vec3::new(1.0, 1.0, 0.0), "{name}");
            assert_eq!(m.indices, vec![[0, 1, 2], [0, 2, 3]], "{name}");
            let c = m.colors.as_ref().unwrap()[0];
            assert!((c.x - 1.0).abs() < 1e-6 && c.z == 0.0, "{name}: {c}");
        }
    }

    /// The one-pass reading of binary triangle faces: a block with a quad among its
    /// triangles is read again record by record (the quad fanned), and a negative index is
    /// reported with its face, whichever way the block was read.
    #[test]
    fn binary_triangle_blocks_fall_back_and_report_negative_indices() {
        let file = |faces: &[&[i32]]| {
            let mut b = format!(
                "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
                faces.len()
            )
            .into_bytes();
            for v in [
                [0.0f32, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
            ] {
                v.iter().for_each(|c| b.extend(c.to_le_bytes()));
            }
            for f in faces {
                b.push(f.len() as u8);
                f.iter().for_each(|i| b.extend(i.to_le_bytes()));
            }
            b
        };
        let tris = load(
            &write("tris.ply", &file(&[&[0, 1, 2], &[0, 2, 3]])),
            &Limits::default(),
        );
        assert_eq!(mesh(&tris.unwrap()).indices, vec![[0, 1, 2], [0, 2, 3]]);
        let mixed = file(&[&[0, 1, 2], &[0, 1, 2, 3], &[1, 2, 3]]);
        let l = load(&write("mixed.ply", &mixed), &Limits::default()).unwrap();
        assert_eq!(
            mesh(&l).indices,
            vec![[0, 1, 2], [0, 1, 2], [0, 2, 3], [1, 2, 3]]
        );
        for (name, faces) in [
            ("neg.ply", file(&[&[0, 1, 2], &[0, -1, 2], &[1, 2, 3]])),
            (
                "negmixed.ply",
                file(&[&[0, 1, 2, 3], &[0, -1, 2], &[1, 2, 3]]),
            ),
        ] {
            let e = load(&write(name, &faces), &Limits::default())
                .err()
                .unwrap();
            let msg = e.to_string();
            assert!(
                msg.contains("face 1") && msg.contains("negative"),
                "{name}: {msg}"
            );
        }
    }

    #[test]
    fn the_limit_counts_triangles_not_faces() {
        // Two faces of six vertices are eight triangles: over a limit of six, though the file
        // has six vertices and two faces.
        let h = "ply\nformat ascii 1.0\nelement vertex 6\nproperty float x\nproperty float y\nproperty float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n";
        let body = "0 0 0\n1 0 0\n2 1 0\n1 2 0\n0 2 0\n-1 1 0\n6 0 1 2 3 4 5\n6 5 4 3 2 1 0\n";
        let p = write("hex.ply", format!("{h}{body}").as_bytes());
        let small = Limits {
            max_elements: 6,
            ..Limits::default()
        };
        let e = load(&p, &small).unwrap_err().to_string();
        assert!(e.contains("more than 6 triangles"), "{e}");
        assert_eq!(
            mesh(&load(&p, &Limits::default()).unwrap()).indices.len(),
            8
        );
    }

    #[test]
    fn short_data_and_bad_indices_are_errors_naming_the_element() {
        let h = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
        let e = load(
            &write("short.ply", format!("{h}0 0 0\n1 0 0\n").as_bytes()),
            &Limits::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("element 'vertex' 2"), "{e}");
        let e = load(
            &write(
                "idx.ply",
                format!("{h}0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n").as_bytes(),
            ),
            &Limits::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("vertex index 7") || e.contains("only 3 vertices"),
            "{e}"
        );
        let e = load(
            &write(
                "neg.ply",
                format!("{h}0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n").as_bytes(),
            ),
            &Limits::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("face 0"), "{e}");
        // The binary triangle block read at once: a negative index names its face.
        let hb = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 3\nproperty list uchar int vertex_indices\nend_header\n";
        let mut bytes = hb.as_bytes().to_vec();
        for v in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            bytes.extend(v.iter().flat_map(|x| x.to_le_bytes()));
        }
        for t in [[0i32, 1, 2], [2, 1, -1], [0, 2, 1]] {
            bytes.push(3);
            bytes.extend(t.iter().flat_map(|x| x.to_le_bytes()));
        }
        let e = load(&write("negbin.ply", &bytes), &Limits::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("face 1") && e.contains("negative"), "{e}");
    }
}
