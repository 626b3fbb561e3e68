//! glTF buffers: the GLB chunk, external files (inside the model's folder) and `data:` URIs,
//! each checked against its `byteLength` and the limits.

use super::MAX_FILE;
use crate::io::Limits;
use crate::{Error, Result};
use base64::Engine;
use std::path::Path;

/// Every buffer's bytes: the GLB binary chunk, a `data:` URI, or a file beside the model
/// (confined to its folder, see [`super::refs`]), each checked against its `byteLength` (a
/// shorter buffer is an error; a longer one is cut to `byteLength`, as the spec's padding rule
/// allows).
pub(super) fn load_buffers(
    doc: &gltf::Document,
    mut blob: Option<Vec<u8>>,
    path: &Path,
    limits: &Limits,
) -> Result<Vec<Vec<u8>>> {
    let mut out = Vec::new();
    for b in doc.buffers() {
        let element = format!("buffer {}", b.index());
        let mut data = match b.source() {
            gltf::buffer::Source::Bin => blob.take().ok_or_else(|| {
                Error::invalid(
                    path,
                    &element,
                    "has no uri, but the file has no GLB binary chunk (or it is used twice)",
                )
            })?,
            gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                decode_data_uri(uri, path, &element, b.length() as u64)?
            }
            gltf::buffer::Source::Uri(uri) => {
                let file = crate::io::refs::resolve(path, &element, &percent_decode(uri), limits)?;
                crate::io::read_file(&file, MAX_FILE)
                    .map_err(|e| Error::invalid(path, &element, format!("cannot read it: {e}")))?
            }
        };
        let want = b.length();
        if data.len() < want {
            return Err(Error::invalid(
                path,
                &element,
                format!(
                    "byteLength is {want}, but the data has only {} bytes",
                    data.len()
                ),
            ));
        }
        data.truncate(want);
        out.push(data);
    }
    Ok(out)
}

/// Decodes `data:[<mime>][;base64],<data>`, refusing (before decoding) data that would
/// decode to more than `max` bytes.
pub(super) fn decode_data_uri(uri: &str, path: &Path, element: &str, max: u64) -> Result<Vec<u8>> {
    let rest = uri.get(5..).unwrap_or("");
    let (meta, data) = rest
        .split_once(',')
        .ok_or_else(|| Error::invalid(path, element, "data URI has no ','"))?;
    // Base64 decodes 4 characters to 3 bytes; percent-encoding never grows.
    let decoded = if meta.ends_with(";base64") {
        data.len() as u64 / 4 * 3
    } else {
        data.len() as u64
    };
    if decoded > max.saturating_add(3) {
        return Err(Error::limit(
            path,
            format!("{element}: data URI of about {decoded} bytes"),
            max,
        ));
    }
    if meta.ends_with(";base64") {
        base64::engine::general_purpose::STANDARD
            .decode(data.trim())
            .map_err(|e| {
                Error::invalid(path, element, format!("data URI is not valid base64: {e}"))
            })
    } else {
        Ok(percent_decode(data).into_bytes())
    }
}

/// Decodes %XX escapes in a URI (glTF URIs are RFC 3986).
pub(super) fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            let hex = |c: u8| (c as char).to_digit(16);
            if let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}
