//! Soak test (hostile input under load): renders the built-in demo and every model of the real-model
//! corpus in a loop, in one process, with several threads, for a given time; checks that each
//! image is identical to its first rendering and reports resident memory after the first round
//! and at the end. Not part of `cargo test`; run it with `scripts/soak [SECONDS]`.
//!
//!   cargo run --release -p tessera --example soak -- [SECONDS] [THREADS]

use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};
use std::path::PathBuf;
use std::time::{Duration, Instant};
use tessera::io::scene::scene_from_model;
use tessera::io::Limits;
use tessera::render::{render, RenderSettings};

/// Resident set size of this process in KiB (Linux), and its peak.
fn rss_kib() -> (u64, u64) {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let field = |name: &str| {
        status
            .lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(0)
    };
    (field("VmRSS:"), field("VmHWM:"))
}

fn hash(frame: &tessera::render::Frame) -> u64 {
    let mut h = DefaultHasher::new();
    for p in &frame.pixels {
        p.x.to_bits().hash(&mut h);
        p.y.to_bits().hash(&mut h);
        p.z.to_bits().hash(&mut h);
    }
    h.finish()
}

fn main() {
    let mut args = std::env::args().skip(1);
    let secs: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(600);
    let threads: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(4);
    let models = std::env::var_os("TESSERA_MODELS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/share/assimp/models"));
    let files = tessera::io::model_files_under(&models);
    let settings = RenderSettings {
        width: 320,
        height: 240,
        spp: 4,
        threads: Some(threads),
        ..Default::default()
    };
    // One job: the demo (None) or a model; its result: the image's hash, or the error text.
    let job = |f: &Option<PathBuf>| -> Result<u64, String> {
        let scene = match f {
            None => {
                let mut d = tessera::demo::demo_scene().map_err(|e| e.to_string())?;
                d.settings.width = 480;
                d.settings.height = 270;
                d.settings.threads = Some(threads);
                d
            }
            Some(p) => scene_from_model(p, settings.clone(), &Limits::default(), true)
                .map_err(|e| e.to_string())?,
        };
        let (frame, _) =
            render(&scene.draw, &scene.camera, &scene.settings, None).map_err(|e| e.to_string())?;
        Ok(hash(&frame))
    };
    let jobs: Vec<Option<PathBuf>> = std::iter::once(None)
        .chain(files.into_iter().map(Some))
        .collect();
    let t0 = Instant::now();
    let first: Vec<Result<u64, String>> = jobs.iter().map(job).collect();
    let rendered = first.iter().filter(|r| r.is_ok()).count();
    let (rss_start, _) = rss_kib();
    println!(
        "soak: {} jobs ({rendered} render, {} refused), {threads} threads, {secs} s; first round {:.1} s, RSS after it {} MiB",
        jobs.len(),
        jobs.len() - rendered,
        t0.elapsed().as_secs_f64(),
        rss_start / 1024
    );
    let (mut rounds, mut mismatches) = (1u64, 0u64);
    let mut series = vec![rss_start / 1024];
    let deadline = t0 + Duration::from_secs(secs);
    while Instant::now() < deadline {
        for (j, want) in jobs.iter().zip(&first) {
            let got = job(j);
            if &got != want {
                mismatches += 1;
                eprintln!("soak: {j:?} differs from its first run: {got:?} vs {want:?}");
            }
        }
        rounds += 1;
        series.push(rss_kib().0 / 1024);
    }
    let (rss_end, peak) = rss_kib();
    println!(
        "soak: {rounds} rounds in {:.0} s, {mismatches} mismatches; RSS after round 1 {} MiB, at the end {} MiB, peak {} MiB",
        t0.elapsed().as_secs_f64(),
        rss_start / 1024,
        rss_end / 1024,
        peak / 1024
    );
    // RSS (MiB) after rounds spread over the run: flat, not climbing, is what we want.
    let step = series.len().div_ceil(16).max(1);
    let shown: Vec<String> = series.iter().step_by(step).map(|m| m.to_string()).collect();
    println!(
        "soak: RSS after every {step} round(s), MiB: {}",
        shown.join(" ")
    );
    if mismatches > 0 {
        std::process::exit(1);
    }
}
