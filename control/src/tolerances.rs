//! Every numeric test tolerance of the `control` crate, with its reason (one table, used
//! by the unit tests and by `tests/closed_loop.rs`). Not part of the API.
#![allow(missing_docs)]

/// f64 algebraic identities that hold to rounding (a few ulp of O(1) quantities,
/// accumulated over ≈100 flops).
pub const F64_IDENTITY: f64 = 1e-12;
/// f32 against f64 for one controller step: relative, f32 ε ≈ 1.2e-7 times the
/// condition of a few cross products and a normalisation (≈100).
pub const F32_VS_F64_REL: f64 = 2e-5;
/// Flatness body rates against central differences with h = 1e-4 s: truncation
/// O(h² ω'''), ≈1e-8 for the test trajectory, plus rounding of log/h ≈ 1e-12/1e-4.
pub const FLAT_RATE_FD: f64 = 1e-6;
/// Flatness angular acceleration against central differences of ω: rounding
/// ≈ 1e-12/1e-4 amplified by the trajectory's rates.
pub const FLAT_ACC_FD: f64 = 1e-5;
/// Power distribution round trip (wrench of the motor forces vs request), relative to
/// the largest term; forces go through PWM truncation (1/65535 of 0.12 N ≈ 1.8 µN per
/// motor), so this is the PWM quantum, not rounding.
pub const PWM_QUANTUM_N: f64 = 0.12 / 65535.0;
/// Battery compensation inverse: 8 safeguarded Newton steps on a monotone cubic
/// converge to rounding.
pub const COMPENSATION_INVERSE: f64 = 1e-9;

// ---- Closed loop (tests/closed_loop.rs): sim 1 kHz RK4, controller 500 Hz, perfect
// ---- state, PWM quantisation in the loop. Limits are the controller's requirements
// ---- (docs/control.md) unless noted.

/// Hover: largest position deviation over 10 s (requirement: "holds within 1 mm").
pub const HOVER_HOLD_M: f64 = 1e-3;
/// Hover with the mismatched plant from 8 s to 12 s (the position integral, whose
/// slowest closed-loop poles are at ≈1.3 rad/s with ki 10, must have removed the 6 cm
/// sag of the 10 % mass error): same 1 mm.
pub const HOVER_HOLD_MISMATCH_M: f64 = 1e-3;
/// 1 m step: settling time (s) into the ±2 % band (the usual definition of settling).
pub const STEP_SETTLE_S: f64 = 2.0;
/// 1 m step: band for settling, 2 % of the step.
pub const STEP_BAND_M: f64 = 0.02;
/// 1 m step: overshoot as a fraction of the step (requirement: 10 %).
pub const STEP_OVERSHOOT: f64 = 0.10;
/// Figure-8, nominal plant: position RMS (requirement: 1 cm at 1.0×; also held at 0.6×).
pub const FIG8_NOMINAL_RMS_M: f64 = 0.01;
/// Figure-8, mismatched plant (mass +10 %, inertia +20 %, 20 ms motors): RMS (requirement).
pub const FIG8_MISMATCH_RMS_M: f64 = 0.05;
/// Full feed-forward against the firmware's (firmware gains, figure-8 at 0.6×): the
/// full version's RMS must be at most this fraction of the firmware version's
/// (measured ≈0.01; 0.25 says "clearly better", not a tuned number).
pub const FF_IMPROVEMENT_RATIO: f64 = 0.25;
/// Attitude-only recovery: rotation angle to the setpoint after 3 s (rad, 1°).
pub const ATT_RECOVERY_RAD: f64 = 1.0_f64 * core::f64::consts::PI / 180.0;
/// Full recovery from 60° tilt and 1 m offset: position error after 3 s (requirement: 2 cm).
pub const FULL_RECOVERY_M: f64 = 0.02;
/// Windup (8 cm obstruction for 5 s vs 10 s): with the clamp, the overshoot after
/// release is the same for both durations (the integral is saturated at the clamp
/// in both); 1 mm allows for the different phase of the hover at release.
pub const WINDUP_DURATION_INDEPENDENT_M: f64 = 1e-3;
/// Without the clamp, doubling the obstruction must grow the overshoot by ≥ 30 %
/// (the integral doubles; the overshoot grows less than proportionally because the
/// thrust saturates).
pub const WINDUP_GROWTH: f64 = 1.3;
/// With the clamp, the overshoot after a 5 s obstruction is at most half the
/// firmware's (clamp 0.15 m·s vs 0.4 m·s of integral).
pub const WINDUP_CLAMPED_FRACTION: f64 = 0.5;
/// Yaw-priority saturation: roll/pitch torque delivered by the motors against the
/// command, per step (N·m): 4 PWM quanta at the lever arm.
pub const MIX_ROLL_PITCH_NM: f64 = 4.0 * PWM_QUANTUM_N * 0.0325269;
/// f32 controller in the loop: its figure-8 RMS may differ from f64's by this much (m):
/// f32 rounding of positions ≈1 m is 6e-8 m, amplified by the loop; 0.5 mm is generous
/// and still far below the 1 cm limit.
pub const F32_LOOP_RMS_DIFF_M: f64 = 5e-4;
/// `control::flat` against `planning::flatness` (independent implementations of the
/// same construction, f64): rounding of ≈200 flops on O(10) quantities.
pub const FLATNESS_CROSS_CHECK: f64 = 1e-9;
