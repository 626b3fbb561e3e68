//! Texture sampling eight points at a time: the nearest, bilinear, trilinear and anisotropic
//! filters of [`Sampler`] for 8-bit textures, arranged lane by lane (structure of arrays) so
//! the compiler can run the arithmetic of eight samples in SIMD registers, the texel reads
//! gathered from one array that holds every mipmap level.
//!
//! The result is bit for bit what [`Sampler::sample_counted`] returns for each lane: the same
//! floating-point operations in the same order (a test checks it on random footprints). A lane
//! the kernels cannot take exactly (a coordinate past ±2^30 texels, a non-finite anisotropic
//! footprint) is handed to the scalar sampler instead, so no case is approximated.

mod aniso;
mod bilinear;
mod simd;
mod trilinear;

use super::sampler::{Filter, Footprint, Sampler, TexelCounter, Wrap};
use super::{filter_math, MipMap, Texture};
use crate::math::{Vec2, Vec4, FUSED};
use bilinear::*;
pub use simd::hardware_gather;
use simd::*;
pub(crate) use simd::{gather_u32_upto, last_index};
use trilinear::*;
use wide::{f32x8, i32x8};

/// Samples per call.
pub const LANES: usize = 8;

/// One value per lane.
pub type F8 = [f32; LANES];

/// Beyond this many texels from the origin a lane goes to the scalar sampler (its i64
/// indices); within it the floor of a coordinate is an exact i32.
pub(super) const LIMIT: f32 = (1u32 << 30) as f32;

/// 8-bit texel value → [0, 1], as [`Texture::texel`] converts it.
pub(super) const INV_255: f32 = 1.0 / 255.0;

/// Every level of an 8-bit row-major mipmap in one array, texels as little-endian RGBA
/// bytes in a `u32`, with each level's first texel and sides.
#[derive(Clone, Debug)]
pub struct Packed8 {
    texels: Vec<u32>,
    /// Each level's sides and first texel, level 0 first.
    level: Vec<LevelInfo>,
    /// Every side of every level is a power of two: repeat is a mask.
    pow2: bool,
    /// [`last_index`] of `texels`.
    last: i32,
}

impl Packed8 {
    /// None unless every level holds 8-bit texels in row-major order.
    pub(crate) fn new(levels: &[Texture]) -> Option<Packed8> {
        let mut p = Packed8 {
            texels: Vec::new(),
            level: Vec::new(),
            pow2: true,
            last: -1,
        };
        for t in levels {
            let rows = t.unorm8_rows()?;
            p.level.push(LevelInfo {
                wf: t.width() as f32,
                hf: t.height() as f32,
                w: i32::try_from(t.width()).ok()?,
                h: i32::try_from(t.height()).ok()?,
                off: i32::try_from(p.texels.len()).ok()?,
            });
            p.texels.extend(rows.iter().map(|b| u32::from_le_bytes(*b)));
            p.pow2 &= t.width().is_power_of_two() && t.height().is_power_of_two();
        }
        i32::try_from(p.texels.len() + 2 * LANES).ok()?;
        p.last = last_index(&p.texels);
        // Room for a 16-texel row window that starts on the last texel (never read from).
        p.texels.resize(p.texels.len() + 2 * LANES, 0);
        (!p.level.is_empty()).then_some(p)
    }
}

/// One level of a [`Packed8`]: its sides (as floats too) and the index of its first texel.
#[derive(Clone, Copy, Debug)]
struct LevelInfo {
    wf: f32,
    hf: f32,
    w: i32,
    h: i32,
    off: i32,
}

impl Packed8 {
    /// Level 0.
    fn base(&self) -> &LevelInfo {
        &self.level[0]
    }
}

/// Eight texture-space points and their footprints (the Jacobian's columns, §11.3.1).
#[derive(Clone, Copy, Debug, Default)]
pub struct Points8 {
    pub u: F8,
    pub v: F8,
    pub dudx: F8,
    pub dvdx: F8,
    pub dudy: F8,
    pub dvdy: F8,
}

impl Points8 {
    pub fn uv(&self, l: usize) -> Vec2 {
        Vec2::new(self.u[l], self.v[l])
    }

    pub fn footprint(&self, l: usize) -> Footprint {
        Footprint {
            dx: Vec2::new(self.dudx[l], self.dvdx[l]),
            dy: Vec2::new(self.dudy[l], self.dvdy[l]),
        }
    }
}

/// Calls that fill fewer lanes than this read point by point (eight lanes' work for a single
/// point costs more than the point does alone); 2 gives the fewest instructions per frame on
/// a mesh of small triangles (runs of a few samples), against 1 and 4.
pub const MIN_LANE_RUN: usize = 2;

/// A [`Sampler`] bound to its texture, reading up to eight points per call: through the lanes
/// ([`LaneSampler`]) when the filter and texture allow and the points fill at least
/// [`MIN_LANE_RUN`] of them, else point by point. The values are the same either way.
#[derive(Clone, Copy, Debug)]
pub struct PointSampler<'a> {
    s: Sampler,
    mip: &'a MipMap,
    lanes: Option<LaneSampler<'a>>,
}

impl<'a> PointSampler<'a> {
    pub fn new(s: Sampler, mip: &'a MipMap) -> Self {
        PointSampler {
            s,
            mip,
            lanes: LaneSampler::new(s, mip),
        }
    }

    /// Samples points 0..n (n ≤ 8) into `out`, counting texels as the sampler does, for
    /// callers that use red, green and blue only: alpha is not filtered (its lanes hold 0 or
    /// the scalar sampler's alpha), a quarter less work.
    pub fn sample_rgb<C: TexelCounter>(
        &self,
        pts: &Points8,
        n: usize,
        out: &mut [F8; 4],
        count: &mut C,
    ) {
        self.sample_channels::<3, C>(pts, n, out, count)
    }

    /// [`PointSampler::sample_rgb`] of two full sets of eight points, `a` then `b` (the same
    /// values, the same counts): the two sets' independent work side by side, so that one's
    /// long dependency chains (level of detail → texel addresses → gathers → blend) overlap the
    /// other's.
    pub fn sample_rgb_pair<C: TexelCounter>(
        &self,
        a: &Points8,
        b: &Points8,
        out_a: &mut [F8; 4],
        out_b: &mut [F8; 4],
        count: &mut C,
    ) {
        match &self.lanes {
            Some(lanes) => lanes.sample_channels_pair::<3, C>(a, b, out_a, out_b, count),
            None => {
                self.sample_channels::<3, C>(a, LANES, out_a, count);
                self.sample_channels::<3, C>(b, LANES, out_b, count);
            }
        }
    }

    fn sample_channels<const CH: usize, C: TexelCounter>(
        &self,
        pts: &Points8,
        n: usize,
        out: &mut [F8; 4],
        count: &mut C,
    ) {
        match &self.lanes {
            Some(lanes) if n >= MIN_LANE_RUN => lanes.sample_channels::<CH, C>(pts, n, out, count),
            _ => {
                for l in 0..n.min(LANES) {
                    let c = self
                        .s
                        .sample_counted(self.mip, pts.uv(l), &pts.footprint(l), count);
                    set_lane(out, l, c);
                }
            }
        }
    }
}

/// Writes colour `c` into lane `l`.
#[inline(always)]
fn set_lane(out: &mut [F8; 4], l: usize, c: Vec4) {
    for (ch, x) in out.iter_mut().zip(c.to_array()) {
        ch[l] = x;
    }
}

/// A [`Sampler`] bound to one 8-bit mipmap, for the filters the lane kernels implement.
#[derive(Clone, Copy, Debug)]
pub struct LaneSampler<'a> {
    pub(super) s: Sampler,
    pub(super) mip: &'a MipMap,
    pub(super) p: &'a Packed8,
    /// Read texels with the AVX2 gather instruction ([`hardware_gather`]).
    pub(super) hw_gather: bool,
    /// Both wrap modes repeat and every level's sides are powers of two: the kernels are
    /// compiled for that case apart (wrapping is a mask, no branch on the mode per lookup).
    pub(super) rp: bool,
}

/// Wrap modes the lane kernels take (clamp-to-border needs a colour per texel: scalar).
pub(super) fn lane_wrap(w: Wrap) -> bool {
    matches!(w, Wrap::Repeat | Wrap::ClampToEdge | Wrap::MirroredRepeat)
}

/// Four channels of eight colours.
pub(super) type Rgba8 = [f32x8; 4];

impl<'a> LaneSampler<'a> {
    /// None when the filter, a wrap mode or the texture's storage is one the lanes do not
    /// take (then use [`Sampler`] directly).
    pub fn new(s: Sampler, mip: &'a MipMap) -> Option<Self> {
        let filter_ok = matches!(
            s.filter,
            Filter::Nearest | Filter::Bilinear | Filter::Trilinear | Filter::Anisotropic
        );
        if !(filter_ok && lane_wrap(s.wrap_u) && lane_wrap(s.wrap_v)) {
            return None;
        }
        let p = mip.packed8()?;
        Some(LaneSampler {
            s,
            mip,
            p,
            hw_gather: hardware_gather(),
            rp: p.pow2 && s.wrap_u == Wrap::Repeat && s.wrap_v == Wrap::Repeat,
        })
    }

    /// Samples lanes 0..n (n ≤ 8) into `out` (red, green, blue, alpha, each lane by lane):
    /// [`Sampler::sample_counted`] for each lane, bit for bit, texels counted alike.
    pub fn sample<C: TexelCounter>(
        &self,
        pts: &Points8,
        n: usize,
        out: &mut [F8; 4],
        count: &mut C,
    ) {
        self.sample_channels::<4, C>(pts, n, out, count)
    }

    /// [`LaneSampler::sample_channels`] of two full sets of eight points, their work side by
    /// side.
    pub fn sample_channels_pair<const CH: usize, C: TexelCounter>(
        &self,
        a: &Points8,
        b: &Points8,
        out_a: &mut [F8; 4],
        out_b: &mut [F8; 4],
        count: &mut C,
    ) {
        if self.rp {
            self.sample_channels_pair_in::<CH, true, C>(a, b, out_a, out_b, count)
        } else {
            self.sample_channels_pair_in::<CH, false, C>(a, b, out_a, out_b, count)
        }
    }

    crate::isa::with_avx512_copy! {
        /// [`LaneSampler::sample_channels_pair`] with `RP` = [`LaneSampler::rp`]: the copy
        /// compiled for AVX-512 where that runs ([`crate::isa`]), else the baseline's. The
        /// nearest texel is a few instructions a lane, where the copy's call costs more than it
        /// gains (grazing plane, nearest: 0–4 % slower on Zen 5 with the copy).
        fn sample_channels_pair_in / pair_avx512 => pair_body
            [const CH: usize, const RP: bool, C: TexelCounter] [CH, RP, C]
            (&self, a: &Points8, b: &Points8, out_a: &mut [F8; 4], out_b: &mut [F8; 4],
             count: &mut C)
            if self.s.filter != Filter::Nearest
    }

    /// The body of [`LaneSampler::sample_channels_pair_in`], compiled into each copy.
    #[inline(always)]
    fn pair_body<const CH: usize, const RP: bool, C: TexelCounter>(
        &self,
        a: &Points8,
        b: &Points8,
        out_a: &mut [F8; 4],
        out_b: &mut [F8; 4],
        count: &mut C,
    ) {
        let (ua, va) = (f32x8::from_array(a.u), f32x8::from_array(a.v));
        let (ub, vb) = (f32x8::from_array(b.u), f32x8::from_array(b.v));
        let (ra, rb) = match self.s.filter {
            Filter::Nearest => {
                let ((ca, oka), (cb, okb)) = (
                    self.nearest::<CH, RP>(ua, va),
                    self.nearest::<CH, RP>(ub, vb),
                );
                let one = i32x8::splat(1);
                ((ca, oka, one), (cb, okb, one))
            }
            Filter::Bilinear => {
                let l0 = self.level_params(Levels::One(0));
                let ((ca, oka), (cb, okb)) = (
                    self.bilinear::<CH, RP>(&l0, ua, va),
                    self.bilinear::<CH, RP>(&l0, ub, vb),
                );
                let four = i32x8::splat(4);
                ((ca, oka, four), (cb, okb, four))
            }
            Filter::Trilinear => {
                let ((ka, fa), (kb, fb)) = (self.lod(a), self.lod(b));
                let (ca, oka, ta) = self.trilinear::<CH, RP>(ka, ua, va);
                let (cb, okb, tb) = self.trilinear::<CH, RP>(kb, ub, vb);
                ((ca, oka & fa, ta), (cb, okb & fb, tb))
            }
            Filter::Anisotropic => {
                let [ra, rb] = self.anisotropic_pair::<CH, RP>((a, ua, va), (b, ub, vb));
                (ra, rb)
            }
            _ => {
                self.sample_channels_in::<CH, RP, C>(a, LANES, out_a, count);
                self.sample_channels_in::<CH, RP, C>(b, LANES, out_b, count);
                return;
            }
        };
        self.finish::<C>(a, LANES, ra, out_a, count);
        self.finish::<C>(b, LANES, rb, out_b, count);
    }

    /// [`LaneSampler::sample`] of the first `CH` channels (3: alpha is left 0 where the lanes
    /// take a lane; the scalar fallback fills it anyway).
    pub fn sample_channels<const CH: usize, C: TexelCounter>(
        &self,
        pts: &Points8,
        n: usize,
        out: &mut [F8; 4],
        count: &mut C,
    ) {
        if self.rp {
            self.sample_channels_in::<CH, true, C>(pts, n, out, count)
        } else {
            self.sample_channels_in::<CH, false, C>(pts, n, out, count)
        }
    }

    crate::isa::with_avx512_copy! {
        /// [`LaneSampler::sample_channels`] with `RP` = [`LaneSampler::rp`]: the copy compiled
        /// for AVX-512 where that runs ([`crate::isa`]), but for the nearest texel, else the
        /// baseline's.
        fn sample_channels_in / one_avx512 => one_body
            [const CH: usize, const RP: bool, C: TexelCounter] [CH, RP, C]
            (&self, pts: &Points8, n: usize, out: &mut [F8; 4], count: &mut C)
            if self.s.filter != Filter::Nearest
    }

    /// The body of [`LaneSampler::sample_channels_in`], compiled into each copy.
    #[inline(always)]
    fn one_body<const CH: usize, const RP: bool, C: TexelCounter>(
        &self,
        pts: &Points8,
        n: usize,
        out: &mut [F8; 4],
        count: &mut C,
    ) {
        let u = f32x8::from_array(pts.u);
        let v = f32x8::from_array(pts.v);
        let r = match self.s.filter {
            Filter::Nearest => {
                let (c, ok) = self.nearest::<CH, RP>(u, v);
                (c, ok, i32x8::splat(1))
            }
            Filter::Bilinear => {
                let (c, ok) = self.bilinear::<CH, RP>(&self.level_params(Levels::One(0)), u, v);
                (c, ok, i32x8::splat(4))
            }
            Filter::Trilinear => {
                let (k, finite) = self.lod(pts);
                let (c, ok, t) = self.trilinear::<CH, RP>(k, u, v);
                (c, ok & finite, t)
            }
            _ => self.anisotropic::<CH, RP>(pts, u, v),
        };
        self.finish::<C>(pts, n, r, out, count);
    }

    /// Stores the lanes' colours, counts their texels, and hands the lanes the kernels could
    /// not take (`ok` clear) to the scalar sampler.
    #[inline(always)]
    fn finish<C: TexelCounter>(
        &self,
        pts: &Points8,
        n: usize,
        (rgba, ok, texels): (Rgba8, f32x8, i32x8),
        out: &mut [F8; 4],
        count: &mut C,
    ) {
        for (o, c) in out.iter_mut().zip(rgba) {
            *o = c.to_array();
        }
        let texels = texels.to_array();
        if n >= LANES && ok.all() {
            // Every lane taken (the common case): one count for the eight.
            count.add(texels.iter().map(|&t| t as u32).sum());
            return;
        }
        let ok = mask_bits(ok);
        for l in 0..n.min(LANES) {
            if ok[l] {
                count.add(texels[l] as u32);
            } else {
                let c = self
                    .s
                    .sample_counted(self.mip, pts.uv(l), &pts.footprint(l), count);
                set_lane(out, l, c);
            }
        }
    }
}

/// The lanes' colour as a [`Vec4`].
#[inline(always)]
pub fn lane(out: &[F8; 4], l: usize) -> Vec4 {
    Vec4::new(out[0][l], out[1][l], out[2][l], out[3][l])
}

#[cfg(test)]
mod tests;
