//! glTF mesh primitives: accessors checked against their views and buffers, then read into
//! meshes (positions, normals, UVs, tangents, colours, indices).

use super::Ctx;
use crate::math::{Vec2, Vec3, Vec4};
use crate::mesh::Mesh;
use crate::{Error, Result};
use std::path::Path;

impl<'a> Ctx<'a> {
    /// The bytes of a buffer view, checked against its buffer.
    pub(super) fn view_bytes<'b>(
        &'b self,
        view: &gltf::buffer::View,
        element: &str,
    ) -> Result<&'b [u8]> {
        let buf = &self.buffers[view.buffer().index()];
        let (o, l) = (view.offset(), view.length());
        buf.get(o..o.saturating_add(l)).ok_or_else(|| {
            Error::invalid(
                self.path,
                element,
                format!(
                    "buffer view {} (bytes {o}..{}) runs past the end of buffer {} ({} bytes)",
                    view.index(),
                    o.saturating_add(l),
                    view.buffer().index(),
                    buf.len()
                ),
            )
        })
    }

    /// Checks that an accessor's elements fit in its buffer view and buffer, and that its count
    /// is within the limits.
    pub(super) fn check_accessor(&self, a: &gltf::Accessor, element: &str) -> Result<()> {
        let count = a.count() as u64;
        if count > self.limits.element_cap() {
            return Err(Error::limit(
                self.path,
                format!("{element}: accessor {} count {count}", a.index()),
                self.limits.element_limit(),
            ));
        }
        if a.sparse().is_some() {
            return Err(Error::unsupported(
                self.path,
                format!("{element}: sparse accessor {}", a.index()),
            ));
        }
        let Some(view) = a.view() else {
            return Ok(()); // all zeros
        };
        let bytes = self.view_bytes(&view, element)?;
        let elem = a.size() as u64;
        let stride = view.stride().map(|s| s as u64).unwrap_or(elem);
        // The spec asks byteStride ≥ the element size; the gltf crate's readers assert it
        // (a fuzzer-found panic when it is smaller).
        if stride < elem {
            return Err(Error::invalid(
                self.path,
                format!("{element}: accessor {}", a.index()),
                format!(
                    "buffer view {} has byteStride {stride}, less than the {elem}-byte elements",
                    view.index()
                ),
            ));
        }
        // In u128: a byteOffset near 2^64 must not wrap around into range.
        let need: u128 = if count == 0 {
            0
        } else {
            a.offset() as u128 + stride as u128 * (count as u128 - 1) + elem as u128
        };
        if need > bytes.len() as u128 {
            return Err(Error::invalid(
                self.path,
                format!("{element}: accessor {}", a.index()),
                format!(
                    "{count} elements of {elem} bytes (stride {stride}, offset {}) need {need} bytes, but buffer view {} has {}",
                    a.offset(),
                    view.index(),
                    bytes.len()
                ),
            ));
        }
        Ok(())
    }

    pub(super) fn primitive(
        &mut self,
        mesh: &gltf::Mesh,
        prim: &gltf::Primitive,
    ) -> Result<Option<Mesh>> {
        use gltf::mesh::Mode;
        let element = format!("mesh {} primitive {}", mesh.index(), prim.index());
        let mode = prim.mode();
        if matches!(
            mode,
            Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip
        ) {
            self.warnings.push(format!(
                "{}: {element}: {mode:?} primitives are not drawn",
                self.path.display()
            ));
            return Ok(None);
        }
        for (semantic, a) in prim.attributes() {
            self.check_accessor(&a, &element)?;
            check_type(&semantic, &a, self.path, &element)?;
        }
        if let Some(a) = prim.indices() {
            self.check_accessor(&a, &element)?;
            use gltf::accessor::{DataType as T, Dimensions as D};
            if !matches!(
                (a.data_type(), a.dimensions()),
                (T::U8 | T::U16 | T::U32, D::Scalar)
            ) {
                return Err(type_error(
                    &a,
                    "indices",
                    "an unsigned integer scalar",
                    self.path,
                    &element,
                ));
            }
        }
        let reader = prim.reader(|b| self.buffers.get(b.index()).map(|d| d.as_slice()));
        // Each attribute straight from its bytes where they are f32 (`read`), else through
        // the gltf reader.
        use gltf::Semantic as S;
        let direct3 = |s: S| {
            prim.get(&s)
                .and_then(|a| self.read_f32(&a, Vec3::from_array))
        };
        let positions: Vec<Vec3> = match direct3(S::Positions) {
            Some(p) => p,
            None => reader
                .read_positions()
                .ok_or_else(|| Error::invalid(self.path, &element, "has no POSITION attribute"))?
                .map(Vec3::from_array)
                .collect(),
        };
        let n = positions.len();
        let normals = direct3(S::Normals).or_else(|| {
            reader
                .read_normals()
                .map(|it| it.map(Vec3::from_array).collect::<Vec<_>>())
        });
        let mut uvs = Vec::new();
        for set in 0..2 {
            let flip = |[u, v]: [f32; 2]| Vec2::new(u, 1.0 - v);
            let direct = prim
                .get(&S::TexCoords(set))
                .and_then(|a| self.read_f32(&a, flip));
            match direct.or_else(|| {
                reader
                    .read_tex_coords(set)
                    .map(|t| t.into_f32().map(flip).collect::<Vec<_>>())
            }) {
                Some(t) => uvs.push(t),
                None => break,
            }
        }
        // TANGENT: xyz along +u (unchanged by our v flip) and w the handedness; glTF's bitangent
        // w·(n × t) points up the image, which is +v in our convention too.
        let tangents = prim
            .get(&S::Tangents)
            .and_then(|a| self.read_f32(&a, Vec4::from_array))
            .or_else(|| {
                reader
                    .read_tangents()
                    .map(|it| it.map(Vec4::from_array).collect::<Vec<_>>())
            });
        let colors = prim
            .get(&S::Colors(0))
            .and_then(|a| {
                self.read_f32(&a, Vec4::from_array)
                    .or_else(|| self.read_f32(&a, |[r, g, b]: [f32; 3]| Vec4::new(r, g, b, 1.0)))
            })
            .or_else(|| {
                reader
                    .read_colors(0)
                    .map(|c| c.into_rgba_f32().map(Vec4::from_array).collect::<Vec<_>>())
            });
        let direct_indices = prim.indices().and_then(|a| self.read_indices(&a));
        let flat: Vec<u32> = match (direct_indices, reader.read_indices(), prim.indices()) {
            (Some(i), _, _) => i,
            (None, Some(i), _) => i.into_u32().collect(),
            (None, None, None) => (0..n as u32).collect(),
            // Checked above; should the reader still find nothing, the primitive is not
            // drawn as if it had no indices.
            (None, None, Some(a)) => {
                return Err(Error::invalid(
                    self.path,
                    format!("{element}: accessor {}", a.index()),
                    "the indices cannot be read from their buffer",
                ))
            }
        };
        let mut indices = Vec::with_capacity(flat.len() / 3);
        match mode {
            Mode::Triangles => {
                if !flat.len().is_multiple_of(3) {
                    self.warnings.push(format!(
                        "{}: {element}: {} indices is not a multiple of 3; the rest is ignored",
                        self.path.display(),
                        flat.len()
                    ));
                }
                indices.extend(flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
            }
            Mode::TriangleStrip => {
                for i in 2..flat.len() {
                    // Every other triangle swaps two vertices to keep the winding.
                    indices.push(if i % 2 == 0 {
                        [flat[i - 2], flat[i - 1], flat[i]]
                    } else {
                        [flat[i - 1], flat[i - 2], flat[i]]
                    });
                }
            }
            Mode::TriangleFan => crate::io::fan(&flat, &mut indices),
            _ => {}
        }
        let mut m = Mesh {
            name: mesh.name().unwrap_or("").to_string(),
            positions,
            normals,
            uvs,
            colors,
            tangents,
            indices,
        };
        m.validate()
            .map_err(|p| Error::invalid(self.path, &element, p.to_string()))?;
        if m.normals.is_none() {
            // The glTF 2.0 specification (meshes): without NORMAL, flat normals.
            m.make_flat_normals();
        }
        if let Some(nr) = &mut m.normals {
            // glTF requires unit normals; zero or NaN ones are replaced by computed ones below.
            if nr
                .iter()
                .any(|v| !v.is_finite() || v.length_squared() < 1e-12)
            {
                self.warnings.push(format!(
                    "{}: {element}: invalid normals replaced by computed ones",
                    self.path.display()
                ));
                m.normals = None;
            }
        }
        m.ensure_normals();
        Ok(Some(m))
    }
}

/// Checks that an attribute we read has a component type and dimension glTF allows for it. The
/// gltf crate's readers assume so (`unreachable!()` otherwise: a fuzzer-found panic) and its
/// validation does not check it.
pub(super) fn check_type(
    semantic: &gltf::Semantic,
    a: &gltf::Accessor,
    path: &Path,
    element: &str,
) -> Result<()> {
    use gltf::accessor::{DataType as T, Dimensions as D};
    use gltf::Semantic as S;
    let (t, d) = (a.data_type(), a.dimensions());
    let (ok, want) = match semantic {
        S::Positions | S::Normals => (matches!((t, d), (T::F32, D::Vec3)), "float VEC3"),
        S::Tangents => (matches!((t, d), (T::F32, D::Vec4)), "float VEC4"),
        S::TexCoords(_) => (
            matches!((t, d), (T::F32 | T::U8 | T::U16, D::Vec2)),
            "float, unsigned byte or unsigned short VEC2",
        ),
        S::Colors(_) => (
            matches!((t, d), (T::F32 | T::U8 | T::U16, D::Vec3 | D::Vec4)),
            "float, unsigned byte or unsigned short VEC3 or VEC4",
        ),
        _ => (true, ""), // not read
    };
    if ok {
        Ok(())
    } else {
        Err(type_error(a, &format!("{semantic:?}"), want, path, element))
    }
}

pub(super) fn type_error(
    a: &gltf::Accessor,
    what: &str,
    want: &str,
    path: &Path,
    element: &str,
) -> Error {
    Error::invalid(
        path,
        format!("{element}: accessor {}", a.index()),
        format!(
            "{what} must be {want}, but the accessor is {:?} {:?}",
            a.data_type(),
            a.dimensions()
        ),
    )
}
