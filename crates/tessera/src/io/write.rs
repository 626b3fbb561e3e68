//! Writing meshes: Wavefront OBJ and ASCII PLY (positions, normals, the first UV set), chosen
//! by extension, written atomically like images.

use crate::mesh::Mesh;
use crate::{Error, Result};
use std::fmt::Write as _;
use std::path::Path;

/// Writes `mesh` to `path` (.obj or .ply), replacing what was there.
pub fn write_mesh(mesh: &Mesh, path: &Path) -> Result<()> {
    write_mesh_with(mesh, path, crate::output::Clobber::Replace)
}

/// Writes `mesh` to `path` (.obj or .ply) with the given policy for an existing file.
pub fn write_mesh_with(mesh: &Mesh, path: &Path, clobber: crate::output::Clobber) -> Result<()> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    let text = match ext.as_deref() {
        Some("obj") => obj(mesh),
        Some("ply") => ply(mesh),
        _ => {
            return Err(Error::Parameter(format!(
                "mesh output '{}' must end in .obj or .ply",
                path.display()
            )))
        }
    };
    crate::output::write_file(path, clobber, |tmp| {
        std::fs::write(tmp, text.as_bytes()).map_err(|e| Error::io(path, e))
    })
}

fn obj(m: &Mesh) -> String {
    let mut s = String::from("# written by tessera\n");
    for p in &m.positions {
        let _ = writeln!(s, "v {} {} {}", p.x, p.y, p.z);
    }
    let uv = m.uvs.first();
    if let Some(uv) = uv {
        for t in uv {
            let _ = writeln!(s, "vt {} {}", t.x, t.y);
        }
    }
    if let Some(n) = &m.normals {
        for v in n {
            let _ = writeln!(s, "vn {} {} {}", v.x, v.y, v.z);
        }
    }
    for t in &m.indices {
        let c = |i: u32| {
            let i = i + 1;
            match (uv.is_some(), m.normals.is_some()) {
                (true, true) => format!("{i}/{i}/{i}"),
                (true, false) => format!("{i}/{i}"),
                (false, true) => format!("{i}//{i}"),
                (false, false) => format!("{i}"),
            }
        };
        let _ = writeln!(s, "f {} {} {}", c(t[0]), c(t[1]), c(t[2]));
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
}
