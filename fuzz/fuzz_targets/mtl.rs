#![no_main]
// An MTL library (fuzzed) used by a fixed, textured OBJ.
const OBJ: &[u8] = b"mtllib f.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nusemtl m\nf 1/1/1 2/2/1 3/3/1\n";
libfuzzer_sys::fuzz_target!(|data: &[u8]| tessera_fuzz::bounded(data.len(), || {
    let p = tessera_fuzz::write("m.obj", OBJ);
    tessera_fuzz::write("f.mtl", data);
    tessera_fuzz::exercise(tessera::io::obj::load(&p, &tessera_fuzz::limits()));
}));
