//! Shared helpers of the integration tests: where the test models are, and golden images.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use tessera::render::Frame;

/// The `models/` folder of the Debian package `assimp-testmodels` (or `$TESSERA_MODELS`).
/// `scripts/test` installs the package; without it these tests fail and say so.
pub fn models() -> PathBuf {
    let p = std::env::var_os("TESSERA_MODELS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/share/assimp/models"));
    assert!(
        p.is_dir(),
        "test models not found at {}: run scripts/test (it installs the Debian package \
         assimp-testmodels) or set TESSERA_MODELS",
        p.display()
    );
    p
}

pub fn model(rel: &str) -> PathBuf {
    models().join(rel)
}

/// PSNR in dB between two 8-bit images of the same size (∞ when identical).
pub fn psnr(a: &[u8], b: &[u8]) -> f64 {
    assert_eq!(a.len(), b.len());
    let mse: f64 = a
        .iter()
        .zip(b)
        .map(|(&x, &y)| (x as f64 - y as f64).powi(2))
        .sum::<f64>()
        / a.len() as f64;
    if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (255.0f64 * 255.0 / mse).log10()
    }
}

/// Compares the frame (sRGB-encoded) with `tests/golden/NAME.png`, tolerantly: PSNR ≥ 40 dB.
/// With `TESSERA_BLESS=1` the golden image is (re)written instead. On a mismatch the frame is
/// written to `target/golden-failures/NAME.png` for inspection.
pub fn check_golden(name: &str, frame: &Frame) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    let golden = dir.join(format!("{name}.png"));
    let rgb = tessera::output::to_rgb8(frame, tessera::output::ColorSpace::Srgb);
    if std::env::var_os("TESSERA_BLESS").is_some() {
        tessera::output::write_frame(frame, &golden, tessera::output::ColorSpace::Srgb).unwrap();
        return;
    }
    let want = image::open(&golden)
        .unwrap_or_else(|e| panic!("{}: {e} (bless with TESSERA_BLESS=1)", golden.display()))
        .to_rgb8();
    assert_eq!(
        (want.width(), want.height()),
        (frame.width, frame.height),
        "{name}: size"
    );
    let p = psnr(want.as_raw(), &rgb);
    if p < 40.0 {
        let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/golden-failures");
        std::fs::create_dir_all(&out).unwrap();
        let f = out.join(format!("{name}.png"));
        tessera::output::write_frame(frame, &f, tessera::output::ColorSpace::Srgb).unwrap();
        panic!(
            "{name}: PSNR {p:.1} dB against the golden image (< 40); wrote {}",
            f.display()
        );
    }
}
