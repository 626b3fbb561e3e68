//! Image files → textures: PNG, JPEG and Radiance HDR through the `image` crate, with its
//! limits set so that a header claiming a huge image is refused before anything is allocated,
//! and OpenEXR through the `exr` crate, its header checked against the same limits first.

use super::Limits;
use crate::math::Vec4;
use crate::texture::Texture;
use crate::{Error, Result};
use std::path::Path;

/// Reads an image file as a texture. With `srgb`, 8- and 16-bit colour channels are decoded
/// from sRGB to linear (colour textures); float images (HDR) are linear already.
pub fn read_texture(
    path: &Path,
    srgb: bool,
    limits: &Limits,
    warnings: &mut Vec<String>,
) -> Result<Texture> {
    let bytes = super::read_file(path, limits.max_image_bytes)?;
    decode_texture(&bytes, path, srgb, limits, warnings)
}

/// Decodes an OpenEXR image (its first RGBA layer, largest resolution level; linear float),
/// checking every layer's size against the limits before any pixel is allocated.
/// Decodes OpenEXR. Its NaN or infinite texels (which half and float channels can hold) are
/// set to 0 and ±65504 (the largest half float), with a warning: a texture filter would
/// spread them over every pixel that reads them.
fn decode_exr(
    bytes: &[u8],
    path: &Path,
    limits: &Limits,
    warnings: &mut Vec<String>,
) -> Result<Texture> {
    use crate::Error;
    use exr::prelude::{read, ReadChannels, ReadLayers, RgbaChannels, Vec2};
    let bad = |e: exr::error::Error| Error::invalid(path, "OpenEXR data", e.to_string());
    let meta =
        exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(bytes), false).map_err(bad)?;
    for h in meta.headers.iter() {
        let (w, ht) = (h.layer_size.width(), h.layer_size.height());
        if w as u64 > limits.max_image_side as u64
            || ht as u64 > limits.max_image_side as u64
            || (w as u64 * ht as u64 * 16) > limits.max_image_bytes
        {
            return Err(Error::limit(
                path,
                format!("image size ({w}×{ht})"),
                format!(
                    "{} pixels a side and {} bytes",
                    limits.max_image_side, limits.max_image_bytes
                ),
            ));
        }
    }
    let img = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |size: Vec2<usize>, _: &RgbaChannels| (size.width(), vec![Vec4::ZERO; size.area()]),
            |(w, px): &mut (usize, Vec<Vec4>),
             at: Vec2<usize>,
             (r, g, b, a): (f32, f32, f32, f32)| {
                px[at.y() * *w + at.x()] = Vec4::new(r, g, b, a);
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))
        .map_err(bad)?;
    let (w, px) = img.layer_data.channel_data.pixels;
    let h = px.len() / w.max(1);
    // EXR rows run top to bottom; ours bottom to top.
    let mut texels = Vec::with_capacity(px.len());
    for j in 0..h {
        texels.extend_from_slice(&px[(h - 1 - j) * w..(h - j) * w]);
    }
    let mut bad = 0usize;
    for t in texels.iter_mut().filter(|t| !t.is_finite()) {
        *t = Vec4::from_array(t.to_array().map(|c| {
            if c.is_nan() {
                0.0
            } else {
                c.clamp(-65504.0, 65504.0)
            }
        }));
        bad += 1;
    }
    if bad > 0 {
        warnings.push(format!(
            "{}: {bad} texels are NaN or infinite: NaN read as 0, infinities as ±65504",
            path.display()
        ));
    }
    Ok(Texture::new(w as u32, h as u32, texels))
}

/// Whether JPEG data ends before its image does: no end-of-image marker (FF D9) after the
/// last start-of-scan marker (FF DA; inside a scan's entropy-coded data FF is always followed
/// by 00 or a restart marker, so neither can appear there). Decoders fill what is missing
/// with grey and report nothing.
fn jpeg_cut_short(bytes: &[u8]) -> bool {
    let Some(sos) = bytes.windows(2).rposition(|w| w == [0xFF, 0xDA]) else {
        return true;
    };
    !bytes[sos..].windows(2).any(|w| w == [0xFF, 0xD9])
}

/// Decodes an image held in memory (`path` only names it in errors and warnings). An image
/// that decodes but is incomplete (a JPEG cut short) adds a warning to `warnings`.
pub fn decode_texture(
    bytes: &[u8],
    path: &Path,
    srgb: bool,
    limits: &Limits,
    warnings: &mut Vec<String>,
) -> Result<Texture> {
    if bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        return decode_exr(bytes, path, limits, warnings);
    }
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| Error::io(path, e))?;
    if let Some(ext) = path.extension().and_then(|e| e.to_str()) {
        if reader.format().is_none() {
            if let Some(f) = image::ImageFormat::from_extension(ext) {
                reader.set_format(f);
            }
        }
    }
    // Our texels are four f32s (16 bytes) each: check what the header promises against the
    // byte limit before anything is decoded (the decoder's own limit, below, covers its
    // buffers; this covers ours, four times larger than an 8-bit RGBA image).
    let (w, h) = {
        let mut probe = image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| Error::io(path, e))?;
        if probe.format().is_none() {
            if let Some(f) = path
                .extension()
                .and_then(|e| e.to_str())
                .and_then(image::ImageFormat::from_extension)
            {
                probe.set_format(f);
            }
        }
        probe.into_dimensions().unwrap_or((0, 0)) // undecodable: the decode below says why
    };
    let texel_bytes = w as u64 * h as u64 * 16;
    if w > limits.max_image_side || h > limits.max_image_side {
        return Err(Error::limit(
            path,
            format!("image size {w}×{h}"),
            format!("{} pixels a side", limits.max_image_side),
        ));
    }
    if texel_bytes > limits.max_image_bytes {
        return Err(Error::limit(
            path,
            format!("image of {w}×{h} texels ({texel_bytes} bytes as float RGBA)"),
            format!("{} bytes", limits.max_image_bytes),
        ));
    }
    let mut l = image::Limits::default();
    l.max_image_width = Some(limits.max_image_side);
    l.max_image_height = Some(limits.max_image_side);
    l.max_alloc = Some(limits.max_image_bytes);
    reader.limits(l);
    let jpeg = reader.format() == Some(image::ImageFormat::Jpeg);
    let img = reader.decode().map_err(|e| match e {
        image::ImageError::Limits(l) => Error::limit(
            path,
            format!("image size ({l})"),
            format!(
                "{} pixels a side and {} bytes",
                limits.max_image_side, limits.max_image_bytes
            ),
        ),
        image::ImageError::Unsupported(u) => Error::unsupported(path, u.to_string()),
        other => Error::invalid(path, "image data", other.to_string()),
    })?;
    if jpeg && jpeg_cut_short(bytes) {
        warnings.push(format!(
            "{}: JPEG data ends before the image does (the file is cut short): the missing \
             part is grey",
            path.display()
        ));
    }
    Ok(texture_from_dynamic(img, srgb))
}

/// Converts a decoded image to a texture (flipping so row 0 is the bottom).
pub fn texture_from_dynamic(img: image::DynamicImage, srgb: bool) -> Texture {
    use image::DynamicImage as D;
    let (w, h) = (img.width(), img.height());
    match img {
        D::ImageRgb32F(_) | D::ImageRgba32F(_) => {
            let f = img.to_rgba32f();
            let mut texels = Vec::with_capacity((w * h) as usize);
            for j in 0..h {
                for i in 0..w {
                    let p = f.get_pixel(i, h - 1 - j).0;
                    texels.push(Vec4::from_array(p));
                }
            }
            Texture::new(w, h, texels)
        }
        D::ImageLuma16(_) | D::ImageLumaA16(_) | D::ImageRgb16(_) | D::ImageRgba16(_) => {
            let f = img.to_rgba16();
            let mut texels = Vec::with_capacity((w * h) as usize);
            for j in 0..h {
                for i in 0..w {
                    let p = f.get_pixel(i, h - 1 - j).0;
                    let c = |k: usize| {
                        let x = p[k] as f32 / 65535.0;
                        if srgb {
                            crate::math::srgb_to_linear(x)
                        } else {
                            x
                        }
                    };
                    texels.push(Vec4::new(c(0), c(1), c(2), p[3] as f32 / 65535.0));
                }
            }
            Texture::new(w, h, texels)
        }
        other => {
            let rgba = other.to_rgba8();
            Texture::from_rgba8_top_down(w, h, rgba.as_raw(), srgb)
        }
    }
}
