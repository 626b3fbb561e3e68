//! `tessera figure grazing-plane`: Figures 11.3 and 11.21 as a measurement: every texture
//! filter on the grazing plane against the exact per-pixel average, with PSNR, texels read
//! per pixel and frame times.

use super::FigureArgs;
use crate::Ctx;
use anyhow::{bail, Context, Result};
use tessera::output::ColorSpace;

pub(crate) fn grazing_plane(args: &FigureArgs, ctx: &Ctx) -> Result<()> {
    use tessera::figures::grazing;
    use tessera::texture::{Filter, Layout};
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| std::path::PathBuf::from("figures"));
    std::fs::create_dir_all(&output)
        .with_context(|| format!("cannot create {}", output.display()))?;
    eprintln!("computing the exact reference ...");
    let reference = grazing::exact_reference(grazing::WIDTH, grazing::HEIGHT);
    let filters = [
        Filter::Nearest,
        Filter::Bilinear,
        Filter::Trilinear,
        Filter::Anisotropic,
        Filter::Ewa,
    ];
    eprintln!(
        "rendering {} filters × {} frames ...",
        filters.len(),
        args.frames + 1
    );
    let results = grazing::evaluate_with(
        &filters,
        args.frames,
        args.max_aniso,
        Layout::RowMajor, // the scene file's (and the library's) default
        args.backend.unwrap_or_default(),
        &reference,
    )?;
    let (w, h) = (grazing::WIDTH, grazing::HEIGHT);
    let ref_frame = tessera::render::Frame {
        width: w,
        height: h,
        pixels: reference
            .iter()
            .map(|&v| tessera::math::Vec3::splat(v as f32))
            .collect(),
    };
    let write = |name: &str, f: &tessera::render::Frame| -> Result<()> {
        let p = output.join(name);
        tessera::output::write_frame_with(f, &p, ColorSpace::Linear, ctx.clobber)
            .context("cannot write")
    };
    write("grazing_reference.png", &ref_frame)?;
    for r in &results {
        write(&format!("grazing_{}.png", r.filter), &r.frame)?;
    }
    // Contact sheet: the rows 330–489 of each image (the far band and what lies below it),
    // stacked: reference, nearest, bilinear, trilinear, aniso, ewa.
    let (r0, r1) = (330u32, 490u32);
    let mut sheet = Vec::new();
    for f in std::iter::once(&ref_frame).chain(results.iter().map(|r| &r.frame)) {
        sheet.extend_from_slice(&f.pixels[(r0 * w) as usize..(r1 * w) as usize]);
    }
    let sheet = tessera::render::Frame {
        width: w,
        height: (r1 - r0) * 6,
        pixels: sheet,
    };
    write("grazing_contact_sheet.png", &sheet)?;
    let tri = results
        .iter()
        .find(|r| r.filter == Filter::Trilinear)
        .map(|r| r.median_ms)
        .unwrap_or(1.0);
    println!("| filter | PSNR whole (dB) | PSNR far band (dB) | texels/pixel | median ms | min ms | time / trilinear |");
    println!("|---|---|---|---|---|---|---|");
    for r in &results {
        println!(
            "| {} | {:.2} | {:.2} | {:.1} | {:.1} | {:.1} | {:.2} |",
            r.filter,
            r.psnr_whole,
            r.psnr_far,
            r.texels_per_pixel,
            r.median_ms,
            r.min_ms,
            r.median_ms / tri
        );
    }
    for p in &args.compare {
        let img = image::open(p)
            .with_context(|| format!("cannot read {}", p.display()))?
            .to_rgb8();
        if (img.width(), img.height()) != (w, h) {
            bail!(
                "{}: is {}×{}, the test is {w}×{h}",
                p.display(),
                img.width(),
                img.height()
            );
        }
        let grey: Vec<u8> = img.as_raw().chunks_exact(3).map(|c| c[0]).collect();
        println!(
            "| {} | {:.2} | {:.2} | | | | |",
            p.display(),
            tessera::figures::psnr(&grey, &reference, w as usize, None),
            tessera::figures::psnr(&grey, &reference, w as usize, Some(grazing::FAR_BAND))
        );
    }
    if args.layouts {
        let sub = [Filter::Trilinear, Filter::Anisotropic];
        // Interleave the two layouts round by round.
        let mut rows: Vec<(Layout, Vec<tessera::figures::grazing::FilterResult>)> = Vec::new();
        for layout in [Layout::RowMajor, Layout::Tiled] {
            rows.push((
                layout,
                grazing::evaluate(&sub, args.frames, args.max_aniso, layout, &reference)?,
            ));
        }
        println!();
        println!("| filter | row-major median ms | tiled median ms | tiled / row-major |");
        println!("|---|---|---|---|");
        for (k, f) in sub.iter().enumerate() {
            let (a, b) = (rows[0].1[k].median_ms, rows[1].1[k].median_ms);
            println!("| {f} | {a:.1} | {b:.1} | {:.3} |", b / a);
        }
    }
    eprintln!("wrote the images to {}", output.display());
    Ok(())
}
