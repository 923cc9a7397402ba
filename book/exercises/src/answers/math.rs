use linalg::{Quaternion, Vector3};

/// Part 1: the exponential map from a rotation vector `φ` (axis · angle, rad) to a unit
/// quaternion, `exp(φ) = (cos(θ/2), sin(θ/2) φ/θ)` with `θ = ‖φ‖` — and something
/// sensible (no division by zero) as θ → 0.
///
/// Check: `cargo test -p rfr-exercises --test math`.
pub fn quat_exp(phi: &Vector3<f64>) -> Quaternion<f64> {
    let _ = phi;
    todo!("exercise 1: the quaternion exponential")
}
