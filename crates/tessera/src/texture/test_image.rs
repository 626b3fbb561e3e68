//! Built-in images generated in code: the numbered test image of the text's Figure 11.4, and a
//! checkerboard.

use super::Texture;
use crate::math::{srgb_to_linear, Vec3, Vec4};

/// 3×5 bitmaps of the digits 0–9, one row of three bits per entry, top row first.
pub(crate) const DIGITS: [[u8; 5]; 10] = [
    [0b111, 0b101, 0b101, 0b101, 0b111],
    [0b010, 0b110, 0b010, 0b010, 0b111],
    [0b111, 0b001, 0b111, 0b100, 0b111],
    [0b111, 0b001, 0b111, 0b001, 0b111],
    [0b101, 0b101, 0b111, 0b001, 0b001],
    [0b111, 0b100, 0b111, 0b001, 0b111],
    [0b111, 0b100, 0b111, 0b101, 0b111],
    [0b111, 0b001, 0b010, 0b010, 0b010],
    [0b111, 0b101, 0b111, 0b101, 0b111],
    [0b111, 0b101, 0b111, 0b001, 0b111],
];

/// The numbered test image (after the text's Figure 11.4): a `cells`×`cells` grid over the unit
/// square, cell (a, b) (a along u, b along v, from the bottom-left) labelled with the two digits
/// "a b", so the (u, v) seen anywhere on a surface can be read off a render. The background
/// shifts from blue-grey at u = 0 to orange at u = 1 and gets lighter with v, so mirrored or
/// flipped mappings are obvious even where no digit is visible. `size` is the side in texels.
/// Colours are chosen in sRGB and stored linear.
pub fn numbered_test_image(size: u32, cells: u32) -> Texture {
    let size = size.max(cells * 8).max(8);
    let cells = cells.clamp(1, 10);
    let cell = size as f32 / cells as f32;
    let mut texels = Vec::with_capacity((size * size) as usize);
    for j in 0..size {
        for i in 0..size {
            let u = (i as f32 + 0.5) / size as f32;
            let v = (j as f32 + 0.5) / size as f32;
            let (a, b) = ((u * cells as f32) as u32, (v * cells as f32) as u32);
            // Position inside the cell, in [0,1), y measured downward from the cell's top.
            let cx = u * cells as f32 - a as f32;
            let cy = 1.0 - (v * cells as f32 - b as f32);
            let line = cx * cell < 1.5 || cy * cell < 1.5;
            let srgb = if line {
                [0.1, 0.1, 0.12]
            } else if digit_pixel(a, b, cx, cy) {
                [1.0, 1.0, 1.0]
            } else {
                let l = 0.35 + 0.45 * v;
                [
                    l * (0.55 + 0.45 * u),
                    l * (0.6 + 0.15 * u),
                    l * (0.95 - 0.7 * u),
                ]
            };
            texels.push(Vec4::new(
                srgb_to_linear(srgb[0]),
                srgb_to_linear(srgb[1]),
                srgb_to_linear(srgb[2]),
                1.0,
            ));
        }
    }
    Texture::new(size, size, texels)
}

/// Whether the label "a b" covers the point (cx, cy) of its cell (cy downward). The two digits
/// fill the middle of the cell, each 3×5 font pixels with one pixel between.
fn digit_pixel(a: u32, b: u32, cx: f32, cy: f32) -> bool {
    // Label box: 7 font pixels wide, 5 tall, centred, 0.6 of the cell wide.
    let (x0, w) = (0.2, 0.6);
    let h = w * 5.0 / 7.0;
    let y0 = 0.5 - h / 2.0;
    if cx < x0 || cx >= x0 + w || cy < y0 || cy >= y0 + h {
        return false;
    }
    let px = ((cx - x0) / w * 7.0) as usize;
    let py = (((cy - y0) / h * 5.0) as usize).min(4);
    let (d, col) = match px {
        0..=2 => (a, px),
        4..=6 => (b, px - 4),
        _ => return false,
    };
    DIGITS[(d % 10) as usize][py] >> (2 - col) & 1 == 1
}

/// A `size`×`size` checkerboard of `squares`×`squares` squares, linear values: texel (i, j) is
/// `a` when (i div s + j div s) is even (s = size/squares), else `b`; so the square touching
/// (u, v) = (0, 0) is `a`.
pub fn checkerboard(size: u32, squares: u32, a: Vec4, b: Vec4) -> Texture {
    let size = size.max(1);
    let s = (size / squares.max(1)).max(1);
    let mut texels = Vec::with_capacity((size * size) as usize);
    for j in 0..size {
        for i in 0..size {
            texels.push(if (i / s + j / s).is_multiple_of(2) {
                a
            } else {
                b
            });
        }
    }
    Texture::new(size, size, texels)
}

/// The height field of the built-in bump textures: h(u, v) = ½ + ½ sin(2πfu) sin(2πfv), in
/// [0, 1], periodic over the unit square for whole f.
#[inline]
pub fn bumps_height(u: f32, v: f32, f: f32) -> f32 {
    use std::f32::consts::TAU;
    0.5 + 0.5 * (TAU * f * u).sin() * (TAU * f * v).sin()
}

/// [`bumps_height`] sampled at texel centres, as a grey texture (linear values).
pub fn bumps_height_texture(size: u32, f: f32) -> Texture {
    let texels = texel_centres(size)
        .map(|(u, v)| Vec4::new(1.0, 1.0, 1.0, 1.0) * bumps_height(u, v, f))
        .map(|c| Vec4::new(c.x, c.y, c.z, 1.0))
        .collect();
    Texture::new(size, size, texels)
}

/// The tangent-space normal map of the surface z = depth · h(u, v) over (u, v) (the unit square
/// as unit lengths), from the exact derivatives of [`bumps_height`]: n ∝ (−depth·h_u,
/// −depth·h_v, 1), stored as (n + 1)/2. On a surface where one unit of u and v spans L world
/// units, it shows the relief of a height L·depth·h.
pub fn bumps_normal_texture(size: u32, f: f32, depth: f32) -> Texture {
    use std::f32::consts::TAU;
    let texels = texel_centres(size)
        .map(|(u, v)| {
            let (a, b) = (TAU * f * u, TAU * f * v);
            let hu = 0.5 * TAU * f * a.cos() * b.sin();
            let hv = 0.5 * TAU * f * a.sin() * b.cos();
            let n = Vec3::new(-depth * hu, -depth * hv, 1.0).normalize();
            ((n + Vec3::ONE) * 0.5).extend(1.0)
        })
        .collect();
    Texture::new(size, size, texels)
}

/// (u, v) of every texel centre, row j = 0 (v near 0) first.
fn texel_centres(size: u32) -> impl Iterator<Item = (f32, f32)> {
    let s = size as f32;
    (0..size)
        .flat_map(move |j| (0..size).map(move |i| ((i as f32 + 0.5) / s, (j as f32 + 0.5) / s)))
}

/// A built-in high-dynamic-range sky as a latitude–longitude map (`w`×`w/2`, linear radiance,
/// the layout of [`super::environment`]): a blue gradient from a pale horizon to the zenith, a
/// dim brown ground, and a sun of radiance 200 and angular radius ~2.5° at elevation 35°,
/// azimuth between −Z and +X. Deterministic, for demos and tests.
pub fn sky(w: u32) -> Texture {
    use std::f32::consts::PI;
    let h = (w / 2).max(1);
    let sun = Vec3::new(0.5, 0.574, -0.65).normalize();
    let mut texels = Vec::with_capacity((w * h) as usize);
    for j in 0..h {
        for i in 0..w {
            let (u, v) = ((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
            let phi = 2.0 * PI * u - PI;
            let th = PI * (1.0 - v);
            let q = Vec3::new(th.sin() * phi.cos(), th.sin() * phi.sin(), th.cos());
            let d = Vec3::new(q.y, q.z, -q.x);
            let c = if d.y >= 0.0 {
                let t = d.y.powf(0.4);
                Vec3::new(0.9, 0.95, 1.0).lerp(Vec3::new(0.15, 0.35, 0.85), t)
            } else {
                let t = (-d.y).powf(0.5);
                Vec3::new(0.35, 0.3, 0.25).lerp(Vec3::new(0.12, 0.1, 0.08), t)
            };
            let c = if d.dot(sun) > 0.999 {
                Vec3::splat(200.0)
            } else {
                c
            };
            texels.push(c.extend(1.0));
        }
    }
    Texture::new(w, h, texels)
}

/// The peer's `tex_tiles` (its make_assets.py), texel for texel: `tiles`×`tiles` coloured tiles
/// (8-bit colour 64 + (h & 255)·191/255 per channel from the integer hash
/// h = (ti·73856093) ^ (tj·19349663), h = (h ^ (h >> 7)) & 0xFFFFFF), each modulated ×1.15 /
/// ×0.85 by a `sub`×`sub` checker, with 2-texel dark (24) lines between tiles; values are the
/// 8-bit codes / 255, linear. Row j = 0 is v = 0.
pub fn tiles(size: u32, tiles: u32, sub: u32) -> Texture {
    let size = size.max(1);
    let tpx = (size / tiles.max(1)).max(1);
    let spx = (tpx / sub.max(1)).max(1);
    let mut texels = Vec::with_capacity((size * size) as usize);
    for j in 0..size {
        for i in 0..size {
            let (ti, tj) = ((i / tpx) as i64, (j / tpx) as i64);
            let mut h = (ti * 73_856_093) ^ (tj * 19_349_663);
            h = (h ^ (h >> 7)) & 0xFF_FFFF;
            let ch = |shift: i64| (64 + ((h >> shift) & 0xFF) * 191 / 255) as f64;
            let fine = ((i / spx) + (j / spx)).is_multiple_of(2);
            let k = if fine { 1.15 } else { 0.85 };
            let line = (i % tpx) < 2 || (j % tpx) < 2;
            // numpy's rint rounds half to even.
            let q = |x: f64| {
                let v = if line { 24.0 } else { x * k };
                (v.round_ties_even().clamp(0.0, 255.0) / 255.0) as f32
            };
            texels.push(Vec4::new(q(ch(0)), q(ch(8)), q(ch(16)), 1.0));
        }
    }
    Texture::new(size, size, texels)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checker_average_is_exactly_half() {
        let t = checkerboard(64, 8, Vec4::ONE, Vec4::ZERO);
        let sum: f32 = t.texels().iter().map(|c| c.x).sum();
        assert_eq!(sum, 64.0 * 64.0 / 2.0);
        assert_eq!(t.texel(0, 0).x, 1.0);
        assert_eq!(t.texel(8, 0).x, 0.0);
        assert_eq!(t.texel(8, 8).x, 1.0);
    }

    #[test]
    fn test_image_orientation_is_readable() {
        let t = numbered_test_image(256, 4);
        // The background is bluer at u = 0 and more orange at u = 1; lighter at v = 1.
        let left = t.texel(5, 128);
        let right = t.texel(250, 128);
        assert!(left.z > left.x && right.x > right.z);
        let bottom = t.texel(100, 5);
        let top = t.texel(100, 250);
        assert!(top.y > bottom.y);
        // Somewhere in the cell (0,0) there is a white label pixel.
        let any_white = (0..64)
            .flat_map(|j| (0..64).map(move |i| (i, j)))
            .any(|(i, j)| t.texel(i, j).x > 0.99);
        assert!(any_white);
    }
}
