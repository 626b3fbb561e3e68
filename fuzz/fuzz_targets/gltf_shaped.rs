#![no_main]
// glTF generated from its grammar: arbitrary bytes become a document with accessors, buffer
// views, meshes, nodes, materials, textures and images that refer to one another by index
// (sometimes past the end), with counts, offsets and strides drawn from edge values (0, 1,
// just past a boundary, 2^32, 2^64 − 2), written as a GLB around an arbitrary binary chunk.
// Byte-level fuzzing rarely gets a JSON document this far; this reaches the reader's checks
// of references, sizes and sharing (and the resource oracle sees what sharing saves).
use libfuzzer_sys::arbitrary::{self, Arbitrary};
use serde_json::{json, Value};

#[derive(Arbitrary, Debug)]
enum Num {
    Small(u8),
    Mid(u16),
    Edge(EdgeValue),
}

#[derive(Arbitrary, Debug)]
enum EdgeValue {
    Zero,
    One,
    U32Max,
    Pow32,
    NearU64Max,
    NegativeOne,
}

impl Num {
    fn value(&self) -> Value {
        match self {
            Num::Small(x) => json!(*x),
            Num::Mid(x) => json!(*x),
            Num::Edge(EdgeValue::Zero) => json!(0),
            Num::Edge(EdgeValue::One) => json!(1),
            Num::Edge(EdgeValue::U32Max) => json!(u32::MAX),
            Num::Edge(EdgeValue::Pow32) => json!(1u64 << 32),
            Num::Edge(EdgeValue::NearU64Max) => json!(u64::MAX - 1),
            Num::Edge(EdgeValue::NegativeOne) => json!(-1),
        }
    }
}

#[derive(Arbitrary, Debug)]
struct View {
    offset: Num,
    length: Num,
    stride: Option<u8>,
}

#[derive(Arbitrary, Debug)]
struct Accessor {
    view: Option<u8>,
    offset: Option<Num>,
    count: Num,
    component: u8,
    kind: u8,
    normalized: bool,
}

#[derive(Arbitrary, Debug)]
struct Prim {
    position: u8,
    normal: Option<u8>,
    uv: Option<u8>,
    color: Option<u8>,
    indices: Option<u8>,
    mode: Option<u8>,
    material: Option<u8>,
}

#[derive(Arbitrary, Debug)]
struct Node {
    mesh: Option<u8>,
    children: Vec<u8>,
    translation: Option<[i8; 3]>,
    scale: Option<i8>,
}

#[derive(Arbitrary, Debug)]
struct Doc {
    views: Vec<View>,
    accessors: Vec<Accessor>,
    meshes: Vec<Vec<Prim>>,
    nodes: Vec<Node>,
    scene: Vec<u8>,
    /// Materials by base-colour texture index; textures by image index; images by view.
    materials: Vec<Option<u8>>,
    textures: Vec<u8>,
    images: Vec<u8>,
    bin: Vec<u8>,
}

const COMPONENTS: [u32; 6] = [5120, 5121, 5122, 5123, 5125, 5126];
const KINDS: [&str; 7] = ["SCALAR", "VEC2", "VEC3", "VEC4", "MAT2", "MAT3", "MAT4"];

fn document(d: &Doc) -> Value {
    let views: Vec<Value> = d
        .views
        .iter()
        .map(|v| {
            let mut o = json!({"buffer": 0, "byteOffset": v.offset.value(), "byteLength": v.length.value()});
            if let Some(s) = v.stride {
                o["byteStride"] = json!(s);
            }
            o
        })
        .collect();
    let accessors: Vec<Value> = d
        .accessors
        .iter()
        .map(|a| {
            let mut o = json!({
                "componentType": COMPONENTS[a.component as usize % COMPONENTS.len()],
                "count": a.count.value(),
                "type": KINDS[a.kind as usize % KINDS.len()],
                "normalized": a.normalized,
                "min": [0, 0, 0], "max": [1, 1, 1],
            });
            if let Some(v) = a.view {
                o["bufferView"] = json!(v);
            }
            if let Some(off) = &a.offset {
                o["byteOffset"] = off.value();
            }
            o
        })
        .collect();
    let meshes: Vec<Value> = d
        .meshes
        .iter()
        .map(|prims| {
            let prims: Vec<Value> = prims
                .iter()
                .map(|p| {
                    let mut attributes = json!({"POSITION": p.position});
                    for (name, a) in [("NORMAL", p.normal), ("TEXCOORD_0", p.uv), ("COLOR_0", p.color)] {
                        if let Some(a) = a {
                            attributes[name] = json!(a);
                        }
                    }
                    let mut o = json!({"attributes": attributes});
                    if let Some(i) = p.indices {
                        o["indices"] = json!(i);
                    }
                    if let Some(m) = p.mode {
                        o["mode"] = json!(m % 8);
                    }
                    if let Some(m) = p.material {
                        o["material"] = json!(m);
                    }
                    o
                })
                .collect();
            json!({"primitives": prims})
        })
        .collect();
    let nodes: Vec<Value> = d
        .nodes
        .iter()
        .map(|n| {
            let mut o = json!({});
            if let Some(m) = n.mesh {
                o["mesh"] = json!(m);
            }
            if !n.children.is_empty() {
                o["children"] = json!(n.children);
            }
            if let Some(t) = n.translation {
                o["translation"] = json!(t);
            }
            if let Some(s) = n.scale {
                o["scale"] = json!([s, s, s]);
            }
            o
        })
        .collect();
    let materials: Vec<Value> = d
        .materials
        .iter()
        .map(|t| match t {
            Some(t) => json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": t}}}),
            None => json!({}),
        })
        .collect();
    let textures: Vec<Value> = d.textures.iter().map(|i| json!({"source": i})).collect();
    let images: Vec<Value> = d
        .images
        .iter()
        .map(|v| json!({"bufferView": v, "mimeType": "image/png"}))
        .collect();
    json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": d.scene}],
        "nodes": nodes, "meshes": meshes, "materials": materials,
        "textures": textures, "images": images,
        "accessors": accessors, "bufferViews": views,
        "buffers": [{"byteLength": d.bin.len()}],
    })
}

fn glb(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let pad = |v: &[u8], fill: u8| {
        let mut v = v.to_vec();
        while v.len() % 4 != 0 {
            v.push(fill);
        }
        v
    };
    let (j, b) = (pad(json, b' '), pad(bin, 0));
    let total = (12 + 8 + j.len() + 8 + b.len()) as u32;
    let mut out = Vec::with_capacity(total as usize);
    for w in [0x4654_6C67u32, 2, total, j.len() as u32, 0x4E4F_534A] {
        out.extend(w.to_le_bytes());
    }
    out.extend(j);
    for w in [b.len() as u32, 0x004E_4942] {
        out.extend(w.to_le_bytes());
    }
    out.extend(b);
    out
}

libfuzzer_sys::fuzz_target!(|doc: Doc| {
    let json = serde_json::to_vec(&document(&doc)).expect("a Value serialises");
    let bytes = glb(&json, &doc.bin);
    tessera_fuzz::bounded(bytes.len(), || {
        let p = tessera_fuzz::write("shaped.glb", &bytes);
        tessera_fuzz::exercise(tessera::io::gltf::load(&p, &tessera_fuzz::limits()));
    });
});
