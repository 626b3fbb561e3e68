//! What the fuzz targets share: small limits (so that a fuzzed header cannot make one input
//! cost the run its memory), a private scratch folder for loaders that read from a path, and
//! the work after a successful load that `tessera render` and `tessera check` do (flatten the
//! scene graph, check topology, render a tiny frame), so fuzzed data reaches that code too.
//! The loaders are called directly, not through `io::load_model`, whose panic guard would
//! hide exactly what the fuzzer looks for.

use std::path::PathBuf;
use tessera::io::{Limits, Loaded};

/// Limits small enough for thousands of executions a second, large enough for real files.
pub fn limits() -> Limits {
    Limits {
        max_image_side: 2048,
        max_image_bytes: 64 << 20,
        max_elements: 1 << 20,
        ..Limits::default()
    }
}

/// Tighter limits for scene files, whose one-line requests (a 2048² built-in texture, a
/// 10⁶-triangle generated sphere) would otherwise make each execution take a second.
pub fn scene_limits() -> Limits {
    Limits {
        max_image_side: 256,
        max_image_bytes: 4 << 20,
        max_elements: 1 << 16,
        ..Limits::default()
    }
}

/// A scratch folder of this process's own.
pub fn scratch() -> PathBuf {
    let d = std::env::temp_dir().join(format!("tessera-fuzz-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&d);
    d
}

/// Writes `bytes` to `name` in the scratch folder and returns its path.
pub fn write(name: &str, bytes: &[u8]) -> PathBuf {
    let p = scratch().join(name);
    std::fs::write(&p, bytes).expect("scratch folder is writable");
    p
}

/// Everything downstream of a successful load that `render` and `check` do, cheaply.
pub fn exercise(r: tessera::Result<Loaded>) {
    let Ok(loaded) = r else { return };
    let Ok(mut draw) = loaded.scene.flatten() else { return };
    let mut triangles = 0;
    for inst in draw.instances.iter().take(16) {
        triangles += inst.mesh.indices.len();
        if inst.mesh.indices.len() <= 20_000 {
            let _ = tessera::mesh::topology::report(&inst.mesh, true);
        }
    }
    if draw.instances.is_empty() || triangles > 20_000 {
        return;
    }
    let camera = tessera::io::scene::auto_camera(&draw, 1.0);
    draw.lights = tessera::io::scene::default_lights(&camera);
    draw.prepare_tangents();
    let settings = tessera::render::RenderSettings {
        width: 24,
        height: 24,
        // The global pool (scripts/fuzz sets RAYON_NUM_THREADS=1), not a pool per input: a
        // pool's worker threads exit asynchronously after it is dropped, and LeakSanitizer
        // then reports their thread-local scratch buffers as leaks (a false positive).
        threads: None,
        ..Default::default()
    };
    if let Ok((frame, _)) = tessera::render::render(&draw, &camera, &settings, None) {
        assert!(
            frame.pixels.iter().all(|p| p.is_finite()),
            "non-finite pixel in the output"
        );
    }
}
