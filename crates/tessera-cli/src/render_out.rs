//! Where a render's images go: a turntable's numbered names, and a frame written with its
//! AOVs (inside an EXR, or beside an 8-bit image) or its alpha.

use crate::Ctx;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use tessera::output::{ColorSpace, Format, Frame};
use tessera::raytrace::aov::{Aov, AovImage};

/// Writes a frame and its AOVs: all in one EXR for an EXR output; else the image (RGBA with
/// `transparent`) and one EXR per AOV beside it, `STEM.NAME.exr`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn write_with_aovs(
    quality: u8,
    frame: &Frame,
    image: &AovImage,
    aovs: &[Aov],
    transparent: bool,
    output: &Path,
    format: Format,
    cs: ColorSpace,
    ctx: &Ctx,
) -> Result<()> {
    let channels_of = |aov: Aov| -> Vec<(String, Vec<f32>)> {
        let data = image.get(aov).unwrap_or_default();
        aov.channels()
            .iter()
            .zip(data)
            .map(|(name, d)| (name.to_string(), d.clone()))
            .collect()
    };
    if format == Format::Exr {
        let mut channels = tessera::output::rgb_channels(frame);
        let mut list: Vec<Aov> = aovs.to_vec();
        if transparent && !list.contains(&Aov::Coverage) {
            list.push(Aov::Coverage);
        }
        for aov in list {
            channels.extend(channels_of(aov));
        }
        tessera::output::write_exr_channels(
            output,
            frame.width,
            frame.height,
            &channels,
            ctx.clobber,
        )
        .context("cannot write")?;
    } else {
        if transparent {
            let alpha = image
                .get(Aov::Coverage)
                .and_then(|c| c.first())
                .map(Vec::as_slice)
                .unwrap_or_default();
            tessera::output::write_rgba8_with(frame, alpha, output, cs, ctx.clobber)
                .context("cannot write")?;
        } else {
            tessera::output::write_frame_quality(frame, output, cs, ctx.clobber, quality)
                .context("cannot write")?;
        }
        for &aov in aovs {
            let path = aov_path(output, aov);
            tessera::output::write_exr_channels(
                &path,
                frame.width,
                frame.height,
                &channels_of(aov),
                ctx.clobber,
            )
            .context("cannot write")?;
        }
    }
    Ok(())
}

/// `STEM.NAME.exr` beside `output`.
fn aov_path(output: &Path, aov: Aov) -> PathBuf {
    let stem = output
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    output.with_file_name(format!("{stem}.{}.exr", aov.name()))
}

/// A turntable view's file name: OUT's stem, `_` and the view's number padded to the digits
/// of the last one (at least three), then OUT's extension.
pub(crate) fn numbered(out: &Path, k: usize, n: u32) -> PathBuf {
    let digits = (n.max(1) - 1).to_string().len().max(3);
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match out.extension() {
        Some(e) => format!("{stem}_{k:0digits$}.{}", e.to_string_lossy()),
        None => format!("{stem}_{k:0digits$}"),
    };
    out.with_file_name(name)
}
