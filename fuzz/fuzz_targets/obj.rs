#![no_main]
// OBJ geometry (and any `mtllib` it names, which will be missing: the warning path).
libfuzzer_sys::fuzz_target!(|data: &[u8]| tessera_fuzz::bounded(data.len(), || {
    let p = tessera_fuzz::write("f.obj", data);
    tessera_fuzz::exercise(tessera::io::obj::load(&p, &tessera_fuzz::limits()));
}));
