//! Wavefront OBJ with MTL materials (through `tobj`): polygons triangulated, one mesh per
//! object/group and material. MTL: `Kd` → diffuse colour, `Ks` → specular colour c_p, `Ns` →
//! Phong exponent p, `map_Kd` → diffuse texture (sRGB), `d` → alpha. OBJ texture coordinates
//! already have v up, as ours do. Kd values are taken as linear.

use super::{Limits, Loaded};
use crate::math::{Vec2, Vec3, Vec4};
use crate::mesh::Mesh;
use crate::scene::{Material, Primitive, ShadingModel, TextureBinding};
use crate::texture::{DownsampleFilter, Filter, MipMap, Sampler, Wrap};
use crate::{Error, Result};
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

/// Largest OBJ file we read (4 GiB).
const MAX_FILE: u64 = 1 << 32;

pub fn load(path: &Path, limits: &Limits) -> Result<Loaded> {
    let bytes = super::read_file(path, MAX_FILE)?;
    let (mut text, fallback) = decode_text(&bytes).map_err(|p| Error::invalid(path, "file", p))?;
    let mut warnings: Vec<String> = fallback
        .into_iter()
        .map(|w| format!("{}: {w}", path.display()))
        .collect();
    let dropped = name_empty_usemtl(&mut text);
    if dropped > 0 {
        warnings.push(format!(
            "{}: {dropped} 'usemtl' line(s) without a name: the MTL's unnamed material, if any, else the default material, is used there",
            path.display()
        ));
    }
    if let Err((line, problem)) = check_face_indices(&text) {
        return Err(Error::invalid(path, format!("line {line}"), problem));
    }
    let lines_and_points = super::obj_lines::take_lines_and_points(&mut text)
        .map_err(|(line, problem)| Error::invalid(path, format!("line {line}"), problem))?;
    let opts = tobj::LoadOptions {
        single_index: true,
        // Polygons are triangulated here (ear clipping where concave), not fanned by tobj.
        triangulate: false,
        ignore_points: true,
        ignore_lines: true,
    };
    // `mtllib` files are found through our reference rules (confined to the OBJ's folder)
    // and checked before tobj parses them; what goes wrong there becomes a warning.
    let mtl_problems = std::cell::RefCell::new(Vec::new());
    let load_mtl = |name: &Path| -> tobj::MTLLoadResult {
        let reference = name.to_string_lossy();
        let fail = |msg: String| {
            mtl_problems.borrow_mut().push(msg);
            Err(tobj::LoadError::OpenFileFailed)
        };
        let file = match super::refs::resolve(path, "mtllib", &reference, limits) {
            Ok(f) => f,
            Err(e) => return fail(e.to_string()),
        };
        let mtl_text = match super::read_file(&file, MAX_FILE)
            .and_then(|b| decode_text(&b).map_err(|p| Error::invalid(&file, "file", p)))
            .map(|(t, _)| t)
        {
            Ok(t) => t,
            Err(e) => return fail(e.to_string()),
        };
        let mtl_text = match normalize_mtl(&mtl_text) {
            Ok(t) => t,
            Err((line, problem)) => {
                return fail(format!("{}: line {line}: {problem}", file.display()))
            }
        };
        tobj::load_mtl_buf(&mut mtl_text.as_bytes())
            .or_else(|e| fail(format!("{}: {}", file.display(), obj_error(&e))))
    };
    let (models, mtl) = tobj::load_obj_buf(&mut text.as_bytes(), &opts, load_mtl).map_err(|e| {
        match locate_obj_error(&text) {
            Some((line, problem)) => Error::invalid(path, format!("line {line}"), problem),
            None => Error::invalid(path, "OBJ data", obj_error(&e)),
        }
    })?;
    let mats: Vec<tobj::Material> = match mtl {
        Ok(m) => m,
        Err(e) => {
            let problems = mtl_problems.borrow();
            let why = if problems.is_empty() {
                obj_error(&e)
            } else {
                problems.join("; ")
            };
            warnings.push(format!("{}: materials not loaded: {why}", path.display()));
            Vec::new()
        }
    };
    let mut textures: HashMap<String, Option<(Arc<MipMap>, std::path::PathBuf)>> = HashMap::new();
    let mut materials = Vec::new();
    for m in &mats {
        let mut mat = Material {
            name: m.name.clone(),
            model: ShadingModel::BlinnPhong,
            ..Default::default()
        };
        if let Some(kd) = m.diffuse {
            mat.base_color = Vec3::from_array(kd).extend(1.0);
        }
        if let Some(d) = m.dissolve {
            mat.base_color.w = d;
        }
        mat.specular = m.specular.map(Vec3::from_array).unwrap_or(Vec3::ZERO);
        if let Some(ns) = m.shininess {
            mat.shininess = ns.max(1.0);
        }
        if let Some(map) = &m.diffuse_texture {
            let tex = textures.entry(map.clone()).or_insert_with(|| {
                let file = super::refs::resolve(
                    path,
                    &format!("material '{}' map_Kd", m.name),
                    map,
                    limits,
                );
                match file.and_then(|file| {
                    super::image::read_texture(&file, true, limits, &mut warnings)
                        .map(|t| (t, file))
                }) {
                    Ok((t, file)) => Some((
                        Arc::new(MipMap::new(
                            t,
                            DownsampleFilter::Box,
                            (Wrap::Repeat, Wrap::Repeat),
                        )),
                        file,
                    )),
                    Err(e) => {
                        warnings.push(format!("material '{}': texture not loaded: {e}", m.name));
                        None
                    }
                }
            });
            if let Some((t, file)) = tex {
                // A texture replaces Kd rather than tinting it, as most OBJ exporters intend.
                mat.base_color = Vec4::new(1.0, 1.0, 1.0, mat.base_color.w);
                let mut b =
                    TextureBinding::new(t.clone(), Sampler::new(Filter::Trilinear, Wrap::Repeat));
                b.source = Some(file.clone());
                mat.base_color_texture = Some(b);
            }
        }
        materials.push(Arc::new(mat));
    }
    let default = Arc::new(Material::default());
    let mut prims = Vec::new();
    for (mi, model) in models.iter().enumerate() {
        let mesh = &model.mesh;
        let element = format!("object {mi} ('{}')", model.name);
        let n = mesh.positions.len() / 3;
        if n as u64 > limits.element_cap() || (mesh.indices.len() / 3) as u64 > limits.element_cap()
        {
            return Err(Error::limit(
                path,
                format!("{element} size"),
                limits.element_limit(),
            ));
        }
        let positions: Vec<Vec3> = mesh
            .positions
            .chunks_exact(3)
            .map(|p| Vec3::new(p[0], p[1], p[2]))
            .collect();
        let normals = (mesh.normals.len() == mesh.positions.len() && !mesh.normals.is_empty())
            .then(|| {
                mesh.normals
                    .chunks_exact(3)
                    .map(|p| Vec3::new(p[0], p[1], p[2]))
                    .collect()
            });
        let uvs = if mesh.texcoords.len() / 2 == n && n > 0 {
            vec![mesh
                .texcoords
                .chunks_exact(2)
                .map(|t| Vec2::new(t[0], t[1]))
                .collect()]
        } else {
            Vec::new()
        };
        let colors = (mesh.vertex_color.len() == mesh.positions.len() && n > 0).then(|| {
            mesh.vertex_color
                .chunks_exact(3)
                .map(|c| Vec4::new(c[0], c[1], c[2], 1.0))
                .collect()
        });
        let indices: Vec<[u32; 3]> = if mesh.face_arities.is_empty() {
            mesh.indices
                .chunks_exact(3)
                .map(|c| [c[0], c[1], c[2]])
                .collect()
        } else {
            let mut out = Vec::with_capacity(mesh.indices.len() / 3);
            let mut at = 0;
            for &k in &mesh.face_arities {
                let k = k as usize;
                let Some(poly) = mesh.indices.get(at..at + k) else {
                    break;
                };
                super::polygon::triangulate(poly, &positions, &mut out);
                at += k;
            }
            out
        };
        if indices.is_empty() {
            continue;
        }
        let mut m = Mesh {
            name: model.name.clone(),
            positions,
            normals,
            uvs,
            colors,
            tangents: None,
            indices,
        };
        m.validate()
            .map_err(|p| Error::invalid(path, &element, p.to_string()))?;
        if limits.make_normals {
            m.ensure_creased_normals(limits.crease_angle_deg);
        }
        let material = mesh
            .material_id
            .and_then(|i| materials.get(i).cloned())
            .unwrap_or_else(|| default.clone());
        prims.push(Primitive {
            mesh: Arc::new(m),
            material,
        });
    }
    let (polylines, mut points) = (lines_and_points.polylines, lines_and_points.points);
    if prims.is_empty() && polylines.is_empty() && points.is_empty() {
        // Vertices and no elements (as point-cloud exporters write them): the vertices are
        // the points.
        points = lines_and_points
            .vertices
            .into_iter()
            .filter(|p| p.is_finite())
            .map(|p| (p, None))
            .collect();
        if points.is_empty() {
            return Err(Error::invalid(
                path,
                "file",
                "contains no vertices, faces, lines or points",
            ));
        }
    }
    // A line or point takes the diffuse colour of its `usemtl` material, else light grey.
    let colour = |name: &Option<String>| {
        name.as_ref()
            .and_then(|n| mats.iter().find(|m| &m.name == n))
            .and_then(|m| m.diffuse)
            .map_or(Vec3::splat(0.8), Vec3::from_array)
    };
    let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("obj");
    let mut scene = super::single_node_scene(name, prims);
    scene.polylines = polylines
        .into_iter()
        .map(|(v, m)| (v, colour(&m)))
        .collect();
    scene.points = points.into_iter().map(|(p, m)| (p, colour(&m))).collect();
    Ok(Loaded { scene, warnings })
}

/// Every `f` line has three or more corners, and every index is a number tobj's own checks
/// handle: at most 2^32 in magnitude. (tobj multiplies an index by its component count before
/// its bounds check, so an index near 2^64/3 would wrap and read another vertex's normal.)
/// Returns the first bad line (1-based) and the problem.
fn check_face_indices(text: &str) -> std::result::Result<(), (usize, String)> {
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("");
        let mut tokens = line.split_whitespace();
        if tokens.next() != Some("f") {
            continue;
        }
        let corners = tokens.clone().count();
        if corners < 3 {
            return Err((
                n + 1,
                format!("a face needs three or more vertices, this one has {corners}"),
            ));
        }
        for corner in tokens {
            for index in corner.split('/').filter(|s| !s.is_empty()) {
                let digits = index.strip_prefix('-').unwrap_or(index);
                if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
                    return Err((n + 1, format!("index '{index}' is not a whole number")));
                }
                let in_range = index
                    .parse::<i64>()
                    .is_ok_and(|i| i.unsigned_abs() <= u32::MAX as u64);
                if !in_range {
                    return Err((
                        n + 1,
                        format!("index {index} is past any vertex count (more than 2^32)"),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// The file as text, and a warning if it needed a fallback: UTF-8 (with or without a
/// byte-order mark); UTF-16 with a byte-order mark (some Windows exporters write it),
/// transcoded; anything else read as Latin-1 (every byte is a character; legacy exporters
/// write material and group names in it), with a warning naming the first line that is not
/// UTF-8.
fn decode_text(bytes: &[u8]) -> std::result::Result<(String, Option<String>), String> {
    let utf16 = |be: bool| -> std::result::Result<String, String> {
        let units: Vec<u16> = bytes[2..]
            .chunks_exact(2)
            .map(|c| {
                if be {
                    u16::from_be_bytes([c[0], c[1]])
                } else {
                    u16::from_le_bytes([c[0], c[1]])
                }
            })
            .collect();
        String::from_utf16(&units).map_err(|_| "invalid UTF-16 text".to_string())
    };
    let utf8 = match bytes {
        [0xFE, 0xFF, ..] => return utf16(true).map(|t| (t, None)),
        [0xFF, 0xFE, ..] => return utf16(false).map(|t| (t, None)),
        [0xEF, 0xBB, 0xBF, rest @ ..] => rest,
        _ => bytes,
    };
    match std::str::from_utf8(utf8) {
        Ok(t) => Ok((t.to_owned(), None)),
        Err(e) => {
            if utf8.contains(&0) {
                return Err("binary data, not OBJ text".into());
            }
            let line = utf8[..e.valid_up_to()]
                .iter()
                .filter(|&&b| b == b'\n')
                .count()
                + 1;
            let text: String = utf8.iter().map(|&b| b as char).collect();
            Ok((
                text,
                Some(format!(
                    "line {line} is not UTF-8: the file was read as Latin-1"
                )),
            ))
        }
    }
}

/// The name given to a nameless `newmtl` and `usemtl` (tobj refuses both; Blender writes the
/// pair for an unnamed material), so that the one still refers to the other.
const UNNAMED: &str = "<unnamed>";

/// Names `usemtl` lines without a name [`UNNAMED`]: the faces after them get the MTL file's
/// nameless material if it has one, else the default material. Returns the count renamed.
fn name_empty_usemtl(text: &mut String) -> usize {
    let empty = |l: &str| {
        let mut w = l.split_whitespace();
        w.next() == Some("usemtl") && w.next().is_none()
    };
    let n = text.lines().filter(|l| empty(l)).count();
    if n > 0 {
        *text = text
            .lines()
            .map(|l| {
                if empty(l) {
                    format!("usemtl {UNNAMED}")
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
    }
    n
}

/// The MTL text made safe for tobj, or the first line it would fail on (or panic on: a colour
/// with fewer than three numbers) with the problem. The MTL definition lets a colour give only
/// r (`Ks 0`), meaning g = b = r: those lines are expanded to three numbers here.
fn normalize_mtl(text: &str) -> std::result::Result<String, (usize, String)> {
    let mut out = String::with_capacity(text.len() + 64);
    for (i, line) in text.lines().enumerate() {
        let words: Vec<&str> = line.split_whitespace().collect();
        let number = |k: usize| words.get(k).is_some_and(|w| w.parse::<f32>().is_ok());
        let bad = |what: String| Err((i + 1, format!("{what}: '{}'", excerpt(line))));
        match words.first().copied() {
            Some(key @ ("Ka" | "Kd" | "Ks" | "Ke")) => {
                if number(1) && number(2) && number(3) {
                    out.push_str(line);
                } else if number(1) && words.len() == 2 {
                    out.push_str(&format!("{key} {0} {0} {0}", words[1]));
                } else {
                    return bad(format!("'{key}' needs r, or r g b"));
                }
            }
            Some("newmtl") if words.len() == 1 => out.push_str(&format!("newmtl {UNNAMED}")),
            Some(key @ ("Ns" | "Ni" | "d")) if !number(1) => {
                return bad(format!("'{key}' needs a number"));
            }
            _ => out.push_str(line),
        }
        out.push('\n');
    }
    Ok(out)
}

/// The first line of an OBJ file that is malformed (by the rules tobj applies), with the
/// problem: tobj's own errors carry no line number.
fn locate_obj_error(text: &str) -> Option<(usize, String)> {
    let numbers = |words: &mut std::str::SplitWhitespace, n: usize| {
        words.take(n).filter(|w| w.parse::<f32>().is_ok()).count() == n
    };
    let total = |key: &str| {
        text.lines()
            .filter(|l| l.split_whitespace().next() == Some(key))
            .count()
    };
    let (total_v, total_vt, total_vn) = (total("v"), total("vt"), total("vn"));
    let (mut v, mut vt, mut vn) = (0usize, 0usize, 0usize);
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let bad = |what: &str| Some((i + 1, format!("{what}: '{}'", excerpt(line))));
        match words.next() {
            Some("v") => {
                if !numbers(&mut words, 3) {
                    return bad("a position needs three numbers");
                }
                let rest: Vec<&str> = words.collect();
                match rest.len() {
                    0 => {}
                    1 if rest[0].parse::<f32>().is_ok_and(|w| w != 0.0) => {}
                    1 => return bad("the w of a position must be a non-zero number"),
                    3 => {}
                    _ => return bad("a position has x y z, optionally w or r g b"),
                }
                v += 1;
            }
            Some("vt") => {
                if !numbers(&mut words, 2) {
                    return bad("a texture coordinate needs at least two numbers");
                }
                vt += 1;
            }
            Some("vn") => {
                if !numbers(&mut words, 3) {
                    return bad("a normal needs three numbers");
                }
                vn += 1;
            }
            Some("f") | Some("l") => {
                for corner in words {
                    let parts: Vec<&str> = corner.split('/').collect();
                    if parts.len() > 3 {
                        return bad("a face corner is v, v/vt, v//vn or v/vt/vn");
                    }
                    for (k, part) in parts.iter().enumerate() {
                        if part.is_empty() && k > 0 {
                            continue;
                        }
                        let Ok(x) = part.parse::<i64>() else {
                            return bad("a face corner index is not a whole number");
                        };
                        let (count, so_far, what) = match k {
                            0 => (total_v, v, "vertex"),
                            1 => (total_vt, vt, "texture coordinate"),
                            _ => (total_vn, vn, "normal"),
                        };
                        let ok = if x > 0 {
                            x as u64 <= count as u64
                        } else {
                            x < 0 && x.unsigned_abs() <= so_far as u64
                        };
                        if !ok {
                            return bad(&format!(
                                "face refers to {what} {x}, which does not exist"
                            ));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    None
}

/// A line, shortened for an error message.
fn excerpt(line: &str) -> String {
    let t = line.trim();
    match t.char_indices().nth(60) {
        Some((i, _)) => format!("{}…", &t[..i]),
        None => t.to_string(),
    }
}

fn obj_error(e: &tobj::LoadError) -> String {
    use tobj::LoadError as E;
    match e {
        E::OpenFileFailed => "cannot open the file".into(),
        E::ReadError => "cannot read the file".into(),
        E::UnrecognizedCharacter => "unrecognized character".into(),
        E::PositionParseError => "a 'v' line has a malformed position".into(),
        E::NormalParseError => "a 'vn' line has a malformed normal".into(),
        E::TexcoordParseError => "a 'vt' line has malformed texture coordinates".into(),
        E::FaceParseError => "an 'f' line is malformed".into(),
        E::MaterialParseError => "a material statement is malformed".into(),
        E::InvalidObjectName => "an 'o' line has an invalid name".into(),
        E::FaceVertexOutOfBounds => "a face refers to a vertex that does not exist".into(),
        E::FaceTexCoordOutOfBounds => {
            "a face refers to a texture coordinate that does not exist".into()
        }
        E::FaceNormalOutOfBounds => "a face refers to a normal that does not exist".into(),
        E::FaceColorOutOfBounds => "a face refers to a vertex colour that does not exist".into(),
        E::InvalidLoadOptionConfig => "invalid load options".into(),
        E::GenericFailure => "the file could not be parsed".into(),
        E::InvalidPolygon => "a face has fewer than three vertices".into(),
        #[allow(unreachable_patterns)]
        _ => format!("{e:?}"),
    }
}
