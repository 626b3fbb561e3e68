//! How a texture is read at a point: the wrap mode per axis (§11.2.3) and the reconstruction
//! filter (§11.1 nearest, §11.3.2 bilinear). The conventions are the OpenGL 4.6 specification's
//! (§8.14 "Texture minification", §8.14.2 "Coordinate wrapping and texel selection").

use super::filter_math;
pub use super::filter_math::LodMetric;
use super::{MipMap, Texture};
use crate::math::{madd4, Vec2, Vec4};
use crate::mode::modes;

modes! {
    /// What happens to texel indices outside the image (§11.2.3).
    #[derive(Default)]
    pub enum Wrap ("wrap mode") {
        /// Tiling: the index is taken modulo the size (the text's `texture_lookup_wrap`, first form;
        /// GL's `REPEAT`).
        #[default]
        Repeat = "repeat" | "tile",
        /// Clamped to the first and last texel (the text's second lookup, printed with the name
        /// `texture_lookup_wrap` by mistake; it clamps; GL's `CLAMP_TO_EDGE`).
        ClampToEdge = "clamp" | "clamp-to-edge",
        /// Outside the image the sampler's border colour (GL's `CLAMP_TO_BORDER`): the text's
        /// "constant background color" for a texture that covers only part of a surface.
        ClampToBorder = "border" | "clamp-to-border",
        /// Reflected every other repetition (GL's `MIRRORED_REPEAT`).
        MirroredRepeat = "mirror" | "mirrored-repeat",
    }
}

modes! {
    /// The filter that turns a footprint into a texture value.
    #[derive(Default)]
    pub enum Filter ("filter") {
        /// The texel whose square contains the point, level 0 (§11.1 `texture_lookup`).
        Nearest = "nearest",
        /// Bilinear interpolation of the four nearest texel centres, level 0 (§11.3.2).
        #[default]
        Bilinear = "bilinear" | "linear",
        /// Bilinear in the one mipmap level nearest to k = log₂ D (GL's `LINEAR_MIPMAP_NEAREST`).
        NearestLevel = "nearest-level" | "mipmap-nearest",
        /// Bilinear in the two levels around k, blended (§11.3.4 `mipmap_sample_trilinear`; GL's
        /// `LINEAR_MIPMAP_LINEAR`).
        Trilinear = "trilinear" | "mipmap",
        /// Level from the footprint's minor axis, several trilinear probes along the major axis
        /// (§11.3.5).
        Anisotropic = "aniso" | "anisotropic" | "aniso16",
        /// Elliptical weighted average: a Gaussian over the elliptical footprint (the margin note of
        /// §11.3.1), the best and most expensive.
        Ewa = "ewa",
    }
}

/// The pixel footprint in texture space: the columns of the Jacobian J of §11.3.1,
/// u_x = (∂u/∂x, ∂v/∂x) and u_y = (∂u/∂y, ∂v/∂y), in texture coordinates per pixel (or per
/// sample when supersampling).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Footprint {
    pub dx: Vec2,
    pub dy: Vec2,
}

/// One description of how to read a texture, shared by every caller.
///
/// # Example
///
/// One checkerboard read with each filter through a footprint 1 texel wide and 32 long (a
/// pixel of a floor seen at a grazing angle, §11.3.1): the filters that read level 0 alone
/// return the square under the centre, the others the average of what the footprint covers.
///
/// ```
/// use tessera::math::{Vec2, Vec4};
/// use tessera::texture::{DownsampleFilter, Filter, Footprint, MipMap, Sampler, Wrap};
///
/// let checker = tessera::texture::test_image::checkerboard(256, 32, Vec4::ONE, Vec4::ZERO);
/// let mip = MipMap::new(checker, DownsampleFilter::Box, (Wrap::Repeat, Wrap::Repeat));
/// let fp = Footprint { dx: Vec2::new(1.0 / 256.0, 0.0), dy: Vec2::new(0.0, 32.0 / 256.0) };
/// let uv = Vec2::new(0.51, 0.49);
/// for filter in Filter::ALL.iter().copied() {
///     let v = Sampler::new(filter, Wrap::Repeat).sample(&mip, uv, &fp).x;
///     match filter {
///         Filter::Nearest | Filter::Bilinear => assert!(v == 0.0 || v == 1.0, "{filter}: {v}"),
///         _ => assert!((v - 0.5).abs() < 0.05, "{filter}: {v}"),
///     }
/// }
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampler {
    pub filter: Filter,
    pub wrap_u: Wrap,
    pub wrap_v: Wrap,
    /// The colour outside the image with [`Wrap::ClampToBorder`] (default transparent black).
    pub border: Vec4,
    /// Most probes (anisotropic) or most elongation of the ellipse (EWA); default 16.
    pub max_aniso: f32,
    /// Added to the level of detail k (positive: blurrier).
    pub lod_bias: f32,
    /// The level of detail is clamped to [min_lod, max_lod].
    pub min_lod: f32,
    pub max_lod: f32,
    pub lod_metric: LodMetric,
}

impl Default for Sampler {
    fn default() -> Self {
        Sampler {
            filter: Filter::Bilinear,
            wrap_u: Wrap::Repeat,
            wrap_v: Wrap::Repeat,
            border: Vec4::ZERO,
            max_aniso: 16.0,
            lod_bias: 0.0,
            min_lod: 0.0,
            max_lod: 1000.0,
            lod_metric: LodMetric::ColumnNorm,
        }
    }
}

/// Counts texel reads, for measuring filters. `()` counts nothing and costs nothing.
pub trait TexelCounter {
    fn add(&mut self, n: u32);
}

impl TexelCounter for () {
    #[inline(always)]
    fn add(&mut self, _: u32) {}
}

impl TexelCounter for u64 {
    #[inline(always)]
    fn add(&mut self, n: u32) {
        *self += n as u64;
    }
}

/// i mod size in [0, size): no division when i is already in range, a mask for power-of-two
/// sizes (two's complement: the low bits are i mod n for negative i too).
#[inline(always)]
fn repeat_index(i: i64, size: u32) -> i64 {
    let n = size as i64;
    if (0..n).contains(&i) {
        i
    } else if size.is_power_of_two() {
        i & (n - 1)
    } else {
        i.rem_euclid(n)
    }
}

impl Wrap {
    /// Maps an integer texel index into [0, size), or None for the border (GL 4.6 Table
    /// 8.20's wrap functions).
    #[inline]
    pub fn apply(self, i: i64, size: u32) -> Option<u32> {
        let n = size as i64;
        Some(match self {
            Wrap::Repeat => repeat_index(i, size) as u32,
            Wrap::ClampToEdge => i.clamp(0, n - 1) as u32,
            Wrap::ClampToBorder => {
                if i < 0 || i >= n {
                    return None;
                }
                i as u32
            }
            Wrap::MirroredRepeat => {
                let m = i.rem_euclid(2 * n);
                (if m < n { m } else { 2 * n - 1 - m }) as u32
            }
        })
    }

    /// `apply` for the neighbours i and i + 1 together: the result of [`Wrap::apply`] for each,
    /// with the wrap done once (and no division when i is already in range).
    #[inline]
    pub fn apply_pair(self, i: i64, size: u32) -> (Option<u32>, Option<u32>) {
        match self {
            Wrap::ClampToBorder => (self.apply(i, size), self.apply(i + 1, size)),
            _ => {
                let (a, b) = self.pair_in_image(i, size);
                (Some(a), Some(b))
            }
        }
    }

    /// [`Wrap::apply_pair`] for the modes that always land in the image (not clamp-to-border).
    #[inline(always)]
    fn pair_in_image(self, i: i64, size: u32) -> (u32, u32) {
        let n = size as i64;
        match self {
            Wrap::Repeat => {
                let a = repeat_index(i, size);
                (a as u32, if a + 1 == n { 0 } else { a as u32 + 1 })
            }
            Wrap::ClampToEdge | Wrap::ClampToBorder => {
                (i.clamp(0, n - 1) as u32, (i + 1).clamp(0, n - 1) as u32)
            }
            Wrap::MirroredRepeat => (
                self.apply(i, size).unwrap_or(0),
                self.apply(i + 1, size).unwrap_or(0),
            ),
        }
    }

    /// An index for boundary taps of a downsampling filter (the border counts as the edge).
    #[inline]
    pub(crate) fn apply_index(self, i: i64, size: u32) -> u32 {
        self.apply(i, size)
            .unwrap_or_else(|| i.clamp(0, size as i64 - 1) as u32)
    }
}

/// Float texel coordinate → integer for lookups: NaN and huge values become a finite index, so
/// any coordinate is safe (wrapping then brings it into the image).
#[inline]
fn floor_index(x: f32) -> i64 {
    if x.is_nan() {
        0
    } else {
        x.floor().clamp(-(1i64 << 40) as f32, (1i64 << 40) as f32) as i64
    }
}

pub use crate::math::fast_log2;

/// Fraction past the floor, 0 for non-finite input.
#[inline]
fn frac(x: f32) -> f32 {
    if x.is_finite() {
        x - x.floor()
    } else {
        0.0
    }
}

/// The EWA filter's Gaussian, e^{−α r²} − e^{−α} for r² ∈ [0, 1), tabulated (α = 2).
const EWA_TABLE_SIZE: usize = 128;
const EWA_ALPHA: f32 = 2.0;

fn ewa_table() -> &'static [f32; EWA_TABLE_SIZE] {
    use std::sync::OnceLock;
    static T: OnceLock<[f32; EWA_TABLE_SIZE]> = OnceLock::new();
    T.get_or_init(|| {
        let mut t = [0.0; EWA_TABLE_SIZE];
        for (k, v) in t.iter_mut().enumerate() {
            let r2 = k as f32 / (EWA_TABLE_SIZE - 1) as f32;
            *v = (-EWA_ALPHA * r2).exp() - (-EWA_ALPHA).exp();
        }
        t
    })
}

/// The EWA ellipse is the image under J of a circle of this radius in pixels (pbrt uses 1).
/// Chosen on the grazing-plane test against the exact box average over each pixel: 0.62 (the
/// Gaussian's spread equal to the box's) aliases, 1.0 blurs; 0.85 scored best.
pub const EWA_RADIUS: f32 = 0.85;

/// The reconstruction term added to the ellipse, in squared texels of the level read: the
/// ellipse always covers about a texel, so magnified and very thin footprints still
/// interpolate (pbrt adds 1; half a texel keeps more detail at the same safety).
const EWA_TEXEL: f32 = 0.5;

impl Sampler {
    pub fn new(filter: Filter, wrap: Wrap) -> Self {
        Sampler {
            filter,
            wrap_u: wrap,
            wrap_v: wrap,
            ..Default::default()
        }
    }

    /// Texel (i, j) of `t` after wrapping, or the border colour.
    #[inline]
    fn fetch(&self, t: &Texture, i: i64, j: i64) -> Vec4 {
        match (
            self.wrap_u.apply(i, t.width()),
            self.wrap_v.apply(j, t.height()),
        ) {
            (Some(a), Some(b)) => t.texel(a, b),
            _ => self.border,
        }
    }

    /// Reads the mipmapped texture at `uv` with footprint `fp`.
    #[inline]
    pub fn sample(&self, mip: &MipMap, uv: Vec2, fp: &Footprint) -> Vec4 {
        self.sample_counted(mip, uv, fp, &mut ())
    }

    /// [`Sampler::sample`], adding the number of texels read to `count`.
    pub fn sample_counted<C: TexelCounter>(
        &self,
        mip: &MipMap,
        uv: Vec2,
        fp: &Footprint,
        count: &mut C,
    ) -> Vec4 {
        let t0 = mip.base();
        match self.filter {
            Filter::Nearest => self.nearest(t0, uv, count),
            Filter::Bilinear => self.bilinear(t0, uv, count),
            Filter::NearestLevel => {
                let k = self.lod(t0, fp);
                if k <= 0.0 {
                    self.bilinear(t0, uv, count)
                } else {
                    // GL: level ⌈k + ½⌉ − 1, the nearest integer (halves round down).
                    let level = ((k + 0.5).ceil() - 1.0).max(0.0) as usize;
                    self.bilinear(mip.level(level), uv, count)
                }
            }
            Filter::Trilinear => self.trilinear(mip, uv, self.lod(t0, fp), count),
            Filter::Anisotropic => self.anisotropic(mip, uv, fp, count),
            Filter::Ewa => self.ewa(mip, uv, fp, count),
        }
    }

    /// The level of detail k = log₂ D + bias, clamped, with D = max(‖u_x‖, ‖u_y‖) measured in
    /// texels of level 0 (§11.3.4; GL 4.6 Eq. 8.7 with ρ = max of the column norms).
    #[inline(always)]
    pub fn lod(&self, t0: &Texture, fp: &Footprint) -> f32 {
        let (w, h) = (t0.width() as f32, t0.height() as f32);
        let texels = [fp.dx.x * w, fp.dx.y * h, fp.dy.x * w, fp.dy.y * h];
        self.clamp_lod(filter_math::log2_footprint(self.lod_metric, texels) + self.lod_bias)
    }

    /// [`filter_math::clamp_lod`] with this sampler's range.
    #[inline(always)]
    pub(crate) fn clamp_lod(&self, k: f32) -> f32 {
        filter_math::clamp_lod(k, self.min_lod, self.max_lod)
    }

    /// §11.1: the texel containing (u, v). The text writes i = round(u·W − ½); we use
    /// i = ⌊u·W⌋ as GL does, which is the same index except exactly on texel borders, where GL's
    /// rule picks the texel to the right/above consistently (also for negative u).
    #[inline]
    pub fn nearest<C: TexelCounter>(&self, t: &Texture, uv: Vec2, count: &mut C) -> Vec4 {
        count.add(1);
        let (x, y) = (uv.x * t.width() as f32, uv.y * t.height() as f32);
        const BIG: f32 = (1u64 << 40) as f32;
        if self.wrap_u != Wrap::ClampToBorder
            && self.wrap_v != Wrap::ClampToBorder
            && x.abs() < BIG
            && y.abs() < BIG
        {
            // Finite, in range, no border: the wrapped index without Options.
            let i = self.wrap_u.pair_in_image(x.floor() as i64, t.width()).0;
            let j = self.wrap_v.pair_in_image(y.floor() as i64, t.height()).0;
            return t.texel(i, j);
        }
        self.fetch(
            t,
            floor_index(uv.x * t.width() as f32),
            floor_index(uv.y * t.height() as f32),
        )
    }

    /// §11.3.2 `tex_sample_bilinear`: texel centres at half-texel offsets, weights from the
    /// distances to the four surrounding centres; each of the four indices wrapped separately.
    #[inline(always)]
    pub fn bilinear<C: TexelCounter>(&self, t: &Texture, uv: Vec2, count: &mut C) -> Vec4 {
        self.bilinear_weighted(t, uv, 1.0, count)
    }

    /// [`Sampler::bilinear`] times `lw` (a level's weight in trilinear filtering), the factor
    /// taken into the four texel weights: Σ stored texel · ((a_u·k)·a_v) over the four
    /// texels, k = stored scale · lw, a_u and a_v each texel's two linear weights. One sum
    /// then gives a level's share of a trilinear lookup, with no scaling and no blend after
    /// it. With `lw` = 1 this is the bilinear lookup itself (on float textures k = 1, so the
    /// weights are the plain linear ones).
    #[inline(always)]
    pub fn bilinear_weighted<C: TexelCounter>(
        &self,
        t: &Texture,
        uv: Vec2,
        lw: f32,
        count: &mut C,
    ) -> Vec4 {
        count.add(4);
        let up = filter_math::texel_centre(uv.x, t.width() as f32);
        let vp = filter_math::texel_centre(uv.y, t.height() as f32);
        // The common case, decided once: finite coordinates within ±2^40 texels and no border
        // colour: indices without Options.
        const BIG: f32 = (1u64 << 40) as f32;
        if self.wrap_u != Wrap::ClampToBorder
            && self.wrap_v != Wrap::ClampToBorder
            && up.abs() < BIG
            && vp.abs() < BIG
        {
            // The weighted sum of the stored values, the scale ([`Texture::stored_scale`]) and
            // `lw` in the weights. In this order, each step a multiply-add (fused where
            // `math::FUSED`).
            let ((fu, fv), wt) = filter_math::bilinear_weights(up, vp, t.stored_scale() * lw);
            let (u0, u1) = self.wrap_u.pair_in_image(fu as i64, t.width());
            let (v0, v1) = self.wrap_v.pair_in_image(fv as i64, t.height());
            let s = t.texel_stored(u0, v0) * wt[0];
            let s = madd4(t.texel_stored(u0, v1), wt[1], s);
            let s = madd4(t.texel_stored(u1, v0), wt[2], s);
            return madd4(t.texel_stored(u1, v1), wt[3], s);
        }
        let (iu0, iv0) = (floor_index(up), floor_index(vp));
        // b = distance past texel centre iu0 (the text's b_u = 1 − a_u).
        let (bu, bv) = (frac(up), frac(vp));
        let (au, av) = (1.0 - bu, 1.0 - bv);
        // Wrap each axis once for both neighbours (one division at most, none in the usual case).
        let (u0, u1) = self.wrap_u.apply_pair(iu0, t.width());
        let (v0, v1) = self.wrap_v.apply_pair(iv0, t.height());
        let get = |i: Option<u32>, j: Option<u32>| match (i, j) {
            (Some(i), Some(j)) => t.texel(i, j),
            _ => self.border,
        };
        (get(u0, v0) * (au * av)
            + get(u0, v1) * (au * bv)
            + get(u1, v0) * (bu * av)
            + get(u1, v1) * (bu * bv))
            * lw
    }

    /// §11.3.4 `mipmap_sample_trilinear` at level of detail k: bilinear lookups in levels ⌊k⌋
    /// and ⌊k⌋ + 1, blended by the fraction of k. At k ≤ 0 the texture is magnified and level 0
    /// is read bilinearly (GL's magnification filter).
    #[inline(always)]
    pub fn trilinear<C: TexelCounter>(
        &self,
        mip: &MipMap,
        uv: Vec2,
        k: f32,
        count: &mut C,
    ) -> Vec4 {
        if k <= 0.0 {
            return self.bilinear(mip.base(), uv, count);
        }
        let last = (mip.levels() - 1) as f32;
        if k >= last {
            return self.bilinear(mip.level(mip.levels() - 1), uv, count);
        }
        let k0 = k.floor();
        let b = k - k0; // weight of the coarser level (the text's b = 1 − a)
        if b == 0.0 {
            return self.bilinear(mip.level(k0 as usize), uv, count);
        }
        // The two levels' shares, each level's weight taken into its texel weights.
        let c0 = self.bilinear_weighted(mip.level(k0 as usize), uv, 1.0 - b, count);
        c0 + self.bilinear_weighted(mip.level(k0 as usize + 1), uv, b, count)
    }

    /// §11.3.5: choose the level from the *shorter* axis of the footprint so detail along it is
    /// kept, and average N trilinear probes spaced evenly along the longer axis, N = ⌈major /
    /// minor⌉ up to `max_aniso`. Each probe then covers 1/N of the major axis, at the level of
    /// detail log₂(major/N) (as in EXT_texture_filter_anisotropic).
    pub fn anisotropic<C: TexelCounter>(
        &self,
        mip: &MipMap,
        uv: Vec2,
        fp: &Footprint,
        count: &mut C,
    ) -> Vec4 {
        let t0 = mip.base();
        let size = Vec2::new(t0.width() as f32, t0.height() as f32);
        let (px, py) = ((fp.dx * size).length(), (fp.dy * size).length());
        let (major, minor, axis) = if px >= py {
            (px, py, fp.dx)
        } else {
            (py, px, fp.dy)
        };
        let max_n = self.max_aniso.max(1.0);
        let n = if minor > 0.0 {
            (major / minor).ceil().clamp(1.0, max_n)
        } else {
            max_n
        };
        if !n.is_finite() || n <= 1.0 {
            return self.trilinear(mip, uv, self.lod(t0, fp), count);
        }
        let k = self.clamp_lod(fast_log2(major / n) + self.lod_bias);
        let count_n = n as u32;
        let mut acc = Vec4::ZERO;
        for i in 0..count_n {
            let t = (i as f32 + 0.5) / n - 0.5;
            acc += self.trilinear(mip, uv + axis * t, k, count);
        }
        acc / n
    }

    /// Elliptical weighted average (Heckbert; the form pbrt uses): the footprint's ellipse is
    /// the image of a circle of radius [`EWA_RADIUS`] pixels under J, widened by one texel (the
    /// reconstruction filter) and clamped to an eccentricity of `max_aniso`. Texels inside it
    /// are weighted by a Gaussian of their elliptical distance, in the level chosen by the
    /// minor axis (and the next, blended).
    pub fn ewa<C: TexelCounter>(
        &self,
        mip: &MipMap,
        uv: Vec2,
        fp: &Footprint,
        count: &mut C,
    ) -> Vec4 {
        let (mut d0, mut d1) = (fp.dx * EWA_RADIUS, fp.dy * EWA_RADIUS);
        if d0.length_squared() < d1.length_squared() {
            std::mem::swap(&mut d0, &mut d1);
        }
        let (major, mut minor) = (d0.length(), d1.length());
        // Bound the cost of very elongated ellipses: keep the ellipse's shape but read it from
        // the level where its major axis spans at most `max_aniso` of that level's texels
        // (lengthening the minor axis instead, as pbrt does, blurs across the ellipse).
        if minor * self.max_aniso < major {
            minor = major / self.max_aniso;
        }
        if major.is_nan() || major <= 0.0 || !major.is_finite() {
            return self.bilinear(mip.base(), uv, count);
        }
        let t0 = mip.base();
        let size0 = t0.width().max(t0.height()) as f32;
        let k = self
            .clamp_lod(fast_log2(minor * size0) + self.lod_bias)
            .max(0.0);
        let k0 = k.floor();
        let b = k - k0;
        let c0 = self.ewa_level(mip.level(k0 as usize), uv, d0, d1, count);
        if b == 0.0 || k0 as usize + 1 >= mip.levels() {
            return c0;
        }
        let c1 = self.ewa_level(mip.level(k0 as usize + 1), uv, d0, d1, count);
        c0 * (1.0 - b) + c1 * b
    }

    fn ewa_level<C: TexelCounter>(
        &self,
        t: &Texture,
        uv: Vec2,
        d0: Vec2,
        d1: Vec2,
        count: &mut C,
    ) -> Vec4 {
        let size = Vec2::new(t.width() as f32, t.height() as f32);
        let s = uv.x * size.x - 0.5;
        let tt = uv.y * size.y - 0.5;
        let (d0, d1) = (d0 * size, d1 * size);
        // Implicit ellipse A x² + B x y + C y² = 1 of the axes d0, d1, plus one texel.
        let mut a = d0.y * d0.y + d1.y * d1.y + EWA_TEXEL;
        let mut bq = -2.0 * (d0.x * d0.y + d1.x * d1.y);
        let mut c = d0.x * d0.x + d1.x * d1.x + EWA_TEXEL;
        let inv_f = 1.0 / (a * c - bq * bq * 0.25);
        a *= inv_f;
        bq *= inv_f;
        c *= inv_f;
        // Vertical extent of the ellipse, then for each texel row the exact span of columns
        // inside it (the roots of A x² + B y x + C y² − 1 = 0), so no texel outside is visited.
        let det = -bq * bq + 4.0 * a * c;
        if !(det > 0.0) || !det.is_finite() {
            return self.bilinear(t, uv, count);
        }
        let half_t = 2.0 * (a / det).sqrt();
        let (t0, t1) = ((tt - half_t).ceil() as i64, (tt + half_t).floor() as i64);
        if t1 < t0 || t1 - t0 > 4096 {
            return self.bilinear(t, uv, count);
        }
        let table = ewa_table();
        let scale = (EWA_TABLE_SIZE - 1) as f32;
        let mut sum = Vec4::ZERO;
        let mut wsum = 0.0;
        let mut n = 0;
        for it in t0..=t1 {
            let tp = it as f32 - tt;
            let disc = (bq * tp) * (bq * tp) - 4.0 * a * (c * tp * tp - 1.0);
            if disc < 0.0 {
                continue;
            }
            let root = disc.sqrt();
            let lo = (s + (-bq * tp - root) / (2.0 * a)).ceil() as i64;
            let hi = (s + (-bq * tp + root) / (2.0 * a)).floor() as i64;
            if hi - lo > 4096 {
                return self.bilinear(t, uv, count);
            }
            let row = self.wrap_v.apply(it, t.height());
            // Columns advance one at a time: wrap the first, then step.
            let mut col = self.wrap_u.apply(lo, t.width());
            for is in lo..=hi {
                let sp = is as f32 - s;
                let r2 = a * sp * sp + bq * sp * tp + c * tp * tp;
                if r2 < 1.0 {
                    let w = table[((r2 * scale) as usize).min(EWA_TABLE_SIZE - 1)];
                    let texel = match (col, row) {
                        (Some(i), Some(j)) => t.texel(i, j),
                        _ => self.border,
                    };
                    sum += texel * w;
                    wsum += w;
                    n += 1;
                }
                col = match (self.wrap_u, col) {
                    (Wrap::Repeat, Some(i)) => Some(if i + 1 == t.width() { 0 } else { i + 1 }),
                    (Wrap::ClampToEdge, Some(i)) => Some(if (is + 1) <= 0 {
                        0
                    } else {
                        (i + 1).min(t.width() - 1)
                    }),
                    _ => self.wrap_u.apply(is + 1, t.width()),
                };
            }
        }
        count.add(n);
        if wsum > 0.0 {
            sum / wsum
        } else {
            self.bilinear(t, uv, count)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::{test_image::checkerboard, DownsampleFilter};

    /// A 4×2 texture whose texel (i, j) holds (i, j, 0, 1).
    fn index_texture() -> MipMap {
        let mut t = Vec::new();
        for j in 0..2 {
            for i in 0..4 {
                t.push(Vec4::new(i as f32, j as f32, 0.0, 1.0));
            }
        }
        MipMap::single(Texture::new(4, 2, t))
    }

    /// A 64×64 mip chain whose level k is filled with the value k (a diagnostic chain).
    fn diagnostic_chain() -> MipMap {
        let mut levels = Vec::new();
        let mut n = 64;
        let mut k = 0.0;
        while n >= 1 {
            levels.push(Texture::new(n, n, vec![Vec4::splat(k); (n * n) as usize]));
            n /= 2;
            k += 1.0;
        }
        MipMap::from_levels(levels).unwrap()
    }

    /// A footprint whose axes are `a` and `b` texels long (along u and v) on a 64-texel side.
    fn fp(a: f32, b: f32) -> Footprint {
        Footprint {
            dx: Vec2::new(a / 64.0, 0.0),
            dy: Vec2::new(0.0, b / 64.0),
        }
    }

    const NO: Footprint = Footprint {
        dx: Vec2::ZERO,
        dy: Vec2::ZERO,
    };

    #[test]
    fn nearest_picks_the_containing_texel() {
        let t = index_texture();
        let s = Sampler::new(Filter::Nearest, Wrap::Repeat);
        assert_eq!(
            s.sample(&t, Vec2::new(0.1, 0.1), &NO).truncate().truncate(),
            Vec2::new(0.0, 0.0)
        );
        assert_eq!(
            s.sample(&t, Vec2::new(0.9, 0.9), &NO).truncate().truncate(),
            Vec2::new(3.0, 1.0)
        );
        // Texel 1 covers u ∈ [0.25, 0.5).
        assert_eq!(s.sample(&t, Vec2::new(0.25, 0.2), &NO).x, 1.0);
        assert_eq!(s.sample(&t, Vec2::new(0.2499, 0.2), &NO).x, 0.0);
    }

    #[test]
    fn wrap_modes_follow_gl() {
        assert_eq!(Wrap::Repeat.apply(-1, 4), Some(3));
        assert_eq!(Wrap::Repeat.apply(9, 4), Some(1));
        assert_eq!(Wrap::ClampToEdge.apply(-7, 4), Some(0));
        assert_eq!(Wrap::ClampToEdge.apply(9, 4), Some(3));
        assert_eq!(Wrap::ClampToBorder.apply(4, 4), None);
        assert_eq!(Wrap::ClampToBorder.apply(3, 4), Some(3));
        let mirrored: Vec<u32> = (-4..8)
            .map(|i| Wrap::MirroredRepeat.apply(i, 4).unwrap())
            .collect();
        assert_eq!(mirrored, vec![3, 2, 1, 0, 0, 1, 2, 3, 3, 2, 1, 0]);
    }

    #[test]
    fn wrapped_pairs_agree_with_single_wraps() {
        for w in [
            Wrap::Repeat,
            Wrap::ClampToEdge,
            Wrap::ClampToBorder,
            Wrap::MirroredRepeat,
        ] {
            for n in [1u32, 2, 5, 8] {
                for i in -20i64..20 {
                    assert_eq!(
                        w.apply_pair(i, n),
                        (w.apply(i, n), w.apply(i + 1, n)),
                        "{w} {n} {i}"
                    );
                }
            }
        }
    }

    #[test]
    fn border_colour_outside_the_image() {
        let t = index_texture();
        let mut s = Sampler::new(Filter::Bilinear, Wrap::ClampToBorder);
        s.border = Vec4::new(9.0, 9.0, 9.0, 1.0);
        assert_eq!(s.sample(&t, Vec2::new(-2.0, 0.5), &NO).x, 9.0);
        // Half a texel outside the left edge at a texel centre row: half border, half edge.
        let c = s.sample(&t, Vec2::new(0.0, 0.25), &NO);
        assert!((c.x - 4.5).abs() < 1e-6, "{c}");
    }

    #[test]
    fn bilinear_is_exact_at_centres_and_between() {
        let t = index_texture();
        let s = Sampler::new(Filter::Bilinear, Wrap::ClampToEdge);
        let c = s.sample(&t, Vec2::new(2.5 / 4.0, 1.5 / 2.0), &NO);
        assert_eq!((c.x, c.y), (2.0, 1.0));
        // A quarter of the way from centre (1,0) to centre (2,0): i = 1.25; midway in v: j = 0.5.
        let c = s.sample(&t, Vec2::new(1.75 / 4.0, 1.0 / 2.0), &NO);
        assert!((c.x - 1.25).abs() < 1e-6 && (c.y - 0.5).abs() < 1e-6, "{c}");
        assert_eq!(s.sample(&t, Vec2::new(-3.0, 0.0), &NO).x, 0.0);
        // Repeat: halfway between the last and the first texel centre in u.
        let r = Sampler::new(Filter::Bilinear, Wrap::Repeat);
        assert!((r.sample(&t, Vec2::new(1.0, 0.25), &NO).x - 1.5).abs() < 1e-6);
    }

    #[test]
    fn level_selection_uses_log2_of_the_longest_axis() {
        let m = diagnostic_chain();
        let tri = Sampler::new(Filter::Trilinear, Wrap::Repeat);
        let uv = Vec2::new(0.3, 0.6);
        // D = 4 texels: k = 2 exactly, whatever the shorter axis.
        assert_eq!(tri.sample(&m, uv, &fp(4.0, 1.0)).x, 2.0);
        assert_eq!(tri.sample(&m, uv, &fp(0.5, 4.0)).x, 2.0);
        // D = 2^2.25: a quarter of the way to level 3.
        assert!((tri.sample(&m, uv, &fp(2f32.powf(2.25), 0.0)).x - 2.25).abs() < 1e-5);
        // Magnified (D < 1): level 0. Beyond the last level: the 1×1 level.
        assert_eq!(tri.sample(&m, uv, &fp(0.25, 0.25)).x, 0.0);
        assert!((tri.sample(&m, uv, &fp(1e6, 1.0)).x - 6.0).abs() < 1e-5);
        // Nearest level rounds k.
        let nl = Sampler::new(Filter::NearestLevel, Wrap::Repeat);
        assert_eq!(nl.sample(&m, uv, &fp(2f32.powf(2.4), 0.0)).x, 2.0);
        assert_eq!(nl.sample(&m, uv, &fp(2f32.powf(2.6), 0.0)).x, 3.0);
        // Bias and clamps.
        let mut b = tri;
        b.lod_bias = 1.0;
        assert_eq!(b.sample(&m, uv, &fp(4.0, 1.0)).x, 3.0);
        b.lod_bias = 0.0;
        b.max_lod = 1.5;
        assert!((b.sample(&m, uv, &fp(64.0, 1.0)).x - 1.5).abs() < 1e-6);
        // Nearest and bilinear always read level 0.
        assert_eq!(
            Sampler::new(Filter::Bilinear, Wrap::Repeat)
                .sample(&m, uv, &fp(64.0, 64.0))
                .x,
            0.0
        );
    }

    #[test]
    fn anisotropic_level_comes_from_the_minor_axis() {
        let m = diagnostic_chain();
        let s = Sampler::new(Filter::Anisotropic, Wrap::Repeat);
        let uv = Vec2::new(0.5, 0.5);
        // 16 × 2 texels: N = 8 probes, each 2 texels long: level 1.
        assert_eq!(s.sample(&m, uv, &fp(16.0, 2.0)).x, 1.0);
        let mut n = 0u64;
        s.sample_counted(&m, uv, &fp(16.0, 2.0), &mut n);
        assert_eq!(
            n,
            8 * 4,
            "8 probes, each one bilinear lookup at an integer level"
        );
        // Past the maximum anisotropy the level rises: 64 × 1 with at most 16 probes → 4 texels each.
        assert_eq!(s.sample(&m, uv, &fp(64.0, 1.0)).x, 2.0);
        // Isotropic footprints are plain trilinear.
        assert_eq!(s.sample(&m, uv, &fp(8.0, 8.0)).x, 3.0);
    }

    #[test]
    fn filters_average_a_minified_checkerboard_to_its_mean() {
        let t = checkerboard(256, 32, Vec4::ONE, Vec4::ZERO);
        let m = MipMap::new(t, DownsampleFilter::Box, (Wrap::Repeat, Wrap::Repeat));
        // A footprint of 64 × 64 texels covers 8 × 8 squares: the exact average is 1/2.
        let big = Footprint {
            dx: Vec2::new(0.25, 0.0),
            dy: Vec2::new(0.0, 0.25),
        };
        for f in [Filter::Trilinear, Filter::Anisotropic, Filter::Ewa] {
            let s = Sampler::new(f, Wrap::Repeat);
            let c = s.sample(&m, Vec2::new(0.37, 0.61), &big);
            assert!((c.x - 0.5).abs() < 0.02, "{f}: {c}");
        }
        // An elongated footprint across the stripes of one row of squares still averages.
        let long = Footprint {
            dx: Vec2::new(0.5, 0.0),
            dy: Vec2::new(0.0, 0.5 / 64.0),
        };
        for f in [Filter::Anisotropic, Filter::Ewa] {
            let c = Sampler::new(f, Wrap::Repeat).sample(&m, Vec2::new(0.37, 4.5 / 256.0), &long);
            assert!((c.x - 0.5).abs() < 0.06, "{f}: {c}");
        }
    }

    #[test]
    fn ewa_is_exact_on_constants_and_interpolates_when_magnified() {
        let m = MipMap::new(
            Texture::new(8, 8, vec![Vec4::splat(0.7); 64]),
            DownsampleFilter::Box,
            (Wrap::Repeat, Wrap::Repeat),
        );
        let s = Sampler::new(Filter::Ewa, Wrap::Repeat);
        for f in [fp(0.1, 0.1), fp(3.0, 0.5), fp(40.0, 40.0)] {
            assert!((s.sample(&m, Vec2::new(0.3, 0.3), &f).x - 0.7).abs() < 1e-5);
        }
    }

    #[test]
    fn any_coordinate_is_safe() {
        let t = index_texture();
        let fps = [
            NO,
            fp(1e30, 1e-30),
            fp(f32::NAN, 1.0),
            fp(f32::INFINITY, f32::INFINITY),
            fp(1.0, 1.0),
        ];
        for f in [
            Filter::Nearest,
            Filter::Bilinear,
            Filter::NearestLevel,
            Filter::Trilinear,
            Filter::Anisotropic,
            Filter::Ewa,
        ] {
            for w in [
                Wrap::Repeat,
                Wrap::ClampToEdge,
                Wrap::ClampToBorder,
                Wrap::MirroredRepeat,
            ] {
                let s = Sampler::new(f, w);
                for uv in [f32::NAN, f32::INFINITY, -1e30, 1e30, 1.0 + 1e-7, -1e-7] {
                    for footprint in &fps {
                        let c = s.sample(&t, Vec2::new(uv, uv), footprint);
                        assert!(c.is_finite(), "{f} {w} {uv} {footprint:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn modes_parse_and_print() {
        for w in [
            Wrap::Repeat,
            Wrap::ClampToEdge,
            Wrap::ClampToBorder,
            Wrap::MirroredRepeat,
        ] {
            assert_eq!(w.to_string().parse::<Wrap>().unwrap(), w);
        }
        for f in [
            Filter::Nearest,
            Filter::Bilinear,
            Filter::NearestLevel,
            Filter::Trilinear,
            Filter::Anisotropic,
            Filter::Ewa,
        ] {
            assert_eq!(f.to_string().parse::<Filter>().unwrap(), f);
        }
        assert!("cubic".parse::<Filter>().is_err());
    }
}
