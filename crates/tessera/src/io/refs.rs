//! External references inside model files (glTF buffer and image `uri`s, OBJ `mtllib`, MTL
//! texture maps): resolved relative to the folder of the file that names them, and confined to
//! that folder unless the caller allows otherwise ([`Limits::allow_outside_paths`]).
//!
//! A model file from an untrusted source must not be able to make us read `/etc/shadow` or
//! `../../secrets.png` and bake it into a texture that is then served back. So, by default:
//! - absolute paths (`/x`, `\x`, `C:\x`) and URIs with a scheme other than `data:` are refused;
//! - `..` components that climb above the referencing file's folder are refused (`a/../b` is fine);
//! - a reference that exists is canonicalized (symbolic links followed) and must still lie
//!   inside the canonical folder, so a link planted next to the model cannot point outside.
//!
//! Scene files (`.toml`) are the user's own, like command-line arguments: their paths are not
//! confined; the models they name are.

use super::Limits;
use crate::{Error, Result};
use std::path::{Component, Path, PathBuf};

/// Resolves `reference` (already percent-decoded) named by element `element` of file `from`.
pub fn resolve(from: &Path, element: &str, reference: &str, limits: &Limits) -> Result<PathBuf> {
    let base = from.parent().unwrap_or(Path::new("."));
    let refuse = |why: String| -> Error {
        Error::invalid(
            from,
            element,
            format!("reference '{reference}' {why} (allow it with --allow-outside-paths)"),
        )
    };
    let cleaned = reference.replace('\\', "/");
    if limits.allow_outside_paths {
        return Ok(base.join(strip_file_scheme(&cleaned)));
    }
    if has_scheme(&cleaned) {
        return Err(refuse("is a URI with a scheme other than data:".into()));
    }
    let rel = Path::new(&cleaned);
    if rel.is_absolute() || cleaned.starts_with('/') || has_drive(&cleaned) {
        return Err(refuse("is an absolute path".into()));
    }
    let mut depth: i64 = 0;
    for c in rel.components() {
        match c {
            Component::Normal(_) => depth += 1,
            Component::CurDir => {}
            Component::ParentDir => {
                depth -= 1;
                if depth < 0 {
                    return Err(refuse("climbs out of the model's folder with '..'".into()));
                }
            }
            Component::RootDir | Component::Prefix(_) => {
                return Err(refuse("is an absolute path".into()))
            }
        }
    }
    let joined = base.join(rel);
    // Follow links only for what exists: a missing file is reported by whoever opens it.
    if let (Ok(real), Ok(real_base)) = (joined.canonicalize(), base.canonicalize()) {
        if !real.starts_with(&real_base) {
            return Err(refuse(format!(
                "resolves (through a link) to '{}', outside the model's folder",
                real.display()
            )));
        }
    }
    Ok(joined)
}

/// `scheme:` at the start, as in `file:///x` or `http://x` (but not a drive letter `C:`).
fn has_scheme(s: &str) -> bool {
    match s.find(':') {
        Some(i) if i >= 2 => s[..i]
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c)),
        _ => false,
    }
}

fn has_drive(s: &str) -> bool {
    let b = s.as_bytes();
    b.len() >= 2 && b[0].is_ascii_alphabetic() && b[1] == b':'
}

fn strip_file_scheme(s: &str) -> &str {
    s.strip_prefix("file://").unwrap_or(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strict() -> Limits {
        Limits::default()
    }

    #[test]
    fn inside_references_resolve_relative_to_the_file() {
        let from = Path::new("/models/car/car.gltf");
        let p = resolve(from, "image 0", "tex/paint.png", &strict()).unwrap();
        assert_eq!(p, Path::new("/models/car/tex/paint.png"));
        let p = resolve(from, "image 0", "tex/../paint.png", &strict()).unwrap();
        assert_eq!(p, Path::new("/models/car/tex/../paint.png"));
        let p = resolve(from, "image 0", "tex\\win.png", &strict()).unwrap();
        assert_eq!(p, Path::new("/models/car/tex/win.png"));
    }

    #[test]
    fn escapes_are_refused_unless_allowed() {
        let from = Path::new("/models/car/car.gltf");
        for bad in [
            "/etc/passwd",
            "\\etc\\passwd",
            "C:\\Windows\\x.png",
            "../x.png",
            "tex/../../x.png",
            "file:///etc/passwd",
            "http://example.com/x.png",
        ] {
            let e = resolve(from, "buffer 3", bad, &strict())
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("buffer 3") && e.contains("--allow-outside-paths"),
                "{bad}: {e}"
            );
        }
        let open = Limits {
            allow_outside_paths: true,
            ..Limits::default()
        };
        assert_eq!(
            resolve(from, "b", "../x.png", &open).unwrap(),
            Path::new("/models/car/../x.png")
        );
        assert_eq!(
            resolve(from, "b", "/etc/x.png", &open).unwrap(),
            Path::new("/etc/x.png")
        );
    }

    #[cfg(unix)]
    #[test]
    fn a_link_pointing_outside_is_refused() {
        let dir = std::env::temp_dir().join(format!("tessera-refs-{}", std::process::id()));
        let inner = dir.join("model");
        std::fs::create_dir_all(&inner).unwrap();
        std::fs::write(dir.join("secret.png"), b"x").unwrap();
        let link = inner.join("tex.png");
        let _ = std::fs::remove_file(&link);
        std::os::unix::fs::symlink(dir.join("secret.png"), &link).unwrap();
        std::fs::write(inner.join("ok.png"), b"x").unwrap();
        let from = inner.join("m.obj");
        let e = resolve(&from, "map_Kd", "tex.png", &strict()).unwrap_err();
        assert!(e.to_string().contains("through a link"), "{e}");
        assert!(resolve(&from, "map_Kd", "ok.png", &strict()).is_ok());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
