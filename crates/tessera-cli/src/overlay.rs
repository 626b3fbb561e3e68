//! Text over pictures (the viewer's status line and key list, the figures' panel labels), in an 8×8 bitmap font (the
//! public-domain font8x8 glyphs, Basic Latin and Latin-1), on darkened strips so that it
//! reads over any image. Pixels are 0RGB `u32`s, as the window takes them.

use font8x8::UnicodeFonts;

/// Glyph cell size in pixels at scale 1.
pub(crate) const CELL: usize = 8;

/// A 0RGB colour.
pub(crate) const WHITE: u32 = 0x00ff_ffff;
pub(crate) const RED: u32 = 0x00ff_6060;

/// The pixels a frame of `width` × `height` shows, packed from 8-bit RGB.
pub(crate) fn pack(rgb: &[u8], out: &mut Vec<u32>) {
    out.clear();
    out.extend(
        rgb.chunks_exact(3)
            .map(|p| (u32::from(p[0]) << 16) | (u32::from(p[1]) << 8) | u32::from(p[2])),
    );
}

/// A block `factor` times larger, each pixel repeated (a preview made at a lower resolution
/// shown at the window's).
pub(crate) fn upscale(
    src: &[u32],
    w: usize,
    h: usize,
    factor: usize,
    out_w: usize,
    out_h: usize,
) -> Vec<u32> {
    let mut out = vec![0; out_w * out_h];
    for y in 0..out_h {
        let sy = (y / factor).min(h.saturating_sub(1));
        for x in 0..out_w {
            let sx = (x / factor).min(w.saturating_sub(1));
            out[y * out_w + x] = src.get(sy * w + sx).copied().unwrap_or(0);
        }
    }
    out
}

/// Halves the brightness of rows `y0..y0 + rows` (clipped to the buffer).
fn darken(buf: &mut [u32], width: usize, y0: usize, rows: usize) {
    let height = buf.len() / width.max(1);
    for y in y0..(y0 + rows).min(height) {
        for p in &mut buf[y * width..(y + 1) * width] {
            *p = (*p >> 1) & 0x007f_7f7f;
        }
    }
}

/// Draws `text` with its top left corner at (x, y), each font pixel `scale` × `scale`;
/// clipped to the buffer. Characters the font lacks are drawn as '?'. Returns the x after
/// the last character.
pub(crate) fn draw_text(
    buf: &mut [u32],
    width: usize,
    x: usize,
    y: usize,
    text: &str,
    color: u32,
    scale: usize,
) -> usize {
    let height = buf.len() / width.max(1);
    let mut cx = x;
    for ch in text.chars() {
        if cx >= width {
            break;
        }
        let glyph = font8x8::BASIC_FONTS
            .get(ch)
            .or_else(|| font8x8::LATIN_FONTS.get(ch))
            .or_else(|| font8x8::BASIC_FONTS.get('?'))
            .unwrap_or([0; 8]);
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..CELL {
                // font8x8 keeps the leftmost pixel in the lowest bit.
                if bits >> col & 1 == 0 {
                    continue;
                }
                for dy in 0..scale {
                    for dx in 0..scale {
                        let (px, py) = (cx + col * scale + dx, y + row * scale + dy);
                        if px < width && py < height {
                            buf[py * width + px] = color;
                        }
                    }
                }
            }
        }
        cx += CELL * scale;
    }
    cx
}

/// Lines of text on darkened strips from the bottom of the window up (the first line
/// lowest), each with its colour. The scale is 2 on windows at least 1600 pixels wide.
pub(crate) fn draw_lines_bottom(buf: &mut [u32], width: usize, lines: &[(String, u32)]) {
    let height = buf.len() / width.max(1);
    let scale = if width >= 1600 { 2 } else { 1 };
    let row = (CELL + 4) * scale;
    for (k, (text, color)) in lines.iter().enumerate() {
        let Some(y0) = height.checked_sub((k + 1) * row) else {
            break;
        };
        darken(buf, width, y0, row);
        draw_text(buf, width, 4 * scale, y0 + 2 * scale, text, *color, scale);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_drawn_where_asked_and_clipped() {
        let (w, h) = (40, 12);
        let mut buf = vec![0u32; w * h];
        let end = draw_text(&mut buf, w, 2, 2, "H×", WHITE, 1);
        assert_eq!(end, 2 + 16);
        // 'H' has its two uprights in the glyph's first rows.
        let lit: Vec<usize> = (0..w).filter(|&x| buf[2 * w + x] == WHITE).collect();
        assert!(
            !lit.is_empty() && lit.iter().all(|&x| (2..18).contains(&x)),
            "{lit:?}"
        );
        assert!(
            buf[..2 * w].iter().all(|&p| p == 0),
            "nothing above the text"
        );
        // Past the right edge and the bottom nothing is written (and nothing panics).
        draw_text(&mut buf, w, 36, 8, "WWWW", RED, 2);
        assert!(buf.contains(&RED));
    }

    #[test]
    fn strips_darken_and_pack_and_upscale_keep_pixels() {
        let (w, h) = (20, 30);
        let mut buf = vec![0x00ff_ffffu32; w * h];
        draw_lines_bottom(&mut buf, w, &[("a".into(), RED)]);
        assert_eq!(buf[0], 0x00ff_ffff, "above the strip untouched");
        assert_eq!(
            buf[(h - 1) * w + w - 1],
            0x007f_7f7f,
            "the strip is darkened"
        );
        let mut packed = Vec::new();
        pack(&[1, 2, 3, 255, 0, 128], &mut packed);
        assert_eq!(packed, vec![0x0001_0203, 0x00ff_0080]);
        let up = upscale(&[1, 2, 3, 4], 2, 2, 2, 4, 3);
        assert_eq!(up, vec![1, 1, 2, 2, 1, 1, 2, 2, 3, 3, 4, 4]);
    }
}
