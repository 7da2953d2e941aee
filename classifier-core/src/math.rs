//! The square root every module uses (the FPU's `vsqrt.f32` on the Cortex-M4F, libm elsewhere) and
//! the comparisons that replace out-of-line libm calls there.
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

/// [`sqrtf`] of four values: the same bits, and on the Cortex-M4F one call for four
/// `vsqrt.f32` (the spectrum takes ~2050 square roots per window; the call and return cost as
/// much as the instruction).
#[inline(always)]
pub fn sqrtf4(x: [f32; 4]) -> [f32; 4] {
    #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
    {
        hardware::vsqrt4(x)
    }
    #[cfg(not(all(target_arch = "arm", target_abi = "eabihf")))]
    {
        x.map(libm::sqrtf)
    }
}

/// The crate's only `unsafe` code: `vsqrt.f32` as leaf functions in assembly. Inline `asm!`
/// cannot name a single-precision register on this target (its register classes require the
/// `vfp2` feature, i.e. double precision, which the M4F's FPU lacks). An `eabihf` target has a
/// VFP unit and passes the argument and the result in s0 (four `f32` arguments in s0-s3, and a
/// `repr(C)` struct of four `f32` is returned in s0-s3), so each function is its square roots and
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
        ".section .text.classifier_core_vsqrt4,\"ax\",%progbits",
        ".global classifier_core_vsqrt4",
        ".type classifier_core_vsqrt4,%function",
        ".fpu fpv4-sp-d16",
        ".thumb_func",
        "classifier_core_vsqrt4:",
        "vsqrt.f32 s0, s0",
        "vsqrt.f32 s1, s1",
        "vsqrt.f32 s2, s2",
        "vsqrt.f32 s3, s3",
        "bx lr",
        ".size classifier_core_vsqrt4, . - classifier_core_vsqrt4",
    );

    /// Four `f32` in s0-s3 (a homogeneous aggregate under the hard-float calling convention).
    #[repr(C)]
    struct F4(f32, f32, f32, f32);

    unsafe extern "C" {
        fn classifier_core_vsqrt(x: f32) -> f32;
        fn classifier_core_vsqrt4(a: f32, b: f32, c: f32, d: f32) -> F4;
    }

    #[inline(always)]
    pub(super) fn vsqrt(x: f32) -> f32 {
        // SAFETY: see the module docs.
        unsafe { classifier_core_vsqrt(x) }
    }

    #[inline(always)]
    pub(super) fn vsqrt4([a, b, c, d]: [f32; 4]) -> [f32; 4] {
        // SAFETY: see the module docs.
        let F4(a, b, c, d) = unsafe { classifier_core_vsqrt4(a, b, c, d) };
        [a, b, c, d]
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

/// `x.max(0.0)`, value for value on the Cortex-M4F (libm's `fmaxf`: NaN gives 0, -0 stays -0)
/// and on the host for every input but -0 (which may become +0 there), without the out-of-line
/// `fmaxf` call that `f32::max` is on the Cortex-M4F.
#[inline(always)]
pub fn non_negative(x: f32) -> f32 {
    if x >= 0.0 { x } else { 0.0 }
}
