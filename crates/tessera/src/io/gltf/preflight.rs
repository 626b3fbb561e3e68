//! What is checked before the `gltf` crate sees a file: its version, the extensions it
//! requires, and the indices its own validation would read unchecked.

use crate::{Error, Result};
use std::path::Path;

/// The extensions tessera implements; a file that requires any other is refused by name.
pub(super) const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_materials_unlit",
    "KHR_lights_punctual",
    "KHR_texture_transform",
];

/// Checks, before the full parse, what the gltf crate would report only as a schema error deep
/// in the file: a glTF 1.0 document (a different schema), a binary container of another
/// version, an extension the file requires that we do not implement (Draco compression, …).
pub(super) fn preflight(bytes: &[u8], path: &Path) -> Result<()> {
    let u32_at = |o: usize| {
        bytes
            .get(o..o + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let json = if bytes.starts_with(b"glTF") {
        match u32_at(4) {
            Some(2) => {}
            Some(v) => {
                return Err(Error::unsupported(
                    path,
                    format!("binary glTF version {v} (tessera reads glTF 2.0)"),
                ))
            }
            None => return Ok(()),
        }
        let Some(len) = u32_at(12) else { return Ok(()) };
        match bytes.get(20..20usize.saturating_add(len as usize)) {
            Some(j) => j,
            None => return Ok(()), // the full parse names the truncation
        }
    } else {
        bytes
    };
    let Ok(doc) = serde_json::from_slice::<serde_json::Value>(json) else {
        return Ok(()); // the full parse gives the syntax error with its position
    };
    let version = doc.pointer("/asset/version").and_then(|v| v.as_str());
    // glTF 1.0 keeps its objects in maps keyed by name, 2.0 in arrays.
    let v1_maps = ["accessors", "meshes", "nodes"]
        .iter()
        .any(|k| doc.get(*k).is_some_and(|v| v.is_object()));
    match version {
        Some(v) if !v.starts_with("2.") => {
            return Err(Error::unsupported(
                path,
                format!("glTF version {v} (tessera reads glTF 2.0)"),
            ))
        }
        None if v1_maps => {
            return Err(Error::unsupported(
                path,
                "glTF 1.0 (objects keyed by name; tessera reads glTF 2.0)",
            ))
        }
        _ => {}
    }
    // gltf-json 1.4.1's validation indexes the accessor array with a primitive's POSITION
    // index unchecked (mesh.rs, `primitive_validate_hook`): an index past the end panics
    // inside the crate. Check every accessor index a primitive names first (found by the
    // fuzzer; fuzz/regressions/gltf/).
    let accessors = doc
        .get("accessors")
        .and_then(|a| a.as_array())
        .map_or(0, |a| a.len());
    let meshes = doc.get("meshes").and_then(|m| m.as_array());
    for (mi, mesh) in meshes.into_iter().flatten().enumerate() {
        let prims = mesh.get("primitives").and_then(|p| p.as_array());
        for (pi, prim) in prims.into_iter().flatten().enumerate() {
            let attributes = prim.get("attributes").and_then(|a| a.as_object());
            let named = attributes
                .into_iter()
                .flatten()
                .map(|(k, v)| (k.as_str(), v))
                .chain(prim.get("indices").map(|v| ("indices", v)));
            for (what, v) in named {
                if let Some(a) = v.as_u64().filter(|&a| a >= accessors as u64) {
                    return Err(Error::invalid(
                        path,
                        format!("mesh {mi} primitive {pi}"),
                        format!(
                            "{what} refers to accessor {a}, but there are {accessors} accessors"
                        ),
                    ));
                }
            }
        }
    }
    if let Some(req) = doc.get("extensionsRequired").and_then(|r| r.as_array()) {
        let missing: Vec<&str> = req
            .iter()
            .filter_map(|e| e.as_str())
            .filter(|e| !SUPPORTED_EXTENSIONS.contains(e))
            .collect();
        if !missing.is_empty() {
            return Err(Error::unsupported(
                path,
                format!(
                    "required extension{} {} (tessera implements {})",
                    if missing.len() > 1 { "s" } else { "" },
                    missing.join(", "),
                    SUPPORTED_EXTENSIONS.join(", ")
                ),
            ));
        }
    }
    Ok(())
}
