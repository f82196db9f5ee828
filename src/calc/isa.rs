//! Which instruction set the evaluator's and the optimiser's kernels run on.
//!
//! The kernels are plain Rust written as loops over lanes (`frame::atan2_deg_lanes`, the
//! luminaire blocks of `quantities`); compiled for baseline x86-64 they use SSE2, two lanes per
//! instruction. [`Isa::Avx2`] runs the same source compiled with AVX2 enabled: four lanes and
//! three-operand instructions, ≈ 7 % more layouts per second on this host. Both compute the
//! same IEEE operations in the same order (no FMA: Rust never fuses a multiplication and an
//! addition), so the results are bit-identical (`tests/optimise_fast.rs` compares them).

/// An instruction set for the hot kernels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// The target's baseline (SSE2 on x86-64).
    Baseline,
    /// AVX2, when the CPU has it (checked again at every dispatch, so asking for it on a CPU
    /// without it runs the baseline code).
    Avx2,
}

impl Isa {
    /// The best instruction set of this CPU.
    pub fn detect() -> Self {
        if Self::has_avx2() {
            Isa::Avx2
        } else {
            Isa::Baseline
        }
    }

    /// True when the CPU has AVX2 (a cached check after the first call).
    #[inline]
    pub fn has_avx2() -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            std::arch::is_x86_feature_detected!("avx2")
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    }
}

/// Run a block compiled for an instruction set: `on_isa!(isa, (a: A = a_value, …) -> R { body })`
/// defines the block as an `#[inline(always)]` function of the listed arguments, inlines it
/// into an `#[target_feature(enable = "avx2")]` twin, and calls the twin when `isa` is
/// [`Isa::Avx2`] and the CPU has it, else the baseline function. Everything the block calls
/// that is `#[inline(always)]` is compiled inside the twin, so the per-point kernels of the
/// evaluator (`calc::evaluate`) run with four lanes per instruction without a second copy of
/// their source. The evaluator puts whole loops over points in the block (a call per point
/// would save registers, spill the loop invariants and zero its arrays every time: 3.6 % of
/// the instructions, docs/PERFORMANCE.md "Eighth session"). Same source, same IEEE
/// operations in the same order (no FMA: Rust never fuses), so the same numbers bit for bit
/// (`tests/optimise_fast.rs` compares whole evaluations).
/// The arguments' types must be nameable with elided lifetimes only.
macro_rules! on_isa {
    ($isa:expr, ($($arg:ident: $ty:ty = $val:expr),* $(,)?) -> $ret:ty $body:block) => {{
        #[inline(always)]
        #[allow(clippy::too_many_arguments)]
        fn body($($arg: $ty),*) -> $ret $body
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        #[allow(clippy::too_many_arguments)]
        fn avx2($($arg: $ty),*) -> $ret {
            body($($arg),*)
        }
        #[cfg(not(target_arch = "x86_64"))]
        #[allow(clippy::too_many_arguments)]
        unsafe fn avx2($($arg: $ty),*) -> $ret {
            body($($arg),*)
        }
        if $isa == $crate::calc::Isa::Avx2 && $crate::calc::Isa::has_avx2() {
            // SAFETY: the CPU has AVX2 (checked in the condition), the call's only requirement.
            unsafe { avx2($($val),*) }
        } else {
            body($($val),*)
        }
    }};
}
pub(crate) use on_isa;
