//! The text's figures as scenes and measurements, used by `tessera figure` and the tests.

pub mod grazing;

/// PSNR in dB of 8-bit values against a reference in [0, 1] (both one value per pixel),
/// optionally over the rows `rows` only (image width `width`).
pub fn psnr(values: &[u8], reference: &[f64], width: usize, rows: Option<(usize, usize)>) -> f64 {
    assert_eq!(values.len(), reference.len());
    let (r0, r1) = rows.unwrap_or((0, values.len() / width - 1));
    let mut se = 0.0;
    let mut n = 0usize;
    for row in r0..=r1 {
        for x in 0..width {
            let i = row * width + x;
            let d = values[i] as f64 - reference[i] * 255.0;
            se += d * d;
            n += 1;
        }
    }
    let mse = se / n as f64;
    if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (255.0 * 255.0 / mse).log10()
    }
}
