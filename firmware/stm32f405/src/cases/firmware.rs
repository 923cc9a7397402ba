//! On-target cases of `firmware` (issue 8): the recorded figure-8 input sequence
//! ([`super::firmware_figure8`]: 4 s of a simulated flight, simulated sensors in the
//! firmware's queue units) fed through the exported C ABI exactly as the app's C glue
//! calls it — every 1 kHz tick the queue entries as `measurement_t`s
//! (`rfr_estimator_push_measurement`), `rfr_estimator_set_flying`, `rfr_estimator_step`,
//! then `rfr_controller_step` on the estimate — and all of `state_t` (position,
//! velocity, quaternion, legacy Euler angles, acceleration) and the force/torque
//! command compared with the host's f32 results on every tick; plus bad
//! input (NaN/∞ sensors, out-of-range IMU values, absurd dt and tick jumps, a full queue
//! of mixed entries, an empty tick) that must give defined, finite outputs and counts.
//!
//! The calls go through an `extern "C"` block resolved by the linker to the firmware
//! crate's `#[no_mangle]` symbols, as from C (`unsafe` is allowed in this module only,
//! for those calls). The C-compiled path (gcc, the glue) is `firmware/c-test`.
//!
//! The ABI keeps its state in statics; the host runs the golden check and the harness
//! in parallel test threads, so every case here holds [`BUSY`] (never contended on the
//! target).
#![allow(unsafe_code)]

use super::firmware_figure8 as rec;
use crate::harness::{Case, CaseResult, Record, Sink, Vector};
use crate::tolerances::LIBM;
use core::sync::atomic::{AtomicBool, Ordering};
use firmware::abi::*;
use firmware::app;
use linalg::Real;

// The ABI of `firmware/include/rfr.h`, declared as a C program declares it.
extern "C" {
    fn rfr_controller_init();
    fn rfr_controller_test() -> bool;
    fn rfr_estimator_init();
    fn rfr_estimator_test() -> bool;
    fn rfr_estimator_set_flying(flying: bool);
    fn rfr_estimator_push_measurement(m: *const RfrMeasurement) -> bool;
    fn rfr_estimator_step(state: *mut RfrState, stabilizer_step: u32);
    fn rfr_controller_step(
        control: *mut RfrControl,
        setpoint: *const RfrSetpoint,
        sensors: *const RfrSensorData,
        state: *const RfrState,
        stabilizer_step: u32,
    );
}

fn push(m: &RfrMeasurement) -> bool {
    // SAFETY: a valid, aligned reference.
    unsafe { rfr_estimator_push_measurement(m) }
}

fn estimator_step(state: &mut RfrState, tick: u32) {
    // SAFETY: a valid, aligned reference.
    unsafe { rfr_estimator_step(state, tick) }
}

fn controller_step(
    control: &mut RfrControl,
    sp: &RfrSetpoint,
    se: &RfrSensorData,
    st: &RfrState,
    tick: u32,
) {
    // SAFETY: valid, aligned references.
    unsafe { rfr_controller_step(control, sp, se, st, tick) }
}

fn set_flying(flying: bool) {
    // SAFETY: no pointers.
    unsafe { rfr_estimator_set_flying(flying) }
}

/// Self-checking cases.
pub const CASES: &[Case] = &[Case {
    name: "firmware::bad_input_defined_outputs",
    run: bad_input_defined_outputs,
}];

/// Golden cases, compared with the host's f32 results.
pub const VECTORS: &[Vector] = &[Vector {
    name: "firmware::figure8_replay",
    compute: figure8_replay,
    // The MEKF and the controller call libm (sin, cos, atan2, asin, sqrt): LIBM.
    tolerance: LIBM,
    // 80000 values: the golden file keeps their digest and every 50th tick (20 values
    // per tick), so it stays reviewable and still fails on any changed bit.
    record: Record::Digest { row: 20, every: 50 },
}];

static BUSY: AtomicBool = AtomicBool::new(false);

fn exclusive<R>(f: impl FnOnce() -> R) -> R {
    while BUSY
        .compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed)
        .is_err()
    {
        core::hint::spin_loop();
    }
    let r = f();
    BUSY.store(false, Ordering::Release);
    r
}

/// Fresh statics, then the glue's init and test hooks; false when a test hook fails.
fn start() -> bool {
    app::reset_all();
    // SAFETY: no pointers.
    unsafe {
        rfr_estimator_init();
        rfr_controller_init();
        rfr_estimator_test() && rfr_controller_test()
    }
}

/// The figure-8 setpoint at tick `t` (1 kHz), in f32: x = A sin ωt, y = A/2 sin 2ωt.
fn setpoint(tick: u32) -> RfrSetpoint {
    let t = tick as f32 * 1e-3;
    let (s1, c1) = Real::sin_cos(rec::W * t);
    let (s2, c2) = Real::sin_cos(2.0 * rec::W * t);
    let (a, w) = (rec::A, rec::W);
    let v = |x, y, z| RfrVec3 {
        timestamp: tick,
        x,
        y,
        z,
    };
    RfrSetpoint {
        timestamp: tick,
        position: v(a * s1, 0.5 * a * s2, rec::Z),
        velocity: v(a * w * c1, a * w * c2, 0.0),
        acceleration: v(-a * w * w * s1, -2.0 * a * w * w * s2, 0.0),
        mode: RfrSetpointMode::position_yaw(),
        ..RfrSetpoint::default()
    }
}

fn axis(v: &[f32]) -> RfrAxis3 {
    RfrAxis3 {
        x: v.first().copied().unwrap_or(0.0),
        y: v.get(1).copied().unwrap_or(0.0),
        z: v.get(2).copied().unwrap_or(0.0),
    }
}

fn imu_entry(kind: u8, v: RfrAxis3) -> RfrMeasurement {
    let mut m = RfrMeasurement::zeroed(kind);
    m.data.gyroscope = v;
    m
}

fn flow_entry(tick: u32, dpixelx: f32, dpixely: f32, dt: f32) -> RfrMeasurement {
    let mut m = RfrMeasurement::zeroed(MEAS_FLOW);
    m.data.flow = RfrFlow {
        timestamp: tick,
        dpixelx,
        dpixely,
        std_dev_x: 2.0,
        std_dev_y: 2.0,
        dt,
    };
    m
}

fn tof_entry(tick: u32, distance: f32) -> RfrMeasurement {
    let mut m = RfrMeasurement::zeroed(MEAS_TOF);
    m.data.tof = RfrTof {
        timestamp: tick,
        distance,
        std_dev: firmware::convert::tof_std(distance),
    };
    m
}

fn position_entry(x: f32, y: f32, z: f32, std_dev: f32) -> RfrMeasurement {
    let mut m = RfrMeasurement::zeroed(MEAS_POSITION);
    m.data.position = RfrPosition {
        x,
        y,
        z,
        std_dev,
        source: 0,
    };
    m
}

/// The recorded entries that arrived at `tick` (`next` indexes each list), in the
/// firmware's enqueue order: the IMU driver's gyro and accelerometer entries, then flow,
/// ToF and position.
fn entries_at(tick: u32, next: &mut [usize; 3], out: &mut [RfrMeasurement; 5]) -> usize {
    let i = (tick - 1) as usize;
    let Some(row) = rec::IMU.get(i) else {
        return 0;
    };
    let (g, a) = row.split_at(3);
    out[0] = imu_entry(MEAS_GYROSCOPE, axis(g));
    out[1] = imu_entry(MEAS_ACCELERATION, axis(a));
    let mut n = 2;
    if let Some(&(t, dpx, dpy, dt)) = rec::FLOW.get(next[0]) {
        if t == tick {
            out[n] = flow_entry(t, dpx, dpy, dt);
            n += 1;
            next[0] += 1;
        }
    }
    if let Some(&(t, d)) = rec::TOF.get(next[1]) {
        if t == tick {
            out[n] = tof_entry(t, d);
            n += 1;
            next[1] += 1;
        }
    }
    if let Some(&(t, x, y, z)) = rec::POSITION.get(next[2]) {
        if t == tick {
            out[n] = position_entry(x, y, z, 0.001);
            n += 1;
            next[2] += 1;
        }
    }
    n
}

fn figure8_replay(s: &mut dyn Sink) {
    exclusive(|| {
        if !start() {
            // A value the host never produces: the comparison fails at once.
            s.push(f32::NAN);
            return;
        }
        let mut next = [0usize; 3];
        let mut queue = [RfrMeasurement::zeroed(0); 5];
        let mut state = RfrState::default();
        let mut control = RfrControl::default();
        let mut sensors = RfrSensorData::default();
        for (i, row) in rec::IMU.iter().enumerate() {
            let tick = i as u32 + 1;
            let n = entries_at(tick, &mut next, &mut queue);
            for m in queue.iter().take(n) {
                push(m);
            }
            set_flying(true);
            estimator_step(&mut state, tick);
            let (g, a) = row.split_at(3);
            sensors.gyro = axis(g);
            sensors.acc = axis(a);
            controller_step(&mut control, &setpoint(tick), &sensors, &state, tick);
            // All of state_t as written (legacy Euler angles and gravity-free
            // acceleration included), then control_t's force and torque.
            let (q, e) = (&state.attitude_quaternion, &state.attitude);
            s.extend(&[
                state.position.x,
                state.position.y,
                state.position.z,
                state.velocity.x,
                state.velocity.y,
                state.velocity.z,
                q.x,
                q.y,
                q.z,
                q.w,
                e.roll,
                e.pitch,
                e.yaw,
                state.acc.x,
                state.acc.y,
                state.acc.z,
                control.thrust_si,
                control.torque[0],
                control.torque[1],
                control.torque[2],
            ]);
        }
    });
}

fn finite_state(s: &RfrState) -> bool {
    let q = &s.attitude_quaternion;
    [
        s.position.x,
        s.position.y,
        s.position.z,
        s.velocity.x,
        s.velocity.y,
        s.velocity.z,
        q.x,
        q.y,
        q.z,
        q.w,
        s.acc.z,
        s.attitude.pitch,
    ]
    .iter()
    .all(|v| v.is_finite())
}

fn command_ok(c: &RfrControl) -> bool {
    c.control_mode == CONTROL_MODE_FORCE_TORQUE
        && c.thrust_si.is_finite()
        && c.thrust_si >= 0.0
        && c.torque.iter().all(|t| t.is_finite())
}

fn bad_input_defined_outputs() -> CaseResult {
    exclusive(|| {
        if !start() {
            return Err("init/test hooks");
        }
        let (nan, inf) = (f32::NAN, f32::INFINITY);
        let mut state = RfrState::default();
        let mut control = RfrControl::default();
        let sensors = RfrSensorData::default();
        let rest_g = imu_entry(MEAS_GYROSCOPE, axis(&[0.0, 0.0, 0.0]));
        let rest_a = imu_entry(MEAS_ACCELERATION, axis(&[0.0, 0.0, 1.0]));
        // Warm up at rest.
        for tick in 1..=100u32 {
            push(&rest_g);
            push(&rest_a);
            estimator_step(&mut state, tick);
            controller_step(&mut control, &setpoint(tick), &sensors, &state, tick);
        }
        if !command_ok(&control) || control.thrust_si <= 0.0 {
            return Err("no thrust after warm-up");
        }
        // NaN/∞ in every IMU axis and beyond the BMI088's range: refused, counted.
        let faults0 = app::log().est_faults;
        for v in [nan, inf, -inf, 1e9] {
            for k in 0..3 {
                let mut a = [0.0, 0.0, 1.0];
                a[k] = v;
                if push(&imu_entry(MEAS_GYROSCOPE, axis(&a)))
                    || push(&imu_entry(MEAS_ACCELERATION, axis(&a)))
                {
                    return Err("bad IMU entry accepted");
                }
            }
        }
        if app::log().est_faults != faults0 + 24 {
            return Err("bad IMU entries not counted");
        }
        // Non-finite flow, ranges, positions; absurd flow dt: never fused.
        for v in [nan, inf, -inf] {
            if push(&flow_entry(0, v, 0.0, 0.01))
                || push(&tof_entry(0, v))
                || push(&position_entry(0.0, v, 0.5, 0.01))
            {
                return Err("non-finite flow/ToF/position fused");
            }
        }
        for dt in [0.0, -1.0, 2.0, 1e30, nan, inf] {
            if push(&flow_entry(0, 1.0, 1.0, dt)) {
                return Err("flow with absurd dt fused");
            }
        }
        // A full queue (20 entries) of mixed measurements in one tick, bad ones among
        // them, then a tick with no entries at all.
        let mixed = [
            rest_g,
            rest_a,
            flow_entry(101, 0.5, -0.5, 0.01),
            tof_entry(101, 0.5),
            position_entry(0.0, 0.0, 0.5, 0.01),
            imu_entry(MEAS_GYROSCOPE, axis(&[nan, 0.0, 0.0])),
            rest_a,
            flow_entry(101, inf, 0.0, 0.01),
            tof_entry(101, -1.0),
            position_entry(0.0, 0.0, 0.5, nan),
            rest_g,
            imu_entry(MEAS_ACCELERATION, axis(&[0.0, 40.0, 1.0])),
            RfrMeasurement::zeroed(11), // barometer: not used by rfr
            flow_entry(101, 0.5, 0.5, 1e6),
            rest_g,
            rest_a,
            RfrMeasurement::zeroed(200), // not a firmware type
            tof_entry(101, nan),
            rest_g,
            rest_a,
        ];
        let log0 = app::log();
        for m in &mixed {
            push(m);
        }
        estimator_step(&mut state, 101);
        controller_step(&mut control, &setpoint(102), &sensors, &state, 102);
        if !finite_state(&state) || !command_ok(&control) {
            return Err("non-finite output after a mixed burst");
        }
        estimator_step(&mut state, 102); // empty queue
        controller_step(&mut control, &setpoint(104), &sensors, &state, 104);
        let log1 = app::log();
        if !finite_state(&state) || !command_ok(&control) || control.thrust_si <= 0.0 {
            return Err("no defined output after an empty tick");
        }
        if log1.est_faults != log0.est_faults + 2 || log1.est_ignored != log0.est_ignored + 2 {
            return Err("mixed burst: bad IMU entries or unused types not counted");
        }
        if (state.position.z - 0.5).abs() > 0.05 {
            return Err("estimate moved away from the valid measurements");
        }
        // A burst far beyond the queue's 20 entries (1 s of samples at once).
        for _ in 0..1000 {
            push(&imu_entry(MEAS_GYROSCOPE, axis(&[5.0, -5.0, 1.0])));
            push(&rest_a);
        }
        estimator_step(&mut state, 105);
        if !finite_state(&state) {
            return Err("non-finite estimate after a 2000-entry burst");
        }
        // Absurd tick steps for the controller (backwards, a jump, the wrap): defined.
        for tick in [4u32, 1_000_000, u32::MAX - 1, 0, 2] {
            controller_step(&mut control, &setpoint(tick), &sensors, &state, tick);
            if !command_ok(&control) {
                return Err("non-finite command after a tick jump");
            }
        }
        // Absurd setpoint angles: refused (counted), the last command held, finite.
        let f0 = app::log().ctrl_faults;
        let mut att = RfrSetpoint::default();
        att.mode.roll = MODE_ABS;
        att.mode.pitch = MODE_ABS;
        att.mode.yaw = MODE_ABS;
        att.attitude.yaw = 1e30;
        att.thrust = 30000.0;
        controller_step(&mut control, &att, &sensors, &state, 6);
        if !command_ok(&control) || app::log().ctrl_faults != f0 + 1 {
            return Err("absurd attitude setpoint not refused");
        }
        // Non-finite state and sensors into the controller: finite output, then zero.
        let mut bad = state;
        bad.position.z = nan;
        let bad_sensors = RfrSensorData {
            gyro: axis(&[inf, 0.0, 0.0]),
            ..RfrSensorData::default()
        };
        for tick in 8..=400u32 {
            controller_step(&mut control, &setpoint(tick), &bad_sensors, &bad, tick);
            if !command_ok(&control) {
                return Err("non-finite or wrong-mode command");
            }
        }
        if control.thrust_si != 0.0 || control.torque != [0.0; 3] {
            return Err("no zero thrust after the fault hold time");
        }
        if app::log().ctrl_faults < f0 + 100 {
            return Err("controller faults not counted");
        }
        Ok(())
    })
}
