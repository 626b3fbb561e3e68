//! Instruction sets chosen when the process runs. The build targets one level for everything
//! (x86-64-v3 by default: AVX2 and FMA, `.cargo/config.toml`); where the CPU also has AVX-512
//! (F, BW, DQ and VL), the hottest loops run as copies of themselves compiled for it. The
//! copies compute the same `f32x8` operations in the same order — the compiler gains 32
//! vector registers, mask registers and a few instructions, not a different arithmetic — so
//! both give the same image bit for bit (`tests/cpu_paths.rs` renders the bench scenes each
//! way this CPU can).
//!
//! The choice is made once: `TESSERA_ISA=baseline` or `avx512` where set (the command line
//! refuses a word it does not know, or AVX-512 on a CPU without it), else the best this CPU
//! has. [`choose`] sets it from code.

use crate::mode::modes;
use std::sync::atomic::{AtomicU8, Ordering::Relaxed};

modes! {
    /// Which compiled copy of the hot loops runs.
    pub enum Isa ("instruction set") {
        /// What the build targets (x86-64-v3 by default), on every CPU it runs on.
        Baseline = "baseline",
        /// Copies compiled with AVX-512 F, BW, DQ and VL (x86-64 CPUs that have them).
        Avx512 = "avx512" | "avx-512",
    }
}

/// The chosen set: 0 until chosen, else [`code`] of it.
static CHOSEN: AtomicU8 = AtomicU8::new(0);

/// 1 + the set's place in [`Isa::ALL`].
fn code(isa: Isa) -> u8 {
    Isa::ALL.iter().position(|&i| i == isa).unwrap_or(0) as u8 + 1
}

/// Whether this CPU runs the copies of `isa`.
pub fn supports(isa: Isa) -> bool {
    match isa {
        Isa::Baseline => true,
        Isa::Avx512 => avx512_detected(),
    }
}

#[cfg(target_arch = "x86_64")]
fn avx512_detected() -> bool {
    std::arch::is_x86_feature_detected!("avx512f")
        && std::arch::is_x86_feature_detected!("avx512bw")
        && std::arch::is_x86_feature_detected!("avx512dq")
        && std::arch::is_x86_feature_detected!("avx512vl")
}

#[cfg(not(target_arch = "x86_64"))]
fn avx512_detected() -> bool {
    false
}

/// The sets this CPU runs, baseline first.
pub fn supported() -> Vec<Isa> {
    Isa::ALL.iter().copied().filter(|&i| supports(i)).collect()
}

/// The best set this CPU runs.
pub fn best() -> Isa {
    supported().last().copied().unwrap_or(Isa::Baseline)
}

/// What `TESSERA_ISA` asks for: None when unset, an error for a word that names no set or a
/// set this CPU cannot run.
pub fn from_env() -> Result<Option<Isa>, String> {
    let Some(word) = std::env::var_os("TESSERA_ISA") else {
        return Ok(None);
    };
    let word = word.to_string_lossy();
    let isa: Isa = word.parse().map_err(|e| format!("TESSERA_ISA: {e}"))?;
    if !supports(isa) {
        return Err(format!(
            "TESSERA_ISA: this CPU cannot run {isa} (it runs {})",
            supported()
                .iter()
                .map(|i| i.name())
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    Ok(Some(isa))
}

/// Runs the hot loops' copies of `isa` from now on in this process; an error if this CPU
/// cannot run them.
pub fn choose(isa: Isa) -> Result<(), String> {
    if !supports(isa) {
        return Err(format!("this CPU cannot run {isa}"));
    }
    CHOSEN.store(code(isa), Relaxed);
    Ok(())
}

/// The set the hot loops run: chosen by [`choose`], else by `TESSERA_ISA` where it names a set
/// this CPU runs, else [`best`].
#[inline]
pub fn current() -> Isa {
    match CHOSEN.load(Relaxed) {
        0 => decide(),
        k => Isa::ALL[(k - 1) as usize],
    }
}

/// The first call's choice for [`current`] (out of line: the hot loops ask on every call).
#[cold]
#[inline(never)]
fn decide() -> Isa {
    let isa = from_env().ok().flatten().unwrap_or_else(best);
    // Several threads may decide at once; they decide alike.
    let _ = CHOSEN.compare_exchange(0, code(isa), Relaxed, Relaxed);
    Isa::ALL[(CHOSEN.load(Relaxed) - 1) as usize]
}

/// Whether the AVX-512 copies run (a relaxed load and a compare once chosen): only where the
/// CPU has AVX-512 F, BW, DQ and VL, which is what makes calling them sound. The copies are
/// declared by [`with_avx512_copy`].
#[inline(always)]
pub(crate) fn avx512() -> bool {
    cfg!(target_arch = "x86_64") && current() == Isa::Avx512
}

/// Declares a method twice over one body: `fn $name` runs the body as the AVX-512 copy
/// `$copy` where [`avx512`] holds (and the optional condition, a test of the arguments asked
/// first), else as the build compiled it. The body is a method `$body` of `Self` marked
/// `#[inline(always)]`, so that each copy compiles it, and what it inlines, for its own
/// instruction set. Generic parameters are given twice, as declared and as passed:
///
/// ```ignore
/// isa::with_avx512_copy! {
///     /// Docs of the dispatching method.
///     fn sample / sample_avx512 => sample_body
///         [const CH: usize, C: TexelCounter] [CH, C]
///         (&self, pts: &Points8, count: &mut C)
///         if self.s.filter != Filter::Nearest
/// }
/// ```
macro_rules! with_avx512_copy {
    (
        $(#[$meta:meta])*
        fn $name:ident / $copy:ident => $body:ident
            [$($generics:tt)*] [$($passed:tt)*]
            (&$this:ident $(, $arg:ident : $ty:ty)* $(,)?)
            $(if $cond:expr)?
    ) => {
        $(#[$meta])*
        fn $name<$($generics)*>(&$this $(, $arg: $ty)*) {
            #[cfg(target_arch = "x86_64")]
            if $($cond &&)? $crate::isa::avx512() {
                // SAFETY: `avx512()` holds only on a CPU with AVX-512 F, BW, DQ and VL, the
                // features the copy is compiled for.
                return unsafe { $this.$copy::<$($passed)*>($($arg),*) };
            }
            $this.$body::<$($passed)*>($($arg),*)
        }

        /// The AVX-512 copy of the method of the same body.
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl")]
        fn $copy<$($generics)*>(&$this $(, $arg: $ty)*) {
            $this.$body::<$($passed)*>($($arg),*)
        }
    };
}

pub(crate) use with_avx512_copy;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_what_this_cpu_runs() {
        assert_eq!("Baseline".parse::<Isa>(), Ok(Isa::Baseline));
        assert_eq!("AVX-512".parse::<Isa>(), Ok(Isa::Avx512));
        assert!("avx2".parse::<Isa>().is_err());
        let s = supported();
        assert_eq!(s[0], Isa::Baseline);
        assert_eq!(s.contains(&Isa::Avx512), avx512_detected());
        assert_eq!(best(), *s.last().unwrap());
    }
}
