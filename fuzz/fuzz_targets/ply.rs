#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let p = tessera_fuzz::write("f.ply", data);
    tessera_fuzz::exercise(tessera::io::ply::load(&p, &tessera_fuzz::limits()));
});
