//! Tolerances of the host tests that compare the dense reference with rfr's MEKF (the
//! largest |ΔP| relative to the largest |P| entry), each with its reason.

/// Prediction: both compute `F P Fᵀ + Q` with the same F in f32, rfr as CSE'd sums of
/// the non-zero terms, nalgebra as dense dot products — only the summation order differs.
/// Measured 6.5e-9; the bound is 8 ε(f32) ≈ 1e-6.
pub const PREDICT_REL: f32 = 1e-6;

/// Scalar updates and the reset: rfr expands the Joseph form as
/// `P − (k phᵀ + ph kᵀ) + s k kᵀ`, the reference multiplies `(kH − I) P (kH − I)ᵀ` out
/// densely (and its reset `G P Gᵀ` likewise): algebraically equal, rounded differently.
/// Measured up to 1.6e-7 (flow, ToF, position); the bound is 16 ε(f32) ≈ 2e-6.
pub const UPDATE_REL: f32 = 2e-6;
