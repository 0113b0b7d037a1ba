//! What the processor offers beyond the baseline the crate is compiled for.
//!
//! The hot loops (the collision checker, the grasp search) have a second build compiled
//! for AVX2 (`#[target_feature]`), picked at run time where the processor has it. Both
//! builds do the same floating-point operations in the same order (Rust never fuses a
//! product and a sum on its own), so they give the same answers bit for bit; the wide one
//! fits more lanes in a register.

/// Whether this processor runs the AVX2 builds: AVX2, FMA, BMI1, BMI2, LZCNT and POPCNT
/// (the x86-64-v3 level). The standard library caches each answer.
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn wide_vectors() -> bool {
    std::arch::is_x86_feature_detected!("avx2")
        && std::arch::is_x86_feature_detected!("fma")
        && std::arch::is_x86_feature_detected!("bmi1")
        && std::arch::is_x86_feature_detected!("bmi2")
        && std::arch::is_x86_feature_detected!("lzcnt")
        && std::arch::is_x86_feature_detected!("popcnt")
}
