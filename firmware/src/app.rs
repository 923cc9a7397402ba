//! The controller and the estimator behind the C ABI: their state in statics, the
//! rate handling, the unit conversions (through [`crate::convert`]) and the bad-input
//! policy. [`crate::ffi`] only null-checks pointers and calls these functions; the QEMU
//! runner calls them directly (it forbids `unsafe`).
//!
//! * Controller: runs on ticks divisible by 2 of the 1 kHz stabilizer loop (500 Hz,
//!   `dt` = 2 ms) and writes the last command on every tick, in force/torque mode. A
//!   gap of more than [`GAP_TICKS`] since its last run (controller just selected, tick
//!   counter restarted) zeroes its integrators first.
//! * Estimator: each gyro + accelerometer pair pushed is one IMU sample of
//!   [`IMU_DT`]; the MEKF accumulates them and predicts at its configured rate (100 Hz);
//!   flow, ToF, position, full pose (position + attitude), yaw-error and absolute-height
//!   entries are fused when pushed. `estimator_step` only writes
//!   `state_t`.
//! * Bad input: non-finite values are never fused and are counted ([`RfrLog`]); IMU
//!   entries beyond the BMI088's range are refused like non-finite ones, and setpoint
//!   angles beyond ±10⁶° are refused by the controller ([`convert::angle_rad`]); the
//!   controller holds its last valid command for 50 rejected steps, then commands zero
//!   thrust; a non-finite estimate is never written (the last valid one is, and the
//!   filter is re-initialised there). Nothing here can panic.
//!
//! Cannot: run from two tasks (see [`StabilizerCell`]), re-read estimator noise
//! parameters without a reset (`est_reset`), or use TDoA, UWB distance, sweep-angle or
//! barometer entries (ignored; counted in `est_ignored` and per type in `est_ign_*`).

use crate::abi::*;
use crate::convert;
use control::{
    AttitudeSetpoint, Command, Config, LeeController, LeeGains, Mixer, Params, RateSetpoint,
    Reference, Setpoint, VehicleState,
};
use core::cell::UnsafeCell;
use core::mem::MaybeUninit;
use core::ptr::{addr_of, addr_of_mut};
use core::sync::atomic::{AtomicBool, Ordering};
use estimators::mekf::UpdateOutcome;
use estimators::{Mekf, MekfConfig};
use linalg::{Quaternion, Vector3};

/// Controller period in stabilizer ticks (1 kHz / 500 Hz).
pub const CONTROL_DIVIDER: u32 = 2;
/// Controller time step (s).
pub const CONTROL_DT: f32 = 0.002;
/// IMU sample period (s): the BMI088 driver enqueues one gyro + one acc entry per tick.
pub const IMU_DT: f32 = 0.001;
/// More ticks than this between two controller runs resets its integrators (20 ms).
pub const GAP_TICKS: u32 = 20;

/// Interior mutability for the statics of this FFI layer.
///
/// `Sync` is claimed because **the stabilizer task is the only caller** of the C ABI
/// (the Crazyflie firmware calls the out-of-tree controller and estimator from that one
/// task, never from an interrupt) and no function here re-enters another while it holds
/// the cell. Host tests serialise themselves with a mutex.
pub struct StabilizerCell<T>(UnsafeCell<T>);

// SAFETY: see the type's docs — a single caller, no re-entrance.
unsafe impl<T> Sync for StabilizerCell<T> {}

impl<T> StabilizerCell<T> {
    /// Wraps a value.
    pub const fn new(v: T) -> Self {
        Self(UnsafeCell::new(v))
    }

    fn with<R>(&self, f: impl FnOnce(&mut T) -> R) -> R {
        // SAFETY: single caller, never nested for the same cell (see the type's docs),
        // so this is the only live reference.
        f(unsafe { &mut *self.0.get() })
    }
}

impl<T> core::fmt::Debug for StabilizerCell<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("StabilizerCell")
    }
}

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

static PARAMS_SET: AtomicBool = AtomicBool::new(false);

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

fn update_log(f: impl FnOnce(&mut RfrLog)) {
    let mut l = log();
    f(&mut l);
    // SAFETY: as in `params`.
    unsafe { addr_of_mut!(rfr_log).write_volatile(l) }
}

/// Defaults of every parameter: rfr's tuned Lee gains (`LeeGains::tuned`, tuned in
/// simulation with perfect state — the firmware's own Lee gains are the safer start for
/// a first flight, see the README), the firmware's mass 29 g and MEKF noise values.
pub fn default_params() -> RfrParams {
    let g = LeeGains::<f32>::tuned();
    let m = MekfConfig::<f32>::default();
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
        mass: Params::<f32>::default().mass,
        est_acc_xy: m.proc_noise_acc_xy,
        est_acc_z: m.proc_noise_acc_z,
        est_gyro: m.meas_noise_gyro_roll_pitch,
        est_reset: 0,
    }
}

fn ensure_params() {
    if !PARAMS_SET.swap(true, Ordering::Relaxed) {
        set_default_params();
    }
}

/// In its own frame: the defaults are built only here, not in every caller's frame.
#[inline(never)]
fn set_default_params() {
    set_params(&default_params());
}

fn gains_from(p: &RfrParams, base: &LeeGains<f32>) -> Option<(LeeGains<f32>, f32)> {
    let v = [
        p.kp_xy,
        p.kp_z,
        p.kd_xy,
        p.kd_z,
        p.ki_xy,
        p.ki_z,
        p.kr_xy,
        p.kr_z,
        p.kw_xy,
        p.kw_z,
        p.ki_att_xy,
        p.ki_att_z,
    ];
    let ok = v.iter().all(|x| x.is_finite() && *x >= 0.0)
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

// ------------------------------------------------------------------------ controller

struct Ctrl {
    lee: LeeController<f32>,
    mixer: Mixer<f32>,
    applied: RfrParams,
    cmd: Command<f32>,
    last_run: Option<u32>,
}

/// The controller's static: `(initialised, controller)`. Uninitialised bytes and a
/// `false` flag, so the static sits in `.bss` (an `Option<Ctrl>` would be in `.data`:
/// its `None` is a niche value, and its ≈300 B would cost flash).
struct CtrlSlot {
    ready: bool,
    ctrl: MaybeUninit<Ctrl>,
}

impl CtrlSlot {
    fn get(&mut self) -> Option<&mut Ctrl> {
        // SAFETY: `ready` is set only after `ctrl` was written (`set`).
        self.ready.then(|| unsafe { self.ctrl.assume_init_mut() })
    }

    fn set(&mut self, c: Ctrl) {
        self.ctrl.write(c);
        self.ready = true;
    }
}

static CONTROLLER: StabilizerCell<CtrlSlot> = StabilizerCell::new(CtrlSlot {
    ready: false,
    ctrl: MaybeUninit::uninit(),
});

/// `controllerOutOfTreeInit`: a fresh controller with the current parameters (the
/// firmware defaults on the first call).
pub fn controller_init() {
    ensure_params();
    let p = params();
    let base = LeeGains::tuned();
    let (gains, mass) = gains_from(&p, &base).unwrap_or_else(|| {
        update_log(|l| l.param_rejects = l.param_rejects.saturating_add(1));
        (base, Params::<f32>::default().mass)
    });
    let lee = LeeController::new(gains, Params::crazyflie(mass), Config::default());
    CONTROLLER.with(|c| {
        c.set(Ctrl {
            lee,
            mixer: Mixer::crazyflie(),
            applied: p,
            cmd: Command::zero(),
            last_run: None,
        })
    });
}

/// `controllerOutOfTreeTest`: initialised.
pub fn controller_test() -> bool {
    CONTROLLER.with(|c| c.ready)
}

fn write_command(control: &mut RfrControl, cmd: &Command<f32>) {
    control.thrust_si = cmd.thrust;
    control.torque = [cmd.torque[0], cmd.torque[1], cmd.torque[2]];
    control.control_mode = CONTROL_MODE_FORCE_TORQUE;
}

/// Inputs missing (null pointer on the C side): zero thrust, counted.
pub fn controller_missing_input(control: &mut RfrControl) {
    CONTROLLER.with(|c| {
        if let Some(c) = c.get() {
            c.cmd = Command::zero();
        }
    });
    update_log(|l| l.ctrl_faults = l.ctrl_faults.saturating_add(1));
    write_command(control, &Command::zero());
}

fn axis(v: &RfrVec3) -> Vector3<f32> {
    Vector3::new(v.x, v.y, v.z)
}

/// `setpoint_t` → what the Lee controller tracks; `None` when nothing is commanded.
/// Angles are wrapped to [−π, π] ([`convert::angle_rad`]).
#[inline(never)]
fn setpoint(sp: &RfrSetpoint, st: &VehicleState<f32>, yaw_now: f32) -> Option<Setpoint<f32>> {
    let m = &sp.mode;
    let modes = [m.x, m.y, m.z];
    if modes.iter().any(|&k| k == MODE_ABS || k == MODE_VELOCITY) {
        let mut vel = axis(&sp.velocity);
        if sp.velocity_body != 0 {
            let (s, c) = linalg::Real::sin_cos(yaw_now);
            vel = Vector3::new(c * vel[0] - s * vel[1], s * vel[0] + c * vel[1], vel[2]);
        }
        let pos_sp = axis(&sp.position);
        let mut r = Reference {
            acceleration: axis(&sp.acceleration),
            jerk: axis(&sp.jerk),
            ..Reference::default()
        };
        for i in 0..3 {
            let (p, v) = match modes[i] {
                MODE_ABS => (pos_sp[i], vel[i]),
                // Velocity mode: no position error on this axis.
                MODE_VELOCITY => (st.position[i], vel[i]),
                _ => (st.position[i], st.velocity[i]),
            };
            r.position[i] = p;
            r.velocity[i] = v;
        }
        r.yaw = match m.yaw {
            MODE_ABS => convert::angle_rad(sp.attitude.yaw),
            _ => yaw_now,
        };
        if m.yaw == MODE_VELOCITY {
            r.yaw_rate = convert::rad(sp.attitude_rate.yaw);
        }
        return Some(Setpoint::Position(r));
    }
    let thrust = convert::thrust_from_legacy(sp.thrust);
    if m.quat == MODE_ABS || m.roll == MODE_ABS || m.pitch == MODE_ABS {
        let attitude = if m.quat == MODE_ABS {
            convert::quat_from_abi(&sp.attitude_quaternion)
        } else {
            convert::quat_from_legacy_euler_deg(&sp.attitude)
        };
        return Some(Setpoint::Attitude(AttitudeSetpoint {
            attitude,
            thrust,
            ..AttitudeSetpoint::default()
        }));
    }
    if m.roll == MODE_VELOCITY || m.pitch == MODE_VELOCITY || m.yaw == MODE_VELOCITY {
        return Some(Setpoint::Rate(RateSetpoint {
            angular_velocity: convert::rate_from_legacy_deg_s(&sp.attitude_rate),
            thrust,
        }));
    }
    None
}

/// `controllerOutOfTree`: see the module docs for rates and bad input.
///
/// The work is split into `#[inline(never)]` pieces (parameters, the Lee step, the
/// logs) so that their frames sit side by side on the stack instead of adding up in one
/// function: the peak is this function's small frame plus the deepest piece.
pub fn controller_step(
    control: &mut RfrControl,
    sp: &RfrSetpoint,
    sensors: &RfrSensorData,
    state: &RfrState,
    tick: u32,
) {
    let cmd = CONTROLLER.with(|c| {
        let c = c.get()?;
        if tick % CONTROL_DIVIDER == 0 {
            controller_run(c, sp, sensors, state, tick);
        }
        Some(c.cmd)
    });
    write_command(control, &cmd.unwrap_or_else(Command::zero));
}

#[inline(never)]
fn controller_run(
    c: &mut Ctrl,
    sp: &RfrSetpoint,
    sensors: &RfrSensorData,
    state: &RfrState,
    tick: u32,
) {
    apply_params(c);
    if c.last_run.is_none_or(|t| tick.wrapping_sub(t) > GAP_TICKS) {
        c.lee.reset();
    }
    c.last_run = Some(tick);
    let before = c.lee.fault_count();
    let q = convert::quat_from_abi(&state.attitude_quaternion);
    let st = VehicleState {
        position: axis(&state.position),
        velocity: axis(&state.velocity),
        attitude: q,
        angular_velocity: convert::gyro(&sensors.gyro),
    };
    // The conversion (with its sin/cos) and the Lee step run one after the other, each
    // in its own frame.
    c.cmd = match setpoint(sp, &st, current_yaw(&q)) {
        Some(s) => lee_command(&mut c.lee, &st, &s),
        None => {
            c.lee.reset();
            Command::zero()
        }
    };
    let faults = c.lee.fault_count().saturating_sub(before);
    log_command(&c.mixer, &c.cmd, faults);
}

/// Applies changed parameters (validated; rejected sets are counted and not applied).
#[inline(never)]
fn apply_params(c: &mut Ctrl) {
    let p = params();
    if p != c.applied {
        match gains_from(&p, &c.lee.gains) {
            Some((g, mass)) => {
                c.lee.gains = g;
                c.lee.params.mass = mass;
            }
            None => update_log(|l| l.param_rejects = l.param_rejects.saturating_add(1)),
        }
        c.applied = p;
    }
}

/// One Lee step.
#[inline(never)]
fn lee_command(
    lee: &mut LeeController<f32>,
    st: &VehicleState<f32>,
    sp: &Setpoint<f32>,
) -> Command<f32> {
    lee.step(st, sp, CONTROL_DT).command
}

/// Yaw (rad) of the state's attitude; 0 for a zero or non-finite quaternion.
#[inline(never)]
fn current_yaw(q: &Quaternion<f32>) -> f32 {
    q.try_normalize().map_or(0.0, |q| q.to_euler().2)
}

#[inline(never)]
fn log_command(mixer: &Mixer<f32>, cmd: &Command<f32>, faults: u32) {
    let m = convert::motor_forces(mixer, cmd.thrust, &cmd.torque);
    update_log(|l| {
        l.thrust = cmd.thrust;
        l.torque_x = cmd.torque[0];
        l.torque_y = cmd.torque[1];
        l.torque_z = cmd.torque[2];
        [l.m1, l.m2, l.m3, l.m4] = m;
        l.ctrl_runs = l.ctrl_runs.saturating_add(1);
        l.ctrl_faults = l.ctrl_faults.saturating_add(faults);
    });
}

// ------------------------------------------------------------------------- estimator

/// The estimator's static. Every field is zero before the first `estimator_init` (the
/// static sits in `.bss`: no flash for an initial value), and the filter is only ever
/// initialised in place (`Mekf::reinit` on [`Mekf::unset`]), never built on the stack
/// and moved in.
struct Est {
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

const LEVEL_AT_ORIGIN: RfrState = RfrState {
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

const ZERO_VEC3: RfrVec3 = RfrVec3 {
    timestamp: 0,
    x: 0.0,
    y: 0.0,
    z: 0.0,
};

/// Specific force at rest (m/s²): the `state_t.acc` source before the first IMU pair.
const REST_ACC: Vector3<f32> = Vector3::new(0.0, 0.0, 9.81);

/// All zero, the quaternion included (a placeholder, not an attitude).
const ZERO_STATE: RfrState = RfrState {
    attitude_quaternion: RfrQuaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 0.0,
    },
    ..LEVEL_AT_ORIGIN
};

/// All zero (see [`Est`]); `reset_aux` sets the fields beside the filter at init.
const NO_ESTIMATOR: Est = Est {
    ready: false,
    mekf: Mekf::unset(),
    has_pending: false,
    pending_gyro: Vector3::new(0.0, 0.0, 0.0),
    last_gyro: Vector3::new(0.0, 0.0, 0.0),
    last_acc: Vector3::new(0.0, 0.0, 0.0),
    last_state: ZERO_STATE,
    refused: 0,
};

static ESTIMATOR: StabilizerCell<Est> = StabilizerCell::new(NO_ESTIMATOR);

/// The estimator's tunables: process noise acc xy, acc z, gyro noise.
type Noise = [f32; 3];

fn noise(p: &RfrParams) -> Noise {
    [p.est_acc_xy, p.est_acc_z, p.est_gyro]
}

/// The noise parameters as set now (three volatile reads, not a copy of all of them).
fn current_noise() -> Noise {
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
fn default_noise() -> Noise {
    let d = default_params();
    noise(&d)
}

fn mekf_config(n: &Noise) -> MekfConfig<f32> {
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
fn init_estimator(at: Vector3<f32>, q: Quaternion<f32>) {
    if !init_with(&current_noise(), at, q) {
        param_rejected();
        init_with(&default_noise(), at, q);
    }
}

/// Counts a rejected parameter set (its own frame: `update_log` copies the log).
#[inline(never)]
fn param_rejected() {
    update_log(|l| l.param_rejects = l.param_rejects.saturating_add(1));
}

/// Re-initialises an existing filter in place (never a first init: the paths inside
/// `estimator_step` use this); the defaults (counted) when the parameters are invalid.
fn reinit_estimator(at: Vector3<f32>, q: Quaternion<f32>) {
    if !reinit_with(&current_noise(), at, q) {
        param_rejected();
        reinit_with(&default_noise(), at, q);
    }
}

/// `Mekf::reinit` in the static, the first time too (on the all-zero placeholder): no
/// second ≈0.6 KB filter on the stack.
#[inline(never)]
fn init_with(n: &Noise, at: Vector3<f32>, q: Quaternion<f32>) -> bool {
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
fn reinit_with(n: &Noise, at: Vector3<f32>, q: Quaternion<f32>) -> bool {
    let ok = reinit_in_place(&mekf_config(n), at, q);
    if ok {
        reset_aux();
    }
    ok
}

/// The state beside the filter, as after `estimator_init`.
fn reset_aux() {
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
fn reinit_in_place(cfg: &MekfConfig<f32>, at: Vector3<f32>, q: Quaternion<f32>) -> bool {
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

fn est_fault() {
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

fn any_fused(o: &[UpdateOutcome]) -> bool {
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
fn ignored(kind: u8) {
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

fn stamped(v: &Vector3<f32>, timestamp: u32) -> RfrVec3 {
    RfrVec3 {
        timestamp,
        x: v[0],
        y: v[1],
        z: v[2],
    }
}

fn state_finite(s: &RfrState) -> bool {
    let q = &s.attitude_quaternion;
    let a = &s.attitude;
    let v = |v: &RfrVec3| [v.x, v.y, v.z];
    convert::finite(&[a.roll, a.pitch, a.yaw, q.x, q.y, q.z, q.w])
        && convert::finite(&v(&s.position))
        && convert::finite(&v(&s.velocity))
        && convert::finite(&v(&s.acc))
}

/// `estimatorOutOfTree`: writes the estimate (firmware units) into `state`. Before
/// init `state` is left untouched.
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
        let m = &e.mekf;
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

/// Clears every static (controller, estimator, parameters, log): for tests.
pub fn reset_all() {
    CONTROLLER.with(|c| c.ready = false);
    ESTIMATOR.with(|e| *e = NO_ESTIMATOR);
    PARAMS_SET.store(false, Ordering::Relaxed);
    set_params(&RfrParams::default());
    // SAFETY: as in `params`.
    unsafe { addr_of_mut!(rfr_log).write_volatile(RfrLog::default()) }
}
