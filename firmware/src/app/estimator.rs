//! Estimator glue: the MEKF's static, its noise parameters, the pushed sensor entries
//! and the state written back.

use super::*;

/// The estimator's static. Every field is zero before the first `estimator_init` (the
/// static sits in `.bss`: no flash for an initial value), and the filter is only ever
/// initialised in place (`Mekf::reinit` on [`Mekf::unset`]), never built on the stack
/// and moved in.
pub(super) struct Est {
    /// `mekf` holds a valid filter (a `reinit` succeeded).
    ready: bool,
    mekf: Mekf<f32>,
    /// A gyro entry waits for its accelerometer entry (`pending_gyro`).
    has_pending: bool,
    pending_gyro: Vector3<f32>,
    last_gyro: Vector3<f32>,
    last_acc: Vector3<f32>,
    last_state: RfrState,
    /// Measurements refused here before reaching the filter (a pose with any bad part),
    /// counted into `est_rej` beside the filter's own refusals.
    refused: u32,
}

impl Est {
    /// The filter when `ready`.
    fn filter(&mut self) -> Option<&mut Mekf<f32>> {
        self.ready.then_some(&mut self.mekf)
    }
}

pub(super) const LEVEL_AT_ORIGIN: RfrState = RfrState {
    attitude: RfrAttitude {
        timestamp: 0,
        roll: 0.0,
        pitch: 0.0,
        yaw: 0.0,
    },
    attitude_quaternion: RfrQuaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    },
    position: ZERO_VEC3,
    velocity: ZERO_VEC3,
    acc: ZERO_VEC3,
};

pub(super) const ZERO_VEC3: RfrVec3 = RfrVec3 {
    timestamp: 0,
    x: 0.0,
    y: 0.0,
    z: 0.0,
};

/// Specific force at rest (m/s²): the `state_t.acc` source before the first IMU pair.
pub(super) const REST_ACC: Vector3<f32> = Vector3::new(0.0, 0.0, 9.81);

/// All zero, the quaternion included (a placeholder, not an attitude).
pub(super) const ZERO_STATE: RfrState = RfrState {
    attitude_quaternion: RfrQuaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 0.0,
    },
    ..LEVEL_AT_ORIGIN
};

/// All zero (see [`Est`]); `reset_aux` sets the fields beside the filter at init.
pub(super) const NO_ESTIMATOR: Est = Est {
    ready: false,
    mekf: Mekf::unset(),
    has_pending: false,
    pending_gyro: Vector3::new(0.0, 0.0, 0.0),
    last_gyro: Vector3::new(0.0, 0.0, 0.0),
    last_acc: Vector3::new(0.0, 0.0, 0.0),
    last_state: ZERO_STATE,
    refused: 0,
};

pub(super) static ESTIMATOR: StabilizerCell<Est> = StabilizerCell::new(NO_ESTIMATOR);

/// The estimator's tunables: process noise acc xy, acc z, gyro noise.
pub(super) type Noise = [f32; 3];

pub(super) fn noise(p: &RfrParams) -> Noise {
    [p.est_acc_xy, p.est_acc_z, p.est_gyro]
}

/// The noise parameters as set now (three volatile reads, not a copy of all of them).
pub(super) fn current_noise() -> Noise {
    let p = addr_of!(rfr_params);
    // SAFETY: as in `params` (plain-old-data fields of the static, single caller).
    unsafe {
        [
            addr_of!((*p).est_acc_xy).read_volatile(),
            addr_of!((*p).est_acc_z).read_volatile(),
            addr_of!((*p).est_gyro).read_volatile(),
        ]
    }
}

/// The firmware's defaults (in its own frame: it builds a whole `MekfConfig`).
#[inline(never)]
pub(super) fn default_noise() -> Noise {
    let d = default_params();
    noise(&d)
}

pub(super) fn mekf_config(n: &Noise) -> MekfConfig<f32> {
    MekfConfig {
        proc_noise_acc_xy: n[0],
        proc_noise_acc_z: n[1],
        meas_noise_gyro_roll_pitch: n[2],
        meas_noise_gyro_yaw: n[2],
        ..MekfConfig::default()
    }
}

/// Initialises the filter in its static (building it on the first call) with the
/// current parameters, or the defaults (counted) when they are invalid.
pub(super) fn init_estimator(at: Vector3<f32>, q: Quaternion<f32>) {
    if !init_with(&current_noise(), at, q) {
        param_rejected();
        init_with(&default_noise(), at, q);
    }
}

/// Counts a rejected parameter set (its own frame: `update_log` copies the log).
#[inline(never)]
pub(super) fn param_rejected() {
    update_log(|l| l.param_rejects = l.param_rejects.saturating_add(1));
}

/// Re-initialises an existing filter in place (never a first init: the paths inside
/// `estimator_step` use this); the defaults (counted) when the parameters are invalid.
pub(super) fn reinit_estimator(at: Vector3<f32>, q: Quaternion<f32>) {
    if !reinit_with(&current_noise(), at, q) {
        param_rejected();
        reinit_with(&default_noise(), at, q);
    }
}

/// `Mekf::reinit` in the static, the first time too (on the all-zero placeholder): no
/// second ≈0.6 KB filter on the stack.
#[inline(never)]
pub(super) fn init_with(n: &Noise, at: Vector3<f32>, q: Quaternion<f32>) -> bool {
    let ok = ESTIMATOR.with(|e| {
        // A failed reinit leaves the filter unchanged: a ready filter stays ready.
        let ok = e.mekf.reinit(&mekf_config(n), at, q).is_ok();
        e.ready |= ok;
        ok
    });
    if ok {
        reset_aux();
    }
    ok
}

/// `Mekf::reinit` in place; false when there is no filter or the arguments are invalid.
#[inline(never)]
pub(super) fn reinit_with(n: &Noise, at: Vector3<f32>, q: Quaternion<f32>) -> bool {
    let ok = reinit_in_place(&mekf_config(n), at, q);
    if ok {
        reset_aux();
    }
    ok
}

/// The state beside the filter, as after `estimator_init`.
pub(super) fn reset_aux() {
    ESTIMATOR.with(|e| {
        e.has_pending = false;
        e.refused = 0;
        e.pending_gyro = Vector3::zeros();
        e.last_gyro = Vector3::zeros();
        e.last_acc = REST_ACC;
        e.last_state = LEVEL_AT_ORIGIN;
    });
}

#[inline(never)]
pub(super) fn reinit_in_place(cfg: &MekfConfig<f32>, at: Vector3<f32>, q: Quaternion<f32>) -> bool {
    ESTIMATOR.with(|e| e.filter().is_some_and(|m| m.reinit(cfg, at, q).is_ok()))
}

/// `estimatorOutOfTreeInit`: a fresh MEKF at the origin, level, with the current noise
/// parameters (the firmware defaults if they are invalid, counted).
pub fn estimator_init() {
    ensure_params();
    init_estimator(Vector3::zeros(), Quaternion::identity());
}

/// `estimatorOutOfTreeTest`: initialised.
pub fn estimator_test() -> bool {
    ESTIMATOR.with(|e| e.ready)
}

/// Tells the MEKF whether the vehicle flies (`supervisorIsFlying()`).
pub fn estimator_set_flying(flying: bool) {
    ESTIMATOR.with(|e| {
        if let Some(m) = e.filter() {
            m.set_flying(flying);
        }
    });
}

pub(super) fn est_fault() {
    update_log(|l| l.est_faults = l.est_faults.saturating_add(1));
}

/// A gyro entry (deg/s). Refused (counted in `est_faults`) when non-finite or beyond
/// [`convert::MAX_GYRO_DEG_S`]. Returns whether it was accepted.
pub fn push_gyro(g: &RfrAxis3) -> bool {
    if !convert::gyro_in_range(g) {
        est_fault();
        return false;
    }
    let w = convert::gyro(g);
    ESTIMATOR.with(|e| {
        if !e.ready {
            return false;
        }
        e.has_pending = true;
        e.pending_gyro = w;
        e.last_gyro = w;
        true
    })
}

/// An accelerometer entry (G): with the gyro entry before it (or the last one), one IMU
/// sample of [`IMU_DT`]. Refused (counted) when non-finite or beyond
/// [`convert::MAX_ACC_G`]. Returns whether it was accepted.
pub fn push_acc(a: &RfrAxis3) -> bool {
    if !convert::acc_in_range(a) {
        est_fault();
        return false;
    }
    let acc = convert::acc(a);
    let ok = ESTIMATOR.with(|e| {
        if !e.ready {
            return None;
        }
        let g = if e.has_pending {
            e.pending_gyro
        } else {
            e.last_gyro
        };
        e.has_pending = false;
        let m = &mut e.mekf;
        let ok = m.add_imu(&g, &acc, IMU_DT).is_ok();
        if ok {
            e.last_acc = acc;
        }
        Some(ok)
    });
    if ok == Some(false) {
        est_fault();
    }
    ok.unwrap_or(false)
}

pub(super) fn any_fused(o: &[UpdateOutcome]) -> bool {
    o.contains(&UpdateOutcome::Fused)
}

/// A flow entry. Returns whether at least one axis was fused.
pub fn push_flow(f: &RfrFlow) -> bool {
    let (dpx, dpy, std) = convert::flow(f);
    ESTIMATOR.with(|e| {
        e.filter()
            .is_some_and(|m| any_fused(&m.update_flow(dpx, dpy, std, f.dt)))
    })
}

/// A ToF entry (m). Returns whether it was fused.
pub fn push_tof(t: &RfrTof) -> bool {
    ESTIMATOR.with(|e| {
        e.filter()
            .is_some_and(|m| m.update_tof(t.distance, t.std_dev) == UpdateOutcome::Fused)
    })
}

/// A position entry (m). Returns whether at least one axis was fused.
pub fn push_position(p: &RfrPosition) -> bool {
    let v = Vector3::new(p.x, p.y, p.z);
    ESTIMATOR.with(|e| {
        e.filter()
            .is_some_and(|m| any_fused(&m.update_position(&v, p.std_dev)))
    })
}

/// Whether a pose entry is fit to fuse: finite, standard deviations > 0, position
/// within the filter's range, a unit quaternion (within
/// [`estimators::mekf::ATTITUDE_UNIT_TOLERANCE`]; zero and scaled ones are refused).
pub fn pose_valid(p: &RfrPose) -> bool {
    let q = &p.quat;
    let n2 = q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w;
    let tol = estimators::mekf::ATTITUDE_UNIT_TOLERANCE as f32;
    let max = MekfConfig::<f32>::default().max_abs_position;
    convert::finite(&[p.x, p.y, p.z, q.x, q.y, q.z, q.w, p.std_dev_pos, p.std_dev_quat])
        && p.std_dev_pos > 0.0
        && p.std_dev_quat > 0.0
        && [p.x, p.y, p.z].iter().all(|v| v.abs() <= max)
        // |‖q‖ − 1| ≤ tol, on the squared norm: (1 ± tol)².
        && n2 >= (1.0 - tol) * (1.0 - tol)
        && n2 <= (1.0 + tol) * (1.0 + tol)
}

/// A full pose (motion capture, `MeasurementTypePose`): position (three scalars, std
/// `stdDevPos`) and attitude as a measurement of the MEKF's attitude error (three
/// scalars, std `stdDevQuat`, rad; `Mekf::update_attitude`). Refused as a whole,
/// counted in `est_rej`, when any part is bad ([`pose_valid`]). Returns whether at least
/// one scalar was fused.
pub fn push_pose(p: &RfrPose) -> bool {
    let valid = pose_valid(p);
    let v = Vector3::new(p.x, p.y, p.z);
    let q = convert::quat_from_abi(&p.quat);
    ESTIMATOR.with(|e| {
        if !e.ready {
            return false;
        }
        if !valid {
            e.refused = e.refused.saturating_add(1);
            return false;
        }
        let m = &mut e.mekf;
        let pos = any_fused(&m.update_position(&v, p.std_dev_pos));
        let att = any_fused(&m.update_attitude(&q, p.std_dev_quat));
        pos || att
    })
}

/// A yaw error (estimated − true yaw, rad; `MeasurementTypeYawError`, e.g. from the
/// Lighthouse deck): fused as the yaw `ψ_est − yawError` with std `stdDev` (refused and
/// counted by the filter when non-finite, std ≤ 0, or beyond ±4π). Returns whether it
/// was fused.
pub fn push_yaw_error(y: &RfrYawError) -> bool {
    ESTIMATOR.with(|e| {
        e.filter().is_some_and(|m| {
            let yaw = current_yaw(&m.attitude());
            m.update_yaw(yaw - y.yaw_error, y.std_dev) == UpdateOutcome::Fused
        })
    })
}

/// An absolute height (world z, m; `MeasurementTypeAbsoluteHeight`). Returns whether it
/// was fused.
pub fn push_height(h: &RfrHeight) -> bool {
    ESTIMATOR.with(|e| {
        e.filter()
            .is_some_and(|m| m.update_height(h.height, h.std_dev) == UpdateOutcome::Fused)
    })
}

/// Counts an entry of a type rfr does not use, and which type it was.
#[inline(never)]
pub(super) fn ignored(kind: u8) {
    update_log(|l| {
        l.est_ignored = l.est_ignored.saturating_add(1);
        let per_type = match kind {
            MEAS_TDOA => Some(&mut l.est_ign_tdoa),
            MEAS_DISTANCE => Some(&mut l.est_ign_dist),
            MEAS_SWEEP_ANGLE => Some(&mut l.est_ign_sweep),
            MEAS_BAROMETER => Some(&mut l.est_ign_baro),
            _ => None,
        };
        if let Some(c) = per_type {
            *c = c.saturating_add(1);
        }
    });
}

/// One `measurement_t` from the firmware's queue, dispatched on its type.
pub fn push_measurement(m: &RfrMeasurement) -> bool {
    // SAFETY (all reads below): every union member is plain old data (f32/u32/u8), so
    // every bit pattern is a valid value of each; `kind` selects the meaningful one.
    match m.kind {
        MEAS_GYROSCOPE => push_gyro(&unsafe { m.data.gyroscope }),
        MEAS_ACCELERATION => push_acc(&unsafe { m.data.acceleration }),
        MEAS_FLOW => push_flow(&unsafe { m.data.flow }),
        MEAS_TOF => push_tof(&unsafe { m.data.tof }),
        MEAS_POSITION => push_position(&unsafe { m.data.position }),
        MEAS_POSE => push_pose(&unsafe { m.data.pose }),
        MEAS_YAW_ERROR => push_yaw_error(&unsafe { m.data.yaw_error }),
        MEAS_ABSOLUTE_HEIGHT => push_height(&unsafe { m.data.height }),
        k => {
            ignored(k);
            false
        }
    }
}

pub(super) fn stamped(v: &Vector3<f32>, timestamp: u32) -> RfrVec3 {
    RfrVec3 {
        timestamp,
        x: v[0],
        y: v[1],
        z: v[2],
    }
}

pub(super) fn state_finite(s: &RfrState) -> bool {
    let q = &s.attitude_quaternion;
    let a = &s.attitude;
    let v = |v: &RfrVec3| [v.x, v.y, v.z];
    convert::finite(&[a.roll, a.pitch, a.yaw, q.x, q.y, q.z, q.w])
        && convert::finite(&v(&s.position))
        && convert::finite(&v(&s.velocity))
        && convert::finite(&v(&s.acc))
}

/// `estimatorOutOfTree`: finalizes the tick's updates (one attitude reset) and writes the
/// estimate (firmware units) into `state`. Before init `state` is left untouched.
pub fn estimator_step(state: &mut RfrState, tick: u32) {
    let p = params();
    if p.est_reset != 0 {
        set_params(&RfrParams { est_reset: 0, ..p });
        if let Some(at) = ESTIMATOR.with(|e| e.filter().map(|m| m.position())) {
            reinit_estimator(at, Quaternion::identity());
        }
    }
    let out = ESTIMATOR.with(|e| {
        if !e.ready {
            return None;
        }
        let m = &mut e.mekf;
        // The attitude reset of this tick's updates, once (`kalmanCoreFinalize`).
        m.finalize();
        let q = m.attitude();
        let s = RfrState {
            attitude: convert::legacy_euler_deg(&q, tick),
            attitude_quaternion: convert::quat_to_abi(&q),
            position: stamped(&m.position(), tick),
            velocity: stamped(&m.velocity_world(), tick),
            acc: stamped(&convert::acc_world_g(m.rotation(), &e.last_acc), tick),
        };
        let ok = state_finite(&s);
        if ok {
            e.last_state = s;
        }
        let st = *m.stats();
        Some((e.last_state, ok, st, e.refused))
    });
    let Some((s, ok, st, refused)) = out else {
        return;
    };
    if !ok {
        est_fault();
        let at = Vector3::new(s.position.x, s.position.y, s.position.z);
        reinit_estimator(at, convert::quat_from_abi(&s.attitude_quaternion));
    }
    update_log(|l| {
        l.est_predictions = st.predictions;
        l.est_fused = st.fused;
        l.est_gated = st.gated;
        l.est_rejected = st
            .rejected_non_finite
            .saturating_add(st.rejected_out_of_range)
            .saturating_add(st.rejected_numeric)
            .saturating_add(refused);
    });
    *state = s;
}
