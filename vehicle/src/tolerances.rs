//! Every numeric test tolerance of the `vehicle` crate, with its reason. Not part of
//! the API.

/// f64 algebraic identities that hold to rounding (a few ulp of O(1) quantities,
/// accumulated over ≈100 flops).
pub const F64_IDENTITY: f64 = 1e-12;
/// f32 against f64, relative: f32 ε ≈ 1.2e-7 times the condition of a few cross
/// products, a normalisation and the mixer's division by a 3 cm lever (≈100).
pub const F32_VS_F64_REL: f64 = 2e-5;
/// Flatness body rates against central differences with h = 1e-4 s: truncation
/// O(h² ω'''), ≈1e-8 for the test trajectory, plus rounding of log/h ≈ 1e-12/1e-4.
pub const FLAT_RATE_FD: f64 = 1e-6;
/// Flatness angular acceleration against central differences of ω: rounding
/// ≈ 1e-12/1e-4 amplified by the trajectory's rates.
pub const FLAT_ACC_FD: f64 = 1e-5;
/// Battery compensation inverse: 8 safeguarded Newton steps on a monotone cubic
/// converge to rounding.
pub const COMPENSATION_INVERSE: f64 = 1e-9;
