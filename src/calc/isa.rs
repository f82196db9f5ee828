//! Which instruction set the optimiser's kernels run on.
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
