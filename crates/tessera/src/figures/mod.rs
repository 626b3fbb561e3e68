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

/// Draws the decimal number `n` into `frame` with the built-in 3×5 digit font, each font pixel
/// `scale` pixels wide, top-left corner at (x, y) (for legends and labels).
pub fn draw_number(
    frame: &mut crate::render::Frame,
    x: u32,
    y: u32,
    n: usize,
    scale: u32,
    color: crate::math::Color,
) {
    let digits: Vec<usize> = n.to_string().bytes().map(|b| (b - b'0') as usize).collect();
    for (k, &d) in digits.iter().enumerate() {
        let x0 = x + k as u32 * 4 * scale;
        for (row, bits) in crate::texture::test_image::DIGITS[d].iter().enumerate() {
            for col in 0..3u32 {
                if bits >> (2 - col) & 1 == 1 {
                    fill_rect(
                        frame,
                        x0 + col * scale,
                        y + row as u32 * scale,
                        scale,
                        scale,
                        color,
                    );
                }
            }
        }
    }
}

/// Fills a rectangle of `frame` (clipped to it).
pub fn fill_rect(
    frame: &mut crate::render::Frame,
    x: u32,
    y: u32,
    w: u32,
    h: u32,
    color: crate::math::Color,
) {
    for yy in y..(y + h).min(frame.height) {
        for xx in x..(x + w).min(frame.width) {
            frame.pixels[(yy * frame.width + xx) as usize] = color;
        }
    }
}
