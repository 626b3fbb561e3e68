//! Frame benchmark: the built-in demo scene at 1920×1080, timed in one process.
//!
//! Run with `cargo bench -p tessera --bench frame` (optionally `-- FRAMES`). Each case renders
//! warm-up frames, then timed frames, and reports min / median / max milliseconds. Machines here
//! are noisy, so every case is also given as a ratio to a baseline measured in the same run, the
//! same frame on one thread, interleaved with the case so that load changes hit both alike.

use std::time::Instant;
use tessera::render::render;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

fn main() {
    let frames: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(15);
    let mut demo = tessera::demo::demo_scene().expect("demo scene");
    demo.settings.width = 1920;
    demo.settings.height = 1080;
    let cases: [(&str, u32, Option<usize>); 3] = [
        ("1 spp, all cores", 1, None),
        ("4 spp (2×2), all cores", 4, None),
        ("1 spp, 1 thread (baseline)", 1, Some(1)),
    ];
    let mut times = vec![Vec::new(); cases.len()];
    let time_one = |spp: u32, threads: Option<usize>| {
        let mut s = demo.settings.clone();
        s.spp = spp;
        s.threads = threads;
        let t = Instant::now();
        let (frame, _) = render(&demo.draw, &demo.camera, &s, None).expect("render");
        std::hint::black_box(&frame);
        t.elapsed().as_secs_f64() * 1e3
    };
    for &(_, spp, th) in &cases {
        for _ in 0..2 {
            time_one(spp, th); // warm-up
        }
    }
    // Interleave the cases frame by frame.
    for _ in 0..frames {
        for (k, &(_, spp, th)) in cases.iter().enumerate() {
            times[k].push(time_one(spp, th));
        }
    }
    let tris = demo.draw.triangle_count();
    println!(
        "demo scene, 1920×1080, {tris} triangles, {frames} timed frames per case, {} cores",
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    );
    let base = median(&mut times[cases.len() - 1].clone());
    for (k, (name, _, _)) in cases.iter().enumerate() {
        let v = &mut times[k];
        let med = median(v);
        let (min, max) = (v[0], v[v.len() - 1]);
        println!(
            "{name:<28} median {med:8.2} ms  min {min:8.2}  max {max:8.2}  ratio to baseline {:.3}",
            med / base
        );
    }
}
