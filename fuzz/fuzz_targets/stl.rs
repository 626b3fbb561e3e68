#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let p = tessera_fuzz::write("f.stl", data);
    tessera_fuzz::exercise(tessera::io::stl::load(&p, &tessera_fuzz::limits()));
});
