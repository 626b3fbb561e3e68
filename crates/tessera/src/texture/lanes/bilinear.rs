//! The nearest and bilinear kernels in lanes (§11.3.2): wrapping, texel indices, the four
//! texels through row windows, and their weighted sums — [`Sampler`]'s bilinear filter
//! (`texture/sampler.rs`) lane by lane.

use super::*;

impl<'a> LaneSampler<'a> {
    /// Texel indices i and i + 1 along an axis of `n` texels after wrapping (as
    /// `Wrap::apply_pair` for the modes taken here). `i` is any i32 below i32::MAX ([`LaneSampler::to_index`]).
    #[inline(always)]
    pub(super) fn wrap_pair<const RP: bool>(
        &self,
        mode: Wrap,
        i: i32x8,
        n: i32x8,
    ) -> (i32x8, i32x8) {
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
    pub(super) fn to_index(f: f32x8) -> i32x8 {
        f.fast_trunc_int()
    }

    #[inline(always)]
    pub(super) fn gather(&self, idx: i32x8) -> i32x8 {
        gather_u32_upto(&self.p.texels, idx, self.p.last, self.hw_gather)
    }

    /// Channel c (0 red … 3 alpha) of eight packed texels, converted as [`Texture::texel`]
    /// converts one.
    #[inline(always)]
    pub(super) fn channel(t: i32x8, c: u32) -> f32x8 {
        Self::stored(t, c) * f32x8::splat(INV_255)
    }

    /// Channel c of eight packed texels as stored, 0…255 ([`Texture::texel_stored`]).
    #[inline(always)]
    pub(super) fn stored(t: i32x8, c: u32) -> f32x8 {
        f32x8::from_i32x8((t >> (8 * c)) & i32x8::splat(0xff))
    }

    /// §11.1 nearest texel of level 0 ([`Sampler::nearest`]).
    pub(super) fn nearest<const CH: usize, const RP: bool>(
        &self,
        u: f32x8,
        v: f32x8,
    ) -> (Rgba8, f32x8) {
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
    pub(super) fn bilinear<const CH: usize, const RP: bool>(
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
    pub(super) fn bilinear_fetch<const RP: bool>(
        &self,
        lvl: &LevelParams,
        u: f32x8,
        v: f32x8,
        k: f32x8,
    ) -> Fetched {
        let LevelParams { wf, hf, w, h, off } = *lvl;
        let up = filter_math::texel_centre(u, wf);
        let vp = filter_math::texel_centre(v, hf);
        let lim = f32x8::splat(LIMIT);
        let ok = up.abs().simd_lt(lim) & vp.abs().simd_lt(lim);
        let ((fu, fv), wt) = filter_math::bilinear_weights(up, vp, k);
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
        Fetched { t, wt, ok }
    }

    /// The second half of a bilinear lookup: each channel's weighted sum of the stored
    /// values, in the scalar sum's order: (u0,v0), (u0,v1), (u1,v0), (u1,v1).
    #[inline(always)]
    pub(super) fn bilinear_sum<const CH: usize>(f: &Fetched) -> Rgba8 {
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
    pub(super) fn row_window(
        &self,
        r0: i32x8,
        r1: i32x8,
        u0: i32x8,
        u1: i32x8,
    ) -> Option<[i32x8; 4]> {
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
}

/// A bilinear lookup's texels (the four sets, as [`LaneSampler::row_window`] returns them),
/// their weights and the `ok` mask.
#[derive(Clone, Copy)]
pub(super) struct Fetched {
    pub(super) t: [i32x8; 4],
    pub(super) wt: [f32x8; 4],
    pub(super) ok: f32x8,
}
