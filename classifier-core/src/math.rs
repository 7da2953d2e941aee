//! The square root every module uses: the FPU's `vsqrt.f32` on the Cortex-M4F, libm elsewhere.
//!
//! IEEE 754 requires the square root to be correctly rounded, and both the instruction and
//! libm's `sqrtf` are, so the two give the same bits for every non-negative input (the host/MCU
//! parity test checks it on real windows). The reason for the instruction: libm's `sqrtf` is a
//! software loop of ~100 instructions on this target, called ~2050 times per window (one per
//! spectrum bin), and `core` has no `f32::sqrt` without `std`.

/// `sqrt(x)`, correctly rounded. Inputs here are sums of squares or positive by construction;
/// a negative input gives NaN on both paths (the NaN's payload may differ).
#[inline(always)]
pub fn sqrtf(x: f32) -> f32 {
    #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
    {
        hardware::vsqrt(x)
    }
    #[cfg(not(all(target_arch = "arm", target_abi = "eabihf")))]
    {
        libm::sqrtf(x)
    }
}

/// The crate's only `unsafe` code: `vsqrt.f32` as a leaf function in assembly. Inline `asm!`
/// cannot name a single-precision register on this target (its register classes require the
/// `vfp2` feature, i.e. double precision, which the M4F's FPU lacks). An `eabihf` target has a
/// VFP unit and passes the argument and the result in s0, so the function is one instruction and
/// a return: it touches no memory, no stack and nothing the caller saves.
#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
#[allow(unsafe_code)]
mod hardware {
    core::arch::global_asm!(
        ".section .text.classifier_core_vsqrt,\"ax\",%progbits",
        ".global classifier_core_vsqrt",
        ".type classifier_core_vsqrt,%function",
        ".fpu fpv4-sp-d16",
        ".thumb_func",
        "classifier_core_vsqrt:",
        "vsqrt.f32 s0, s0",
        "bx lr",
        ".size classifier_core_vsqrt, . - classifier_core_vsqrt",
    );

    unsafe extern "C" {
        fn classifier_core_vsqrt(x: f32) -> f32;
    }

    #[inline(always)]
    pub(super) fn vsqrt(x: f32) -> f32 {
        // SAFETY: see the module docs.
        unsafe { classifier_core_vsqrt(x) }
    }
}

/// The smaller of `a` and `b` by `<` (`a` on a tie): an inline comparison, where `f32::min`
/// is an out-of-line `fminf` call on the Cortex-M4F. Same value as `f32::min` for non-NaN
/// inputs (up to the sign of a zero tie).
#[inline(always)]
pub fn min(a: f32, b: f32) -> f32 {
    if b < a { b } else { a }
}

/// The larger of `a` and `b` by `>` (`a` on a tie); see [`min`].
#[inline(always)]
pub fn max(a: f32, b: f32) -> f32 {
    if b > a { b } else { a }
}
