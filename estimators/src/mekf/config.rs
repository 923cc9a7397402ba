//! The filter's configuration and its validation.

use crate::error::FilterError;
use linalg::Real;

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
    /// [`Mekf::update_position`](super::Mekf::update_position) calls (+1 with a gated
    /// scalar, −1 without, never below 0) reaches this (20, i.e. ≥ 0.2 s of 100 Hz
    /// motion capture mostly gated; 0 disables; not in the firmware). Cannot tell a lost estimate from a motion-capture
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
    pub(super) fn validate(&self) -> Result<(), FilterError> {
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
