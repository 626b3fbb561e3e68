#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| tessera_fuzz::bounded(data.len(), || {
    let p = tessera_fuzz::write("f.stl", data);
    tessera_fuzz::exercise(tessera::io::stl::load(&p, &tessera_fuzz::limits()));
}));
