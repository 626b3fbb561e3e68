//! How closely two 8-bit images agree: PSNR over all channels and the share of pixels whose
//! largest channel difference is more than 2/255 (the figures the backends' cross-validation
//! states).
//!
//! `cargo run --release --example agreement -- a.png b.png`

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [a, b] = args.as_slice() else {
        return Err("usage: agreement A.png B.png".into());
    };
    let a = image::open(a)?.to_rgb8();
    let b = image::open(b)?.to_rgb8();
    if a.dimensions() != b.dimensions() {
        return Err(format!(
            "sizes differ: {:?} and {:?}",
            a.dimensions(),
            b.dimensions()
        )
        .into());
    }
    let (mut se, mut over) = (0f64, 0usize);
    for (p, q) in a.pixels().zip(b.pixels()) {
        let mut worst = 0;
        for c in 0..3 {
            let d = (p[c] as i32 - q[c] as i32).abs();
            se += (d * d) as f64;
            worst = worst.max(d);
        }
        if worst > 2 {
            over += 1;
        }
    }
    let n = (a.width() * a.height()) as f64;
    let mse = se / (3.0 * n);
    let psnr = if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (255.0f64 * 255.0 / mse).log10()
    };
    println!(
        "psnr_db {psnr:.2} over_2_of_255 {:.4}%",
        over as f64 / n * 100.0
    );
    Ok(())
}
