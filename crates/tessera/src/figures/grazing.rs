//! The grazing-plane test (Figures 11.3 and 11.21): the scene, and the exact average of its
//! texture over every pixel's square, the reference the texture filters are measured against.
//!
//! The reference is computed almost exactly. With this camera (pitch only: no yaw or roll) the
//! plane's z is constant along an image row and x is linear in the screen x, so across a pixel
//! the checkerboard is a square wave in x whose integral has a closed form (the antiderivative
//! of a 0/1 square wave is a staircase of ramps). Down the pixel the integrand is smooth except
//! where z crosses a checker boundary or the plane's far edge, or where a pixel corner's x
//! crosses a checker boundary; we split the pixel's height at all of those and integrate each
//! piece with 8-point Gauss–Legendre quadrature.

use crate::math::Vec3;

/// The scene file, shipped in the repository as `scenes/grazing_plane.toml`.
pub const SCENE: &str = include_str!("../../../../scenes/grazing_plane.toml");

/// Image size of the test.
pub const WIDTH: u32 = 1280;
pub const HEIGHT: u32 = 720;
/// The far band: image rows 345–444 (the plane's far edge z = −200 projects to row 345.2).
pub const FAR_BAND: (usize, usize) = (345, 444);

const EYE: Vec3 = Vec3::new(0.0, 2.0, 10.0);
const TARGET: Vec3 = Vec3::new(0.0, 0.0, -50.0);
const YFOV_DEG: f64 = 60.0;
const HALF: f64 = 200.0; // the plane spans x, z ∈ [−200, 200]
const UV_SCALE: f64 = 0.25; // u = x/4, v = z/4
const SQUARES: f64 = 8.0; // 8×8 squares per texture repeat

/// The camera frame in f64.
struct Cam {
    f: [f64; 3],
    u: [f64; 3],
    tan_v: f64,
    tan_h: f64,
    w: f64,
    h: f64,
}

impl Cam {
    fn new(w: u32, h: u32) -> Cam {
        let d = TARGET - EYE;
        let f = d.as_dvec3().normalize();
        let r = f.cross(glam::DVec3::Y).normalize();
        let u = r.cross(f);
        debug_assert!(
            (r - glam::DVec3::X).length() < 1e-12,
            "camera has no yaw or roll"
        );
        let tan_v = (YFOV_DEG.to_radians() / 2.0).tan();
        Cam {
            f: f.to_array(),
            u: u.to_array(),
            tan_v,
            tan_h: tan_v * w as f64 / h as f64,
            w: w as f64,
            h: h as f64,
        }
    }

    /// Ray parameter t to the plane y = 0 for screen row position sy (None: no hit).
    fn t(&self, sy: f64) -> Option<f64> {
        let y = 1.0 - 2.0 * sy / self.h;
        let dy = self.f[1] + y * self.tan_v * self.u[1];
        (dy < 0.0).then(|| -(EYE.y as f64) / dy)
    }

    /// World z of the hit at row position sy.
    fn z(&self, sy: f64) -> Option<f64> {
        let y = 1.0 - 2.0 * sy / self.h;
        self.t(sy)
            .map(|t| EYE.z as f64 + t * (self.f[2] + y * self.tan_v * self.u[2]))
    }

    /// Row position where the hit has world z = zw.
    fn sy_of_z(&self, zw: f64) -> f64 {
        let (fy, fz, uy, uz, a) = (self.f[1], self.f[2], self.u[1], self.u[2], self.tan_v);
        let e = EYE.y as f64;
        let dz = zw - EYE.z as f64;
        // dz = −e (fz + y a uz)/(fy + y a uy)  ⇒  y = (−e fz − dz fy) / (a (dz uy + e uz)).
        let y = (-e * fz - dz * fy) / (a * (dz * uy + e * uz));
        (1.0 - y) * self.h / 2.0
    }

    /// Row position where the ray parameter is t.
    fn sy_of_t(&self, t: f64) -> f64 {
        let dy = -(EYE.y as f64) / t;
        let y = (dy - self.f[1]) / (self.tan_v * self.u[1]);
        (1.0 - y) * self.h / 2.0
    }
}

/// ∫₀ˢ g, where g(s) = 1 when ⌊s⌋ is even, else 0.
#[inline]
fn square_wave_integral(s: f64) -> f64 {
    let k = (s / 2.0).floor();
    k + (s - 2.0 * k).min(1.0)
}

/// The exact average over screen columns [x0, x1] of the texture at row position sy.
fn row_average(cam: &Cam, sy: f64, x0: f64, x1: f64) -> f64 {
    let (Some(t), Some(z)) = (cam.t(sy), cam.z(sy)) else {
        return 0.0;
    };
    if !(-HALF..=HALF).contains(&z) {
        return 0.0;
    }
    // s = 8u = 8·x/4 along the row; x = t·tan_h·(2 sx/W − 1).
    let sx = |px: f64| SQUARES * UV_SCALE * t * cam.tan_h * (2.0 * px / cam.w - 1.0);
    let (s0, s1) = (sx(x0), sx(x1));
    let lim = SQUARES * UV_SCALE * HALF;
    let (c0, c1) = (s0.clamp(-lim, lim), s1.clamp(-lim, lim));
    let white = square_wave_integral(c1) - square_wave_integral(c0);
    let v8 = SQUARES * UV_SCALE * z;
    let covered = c1 - c0;
    let inside = if (v8.floor() as i64).rem_euclid(2) == 0 {
        white
    } else {
        covered - white
    };
    inside / (s1 - s0)
}

/// Gauss–Legendre nodes and weights on [−1, 1], 8 points.
#[allow(clippy::excessive_precision)] // the published 8-point nodes and weights, digit for digit
const GL8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329_0, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362_0),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362_0),
    (0.525_532_409_916_329_0, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
];

/// The exact average of the texture over pixel (px, py)'s square.
fn pixel_average(cam: &Cam, px: u32, py: u32) -> f64 {
    let (x0, x1) = (px as f64, px as f64 + 1.0);
    let (y0, y1) = (py as f64, py as f64 + 1.0);
    // Breakpoints down the pixel.
    let mut cuts = vec![y0, y1];
    let z_at = |sy: f64| cam.z(sy);
    if let (Some(za), Some(zb)) = (z_at(y0), z_at(y1)) {
        let (lo, hi) = (za.min(zb), za.max(zb));
        // z crossing a checker boundary (8v integer ⇔ z = k/2) or the far edge.
        let step = 1.0 / (SQUARES * UV_SCALE);
        let mut k = (lo / step).ceil();
        while k * step < hi {
            cuts.push(cam.sy_of_z(k * step));
            k += 1.0;
        }
        if lo < -HALF && hi > -HALF {
            cuts.push(cam.sy_of_z(-HALF));
        }
        // A pixel corner's s crossing an integer (a checker edge, or the side edge ±200).
        if let (Some(ta), Some(tb)) = (cam.t(y0), cam.t(y1)) {
            for xc in [x0, x1] {
                let c = SQUARES * UV_SCALE * cam.tan_h * (2.0 * xc / cam.w - 1.0);
                if c == 0.0 {
                    continue;
                }
                let (sa, sb) = (c * ta, c * tb);
                let (lo, hi) = (sa.min(sb), sa.max(sb));
                let mut k = lo.ceil();
                while k < hi {
                    cuts.push(cam.sy_of_t(k / c));
                    k += 1.0;
                }
            }
        }
    } else if z_at(y1).is_some() {
        // The horizon passes through the pixel: only the lower part sees the plane (and the plane
        // ends long before, at z = −200); the cut at the far edge is enough.
        cuts.push(cam.sy_of_z(-HALF));
    }
    cuts.retain(|c| (y0..=y1).contains(c));
    cuts.sort_by(|a, b| a.total_cmp(b));
    cuts.dedup();
    let mut sum = 0.0;
    for w in cuts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (mid, half) = ((a + b) / 2.0, (b - a) / 2.0);
        for (x, wt) in GL8 {
            sum += wt * half * row_average(cam, mid + half * x, x0, x1);
        }
    }
    sum
}

/// The exact per-pixel average of the test's texture, row 0 at the top, values in [0, 1].
pub fn exact_reference(w: u32, h: u32) -> Vec<f64> {
    use rayon::prelude::*;
    let cam = Cam::new(w, h);
    (0..h)
        .into_par_iter()
        .flat_map_iter(|py| {
            let cam = &cam;
            (0..w).map(move |px| pixel_average(cam, px, py))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_wave_integral_is_a_staircase_of_ramps() {
        assert_eq!(square_wave_integral(0.0), 0.0);
        assert_eq!(square_wave_integral(0.5), 0.5);
        assert_eq!(square_wave_integral(1.5), 1.0);
        assert_eq!(square_wave_integral(2.25), 1.25);
        assert_eq!(square_wave_integral(-0.5), 0.0);
        assert_eq!(square_wave_integral(-1.5), -0.5);
        // Over any whole period the average is 1/2, wherever it starts.
        for a in [-3.7, -0.2, 0.0, 1.3, 10.9] {
            assert!((square_wave_integral(a + 2.0) - square_wave_integral(a) - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn row_inversions_agree() {
        let cam = Cam::new(WIDTH, HEIGHT);
        for sy in [400.0, 500.5, 719.0] {
            let z = cam.z(sy).unwrap();
            assert!((cam.sy_of_z(z) - sy).abs() < 1e-6);
            assert!((cam.sy_of_t(cam.t(sy).unwrap()) - sy).abs() < 1e-6);
        }
        // The far edge projects to row 345.2, as the issue states.
        assert!(
            (cam.sy_of_z(-HALF) - 345.2).abs() < 0.05,
            "{}",
            cam.sy_of_z(-HALF)
        );
    }

    #[test]
    fn reference_agrees_with_heavy_supersampling_and_conventions() {
        let cam = Cam::new(WIDTH, HEIGHT);
        // Brute force with a 256×256 grid on a few pixels, near, middle and far.
        let point = |sx: f64, sy: f64| -> f64 {
            let (Some(t), Some(z)) = (cam.t(sy), cam.z(sy)) else {
                return 0.0;
            };
            let x = t * cam.tan_h * (2.0 * sx / cam.w - 1.0);
            if x.abs() > HALF || z.abs() > HALF {
                return 0.0;
            }
            let (a, b) = (
                (8.0 * x / 4.0).floor() as i64,
                (8.0 * z / 4.0).floor() as i64,
            );
            if (a + b).rem_euclid(2) == 0 {
                1.0
            } else {
                0.0
            }
        };
        for (px, py) in [
            (639u32, 719u32),
            (100, 600),
            (700, 420),
            (20, 360),
            (640, 346),
        ] {
            let n = 256;
            let mut s = 0.0;
            for j in 0..n {
                for i in 0..n {
                    s += point(
                        px as f64 + (i as f64 + 0.5) / n as f64,
                        py as f64 + (j as f64 + 0.5) / n as f64,
                    );
                }
            }
            let brute = s / (n * n) as f64;
            let exact = pixel_average(&cam, px, py);
            assert!(
                (brute - exact).abs() < 4e-3,
                "pixel ({px},{py}): exact {exact} vs brute {brute}"
            );
        }
        // Bottom-centre: white just left of x = 640, black just right (the peer's convention).
        assert!(pixel_average(&cam, 636, 719) > 0.99);
        assert!(pixel_average(&cam, 643, 719) < 0.01);
        // Sky above the far edge.
        assert_eq!(pixel_average(&cam, 640, 300), 0.0);
    }
}

/// One filter's result on the test.
#[derive(Clone, Debug)]
pub struct FilterResult {
    pub filter: crate::texture::Filter,
    pub frame: crate::render::Frame,
    /// PSNR (dB) of the 8-bit image against the exact reference: whole image and far band.
    pub psnr_whole: f64,
    pub psnr_far: f64,
    /// Texels read per pixel, averaged over the pixels that see the plane.
    pub texels_per_pixel: f64,
    /// Frame time over the timed frames (ms).
    pub median_ms: f64,
    pub min_ms: f64,
}

/// The test's scene, with the texture stored in `layout` (the file leaves the default,
/// row-major).
pub fn scene(layout: crate::texture::Layout) -> crate::Result<crate::io::scene::SceneDescription> {
    let text = match layout {
        crate::texture::Layout::RowMajor => SCENE.to_string(),
        crate::texture::Layout::Tiled => {
            SCENE.replace("wrap = \"repeat\"", "wrap = \"repeat\"\nlayout = \"tiled\"")
        }
    };
    crate::io::scene::parse_scene(
        &text,
        std::path::Path::new("scenes/grazing_plane.toml"),
        std::path::Path::new("."),
        &crate::io::Limits::default(),
    )
}

/// Renders the test with each filter (`frames` timed frames each after one warm-up, the filters
/// interleaved frame by frame so that machine load hits all alike; with `frames` = 0 one
/// untimed frame) and measures each against `reference` (from [`exact_reference`]).
pub fn evaluate(
    filters: &[crate::texture::Filter],
    frames: usize,
    max_aniso: f32,
    layout: crate::texture::Layout,
    reference: &[f64],
) -> crate::Result<Vec<FilterResult>> {
    evaluate_with(
        filters,
        frames,
        max_aniso,
        layout,
        crate::render::Backend::Raster,
        reference,
    )
}

/// [`evaluate`] with the given backend (the ray tracer's footprints come from its ray
/// differentials).
pub fn evaluate_with(
    filters: &[crate::texture::Filter],
    frames: usize,
    max_aniso: f32,
    layout: crate::texture::Layout,
    backend: crate::render::Backend,
    reference: &[f64],
) -> crate::Result<Vec<FilterResult>> {
    use std::time::Instant;
    let sc = scene(layout)?;
    let settings = |f| {
        let mut s = sc.settings.clone();
        s.backend = backend;
        s.filter_override = Some(f);
        s.max_aniso = Some(max_aniso);
        s
    };
    let mut times: Vec<Vec<f64>> = vec![Vec::new(); filters.len()];
    let mut last: Vec<Option<(crate::render::Frame, crate::render::RenderStats)>> =
        vec![None; filters.len()];
    // One frame per filter, redrawn (as `tessera bench` does): the timings are of the
    // rendering, not of fresh pages for a new frame each time.
    let mut frame_of: Vec<crate::render::Frame> = vec![Default::default(); filters.len()];
    for round in 0..=frames {
        for (k, &f) in filters.iter().enumerate() {
            let s = settings(f);
            let t = Instant::now();
            let stats =
                crate::render::render_into(&sc.draw, &sc.camera, &s, None, &mut frame_of[k])?;
            let ms = t.elapsed().as_secs_f64() * 1e3;
            if round > 0 || frames == 0 {
                times[k].push(ms);
            }
            last[k] = Some((frame_of[k].clone(), stats));
        }
    }
    let mut out = Vec::new();
    for (k, &f) in filters.iter().enumerate() {
        let Some((frame, stats)) = last[k].take() else {
            continue; // no frame: only when `frames` rounds were skipped, which never happens
        };
        let grey: Vec<u8> = crate::output::to_rgb8(&frame, crate::output::ColorSpace::Linear)
            .chunks_exact(3)
            .map(|c| c[0])
            .collect();
        let w = frame.width as usize;
        let t = &mut times[k];
        t.sort_by(|a, b| a.total_cmp(b));
        let median = if t.len() % 2 == 1 {
            t[t.len() / 2]
        } else {
            (t[t.len() / 2 - 1] + t[t.len() / 2]) / 2.0
        };
        out.push(FilterResult {
            filter: f,
            psnr_whole: super::psnr(&grey, reference, w, None),
            psnr_far: super::psnr(&grey, reference, w, Some(FAR_BAND)),
            texels_per_pixel: stats.texels_read as f64 / stats.samples_shaded.max(1) as f64,
            median_ms: median,
            min_ms: t[0],
            frame,
        });
    }
    Ok(out)
}
