//! Accessor elements read straight from their buffer view's bytes. The gltf crate's readers
//! take every element through an iterator that dispatches on the stride and the component
//! type per item; walking the checked bytes with the type fixed outside the loop does the same
//! reads in a fraction of the instructions (docs/performance.md has the figures). Only what
//! the bytes give as they are is read here (f32 components, unsigned indices, no sparse
//! substitution); anything else is left to the gltf reader (`None`).

use super::Ctx;
use gltf::accessor::{DataType, Dimensions};

impl Ctx<'_> {
    /// The elements of `a`, `len` bytes each at its stride, as they lie in its view (after
    /// [`Ctx::check_accessor`], which checks that they fit).
    fn elements(&self, a: &gltf::Accessor, len: usize) -> Option<impl Iterator<Item = &[u8]>> {
        if a.sparse().is_some() {
            return None;
        }
        let view = a.view()?;
        let bytes = self.buffers.get(view.buffer().index())?;
        let start = view.offset().checked_add(a.offset())?;
        let end = view.offset().checked_add(view.length())?;
        let stride = view.stride().unwrap_or(len);
        let count = a.count();
        if count == 0 {
            return Some(bytes[..0].chunks(1).take(0));
        }
        if stride < len {
            return None;
        }
        let need = stride.checked_mul(count - 1)?.checked_add(len)?;
        if start.checked_add(need)? > end.min(bytes.len()) {
            return None;
        }
        Some(bytes[start..start + need].chunks(stride).take(count))
    }

    /// The accessor's elements of `N` f32 components, each made into a `T` by `f`, when it
    /// holds f32 `N`-vectors (or scalars, N = 1).
    pub(super) fn read_f32<const N: usize, T>(
        &self,
        a: &gltf::Accessor,
        f: impl Fn([f32; N]) -> T,
    ) -> Option<Vec<T>> {
        if a.data_type() != DataType::F32 || a.dimensions().multiplicity() != N || a.normalized() {
            return None;
        }
        let it = self.elements(a, 4 * N)?;
        Some(
            it.map(|e| {
                let e = &e[..4 * N];
                f(std::array::from_fn(|k| {
                    f32::from_le_bytes([e[4 * k], e[4 * k + 1], e[4 * k + 2], e[4 * k + 3]])
                }))
            })
            .collect(),
        )
    }

    /// An index accessor's values (unsigned bytes, shorts or ints), widened to u32.
    pub(super) fn read_indices(&self, a: &gltf::Accessor) -> Option<Vec<u32>> {
        if a.dimensions() != Dimensions::Scalar {
            return None;
        }
        Some(match a.data_type() {
            DataType::U8 => self.elements(a, 1)?.map(|e| u32::from(e[0])).collect(),
            DataType::U16 => self
                .elements(a, 2)?
                .map(|e| u32::from(u16::from_le_bytes([e[0], e[1]])))
                .collect(),
            DataType::U32 => self
                .elements(a, 4)?
                .map(|e| u32::from_le_bytes([e[0], e[1], e[2], e[3]]))
                .collect(),
            _ => return None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::{buffers::load_buffers, preflight::preflight, primitives::check_type};
    use super::*;
    use crate::io::Limits;
    use std::collections::HashMap;
    use std::path::{Path, PathBuf};

    fn gltf_files(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                gltf_files(&p, out);
            } else if p.extension().is_some_and(|x| x == "gltf" || x == "glb") {
                out.push(p);
            }
        }
    }

    /// A file of its own with what the real files lack: positions, normals and texture
    /// coordinates interleaved in one view (stride 32, the last two at byte offsets 12 and
    /// 24), unsigned byte and unsigned short indices, an accessor at an offset into its view.
    fn interleaved_file() -> PathBuf {
        let dir = std::env::temp_dir().join(format!("tessera-gltf-read-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut bin: Vec<u8> = Vec::new();
        for k in 0..5u32 {
            let f = k as f32;
            for x in [
                f,
                1.5 - f,
                -0.25 * f,
                0.0,
                1.0,
                -0.0,
                0.5 * f,
                1.0 - 0.125 * f,
            ] {
                bin.extend(x.to_le_bytes());
            }
        }
        bin.extend([0u8, 1, 2, 2, 3, 4, 0, 0]); // u8 indices (6), padding
        for i in [4u16, 3, 2, 2, 1, 0] {
            bin.extend(i.to_le_bytes());
        }
        let json = format!(
            r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"uri":"b.bin","byteLength":{len}}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":160,"byteStride":32}},
{{"buffer":0,"byteOffset":160,"byteLength":6}},{{"buffer":0,"byteOffset":168,"byteLength":12}}],
"accessors":[{{"bufferView":0,"byteOffset":0,"componentType":5126,"count":5,"type":"VEC3","min":[0,-2.5,-1],"max":[4,1.5,0]}},
{{"bufferView":0,"byteOffset":12,"componentType":5126,"count":5,"type":"VEC3"}},
{{"bufferView":0,"byteOffset":24,"componentType":5126,"count":5,"type":"VEC2"}},
{{"bufferView":1,"componentType":5121,"count":6,"type":"SCALAR"}},
{{"bufferView":2,"componentType":5123,"count":6,"type":"SCALAR"}},
{{"bufferView":0,"byteOffset":32,"componentType":5126,"count":4,"type":"VEC3","min":[1,-2.5,-1],"max":[4,0.5,0]}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1,"TEXCOORD_0":2}},"indices":3}},
{{"attributes":{{"POSITION":5}},"indices":4}}]}}],
"nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0}}"#,
            len = bin.len()
        );
        std::fs::write(dir.join("b.bin"), &bin).unwrap();
        let path = dir.join("interleaved.gltf");
        std::fs::write(&path, json).unwrap();
        path
    }

    /// The bits of each element's components, to compare NaNs and signed zeros too.
    fn bits<const N: usize>(v: &[[f32; N]]) -> Vec<[u32; N]> {
        v.iter().map(|e| e.map(f32::to_bits)).collect()
    }

    #[test]
    fn direct_reads_give_what_the_gltf_readers_give() {
        // Every glTF file of assimp-testmodels and of the fuzz regressions that loads: each
        // primitive's attributes and indices read from the bytes against the gltf crate's
        // readers, bit for bit, wherever the direct read takes the accessor.
        let models = std::env::var_os("TESSERA_MODELS")
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from("/usr/share/assimp/models"));
        assert!(
            models.is_dir(),
            "{} is missing: install assimp-testmodels or set TESSERA_MODELS",
            models.display()
        );
        let mut files = Vec::new();
        gltf_files(&models, &mut files);
        gltf_files(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/regressions/gltf"),
            &mut files,
        );
        files.push(interleaved_file());
        let limits = Limits::default();
        let (mut direct, mut attributes, mut own) = (0, 0, 0);
        for path in &files {
            let Ok(bytes) = std::fs::read(path) else {
                continue;
            };
            if preflight(&bytes, path).is_err() {
                continue;
            }
            let Ok(gltf) = gltf::Gltf::from_slice(&bytes) else {
                continue;
            };
            let doc = gltf.document;
            let Ok(buffers) = load_buffers(&doc, gltf.blob, path, &limits) else {
                continue;
            };
            let ctx = Ctx {
                doc: &doc,
                path,
                limits: &limits,
                buffers: &buffers,
                textures: HashMap::new(),
                warnings: Vec::new(),
            };
            for mesh in doc.meshes() {
                for prim in mesh.primitives() {
                    let reader = prim.reader(|b| buffers.get(b.index()).map(|d| d.as_slice()));
                    let ok = |a: &gltf::Accessor| ctx.check_accessor(a, "test").is_ok();
                    for (sem, a) in prim.attributes() {
                        if !ok(&a) || check_type(&sem, &a, path, "test").is_err() {
                            continue;
                        }
                        attributes += 1;
                        use gltf::Semantic as S;
                        let same = match sem {
                            S::Positions => ctx.read_f32(&a, |v: [f32; 3]| v).map(|d| {
                                let want: Vec<_> =
                                    reader.read_positions().into_iter().flatten().collect();
                                bits(&d) == bits(&want)
                            }),
                            S::Normals => ctx.read_f32(&a, |v: [f32; 3]| v).map(|d| {
                                let want: Vec<_> =
                                    reader.read_normals().into_iter().flatten().collect();
                                bits(&d) == bits(&want)
                            }),
                            S::Tangents => ctx.read_f32(&a, |v: [f32; 4]| v).map(|d| {
                                let want: Vec<_> =
                                    reader.read_tangents().into_iter().flatten().collect();
                                bits(&d) == bits(&want)
                            }),
                            S::TexCoords(set) => ctx.read_f32(&a, |v: [f32; 2]| v).map(|d| {
                                let want: Vec<_> = reader
                                    .read_tex_coords(set)
                                    .into_iter()
                                    .flat_map(|t| t.into_f32())
                                    .collect();
                                bits(&d) == bits(&want)
                            }),
                            S::Colors(0) => ctx
                                .read_f32(&a, |v: [f32; 4]| v)
                                .or_else(|| ctx.read_f32(&a, |[r, g, b]: [f32; 3]| [r, g, b, 1.0]))
                                .map(|d| {
                                    let want: Vec<_> = reader
                                        .read_colors(0)
                                        .into_iter()
                                        .flat_map(|c| c.into_rgba_f32())
                                        .collect();
                                    bits(&d) == bits(&want)
                                }),
                            _ => None,
                        };
                        if let Some(same) = same {
                            assert!(
                                same,
                                "{}: {sem:?} of accessor {}",
                                path.display(),
                                a.index()
                            );
                            direct += 1;
                            own += usize::from(path.ends_with("interleaved.gltf"));
                        }
                    }
                    if let Some(a) = prim.indices().filter(ok) {
                        attributes += 1;
                        if let Some(d) = ctx.read_indices(&a) {
                            let want: Vec<u32> = reader
                                .read_indices()
                                .into_iter()
                                .flat_map(|i| i.into_u32())
                                .collect();
                            assert_eq!(d, want, "{}: indices {}", path.display(), a.index());
                            direct += 1;
                            own += usize::from(path.ends_with("interleaved.gltf"));
                        }
                    }
                }
            }
        }
        assert_eq!(own, 6, "the interleaved file's accessors");
        // Most accessors of real files are read directly (so the comparison is not empty).
        assert!(
            direct > 200 && direct * 10 > attributes * 8,
            "{direct} of {attributes}"
        );
    }
}
