//! The Crazyflie's multiplicative extended Kalman filter (MEKF).
//!
//! Error state (9): position `p` (world, m), velocity `v` (**body**, m/s), attitude error
//! `δ` (body, rad); beside it the nominal quaternion `q` and its rotation matrix `R`
//! (Mueller, Hehn, D'Andrea 2015, ICRA "A model-based approach to UWB localization";
//! the Crazyflie firmware's kalman core). Jacobians, the covariance prediction and the
//! reset correction are generated from the sympy derivation in
//! `codegen/rfr_codegen/mekf.py` (see [`crate::generated`]).
//!
//! * **Prediction** at `predict_rate_hz` (default 100 Hz, as the firmware) from the mean
//!   of the IMU samples accumulated since the last prediction; process noise as the
//!   firmware: `(σ_acc dt² + σ_vel dt + σ_pos)²` on position, `(σ_acc dt + σ_vel)²` on
//!   velocity, `(σ_gyro dt + σ_att)²` on attitude, added after `F P Fᵀ`.
//! * **Updates** are scalar, Joseph form `P ← (I − k hᵀ) P (I − k hᵀ)ᵀ + k r kᵀ`,
//!   evaluated as `P − (k wᵀ + w kᵀ)` with `w = ph − (s/2) k` (`ph = P h`,
//!   `s = hᵀ P h + r`; the exact expansion for any gain, two products per entry, no 9×9
//!   temporary). Each entry rounds identically to its mirror, so P stays exactly
//!   symmetric (the firmware's symmetrisation is a no-op here). The expansion is exact in
//!   real arithmetic but, unlike the textbook Joseph sum, not a sum of positive
//!   semi-definite terms in floating point: the bounds keep P usable. Bounds (firmware
//!   values): the diagonal to `[cov_min, cov_max]` = [1e-6, 100] and the off-diagonals
//!   checked against `±cov_max` after every scalar and every reset; only if one is out of
//!   range or NaN does the full pass run (NaN → `cov_max`, clamp to `±cov_max`, and
//!   correlations above 1 rescaled). After every prediction (and after 16 updates in a row
//!   without one) that full pass runs on the whole matrix and off-diagonals below
//!   `cov_min · ε²` are flushed to zero (against subnormals, slow on most FPUs; an update
//!   shrinks a correlation by about half, so a
//!   long update-only stream would reach them). Scalars
//!   of one measurement are fused one after the other; the
//!   innovation of a later scalar includes the first-order effect `H_δ δ` of the attitude
//!   error not yet reset, and so does the innovation of every later measurement until
//!   the reset. The reset runs once per estimator cycle, after its updates, as the
//!   firmware's `kalmanCoreFinalize` ([`Mekf::finalize`]; every prediction calls it
//!   first): the attitude error is moved into `q`
//!   (`q ← q ⊗ exp(δ)`) and `P ← G P Gᵀ` with the right Jacobian of SO(3)
//!   `G = I − ½[δ]× + ⅙[δ]×²` (Mueller, Hehn, D'Andrea 2015, JGCD, "Covariance correction
//!   step for Kalman filtering with an attitude"; Solà 2017, Eq. 143). The firmware uses
//!   `exp(−½[δ]×)` to second order (coefficient ⅛ instead of ⅙).
//! * **Gating:** a scalar whose innovation exceeds `gate_sigma` standard deviations of
//!   its innovation covariance is not fused (counted in [`MekfStats::gated`]).
//! * **Height re-acquisition:** a gate alone can lock the truth out. With the height
//!   prior wide (1 m at start), any ToF outlier within 5 m passes the gate, is fused, and
//!   collapses the height variance to the sensor's millimetres; every true reading after
//!   it is then "beyond 5σ" and refused, for the rest of the flight. So after
//!   `tof_reacquire_after` consecutive gated ToF readings the height is taken as lost:
//!   its variance is reset to `init_std_z²` (correlations with the other states
//!   dropped) and that reading is fused (counted in [`MekfStats::tof_reacquired`]). Rare
//!   independent outliers do not trigger it (8 in a row at a 5 % outlier rate: 4e-11);
//!   a persistent step in the floor (a table) does, as in PX4's EKF2 height reset.
//! * **State supervisor** (the firmware's `kalmanSupervisorIsStateWithinBounds`): at the
//!   end of every prediction, if a position component exceeds `supervisor_max_position`
//!   (100 m), a body-velocity component exceeds `supervisor_max_velocity` (10 m/s), or
//!   the state or attitude is non-finite (the covariance is finite by construction after
//!   the bound pass), the filter is re-initialised in
//!   place (counted in [`MekfStats::supervisor_resets`]; other counters, the flying flag
//!   and the configuration kept). The attitude is kept if finite and non-zero
//!   (re-normalised; else identity) and becomes the reversion target; the position is the
//!   current estimate if it is finite and within ±`supervisor_max_position`, else the
//!   position of the last (re-)initialisation, as the firmware resets to its configured
//!   initial position (clamped onto the bound, a drifting estimate was reset again at
//!   every prediction);
//!   velocity zero; covariance the initial one except the velocity variance, which is
//!   widened to `supervisor_max_velocity²` (the velocity is unknown, not at rest: with
//!   the initial 0.01 m/s the measurements are gated again). Consequence: the position
//!   error built up before the trigger is kept, and only the initial variances (100 m horizontal, 1 m
//!   vertical) let the next measurements pull it back; a height error beyond
//!   `gate_sigma · init_std_z` (5 m) is refused until the ToF re-acquisition fires. Caught only at a
//!   prediction: a measurement cannot push the state out of bounds by more than its gate.
//!   Cannot tell a real 10 m/s flight from a diverged one: raise the bound for that.
//!   Second trigger (not in the firmware): when the balance of [`Mekf::update_position`]
//!   calls with a gated scalar over those without reaches `supervisor_gated_positions`,
//!   the filter re-initialises the same way at the measured position — a velocity just under the bound (e.g. −8.5 m/s after a 2 s
//!   zero-IMU burst) with its small variance otherwise gates every position for good.
//!   [`Mekf::update_position_vector`] does not count towards it. Third trigger:
//!   `supervisor_tof_relosses` ToF height re-acquisitions in a row, each lost again
//!   before a ToF reading fuses plainly (the vertical velocity is wrong, so the height
//!   saw-tooths between re-acquisitions).
//! * **Rejection:** non-finite values, non-positive noise, or values outside the
//!   configured ranges are never fused (counted).
//! * **Vector update** [`Mekf::update_position_vector`]: the same measurement as one
//!   3-vector with `linalg`'s Cholesky, for comparison. Its 3×9 temporaries need more
//!   stack than the scalar path: not meant for the Crazyflie's 1.8 KB stabilizer stack.
//!
//! Firmware behaviours kept: while the vehicle is flagged as flying, only the body-z
//! accelerometer (thrust) enters the prediction (`thrust_only_when_flying`); while not
//! flying, roll/pitch/yaw are pulled towards the initial attitude by
//! `attitude_reversion` (0.001 per prediction) — the firmware's guard against drift on
//! the ground. Deliberate differences: optical flow is refused while not flying
//! (crazyflie-firmware #617), and a variance above `cov_max` scales its row and column
//! instead of being clamped alone (#320; see `bound_covariance`). Not modelled: accelerometer/gyro biases, ground effect. The firmware's ToF
//! field-of-view correction (`z / cos(α − 7.5°)`) is optional
//! ([`MekfConfig::tof_cone_half_angle`]); the default is the generated `z / R22`.

// `!(a <= b)` is used on purpose: it is also true when a comparison involves NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::error::{check_dt, FilterError};
use crate::generated::{mekf_flow, mekf_position, mekf_predict, mekf_reset, mekf_tof, mekf_yaw};
use linalg::decomp::Cholesky;
use linalg::{Matrix, Matrix3, Matrix9, Quaternion, Real, Vector3, Vector9};

mod config;
mod covariance;
mod filter;
mod joseph;
mod supervisor;
#[cfg(test)]
mod tests;
mod update;

pub use config::MekfConfig;
pub use filter::propagate;
pub use update::tof_std;

use covariance::bound_diag;
use joseph::{joseph_full_rows, joseph_upper_mirror};

/// A generated scalar measurement model: `h(x, R)`, writing ∂h/∂x.
type ScalarModel<T> = fn(&Vector9<T>, &Matrix3<T>, &mut [T; 9]) -> T;

/// Largest accepted |‖q‖ − 1| of a measured attitude ([`Mekf::update_attitude`]):
/// accepts a float-rounded or decompressed unit quaternion (cflib's packed full pose
/// keeps ≈1e-3), refuses a zero, scaled or garbage one.
pub const ATTITUDE_UNIT_TOLERANCE: f64 = 0.01;

/// Consecutive attitude measurements with a gated scalar after which the attitude is
/// re-acquired from the measurement (8: 80 ms of 100 Hz motion capture).
pub const ATTITUDE_REACQUIRE_AFTER: u32 = 8;

/// Scalar updates without a prediction after which `fuse` runs the bound pass (its
/// flush of tiny entries): a flight predicts every ≤ 9 updates and never reaches it;
/// an update-only stream (IMU lost, a benchmark loop) shrinks a correlation by about
/// half per update and would reach subnormals after ≈60 updates below `cov_min · ε²`.
const UPDATES_PER_FLUSH: u32 = 16;

/// Gravity used by the prediction (m/s², the firmware's value; matches the generator).
const GRAVITY: f64 = 9.81;

/// Why a measurement was not fused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RejectReason {
    /// NaN/∞ value, or a standard deviation that is not a positive finite number.
    NonFinite,
    /// Outside the configured range (or geometry where the model does not hold).
    OutOfRange,
    /// The innovation variance was not positive and finite.
    Numeric,
}

/// Result of one scalar measurement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UpdateOutcome {
    /// Fused into the estimate.
    Fused,
    /// Innovation beyond the gate: not fused.
    Gated,
    /// Not fused, see the reason.
    Rejected(RejectReason),
}

/// Counters of what happened to inputs (saturating).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MekfStats {
    /// Predictions performed.
    pub predictions: u32,
    /// Scalar measurements fused.
    pub fused: u32,
    /// Scalar measurements refused by the innovation gate.
    pub gated: u32,
    /// Measurements or IMU samples refused as non-finite.
    pub rejected_non_finite: u32,
    /// Measurements refused as out of range.
    pub rejected_out_of_range: u32,
    /// Scalars refused for a non-positive innovation variance.
    pub rejected_numeric: u32,
    /// Height re-acquisitions after `tof_reacquire_after` consecutive gated ToF readings.
    pub tof_reacquired: u32,
    /// Re-initialisations by the state supervisor (see the module docs).
    pub supervisor_resets: u32,
    /// Attitude re-acquisitions after [`ATTITUDE_REACQUIRE_AFTER`] consecutive attitude
    /// measurements with a gated scalar ([`Mekf::update_attitude`]).
    pub attitude_reacquired: u32,
}

/// The MEKF. About 150 scalars (≈0.6 KB in f32, the 9×9 covariance included), all in
/// the struct.
#[derive(Clone, Debug)]
pub struct Mekf<T> {
    config: MekfConfig<T>,
    x: Vector9<T>,
    q: Quaternion<T>,
    q_init: Quaternion<T>,
    /// Position given to the last (re-)initialisation: where a supervisor reset puts a
    /// position that has left its bound.
    p_init: Vector3<T>,
    r: Matrix3<T>,
    p: Matrix9<T>,
    gyro_sum: Vector3<T>,
    acc_sum: Vector3<T>,
    imu_count: u32,
    imu_time: T,
    gyro_latest: Vector3<T>,
    flying: bool,
    /// Consecutive ToF readings refused by the gate.
    tof_gated_run: u32,
    /// Balance of `update_position` calls with / without a gated scalar.
    position_gated_run: u32,
    /// ToF re-acquisitions with no plainly fused ToF reading in between.
    tof_reloss_run: u32,
    /// Consecutive attitude measurements with a gated scalar.
    att_gated_run: u32,
    /// Scalar updates since the last bound pass (which flushes tiny entries).
    unflushed: u32,
    stats: MekfStats,
}

fn bump(c: &mut u32) {
    *c = c.saturating_add(1);
}
