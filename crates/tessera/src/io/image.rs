//! Image files → textures: PNG, JPEG and Radiance HDR through the `image` crate, with its
//! limits set so that a header claiming a huge image is refused before anything is allocated.

use super::Limits;
use crate::math::Vec4;
use crate::texture::Texture;
use crate::{Error, Result};
use std::path::Path;

/// Reads an image file as a texture. With `srgb`, 8- and 16-bit colour channels are decoded
/// from sRGB to linear (colour textures); float images (HDR) are linear already.
pub fn read_texture(path: &Path, srgb: bool, limits: &Limits) -> Result<Texture> {
    let bytes = super::read_file(path, limits.max_image_bytes)?;
    decode_texture(&bytes, path, srgb, limits)
}

/// Decodes an image held in memory (`path` only names it in errors).
pub fn decode_texture(bytes: &[u8], path: &Path, srgb: bool, limits: &Limits) -> Result<Texture> {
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
    let mut l = image::Limits::default();
    l.max_image_width = Some(limits.max_image_side);
    l.max_image_height = Some(limits.max_image_side);
    l.max_alloc = Some(limits.max_image_bytes);
    reader.limits(l);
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
