#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| tessera_fuzz::bounded(data.len(), || {
    let p = tessera_fuzz::write("f.ply", data);
    tessera_fuzz::exercise(tessera::io::ply::load(&p, &tessera_fuzz::limits()));
}));
