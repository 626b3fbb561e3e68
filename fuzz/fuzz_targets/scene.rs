#![no_main]
// The TOML scene file: parsed, and when it parses, rendered tiny.
libfuzzer_sys::fuzz_target!(|data: &[u8]| tessera_fuzz::bounded(data.len(), || {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let dir = tessera_fuzz::scratch();
    let name = dir.join("f.toml");
    let Ok(mut sc) = tessera::io::scene::parse_scene(text, &name, &dir, &tessera_fuzz::scene_limits())
    else {
        return;
    };
    sc.settings.width = sc.settings.width.min(32);
    sc.settings.height = sc.settings.height.min(32);
    sc.settings.spp = sc.settings.spp.min(4);
    sc.settings.threads = None; // the global pool: see exercise() in src/lib.rs
    if let Some(st) = &mut sc.settings.shadows {
        st.resolution = st.resolution.min(64);
    }
    let triangles: usize = sc.draw.instances.iter().map(|i| i.mesh.indices.len()).sum();
    if triangles <= 50_000 {
        if let Ok((frame, _)) = tessera::render::render(&sc.draw, &sc.camera, &sc.settings, None) {
            assert!(frame.pixels.iter().all(|p| p.is_finite()), "non-finite pixel");
        }
    }
}));
