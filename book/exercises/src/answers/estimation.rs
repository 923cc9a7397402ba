use linalg::{Quaternion, Vector3};

/// The state of a Mahony filter: attitude (body → world) and gyro-bias integral (rad/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MahonyState {
    /// Attitude estimate, body → world.
    pub q: Quaternion<f64>,
    /// Integral (gyro-bias correction) term, rad/s.
    pub integral: Vector3<f64>,
}

/// Part 4: one step of the Mahony filter (Mahony, Hamel, Pflimlin 2008, Eq. 32) with
/// gravity as the only reference direction, the gains given as the firmware's `twoKp`,
/// `twoKi` (`k_P = twoKp/2`, `k_I = twoKi/2`): `e = â × v̂` with `â = a/‖a‖` and
/// `v̂ = Rᵀe_z`; `b ← b + k_I e dt`; `ω = ω_gyro + b + k_P e`;
/// `q ← normalise(q + ½ dt q ⊗ (0, ω))`. A zero `acc` skips the correction (the
/// integral is kept, `ω = ω_gyro`).
///
/// Check: `cargo test -p rfr-exercises --test estimation`.
pub fn mahony_step(
    s: &MahonyState,
    gyro: &Vector3<f64>,
    acc: &Vector3<f64>,
    dt: f64,
    two_kp: f64,
    two_ki: f64,
) -> MahonyState {
    let _ = (s, gyro, acc, dt, two_kp, two_ki);
    todo!("exercise 4: a Mahony step")
}
