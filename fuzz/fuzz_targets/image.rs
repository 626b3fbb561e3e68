#![no_main]
// Image decoding as the texture loader calls it (PNG, JPEG, Radiance HDR, OpenEXR), then a
// mipmap pyramid of what decoded.
libfuzzer_sys::fuzz_target!(|data: &[u8]| tessera_fuzz::bounded(data.len(), || {
    let p = std::path::Path::new("f.png");
    if let Ok(t) = tessera::io::image::decode_texture(data, p, true, &tessera_fuzz::limits(), &mut Vec::new()) {
        if t.width() as u64 * t.height() as u64 <= 1 << 18 {
            let _ = tessera::texture::MipMap::new(
                t,
                tessera::texture::DownsampleFilter::Box,
                (tessera::texture::Wrap::Repeat, tessera::texture::Wrap::Repeat),
            );
        }
    }
}));
