//! The `rfr.*` parameters and the `rfr` log: their `#[no_mangle]` statics and access.

use super::*;

/// Tunable parameters, registered by the C glue as the firmware params `rfr.*`
/// (the param task writes the floats; the controller reads them with volatile loads once
/// per run, validates and applies them). Estimator noise values apply at
/// `estimator_init` or when `est_reset` is set to 1.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RfrParams {
    /// Position gain, x and y (1/s²).
    pub kp_xy: f32,
    /// Position gain, z (1/s²).
    pub kp_z: f32,
    /// Velocity gain, x and y (1/s).
    pub kd_xy: f32,
    /// Velocity gain, z (1/s).
    pub kd_z: f32,
    /// Position integral gain, x and y (1/s³).
    pub ki_xy: f32,
    /// Position integral gain, z (1/s³).
    pub ki_z: f32,
    /// Attitude gain, roll and pitch (N·m/rad).
    pub kr_xy: f32,
    /// Attitude gain, yaw (N·m/rad).
    pub kr_z: f32,
    /// Rate gain, roll and pitch (N·m·s/rad).
    pub kw_xy: f32,
    /// Rate gain, yaw (N·m·s/rad).
    pub kw_z: f32,
    /// Attitude integral gain, roll and pitch.
    pub ki_att_xy: f32,
    /// Attitude integral gain, yaw.
    pub ki_att_z: f32,
    /// Vehicle mass (kg), in (0, 1].
    pub mass: f32,
    /// MEKF process noise, horizontal acceleration (m/s²).
    pub est_acc_xy: f32,
    /// MEKF process noise, vertical acceleration (m/s²).
    pub est_acc_z: f32,
    /// MEKF gyro noise (rad/s).
    pub est_gyro: f32,
    /// Write 1 to re-initialise the estimator (at its current position, level) with
    /// the noise values; ignored before `estimator_init`.
    pub est_reset: u8,
}

impl RfrParams {
    /// The twelve controller gains, in declaration order (`kp_xy` … `ki_att_z`).
    #[inline]
    pub fn gains(&self) -> [f32; 12] {
        [
            self.kp_xy,
            self.kp_z,
            self.kd_xy,
            self.kd_z,
            self.ki_xy,
            self.ki_z,
            self.kr_xy,
            self.kr_z,
            self.kw_xy,
            self.kw_z,
            self.ki_att_xy,
            self.ki_att_z,
        ]
    }
}

/// Log values, registered by the C glue as the firmware log group `rfr`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RfrLog {
    /// Commanded collective thrust (N).
    pub thrust: f32,
    /// Commanded torque x (N·m).
    pub torque_x: f32,
    /// Commanded torque y (N·m).
    pub torque_y: f32,
    /// Commanded torque z (N·m).
    pub torque_z: f32,
    /// Motor forces M1..M4 (N) of the firmware's power distribution (its motor order).
    pub m1: f32,
    /// M2 (N).
    pub m2: f32,
    /// M3 (N).
    pub m3: f32,
    /// M4 (N).
    pub m4: f32,
    /// Controller runs.
    pub ctrl_runs: u32,
    /// Controller steps rejected (bad state / setpoint) plus calls with null inputs.
    pub ctrl_faults: u32,
    /// Parameter sets rejected (non-finite, negative gain, bad mass or noise).
    pub param_rejects: u32,
    /// MEKF predictions.
    pub est_predictions: u32,
    /// Scalar measurements fused.
    pub est_fused: u32,
    /// Scalars refused by the innovation gate.
    pub est_gated: u32,
    /// Inputs refused by the MEKF (non-finite, out of range, numeric).
    pub est_rejected: u32,
    /// ABI-level estimator faults: non-finite IMU entries, non-finite estimate.
    pub est_faults: u32,
    /// Queue entries of types rfr does not use (all of them, the four below included).
    pub est_ignored: u32,
    /// Ignored `MeasurementTypeTDOA` entries (UWB TDoA).
    pub est_ign_tdoa: u32,
    /// Ignored `MeasurementTypeDistance` entries (UWB two-way ranging).
    pub est_ign_dist: u32,
    /// Ignored `MeasurementTypeSweepAngle` entries (Lighthouse).
    pub est_ign_sweep: u32,
    /// Ignored `MeasurementTypeBarometer` entries.
    pub est_ign_baro: u32,
}

/// The parameters (C name `rfr_params`).
#[no_mangle]
#[allow(non_upper_case_globals)]
pub static mut rfr_params: RfrParams = RfrParams {
    kp_xy: 0.0,
    kp_z: 0.0,
    kd_xy: 0.0,
    kd_z: 0.0,
    ki_xy: 0.0,
    ki_z: 0.0,
    kr_xy: 0.0,
    kr_z: 0.0,
    kw_xy: 0.0,
    kw_z: 0.0,
    ki_att_xy: 0.0,
    ki_att_z: 0.0,
    mass: 0.0,
    est_acc_xy: 0.0,
    est_acc_z: 0.0,
    est_gyro: 0.0,
    est_reset: 0,
};

/// The log values (C name `rfr_log`).
#[no_mangle]
#[allow(non_upper_case_globals)]
pub static mut rfr_log: RfrLog = RfrLog {
    thrust: 0.0,
    torque_x: 0.0,
    torque_y: 0.0,
    torque_z: 0.0,
    m1: 0.0,
    m2: 0.0,
    m3: 0.0,
    m4: 0.0,
    ctrl_runs: 0,
    ctrl_faults: 0,
    param_rejects: 0,
    est_predictions: 0,
    est_fused: 0,
    est_gated: 0,
    est_rejected: 0,
    est_faults: 0,
    est_ignored: 0,
    est_ign_tdoa: 0,
    est_ign_dist: 0,
    est_ign_sweep: 0,
    est_ign_baro: 0,
};

pub(super) static PARAMS_SET: AtomicBool = AtomicBool::new(false);

/// Current parameters (volatile read: the param task may have written them).
pub fn params() -> RfrParams {
    // SAFETY: plain-old-data static; single caller (StabilizerCell docs); the param
    // task's 32-bit stores are atomic on the Cortex-M4.
    unsafe { addr_of!(rfr_params).read_volatile() }
}

/// Overwrites the parameters (tests, init).
pub fn set_params(p: &RfrParams) {
    // SAFETY: as in `params`.
    unsafe { addr_of_mut!(rfr_params).write_volatile(*p) }
}

/// Current log values.
pub fn log() -> RfrLog {
    // SAFETY: as in `params`.
    unsafe { addr_of!(rfr_log).read_volatile() }
}

pub(super) fn update_log(f: impl FnOnce(&mut RfrLog)) {
    let mut l = log();
    f(&mut l);
    // SAFETY: as in `params`.
    unsafe { addr_of_mut!(rfr_log).write_volatile(l) }
}

/// Defaults of every parameter: rfr's tuned Lee gains (`LeeGains::tuned`, tuned in
/// simulation with perfect state — the firmware's own Lee gains are the safer start for
/// a first flight, see the README), the firmware's mass 29 g and MEKF noise values.
pub fn default_params() -> RfrParams {
    let m = MekfConfig::<f32>::default();
    with_gains(
        &RfrParams {
            est_acc_xy: m.proc_noise_acc_xy,
            est_acc_z: m.proc_noise_acc_z,
            est_gyro: m.meas_noise_gyro_roll_pitch,
            ..RfrParams::default()
        },
        &LeeGains::<f32>::tuned(),
        Params::<f32>::default().mass,
    )
}

/// `p` with the controller's parameters set from gains `g` (their x and z entries: the
/// parameters have one value for x and y) and vehicle mass `mass` \[kg\].
#[inline]
pub fn with_gains(p: &RfrParams, g: &LeeGains<f32>, mass: f32) -> RfrParams {
    RfrParams {
        kp_xy: g.kp[0],
        kp_z: g.kp[2],
        kd_xy: g.kd[0],
        kd_z: g.kd[2],
        ki_xy: g.ki[0],
        ki_z: g.ki[2],
        kr_xy: g.kr[0],
        kr_z: g.kr[2],
        kw_xy: g.kw[0],
        kw_z: g.kw[2],
        ki_att_xy: g.ki_att[0],
        ki_att_z: g.ki_att[2],
        mass,
        ..*p
    }
}

pub(super) fn ensure_params() {
    if !PARAMS_SET.swap(true, Ordering::Relaxed) {
        set_default_params();
    }
}

/// In its own frame: the defaults are built only here, not in every caller's frame.
#[inline(never)]
pub(super) fn set_default_params() {
    set_params(&default_params());
}

pub(super) fn gains_from(p: &RfrParams, base: &LeeGains<f32>) -> Option<(LeeGains<f32>, f32)> {
    let ok = p.gains().iter().all(|x| x.is_finite() && *x >= 0.0)
        && p.mass.is_finite()
        && p.mass > 0.0
        && p.mass <= 1.0;
    if !ok {
        return None;
    }
    let v3 = |xy: f32, z: f32| Vector3::new(xy, xy, z);
    Some((
        LeeGains {
            kp: v3(p.kp_xy, p.kp_z),
            kd: v3(p.kd_xy, p.kd_z),
            ki: v3(p.ki_xy, p.ki_z),
            kr: v3(p.kr_xy, p.kr_z),
            kw: v3(p.kw_xy, p.kw_z),
            ki_att: v3(p.ki_att_xy, p.ki_att_z),
            ..*base
        },
        p.mass,
    ))
}
