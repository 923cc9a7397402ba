//! The Crazyflie firmware's own C as peers (`--features firmware-c`): `controllerLee` +
//! `powerDistribution`, `sensfusion6UpdateQ` built as Mahony and as Madgwick, and the
//! kalman core's predict, updates and finalize, compiled from the firmware snapshot at
//! benchmark time by `cpeer/build.py` with the firmware's flags and driven by the same
//! inputs as rfr's rows (converted to the firmware's units outside the measured calls).

use crate::inputs;
use crate::Bench;
use core::hint::black_box;
use firmware::convert;
use rfr_stm32f405::cases::firmware_figure8 as rec;

extern "C" {
    fn rfr_c_lee_init();
    fn rfr_c_lee_load(r: *const f32, x: *const f32);
    fn rfr_c_lee_run();
    fn rfr_c_lee_thrust() -> f32;
    fn rfr_c_lee_torque(out: *mut f32);
    fn rfr_c_lee_model(out: *mut f32);
    fn sensfusion6Init();
    fn sensfusion6UpdateQ(gx: f32, gy: f32, gz: f32, ax: f32, ay: f32, az: f32, dt: f32);
    fn mw_sensfusion6Init();
    fn mw_sensfusion6UpdateQ(gx: f32, gy: f32, gz: f32, ax: f32, ay: f32, az: f32, dt: f32);
    fn rfr_c_kalman_init(x: f32, y: f32, z: f32);
    fn rfr_c_kalman_load_imu(acc: *const f32, gyro: *const f32, now_ms: u32);
    fn rfr_c_kalman_predict();
    fn rfr_c_kalman_finalize() -> bool;
    fn rfr_c_kalman_load_flow(dpx: f32, dpy: f32, std: f32, dt: f32, gyro: *const f32);
    fn rfr_c_kalman_flow();
    fn rfr_c_kalman_load_tof(distance: f32, std: f32);
    fn rfr_c_kalman_tof();
    fn rfr_c_kalman_load_position(x: f32, y: f32, z: f32, std: f32);
    fn rfr_c_kalman_position();
    fn rfr_c_kalman_position_estimate(out: *mut f32);
}

/// Runs every firmware-C peer; false if one of them produced a non-finite result.
pub fn run_all() -> bool {
    let mut ok = lee();
    ok &= lee_matches_firmware();
    complementary();
    ok &= kalman();
    ok
}

/// `controllerLee` + `powerDistribution` + `powerDistributionCap` on rfr's Lee inputs
/// (the firmware's controller has no snap feed-forward: compare with rfr's
/// firmware-compatible row).
fn lee() -> bool {
    // SAFETY: plain C functions of the linked firmware objects; they touch only their
    // own statics, and the pointers are to live arrays of the lengths the shim reads.
    unsafe { rfr_c_lee_init() };
    let mut b = Bench::new("control/firmware-c/lee_step+power");
    let mut ok = true;
    for k in 0..200 {
        let (x, sp) = inputs::lee_inputs(k);
        let control::Setpoint::Position(r) = sp else {
            return false;
        };
        let (rin, xin) = c_inputs(&r, &x);
        // SAFETY: as above.
        unsafe { rfr_c_lee_load(rin.as_ptr(), xin.as_ptr()) };
        // SAFETY: as above.
        b.call(&mut || unsafe { rfr_c_lee_run() });
        // SAFETY: as above.
        ok &= unsafe { rfr_c_lee_thrust() }.is_finite();
    }
    b.finish(format_args!(""));
    ok
}

/// rfr's Lee input in the units and order of the shim's `rfr_c_lee_load` (deg, deg/s).
fn c_inputs(r: &control::Reference<f32>, x: &control::VehicleState<f32>) -> ([f32; 14], [f32; 13]) {
    let deg = 180.0 / core::f32::consts::PI;
    let rin = [
        r.position[0],
        r.position[1],
        r.position[2],
        r.velocity[0],
        r.velocity[1],
        r.velocity[2],
        r.acceleration[0],
        r.acceleration[1],
        r.acceleration[2],
        r.jerk[0],
        r.jerk[1],
        r.jerk[2],
        r.yaw * deg,
        r.yaw_rate * deg,
    ];
    let q = x.attitude;
    let xin = [
        x.position[0],
        x.position[1],
        x.position[2],
        x.velocity[0],
        x.velocity[1],
        x.velocity[2],
        q.x,
        q.y,
        q.z,
        q.w,
        x.angular_velocity[0] * deg,
        x.angular_velocity[1] * deg,
        x.angular_velocity[2] * deg,
    ];
    (rin, xin)
}

/// f32 → f64, exactly.
fn v64(v: &linalg::Vector3<f32>) -> linalg::Vector3<f64> {
    linalg::Vector3::new(v[0] as f64, v[1] as f64, v[2] as f64)
}

/// rfr's firmware-compatible Lee step with the firmware's gains against `controllerLee`
/// itself, on the 200 inputs of the Lee rows: each phase from zeroed integrators on both
/// sides (rfr's ∫e_R clamp then never binds; the firmware has none), rfr's model set to
/// the C controller's mass and inertia. Fails (and prints the worst phase) unless thrust
/// and torque agree within `LEE_VS_FIRMWARE_C`. rfr runs in f64 on the (exactly widened)
/// f32 inputs: the same generic code as the f32 flight step, but a second f32 caller of
/// it would change how LLVM inlines the benchmarked rows and move their counts.
fn lee_matches_firmware() -> bool {
    use control::{Config, FeedForward, LeeController, LeeGains, Params};
    use core::fmt::Write;
    use rfr_stm32f405::tolerances::LEE_VS_FIRMWARE_C as TOL;
    let mut model = [0.0f32; 4];
    // SAFETY: the shim's init and accessors; `model` has the 4 floats it writes.
    unsafe {
        rfr_c_lee_init();
        rfr_c_lee_model(model.as_mut_ptr());
    }
    let mut params = Params::<f64>::crazyflie(model[0] as f64);
    params.inertia = linalg::Vector3::new(model[1] as f64, model[2] as f64, model[3] as f64);
    let (mut worst_t, mut worst_tau, mut worst_k) = (0.0f64, 0.0f64, 0);
    let mut finite = true;
    for k in 0..200 {
        let (x, sp) = inputs::lee_inputs(k);
        let control::Setpoint::Position(r) = sp else {
            return false;
        };
        let (rin, xin) = c_inputs(&r, &x);
        let mut tau_c = [0.0f32; 3];
        // SAFETY: as in `lee`; `tau_c` has the 3 floats the shim writes.
        let thrust_c = unsafe {
            rfr_c_lee_init();
            rfr_c_lee_load(rin.as_ptr(), xin.as_ptr());
            rfr_c_lee_run();
            rfr_c_lee_torque(tau_c.as_mut_ptr());
            rfr_c_lee_thrust()
        };
        let x64 = control::VehicleState {
            position: v64(&x.position),
            velocity: v64(&x.velocity),
            attitude: linalg::Quaternion {
                w: x.attitude.w as f64,
                x: x.attitude.x as f64,
                y: x.attitude.y as f64,
                z: x.attitude.z as f64,
            },
            angular_velocity: v64(&x.angular_velocity),
        };
        let r64 = control::Reference {
            position: v64(&r.position),
            velocity: v64(&r.velocity),
            acceleration: v64(&r.acceleration),
            jerk: v64(&r.jerk),
            snap: r.snap.as_ref().map(v64),
            yaw: r.yaw as f64,
            yaw_rate: r.yaw_rate as f64,
            yaw_acceleration: r.yaw_acceleration as f64,
            angular_velocity: r.angular_velocity.as_ref().map(v64),
            angular_acceleration: r.angular_acceleration.as_ref().map(v64),
        };
        let mut ctrl = LeeController::<f64>::new(
            LeeGains::firmware(),
            params,
            Config {
                feed_forward: FeedForward::FirmwareCompat,
                ..Config::default()
            },
        );
        let out = ctrl.step(&x64, &control::Setpoint::Position(r64), 0.002);
        if out.fault.is_some() {
            return false;
        }
        let c = out.command;
        let scale = tau_c.iter().fold(0.0f64, |m, v| m.max(v.abs() as f64));
        let d_tau =
            (0..3).fold(0.0f64, |m, i| m.max((c.torque[i] - tau_c[i] as f64).abs())) / scale;
        let d_t = (c.thrust - thrust_c as f64).abs() / (thrust_c as f64).abs();
        finite &= d_tau.is_finite() && d_t.is_finite();
        if d_tau > worst_tau {
            (worst_tau, worst_k) = (d_tau, k);
        }
        worst_t = worst_t.max(d_t);
    }
    let ok = finite && worst_t <= TOL.thrust_rel as f64 && worst_tau <= TOL.torque_rel as f64;
    let _ = writeln!(
        crate::Out,
        "check lee-vs-firmware-c: 200 phases, thrust rel. err. max {worst_t:.2e} (limit {:.0e}), torque rel. err. max {worst_tau:.2e} at phase {worst_k} (limit {:.0e}): {}",
        TOL.thrust_rel,
        TOL.torque_rel,
        if ok { "ok" } else { "FAILED" }
    );
    ok
}

/// `sensfusion6UpdateQ` (Mahony, the cf2 default, and the Madgwick build) on the
/// recorded IMU in the firmware's units (deg/s, g), at 1 kHz as rfr's rows.
fn complementary() {
    type Update = unsafe extern "C" fn(f32, f32, f32, f32, f32, f32, f32);
    type Init = unsafe extern "C" fn();
    let builds: [(&'static str, Init, Update); 2] = [
        (
            "estimators/firmware-c/mahony",
            sensfusion6Init,
            sensfusion6UpdateQ,
        ),
        (
            "estimators/firmware-c/madgwick",
            mw_sensfusion6Init,
            mw_sensfusion6UpdateQ,
        ),
    ];
    for (name, init, update) in builds {
        // SAFETY: the firmware's init, on its own statics.
        unsafe { init() };
        let mut b = Bench::new(name);
        for row in rec::IMU.iter() {
            let r = *row;
            // SAFETY: the firmware's update, on its own statics; plain float arguments.
            b.call(&mut || unsafe {
                update(
                    black_box(r[0]),
                    black_box(r[1]),
                    black_box(r[2]),
                    black_box(r[3]),
                    black_box(r[4]),
                    black_box(r[5]),
                    black_box(0.001),
                )
            });
        }
        b.finish(format_args!(""));
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Part {
    Predict,
    Finalize,
    Flow,
    Tof,
    Position,
}

/// The kalman core along the recorded figure-8 as the firmware's estimator task runs it
/// (with rfr's rows' schedule): every 10 IMU samples `kalmanCorePredict` with their mean
/// and `kalmanCoreAddProcessNoise`, each measurement at its tick (flow with the latest
/// gyro sample in deg/s, as the firmware passes it), `kalmanCoreFinalize` once per 10 ms
/// cycle. One component per part.
fn kalman() -> bool {
    let parts = [
        (Part::Predict, "estimators/firmware-c/kalman_predict+noise"),
        (Part::Flow, "estimators/firmware-c/kalman_flow"),
        (Part::Tof, "estimators/firmware-c/kalman_tof"),
        (Part::Position, "estimators/firmware-c/kalman_position"),
        (Part::Finalize, "estimators/firmware-c/kalman_finalize"),
    ];
    let mut ok = true;
    for (part, name) in parts {
        let p0 = inputs::start_position();
        // SAFETY: plain C functions of the linked firmware objects on their own statics;
        // every pointer is to a live array of the length the shim reads or writes.
        unsafe { rfr_c_kalman_init(p0[0], p0[1], p0[2]) };
        let mut b = Bench::new(name);
        let run = |b: &mut Bench, me: Part, f: unsafe extern "C" fn()| {
            if me == part {
                // SAFETY: as above.
                b.call(&mut || unsafe { f() });
            } else {
                // SAFETY: as above.
                unsafe { f() };
            }
        };
        let (mut gs, mut as_) = ([0.0f32; 3], [0.0f32; 3]);
        for (i, row) in rec::IMU.iter().enumerate() {
            let tick = i as u32 + 1;
            for k in 0..3 {
                gs[k] += row[k];
                as_[k] += row[3 + k];
            }
            let latest = [row[0], row[1], row[2]];
            let cycle = (i + 1) % 10 == 0;
            if cycle {
                // The firmware's sub-samplers: the mean times GRAVITY_MAGNITUDE (m/s²)
                // and DEG_TO_RAD (rad/s).
                let g = gs.map(|v| v * 0.1 * (core::f32::consts::PI / 180.0));
                let a = as_.map(|v| v * 0.1 * 9.81);
                // SAFETY: as above.
                unsafe { rfr_c_kalman_load_imu(a.as_ptr(), g.as_ptr(), tick) };
                run(&mut b, Part::Predict, rfr_c_kalman_predict);
                gs = [0.0; 3];
                as_ = [0.0; 3];
            }
            if let Some(&(_, dpx, dpy, dt)) = rec::FLOW.iter().find(|m| m.0 == tick) {
                // SAFETY: as above.
                unsafe { rfr_c_kalman_load_flow(dpx, dpy, 2.0, dt, latest.as_ptr()) };
                run(&mut b, Part::Flow, rfr_c_kalman_flow);
            }
            if let Some(&(_, d)) = rec::TOF.iter().find(|m| m.0 == tick) {
                // SAFETY: as above.
                unsafe { rfr_c_kalman_load_tof(d, convert::tof_std(d)) };
                run(&mut b, Part::Tof, rfr_c_kalman_tof);
            }
            if let Some(&(_, x, y, z)) = rec::POSITION.iter().find(|m| m.0 == tick) {
                // SAFETY: as above.
                unsafe { rfr_c_kalman_load_position(x, y, z, 0.001) };
                run(&mut b, Part::Position, rfr_c_kalman_position);
            }
            if cycle {
                run(&mut b, Part::Finalize, finalize);
            }
        }
        let mut p = [0.0f32; 3];
        // SAFETY: as above.
        unsafe { rfr_c_kalman_position_estimate(p.as_mut_ptr()) };
        ok &= p.iter().all(|v| v.is_finite());
        b.finish(format_args!(
            " final_x={:.3} final_y={:.3} final_z={:.3}",
            p[0], p[1], p[2]
        ));
    }
    ok
}

/// `kalmanCoreFinalize` as a `void` call (its result only says whether it reset).
unsafe extern "C" fn finalize() {
    // SAFETY: the caller's contract (the linked firmware objects).
    black_box(unsafe { rfr_c_kalman_finalize() });
}
