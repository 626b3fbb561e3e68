//! What the fuzz targets share: small limits (so that a fuzzed header cannot make one input
//! cost the run its memory), a private scratch folder for loaders that read from a path, and
//! the work after a successful load that `tessera render` and `tessera check` do (flatten the
//! scene graph, check topology, render a tiny frame), so fuzzed data reaches that code too.
//! The loaders are called directly, not through `io::load_model`, whose panic guard would
//! hide exactly what the fuzzer looks for.
//!
//! Every target runs under a resource-use oracle, [`bounded`]: an execution fails if its peak
//! heap use passes a fixed multiple of its input's size plus a constant, which is how a small
//! file that asks for gigabytes (an image named twelve times, a mesh instanced fifty thousand
//! times) shows up as a crash instead of going unnoticed under the limits.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use std::path::PathBuf;
use tessera::io::{Limits, Loaded};

/// The system allocator, counting the bytes in use and their peak.
pub struct Counting;

static IN_USE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn grew(by: usize) {
    let now = IN_USE.fetch_add(by, Ordering::Relaxed) + by;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

// SAFETY: every call is forwarded unchanged to `System`, which upholds GlobalAlloc's contract;
// the counters only observe sizes. (A global allocator cannot be written without `unsafe`:
// this one lives in the fuzz crate, never in the library.)
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = System.alloc(l);
        if !p.is_null() {
            grew(l.size());
        }
        p
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        let p = System.alloc_zeroed(l);
        if !p.is_null() {
            grew(l.size());
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l);
        IN_USE.fetch_sub(l.size(), Ordering::Relaxed);
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        let q = System.realloc(p, l, new);
        if !q.is_null() {
            IN_USE.fetch_sub(l.size(), Ordering::Relaxed);
            grew(new);
        }
        q
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Peak heap use an execution may reach: this many times its input's size, plus [`SLACK`].
pub const PER_INPUT_BYTE: usize = 64;
/// What any input may use besides: [`limits`] let one image decode to 64 MiB of texels (and
/// its mipmaps a third more), a mesh reach 2^20 elements, and a frame be set up.
pub const SLACK: usize = 256 << 20;

/// Runs `f` (one execution on an input of `input_len` bytes) and fails if its peak heap use
/// passes `PER_INPUT_BYTE × input_len + SLACK`.
pub fn bounded(input_len: usize, f: impl FnOnce()) {
    let base = IN_USE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    f();
    let used = PEAK.load(Ordering::Relaxed).saturating_sub(base);
    let allowed = PER_INPUT_BYTE.saturating_mul(input_len).saturating_add(SLACK);
    assert!(
        used <= allowed,
        "resource oracle: {used} bytes at peak for a {input_len}-byte input (allowed {allowed})"
    );
}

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
