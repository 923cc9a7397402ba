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
//!   evaluated as `P − (k phᵀ + ph kᵀ) + s k kᵀ` (`ph = P h`, `s = hᵀ P h + r`; the
//!   exact expansion for any gain, no 9×9 temporary). Each entry rounds identically to
//!   its mirror, so P stays exactly symmetric (the firmware's symmetrisation is a no-op
//!   here). Bounds (firmware values): the diagonal to `[cov_min, cov_max]` =
//!   [1e-6, 100] after every scalar and every reset; off-diagonals below `cov_min · ε²`
//!   are flushed to zero (against subnormals, slow on most FPUs) and checked against
//!   `±cov_max` in the same pass; only if one is out of range or NaN does the full pass
//!   run (NaN → `cov_max`, clamp to `±cov_max`) — the same result as bounding every
//!   entry. The full pass also runs after every prediction. Scalars
//!   of one measurement are fused one after the other; the
//!   innovation of a later scalar includes the first-order effect `H_δ δ` of the attitude
//!   error not yet reset. After each measurement the attitude error is moved into `q`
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

/// A generated scalar measurement model: `h(x, R)`, writing ∂h/∂x.
type ScalarModel<T> = fn(&Vector9<T>, &Matrix3<T>, &mut [T; 9]) -> T;

/// Largest accepted |‖q‖ − 1| of a measured attitude ([`Mekf::update_attitude`]):
/// accepts a float-rounded or decompressed unit quaternion (cflib's packed full pose
/// keeps ≈1e-3), refuses a zero, scaled or garbage one.
pub const ATTITUDE_UNIT_TOLERANCE: f64 = 0.01;

/// Consecutive attitude measurements with a gated scalar after which the attitude is
/// re-acquired from the measurement (8: 80 ms of 100 Hz motion capture).
pub const ATTITUDE_REACQUIRE_AFTER: u32 = 8;

/// Gravity used by the prediction (m/s², the firmware's value; matches the generator).
const GRAVITY: f64 = 9.81;

/// Filter parameters. [`Default`] gives the Crazyflie firmware's values (CRAZYFLIE.md).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MekfConfig<T> {
    /// Prediction rate, Hz (firmware 100).
    pub predict_rate_hz: T,
    /// Process noise: horizontal acceleration, m/s² (0.5).
    pub proc_noise_acc_xy: T,
    /// Process noise: vertical acceleration, m/s² (1.0).
    pub proc_noise_acc_z: T,
    /// Process noise: velocity, m/s (0).
    pub proc_noise_vel: T,
    /// Process noise: position, m (0).
    pub proc_noise_pos: T,
    /// Process noise: attitude, rad (0).
    pub proc_noise_att: T,
    /// Gyro noise roll/pitch, rad/s (0.1).
    pub meas_noise_gyro_roll_pitch: T,
    /// Gyro noise yaw, rad/s (0.1).
    pub meas_noise_gyro_yaw: T,
    /// Initial standard deviation, horizontal position, m (100).
    pub init_std_xy: T,
    /// Initial standard deviation, height, m (1).
    pub init_std_z: T,
    /// Initial standard deviation, velocity, m/s (0.01).
    pub init_std_vel: T,
    /// Initial standard deviation, roll and pitch, rad (0.01).
    pub init_std_roll_pitch: T,
    /// Initial standard deviation, yaw, rad (0.01).
    pub init_std_yaw: T,
    /// Pull towards the initial attitude per prediction while not flying (0.001).
    pub attitude_reversion: T,
    /// Use only the body-z accelerometer while flying (firmware behaviour, true).
    pub thrust_only_when_flying: bool,
    /// Innovation gate in standard deviations (5; `T::INFINITY` disables gating).
    pub gate_sigma: T,
    /// Lower bound of the covariance diagonal (1e-6).
    pub cov_min: T,
    /// Upper bound of covariance entries (100).
    pub cov_max: T,
    /// Half field of view of the ToF cone, rad (0: the generated model `h = z / R22`).
    /// With a positive value the firmware's model is used instead: `h = z / cos(α')`,
    /// `α' = max(acos(R22) − half, 0)` (the nearest point of the cone), Jacobian on `z`
    /// only. The firmware uses 7.5° (VL53L1x: 15° field of view).
    pub tof_cone_half_angle: T,
    /// Largest accepted ToF range, m (4: the VL53L1x long-distance limit).
    pub tof_max_range: T,
    /// ToF is used only when `R22` (cosine of the tilt) exceeds this (0.1, firmware).
    pub tof_min_r22: T,
    /// Consecutive gated ToF readings after which the height is re-acquired (8, i.e.
    /// 0.2 s at the VL53L1x's 40 Hz; 0 disables). See the module docs. Cannot tell a
    /// lost estimate from a sensor that is persistently wrong: either way the ToF wins.
    pub tof_reacquire_after: u32,
    /// Height used by the flow model is clamped at ≥ this, m (0.1, firmware).
    pub flow_min_height: T,
    /// Largest accepted |flow| per axis in model pixels (30, i.e. 300 raw counts).
    pub flow_max_pixels: T,
    /// Largest accepted |position| component, m (1000).
    pub max_abs_position: T,
    /// State supervisor: re-initialise when a position component exceeds this, m (100,
    /// firmware; 0 or ∞ disables). See the module docs.
    pub supervisor_max_position: T,
    /// State supervisor: re-initialise when a body-velocity component exceeds this, m/s
    /// (10, firmware; 0 or ∞ disables). See the module docs.
    pub supervisor_max_velocity: T,
    /// State supervisor: re-initialise at the measured position when the balance of
    /// [`Mekf::update_position`] calls (+1 with a gated scalar, −1 without, never below
    /// 0) reaches this (20, i.e. ≥ 0.2 s of 100 Hz motion capture mostly gated; 0
    /// disables; not in the firmware). Cannot tell a lost estimate from a motion-capture
    /// system that is persistently wrong: the mocap wins.
    pub supervisor_gated_positions: u32,
    /// State supervisor: re-initialise after this many ToF height re-acquisitions in a
    /// row with no ToF reading fused in between without one (3; 0 disables; not in the
    /// firmware): the height is lost again at once, so the vertical velocity is wrong.
    /// A step in the floor re-acquires once and is then tracked: no reset.
    pub supervisor_tof_relosses: u32,
}

impl<T: Real> Default for MekfConfig<T> {
    fn default() -> Self {
        let f = T::from_f64;
        Self {
            predict_rate_hz: f(100.0),
            proc_noise_acc_xy: f(0.5),
            proc_noise_acc_z: f(1.0),
            proc_noise_vel: f(0.0),
            proc_noise_pos: f(0.0),
            proc_noise_att: f(0.0),
            meas_noise_gyro_roll_pitch: f(0.1),
            meas_noise_gyro_yaw: f(0.1),
            init_std_xy: f(100.0),
            init_std_z: f(1.0),
            init_std_vel: f(0.01),
            init_std_roll_pitch: f(0.01),
            init_std_yaw: f(0.01),
            attitude_reversion: f(0.001),
            thrust_only_when_flying: true,
            gate_sigma: f(5.0),
            cov_min: f(1e-6),
            cov_max: f(100.0),
            tof_cone_half_angle: f(0.0),
            tof_max_range: f(4.0),
            tof_min_r22: f(0.1),
            tof_reacquire_after: 8,
            flow_min_height: f(0.1),
            flow_max_pixels: f(30.0),
            max_abs_position: f(1000.0),
            supervisor_max_position: f(100.0),
            supervisor_max_velocity: f(10.0),
            supervisor_gated_positions: 20,
            supervisor_tof_relosses: 3,
        }
    }
}

impl<T: Real> MekfConfig<T> {
    fn validate(&self) -> Result<(), FilterError> {
        let nonneg = [
            self.proc_noise_acc_xy,
            self.proc_noise_acc_z,
            self.proc_noise_vel,
            self.proc_noise_pos,
            self.proc_noise_att,
            self.meas_noise_gyro_roll_pitch,
            self.meas_noise_gyro_yaw,
            self.tof_min_r22,
            self.flow_min_height,
            self.tof_cone_half_angle,
        ];
        let pos = [
            self.predict_rate_hz,
            self.init_std_xy,
            self.init_std_z,
            self.init_std_vel,
            self.init_std_roll_pitch,
            self.init_std_yaw,
            self.cov_min,
            self.cov_max,
            self.tof_max_range,
            self.flow_max_pixels,
            self.max_abs_position,
        ];
        let ok = nonneg.iter().all(|v| v.is_finite() && *v >= T::ZERO)
            && pos.iter().all(|v| v.is_finite() && *v > T::ZERO)
            && self.cov_min < self.cov_max
            && self.attitude_reversion >= T::ZERO
            && self.attitude_reversion < T::ONE
            && self.gate_sigma > T::ZERO
            && !self.gate_sigma.is_nan()
            && self.supervisor_max_position >= T::ZERO
            && self.supervisor_max_velocity >= T::ZERO;
        if ok {
            Ok(())
        } else {
            Err(FilterError::InvalidConfig)
        }
    }
}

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
    stats: MekfStats,
}

fn bump(c: &mut u32) {
    *c = c.saturating_add(1);
}

impl<T: Real> Mekf<T> {
    /// A placeholder, not a usable filter: every field zero (an invalid, all-zero
    /// configuration), for a `static` that [`Self::reinit`] initialises in place before
    /// any use. With it the ≈0.6 KB filter is never built on a stack (the Crazyflie's
    /// first estimator init runs on its 1.2 KB system task), and the static, all bytes
    /// zero, costs RAM in `.bss` but no flash for an initial value. Updates on the
    /// placeholder are not meaningful; the caller tracks whether `reinit` succeeded.
    pub const fn unset() -> Self {
        let z = T::ZERO;
        let v3 = Vector3::new(z, z, z);
        Self {
            config: MekfConfig {
                predict_rate_hz: z,
                proc_noise_acc_xy: z,
                proc_noise_acc_z: z,
                proc_noise_vel: z,
                proc_noise_pos: z,
                proc_noise_att: z,
                meas_noise_gyro_roll_pitch: z,
                meas_noise_gyro_yaw: z,
                init_std_xy: z,
                init_std_z: z,
                init_std_vel: z,
                init_std_roll_pitch: z,
                init_std_yaw: z,
                attitude_reversion: z,
                thrust_only_when_flying: false,
                gate_sigma: z,
                cov_min: z,
                cov_max: z,
                tof_cone_half_angle: z,
                tof_max_range: z,
                tof_min_r22: z,
                tof_reacquire_after: 0,
                flow_min_height: z,
                flow_max_pixels: z,
                max_abs_position: z,
                supervisor_max_position: z,
                supervisor_max_velocity: z,
                supervisor_gated_positions: 0,
                supervisor_tof_relosses: 0,
            },
            x: Matrix::from_rows([[z]; 9]),
            q: Quaternion::new(z, z, z, z),
            q_init: Quaternion::new(z, z, z, z),
            p_init: v3,
            r: Matrix::from_rows([[z; 3]; 3]),
            p: Matrix::from_rows([[z; 9]; 9]),
            gyro_sum: v3,
            acc_sum: v3,
            imu_count: 0,
            imu_time: z,
            gyro_latest: v3,
            flying: false,
            tof_gated_run: 0,
            position_gated_run: 0,
            tof_reloss_run: 0,
            att_gated_run: 0,
            stats: MekfStats {
                predictions: 0,
                fused: 0,
                gated: 0,
                rejected_non_finite: 0,
                rejected_out_of_range: 0,
                rejected_numeric: 0,
                tof_reacquired: 0,
                supervisor_resets: 0,
                attitude_reacquired: 0,
            },
        }
    }

    /// A filter at `position` (world, m) and `attitude` (body → world, normalised), at
    /// rest, with the configured initial covariance; flagged as flying. Returns the
    /// ≈0.6 KB (f32) struct by value: where stack is short (the Crazyflie's stabilizer
    /// task), build once and use [`Self::reinit`] in place.
    ///
    /// # Errors
    /// [`FilterError::InvalidConfig`] for an invalid configuration,
    /// [`FilterError::InvalidQuaternion`] for a zero/non-finite attitude,
    /// [`FilterError::NonFinite`] for a non-finite position.
    pub fn new(
        config: MekfConfig<T>,
        position: Vector3<T>,
        attitude: Quaternion<T>,
    ) -> Result<Self, FilterError> {
        let mut f = Self {
            config,
            x: Vector9::zeros(),
            q: Quaternion::identity(),
            q_init: Quaternion::identity(),
            p_init: Vector3::zeros(),
            r: Matrix3::identity(),
            p: Matrix9::zeros(),
            gyro_sum: Vector3::zeros(),
            acc_sum: Vector3::zeros(),
            imu_count: 0,
            imu_time: T::ZERO,
            gyro_latest: Vector3::zeros(),
            flying: true,
            tof_gated_run: 0,
            position_gated_run: 0,
            tof_reloss_run: 0,
            att_gated_run: 0,
            stats: MekfStats::default(),
        };
        f.reinit(&config, position, attitude)?;
        Ok(f)
    }

    /// Resets this filter in place to the state [`Self::new`] would build from the same
    /// arguments (configuration, state, covariance, IMU accumulator, counters, flying
    /// flag), without a second filter on the stack. All arguments are checked before
    /// anything is written: on error the filter is unchanged.
    ///
    /// # Errors
    /// As [`Self::new`].
    pub fn reinit(
        &mut self,
        config: &MekfConfig<T>,
        position: Vector3<T>,
        attitude: Quaternion<T>,
    ) -> Result<(), FilterError> {
        config.validate()?;
        let q = attitude
            .try_normalize()
            .ok_or(FilterError::InvalidQuaternion)?;
        if !position.is_finite() {
            return Err(FilterError::NonFinite);
        }
        self.config = *config;
        let c = &self.config;
        let sq = |s: T| s * s;
        let diag = [
            sq(c.init_std_xy),
            sq(c.init_std_xy),
            sq(c.init_std_z),
            sq(c.init_std_vel),
            sq(c.init_std_vel),
            sq(c.init_std_vel),
            sq(c.init_std_roll_pitch),
            sq(c.init_std_roll_pitch),
            sq(c.init_std_yaw),
        ];
        for (i, row) in self.p.data.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = if i == j { diag[i] } else { T::ZERO };
            }
        }
        for i in 0..9 {
            self.x[i] = T::ZERO;
        }
        self.x.set_fixed_rows::<3, 0>(&position);
        self.q = q;
        self.q_init = q;
        self.p_init = position;
        self.r = q.to_rotation_matrix();
        self.gyro_sum = Vector3::zeros();
        self.acc_sum = Vector3::zeros();
        self.imu_count = 0;
        self.imu_time = T::ZERO;
        self.gyro_latest = Vector3::zeros();
        self.flying = true;
        self.tof_gated_run = 0;
        self.position_gated_run = 0;
        self.tof_reloss_run = 0;
        self.att_gated_run = 0;
        self.stats = MekfStats::default();
        self.bound_covariance();
        Ok(())
    }

    /// Replaces the covariance (symmetrised and bounded). For tests and re-initialisation.
    pub fn set_covariance(&mut self, p: &Matrix9<T>) {
        self.p = *p;
        for i in 0..9 {
            for j in (i + 1)..9 {
                self.p.data[i][j] = (p.data[i][j] + p.data[j][i]) * T::HALF;
            }
        }
        self.bound_covariance();
    }

    /// Sets the body velocity (m/s), e.g. when starting from a known motion.
    pub fn set_velocity_body(&mut self, v: &Vector3<T>) -> Result<(), FilterError> {
        if !v.is_finite() {
            return Err(FilterError::NonFinite);
        }
        self.x.set_fixed_rows::<3, 3>(v);
        Ok(())
    }

    /// Flags whether the vehicle flies (selects the firmware's thrust-only prediction
    /// and disables attitude reversion).
    pub fn set_flying(&mut self, flying: bool) {
        self.flying = flying;
    }

    /// Configuration in use.
    pub fn config(&self) -> &MekfConfig<T> {
        &self.config
    }
    /// Position (world, m).
    pub fn position(&self) -> Vector3<T> {
        self.x.fixed_rows::<3, 0>()
    }
    /// Velocity (body, m/s).
    pub fn velocity_body(&self) -> Vector3<T> {
        self.x.fixed_rows::<3, 3>()
    }
    /// Velocity (world, m/s).
    pub fn velocity_world(&self) -> Vector3<T> {
        self.r * self.velocity_body()
    }
    /// Attitude (body → world).
    pub fn attitude(&self) -> Quaternion<T> {
        self.q
    }
    /// Rotation matrix of the attitude.
    pub fn rotation(&self) -> &Matrix3<T> {
        &self.r
    }
    /// Covariance of the error state (p, v, δ).
    pub fn covariance(&self) -> &Matrix9<T> {
        &self.p
    }
    /// Error-state vector (p, v, δ); δ is zero between measurements.
    pub fn state(&self) -> &Vector9<T> {
        &self.x
    }
    /// Counters.
    pub fn stats(&self) -> &MekfStats {
        &self.stats
    }

    /// Accumulates one IMU sample (gyro rad/s, specific force m/s², both body) covering
    /// `dt` seconds, and predicts when the accumulated time reaches the prediction
    /// period. Returns whether a prediction ran.
    ///
    /// # Errors
    /// Non-finite samples ([`FilterError::NonFinite`], counted) or a bad `dt`; nothing
    /// is accumulated then.
    pub fn add_imu(
        &mut self,
        gyro: &Vector3<T>,
        acc: &Vector3<T>,
        dt: T,
    ) -> Result<bool, FilterError> {
        check_dt(dt)?;
        if !gyro.is_finite() || !acc.is_finite() {
            bump(&mut self.stats.rejected_non_finite);
            return Err(FilterError::NonFinite);
        }
        self.gyro_sum += *gyro;
        self.acc_sum += *acc;
        self.imu_count = self.imu_count.saturating_add(1);
        self.imu_time += dt;
        self.gyro_latest = *gyro;
        let period = T::ONE / self.config.predict_rate_hz;
        if self.imu_time + dt * T::HALF >= period {
            let n = T::ONE / T::from_f64(f64::from(self.imu_count));
            let (g, a, t) = (self.gyro_sum * n, self.acc_sum * n, self.imu_time);
            self.gyro_sum = Vector3::zeros();
            self.acc_sum = Vector3::zeros();
            self.imu_count = 0;
            self.imu_time = T::ZERO;
            self.predict(&g, &a, t.min(T::ONE))?;
            return Ok(true);
        }
        Ok(false)
    }

    /// One prediction over `dt` with mean gyro `omega` (rad/s) and specific force `acc`
    /// (m/s²). Use [`Self::add_imu`] for the firmware's accumulate-and-predict scheme.
    ///
    /// # Errors
    /// Non-finite input or a bad `dt`; the state is unchanged then.
    pub fn predict(
        &mut self,
        omega: &Vector3<T>,
        acc: &Vector3<T>,
        dt: T,
    ) -> Result<(), FilterError> {
        check_dt(dt)?;
        if !omega.is_finite() || !acc.is_finite() {
            bump(&mut self.stats.rejected_non_finite);
            return Err(FilterError::NonFinite);
        }
        let a = if self.flying && self.config.thrust_only_when_flying {
            Vector3::new(T::ZERO, T::ZERO, acc[2])
        } else {
            *acc
        };
        let c = &self.config;
        let dt2 = dt * dt;
        let sq = |s: T| s * s;
        let qn = [
            sq(c.proc_noise_acc_xy * dt2 + c.proc_noise_vel * dt + c.proc_noise_pos),
            sq(c.proc_noise_acc_xy * dt2 + c.proc_noise_vel * dt + c.proc_noise_pos),
            sq(c.proc_noise_acc_z * dt2 + c.proc_noise_vel * dt + c.proc_noise_pos),
            sq(c.proc_noise_acc_xy * dt + c.proc_noise_vel),
            sq(c.proc_noise_acc_xy * dt + c.proc_noise_vel),
            sq(c.proc_noise_acc_z * dt + c.proc_noise_vel),
            sq(c.meas_noise_gyro_roll_pitch * dt + c.proc_noise_att),
            sq(c.meas_noise_gyro_roll_pitch * dt + c.proc_noise_att),
            sq(c.meas_noise_gyro_yaw * dt + c.proc_noise_att),
        ];
        let v = self.velocity_body();
        // Covariance first: F is evaluated at the prior (R, v).
        mekf_predict::predict_covariance(&self.r, &v, omega, &a, dt, &qn, &mut self.p);
        self.bound_covariance();
        let (p, vn, mut q) = propagate(&self.position(), &v, &self.q, omega, &a, dt);
        if !self.flying && self.config.attitude_reversion > T::ZERO {
            let k = self.config.attitude_reversion;
            let qi = if q.dot(&self.q_init) < T::ZERO {
                -self.q_init
            } else {
                self.q_init
            };
            let keep = T::ONE - k;
            q = Quaternion::new(
                keep * q.w + k * qi.w,
                keep * q.x + k * qi.x,
                keep * q.y + k * qi.y,
                keep * q.z + k * qi.z,
            )
            .normalize();
        }
        self.x.set_fixed_rows::<3, 0>(&p);
        self.x.set_fixed_rows::<3, 3>(&vn);
        self.q = q;
        self.r = q.to_rotation_matrix();
        bump(&mut self.stats.predictions);
        if !self.state_within_bounds() {
            self.supervisor_reset(None);
        }
        Ok(())
    }

    /// Whether the state is within the supervisor's bounds (a bound of 0 or ∞ is not
    /// checked) and the state and attitude are finite. The covariance is not checked: the
    /// bound pass at the end of every prediction leaves it finite (NaN → `cov_max`,
    /// clamped to ±`cov_max`, which the config check requires finite).
    fn state_within_bounds(&self) -> bool {
        let active = |b: T| b > T::ZERO && b.is_finite();
        let (bp, bv) = (
            self.config.supervisor_max_position,
            self.config.supervisor_max_velocity,
        );
        let mut ok = self.x.is_finite() && self.q.is_finite();
        for i in 0..3 {
            // A NaN component fails `<=` (and `is_finite` above).
            ok &= !active(bp) || self.x[i].abs() <= bp;
            ok &= !active(bv) || self.x[3 + i].abs() <= bv;
        }
        ok
    }

    /// The state supervisor's reset (module docs), in place, at `at` (a measured
    /// position) or else the current position. A position that is not finite or outside
    /// the bound goes back to the initial one (as the firmware's supervisor does):
    /// clamped onto the bound, a drifting estimate crossed it again at the next
    /// prediction and was reset on every prediction.
    /// Keeps the counters (plus one reset), the flying flag and the config. Out of line
    /// and cold: its copies (config, counters) stay off the stack of the common path.
    #[cold]
    #[inline(never)]
    fn supervisor_reset(&mut self, at: Option<Vector3<T>>) {
        let bp = self.config.supervisor_max_position;
        let bp = if bp > T::ZERO { bp } else { T::INFINITY };
        let mut pos = at.unwrap_or_else(|| self.position());
        if !pos.is_finite() || pos.amax() > bp {
            pos = self.p_init;
        }
        for i in 0..3 {
            pos[i] = pos[i].max(-bp).min(bp);
        }
        let q = self.q.try_normalize().unwrap_or_else(Quaternion::identity);
        let (stats, flying, config) = (self.stats, self.flying, self.config);
        // Cannot fail: the config was validated when set, q is normalised (or identity)
        // and pos is finite. Should it fail, leave the filter as it is.
        if self.reinit(&config, pos, q).is_ok() {
            self.stats = stats;
            self.flying = flying;
            bump(&mut self.stats.supervisor_resets);
            // The velocity is unknown, not "at rest" (`init_std_vel`, meant for a start on
            // the ground): with that prior every measurement after a divergence is gated
            // again. Its variance becomes the bound², so the next measurements set it.
            let bv = config.supervisor_max_velocity;
            if bv > T::ZERO && bv.is_finite() {
                for i in 3..6 {
                    self.p.data[i][i] = self.p.data[i][i].max(bv * bv);
                }
                self.bound_covariance();
            }
        }
    }

    /// Motion-capture position (world, m) with standard deviation `std` (m): three
    /// scalar updates, then the attitude reset.
    pub fn update_position(&mut self, pos: &Vector3<T>, std: T) -> [UpdateOutcome; 3] {
        if let Some(reason) = self.check_position(pos, std) {
            return [UpdateOutcome::Rejected(reason); 3];
        }
        let mut h = [T::ZERO; 9];
        let mut out = [UpdateOutcome::Fused; 3];
        let fns: [ScalarModel<T>; 3] = [
            mekf_position::position_x,
            mekf_position::position_y,
            mekf_position::position_z,
        ];
        for (i, f) in fns.iter().enumerate() {
            let pred = f(&self.x, &self.r, &mut h);
            let y = pos[i] - pred - self.pending_attitude(&h);
            out[i] = self.fuse(&h, y, std * std);
        }
        self.reset_attitude();
        if out.contains(&UpdateOutcome::Gated) {
            bump(&mut self.position_gated_run);
            let n = self.config.supervisor_gated_positions;
            if n > 0 && self.position_gated_run >= n {
                // Re-initialised at this measurement (checked finite and in range above).
                self.supervisor_reset(Some(*pos));
            }
        } else {
            self.position_gated_run = self.position_gated_run.saturating_sub(1);
        }
        out
    }

    /// The same measurement as [`Self::update_position`] fused as one 3-vector with a
    /// Cholesky solve of the innovation covariance (Joseph form; 3×9 temporaries on the
    /// stack, ≈0.4 KB in f32 — for comparison, not for the stabilizer task). The gate is applied to
    /// the Mahalanobis distance `d²` against `3 · gate_sigma²`.
    pub fn update_position_vector(&mut self, pos: &Vector3<T>, std: T) -> UpdateOutcome {
        if let Some(reason) = self.check_position(pos, std) {
            return UpdateOutcome::Rejected(reason);
        }
        let r = std * std;
        let y = *pos - self.position();
        let mut s: Matrix3<T> = self.p.fixed_view::<3, 3, 0, 0>();
        for i in 0..3 {
            s.data[i][i] += r;
        }
        let Some(chol) = Cholesky::new(&s) else {
            bump(&mut self.stats.rejected_numeric);
            return UpdateOutcome::Rejected(RejectReason::Numeric);
        };
        let d2 = y.dot(&chol.solve(&y));
        let gate = self.config.gate_sigma;
        if !(d2 <= T::from_f64(3.0) * gate * gate) {
            bump(&mut self.stats.gated);
            return UpdateOutcome::Gated;
        }
        // P Hᵀ = the first three columns of P (its first three rows, P symmetric);
        // Kᵀ = S⁻¹ (P Hᵀ)ᵀ. Joseph form expanded as in `fuse`:
        // P ← P − (K (P Hᵀ)ᵀ + P Hᵀ Kᵀ) + K S Kᵀ, upper triangle, then mirrored and
        // bounded. 3×9 temporaries only.
        let pht: Matrix<T, 3, 9> = Matrix::from_fn(|i, j| self.p.data[i][j]);
        let kt = chol.solve_matrix(&pht);
        let dx = kt.transpose() * y;
        if !(kt.is_finite() && dx.is_finite()) {
            bump(&mut self.stats.rejected_numeric);
            return UpdateOutcome::Rejected(RejectReason::Numeric);
        }
        let skt = s * kt;
        for i in 0..9 {
            for j in i..9 {
                let mut v = self.p.data[i][j];
                for m in 0..3 {
                    v += kt.data[m][i] * skt.data[m][j]
                        - (kt.data[m][i] * pht.data[m][j] + pht.data[m][i] * kt.data[m][j]);
                }
                self.p.data[i][j] = v;
            }
        }
        self.bound_covariance();
        self.x += dx;
        self.stats.fused = self.stats.fused.saturating_add(3);
        self.reset_attitude();
        UpdateOutcome::Fused
    }

    /// ToF range (m) along the body z axis, standard deviation `std` (m); see
    /// [`tof_std`] for the firmware's noise model.
    pub fn update_tof(&mut self, range: T, std: T) -> UpdateOutcome {
        if !range.is_finite() || !std.is_finite() || !(std > T::ZERO) {
            bump(&mut self.stats.rejected_non_finite);
            return UpdateOutcome::Rejected(RejectReason::NonFinite);
        }
        if range < T::ZERO
            || range > self.config.tof_max_range
            || self.r[(2, 2)] <= self.config.tof_min_r22
        {
            bump(&mut self.stats.rejected_out_of_range);
            return UpdateOutcome::Rejected(RejectReason::OutOfRange);
        }
        let mut h = [T::ZERO; 9];
        let mut pred = mekf_tof::tof(&self.x, &self.r, &mut h);
        if self.config.tof_cone_half_angle > T::ZERO {
            let r22 = self.r[(2, 2)].min(T::ONE);
            let alpha = (r22.acos() - self.config.tof_cone_half_angle).max(T::ZERO);
            let c = alpha.cos();
            h = [T::ZERO; 9];
            h[2] = T::ONE / c;
            pred = self.x[2] / c;
        }
        let y = range - pred - self.pending_attitude(&h);
        let mut out = self.fuse(&h, y, std * std);
        match out {
            UpdateOutcome::Fused => {
                self.tof_gated_run = 0;
                self.tof_reloss_run = 0;
            }
            UpdateOutcome::Gated => {
                bump(&mut self.tof_gated_run);
                let n = self.config.tof_reacquire_after;
                if n > 0 && self.tof_gated_run >= n {
                    self.tof_gated_run = 0;
                    self.reacquire_height();
                    bump(&mut self.stats.tof_reacquired);
                    // The state is unchanged, so h and y still hold; only P moved.
                    out = self.fuse(&h, y, std * std);
                    bump(&mut self.tof_reloss_run);
                    let m = self.config.supervisor_tof_relosses;
                    if m > 0 && self.tof_reloss_run >= m {
                        self.reset_attitude();
                        self.supervisor_reset(None);
                        return out;
                    }
                }
            }
            UpdateOutcome::Rejected(_) => {}
        }
        self.reset_attitude();
        out
    }

    /// Height taken as unknown again: `P_zz = init_std_z²`, the z row and column
    /// otherwise zero (a principal submatrix with a positive diagonal entry beside it:
    /// P stays positive semi-definite).
    fn reacquire_height(&mut self) {
        let v = self.config.init_std_z * self.config.init_std_z;
        for i in 0..9 {
            self.p.data[i][2] = T::ZERO;
            self.p.data[2][i] = T::ZERO;
        }
        self.p.data[2][2] = v;
        self.bound_covariance();
    }

    /// Optical flow: `dpx`, `dpy` model pixels (body axes, see [`crate::units`]) over
    /// `dt` seconds, standard deviation `std` (pixels); uses the latest gyro sample.
    /// Two scalar updates (x then y), then the attitude reset.
    pub fn update_flow(&mut self, dpx: T, dpy: T, std: T, dt: T) -> [UpdateOutcome; 2] {
        if !dpx.is_finite() || !dpy.is_finite() || !std.is_finite() || !(std > T::ZERO) {
            bump(&mut self.stats.rejected_non_finite);
            return [UpdateOutcome::Rejected(RejectReason::NonFinite); 2];
        }
        // On the ground the PMW3901 sees the floor from below its focus range and a
        // stuck or dark-floor sensor reports motion (crazyflie-firmware #617): flow is
        // refused while the vehicle is not flagged as flying, counted as out of range.
        let m = self.config.flow_max_pixels;
        if !self.flying
            || check_dt(dt).is_err()
            || dpx.abs() > m
            || dpy.abs() > m
            || self.r[(2, 2)] <= T::ZERO
        {
            bump(&mut self.stats.rejected_out_of_range);
            return [UpdateOutcome::Rejected(RejectReason::OutOfRange); 2];
        }
        let w = self.gyro_latest;
        let mut out = [UpdateOutcome::Fused; 2];
        let mut h = [T::ZERO; 9];
        for (i, meas) in [dpx, dpy].into_iter().enumerate() {
            let pz = self.x[2];
            let clamped = pz < self.config.flow_min_height;
            let z = pz.max(self.config.flow_min_height);
            let pred = if i == 0 {
                mekf_flow::flow_x(&self.x, &self.r, &w, z, dt, &mut h)
            } else {
                mekf_flow::flow_y(&self.x, &self.r, &w, z, dt, &mut h)
            };
            if clamped {
                h[2] = T::ZERO;
            }
            let y = meas - pred - self.pending_attitude(&h);
            out[i] = self.fuse(&h, y, std * std);
        }
        self.reset_attitude();
        out
    }

    /// Absolute height (world z, m) with standard deviation `std` (m): one scalar
    /// update of the position's z (the firmware's `MeasurementTypeAbsoluteHeight`,
    /// `kalmanCoreUpdateWithAbsoluteHeight`), then the attitude reset. Refused (counted)
    /// when non-finite, `std` ≤ 0, or |z| beyond `max_abs_position`.
    pub fn update_height(&mut self, z: T, std: T) -> UpdateOutcome {
        if let Some(reason) = self.check_position(&Vector3::new(T::ZERO, T::ZERO, z), std) {
            return UpdateOutcome::Rejected(reason);
        }
        let mut h = [T::ZERO; 9];
        let pred = mekf_position::position_z(&self.x, &self.r, &mut h);
        let y = z - pred - self.pending_attitude(&h);
        let out = self.fuse(&h, y, std * std);
        self.reset_attitude();
        out
    }

    /// Measured attitude `q_meas` (body → world, e.g. motion capture's full pose) with
    /// standard deviation `std` (rad) per axis of the attitude error: fused as a
    /// measurement of the error state's `δ`, not as Euler angles. The residual rotation
    /// in the body frame, `q⁻¹ ⊗ q_meas` (the MEKF's `q_true = q ⊗ exp(δ)`; sign chosen
    /// for the shorter rotation), becomes the rotation vector `δ_m` (exact log map, so
    /// large errors are not distorted; the firmware's `kalmanCoreUpdateWithPose` uses
    /// the small-angle `2·v/w`, a world-frame residual and the same `stdDevQuat`
    /// semantics); then three scalar updates with `h = e_δi`, innovation `δ_m,i − δ_i`,
    /// and one attitude reset.
    ///
    /// Refused (counted, nothing fused): a non-finite quaternion or `std`, `std` ≤ 0
    /// (non-finite), a quaternion whose norm differs from 1 by more than
    /// [`ATTITUDE_UNIT_TOLERANCE`] (zero included; out of range).
    ///
    /// Re-acquisition: the gate alone would lock out a vehicle whose attitude is far
    /// from the estimate (placed at 90° yaw with the initial 0.01 rad yaw prior: every
    /// yaw scalar is 100σ off). After [`ATTITUDE_REACQUIRE_AFTER`] consecutive
    /// measurements with a gated scalar the measured attitude is taken (counted in
    /// [`MekfStats::attitude_reacquired`]), as the ToF height and the position
    /// supervisor do: the external attitude reference wins.
    pub fn update_attitude(&mut self, q_meas: &Quaternion<T>, std: T) -> [UpdateOutcome; 3] {
        let finite = q_meas.is_finite() && std.is_finite() && std > T::ZERO;
        if !finite {
            bump(&mut self.stats.rejected_non_finite);
            return [UpdateOutcome::Rejected(RejectReason::NonFinite); 3];
        }
        let n = q_meas.norm();
        if !((n - T::ONE).abs() <= T::from_f64(ATTITUDE_UNIT_TOLERANCE)) {
            bump(&mut self.stats.rejected_out_of_range);
            return [UpdateOutcome::Rejected(RejectReason::OutOfRange); 3];
        }
        let qm = Quaternion::new(q_meas.w / n, q_meas.x / n, q_meas.y / n, q_meas.z / n);
        let mut res = self.q.conjugate() * qm;
        if res.w < T::ZERO {
            res = -res;
        }
        let v = Vector3::new(res.x, res.y, res.z);
        let s = v.norm();
        // Rotation vector: angle 2·atan2(|v|, w) about v/|v| (→ 2v as |v| → 0).
        let k = if s > T::ZERO {
            T::TWO * s.atan2(res.w) / s
        } else {
            T::TWO
        };
        let mut out = [UpdateOutcome::Fused; 3];
        for (i, o) in out.iter_mut().enumerate() {
            let mut h = [T::ZERO; 9];
            h[6 + i] = T::ONE;
            let y = k * v[i] - self.pending_attitude(&h);
            *o = self.fuse(&h, y, std * std);
        }
        self.reset_attitude();
        if out.contains(&UpdateOutcome::Gated) {
            bump(&mut self.att_gated_run);
            if self.att_gated_run >= ATTITUDE_REACQUIRE_AFTER {
                self.reacquire_attitude(&qm, std);
            }
        } else {
            self.att_gated_run = 0;
        }
        out
    }

    /// The attitude is lost (module docs of [`Self::update_attitude`]): take the
    /// measured one, attitude variances `max(std², cov_min)`, correlations with the other
    /// states dropped. The body-frame velocity is kept.
    #[cold]
    #[inline(never)]
    fn reacquire_attitude(&mut self, qm: &Quaternion<T>, std: T) {
        self.q = *qm;
        self.r = qm.to_rotation_matrix();
        for i in 6..9 {
            self.x[i] = T::ZERO;
            for j in 0..9 {
                self.p.data[i][j] = T::ZERO;
                self.p.data[j][i] = T::ZERO;
            }
            self.p.data[i][i] = (std * std).max(self.config.cov_min);
        }
        self.bound_covariance();
        self.att_gated_run = 0;
        bump(&mut self.stats.attitude_reacquired);
    }

    /// Yaw (rad) with standard deviation `std` (rad); the innovation is wrapped to
    /// (−π, π].
    pub fn update_yaw(&mut self, yaw: T, std: T) -> UpdateOutcome {
        if !yaw.is_finite() || !std.is_finite() || !(std > T::ZERO) {
            bump(&mut self.stats.rejected_non_finite);
            return UpdateOutcome::Rejected(RejectReason::NonFinite);
        }
        let mut h = [T::ZERO; 9];
        let pred = mekf_yaw::yaw(&self.x, &self.r, &mut h);
        let mut y = yaw - pred;
        // Wrap (one step suffices for |yaw| ≤ 3π; larger inputs are out of range).
        if y.abs() > T::from_f64(4.0) * T::PI {
            bump(&mut self.stats.rejected_out_of_range);
            return UpdateOutcome::Rejected(RejectReason::OutOfRange);
        }
        while y > T::PI {
            y -= T::TAU;
        }
        while y <= -T::PI {
            y += T::TAU;
        }
        let y = y - self.pending_attitude(&h);
        let out = self.fuse(&h, y, std * std);
        self.reset_attitude();
        out
    }

    fn check_position(&mut self, pos: &Vector3<T>, std: T) -> Option<RejectReason> {
        if !pos.is_finite() || !std.is_finite() || !(std > T::ZERO) {
            bump(&mut self.stats.rejected_non_finite);
            return Some(RejectReason::NonFinite);
        }
        if pos.amax() > self.config.max_abs_position {
            bump(&mut self.stats.rejected_out_of_range);
            return Some(RejectReason::OutOfRange);
        }
        None
    }

    /// `H_δ · δ`: the first-order change of h from the not-yet-reset attitude error.
    fn pending_attitude(&self, h: &[T; 9]) -> T {
        h[6] * self.x[6] + h[7] * self.x[7] + h[8] * self.x[8]
    }

    /// Scalar Joseph-form update with measurement row `h`, innovation `y`, variance `r`.
    fn fuse(&mut self, h: &[T; 9], y: T, r: T) -> UpdateOutcome {
        if !y.is_finite() {
            bump(&mut self.stats.rejected_non_finite);
            return UpdateOutcome::Rejected(RejectReason::NonFinite);
        }
        // P h as a sum of the rows of P for the non-zero h_j (P is exactly symmetric,
        // so row j is column j): contiguous 9-wide rows, no work for the zeros of h.
        let mut ph = [T::ZERO; 9];
        for (hj, row) in h.iter().zip(&self.p.data) {
            if *hj != T::ZERO {
                for (a, p) in ph.iter_mut().zip(row) {
                    *a += *p * *hj;
                }
            }
        }
        let mut s = r;
        for j in 0..9 {
            s += h[j] * ph[j];
        }
        if !(s.is_finite() && s > T::ZERO) {
            bump(&mut self.stats.rejected_numeric);
            return UpdateOutcome::Rejected(RejectReason::Numeric);
        }
        let gate = self.config.gate_sigma;
        if !(y * y <= gate * gate * s) {
            bump(&mut self.stats.gated);
            return UpdateOutcome::Gated;
        }
        // A subnormal s (e.g. a tiny std with a tiny flow interval) passes the checks
        // above but overflows 1/s or the gain: refuse before anything is written.
        let inv = T::ONE / s;
        let mut k = [T::ZERO; 9];
        let mut dx = [T::ZERO; 9];
        let mut finite = true;
        for i in 0..9 {
            k[i] = ph[i] * inv;
            dx[i] = k[i] * y;
            finite &= k[i].is_finite() && dx[i].is_finite();
        }
        if !finite {
            bump(&mut self.stats.rejected_numeric);
            return UpdateOutcome::Rejected(RejectReason::Numeric);
        }
        // Joseph form (I − k hᵀ) P (I − k hᵀ)ᵀ + r k kᵀ, expanded with P h = ph and
        // hᵀ P h + r = s: P ← P − (k phᵀ + ph kᵀ) + s k kᵀ. The expansion holds for any
        // gain k (it is not the short form P − k phᵀ, which needs k = ph / s exactly),
        // and each entry is written so that (i, j) and (j, i) round identically
        // (k_i ph_j + ph_i k_j and k_i k_j are symmetric under the swap): P stays
        // exactly symmetric without a mirror pass, and full 9-wide rows vectorise.
        // Bounds in the same pass: the subnormal flush as a select, the ±cov_max/NaN
        // check as a flag (the full pass runs if it fails), the diagonal rule after.
        let (lo, hi, tiny) = self.bounds();
        // Same entries, bit for bit, either way (`joseph_paths_are_bit_identical`): full
        // rows vectorise on the host; the Cortex-M4 has no SIMD for f32, so there the
        // upper triangle and a mirror store do 45 entries' arithmetic instead of 81.
        let in_bounds = if cfg!(target_arch = "arm") {
            joseph_upper_mirror(&mut self.p, &k, &ph, s, (lo, hi, tiny))
        } else {
            joseph_full_rows(&mut self.p, &k, &ph, s, (lo, hi, tiny))
        };
        if !in_bounds {
            self.bound_covariance();
        }
        for i in 0..9 {
            self.x[i] += dx[i];
        }
        bump(&mut self.stats.fused);
        UpdateOutcome::Fused
    }

    /// Moves δ into the quaternion and corrects the covariance (no-op for δ = 0).
    fn reset_attitude(&mut self) {
        let d = self.x.fixed_rows::<3, 6>();
        if d[0] == T::ZERO && d[1] == T::ZERO && d[2] == T::ZERO {
            return;
        }
        self.q = (self.q * Quaternion::exp(&d)).normalize();
        self.r = self.q.to_rotation_matrix();
        mekf_reset::reset_covariance(&d, &mut self.p);
        // Only the attitude columns (upper triangle, j ≥ 6) changed: mirror those and
        // bound them as in `fuse`.
        let (lo, hi, tiny) = self.bounds();
        let mut in_bounds = true;
        for j in 6..9 {
            for i in 0..j {
                let v = self.p.data[i][j];
                let a = v.abs();
                in_bounds &= a <= hi;
                let v = if a < tiny { T::ZERO } else { v };
                self.p.data[i][j] = v;
                self.p.data[j][i] = v;
            }
            self.p.data[j][j] = bound_diag(self.p.data[j][j], lo, hi);
        }
        if !in_bounds {
            self.bound_covariance();
        }
        self.x.set_fixed_rows::<3, 6>(&Vector3::zeros());
    }

    /// `(cov_min, cov_max, tiny)`: the bounds of the module docs; off-diagonal entries
    /// below `tiny = cov_min · ε²` are set to zero: their correlation coefficient is
    /// below ε², and left alone they decay into subnormal numbers, which are 10–100×
    /// slower on most FPUs.
    #[inline]
    fn bounds(&self) -> (T, T, T) {
        let (lo, hi) = (self.config.cov_min, self.config.cov_max);
        (lo, hi, lo * T::EPSILON * T::EPSILON)
    }

    /// Bounds (see the module docs) on the whole matrix.
    ///
    /// A variance above `cov_max` scales its whole row and column by `√(cov_max/P_ii)`
    /// (the congruence `D P D`, which keeps `P` positive semi-definite) instead of
    /// clamping the diagonal entry alone as the firmware does: the entry-wise clamp left
    /// correlations above 1 after a long outage (crazyflie-firmware #320), and a fused
    /// z position then moved x by metres. Every off-diagonal entry is also held to
    /// `|P_ij| ≤ √(P_ii P_jj)` (a correlation of at most 1). Both are no-ops on the
    /// covariance of a normal flight.
    fn bound_covariance(&mut self) {
        let (lo, hi, tiny) = self.bounds();
        let mut scale = [T::ONE; 9];
        let mut scaled = false;
        for (i, s) in scale.iter_mut().enumerate() {
            let d = self.p.data[i][i];
            if d > hi && d.is_finite() {
                *s = (hi / d).sqrt();
                scaled = true;
            }
        }
        if scaled {
            for (i, row) in self.p.data.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    *v = *v * scale[i] * scale[j];
                }
            }
        }
        for i in 0..9 {
            self.p.data[i][i] = bound_diag(self.p.data[i][i], lo, hi);
        }
        for i in 0..9 {
            for j in (i + 1)..9 {
                let mut b = bound_off(self.p.data[i][j], hi, tiny);
                let limit2 = self.p.data[i][i] * self.p.data[j][j];
                if b * b > limit2 {
                    b = limit2.sqrt().copysign(b);
                }
                self.p.data[i][j] = b;
                self.p.data[j][i] = b;
            }
        }
    }
}

/// The expanded Joseph update of `fuse` over full rows; returns whether every entry is
/// within `±hi` (false for NaN). Needs a symmetric `p`; keeps it exactly symmetric.
#[inline(always)]
fn joseph_full_rows<T: Real>(
    p: &mut Matrix9<T>,
    k: &[T; 9],
    ph: &[T; 9],
    s: T,
    (lo, hi, tiny): (T, T, T),
) -> bool {
    let mut in_bounds = true;
    for (i, row) in p.data.iter_mut().enumerate() {
        let (ki, phi) = (k[i], ph[i]);
        for ((p, kj), phj) in row.iter_mut().zip(k).zip(ph) {
            let v = *p - (ki * *phj + phi * *kj) + (ki * *kj) * s;
            let a = v.abs();
            // False for NaN too.
            in_bounds &= a <= hi;
            *p = if a < tiny { T::ZERO } else { v };
        }
        row[i] = bound_diag(row[i], lo, hi);
    }
    in_bounds
}

/// [`joseph_full_rows`] on the upper triangle, mirrored: the same value in every entry
/// (each entry's expression is symmetric under the swap of i and j, and IEEE addition
/// and multiplication commute).
#[inline(always)]
fn joseph_upper_mirror<T: Real>(
    p: &mut Matrix9<T>,
    k: &[T; 9],
    ph: &[T; 9],
    s: T,
    (lo, hi, tiny): (T, T, T),
) -> bool {
    let mut in_bounds = true;
    for i in 0..9 {
        let (ki, phi) = (k[i], ph[i]);
        let d = p.data[i][i] - (ki * ph[i] + phi * k[i]) + (ki * k[i]) * s;
        in_bounds &= d.abs() <= hi;
        p.data[i][i] = bound_diag(if d.abs() < tiny { T::ZERO } else { d }, lo, hi);
        for j in (i + 1)..9 {
            let v = p.data[i][j] - (ki * ph[j] + phi * k[j]) + (ki * k[j]) * s;
            let a = v.abs();
            in_bounds &= a <= hi;
            let v = if a < tiny { T::ZERO } else { v };
            p.data[i][j] = v;
            p.data[j][i] = v;
        }
    }
    in_bounds
}

/// A diagonal entry bounded to `[lo, hi]`; NaN becomes `hi` (the firmware's rule).
/// Common case first: two comparisons; NaN fails every comparison and ends in the
/// last branch.
#[inline(always)]
fn bound_diag<T: Real>(d: T, lo: T, hi: T) -> T {
    if d >= lo && d <= hi {
        d
    } else if d > hi {
        hi
    } else if d < lo {
        lo
    } else {
        hi
    }
}

/// An off-diagonal entry clamped to `±hi` (NaN → `hi`), zero below `tiny` in magnitude.
#[inline(always)]
fn bound_off<T: Real>(v: T, hi: T, tiny: T) -> T {
    let a = v.abs();
    if a <= hi && a >= tiny {
        v
    } else if a < tiny {
        T::ZERO
    } else if v > T::ZERO {
        hi
    } else if v < T::ZERO {
        -hi
    } else {
        hi
    }
}

/// The mean prediction of the MEKF (the model derived in `codegen/rfr_codegen/mekf.py`):
/// position `p` (world), body velocity `v`, attitude `q`, mean rate `omega` and the
/// specific force `acc` used (body) over `dt`; returns `(p⁺, v⁺, q⁺)`.
pub fn propagate<T: Real>(
    p: &Vector3<T>,
    v: &Vector3<T>,
    q: &Quaternion<T>,
    omega: &Vector3<T>,
    acc: &Vector3<T>,
    dt: T,
) -> (Vector3<T>, Vector3<T>, Quaternion<T>) {
    let r = q.to_rotation_matrix();
    let g = T::from_f64(GRAVITY);
    let dt2 = dt * dt;
    let s = *v * dt + *acc * (dt2 * T::HALF);
    let mut pn = *p + r * s;
    pn[2] -= g * dt2 * T::HALF;
    let up_body = Vector3::new(r[(2, 0)], r[(2, 1)], r[(2, 2)]);
    let vn = *v + (*acc - omega.cross(v) - up_body * g) * dt;
    (pn, vn, q.integrate(omega, dt))
}

/// The firmware's ToF standard deviation (m) for a range `d` (m):
/// `0.0025 (1 + exp(k (d − 2.5)))` with `k = ln(0.2 / 0.0025) / (4 − 2.5)` — std 0.0025 m
/// near, growing to 0.2 m at 4 m (the VL53L1x driver's exponential model).
pub fn tof_std<T: Real>(d: T) -> T {
    // k = ln(80) / 1.5
    let k = T::from_f64(2.921_351_089_782_587);
    T::from_f64(0.0025) * (T::ONE + (k * (d - T::from_f64(2.5))).exp())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Everything observable of a filter, for bit-exact comparison.
    fn snapshot(f: &Mekf<f32>) -> ([f32; 9], [[f32; 9]; 9], [f32; 4], MekfStats) {
        let q = f.attitude();
        let mut x = [0.0; 9];
        for i in 0..9 {
            x[i] = f.state()[i];
        }
        (x, f.covariance().data, [q.w, q.x, q.y, q.z], *f.stats())
    }

    fn run(f: &mut Mekf<f32>, steps: usize) {
        let g = Vector3::new(0.01, -0.02, 0.005);
        let a = Vector3::new(0.1, -0.05, 9.9);
        for k in 0..steps {
            f.add_imu(&g, &a, 0.002).unwrap();
            if k % 10 == 0 {
                f.update_tof(1.0, 0.01);
                f.update_flow(0.3, -0.2, 0.25, 0.01);
            }
            if k % 25 == 0 {
                f.update_position(&Vector3::new(0.05, 0.1, 1.0), 0.01);
            }
        }
    }

    #[test]
    fn reinit_equals_new() {
        let cfg = MekfConfig::<f32> {
            proc_noise_acc_xy: 1.5,
            init_std_xy: 0.02,
            ..MekfConfig::default()
        };
        let (p0, q0) = (
            Vector3::new(0.5, -0.3, 1.0),
            Quaternion::from_axis_angle(&Vector3::new(0.0, 0.0, 1.0), 0.4),
        );
        // A used filter with another configuration, an accumulator half full, counters
        // non-zero and the flying flag cleared.
        let mut used = Mekf::new(
            MekfConfig::default(),
            Vector3::zeros(),
            Quaternion::identity(),
        )
        .unwrap();
        run(&mut used, 333);
        used.set_flying(false);
        used.update_tof(f32::NAN, 0.01);
        used.add_imu(&Vector3::zeros(), &Vector3::new(0.0, 0.0, 9.81), 0.002)
            .unwrap();
        used.reinit(&cfg, p0, q0).unwrap();
        let mut fresh = Mekf::new(cfg, p0, q0).unwrap();
        assert_eq!(snapshot(&used), snapshot(&fresh));
        assert_eq!(used.config(), fresh.config());
        // Same future: accumulator, flying flag and initial attitude were reset too.
        run(&mut used, 500);
        run(&mut fresh, 500);
        assert_eq!(snapshot(&used), snapshot(&fresh));
        used.set_flying(false);
        fresh.set_flying(false);
        run(&mut used, 100);
        run(&mut fresh, 100);
        assert_eq!(snapshot(&used), snapshot(&fresh));
    }

    #[test]
    fn reinit_with_bad_arguments_leaves_filter_unchanged() {
        let mut f = Mekf::new(
            MekfConfig::<f32>::default(),
            Vector3::zeros(),
            Quaternion::identity(),
        )
        .unwrap();
        run(&mut f, 120);
        let before = snapshot(&f);
        let bad_cfg = MekfConfig {
            cov_min: -1.0,
            ..MekfConfig::default()
        };
        let q = Quaternion::identity();
        assert_eq!(
            f.reinit(&bad_cfg, Vector3::zeros(), q),
            Err(FilterError::InvalidConfig)
        );
        assert_eq!(
            f.reinit(
                &MekfConfig::default(),
                Vector3::zeros(),
                Quaternion::new(0.0, 0.0, 0.0, 0.0)
            ),
            Err(FilterError::InvalidQuaternion)
        );
        assert_eq!(
            f.reinit(&MekfConfig::default(), Vector3::new(f32::NAN, 0.0, 0.0), q),
            Err(FilterError::NonFinite)
        );
        assert_eq!(snapshot(&f), before);
    }

    /// A symmetric positive definite 9×9 with correlations (deterministic).
    fn correlated_covariance() -> Matrix9<f64> {
        let a = Matrix9::from_fn(|i, j| (((i * 7 + j * 3) % 11) as f64 - 5.0) * 0.02);
        a * a.transpose() + Matrix9::identity() * 0.01
    }

    #[test]
    fn scalar_update_is_the_joseph_form_and_exactly_symmetric() {
        let mut f = Mekf::new(
            MekfConfig::<f64>::default(),
            Vector3::zeros(),
            Quaternion::identity(),
        )
        .unwrap();
        let p0 = correlated_covariance();
        f.set_covariance(&p0);
        let h = [0.0, 0.3, 1.2, 0.0, 0.0, 0.0, -0.4, 0.0, 0.0];
        let (y, r) = (0.05, 0.01);
        assert_eq!(f.fuse(&h, y, r), UpdateOutcome::Fused);
        // Dense reference: k = P h / s, (I − k hᵀ) P (I − k hᵀ)ᵀ + r k kᵀ.
        let hv = Vector9::from_fn(|i, _| h[i]);
        let ph = p0 * hv;
        let s = hv.dot(&ph) + r;
        let k = ph * (1.0 / s);
        let a = Matrix9::from_fn(|i, j| f64::from(u8::from(i == j)) - k[i] * h[j]);
        let reference = a.sandwich(&p0) + (k * k.transpose()) * r;
        let p = f.covariance();
        for i in 0..9 {
            assert!(
                (f.state()[i] - k[i] * y).abs() < crate::tolerances::JOSEPH_VS_DENSE,
                "x{i}"
            );
            for j in 0..9 {
                assert!(
                    (p[(i, j)] - reference[(i, j)]).abs() < crate::tolerances::JOSEPH_VS_DENSE,
                    "P({i},{j}) {} vs {}",
                    p[(i, j)],
                    reference[(i, j)]
                );
                assert_eq!(p.data[i][j].to_bits(), p.data[j][i].to_bits());
            }
        }
    }

    /// The host and the Cortex-M4 run different loops of the same Joseph update; they
    /// must give the same bits (the on-target golden cases pin the M4's results to the
    /// host's).
    #[test]
    fn joseph_paths_are_bit_identical() {
        let base = correlated_covariance();
        let mut seed = 0x2545_f491_u32;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            f64::from(seed) / f64::from(u32::MAX) - 0.5
        };
        for case in 0..200 {
            let mut k = [0.0; 9];
            let mut ph = [0.0; 9];
            for i in 0..9 {
                k[i] = next() * 2.0;
                ph[i] = next() * 3.0;
            }
            let s = 0.1 + next().abs();
            let bounds = (1e-6, 100.0, 1e-6 * f64::EPSILON * f64::EPSILON);
            let (mut a, mut b) = (base, base);
            if case % 7 == 0 {
                a.data[2][5] = 1e3; // out of range: both must report it
                a.data[5][2] = 1e3;
                b = a;
            }
            let ra = joseph_full_rows(&mut a, &k, &ph, s, bounds);
            let rb = joseph_upper_mirror(&mut b, &k, &ph, s, bounds);
            assert_eq!(ra, rb, "case {case}: in-bounds flags differ");
            for i in 0..9 {
                for j in 0..9 {
                    assert_eq!(
                        a.data[i][j].to_bits(),
                        b.data[i][j].to_bits(),
                        "case {case} ({i},{j})"
                    );
                }
            }
        }
    }

    #[test]
    fn scalar_update_falls_back_to_the_full_bound_pass() {
        let mut f = Mekf::new(
            MekfConfig::<f64>::default(),
            Vector3::zeros(),
            Quaternion::identity(),
        )
        .unwrap();
        f.set_covariance(&correlated_covariance());
        // A corrupted P (as after a bit flip): NaN and an out-of-range off-diagonal in
        // entries that a ToF-like row (h = e_z) leaves alone.
        f.p.data[3][4] = f64::NAN;
        f.p.data[4][3] = f64::NAN;
        f.p.data[0][1] = -1e3;
        f.p.data[1][0] = -1e3;
        f.p.data[5][5] = 1e-9;
        let mut h = [0.0; 9];
        h[2] = 1.0;
        assert_eq!(f.fuse(&h, 0.01, 1e-4), UpdateOutcome::Fused);
        let (lo, hi) = (f.config.cov_min, f.config.cov_max);
        let p = f.covariance();
        // NaN becomes +cov_max, −1e3 is clamped to −cov_max; both are then held to a
        // correlation of at most 1.
        let limit = |i: usize, j: usize| (p.data[i][i] * p.data[j][j]).sqrt().min(hi);
        assert_eq!(p.data[3][4], limit(3, 4), "NaN becomes the positive bound");
        assert_eq!(p.data[0][1], -limit(0, 1), "clamped to the negative bound");
        assert_eq!(p.data[5][5], lo, "diagonal floor");
        for i in 0..9 {
            for j in 0..9 {
                assert_eq!(p.data[i][j].to_bits(), p.data[j][i].to_bits());
            }
        }
    }

    /// Found by fuzzing: a std of 2.7e-21 px with a subnormal flow interval gives a
    /// positive, finite but subnormal innovation variance whose inverse overflows; the
    /// gain was ∞ and the state became NaN. Now refused as numeric, state unchanged.
    #[test]
    fn subnormal_innovation_variance_is_refused() {
        let mut f = Mekf::new(
            MekfConfig::<f32>::default(),
            Vector3::new(0.0, 0.0, 1.0),
            Quaternion::identity(),
        )
        .unwrap();
        let x0 = *f.state();
        let out = f.update_flow(0.0, 2.2e-9, 2.7e-21, 1e-40);
        // x: refused; y: its innovation is far outside the gate of that tiny variance.
        assert_eq!(
            out,
            [
                UpdateOutcome::Rejected(RejectReason::Numeric),
                UpdateOutcome::Gated
            ]
        );
        assert_eq!(*f.state(), x0);
        assert_eq!(f.stats().rejected_numeric, 1);
        assert!(f.covariance().is_finite());
    }

    /// Yaw of a quaternion (rad).
    fn yaw_of(q: &Quaternion<f64>) -> f64 {
        q.to_euler().2
    }

    #[test]
    fn attitude_measurement_pulls_the_attitude() {
        let mut f = Mekf::<f64>::new(
            MekfConfig::default(),
            Vector3::zeros(),
            Quaternion::identity(),
        )
        .unwrap();
        // Widen the attitude prior so that the measurement dominates.
        let mut p = *f.covariance();
        for i in 6..9 {
            p.data[i][i] = 0.1;
        }
        f.set_covariance(&p);
        // 0.3 rad about z and 0.1 rad about x: not a small angle, no gating.
        let qm = Quaternion::from_euler(0.1, 0.0, 0.3);
        for _ in 0..20 {
            let out = f.update_attitude(&qm, 0.01);
            assert_eq!(out, [UpdateOutcome::Fused; 3]);
        }
        let e = f.attitude().conjugate() * qm;
        let err = 2.0 * linalg::Real::acos(e.w.abs().min(1.0));
        assert!(err < 1e-3, "attitude error after 20 updates: {err} rad");
        assert!((yaw_of(&f.attitude()) - 0.3).abs() < 1e-3);
        // The attitude variance shrank towards the measurement's.
        assert!(f.covariance().data[8][8] < 1e-3);
        // q and −q are the same attitude: no jump.
        let before = f.attitude();
        f.update_attitude(&(-qm), 0.01);
        assert!(f.attitude().dot(&before).abs() > 1.0 - 1e-9);
    }

    #[test]
    fn height_measurement_pulls_z() {
        let mut f = Mekf::<f64>::new(
            MekfConfig::default(),
            Vector3::zeros(),
            Quaternion::identity(),
        )
        .unwrap();
        assert_eq!(f.update_height(0.8, 0.05), UpdateOutcome::Fused);
        assert!((f.position()[2] - 0.8).abs() < 0.01, "{}", f.position()[2]);
        assert_eq!(f.position()[0], 0.0);
    }

    #[test]
    fn bad_attitude_and_height_are_refused_and_counted() {
        let mut f = Mekf::<f32>::new(
            MekfConfig::default(),
            Vector3::zeros(),
            Quaternion::identity(),
        )
        .unwrap();
        let snap = snapshot(&f);
        let nf = RejectReason::NonFinite;
        let oor = RejectReason::OutOfRange;
        let q = Quaternion::<f32>::identity();
        let cases: [(Quaternion<f32>, f32, RejectReason); 6] = [
            (Quaternion::new(0.0, 0.0, 0.0, 0.0), 0.01, oor),
            (Quaternion::new(2.0, 0.0, 0.0, 0.0), 0.01, oor),
            (Quaternion::new(f32::NAN, 0.0, 0.0, 0.0), 0.01, nf),
            (Quaternion::new(1.0, f32::INFINITY, 0.0, 0.0), 0.01, nf),
            (q, -0.01, nf),
            (q, 0.0, nf),
        ];
        for (qm, std, why) in cases {
            assert_eq!(
                f.update_attitude(&qm, std),
                [UpdateOutcome::Rejected(why); 3]
            );
        }
        for (z, std, why) in [
            (f32::NAN, 0.1, nf),
            (1.0, -0.1, nf),
            (1.0, f32::NAN, nf),
            (1e6, 0.1, oor),
        ] {
            assert_eq!(f.update_height(z, std), UpdateOutcome::Rejected(why));
        }
        let st = f.stats();
        assert_eq!(st.rejected_non_finite, 4 + 3);
        assert_eq!(st.rejected_out_of_range, 2 + 1);
        assert_eq!(st.fused, 0);
        // Nothing but the counters changed.
        let after = snapshot(&f);
        assert_eq!((after.0, after.1, after.2), (snap.0, snap.1, snap.2));
    }

    #[test]
    fn far_attitude_is_reacquired_not_locked_out() {
        let mut f = Mekf::<f64>::new(
            MekfConfig::default(),
            Vector3::zeros(),
            Quaternion::identity(),
        )
        .unwrap();
        // 1.5 rad of yaw against the 0.01 rad prior: gated.
        let qm = Quaternion::from_euler(0.0, 0.0, 1.5);
        for k in 1..ATTITUDE_REACQUIRE_AFTER {
            let out = f.update_attitude(&qm, 0.01);
            assert!(out.contains(&UpdateOutcome::Gated), "update {k}: {out:?}");
            assert_eq!(f.stats().attitude_reacquired, 0);
        }
        f.update_attitude(&qm, 0.01);
        assert_eq!(f.stats().attitude_reacquired, 1);
        assert!((yaw_of(&f.attitude()) - 1.5).abs() < 1e-9);
        // From now on it is tracked: the next measurement fuses.
        assert_eq!(f.update_attitude(&qm, 0.01), [UpdateOutcome::Fused; 3]);
    }
}
