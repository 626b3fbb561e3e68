//! Level of detail and trilinear filtering in lanes (§11.3.4): the footprint's size, k = log₂ D
//! with the sampler's bias and clamps, the two levels and their weights — [`Sampler`]'s
//! trilinear filter lane by lane.

use super::*;

impl<'a> LaneSampler<'a> {
    /// The sides and first texel of the level each lane reads.
    #[inline(always)]
    pub(super) fn level_params(&self, lvl: Levels) -> LevelParams {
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
    pub(super) fn clamp_lod(&self, k: f32x8) -> f32x8 {
        filter_math::clamp_lod(k, self.s.min_lod, self.s.max_lod)
    }

    /// The footprint's derivatives in texels of level 0: (∂u/∂x·W, ∂v/∂x·H, ∂u/∂y·W, ∂v/∂y·H),
    /// as `fp.dx * size` and `fp.dy * size` in the scalar filters.
    #[inline(always)]
    pub(super) fn in_texels(&self, d: &[f32x8; 4]) -> [f32x8; 4] {
        let b = self.p.base();
        let (wf, hf) = (f32x8::splat(b.wf), f32x8::splat(b.hf));
        [d[0] * wf, d[1] * hf, d[2] * wf, d[3] * hf]
    }

    /// The level of detail of each lane ([`Sampler::lod`]), and a mask of the lanes whose
    /// footprint is finite (the others go to the scalar sampler).
    #[inline(always)]
    pub(super) fn lod(&self, pts: &Points8) -> (f32x8, f32x8) {
        let d = footprint_lanes(pts);
        let finite = d[0].is_finite() & d[1].is_finite() & d[2].is_finite() & d[3].is_finite();
        let log2_d = filter_math::log2_footprint(self.s.lod_metric, self.in_texels(&d));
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
    pub(super) fn trilinear_levels(&self, k: f32x8) -> TrilinearLevels {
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
    pub(super) fn trilinear_at<const CH: usize, const RP: bool>(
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
    pub(super) fn trilinear_fetch<const RP: bool>(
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
    pub(super) fn trilinear_sum<const CH: usize>(
        t: &TrilinearLevels,
        f: &[Fetched; 2],
    ) -> (Rgba8, f32x8) {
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
    pub(super) fn trilinear<const CH: usize, const RP: bool>(
        &self,
        k: f32x8,
        u: f32x8,
        v: f32x8,
    ) -> (Rgba8, f32x8, i32x8) {
        let t = self.trilinear_levels(k);
        let (c, ok) = self.trilinear_at::<CH, RP>(&t, u, v);
        (c, ok, t.texels)
    }
}

/// The footprint's four partial derivatives as lanes: ∂u/∂x, ∂v/∂x, ∂u/∂y, ∂v/∂y.
#[inline(always)]
pub(super) fn footprint_lanes(pts: &Points8) -> [f32x8; 4] {
    [
        f32x8::from_array(pts.dudx),
        f32x8::from_array(pts.dvdx),
        f32x8::from_array(pts.dudy),
        f32x8::from_array(pts.dvdy),
    ]
}

/// A level per lane, as the bilinear kernel reads it.
#[derive(Clone, Copy)]
pub(super) struct LevelParams {
    pub(super) wf: f32x8,
    pub(super) hf: f32x8,
    pub(super) w: i32x8,
    pub(super) h: i32x8,
    pub(super) off: i32x8,
}

/// The two levels of a trilinear lookup per lane, the coarser one's weight b and the texels
/// the scalar filter reads (4 where it reads one level, else 8).
pub(super) struct TrilinearLevels {
    pub(super) fine: LevelParams,
    pub(super) coarse: LevelParams,
    /// The stored scale times each level's weight, 1 − b and b (b the coarser level's).
    pub(super) k_fine: f32x8,
    pub(super) k_coarse: f32x8,
    pub(super) texels: i32x8,
    /// Some lane's `b` is not 0 (else the coarser level is not read).
    pub(super) read_coarse: bool,
}

/// Which mipmap level each lane reads: one for all (the common case, no per-lane lookups)
/// or one each.
#[derive(Clone, Copy)]
pub(super) enum Levels {
    One(usize),
    Each([u32; LANES]),
}
