//! What is checked before the `gltf` crate sees a file: its version, the extensions it
//! requires, and the indices its own validation would read unchecked.

use crate::{Error, Result};
use std::path::Path;

/// The extensions tessera implements; a file that requires any other is refused by name.
pub(super) const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_materials_unlit",
    "KHR_lights_punctual",
    "KHR_texture_transform",
    "KHR_materials_emissive_strength",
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
    // Only the fields looked at are read; everything else (`extras` of any size, buffers as
    // data URIs, …) is skipped as it is parsed, never held.
    let Ok(doc) = serde_json::from_slice::<Document>(json) else {
        return Ok(()); // the full parse gives the syntax error with its position
    };
    let version = doc.asset.as_ref().and_then(|a| a.version.as_deref());
    // glTF 1.0 keeps its objects in maps keyed by name, 2.0 in arrays.
    let v1_maps = [&doc.accessors.is_map, &doc.meshes.is_map, &doc.nodes.is_map]
        .iter()
        .any(|m| **m);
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
    let accessors = doc.accessors.items.len();
    for (mi, mesh) in doc.meshes.items.iter().enumerate() {
        for (pi, prim) in mesh.primitives.iter().enumerate() {
            let named = prim
                .attributes
                .iter()
                .map(|(k, v)| (k.as_str(), v))
                .chain(prim.indices.as_ref().map(|v| ("indices", v)));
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
    if let Some(req) = &doc.extensions_required {
        let missing: Vec<&str> = req
            .iter()
            .map(String::as_str)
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

/// The parts of a glTF document the preflight reads.
#[derive(serde::Deserialize, Default)]
#[serde(default)]
struct Document {
    asset: Option<Asset>,
    accessors: Items<serde::de::IgnoredAny>,
    meshes: Items<MeshEntry>,
    nodes: Items<serde::de::IgnoredAny>,
    #[serde(rename = "extensionsRequired")]
    extensions_required: Option<Vec<String>>,
}

#[derive(serde::Deserialize, Default)]
#[serde(default)]
struct Asset {
    version: Option<String>,
}

#[derive(serde::Deserialize, Default)]
#[serde(default)]
struct MeshEntry {
    primitives: Vec<PrimitiveEntry>,
}

#[derive(serde::Deserialize, Default)]
#[serde(default)]
struct PrimitiveEntry {
    attributes: std::collections::BTreeMap<String, serde_json::Value>,
    indices: Option<serde_json::Value>,
}

/// A glTF 2.0 array of objects, or a glTF 1.0 map of them (its entries skipped: only that it
/// is a map matters).
struct Items<T> {
    is_map: bool,
    items: Vec<T>,
}

impl<T> Default for Items<T> {
    fn default() -> Self {
        Items {
            is_map: false,
            items: Vec::new(),
        }
    }
}

impl<'de, T: serde::Deserialize<'de>> serde::Deserialize<'de> for Items<T> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V<T>(std::marker::PhantomData<T>);
        impl<'de, T: serde::Deserialize<'de>> serde::de::Visitor<'de> for V<T> {
            type Value = Items<T>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an array or an object")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> std::result::Result<Items<T>, A::Error> {
                let mut items = Vec::new();
                while let Some(x) = seq.next_element()? {
                    items.push(x);
                }
                Ok(Items {
                    is_map: false,
                    items,
                })
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> std::result::Result<Items<T>, A::Error> {
                while map
                    .next_entry::<serde::de::IgnoredAny, serde::de::IgnoredAny>()?
                    .is_some()
                {}
                Ok(Items {
                    is_map: true,
                    items: Vec::new(),
                })
            }
        }
        d.deserialize_any(V(std::marker::PhantomData))
    }
}
