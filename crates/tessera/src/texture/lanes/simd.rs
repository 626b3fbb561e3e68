//! SIMD helpers of the texture lanes: texel gathers (scalar loads or AVX2's gather), masks,
//! lane permutations, multiply-adds and log₂ in lanes.

use super::*;

/// Whether texel reads use AVX2's gather instruction rather than eight scalar loads (the same
/// values either way): off unless the environment variable `TESSERA_GATHER=1` asks for it.
/// Eight loads from L1 inserted into a vector take fewer cycles than one `vpgatherdd` on AMD
/// Zen 3 and as many on Zen 5 (frames within a few percent), and CPUs patched against Intel's
/// Gather Data Sampling run gathers several times slower still; docs/performance.md has the
/// figures.
pub fn hardware_gather() -> bool {
    static G: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *G.get_or_init(|| {
        cfg!(all(target_arch = "x86_64", target_feature = "avx2"))
            && std::env::var("TESSERA_GATHER").as_deref() == Ok("1")
    })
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
    // compiler can see it is within `t` and drop the bounds check: no `unsafe` needed. The
    // eight are written out: as a `from_fn` loop, whether they were unrolled depended on what
    // the function was inlined into.
    let idx = idx.to_array();
    let t = &t[..=last as usize];
    let last = last as usize;
    let at = |l: usize| t[(idx[l] as u32 as usize).min(last)] as i32;
    i32x8::from([at(0), at(1), at(2), at(3), at(4), at(5), at(6), at(7)])
}

/// A lane mask (all bits set where true) as booleans.
#[inline(always)]
pub(super) fn mask_bits(m: f32x8) -> [bool; LANES] {
    m.to_array().map(|x| x.to_bits() != 0)
}

/// The four channels, each computed by `f(c)` (alpha only when `CH` is 4, else 0) (written out: `[T; N]::map` over SIMD values
/// compiles to copies through memory here).
#[inline(always)]
pub(super) fn each_channel<const CH: usize>(f: impl Fn(u32) -> f32x8) -> Rgba8 {
    let alpha = if CH > 3 { f(3) } else { f32x8::splat(0.0) };
    [f(0), f(1), f(2), alpha]
}

pub(super) use crate::lanes::log2_lanes;

/// a·b + c in each lane, fused where [`FUSED`] (as [`crate::math::madd4`] in the scalar filters).
#[inline(always)]
pub(super) fn madd8(a: f32x8, b: f32x8, c: f32x8) -> f32x8 {
    if FUSED {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// Lane l of the result is `r[idx[l] mod 8]` (AVX2's `vpermd`).
#[inline(always)]
pub(super) fn permute(r: i32x8, idx: i32x8) -> i32x8 {
    r.shuffle((idx & i32x8::splat(7)).cast_unsigned())
}
