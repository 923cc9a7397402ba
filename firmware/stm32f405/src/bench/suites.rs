//! The benchmarked components, one [`Bench`] each, in report order. Names are
//! `<area>/<impl>/<what>`; the report pairs rfr's entries with their peers by name.

use crate::inputs::{self, Meas};
use crate::Bench;
use control::{Config, FeedForward, LeeController, LeeGains, Mixer, Params};
use core::hint::black_box;
use dense_mekf::DenseMekf;
use estimators::{FilterError, Madgwick, Mahony, Mekf, MekfConfig};
use firmware::abi::*;
use firmware::app;
use linalg::decomp::Cholesky;
use linalg::{Matrix9, Quaternion, Real, Vector3, Vector9};
use planning::{flat_state, Vehicle};

type N9 = nalgebra::SMatrix<f32, 9, 9>;

/// Runs every suite; false if a component failed on its inputs.
pub fn run_all() -> bool {
    let mut ok = true;
    linalg_ops();
    control_step();
    complementary();
    ok &= mekf_rfr();
    mekf_parts();
    mekf_dense();
    planning_eval();
    ok &= crate::qp::qp();
    #[cfg(feature = "osqp-c")]
    {
        ok &= crate::qp::osqp_c::slalom();
    }
    ok &= full_tick();
    #[cfg(feature = "firmware-c")]
    {
        ok &= crate::cpeer::run_all();
    }
    ok
}

fn nal(m: &Matrix9<f32>) -> N9 {
    dense_mekf::to_nalgebra(m)
}

/// 9×9 products and the Cholesky solve, linalg and nalgebra, eight input sets each.
fn linalg_ops() {
    let sets: [(Matrix9<f32>, Matrix9<f32>, Matrix9<f32>); 8] = core::array::from_fn(|k| {
        let k = k as u32;
        (
            inputs::matrix9(1 + 3 * k),
            inputs::matrix9(2 + 3 * k),
            inputs::spd9(7 + k),
        )
    });
    let mut b = Bench::new("linalg/rfr/matmul9");
    for (x, y, _) in &sets {
        // By reference, as nalgebra's row below.
        b.call(&mut || {
            black_box(black_box(x) * black_box(y));
        });
    }
    b.finish(format_args!(""));
    let mut b = Bench::new("linalg/nalgebra/matmul9");
    for (x, y, _) in &sets {
        let (x, y) = (nal(x), nal(y));
        b.call(&mut || {
            black_box(black_box(&x) * black_box(&y));
        });
    }
    b.finish(format_args!(""));
    let mut b = Bench::new("linalg/rfr/sandwich9");
    let mut out = Matrix9::zeros();
    for (a, _, p) in &sets {
        b.call(&mut || {
            black_box(a).sandwich_into(black_box(p), &mut out);
            black_box(&out);
        });
    }
    b.finish(format_args!(""));
    let mut b = Bench::new("linalg/nalgebra/sandwich9");
    for (a, _, p) in &sets {
        let (a, p) = (nal(a), nal(p));
        b.call(&mut || {
            let a = black_box(&a);
            black_box(a * black_box(&p) * a.transpose());
        });
    }
    b.finish(format_args!(""));
    let rhs = Vector9::from_fn(|i, _| 0.1 * i as f32 - 0.3);
    let mut b = Bench::new("linalg/rfr/cholesky_solve9");
    for (_, _, p) in &sets {
        b.call(&mut || {
            if let Some(f) = Cholesky::new(black_box(p)) {
                black_box(f.solve(black_box(&rhs)));
            }
        });
    }
    b.finish(format_args!(""));
    let mut b = Bench::new("linalg/nalgebra/cholesky_solve9");
    let nrhs = nalgebra::SVector::<f32, 9>::from_fn(|i, _| 0.1 * i as f32 - 0.3);
    for (_, _, p) in &sets {
        let p = nal(p);
        b.call(&mut || {
            if let Some(f) = black_box(p).cholesky() {
                black_box(f.solve(black_box(&nrhs)));
            }
        });
    }
    b.finish(format_args!(""));
}

/// One Lee step plus the power distribution, 200 phases: full feed-forward, and the
/// firmware-compatible mode (no angular-acceleration feed-forward, as the firmware's
/// `controllerLee`, its like-for-like peer).
fn control_step() {
    for (name, ff) in [
        ("control/rfr/lee_step+power", FeedForward::Full),
        (
            "control/rfr/lee_step+power_compat",
            FeedForward::FirmwareCompat,
        ),
    ] {
        let mut ctrl = LeeController::<f32>::new(
            LeeGains::tuned(),
            Params::crazyflie(0.0347),
            Config {
                feed_forward: ff,
                ..Config::default()
            },
        );
        let mixer = Mixer::<f32>::crazyflie();
        let mut b = Bench::new(name);
        b.state(&ctrl);
        b.state(&mixer);
        for k in 0..200 {
            let (x, sp) = inputs::lee_inputs(k);
            b.call(&mut || {
                let out = ctrl.step(black_box(&x), black_box(&sp), black_box(0.002));
                black_box(mixer.distribute(out.command.thrust, &out.command.torque, None));
            });
        }
        b.finish(format_args!(""));
    }
}

/// Mahony and Madgwick on the recorded IMU (1 kHz). Each update is called through a
/// function pointer, so the filter's own `update` is one out-of-line function in the ELF
/// (as the firmware C's `sensfusion6UpdateQ`, which its peer calls the same way) and the
/// report can count it alone, apart from the closure's argument handling.
fn complementary() {
    type Upd<F> = fn(&mut F, &Vector3<f32>, &Vector3<f32>, f32) -> Result<(), FilterError>;
    let update: Upd<Mahony<f32>> = black_box(Mahony::<f32>::update);
    let mut m = Mahony::<f32>::default();
    let mut b = Bench::new("estimators/rfr/mahony");
    b.state(&m);
    for i in 0..inputs::imu_len() {
        let (g, a) = inputs::imu(i);
        b.call(&mut || {
            let _ = black_box(update(
                &mut m,
                black_box(&g),
                black_box(&a),
                black_box(0.001),
            ));
        });
    }
    b.finish(format_args!(""));
    let update: Upd<Madgwick<f32>> = black_box(Madgwick::<f32>::update);
    let mut m = Madgwick::<f32>::default();
    let mut b = Bench::new("estimators/rfr/madgwick");
    b.state(&m);
    for i in 0..inputs::imu_len() {
        let (g, a) = inputs::imu(i);
        b.call(&mut || {
            let _ = black_box(update(
                &mut m,
                black_box(&g),
                black_box(&a),
                black_box(0.001),
            ));
        });
    }
    b.finish(format_args!(""));
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Part {
    /// Nothing measured (a replay to reach a realistic state).
    None,
    Predict,
    Flow,
    Tof,
    Position,
    /// The attitude reset after a tick's updates.
    Finalize,
}

/// The filter a replay starts from: the recording's first position, level.
fn rfr_filter() -> Option<Mekf<f32>> {
    let mut f = Mekf::new(
        MekfConfig::default(),
        inputs::start_position(),
        Quaternion::identity(),
    )
    .ok()?;
    f.set_flying(true);
    Some(f)
}

/// A prediction step: mean gyro, mean specific force, dt.
type PredictFn<'a> = dyn FnMut(&Vector3<f32>, &Vector3<f32>, f32) + 'a;

/// Replays the recording through `step_predict` (every 10 IMU samples, their mean over
/// 10 ms — the firmware's 100 Hz prediction), `step_meas` (each measurement at its
/// tick) and `finalize` (once after the measurements of a tick that had any, as the
/// firmware's estimator loop); only the calls of `part` are measured.
fn replay(
    part: Part,
    b: &mut Bench,
    predict: &mut PredictFn,
    meas: &mut dyn FnMut(Meas, &Vector3<f32>),
    finalize: &mut dyn FnMut(),
) {
    let (mut gs, mut as_) = (Vector3::zeros(), Vector3::zeros());
    for i in 0..inputs::imu_len() {
        let (g, a) = inputs::imu(i);
        gs += g;
        as_ += a;
        let latest = g;
        if (i + 1) % 10 == 0 {
            let (gm, am) = (gs * 0.1, as_ * 0.1);
            if part == Part::Predict {
                b.call(&mut || predict(black_box(&gm), black_box(&am), black_box(0.01)));
            } else {
                predict(&gm, &am, 0.01);
            }
            gs = Vector3::zeros();
            as_ = Vector3::zeros();
        }
        let mut any = false;
        inputs::measurements(i as u32 + 1, &mut |m| {
            any = true;
            let mine = matches!(
                (part, m),
                (Part::Flow, Meas::Flow(..))
                    | (Part::Tof, Meas::Tof(..))
                    | (Part::Position, Meas::Position(..))
            );
            if mine {
                b.call(&mut || meas(black_box(m), black_box(&latest)));
            } else {
                meas(m, &latest);
            }
        });
        if any {
            if part == Part::Finalize {
                b.call(&mut || finalize());
            } else {
                finalize();
            }
        }
    }
}

const PARTS: [(Part, &str, &str); 5] = [
    (
        Part::Predict,
        "estimators/rfr/mekf_predict",
        "estimators/dense/mekf_predict",
    ),
    (
        Part::Flow,
        "estimators/rfr/mekf_flow",
        "estimators/dense/mekf_flow",
    ),
    (
        Part::Tof,
        "estimators/rfr/mekf_tof",
        "estimators/dense/mekf_tof",
    ),
    (
        Part::Position,
        "estimators/rfr/mekf_position",
        "estimators/dense/mekf_position",
    ),
    (
        Part::Finalize,
        "estimators/rfr/mekf_finalize",
        "estimators/dense/mekf_finalize",
    ),
];

/// rfr's MEKF: prediction and each measurement update along the recorded figure-8.
fn mekf_rfr() -> bool {
    let mut ok = true;
    for (part, name, _) in PARTS {
        let Some(mut f) = rfr_filter() else {
            return false;
        };
        let mut b = Bench::new(name);
        b.state(&f);
        let fr = core::cell::RefCell::new(&mut f);
        replay(
            part,
            &mut b,
            &mut |g, a, dt| {
                let _ = fr.borrow_mut().predict(g, a, dt);
            },
            &mut |m, _| {
                let mut f = fr.borrow_mut();
                match m {
                    Meas::Flow(x, y, s, dt) => {
                        black_box(f.update_flow(x, y, s, dt));
                    }
                    Meas::Tof(d, s) => {
                        black_box(f.update_tof(d, s));
                    }
                    Meas::Position(p) => {
                        black_box(f.update_position(&p, 0.001));
                    }
                }
            },
            &mut || fr.borrow_mut().finalize(),
        );
        let st = *f.stats();
        ok &= f.position().is_finite();
        b.finish(format_args!(
            " fused={} gated={} rejected={}",
            st.fused,
            st.gated,
            st.rejected_non_finite + st.rejected_out_of_range + st.rejected_numeric
        ));
    }
    ok
}

/// The generated pieces of rfr's MEKF alone, at the filter's state after the replay:
/// where a prediction's and an update's instructions go.
fn mekf_parts() {
    use estimators::generated::{mekf_flow, mekf_position, mekf_predict, mekf_reset, mekf_tof};
    let Some(mut f) = rfr_filter() else {
        return;
    };
    {
        let fr = core::cell::RefCell::new(&mut f);
        let mut none = Bench::new("unused");
        replay(
            Part::None,
            &mut none,
            &mut |g, a, dt| {
                let _ = fr.borrow_mut().predict(g, a, dt);
            },
            &mut |m, _| {
                let mut f = fr.borrow_mut();
                match m {
                    Meas::Flow(x, y, s, dt) => {
                        let _ = f.update_flow(x, y, s, dt);
                    }
                    Meas::Tof(d, s) => {
                        let _ = f.update_tof(d, s);
                    }
                    Meas::Position(p) => {
                        let _ = f.update_position(&p, 0.001);
                    }
                }
            },
            &mut || fr.borrow_mut().finalize(),
        );
    }
    let (x, r, p0) = (*f.state(), *f.rotation(), *f.covariance());
    let v = f.velocity_body();
    let calls = 32;
    let mut b = Bench::new("estimators/rfr/gen_predict_covariance");
    for k in 0..calls {
        let (g, a) = inputs::imu(10 * k);
        let q = [1e-6f32; 9];
        let mut p = p0;
        b.call(&mut || {
            mekf_predict::predict_covariance(
                black_box(&r),
                black_box(&v),
                black_box(&g),
                black_box(&a),
                black_box(0.01),
                black_box(&q),
                &mut p,
            );
            black_box(&p);
        });
    }
    b.finish(format_args!(""));
    let mut b = Bench::new("estimators/rfr/gen_reset_covariance");
    for k in 0..calls {
        let d = Vector3::new(1e-3, -2e-3, 5e-4 * k as f32);
        let mut p = p0;
        b.call(&mut || {
            mekf_reset::reset_covariance(black_box(&d), &mut p);
            black_box(&p);
        });
    }
    b.finish(format_args!(""));
    type Model = fn(&Vector9<f32>, &linalg::Matrix3<f32>, &mut [f32; 9]) -> f32;
    let models: [(&'static str, Model); 2] = [
        ("estimators/rfr/gen_model_tof", mekf_tof::tof),
        (
            "estimators/rfr/gen_model_position_x",
            mekf_position::position_x,
        ),
    ];
    for (name, m) in models {
        let mut b = Bench::new(name);
        for _ in 0..calls {
            let mut h = [0.0f32; 9];
            b.call(&mut || {
                black_box(m(black_box(&x), black_box(&r), &mut h));
                black_box(&h);
            });
        }
        b.finish(format_args!(""));
    }
    let w = inputs::imu(0).0;
    let mut b = Bench::new("estimators/rfr/gen_model_flow_x");
    for _ in 0..calls {
        let mut h = [0.0f32; 9];
        b.call(&mut || {
            let z = black_box(0.5f32);
            black_box(mekf_flow::flow_x(
                black_box(&x),
                black_box(&r),
                black_box(&w),
                z,
                0.01,
                &mut h,
            ));
            black_box(&h);
        });
    }
    b.finish(format_args!(""));
}

/// The dense nalgebra reference on the same replay (thrust-only prediction as rfr's
/// flying filter, the same models and noise).
fn mekf_dense() {
    for (part, _, name) in PARTS {
        let Some(init) = rfr_filter() else {
            return;
        };
        let mut d = DenseMekf::new(init.position(), init.attitude(), init.covariance());
        let mut b = Bench::new(name);
        b.state(&d);
        let dr = core::cell::RefCell::new(&mut d);
        replay(
            part,
            &mut b,
            &mut |g, a, dt| {
                dr.borrow_mut()
                    .predict(g, &Vector3::new(0.0, 0.0, a[2]), dt);
            },
            &mut |m, w| {
                let mut d = dr.borrow_mut();
                match m {
                    Meas::Flow(x, y, s, dt) => {
                        black_box(d.update_flow(x, y, s, dt, w));
                    }
                    Meas::Tof(r, s) => {
                        black_box(d.update_tof(r, s));
                    }
                    Meas::Position(p) => {
                        black_box(d.update_position(&p, 0.001));
                    }
                }
            },
            &mut || dr.borrow_mut().reset_attitude(),
        );
        b.finish(format_args!(""));
    }
}

/// Trajectory evaluation and the flatness map (f32), 64 times along 7 s.
fn planning_eval() {
    let traj = inputs::trajectory::<f32>();
    let vehicle = Vehicle::<f32>::crazyflie21_logging();
    let times: [f32; 64] = core::array::from_fn(inputs::trajectory_time::<f32>);
    let mut b = Bench::new("planning/rfr/eval");
    b.state(&traj);
    for t in times {
        b.call(&mut || {
            black_box(black_box(&traj).eval(black_box(t)));
        });
    }
    b.finish(format_args!(""));
    let mut b = Bench::new("planning/rfr/flatness");
    for t in times {
        let o = traj.eval(t);
        b.call(&mut || {
            black_box(flat_state(black_box(&vehicle), black_box(&o)));
        });
    }
    b.finish(format_args!(""));
    let mut b = Bench::new("planning/rfr/eval+flatness");
    for t in times {
        b.call(&mut || {
            let o = black_box(&traj).eval(black_box(t));
            black_box(flat_state(black_box(&vehicle), &o));
        });
    }
    b.finish(format_args!(""));
}

/// The figure-8 setpoint at tick `t` (1 kHz), as the on-target replay test.
fn setpoint(tick: u32) -> RfrSetpoint {
    use rfr_stm32f405::cases::firmware_figure8 as rec;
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

/// One full 1 kHz tick through the firmware ABI, as the Crazyflie's stabilizer task runs
/// it: the tick's queue entries (IMU, then flow/ToF/mocap as recorded), the estimator
/// step (MEKF, predicting at 100 Hz) and the controller step (Lee, at its rate).
fn full_tick() -> bool {
    use rfr_stm32f405::cases::firmware_figure8 as rec;
    app::reset_all();
    app::estimator_init();
    app::controller_init();
    app::estimator_set_flying(true);
    let ax = |v: &[f32]| RfrAxis3 {
        x: v[0],
        y: v[1],
        z: v[2],
    };
    let mut state = RfrState::default();
    let mut control = RfrControl::default();
    let mut sensors = RfrSensorData::default();
    let mut b = Bench::new("firmware/rfr/tick_1khz");
    for (i, row) in rec::IMU.iter().enumerate() {
        let tick = i as u32 + 1;
        let sp = setpoint(tick);
        let (g, a) = row.split_at(3);
        let flow = rec::FLOW
            .iter()
            .find(|m| m.0 == tick)
            .map(|&(t, x, y, dt)| RfrFlow {
                timestamp: t,
                dpixelx: x,
                dpixely: y,
                std_dev_x: 2.0,
                std_dev_y: 2.0,
                dt,
            });
        let tof = rec::TOF.iter().find(|m| m.0 == tick).map(|&(t, d)| RfrTof {
            timestamp: t,
            distance: d,
            std_dev: firmware::convert::tof_std(d),
        });
        let pos = rec::POSITION
            .iter()
            .find(|m| m.0 == tick)
            .map(|&(_, x, y, z)| RfrPosition {
                x,
                y,
                z,
                std_dev: 0.001,
                source: 0,
            });
        sensors.gyro = ax(g);
        sensors.acc = ax(a);
        b.call(&mut || {
            app::push_gyro(&ax(g));
            app::push_acc(&ax(a));
            if let Some(f) = &flow {
                app::push_flow(f);
            }
            if let Some(t) = &tof {
                app::push_tof(t);
            }
            if let Some(p) = &pos {
                app::push_position(p);
            }
            app::estimator_step(&mut state, tick);
            app::controller_step(&mut control, &sp, &sensors, &state, tick);
        });
    }
    let fin = state.position.x.is_finite() && control.thrust_si.is_finite();
    b.finish(format_args!(
        " final_x={:.3} final_y={:.3} final_z={:.3}",
        state.position.x, state.position.y, state.position.z
    ));
    fin
}
