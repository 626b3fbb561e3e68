//! Loaders: model files into a [`Scene`], image files into [`Texture`](crate::texture::Texture)s, with limits on what a
//! file can make us allocate. Loaders produce plain scene data and know nothing of rendering.

pub mod gltf;
pub mod image;
pub mod obj;
mod obj_lines;
pub mod off;
pub mod ply;
pub(crate) mod polygon;
pub mod refs;
pub mod scene;
pub mod stl;
pub mod write;

use crate::scene::Scene;
use crate::{Error, Result};
use std::path::Path;

/// A loaded model and the warnings worth telling the user (missing textures, skipped
/// primitives).
#[derive(Debug, Default)]
pub struct Loaded {
    pub scene: Scene,
    pub warnings: Vec<String>,
}

/// How model files are read: limits on what one file may make us allocate, the rules for
/// the paths it names, and how what it leaves out is made up.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// Largest image side in pixels (default 16384).
    pub max_image_side: u32,
    /// Largest decoded image in bytes, counted as our float RGBA texels of 16 bytes each
    /// (default 1 GiB: 8192×8192).
    pub max_image_bytes: u64,
    /// Most vertices or triangles in one mesh (default 2^28).
    pub max_elements: u64,
    /// Whether references inside model files (glTF `uri`s, OBJ `mtllib`, MTL maps) may be
    /// absolute or climb out of the model's folder (default false: see [`refs`]).
    pub allow_outside_paths: bool,
    /// Meshes of OBJ, PLY, STL and OFF files without normals get normals smoothed across
    /// edges whose faces meet at no more than this angle, in degrees, and hard across the
    /// others (default 30; see [`crate::mesh::normals`]). glTF primitives without normals are
    /// flat, as glTF requires.
    pub crease_angle_deg: f32,
    /// Whether those normals are made at all (default true, for drawing). Making them splits
    /// a vertex where a crease passes through it, which cuts the mesh apart along its creases:
    /// `tessera check` and `repair` read a file's own vertices, without them.
    pub make_normals: bool,
    /// The most memory a whole model may take once read as one mesh (`tessera check`,
    /// `repair`): what a file becomes, not its size (default [`crate::render::MAX_MEMORY`]).
    pub max_memory: u64,
}

/// Bytes one triangle of a mesh takes while it is read and prepared (indices, positions,
/// creased normals and their tables; about 150 for a 25,300,000-triangle PLY, measured as
/// peak resident memory): with the memory budget it caps how many a file may make.
pub const LOAD_BYTES_PER_ELEMENT: u64 = 160;

impl Limits {
    /// The most vertices or triangles one mesh may have: [`Limits::max_elements`], or fewer if
    /// the memory budget holds fewer at [`LOAD_BYTES_PER_ELEMENT`] each.
    pub fn element_cap(&self) -> u64 {
        self.max_elements
            .min(self.max_memory / LOAD_BYTES_PER_ELEMENT)
    }

    /// [`Limits::element_cap`] as an error states it, with the option that sets it.
    pub fn element_limit(&self) -> String {
        let cap = self.element_cap();
        if cap < self.max_elements {
            format!(
                "{cap} (what the memory budget of {} MiB holds: --max-memory)",
                self.max_memory >> 20
            )
        } else {
            format!("{cap} (--max-elements)")
        }
    }
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_image_side: 16384,
            max_image_bytes: 1 << 30,
            max_elements: 1 << 28,
            allow_outside_paths: false,
            crease_angle_deg: crate::mesh::normals::DEFAULT_CREASE_ANGLE_DEG,
            make_normals: true,
            max_memory: crate::render::MAX_MEMORY,
        }
    }
}

/// The model formats we read, by file extension.
pub const MODEL_EXTENSIONS: &[&str] = &["gltf", "glb", "obj", "ply", "off", "stl"];

/// Every model file we can read under `dir`, recursively, sorted (unreadable folders are
/// skipped): for batch rendering, checking and the corpus tests.
pub fn model_files_under(dir: &Path) -> Vec<std::path::PathBuf> {
    fn walk(d: &Path, out: &mut Vec<std::path::PathBuf>) {
        let Ok(rd) = std::fs::read_dir(d) else { return };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if is_model_file(&p) {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, &mut out);
    out.sort();
    out
}

/// Whether `path` names a model file we can read (by extension).
pub fn is_model_file(path: &Path) -> bool {
    extension(path).is_some_and(|e| MODEL_EXTENSIONS.contains(&e.as_str()))
}

fn extension(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
}

/// Loads a model file, choosing the reader by extension. Any panic inside a third-party parser
/// is caught and reported as an error naming the file (a last guard, not the way errors are
/// handled: every reader checks its input).
///
/// # Example
///
/// A glTF 2.0 file with one triangle (its buffer inline as a data URI), loaded and flattened:
///
/// ```
/// let gltf = r#"{
///   "asset": {"version": "2.0"},
///   "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}],
///   "bufferViews": [{"buffer": 0, "byteLength": 36}],
///   "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
///                  "min": [0, 0, 0], "max": [1, 1, 0]}],
///   "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
///   "nodes": [{"mesh": 0, "translation": [0, 0, -2]}],
///   "scenes": [{"nodes": [0]}], "scene": 0
/// }"#;
/// let dir = std::env::temp_dir().join(format!("tessera-doc-gltf-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// let path = dir.join("triangle.gltf");
/// std::fs::write(&path, gltf).unwrap();
/// let loaded = tessera::io::load_model(&path, &tessera::io::Limits::default())?;
/// let draw = loaded.scene.flatten()?;
/// assert_eq!(draw.triangle_count(), 1);
/// assert_eq!(draw.bounds().max.z, -2.0, "the node's transform is applied");
/// std::fs::remove_dir_all(&dir).unwrap();
/// # Ok::<(), tessera::Error>(())
/// ```
pub fn load_model(path: &Path, limits: &Limits) -> Result<Loaded> {
    let ext = extension(path).unwrap_or_default();
    let run = || -> Result<Loaded> {
        match ext.as_str() {
            "gltf" | "glb" => gltf::load(path, limits),
            "obj" => obj::load(path, limits),
            "ply" => ply::load(path, limits),
            "off" => off::load(path, limits),
            "stl" => stl::load(path, limits),
            _ => Err(Error::unsupported(
                path,
                format!(
                    "model format '.{ext}' (tessera reads {})",
                    MODEL_EXTENSIONS.join(", ")
                ),
            )),
        }
    };
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(run)) {
        Ok(r) => r,
        Err(_) => Err(Error::invalid(
            path,
            "file",
            "the reader failed on malformed data (internal panic caught)",
        )),
    }
}

/// Files from this size on are read in [`READ_PIECE`]s in parallel.
const PARALLEL_READ: u64 = 8 << 20;
const READ_PIECE: usize = 2 << 20;

/// Reads a whole file, refusing files larger than `max` bytes and anything but a regular file.
/// The kind is checked before opening (opening a FIFO blocks until a writer comes; a device
/// such as `/dev/zero` never ends), and again on the open file; the size is checked before
/// reading and the read itself stops at `max + 1` bytes, so a file that grows while we read
/// cannot make us allocate more.
pub(crate) fn read_file(path: &Path, max: u64) -> Result<Vec<u8>> {
    use std::io::Read;
    let too_big = |n: u64| Error::limit(path, format!("file size {n} bytes"), max);
    let not_regular = |meta: &std::fs::Metadata| {
        let what = if meta.is_dir() {
            "is a folder, not a file"
        } else {
            "is not a regular file (a FIFO, socket or device)"
        };
        Error::io(
            path,
            std::io::Error::new(std::io::ErrorKind::InvalidInput, what),
        )
    };
    // `metadata` follows symbolic links, so a link to a device is refused too.
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if !meta.is_file() {
        return Err(not_regular(&meta));
    }
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let meta = file.metadata().map_err(|e| Error::io(path, e))?;
    if !meta.is_file() {
        return Err(not_regular(&meta));
    }
    if meta.len() > max {
        return Err(too_big(meta.len()));
    }
    #[cfg(unix)]
    if meta.len() >= PARALLEL_READ {
        // A large file in pieces read side by side: the copy out of the page cache into new
        // memory is most of a big model's reading time, and it divides among the cores.
        use rayon::prelude::*;
        use std::os::unix::fs::FileExt;
        let mut bytes = vec![0u8; meta.len() as usize];
        bytes
            .par_chunks_mut(READ_PIECE)
            .enumerate()
            .try_for_each(|(k, piece)| file.read_exact_at(piece, (k * READ_PIECE) as u64))
            .map_err(|e| {
                if e.kind() == std::io::ErrorKind::UnexpectedEof {
                    let what = "the file became shorter while it was read";
                    Error::io(path, std::io::Error::new(e.kind(), what))
                } else {
                    Error::io(path, e)
                }
            })?;
        return Ok(bytes);
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(max.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > max {
        return Err(Error::limit(
            path,
            format!("file content (more than {max} bytes)"),
            max,
        ));
    }
    Ok(bytes)
}

/// Fan-triangulates a polygon given by vertex indices: (0, i, i+1).
pub(crate) fn fan(poly: &[u32], out: &mut Vec<[u32; 3]>) {
    for i in 1..poly.len().saturating_sub(1) {
        out.push([poly[0], poly[i], poly[i + 1]]);
    }
}

/// A scene of one root node holding the given meshes, each with the default material.
pub(crate) fn single_node_scene(
    name: &str,
    prims: Vec<crate::scene::Primitive>,
) -> crate::scene::Scene {
    let mut s = Scene::default();
    s.add_root(crate::scene::Node {
        name: name.to_string(),
        local: crate::math::Mat4::IDENTITY,
        primitives: prims,
        ..Default::default()
    });
    s
}

/// A scene of one mesh with the default material.
pub fn single_scene(mesh: crate::mesh::Mesh) -> Scene {
    let name = mesh.name.clone();
    single_node_scene(
        &name,
        vec![crate::scene::Primitive {
            mesh: std::sync::Arc::new(mesh),
            material: std::sync::Arc::new(crate::scene::Material::default()),
        }],
    )
}

/// The mesh, named after the file it came from (its stem, or `fallback`).
pub(crate) fn named(mut mesh: crate::mesh::Mesh, path: &Path, fallback: &str) -> crate::mesh::Mesh {
    mesh.name = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or(fallback)
        .to_string();
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_large_file_read_in_pieces_is_the_whole_file() {
        // Past PARALLEL_READ, with a last piece shorter than the others.
        let n = PARALLEL_READ as usize + 3 * READ_PIECE + 12345;
        let data: Vec<u8> = (0..n as u64)
            .map(|i| (i.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 56) as u8)
            .collect();
        let path = std::env::temp_dir().join(format!("tessera-large-{}.bin", std::process::id()));
        std::fs::write(&path, &data).unwrap();
        let got = read_file(&path, 1 << 32);
        let small = read_file(&path, n as u64 - 1);
        std::fs::remove_file(&path).unwrap();
        assert!(got.unwrap() == data);
        assert!(small.unwrap_err().to_string().contains("file size"));
    }

    #[cfg(unix)]
    #[test]
    fn special_files_are_refused_before_reading() {
        // /dev/zero never ends, a FIFO blocks on open until a writer comes: neither is read,
        // directly or through a symbolic link.
        let e = read_file(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        let dir = std::env::temp_dir().join(format!("tessera-special-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let link = dir.join("zero.obj");
        let _ = std::fs::remove_file(&link);
        std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
        let e = read_file(&link, 1 << 20).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        let fifo = dir.join("pipe.obj");
        let _ = std::fs::remove_file(&fifo);
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            let e = read_file(&fifo, 1 << 20).unwrap_err();
            assert!(e.to_string().contains("not a regular file"), "{e}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn folder_is_not_a_file() {
        let e = read_file(&std::env::temp_dir(), 1 << 20).unwrap_err();
        assert!(e.to_string().contains("folder"), "{e}");
    }
}
