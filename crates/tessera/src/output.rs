//! Encoding frames to files: PNG (8-bit, sRGB-encoded or linear) and OpenEXR (32-bit float,
//! linear), chosen by extension. Files are written to a temporary file in the same folder and
//! renamed into place, so an existing file is never left half-overwritten.

use crate::math::{to_u8, Color};
use crate::mode::modes;

use crate::{Error, Result};
use std::path::{Path, PathBuf};

modes! {
    /// How linear values become 8-bit codes.
    #[derive(Default)]
    pub enum ColorSpace ("colour space") {
        /// Decode colour textures from sRGB and encode 8-bit output to sRGB (the default).
        #[default]
        Srgb = "srgb",
        /// No conversion in or out: 8-bit values are the linear values × 255.
        Linear = "linear",
    }
}

/// A rendered image: linear RGB, row 0 at the top.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Color>,
}

impl Frame {
    pub fn pixel(&self, x: u32, y: u32) -> Color {
        self.pixels[(y * self.width + x) as usize]
    }
}

/// The output formats, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Png,
    /// 8-bit baseline JPEG at quality [`JPEG_QUALITY`] (lossy: for thumbnails and previews).
    Jpeg,
    Exr,
}

/// The quality JPEG output is encoded at (1–100).
pub const JPEG_QUALITY: u8 = 92;

impl Format {
    /// Whether the format holds 8-bit values (the frame can be rendered straight to bytes).
    pub fn is_8bit(self) -> bool {
        matches!(self, Format::Png | Format::Jpeg)
    }

    pub fn from_path(path: &Path) -> Result<Format> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref()
        {
            Some("png") => Ok(Format::Png),
            Some("jpg" | "jpeg") => Ok(Format::Jpeg),
            Some("exr") => Ok(Format::Exr),
            _ => Err(Error::Parameter(format!(
                "output file '{}' must end in .png, .jpg or .exr",
                path.display()
            ))),
        }
    }
}

/// 8-bit RGB bytes of a frame, row 0 at the top.
pub fn to_rgb8(frame: &Frame, cs: ColorSpace) -> Vec<u8> {
    use rayon::prelude::*;
    let mut out = vec![0u8; frame.pixels.len() * 3];
    out.par_chunks_mut(3 * 4096)
        .zip(frame.pixels.par_chunks(4096))
        .for_each(|(o, px)| encode_rgb8(px, o, cs));
    out
}

/// Linear colours → 8-bit RGB bytes (three per colour) in the colour space `cs`: the one
/// encoding of every 8-bit output, so an image rendered straight to bytes
/// ([`crate::render::render_rgb8_into`]) equals the float frame encoded afterwards.
#[inline]
pub fn encode_rgb8(src: &[crate::math::Color], dst: &mut [u8], cs: ColorSpace) {
    match cs {
        ColorSpace::Srgb => {
            let flat: &[f32] = bytemuck::cast_slice(src);
            crate::math::linear_to_srgb8_slice(flat, dst);
        }
        ColorSpace::Linear => {
            // In f32x8 lanes, straight from the colours' memory, as `to_u8` computes each: max
            // with 0 first (NaN → 0), then min with 1, ×255 + ½, truncated.
            use wide::f32x8;
            let (zero, one) = (f32x8::splat(0.0), f32x8::splat(1.0));
            let (scale, half) = (f32x8::splat(255.0), f32x8::splat(0.5));
            let flat: &[f32] = bytemuck::cast_slice(src);
            let n = flat.len().min(dst.len());
            let (flat, dst) = (&flat[..n], &mut dst[..n]);
            // Sixteen at a time, the codes (0 to 255, so the saturating narrowings are exact)
            // packed to bytes and stored as one.
            let code = |f: &[f32]| {
                let v = f32x8::from(f);
                (v.fast_max(zero).fast_min(one) * scale + half).fast_trunc_int()
            };
            let mut d16 = dst.chunks_exact_mut(16);
            let mut f16 = flat.chunks_exact(16);
            for (d, f) in (&mut d16).zip(&mut f16) {
                let (lo, hi) = (code(&f[..8]), code(&f[8..]));
                let bytes = wide::u8x16::narrow_i16x8(
                    wide::i16x8::from_i32x8_saturate(lo),
                    wide::i16x8::from_i32x8_saturate(hi),
                );
                d.copy_from_slice(&bytes.to_array());
            }
            for (d, &v) in d16.into_remainder().iter_mut().zip(f16.remainder()) {
                *d = to_u8(v);
            }
        }
    }
}

/// An 8-bit image as rendered straight to bytes: RGB, three bytes a pixel, row 0 at the top,
/// in `color_space`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rgb8Frame {
    pub width: u32,
    pub height: u32,
    pub color_space: ColorSpace,
    pub rgb: Vec<u8>,
}

/// Writes an 8-bit image to `path` as PNG or JPEG (by extension), atomically, with the given
/// policy for an existing file (an `.exr` name is refused: it needs the float frame).
pub fn write_rgb8_with(frame: &Rgb8Frame, path: &Path, clobber: Clobber) -> Result<()> {
    write_rgb8_quality(frame, path, clobber, JPEG_QUALITY)
}

/// [`write_rgb8_with`] with the JPEG quality, 1 (smallest) to 100 (best); PNG ignores it.
pub fn write_rgb8_quality(
    frame: &Rgb8Frame,
    path: &Path,
    clobber: Clobber,
    quality: u8,
) -> Result<()> {
    let format = Format::from_path(path)?;
    if !format.is_8bit() {
        return Err(Error::Parameter(format!(
            "{}: an 8-bit image is written as PNG or JPEG (render the float frame for EXR)",
            path.display()
        )));
    }
    write_file(path, clobber, |tmp| {
        encode_8bit(
            &frame.rgb,
            frame.width,
            frame.height,
            format,
            quality,
            tmp,
            path,
        )
    })
}

/// 8-bit RGB bytes encoded as PNG or JPEG into the file `tmp` (errors name `path`).
fn encode_8bit(
    rgb: &[u8],
    width: u32,
    height: u32,
    format: Format,
    quality: u8,
    tmp: &Path,
    path: &Path,
) -> Result<()> {
    let err = |e: image::ImageError| Error::io(path, std::io::Error::other(e.to_string()));
    match format {
        Format::Jpeg => {
            let file = std::fs::File::create(tmp).map_err(|e| Error::io(path, e))?;
            let mut out = std::io::BufWriter::new(file);
            image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, quality.clamp(1, 100))
                .encode(rgb, width, height, image::ExtendedColorType::Rgb8)
                .map_err(err)?;
            use std::io::Write;
            out.flush().map_err(|e| Error::io(path, e))
        }
        _ => image::save_buffer_with_format(
            tmp,
            rgb,
            width,
            height,
            image::ExtendedColorType::Rgb8,
            image::ImageFormat::Png,
        )
        .map_err(err),
    }
}

/// Writes the frame to `path` (PNG or EXR by extension), atomically, replacing what was there.
///
/// # Example
///
/// ```
/// use tessera::math::Vec3;
/// use tessera::output::{write_frame, ColorSpace, Frame};
///
/// let frame = Frame { width: 2, height: 1, pixels: vec![Vec3::new(0.5, 0.0, 1.0), Vec3::ONE] };
/// let dir = std::env::temp_dir().join(format!("tessera-doc-write-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// // 8-bit sRGB PNG: linear 0.5 is encoded as 188.
/// write_frame(&frame, &dir.join("a.png"), ColorSpace::Srgb)?;
/// let png = image::open(dir.join("a.png")).unwrap().to_rgb8();
/// assert_eq!(png.get_pixel(0, 0).0, [188, 0, 255]);
/// // 32-bit float EXR keeps the linear values as they are.
/// write_frame(&frame, &dir.join("a.exr"), ColorSpace::Srgb)?;
/// assert!(std::fs::metadata(dir.join("a.exr")).unwrap().len() > 0);
/// std::fs::remove_dir_all(&dir).unwrap();
/// # Ok::<(), tessera::Error>(())
/// ```
pub fn write_frame(frame: &Frame, path: &Path, cs: ColorSpace) -> Result<()> {
    write_frame_with(frame, path, cs, Clobber::Replace)
}

/// What to do when the output file already exists.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Clobber {
    /// Replace it (atomically: readers see the old file or the new one, never a mix).
    #[default]
    Replace,
    /// Refuse with an error and leave it untouched (`--no-clobber`).
    Refuse,
}

/// Writes the frame to `path` (PNG, JPEG or EXR by extension), atomically, with the given policy
/// for an existing file.
pub fn write_frame_with(
    frame: &Frame,
    path: &Path,
    cs: ColorSpace,
    clobber: Clobber,
) -> Result<()> {
    write_frame_quality(frame, path, cs, clobber, JPEG_QUALITY)
}

/// [`write_frame_with`] with the JPEG quality, 1 to 100 (PNG and EXR ignore it).
pub fn write_frame_quality(
    frame: &Frame,
    path: &Path,
    cs: ColorSpace,
    clobber: Clobber,
    quality: u8,
) -> Result<()> {
    let format = Format::from_path(path)?;
    write_file(path, clobber, |tmp| match format {
        Format::Png | Format::Jpeg => {
            let buf = to_rgb8(frame, cs);
            encode_8bit(&buf, frame.width, frame.height, format, quality, tmp, path)
        }
        Format::Exr => {
            use exr::prelude::{Encoding, Image, LineOrder, SpecificChannels, Vec2, WritableImage};
            let w = frame.width as usize;
            let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
                let c: Color = frame.pixels[y * w + x];
                (c.x, c.y, c.z)
            });
            // Blocks in increasing order (still compressed in parallel): the same frame
            // always gives the same bytes, as a PNG does.
            let encoding = Encoding {
                line_order: LineOrder::Increasing,
                ..Encoding::FAST_LOSSLESS
            };
            Image::from_encoded_channels((w, frame.height as usize), encoding, channels)
                .write()
                .to_file(tmp)
                .map_err(|e| Error::io(path, std::io::Error::other(e.to_string())))
        }
    })
}

/// Runs `write` on a temporary path beside `path`, then renames it to `path`. On failure the
/// temporary file is removed and `path` is untouched.
pub fn write_atomically(path: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    write_file(path, Clobber::Replace, write)
}

/// The refusal `--no-clobber` gives, also usable before doing the work that would be wasted.
pub fn refuse_existing(path: &Path) -> Result<()> {
    if path.exists() {
        return Err(Error::io(
            path,
            std::io::Error::new(
                std::io::ErrorKind::AlreadyExists,
                "already exists (not overwritten: --no-clobber)",
            ),
        ));
    }
    Ok(())
}

/// The temporary-file-then-rename write. The data is flushed to disk (`fsync`) before the
/// rename, so a crash or power loss leaves the old file or the complete new one. With
/// [`Clobber::Refuse`] the file is put in place with a hard link, which fails if the name
/// exists (no check-then-write race); where links are unsupported, an existence check and a
/// rename stand in.
pub fn write_file(
    path: &Path,
    clobber: Clobber,
    write: impl FnOnce(&Path) -> Result<()>,
) -> Result<()> {
    if clobber == Clobber::Refuse {
        refuse_existing(path)?;
    }
    let tmp = temp_path(path);
    let result = write(&tmp)
        .and_then(|()| {
            std::fs::File::open(&tmp)
                .and_then(|f| f.sync_all())
                .map_err(|e| Error::io(path, e))
        })
        .and_then(|()| match clobber {
            Clobber::Replace => std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e)),
            Clobber::Refuse => match std::fs::hard_link(&tmp, path) {
                Ok(()) => {
                    let _ = std::fs::remove_file(&tmp);
                    Ok(())
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => refuse_existing(path),
                Err(_) => refuse_existing(path)
                    .and_then(|()| std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))),
            },
        });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// The temporary file an output to `path` is written to before it is renamed into place
/// (hidden, beside it, named after it and the process).
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_default();
    // Keep the extension last: encoders may look at it.
    path.with_file_name(format!(".{name}.{}.tmp.{ext}", std::process::id()))
}

/// Named float channels written as one EXR layer (row-major images of `width`×`height`, row
/// 0 at the top), through a temporary file as every output is: a colour frame's `R G B` with
/// AOV channels beside it, or AOVs alone.
pub fn write_exr_channels(
    path: &Path,
    width: u32,
    height: u32,
    channels: &[(String, Vec<f32>)],
    clobber: Clobber,
) -> Result<()> {
    use exr::prelude::{
        AnyChannel, AnyChannels, Encoding, FlatSamples, Image, LineOrder, SmallVec, WritableImage,
    };
    let n = width as usize * height as usize;
    if let Some((name, _)) = channels.iter().find(|(_, c)| c.len() != n) {
        return Err(Error::Parameter(format!(
            "{}: channel {name} does not have {width}×{height} values",
            path.display()
        )));
    }
    write_file(path, clobber, |tmp| {
        let list: SmallVec<[AnyChannel<FlatSamples>; 4]> = channels
            .iter()
            .map(|(name, data)| AnyChannel::new(name.as_str(), FlatSamples::F32(data.clone())))
            .collect();
        let encoding = Encoding {
            line_order: LineOrder::Increasing,
            ..Encoding::FAST_LOSSLESS
        };
        Image::from_encoded_channels(
            (width as usize, height as usize),
            encoding,
            AnyChannels::sort(list),
        )
        .write()
        .to_file(tmp)
        .map_err(|e| Error::io(path, std::io::Error::other(e.to_string())))
    })
}

/// The frame as `R G B` channels for [`write_exr_channels`].
pub fn rgb_channels(frame: &Frame) -> Vec<(String, Vec<f32>)> {
    ["R", "G", "B"]
        .iter()
        .enumerate()
        .map(|(k, name)| {
            (
                name.to_string(),
                frame.pixels.iter().map(|c| c[k]).collect(),
            )
        })
        .collect()
}

/// A frame with coverage `alpha` written as an 8-bit RGBA PNG: the colour is the frame's
/// divided by alpha (the frame must have been rendered over black, so that it holds α·F and
/// F is the surface's own colour, as PNG's unassociated alpha wants), encoded in `cs`.
pub fn write_rgba8_with(
    frame: &Frame,
    alpha: &[f32],
    path: &Path,
    cs: ColorSpace,
    clobber: Clobber,
) -> Result<()> {
    if Format::from_path(path)? != Format::Png {
        return Err(Error::Parameter(format!(
            "{}: an image with alpha is written as PNG or EXR (JPEG has no alpha)",
            path.display()
        )));
    }
    if alpha.len() != frame.pixels.len() {
        return Err(Error::Parameter("alpha does not match the frame".into()));
    }
    let mut rgba = vec![0u8; frame.pixels.len() * 4];
    for ((d, c), &a) in rgba.chunks_exact_mut(4).zip(&frame.pixels).zip(alpha) {
        let straight = if a > 0.0 { *c / a } else { Color::ZERO };
        let mut rgb = [0u8; 3];
        encode_rgb8(&[straight], &mut rgb, cs);
        d[..3].copy_from_slice(&rgb);
        d[3] = (a.clamp(0.0, 1.0) * 255.0).round() as u8;
    }
    write_file(path, clobber, |tmp| {
        image::save_buffer_with_format(
            tmp,
            &rgba,
            frame.width,
            frame.height,
            image::ExtendedColorType::Rgba8,
            image::ImageFormat::Png,
        )
        .map_err(|e| Error::io(path, std::io::Error::other(e.to_string())))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{linear_to_srgb8, srgb_to_linear, Vec3};

    #[test]
    fn encoding_a_slice_is_the_per_value_conversion() {
        // The lane path (eight pixels at a time) and the tail against to_u8 and
        // linear_to_srgb8 value by value, on values that test every branch: NaN, ±∞, ±0,
        // out of range, rounding boundaries, every sRGB code's boundary; 8k + 3 pixels (8j + 1
        // values) so the tails are exercised too.
        let special = [
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            -0.0,
            0.0,
            -1.0,
            2.0,
            0.5 / 255.0,
            1.5 / 255.0,
            254.5 / 255.0,
            1.0,
            1e-40,
        ];
        let mut vals: Vec<f32> = special.to_vec();
        vals.extend((0..3000).map(|i| (i as f32 * 0.618_034).fract() * 1.2 - 0.1));
        // Each sRGB code's lower boundary and its two neighbouring floats.
        for k in 0..255 {
            let b = srgb_to_linear((k as f32 + 0.5) / 255.0);
            vals.extend([b.next_down(), b, b.next_up()]);
        }
        let px: Vec<Vec3> = vals
            .chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .take(8 * 157 + 3)
            .collect();
        for cs in [ColorSpace::Linear, ColorSpace::Srgb] {
            let mut out = vec![7u8; px.len() * 3];
            encode_rgb8(&px, &mut out, cs);
            for (i, c) in px.iter().enumerate() {
                for (k, v) in c.to_array().into_iter().enumerate() {
                    let want = match cs {
                        ColorSpace::Linear => to_u8(v),
                        ColorSpace::Srgb => linear_to_srgb8(v),
                    };
                    assert_eq!(out[3 * i + k], want, "{cs}: pixel {i} channel {k} = {v}");
                }
            }
        }
    }

    fn frame() -> Frame {
        Frame {
            width: 2,
            height: 1,
            pixels: vec![Vec3::new(0.5, 0.0, 1.0), Vec3::new(0.2, 0.2, 0.2)],
        }
    }

    #[test]
    fn png_and_exr_round_trip() {
        let dir = std::env::temp_dir().join(format!("tessera-out-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let png = dir.join("a.png");
        write_frame(&frame(), &png, ColorSpace::Srgb).unwrap();
        let img = image::open(&png).unwrap().to_rgb8();
        // Linear 0.5 encodes to sRGB code 188.
        assert_eq!(img.get_pixel(0, 0).0, [188, 0, 255]);
        let exr_path = dir.join("a.exr");
        write_frame(&frame(), &exr_path, ColorSpace::Srgb).unwrap();
        let img = exr::prelude::read_first_rgba_layer_from_file(
            &exr_path,
            |res, _| vec![[0f32; 3]; res.width() * res.height()],
            |px: &mut Vec<[f32; 3]>, pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                px[pos.x()] = [r, g, b]
            },
        )
        .unwrap();
        assert_eq!(img.layer_data.channel_data.pixels[1], [0.2, 0.2, 0.2]);
        // No temporary files are left behind.
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.file_name())
            .collect();
        assert_eq!(left.len(), 2, "{left:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn failed_write_leaves_the_old_file() {
        let dir = std::env::temp_dir().join(format!("tessera-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("keep.png");
        std::fs::write(&p, b"old").unwrap();
        let r = write_atomically(&p, |tmp| {
            std::fs::write(tmp, b"partial").unwrap();
            Err(Error::Parameter("boom".into()))
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn no_clobber_refuses_and_keeps_the_old_file() {
        let dir = std::env::temp_dir().join(format!("tessera-noclobber-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("keep.png");
        std::fs::write(&p, b"old").unwrap();
        let e = write_frame_with(&frame(), &p, ColorSpace::Srgb, Clobber::Refuse).unwrap_err();
        assert!(e.to_string().contains("already exists"), "{e}");
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        let q = dir.join("new.png");
        write_frame_with(&frame(), &q, ColorSpace::Srgb, Clobber::Refuse).unwrap();
        assert_eq!(image::open(&q).unwrap().width(), 2);
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            2,
            "no temporary left"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn formats_by_extension() {
        assert!(Format::from_path(Path::new("x.bmp")).is_err());
        assert!(Format::from_path(Path::new("x")).is_err());
        assert_eq!(Format::from_path(Path::new("x.EXR")).unwrap(), Format::Exr);
        assert_eq!(
            Format::from_path(Path::new("x.jpeg")).unwrap(),
            Format::Jpeg
        );
        assert!(Format::Jpeg.is_8bit() && Format::Png.is_8bit() && !Format::Exr.is_8bit());
    }
}
