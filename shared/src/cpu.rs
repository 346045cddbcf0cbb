//! Processor-specific clones of the hot loops.
//!
//! The release build targets every x86-64 processor, so the time integration would
//! run on SSE2 alone. [`fastest`] runs a closure compiled again with AVX2 and FMA where
//! the processor has them (detected once, then a cached flag), which took 7–10 % off a
//! realization of the paper study and 8 % off the regional line (docs/measurements.md,
//! *Processor-specific clone of the time integration*).
//! The clones give the same bits as the portable code: Rust
//! contracts no `a·b + c` into a fused multiply-add and reorders no floating-point sum,
//! whatever the target features, so only the choice of instructions differs.
//!
//! What is cloned is what gets inlined into the closure, so the closure is
//! `#[inline(always)]` itself (else it stays a portable function that the clone calls),
//! and so are the integrator, the contact evaluation and the wear sampling it runs.

/// Runs `f`, in its AVX2 + FMA clone where the processor executes those; `f` must be
/// an `#[inline(always)]` closure to be cloned.
#[inline(always)]
pub fn fastest<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the processor has just been found to execute AVX2 and FMA, the only
        // features the clone is compiled for.
        return unsafe { with_avx2_fma(f) };
    }
    f()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn with_avx2_fma<R>(f: impl FnOnce() -> R) -> R {
    f()
}
