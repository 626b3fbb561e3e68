//! Texture sampling eight points at a time: the nearest, bilinear, trilinear and anisotropic
//! filters of [`Sampler`] for 8-bit textures, arranged lane by lane (structure of arrays) so
//! the compiler can run the arithmetic of eight samples in SIMD registers, the texel reads
//! gathered from one array that holds every mipmap level.
//!
//! The result is bit for bit what [`Sampler::sample_counted`] returns for each lane: the same
//! floating-point operations in the same order (a test checks it on random footprints). A lane
//! the kernels cannot take exactly (a coordinate past ±2^30 texels, a non-finite anisotropic
//! footprint) is handed to the scalar sampler instead, so no case is approximated.

use super::sampler::{Filter, Footprint, LodMetric, Sampler, TexelCounter, Wrap};
use super::{MipMap, Texture};
use crate::math::{fast_log2, log2_poly_with, Vec2, Vec4, FUSED, SQRT2_MANTISSA};
use wide::{f32x8, i32x8};

/// Samples per call.
pub const LANES: usize = 8;
/// One value per lane.
pub type F8 = [f32; LANES];

/// Beyond this many texels from the origin a lane goes to the scalar sampler (its i64
/// indices); within it the floor of a coordinate is an exact i32.
const LIMIT: f32 = (1u32 << 30) as f32;

/// 8-bit texel value → [0, 1], as [`Texture::texel`] converts it.
const INV_255: f32 = 1.0 / 255.0;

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
/// point costs more than the point does alone). It was 4 before the texel reads used the
/// gather instruction; with it, on the 100 k-triangle sphere at 1080p (runs of a few samples),
/// 2 gave 744 M instructions per frame against 786 M (4) and 759 M (1), and frame times no
/// worse than either.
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
    pub fn sample_rgb2<C: TexelCounter>(
        &self,
        a: &Points8,
        b: &Points8,
        out_a: &mut [F8; 4],
        out_b: &mut [F8; 4],
        count: &mut C,
    ) {
        match &self.lanes {
            Some(lanes) => lanes.sample_channels2::<3, C>(a, b, out_a, out_b, count),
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
    s: Sampler,
    mip: &'a MipMap,
    p: &'a Packed8,
    /// Read texels with the AVX2 gather instruction ([`hardware_gather`]).
    hw_gather: bool,
    /// Both wrap modes repeat and every level's sides are powers of two: the kernels are
    /// compiled for that case apart (wrapping is a mask, no branch on the mode per lookup).
    rp: bool,
}

/// Whether texel reads use AVX2's gather instruction rather than eight scalar loads (the same
/// values either way): off unless the environment variable `TESSERA_GATHER=1` asks for it.
/// On the 2-core AMD EPYC (Zen 3) development machine of 2026-12-17 one `vpgatherdd` of eight
/// texels from L1 takes about 8 cycles (3.3 ns, a microbenchmark of independent gathers),
/// eight scalar loads inserted into a vector about 5 (2.0 ns); the grazing plane's frames on
/// one thread came out at aniso 27.5 vs 29.1 ms and trilinear 7.3 vs 7.8 ms (scalar loads vs
/// gather, alternating runs). Intel CPUs patched against Gather Data Sampling run gathers
/// several times slower still. (On 2026-12-16 the gather had beaten scalar loads that were
/// bounds-checked lane by lane; [`gather_u32_upto`]'s loads now need no check.)
pub fn hardware_gather() -> bool {
    static G: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *G.get_or_init(|| {
        cfg!(all(target_arch = "x86_64", target_feature = "avx2"))
            && std::env::var("TESSERA_GATHER").as_deref() == Ok("1")
    })
}

/// `t[idx]` for each lane as i32 bits, each index first clamped into `0..t.len()` (all 0 for
/// an empty slice); with `hw` through AVX2's gather instruction ([`hardware_gather`]).
#[inline(always)]
pub(crate) fn gather_u32(t: &[u32], idx: i32x8, hw: bool) -> i32x8 {
    gather_u32_upto(t, idx, last_index(t), hw)
}

/// The largest index [`gather_u32_upto`] may read in `t` (−1 for an empty slice).
#[inline(always)]
pub(crate) fn last_index(t: &[u32]) -> i32 {
    t.len().min(i32::MAX as usize) as i32 - 1
}

/// [`gather_u32`] with the largest index to read, `last`, given by the caller (computed once:
/// [`last_index`]`(t)`, or less to keep reads below it, as [`Packed8`] does to leave its
/// padding unread); indices are clamped into 0..=last. A `last` that is negative or not
/// within `t` reads nothing: all lanes 0.
#[inline(always)]
pub(crate) fn gather_u32_upto(t: &[u32], idx: i32x8, last: i32, hw: bool) -> i32x8 {
    if last < 0 || last as usize >= t.len() {
        return i32x8::splat(0);
    }
    let idx = idx.max(i32x8::splat(0)).min(i32x8::splat(last));
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    if hw {
        use std::arch::x86_64::{__m256i, _mm256_i32gather_epi32};
        let v: __m256i = bytemuck::cast(idx);
        // SAFETY: every lane's index is within 0..=last < t.len() (checked and clamped above),
        // so each of the eight 4-byte reads at t.as_ptr() + 4·index is inside the slice; AVX2
        // is enabled at compile time (the cfg above).
        let g = unsafe { _mm256_i32gather_epi32::<4>(t.as_ptr() as *const i32, v) };
        return bytemuck::cast(g);
    }
    let _ = hw;
    // Eight loads. Each index is clamped again as a scalar (a compare and a move) so that the
    // compiler can see it is within `t` and drop the bounds check: no `unsafe` needed.
    let idx = idx.to_array();
    let t = &t[..=last as usize];
    let last = last as usize;
    i32x8::from(std::array::from_fn::<i32, LANES, _>(|l| {
        t[(idx[l] as u32 as usize).min(last)] as i32
    }))
}

/// Wrap modes the lane kernels take (clamp-to-border needs a colour per texel: scalar).
fn lane_wrap(w: Wrap) -> bool {
    matches!(w, Wrap::Repeat | Wrap::ClampToEdge | Wrap::MirroredRepeat)
}

/// A lane mask (all bits set where true) as booleans.
#[inline(always)]
fn mask_bits(m: f32x8) -> [bool; LANES] {
    m.to_array().map(|x| x.to_bits() != 0)
}

/// Four channels of eight colours.
type Rgba8 = [f32x8; 4];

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
    pub fn sample_channels2<const CH: usize, C: TexelCounter>(
        &self,
        a: &Points8,
        b: &Points8,
        out_a: &mut [F8; 4],
        out_b: &mut [F8; 4],
        count: &mut C,
    ) {
        if self.rp {
            self.sample_channels2_in::<CH, true, C>(a, b, out_a, out_b, count)
        } else {
            self.sample_channels2_in::<CH, false, C>(a, b, out_a, out_b, count)
        }
    }

    /// [`LaneSampler::sample_channels2`] with `RP` = [`LaneSampler::rp`].
    fn sample_channels2_in<const CH: usize, const RP: bool, C: TexelCounter>(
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
                let [ra, rb] = self.anisotropic2::<CH, RP>((a, ua, va), (b, ub, vb));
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

    /// [`LaneSampler::sample_channels`] with `RP` = [`LaneSampler::rp`].
    fn sample_channels_in<const CH: usize, const RP: bool, C: TexelCounter>(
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

    /// Texel indices i and i + 1 along an axis of `n` texels after wrapping (as
    /// `Wrap::apply_pair` for the modes taken here). `i` is any i32 below i32::MAX ([`LaneSampler::to_index`]).
    #[inline(always)]
    fn wrap_pair<const RP: bool>(&self, mode: Wrap, i: i32x8, n: i32x8) -> (i32x8, i32x8) {
        let one = i32x8::splat(1);
        if RP {
            let m = n - one;
            let a = i & m;
            return (a, (a + one) & m);
        }
        match mode {
            Wrap::Repeat if self.p.pow2 => {
                let m = n - one;
                let a = i & m;
                (a, (a + one) & m)
            }
            Wrap::ClampToEdge => {
                let (lo, hi) = (i32x8::splat(0), n - one);
                (i.max(lo).min(hi), (i + one).max(lo).min(hi))
            }
            _ => {
                // Remainders lane by lane (no SIMD integer division).
                let (ia, na) = (i.to_array(), n.to_array());
                let (mut a, mut b) = ([0i32; LANES], [0i32; LANES]);
                for l in 0..LANES {
                    let n = na[l].max(1);
                    if mode == Wrap::Repeat {
                        a[l] = ia[l].rem_euclid(n);
                        b[l] = if a[l] + 1 == n { 0 } else { a[l] + 1 };
                    } else {
                        let mirror = |i: i32| {
                            let m = i.rem_euclid(2 * n);
                            if m < n {
                                m
                            } else {
                                2 * n - 1 - m
                            }
                        };
                        a[l] = mirror(ia[l]);
                        b[l] = mirror(ia[l] + 1);
                    }
                }
                (i32x8::from_array(a), i32x8::from_array(b))
            }
        }
    }

    /// A floor (an integer-valued float) to i32: one truncating conversion. Out of range or
    /// NaN it gives some i32 (i32::MIN on x86), never i32::MAX (the largest float below 2^31
    /// is 2^31 − 128), so the `+ 1` of the wrap arithmetic cannot overflow and every wrap mode
    /// taken here still maps it to a texel of the level. Such lanes are not `ok` anyway (they
    /// lie beyond ±2^30 or are NaN): only the index's validity matters.
    #[inline(always)]
    fn to_index(f: f32x8) -> i32x8 {
        f.fast_trunc_int()
    }

    #[inline(always)]
    fn gather(&self, idx: i32x8) -> i32x8 {
        gather_u32_upto(&self.p.texels, idx, self.p.last, self.hw_gather)
    }

    /// Channel c (0 red … 3 alpha) of eight packed texels, converted as [`Texture::texel`]
    /// converts one.
    #[inline(always)]
    fn channel(t: i32x8, c: u32) -> f32x8 {
        Self::stored(t, c) * f32x8::splat(INV_255)
    }

    /// Channel c of eight packed texels as stored, 0…255 ([`Texture::texel_stored`]).
    #[inline(always)]
    fn stored(t: i32x8, c: u32) -> f32x8 {
        f32x8::from_i32x8((t >> (8 * c)) & i32x8::splat(0xff))
    }

    /// §11.1 nearest texel of level 0 ([`Sampler::nearest`]).
    fn nearest<const CH: usize, const RP: bool>(&self, u: f32x8, v: f32x8) -> (Rgba8, f32x8) {
        let p = self.p;
        let b = p.base();
        let (x, y) = (u * f32x8::splat(b.wf), v * f32x8::splat(b.hf));
        let lim = f32x8::splat(LIMIT);
        let ok = x.abs().simd_lt(lim) & y.abs().simd_lt(lim);
        let (w, h) = (i32x8::splat(b.w), i32x8::splat(b.h));
        let i = self
            .wrap_pair::<RP>(self.s.wrap_u, Self::to_index(x.floor()), w)
            .0;
        let j = self
            .wrap_pair::<RP>(self.s.wrap_v, Self::to_index(y.floor()), h)
            .0;
        let t = self.gather(j * w + i);
        (each_channel::<CH>(|c| Self::channel(t, c)), ok)
    }

    /// §11.3.2 bilinear reconstruction in the given level of each lane
    /// ([`Sampler::bilinear`]).
    #[inline(always)]
    fn bilinear<const CH: usize, const RP: bool>(
        &self,
        lvl: &LevelParams,
        u: f32x8,
        v: f32x8,
    ) -> (Rgba8, f32x8) {
        let f = self.bilinear_fetch::<RP>(lvl, u, v, f32x8::splat(INV_255));
        (Self::bilinear_sum::<CH>(&f), f.ok)
    }

    /// The first half of a bilinear lookup ([`Sampler::bilinear_weighted`]): the four texels
    /// of each lane, read, and their weights, each times `k` (the stored scale times the
    /// level's weight).
    #[inline(always)]
    fn bilinear_fetch<const RP: bool>(
        &self,
        lvl: &LevelParams,
        u: f32x8,
        v: f32x8,
        k: f32x8,
    ) -> Fetched {
        let LevelParams { wf, hf, w, h, off } = *lvl;
        let half = f32x8::splat(0.5);
        let one = f32x8::splat(1.0);
        let up = madd8(u, wf, -half);
        let vp = madd8(v, hf, -half);
        let lim = f32x8::splat(LIMIT);
        let ok = up.abs().simd_lt(lim) & vp.abs().simd_lt(lim);
        let (fu, fv) = (up.floor(), vp.floor());
        let (bu, bv) = (up - fu, vp - fv);
        let (au, av) = (one - bu, one - bv);
        let (u0, u1) = self.wrap_pair::<RP>(self.s.wrap_u, Self::to_index(fu), w);
        let (v0, v1) = self.wrap_pair::<RP>(self.s.wrap_v, Self::to_index(fv), h);
        let (r0, r1) = (off + v0 * w, off + v1 * w);
        let t = match self.row_window(r0, r1, u0, u1) {
            Some(t) => t,
            None => [
                self.gather(r0 + u0),
                self.gather(r1 + u0),
                self.gather(r0 + u1),
                self.gather(r1 + u1),
            ],
        };
        Fetched {
            t,
            wt: {
                let (auk, buk) = (au * k, bu * k);
                [auk * av, auk * bv, buk * av, buk * bv]
            },
            ok,
        }
    }

    /// The second half of a bilinear lookup: each channel's weighted sum of the stored
    /// values, in the scalar sum's order: (u0,v0), (u0,v1), (u1,v0), (u1,v1).
    #[inline(always)]
    fn bilinear_sum<const CH: usize>(f: &Fetched) -> Rgba8 {
        let (t, wt) = (&f.t, &f.wt);
        each_channel::<CH>(|c| {
            let s = Self::stored(t[0], c) * wt[0];
            let s = madd8(Self::stored(t[1], c), wt[1], s);
            let s = madd8(Self::stored(t[2], c), wt[2], s);
            madd8(Self::stored(t[3], c), wt[3], s)
        })
    }

    /// The four texel sets of a bilinear lookup, (r0+u0), (r1+u0), (r0+u1), (r1+u1), when
    /// every lane reads the same two rows (first texels `r0`, `r1`) and all the columns lie
    /// within 16 consecutive texels: then each row is read with one or two vector loads and
    /// each set picked from them by permutation, instead of 32 separate reads. On a surface
    /// seen without roll the eight samples of a run along a screen row usually share their
    /// texture rows (9 in 10 lookups of the grazing plane's trilinear frame). None otherwise.
    #[inline(always)]
    fn row_window(&self, r0: i32x8, r1: i32x8, u0: i32x8, u1: i32x8) -> Option<[i32x8; 4]> {
        let (a0, a1) = (r0.to_array()[0], r1.to_array()[0]);
        if !(r0.simd_eq(i32x8::splat(a0)) & r1.simd_eq(i32x8::splat(a1))).all() {
            return None;
        }
        // The window's first column: the smaller of the first and the last lane's. A run's
        // columns rise or fall from one end to the other (a texture coordinate along a screen
        // row is monotonic within a triangle), so that is the smallest; where it is not, some
        // offset is negative and the check below sends the lookup to the general path. Two
        // broadcasts and a minimum, against a seven-step reduction on the loads' path.
        let mv = permute(u0, i32x8::splat(0)).min(permute(u0, i32x8::splat(LANES as i32 - 1)));
        let m = mv.to_array()[0];
        let (i0, i1) = (u0 - mv, u1 - mv);
        let span = i0 | i1; // within 0..16 in every lane (a negative offset has high bits)
        if !(span & i32x8::splat(!15)).simd_eq(i32x8::splat(0)).all() {
            return None;
        }
        // Every lane's row start and column are wrapped indices of its level, so a window
        // starts at a texel of the array and its 16 texels lie within the array's padding:
        // the `min` changes nothing and lets the compiler drop the bounds checks.
        let t = &self.p.texels;
        let max_start = t.len().checked_sub(2 * LANES)?;
        let start = |a: i32| (a.wrapping_add(m) as u32 as usize).min(max_start);
        let (s0, s1) = (start(a0), start(a1));
        debug_assert!(a0
            .checked_add(m)
            .is_some_and(|s| s >= 0 && s as usize <= max_start));
        debug_assert!(a1
            .checked_add(m)
            .is_some_and(|s| s >= 0 && s as usize <= max_start));
        let load = |s: usize| -> i32x8 {
            let w: [u32; LANES] = t[s..s + LANES].try_into().unwrap_or([0; LANES]);
            bytemuck::cast(w)
        };
        let (lo0, lo1) = (load(s0), load(s1));
        if (span & i32x8::splat(8)).simd_eq(i32x8::splat(0)).all() {
            // All within eight texels: one load a row (the offsets are within 0..8 already).
            let p8 = |r: i32x8, i: i32x8| r.shuffle(i.cast_unsigned());
            return Some([p8(lo0, i0), p8(lo1, i0), p8(lo0, i1), p8(lo1, i1)]);
        }
        let (hi0, hi1) = (load(s0 + LANES), load(s1 + LANES));
        let pick = |lo: i32x8, hi: i32x8, i: i32x8| {
            let upper = (i & i32x8::splat(8)).simd_ne(i32x8::splat(0));
            upper.select(permute(hi, i), permute(lo, i))
        };
        Some([
            pick(lo0, hi0, i0),
            pick(lo1, hi1, i0),
            pick(lo0, hi0, i1),
            pick(lo1, hi1, i1),
        ])
    }

    /// The sides and first texel of the level each lane reads.
    #[inline(always)]
    fn level_params(&self, lvl: Levels) -> LevelParams {
        let p = self.p;
        match lvl {
            Levels::One(k) => {
                let li = &p.level[k];
                LevelParams {
                    wf: f32x8::splat(li.wf),
                    hf: f32x8::splat(li.hf),
                    w: i32x8::splat(li.w),
                    h: i32x8::splat(li.h),
                    off: i32x8::splat(li.off),
                }
            }
            Levels::Each(ks) => {
                let last = p.level.len() - 1;
                let (mut wf, mut hf) = ([0f32; LANES], [0f32; LANES]);
                let (mut w, mut h, mut off) = ([0i32; LANES], [0i32; LANES], [0i32; LANES]);
                for l in 0..LANES {
                    let li = &p.level[(ks[l] as usize).min(last)];
                    (wf[l], hf[l]) = (li.wf, li.hf);
                    (w[l], h[l], off[l]) = (li.w, li.h, li.off);
                }
                LevelParams {
                    wf: f32x8::from_array(wf),
                    hf: f32x8::from_array(hf),
                    w: i32x8::from_array(w),
                    h: i32x8::from_array(h),
                    off: i32x8::from_array(off),
                }
            }
        }
    }

    /// [`Sampler::clamp_lod`] lane by lane.
    #[inline(always)]
    fn clamp_lod(&self, k: f32x8) -> f32x8 {
        let s = &self.s;
        k.is_nan().select(
            f32x8::splat(s.min_lod.max(0.0)),
            k.clamp(f32x8::splat(s.min_lod), f32x8::splat(s.max_lod)),
        )
    }

    /// The footprint's derivatives in texels of level 0: (∂u/∂x·W, ∂v/∂x·H, ∂u/∂y·W, ∂v/∂y·H),
    /// as `fp.dx * size` and `fp.dy * size` in the scalar filters.
    #[inline(always)]
    fn in_texels(&self, d: &[f32x8; 4]) -> [f32x8; 4] {
        let b = self.p.base();
        let (wf, hf) = (f32x8::splat(b.wf), f32x8::splat(b.hf));
        [d[0] * wf, d[1] * hf, d[2] * wf, d[3] * hf]
    }

    /// The level of detail of each lane ([`Sampler::lod`]), and a mask of the lanes whose
    /// footprint is finite (the others go to the scalar sampler).
    fn lod(&self, pts: &Points8) -> (f32x8, f32x8) {
        let d = footprint_lanes(pts);
        let finite = d[0].is_finite() & d[1].is_finite() & d[2].is_finite() & d[3].is_finite();
        let [xx, xy, yx, yy] = self.in_texels(&d);
        let arg = match self.s.lod_metric {
            LodMetric::ColumnNorm => (xx * xx + xy * xy).max(yx * yx + yy * yy),
            LodMetric::ComponentMax => xx.abs().max(xy.abs()).max(yx.abs().max(yy.abs())),
        };
        let log2 = log2_lanes(arg);
        let log2_d = match self.s.lod_metric {
            LodMetric::ColumnNorm => f32x8::splat(0.5) * log2,
            LodMetric::ComponentMax => log2,
        };
        (
            self.clamp_lod(log2_d + f32x8::splat(self.s.lod_bias)),
            finite,
        )
    }

    /// The two levels §11.3.4's trilinear filter reads at level of detail `k`
    /// ([`Sampler::trilinear`]) and their blend: both levels are always read and blended,
    /// which gives the scalar's value exactly where it reads one (weight 0 on a finite colour
    /// adds nothing).
    #[inline(always)]
    fn trilinear_levels(&self, k: f32x8) -> TrilinearLevels {
        let last = self.p.level.len() - 1;
        let lastf = f32x8::splat(last as f32);
        let zero = f32x8::splat(0.0);
        let low = k.simd_le(zero);
        let high = k.simd_ge(lastf);
        let one_level = low | high;
        let k0 = k.floor();
        let b = one_level.select(zero, k - k0);
        let l0 = low.select(zero, high.select(lastf, k0)).trunc_int();
        let l1 = one_level.select(l0, l0 + i32x8::splat(1));
        let four = i32x8::splat(4);
        let texels = (one_level | b.simd_eq(zero))
            .to_bits()
            .cast_signed()
            .select(four, four + four);
        let levels = |l: i32x8| {
            let first = l.to_array()[0];
            if l.simd_eq(i32x8::splat(first)).all() {
                Levels::One((first as usize).min(last))
            } else {
                Levels::Each(l.to_array().map(|x| x as u32))
            }
        };
        let scale = f32x8::splat(INV_255);
        TrilinearLevels {
            fine: self.level_params(levels(l0)),
            coarse: self.level_params(levels(l1)),
            k_fine: scale * (f32x8::splat(1.0) - b),
            k_coarse: scale * b,
            texels,
            read_coarse: !b.simd_eq(zero).all(),
        }
    }

    /// Trilinear at the levels chosen: the colours and the `ok` mask.
    #[inline(always)]
    fn trilinear_at<const CH: usize, const RP: bool>(
        &self,
        t: &TrilinearLevels,
        u: f32x8,
        v: f32x8,
    ) -> (Rgba8, f32x8) {
        let f = self.trilinear_fetch::<RP>(t, u, v);
        Self::trilinear_sum::<CH>(t, &f)
    }

    /// The texels and weights of a trilinear lookup at the levels chosen: the coarser level's
    /// only when some lane reads it.
    #[inline(always)]
    fn trilinear_fetch<const RP: bool>(
        &self,
        t: &TrilinearLevels,
        u: f32x8,
        v: f32x8,
    ) -> [Fetched; 2] {
        let fine = self.bilinear_fetch::<RP>(&t.fine, u, v, t.k_fine);
        let coarse = if t.read_coarse {
            self.bilinear_fetch::<RP>(&t.coarse, u, v, t.k_coarse)
        } else {
            fine
        };
        [fine, coarse]
    }

    /// The colours and `ok` mask of a trilinear lookup from its texels and weights.
    #[inline(always)]
    fn trilinear_sum<const CH: usize>(t: &TrilinearLevels, f: &[Fetched; 2]) -> (Rgba8, f32x8) {
        let c0 = Self::bilinear_sum::<CH>(&f[0]);
        if !t.read_coarse {
            // No lane reads the coarser level: its share would be 0 (weights times b = 0,
            // texels finite) and c0 + 0 = c0 exactly (c0 ≥ +0); a lane the finer level takes
            // the coarser one takes.
            return (c0, f[0].ok);
        }
        // Where a lane reads one level (b = 0) the coarser share is +0 and the sum c0, as
        // the scalar filter returns it.
        let c1 = Self::bilinear_sum::<CH>(&f[1]);
        let rgba = each_channel::<CH>(|c| c0[c as usize] + c1[c as usize]);
        (rgba, f[0].ok & f[1].ok)
    }

    /// §11.3.4 trilinear at level of detail `k`: the colours, the `ok` mask and the texels
    /// read per lane.
    #[inline(always)]
    fn trilinear<const CH: usize, const RP: bool>(
        &self,
        k: f32x8,
        u: f32x8,
        v: f32x8,
    ) -> (Rgba8, f32x8, i32x8) {
        let t = self.trilinear_levels(k);
        let (c, ok) = self.trilinear_at::<CH, RP>(&t, u, v);
        (c, ok, t.texels)
    }

    /// §11.3.5 anisotropic filtering ([`Sampler::anisotropic`]): each lane's probes along its
    /// major axis; lanes with fewer probes than the most add nothing for the rest.
    #[inline(always)]
    fn anisotropic<const CH: usize, const RP: bool>(
        &self,
        pts: &Points8,
        u: f32x8,
        v: f32x8,
    ) -> (Rgba8, f32x8, i32x8) {
        let plan = self.aniso_plan(pts, u, v);
        Self::aniso_finish::<CH>(&plan, self.plan_probes::<CH, RP>(&plan))
    }

    /// The sum of a plan's probes: without per-probe checks where the plan is in range.
    #[inline(always)]
    fn plan_probes<const CH: usize, const RP: bool>(&self, plan: &AnisoPlan) -> (Rgba8, f32x8) {
        if plan.in_range {
            self.probe_sum::<CH, RP, false>(&plan.levels, &plan.line)
        } else {
            self.probe_sum::<CH, RP, true>(&plan.levels, &plan.line)
        }
    }

    /// [`LaneSampler::anisotropic`] of two sets of eight points, their probes side by side
    /// (two independent chains of dependent steps in flight instead of one).
    #[inline(always)]
    fn anisotropic2<const CH: usize, const RP: bool>(
        &self,
        (a, ua, va): (&Points8, f32x8, f32x8),
        (b, ub, vb): (&Points8, f32x8, f32x8),
    ) -> [(Rgba8, f32x8, i32x8); 2] {
        let (pa, pb) = (self.aniso_plan(a, ua, va), self.aniso_plan(b, ub, vb));
        let (sa, sb) = if pa.in_range && pb.in_range {
            self.probe_sum2::<CH, RP>((&pa.levels, &pa.line), (&pb.levels, &pb.line))
        } else {
            (
                self.plan_probes::<CH, RP>(&pa),
                self.plan_probes::<CH, RP>(&pb),
            )
        };
        [
            Self::aniso_finish::<CH>(&pa, sa),
            Self::aniso_finish::<CH>(&pb, sb),
        ]
    }

    /// Everything anisotropic filtering decides before its probes: their number, axis and
    /// level per lane.
    #[inline(always)]
    fn aniso_plan(&self, pts: &Points8, u: f32x8, v: f32x8) -> AnisoPlan {
        let d = footprint_lanes(pts);
        let finite = d[0].is_finite() & d[1].is_finite() & d[2].is_finite() & d[3].is_finite();
        let [xx, xy, yx, yy] = self.in_texels(&d);
        let px = (xx * xx + xy * xy).sqrt();
        let py = (yx * yx + yy * yy).sqrt();
        let ok = finite & px.is_finite() & py.is_finite();
        let x_major = px.simd_ge(py);
        let major = x_major.select(px, py);
        let minor = x_major.select(py, px);
        let max_n = f32x8::splat(self.s.max_aniso.max(1.0));
        let one = f32x8::splat(1.0);
        let zero = f32x8::splat(0.0);
        let nl = minor
            .simd_gt(zero)
            .select((major / minor).ceil().clamp(one, max_n), max_n);
        let iso = !nl.is_finite() | nl.simd_le(one);
        let n = iso.select(one, nl);
        let probes = n.trunc_int();
        let aniso_k = self.clamp_lod(log2_lanes(major / nl) + f32x8::splat(self.s.lod_bias));
        // The isotropic level of detail only where some lane is isotropic (on a plane seen at
        // a slant, none is).
        let k = if iso.any() {
            iso.select(self.lod(pts).0, aniso_k)
        } else {
            aniso_k
        };
        let ax = iso.select(zero, x_major.select(d[0], d[2]));
        let ay = iso.select(zero, x_major.select(d[1], d[3]));
        let most = probes.reduce_max().max(1);
        // Every probe of a lane reads the same two levels: chosen once.
        let levels = self.trilinear_levels(k);
        // A lane's probes lie within half its axis of (u, v): when that keeps every lane's
        // level-0 texel coordinates (the largest) well inside ±2^30, no probe can leave the
        // range the kernels take, and the loop need not check each one.
        let lim = f32x8::splat(LIMIT * 0.25);
        let b0 = self.p.base();
        let (wf0, hf0) = (f32x8::splat(b0.wf), f32x8::splat(b0.hf));
        let in_range = (((u.abs() + ax.abs()) * wf0).simd_lt(lim)
            & ((v.abs() + ay.abs()) * hf0).simd_lt(lim))
        .all();
        AnisoPlan {
            levels,
            line: ProbeLine {
                u,
                v,
                ax,
                ay,
                n,
                probes,
                most,
            },
            ok,
            in_range,
        }
    }

    /// The mean of the probes, the `ok` mask and the texels read.
    #[inline(always)]
    fn aniso_finish<const CH: usize>(
        plan: &AnisoPlan,
        (acc, probes_ok): (Rgba8, f32x8),
    ) -> (Rgba8, f32x8, i32x8) {
        let n = plan.line.n;
        (
            each_channel::<CH>(|c| acc[c as usize] / n),
            plan.ok & probes_ok,
            // Each lane reads the same texels in each of its probes.
            plan.line.probes * plan.levels.texels,
        )
    }

    /// [`LaneSampler::probe_sum`] (without checks) of two sets of lanes, the two lookups of
    /// each probe index side by side: each one's reads, then each one's sums.
    #[inline(always)]
    fn probe_sum2<const CH: usize, const RP: bool>(
        &self,
        (la, pa): (&TrilinearLevels, &ProbeLine),
        (lb, pb): (&TrilinearLevels, &ProbeLine),
    ) -> ((Rgba8, f32x8), (Rgba8, f32x8)) {
        let zero = f32x8::splat(0.0);
        let all = f32x8::from_bits(i32x8::splat(-1).cast_unsigned());
        let (mut acc_a, mut acc_b) = ([zero; 4], [zero; 4]);
        let (mut cur_a, mut cur_b) = (pa.at(0), pb.at(0));
        let add = |acc: &mut Rgba8, p: &ProbeLine, i: i32, c: Rgba8| {
            let on = f32x8::from_bits(i32x8::splat(i).simd_lt(p.probes).cast_unsigned());
            for ch in 0..CH {
                acc[ch] += on.select(c[ch], zero);
            }
        };
        let both = pa.most.min(pb.most);
        for i in 0..both {
            let (next_a, next_b) = (pa.at(i + 1), pb.at(i + 1));
            let fa = self.trilinear_fetch::<RP>(la, cur_a.0, cur_a.1);
            let fb = self.trilinear_fetch::<RP>(lb, cur_b.0, cur_b.1);
            let (ca, _) = Self::trilinear_sum::<CH>(la, &fa);
            let (cb, _) = Self::trilinear_sum::<CH>(lb, &fb);
            add(&mut acc_a, pa, i, ca);
            add(&mut acc_b, pb, i, cb);
            (cur_a, cur_b) = (next_a, next_b);
        }
        // The rest of the one with more probes. (Written out rather than through
        // `probe_sum` from probe `both`: that restarts the position pipeline and was 2–4%
        // slower in alternating runs.)
        let (l, p, acc, mut cur) = if pa.most > both {
            (la, pa, &mut acc_a, cur_a)
        } else {
            (lb, pb, &mut acc_b, cur_b)
        };
        for i in both..p.most {
            let next = p.at(i + 1);
            let (c, _) = self.trilinear_at::<CH, RP>(l, cur.0, cur.1);
            add(acc, p, i, c);
            cur = next;
        }
        ((acc_a, all), (acc_b, all))
    }

    /// The sum of each lane's trilinear probes along its line (in order, probe 0 first), and
    /// with `CHECK` the mask of the lanes whose every probe the kernels took (all set without).
    ///
    /// Each pass computes the next probe's position before it reads the current probe, so
    /// that the position's division and multiply-adds are not at the head of the chain of
    /// dependent steps every probe is (position, indices, row window, loads, sums). The
    /// values are the same: only independent work moved.
    #[inline(always)]
    fn probe_sum<const CH: usize, const RP: bool, const CHECK: bool>(
        &self,
        levels: &TrilinearLevels,
        p: &ProbeLine,
    ) -> (Rgba8, f32x8) {
        let zero = f32x8::splat(0.0);
        let mut acc = [zero; 4];
        let mut ok = f32x8::from_bits(i32x8::splat(-1).cast_unsigned());
        let mut cur = p.at(0);
        for i in 0..p.most {
            // One position past the last probe is computed and not read.
            let next = p.at(i + 1);
            let (c, probe_ok) = self.trilinear_at::<CH, RP>(levels, cur.0, cur.1);
            let on = f32x8::from_bits(i32x8::splat(i).simd_lt(p.probes).cast_unsigned());
            if CHECK {
                ok &= !on | probe_ok;
            }
            for ch in 0..CH {
                acc[ch] += on.select(c[ch], zero);
            }
            cur = next;
        }
        (acc, ok)
    }
}

/// A bilinear lookup's texels (the four sets, as [`LaneSampler::row_window`] returns them),
/// their weights and the `ok` mask.
#[derive(Clone, Copy)]
struct Fetched {
    t: [i32x8; 4],
    wt: [f32x8; 4],
    ok: f32x8,
}

impl ProbeLine {
    /// Each lane's probe i: (u, v) + ((i + ½)/n − ½)·(ax, ay).
    #[inline(always)]
    fn at(&self, i: i32) -> (f32x8, f32x8) {
        let half = f32x8::splat(0.5);
        let t = (f32x8::splat(i as f32) + half) / self.n - half;
        (self.u + self.ax * t, self.v + self.ay * t)
    }
}

/// What [`LaneSampler::aniso_plan`] decides for eight lanes.
struct AnisoPlan {
    levels: TrilinearLevels,
    line: ProbeLine,
    /// The lanes whose footprint the kernels take (the probes may still fail).
    ok: f32x8,
    /// No probe can leave the kernels' range.
    in_range: bool,
}

/// The probes of eight anisotropic lookups: lane l's probe i at (u, v) + ((i + ½)/n − ½)·(ax,
/// ay) for i < probes (n as a float), `most` the largest count.
struct ProbeLine {
    u: f32x8,
    v: f32x8,
    ax: f32x8,
    ay: f32x8,
    n: f32x8,
    probes: i32x8,
    most: i32,
}

/// The four channels, each computed by `f(c)` (alpha only when `CH` is 4, else 0) (written out: `[T; N]::map` over SIMD values
/// compiles to copies through memory here).
#[inline(always)]
fn each_channel<const CH: usize>(f: impl Fn(u32) -> f32x8) -> Rgba8 {
    let alpha = if CH > 3 { f(3) } else { f32x8::splat(0.0) };
    [f(0), f(1), f(2), alpha]
}

/// The footprint's four partial derivatives as lanes: ∂u/∂x, ∂v/∂x, ∂u/∂y, ∂v/∂y.
#[inline(always)]
fn footprint_lanes(pts: &Points8) -> [f32x8; 4] {
    [
        f32x8::from_array(pts.dudx),
        f32x8::from_array(pts.dvdx),
        f32x8::from_array(pts.dudy),
        f32x8::from_array(pts.dvdy),
    ]
}

/// [`fast_log2`] of each lane, the same arithmetic side by side; lanes that are zero,
/// subnormal, negative or not finite take `fast_log2` itself.
#[inline(always)]
fn log2_lanes(input: f32x8) -> f32x8 {
    let bits = input.to_bits().cast_signed();
    let e: i32x8 = (bits >> 23u32) & i32x8::splat(0xff);
    let special =
        e.simd_eq(i32x8::splat(0)) | e.simd_eq(i32x8::splat(0xff)) | bits.simd_lt(i32x8::splat(0));
    let mant = bits & i32x8::splat(0x007f_ffff);
    let big = mant.simd_ge(i32x8::splat(SQRT2_MANTISSA as i32));
    let m = f32x8::from_bits(
        (mant | big.select(i32x8::splat(0x3f00_0000), i32x8::splat(0x3f80_0000))).cast_unsigned(),
    );
    let e = e - big.select(i32x8::splat(126), i32x8::splat(127));
    let x = m - f32x8::splat(1.0);
    let p = log2_poly_with(x, f32x8::splat);
    let mut out = (f32x8::from_i32x8(e) + x * p).to_array();
    if special.any() {
        let (xs, sp) = (input.to_array(), special.to_array());
        for l in 0..LANES {
            if sp[l] != 0 {
                out[l] = fast_log2(xs[l]);
            }
        }
    }
    f32x8::from_array(out)
}

/// a·b + c in each lane, fused where [`FUSED`] (as [`crate::math::madd4`] in the scalar filters).
#[inline(always)]
fn madd8(a: f32x8, b: f32x8, c: f32x8) -> f32x8 {
    if FUSED {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// Lane l of the result is `r[idx[l] mod 8]` (AVX2's `vpermd`).
#[inline(always)]
fn permute(r: i32x8, idx: i32x8) -> i32x8 {
    r.shuffle((idx & i32x8::splat(7)).cast_unsigned())
}

/// A level per lane, as the bilinear kernel reads it.
#[derive(Clone, Copy)]
struct LevelParams {
    wf: f32x8,
    hf: f32x8,
    w: i32x8,
    h: i32x8,
    off: i32x8,
}

/// The two levels of a trilinear lookup per lane, the coarser one's weight b and the texels
/// the scalar filter reads (4 where it reads one level, else 8).
struct TrilinearLevels {
    fine: LevelParams,
    coarse: LevelParams,
    /// The stored scale times each level's weight, 1 − b and b (b the coarser level's).
    k_fine: f32x8,
    k_coarse: f32x8,
    texels: i32x8,
    /// Some lane's `b` is not 0 (else the coarser level is not read).
    read_coarse: bool,
}

/// Which mipmap level each lane reads: one for all (the common case, no per-lane lookups)
/// or one each.
#[derive(Clone, Copy)]
enum Levels {
    One(usize),
    Each([u32; LANES]),
}

/// The lanes' colour as a [`Vec4`].
#[inline(always)]
pub fn lane(out: &[F8; 4], l: usize) -> Vec4 {
    Vec4::new(out[0][l], out[1][l], out[2][l], out[3][l])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::{DownsampleFilter, Layout};

    /// A deterministic pseudo-random 8-bit texture.
    fn noise_texture(w: u32, h: u32, seed: u32) -> Texture {
        let mut x = seed.wrapping_mul(2654435761).wrapping_add(1);
        let texels = (0..w * h)
            .map(|_| {
                let mut c = [0f32; 4];
                for v in &mut c {
                    x ^= x << 13;
                    x ^= x >> 17;
                    x ^= x << 5;
                    *v = (x % 256) as f32 / 255.0;
                }
                Vec4::from_array(c)
            })
            .collect();
        Texture::new(w, h, texels)
    }

    struct Rng(u64);
    impl Rng {
        fn f(&mut self) -> f32 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.0 >> 40) as f32) / (1u64 << 24) as f32
        }
        /// Roughly log-uniform magnitudes from 1e-5 to 10, either sign, with some zeros.
        fn deriv(&mut self) -> f32 {
            let r = self.f();
            if r < 0.05 {
                return 0.0;
            }
            let m = 10f32.powf(-5.0 + 6.0 * self.f());
            if self.f() < 0.5 {
                -m
            } else {
                m
            }
        }
    }

    #[test]
    fn lanes_match_the_scalar_sampler_bit_for_bit() {
        let wraps = [Wrap::Repeat, Wrap::ClampToEdge, Wrap::MirroredRepeat];
        let filters = [
            Filter::Nearest,
            Filter::Bilinear,
            Filter::Trilinear,
            Filter::Anisotropic,
        ];
        let mut rng = Rng(7);
        // Power-of-two, odd and non-square sizes (the repeat by mask and by remainder).
        for (w, h) in [(64, 64), (37, 20), (1, 16)] {
            let mip = MipMap::new(
                noise_texture(w, h, w * 31 + h),
                DownsampleFilter::Box,
                (Wrap::Repeat, Wrap::Repeat),
            )
            .compact8_if_exact();
            assert!(mip.packed8().is_some());
            for filter in filters {
                for (wu, wv) in [
                    (wraps[0], wraps[0]),
                    (wraps[1], wraps[2]),
                    (wraps[2], wraps[0]),
                ] {
                    for metric in [LodMetric::ColumnNorm, LodMetric::ComponentMax] {
                        let s = Sampler {
                            filter,
                            wrap_u: wu,
                            wrap_v: wv,
                            lod_metric: metric,
                            lod_bias: if rng.f() < 0.5 { 0.0 } else { 0.3 },
                            max_aniso: if rng.f() < 0.5 { 16.0 } else { 4.5 },
                            ..Default::default()
                        };
                        let base = LaneSampler::new(s, &mip).unwrap();
                        assert_eq!(
                            base.rp,
                            w.is_power_of_two()
                                && h.is_power_of_two()
                                && (wu, wv) == (Wrap::Repeat, Wrap::Repeat)
                        );
                        for it in 0..40 {
                            // Texels read by the gather instruction and by scalar loads;
                            // repeat on power-of-two sides by the kernels compiled for it and
                            // by the general ones.
                            let lanes = LaneSampler {
                                hw_gather: it % 2 == 0,
                                rp: base.rp && it % 4 < 2,
                                ..base
                            };
                            let mut pts = Points8::default();
                            for l in 0..LANES {
                                pts.u[l] = (rng.f() - 0.5) * 6.0;
                                pts.v[l] = (rng.f() - 0.5) * 6.0;
                                pts.dudx[l] = rng.deriv();
                                pts.dvdx[l] = rng.deriv();
                                pts.dudy[l] = rng.deriv();
                                pts.dvdy[l] = rng.deriv();
                            }
                            // Half the time a run of neighbouring samples, as a screen row
                            // gives: one footprint and v, u a small step apart (the texels are
                            // then read through row windows).
                            if rng.f() < 0.5 {
                                let du = (rng.f() - 0.5) * 3.0 / w as f32;
                                for l in 1..LANES {
                                    pts.u[l] = pts.u[0] + l as f32 * du;
                                    pts.v[l] = pts.v[0];
                                    pts.dudx[l] = pts.dudx[0];
                                    pts.dvdx[l] = pts.dvdx[0];
                                    pts.dudy[l] = pts.dudy[0];
                                    pts.dvdy[l] = pts.dvdy[0];
                                }
                            }
                            // Some lanes outside what the kernels take: huge and NaN.
                            if rng.f() < 0.2 {
                                pts.u[3] = 3e9;
                                pts.v[5] = f32::NAN;
                                pts.dudx[6] = f32::INFINITY;
                            }
                            let n = 1 + (rng.f() * LANES as f32) as usize % LANES;
                            let mut out = [[0f32; LANES]; 4];
                            let mut counted = 0u64;
                            lanes.sample(&pts, n, &mut out, &mut counted);
                            // Red, green and blue alone: the same values.
                            let mut rgb = [[0f32; LANES]; 4];
                            lanes.sample_channels::<3, _>(&pts, n, &mut rgb, &mut 0u64);
                            assert_eq!(
                                rgb[..3]
                                    .iter()
                                    .map(|c| c[..n].iter().map(|x| x.to_bits()).collect::<Vec<_>>())
                                    .collect::<Vec<_>>(),
                                out[..3]
                                    .iter()
                                    .map(|c| c[..n].iter().map(|x| x.to_bits()).collect::<Vec<_>>())
                                    .collect::<Vec<_>>(),
                                "{filter:?} rgb only"
                            );
                            let mut expected_count = 0u64;
                            for l in 0..n {
                                let want = s.sample_counted(
                                    &mip,
                                    pts.uv(l),
                                    &pts.footprint(l),
                                    &mut expected_count,
                                );
                                let got = lane(&out, l);
                                assert_eq!(
                                    got.to_array().map(f32::to_bits),
                                    want.to_array().map(f32::to_bits),
                                    "{filter:?} {wu:?}/{wv:?} {metric:?} {w}×{h} lane {l}: \
                                     uv {:?} fp {:?}: {got} vs {want}",
                                    pts.uv(l),
                                    pts.footprint(l)
                                );
                            }
                            assert_eq!(counted, expected_count, "{filter:?} texel count");
                            // Two full sets side by side: each set's values and the sum of the
                            // counts, as one set at a time gives them.
                            let mut other = pts;
                            other.u.reverse();
                            other.dvdy.reverse();
                            let (mut oa, mut ob) = ([[0f32; LANES]; 4], [[0f32; LANES]; 4]);
                            let mut c2 = 0u64;
                            lanes.sample_channels2::<3, _>(&pts, &other, &mut oa, &mut ob, &mut c2);
                            let (mut ea, mut eb) = ([[0f32; LANES]; 4], [[0f32; LANES]; 4]);
                            let mut c1 = 0u64;
                            lanes.sample_channels::<3, _>(&pts, LANES, &mut ea, &mut c1);
                            lanes.sample_channels::<3, _>(&other, LANES, &mut eb, &mut c1);
                            let bits =
                                |o: &[F8; 4]| [o[0], o[1], o[2]].map(|c| c.map(f32::to_bits));
                            assert_eq!(bits(&oa), bits(&ea), "{filter:?} pair, first");
                            assert_eq!(bits(&ob), bits(&eb), "{filter:?} pair, second");
                            assert_eq!(c2, c1, "{filter:?} pair texel count");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn only_8bit_row_major_textures_with_lane_filters_are_taken() {
        let t = noise_texture(8, 8, 1);
        let box_ = DownsampleFilter::Box;
        let rr = (Wrap::Repeat, Wrap::Repeat);
        let float = MipMap::new(Texture::new(2, 2, vec![Vec4::splat(0.1234); 4]), box_, rr);
        let s = Sampler::new(Filter::Trilinear, Wrap::Repeat);
        assert!(LaneSampler::new(s, &float).is_none(), "float texels");
        let tiled = MipMap::new(t.clone(), box_, rr)
            .compact8_if_exact()
            .with_layout(Layout::Tiled);
        assert!(LaneSampler::new(s, &tiled).is_none(), "tiled layout");
        let m8 = MipMap::new(t, box_, rr).compact8_if_exact();
        assert!(LaneSampler::new(s, &m8).is_some());
        let border = Sampler::new(Filter::Trilinear, Wrap::ClampToBorder);
        assert!(LaneSampler::new(border, &m8).is_none(), "border colour");
        let ewa = Sampler::new(Filter::Ewa, Wrap::Repeat);
        assert!(LaneSampler::new(ewa, &m8).is_none(), "EWA");
    }
}
