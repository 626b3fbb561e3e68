//! Compares the pixels of OpenEXR files pairwise, bit for bit (the files' bytes may differ in
//! block order and still hold the same image). Used by `scripts/same-images`.
//!
//!   cargo run --release --example same_pixels -- A.exr B.exr [A2.exr B2.exr ...]
//!
//! Prints one line per pair that differs (pixels differing, largest difference) and exits 1
//! if any pair differs or cannot be read.

use exr::prelude::read_first_rgba_layer_from_file;

fn pixels(path: &str) -> Result<(usize, usize, Vec<[f32; 4]>), String> {
    let img = read_first_rgba_layer_from_file(
        path,
        |res, _| {
            (
                res.width(),
                res.height(),
                vec![[0f32; 4]; res.width() * res.height()],
            )
        },
        |(w, _, px), pos, (r, g, b, a): (f32, f32, f32, f32)| {
            px[pos.y() * *w + pos.x()] = [r, g, b, a]
        },
    )
    .map_err(|e| format!("{path}: {e}"))?;
    Ok(img.layer_data.channel_data.pixels)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.is_empty() || !args.len().is_multiple_of(2) {
        eprintln!("usage: same_pixels A.exr B.exr [A2.exr B2.exr ...]");
        std::process::exit(2);
    }
    let mut failed = false;
    for pair in args.chunks(2) {
        match (pixels(&pair[0]), pixels(&pair[1])) {
            (Ok(a), Ok(b)) => {
                if (a.0, a.1) != (b.0, b.1) {
                    println!(
                        "{} {}: sizes {}×{} and {}×{}",
                        pair[0], pair[1], a.0, a.1, b.0, b.1
                    );
                    failed = true;
                    continue;
                }
                let (mut n, mut worst) = (0usize, 0f32);
                for (p, q) in a.2.iter().zip(&b.2) {
                    if p.iter().zip(q).any(|(x, y)| x.to_bits() != y.to_bits()) {
                        n += 1;
                        for (x, y) in p.iter().zip(q) {
                            worst = worst.max((x - y).abs());
                        }
                    }
                }
                if n > 0 {
                    println!(
                        "{} {}: {n} pixels differ, by at most {worst:e}",
                        pair[0], pair[1]
                    );
                    failed = true;
                }
            }
            (Err(e), _) | (_, Err(e)) => {
                println!("{e}");
                failed = true;
            }
        }
    }
    std::process::exit(i32::from(failed));
}
