#![no_main]
// glTF 2.0 as JSON (.gltf) or binary (.glb, chosen by the magic), with external files missing.
libfuzzer_sys::fuzz_target!(|data: &[u8]| tessera_fuzz::bounded(data.len(), || {
    let name = if data.starts_with(b"glTF") { "f.glb" } else { "f.gltf" };
    let p = tessera_fuzz::write(name, data);
    tessera_fuzz::exercise(tessera::io::gltf::load(&p, &tessera_fuzz::limits()));
}));
