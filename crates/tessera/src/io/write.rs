//! Writing meshes: Wavefront OBJ (with an MTL beside it when there are materials) and ASCII
//! PLY, chosen by extension, each file written atomically like images.
//!
//! OBJ keeps what a repaired mesh has: positions shared by the vertices that a weld merged
//! (`f p/t/n` with separate position, texture and normal indices), the first texture
//! coordinate set, normals, vertex colours (`v x y z r g b`, linear as tessera reads them),
//! groups (`g`) and their materials (`usemtl`, an MTL of `Kd`, `Ks`, `Ns`, `d`, `Ke` and
//! `map_Kd`). A texture read from a file is referred to there; one embedded in a glTF is
//! written as a PNG beside the MTL. PLY has one index per corner, so it writes each vertex
//! with its attributes (colours as 8-bit sRGB, as PLY readers expect) and no materials.

use crate::math::{linear_to_srgb8, Vec3};
use crate::mesh::Mesh;
use crate::output::Clobber;
use crate::scene::material::TextureImage;
use crate::scene::Material;
use crate::{Error, Result};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A named part of a mesh file (an OBJ group) and its material.
#[derive(Clone, Debug, Default)]
pub struct Group {
    pub name: String,
    pub material: Option<Arc<Material>>,
}

/// A mesh and what a file keeps besides its triangles.
#[derive(Clone, Copy, Debug)]
pub struct MeshFile<'a> {
    pub mesh: &'a Mesh,
    /// For each vertex, the index of a position it shares with others (OBJ writes one `v`
    /// per shared position); None: each vertex has its own.
    pub position_of: Option<&'a [u32]>,
    pub groups: &'a [Group],
    /// Each triangle's index into `groups` (empty: no groups).
    pub face_groups: &'a [u32],
}

impl<'a> MeshFile<'a> {
    /// Only the mesh: no groups or materials, no shared positions.
    pub fn plain(mesh: &'a Mesh) -> Self {
        MeshFile {
            mesh,
            position_of: None,
            groups: &[],
            face_groups: &[],
        }
    }
}

/// Writes `mesh` to `path` (.obj or .ply), replacing what was there.
pub fn write_mesh(mesh: &Mesh, path: &Path) -> Result<()> {
    write_mesh_with(mesh, path, Clobber::Replace)
}

/// Writes `mesh` to `path` (.obj or .ply) with the given policy for an existing file.
pub fn write_mesh_with(mesh: &Mesh, path: &Path, clobber: Clobber) -> Result<()> {
    write_mesh_file(&MeshFile::plain(mesh), path, clobber).map(|_| ())
}

/// Writes `file` to `path` (.obj or .ply), and for OBJ with materials its MTL (and embedded
/// textures) beside it, named after it. Returns every path written, the mesh's first. Nothing
/// is left behind when a write fails; with [`Clobber::Refuse`] nothing is written when any
/// of the files exists.
pub fn write_mesh_file(file: &MeshFile, path: &Path, clobber: Clobber) -> Result<Vec<PathBuf>> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    let mut side: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    let text = match ext.as_deref() {
        Some("obj") => {
            let names = material_names(file.groups);
            if !names.is_empty() {
                let mtl = path.with_extension("mtl");
                let text = mtl_text(&names, path, &mut side)?;
                side.insert(0, (mtl, text.into_bytes()));
            }
            obj(file, &names, path)
        }
        Some("ply") => ply(file.mesh),
        _ => {
            return Err(Error::Parameter(format!(
                "mesh output '{}' must end in .obj or .ply",
                path.display()
            )))
        }
    };
    if clobber == Clobber::Refuse {
        crate::output::refuse_existing(path)?;
        for (p, _) in &side {
            crate::output::refuse_existing(p)?;
        }
    }
    let mut written: Vec<PathBuf> = Vec::new();
    let result = side
        .iter()
        .try_for_each(|(p, bytes)| {
            crate::output::write_file(p, clobber, |tmp| {
                std::fs::write(tmp, bytes).map_err(|e| Error::io(p, e))
            })?;
            written.push(p.clone());
            Ok(())
        })
        .and_then(|()| {
            crate::output::write_file(path, clobber, |tmp| {
                std::fs::write(tmp, text.as_bytes()).map_err(|e| Error::io(path, e))
            })
        });
    if let Err(e) = result {
        for p in &written {
            let _ = std::fs::remove_file(p);
        }
        return Err(e);
    }
    written.insert(0, path.to_path_buf());
    Ok(written)
}

/// Each distinct material of the groups (by identity) with a name unique in the MTL: the
/// material's own, spaces replaced, numbered when taken.
fn material_names(groups: &[Group]) -> Vec<(Arc<Material>, String)> {
    let mut out: Vec<(Arc<Material>, String)> = Vec::new();
    for g in groups {
        let Some(m) = &g.material else { continue };
        if out.iter().any(|(o, _)| Arc::ptr_eq(o, m)) {
            continue;
        }
        let base = clean_name(&m.name, "material");
        let mut name = base.clone();
        let mut k = 2;
        while out.iter().any(|(_, n)| *n == name) {
            name = format!("{base}_{k}");
            k += 1;
        }
        out.push((m.clone(), name));
    }
    out
}

/// A name OBJ and MTL can hold: one word.
fn clean_name(name: &str, empty: &str) -> String {
    let n: String = name
        .trim()
        .chars()
        .map(|c| {
            if c.is_whitespace() || c.is_control() {
                '_'
            } else {
                c
            }
        })
        .collect();
    if n.is_empty() {
        empty.into()
    } else {
        n
    }
}

/// The MTL text for the materials; embedded base-colour textures become PNGs in `side`.
fn mtl_text(
    names: &[(Arc<Material>, String)],
    obj_path: &Path,
    side: &mut Vec<(PathBuf, Vec<u8>)>,
) -> Result<String> {
    let dir = obj_path.parent().unwrap_or(Path::new(""));
    let stem = obj_path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "mesh".into());
    // Textures from outside the output's folder are copied beside it (readers, tessera's
    // among them, refuse references that leave a model's folder).
    let mut copies: HashMap<PathBuf, String> = HashMap::new();
    let mut pending: Vec<(PathBuf, PathBuf)> = Vec::new();
    let mut s = String::from("# written by tessera\n");
    for (m, name) in names {
        let c = m.base_color;
        let _ = writeln!(s, "\nnewmtl {name}");
        let _ = writeln!(s, "Kd {} {} {}", c.x, c.y, c.z);
        let sp = m.specular;
        let _ = writeln!(s, "Ks {} {} {}", sp.x, sp.y, sp.z);
        let _ = writeln!(s, "Ns {}", m.shininess);
        if c.w < 1.0 {
            let _ = writeln!(s, "d {}", c.w);
        }
        let e = m.emission;
        if e != Vec3::ZERO {
            let _ = writeln!(s, "Ke {} {} {}", e.x, e.y, e.z);
        }
        let Some(b) = &m.base_color_texture else {
            continue;
        };
        let TextureImage::Flat(mip) = &b.texture else {
            continue;
        };
        let file = match &b.source {
            Some(src) => match relative_under(dir, src) {
                Some(rel) => rel,
                None => copies
                    .entry(src.clone())
                    .or_insert_with(|| {
                        let ext = src
                            .extension()
                            .map(|e| e.to_string_lossy().into_owned())
                            .unwrap_or_else(|| "png".into());
                        let file = format!("{stem}_{name}_Kd.{ext}");
                        pending.push((src.clone(), dir.join(&file)));
                        file
                    })
                    .clone(),
            },
            None => {
                let file = format!("{stem}_{name}_Kd.png");
                side.push((dir.join(&file), png_of(mip.base(), obj_path)?));
                file
            }
        };
        let _ = writeln!(s, "map_Kd {file}");
    }
    for (src, dst) in pending {
        let bytes = std::fs::read(&src).map_err(|e| Error::io(&src, e))?;
        side.push((dst, bytes));
    }
    Ok(s)
}

/// `to` as a relative path from `dir`, when it lies under it.
fn relative_under(dir: &Path, to: &Path) -> Option<String> {
    let canon = |p: &Path| std::fs::canonicalize(p).ok();
    let d = canon(if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    })?;
    let rel = canon(to)?.strip_prefix(&d).ok()?.to_path_buf();
    // MTL separates with '/', whatever the platform.
    let parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    Some(parts.join("/"))
}

/// A texture's texels as an sRGB PNG (alpha linear), top row first.
fn png_of(t: &crate::texture::Texture, for_path: &Path) -> Result<Vec<u8>> {
    let (w, h) = (t.width(), t.height());
    let mut rgba = Vec::with_capacity(w as usize * h as usize * 4);
    for j in (0..h).rev() {
        for i in 0..w {
            let c = t.texel(i, j);
            rgba.extend([
                linear_to_srgb8(c.x),
                linear_to_srgb8(c.y),
                linear_to_srgb8(c.z),
                (c.w.clamp(0.0, 1.0) * 255.0).round() as u8,
            ]);
        }
    }
    let mut out = std::io::Cursor::new(Vec::new());
    image::RgbaImage::from_raw(w, h, rgba)
        .ok_or_else(|| Error::invalid(for_path, "texture", "has no texels"))?
        .write_to(&mut out, image::ImageFormat::Png)
        .map_err(|e| Error::invalid(for_path, "texture", e.to_string()))?;
    Ok(out.into_inner())
}

/// Indices of distinct values: each value's number (from 1, as OBJ counts) in first-use order.
struct Numbered<K> {
    of: HashMap<K, usize>,
    list: Vec<K>,
}

impl<K: std::hash::Hash + Eq + Copy> Numbered<K> {
    fn new() -> Self {
        Numbered {
            of: HashMap::new(),
            list: Vec::new(),
        }
    }
    fn number(&mut self, k: K) -> usize {
        let list = &mut self.list;
        *self.of.entry(k).or_insert_with(|| {
            list.push(k);
            list.len()
        })
    }
}

fn bits<const N: usize>(x: [f32; N]) -> [u32; N] {
    x.map(|f| if f == 0.0 { 0 } else { f.to_bits() })
}

fn obj(file: &MeshFile, materials: &[(Arc<Material>, String)], path: &Path) -> String {
    let m = file.mesh;
    let mut s = String::from("# written by tessera\n");
    if !materials.is_empty() {
        let mtl = path.with_extension("mtl");
        let name = mtl.file_name().map(|n| n.to_string_lossy().into_owned());
        let _ = writeln!(s, "mtllib {}", name.unwrap_or_default());
    }
    // A `v` per shared position (and colour: OBJ's colours belong to positions).
    let mut vs = Numbered::new();
    let v_of: Vec<usize> = (0..m.positions.len())
        .map(|i| {
            let p = file.position_of.map_or(i as u32, |po| po[i]);
            let c = m.colors.as_ref().map(|c| bits(c[i].to_array()));
            vs.number((p, c, i as u32 * u32::from(file.position_of.is_none())))
        })
        .collect();
    // Each `v` writes the first vertex that has it.
    let mut first_vertex = vec![0u32; vs.list.len()];
    for (i, &k) in v_of.iter().enumerate().rev() {
        first_vertex[k - 1] = i as u32;
    }
    for &i in &first_vertex {
        let p = m.positions[i as usize];
        let _ = write!(s, "v {} {} {}", p.x, p.y, p.z);
        if let Some(c) = &m.colors {
            let c = c[i as usize];
            let _ = write!(s, " {} {} {}", c.x, c.y, c.z);
        }
        s.push('\n');
    }
    let mut vts = Numbered::new();
    let vt_of: Option<Vec<usize>> = m
        .uvs
        .first()
        .map(|uv| uv.iter().map(|t| vts.number(bits(t.to_array()))).collect());
    for t in &vts.list {
        let _ = writeln!(s, "vt {} {}", f32::from_bits(t[0]), f32::from_bits(t[1]));
    }
    let mut vns = Numbered::new();
    let vn_of: Option<Vec<usize>> = m
        .normals
        .as_ref()
        .map(|n| n.iter().map(|v| vns.number(bits(v.to_array()))).collect());
    for v in &vns.list {
        let [x, y, z] = v.map(f32::from_bits);
        let _ = writeln!(s, "vn {x} {y} {z}");
    }
    let mut group = None;
    for (f, t) in m.indices.iter().enumerate() {
        let g = file.face_groups.get(f).copied();
        if g != group {
            group = g;
            if let Some(gr) = g.and_then(|g| file.groups.get(g as usize)) {
                let _ = writeln!(s, "g {}", clean_name(&gr.name, "group"));
                if let Some(mat) = &gr.material {
                    if let Some((_, name)) = materials.iter().find(|(o, _)| Arc::ptr_eq(o, mat)) {
                        let _ = writeln!(s, "usemtl {name}");
                    }
                }
            }
        }
        s.push('f');
        for &i in t {
            let i = i as usize;
            let _ = write!(s, " {}", v_of[i]);
            match (&vt_of, &vn_of) {
                (Some(vt), Some(vn)) => {
                    let _ = write!(s, "/{}/{}", vt[i], vn[i]);
                }
                (Some(vt), None) => {
                    let _ = write!(s, "/{}", vt[i]);
                }
                (None, Some(vn)) => {
                    let _ = write!(s, "//{}", vn[i]);
                }
                (None, None) => {}
            }
        }
        s.push('\n');
    }
    s
}

fn ply(m: &Mesh) -> String {
    let mut s = String::from("ply\nformat ascii 1.0\ncomment written by tessera\n");
    let _ = writeln!(s, "element vertex {}", m.positions.len());
    s.push_str("property float x\nproperty float y\nproperty float z\n");
    if m.normals.is_some() {
        s.push_str("property float nx\nproperty float ny\nproperty float nz\n");
    }
    if !m.uvs.is_empty() {
        s.push_str("property float s\nproperty float t\n");
    }
    if m.colors.is_some() {
        s.push_str(
            "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n",
        );
    }
    let _ = writeln!(s, "element face {}", m.indices.len());
    s.push_str("property list uchar int vertex_indices\nend_header\n");
    for (i, p) in m.positions.iter().enumerate() {
        let _ = write!(s, "{} {} {}", p.x, p.y, p.z);
        if let Some(n) = &m.normals {
            let _ = write!(s, " {} {} {}", n[i].x, n[i].y, n[i].z);
        }
        if let Some(uv) = m.uvs.first() {
            let _ = write!(s, " {} {}", uv[i].x, uv[i].y);
        }
        if let Some(c) = &m.colors {
            let c = c[i];
            let a = (c.w.clamp(0.0, 1.0) * 255.0).round() as u8;
            let _ = write!(
                s,
                " {} {} {} {a}",
                linear_to_srgb8(c.x),
                linear_to_srgb8(c.y),
                linear_to_srgb8(c.z)
            );
        }
        s.push('\n');
    }
    for t in &m.indices {
        let _ = writeln!(s, "3 {} {} {}", t[0], t[1], t[2]);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate;

    #[test]
    fn written_meshes_read_back() {
        let dir = std::env::temp_dir().join(format!("tessera-write-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let m = generate::torus(1.0, 0.3, 12, 6);
        for ext in ["obj", "ply"] {
            let p = dir.join(format!("t.{ext}"));
            write_mesh(&m, &p).unwrap();
            let l = crate::io::load_model(&p, &crate::io::Limits::default()).unwrap();
            let dl = l.scene.flatten().unwrap();
            assert_eq!(dl.triangle_count(), m.indices.len(), "{ext}");
            let r = crate::mesh::topology::report(&dl.instances[0].mesh, true);
            assert_eq!(r.genus, Some(1), "{ext}");
        }
        assert!(write_mesh(&m, &dir.join("t.stl")).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn colours_and_groups_survive_obj_and_ply() {
        use crate::math::Vec4;
        let dir = std::env::temp_dir().join(format!("tessera-write-c-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut m = generate::cube(1.0);
        let colors: Vec<Vec4> = (0..m.positions.len())
            .map(|i| Vec4::new(i as f32 / 24.0, 0.5, 1.0 - i as f32 / 24.0, 1.0))
            .collect();
        m.colors = Some(colors.clone());
        let red = Arc::new(Material {
            name: "red paint".into(),
            base_color: Vec4::new(0.9, 0.1, 0.1, 1.0),
            ..Default::default()
        });
        let groups = [
            Group {
                name: "top half".into(),
                material: Some(red.clone()),
            },
            Group {
                name: "rest".into(),
                material: None,
            },
        ];
        let face_groups: Vec<u32> = (0..12).map(|t| u32::from(t >= 6)).collect();
        let file = MeshFile {
            mesh: &m,
            position_of: None,
            groups: &groups,
            face_groups: &face_groups,
        };
        for ext in ["obj", "ply"] {
            let p = dir.join(format!("c.{ext}"));
            let written = write_mesh_file(&file, &p, Clobber::Replace).unwrap();
            assert_eq!(written.len(), if ext == "obj" { 2 } else { 1 });
            let l = crate::io::load_model(&p, &crate::io::Limits::default()).unwrap();
            let dl = l.scene.flatten().unwrap();
            // PLY's 8-bit sRGB colours are within half a step; OBJ's are exact.
            let tol = if ext == "ply" { 0.01 } else { 0.0 };
            for inst in &dl.instances {
                let c = inst.mesh.colors.as_ref().unwrap();
                for (v, got) in inst.mesh.positions.iter().zip(c) {
                    let want = m
                        .positions
                        .iter()
                        .zip(&colors)
                        .filter(|(p, _)| *p == v)
                        .map(|(_, c)| (*c - *got).abs().max_element())
                        .fold(f32::MAX, f32::min);
                    assert!(want <= tol, "{ext}: {want}");
                }
            }
            if ext == "obj" {
                let mats: Vec<&str> = dl
                    .instances
                    .iter()
                    .map(|i| i.material.name.as_str())
                    .collect();
                assert!(mats.contains(&"red_paint"), "{mats:?}");
                let red = dl
                    .instances
                    .iter()
                    .find(|i| i.material.name == "red_paint")
                    .unwrap();
                assert_eq!(red.material.base_color, Vec4::new(0.9, 0.1, 0.1, 1.0));
                assert_eq!(red.mesh.indices.len(), 6);
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
