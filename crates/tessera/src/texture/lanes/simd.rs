//! SIMD helpers of the texture lanes: texel gathers (scalar loads or AVX2's gather), masks,
//! lane permutations, multiply-adds and log₂ in lanes.

use super::*;

/// Whether texel reads use AVX2's gather instruction rather than eight scalar loads (the same
/// values either way), decided once per process: `TESSERA_GATHER=1` asks for the gather and
/// `TESSERA_GATHER=0` for the loads; otherwise a start-up measurement of both on this CPU
/// (`gather_measures_faster`, about a tenth of a millisecond) picks the gather only where it is
/// clearly faster. CPUs differ here: on AMD Zen 3 eight loads from L1 take fewer cycles than
/// one `vpgatherdd`, on Zen 5 about as many, and Intel CPUs patched against Gather Data
/// Sampling run gathers several times slower; docs/performance.md has the figures.
pub fn hardware_gather() -> bool {
    static G: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *G.get_or_init(|| {
        let avx2 = cfg!(all(target_arch = "x86_64", target_feature = "avx2"));
        match std::env::var("TESSERA_GATHER").as_deref() {
            Ok("1") => avx2,
            Ok("0") => false,
            _ => avx2 && gather_measures_faster(),
        }
    })
}

/// Times reads of eight texels by the gather instruction and by eight loads, alternating,
/// over a 16 KiB table (in L1, as a texture's neighbouring reads mostly are) at scattered
/// indices, each read independent of the last (as the lanes' reads of one lookup are). A
/// round is 512 reads, a few microseconds; the gather wins a measurement if its best of nine
/// rounds takes under 85 % of the loads' best, and is chosen only if it wins two: the best of
/// several rounds keeps an interrupt in one of them from deciding, and the second measurement
/// a slow start (a clock still rising) from favouring whichever ran later.
pub(crate) fn gather_measures_faster() -> bool {
    use std::hint::black_box;
    use std::time::{Duration, Instant};
    const SIZE: usize = 4096;
    let table: Vec<u32> = (0..SIZE as u32)
        .map(|i| i.wrapping_mul(0x9E37_79B9))
        .collect();
    let last = last_index(&table);
    let idx: Vec<i32x8> = (0..64u32)
        .map(|k| {
            i32x8::from(std::array::from_fn::<i32, LANES, _>(|l| {
                ((k * 8 + l as u32).wrapping_mul(0x9E37_79B1) >> 20) as i32 & (SIZE as i32 - 1)
            }))
        })
        .collect();
    let round = |hw: bool| -> Duration {
        let start = Instant::now();
        let mut acc = i32x8::splat(0);
        for _ in 0..8 {
            for &i in &idx {
                acc ^= gather_u32_upto(&table, black_box(i), last, black_box(hw));
            }
        }
        black_box(acc);
        start.elapsed()
    };
    clearly_faster(round)
}

/// The rule of [`gather_measures_faster`] over timed rounds, `round(true)` the gather's and
/// `round(false)` the loads': two measurements of nine alternating pairs of rounds, each won
/// by the gather when its best round is under 85 % of the loads' best.
fn clearly_faster(mut round: impl FnMut(bool) -> std::time::Duration) -> bool {
    let mut gather_wins = || {
        let (mut gather, mut loads) = (std::time::Duration::MAX, std::time::Duration::MAX);
        for _ in 0..9 {
            gather = gather.min(round(true));
            loads = loads.min(round(false));
        }
        gather.as_nanos() * 100 < loads.as_nanos() * 85
    };
    gather_wins() && gather_wins()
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    /// Rounds timed from lists, gather and loads alternating as the rule asks for them.
    fn decide(gather: &[u64], loads: &[u64]) -> bool {
        let (mut g, mut l) = (gather.iter().cycle(), loads.iter().cycle());
        clearly_faster(|hw| {
            let t = if hw { g.next() } else { l.next() };
            Duration::from_nanos(*t.unwrap_or(&0))
        })
    }

    #[test]
    fn the_gather_is_chosen_only_when_clearly_faster_twice() {
        assert!(decide(&[60], &[100]));
        assert!(!decide(&[90], &[100])); // within the margin
        assert!(!decide(&[100], &[60]));
        // One fast round of the loads among slow ones decides for them: the best counts.
        assert!(!decide(
            &[60],
            &[100, 100, 100, 100, 100, 100, 100, 100, 55]
        ));
        // The first measurement won by the gather and the second not: the loads.
        let g = [60; 18];
        let mut l = [100; 18];
        l[9..].fill(60);
        assert!(!decide(&g, &l));
    }

    #[test]
    fn both_ways_of_reading_give_the_clamped_texels() {
        // The measurement runs to an answer on this CPU; whichever it gives, both ways read
        // the same texels, each index clamped into the slice (the lanes' tests compare both
        // ways over every filter).
        let _ = gather_measures_faster();
        let t: Vec<u32> = (0..64).collect();
        let idx = i32x8::from([0, 5, 63, 64, -1, 7, 31, 2]);
        for hw in [false, true] {
            assert_eq!(
                gather_u32_upto(&t, idx, last_index(&t), hw).to_array(),
                [0, 5, 63, 63, 0, 7, 31, 2]
            );
        }
    }
}
