//! Analytic checks of the models: hover, free fall, torque-free rotation, conservation,
//! the intermediate-axis flip, 1D and 2D closed forms, mixer geometry, normalisation.
#![allow(clippy::unwrap_used, clippy::expect_used)] // a panic is a test failure

mod common;

use common::*;
use linalg::{Quaternion, Real, Vector3};
use sim::tolerances as tol;
use sim::{
    step, step_raw, Dynamics, Integrator, MotorInput, Planar, PlanarState, Quadrotor,
    QuadrotorParams, QuadrotorState, Vertical, VerticalState, Wrench,
};

fn hover_derivative_is_zero<T: Real>(rel: f64) {
    for params in [
        QuadrotorParams::crazyflie21_stock(),
        QuadrotorParams::crazyflie21_logging(),
        full_params(),
    ] {
        let quad = Quadrotor::<T>::new(&params).unwrap();
        let g = quad.gravity().to_f64();
        let x = quad.hover_state(Vector3::new(T::ONE, T::TWO, T::ONE));
        let f = quad.hover_force();
        for u in [quad.hover_command(), MotorInput::Force([f; 4])] {
            let d = quad.derivative(&x, &u);
            let worst = d
                .velocity
                .amax()
                .max(d.acceleration.amax())
                .max(d.angular_acceleration.amax())
                .to_f64();
            // Full params carry a torque offset: hover is then not an equilibrium of ω;
            // check translation only there.
            let worst = if params.torque_offset == [0.0; 3] {
                worst
            } else {
                d.acceleration.amax().to_f64()
            };
            assert!(worst <= rel * g, "hover derivative {worst} > {}", rel * g);
            assert!(d.motor_rate.iter().all(|r| r.to_f64().abs() <= rel * 1e4));
        }
    }
}

#[test]
fn hover_equilibrium_f64() {
    hover_derivative_is_zero::<f64>(tol::HOVER_REL_F64);
}

#[test]
fn hover_equilibrium_f32() {
    hover_derivative_is_zero::<f32>(tol::HOVER_REL_F32);
}

#[test]
fn hover_holds_over_many_steps() {
    let quad = Quadrotor::<f64>::new(&QuadrotorParams::crazyflie21_logging()).unwrap();
    let x0 = quad.hover_state(Vector3::new(0.0, 0.0, 1.0));
    for m in Integrator::ALL {
        let x = sim::simulate(&quad, &x0, &quad.hover_command(), 1e-3, 10_000, m).unwrap();
        // 10 000 steps × (HOVER_REL g) residual acceleration → ½ a t² over 10 s.
        let bound = 0.5 * tol::HOVER_REL_F64 * 9.81 * 100.0;
        assert!((x.position - x0.position).amax() <= bound, "{m:?}");
        assert!(
            angle_between(&x.attitude, &x0.attitude) <= tol::HOVER_ATTITUDE,
            "{m:?}"
        );
    }
}

#[test]
fn free_fall_matches_half_g_t2() {
    let quad = Quadrotor::<f64>::new(&QuadrotorParams::crazyflie21_logging()).unwrap();
    let x0 = quad.hover_state(Vector3::new(0.0, 0.0, 10.0));
    let off = MotorInput::Rpm([0.0; 4]);
    let (h, n) = (1e-3, 1000usize);
    let g = 9.81;
    for m in [Integrator::Rk4, Integrator::ExpRk4] {
        let x = sim::simulate(&quad, &x0, &off, h, n, m).unwrap();
        let t = h * n as f64;
        assert!(
            (x.position.z() - (10.0 - 0.5 * g * t * t)).abs() < tol::FREE_FALL_ABS,
            "{m:?}"
        );
        assert!((x.velocity.z() + g * t).abs() < tol::FREE_FALL_ABS, "{m:?}");
    }
    // Explicit Euler has the exact discrete solution z_n = z0 − g h² n(n−1)/2.
    for m in [Integrator::Euler, Integrator::ExpEuler] {
        let x = sim::simulate(&quad, &x0, &off, h, n, m).unwrap();
        let nf = n as f64;
        let expect = 10.0 - g * h * h * nf * (nf - 1.0) / 2.0;
        assert!(
            (x.position.z() - expect).abs() < tol::FREE_FALL_ABS,
            "{m:?}"
        );
        // ...which differs from ½ g t² by g h t / 2 — the test can tell them apart.
        assert!((x.position.z() - (10.0 - 0.5 * g)).abs() > 1e-3);
    }
}

#[test]
fn torque_free_spin_about_principal_axes_stays() {
    let quad = Quadrotor::<f64>::new(&torque_free([1e-5, 2e-5, 3e-5])).unwrap();
    let off = MotorInput::Rpm([0.0; 4]);
    for axis in 0..3 {
        let mut x = quad.hover_state(Vector3::zeros());
        x.attitude = Quaternion::from_euler(0.3, -0.2, 1.0);
        x.omega = Vector3::unit(axis) * 5.0;
        let e = Vector3::<f64>::unit(axis);
        let world_axis0 = x.attitude.rotate(&e);
        for m in [Integrator::Rk4, Integrator::ExpRk4, Integrator::ExpEuler] {
            let y = sim::simulate(&quad, &x, &off, 1e-3, 10_000, m).unwrap();
            let world_axis = y.attitude.rotate(&e);
            let ang = world_axis0
                .cross(&world_axis)
                .norm()
                .atan2(world_axis0.dot(&world_axis));
            assert!(ang < tol::PRINCIPAL_AXIS_ANGLE, "axis {axis} {m:?}: {ang}");
            assert!(
                (y.omega - x.omega).amax() < tol::PRINCIPAL_AXIS_OMEGA,
                "axis {axis} {m:?}"
            );
            // ...and the spin angle is right: 50 rad about the axis.
            let rot = x.attitude.conjugate() * y.attitude;
            let expect = Quaternion::from_axis_angle(&e, 50.0);
            assert!(
                angle_between(&rot, &expect) < tol::PRINCIPAL_AXIS_SPIN,
                "axis {axis} {m:?}"
            );
        }
    }
}

#[test]
fn asymmetric_body_conserves_momentum_energy_and_flips() {
    let quad = Quadrotor::<f64>::new(&torque_free([1e-5, 2e-5, 3e-5])).unwrap();
    let off = MotorInput::Rpm([0.0; 4]);
    let mut x0 = quad.hover_state(Vector3::zeros());
    x0.omega = Vector3::new(0.01, 5.0, 0.01); // about the intermediate axis
    for m in [Integrator::Rk4, Integrator::ExpRk4] {
        let l0 = quad.angular_momentum_world(&x0);
        let e0 = quad.kinetic_energy(&x0);
        let mut x = x0;
        let (mut max_dl, mut max_de, mut max_dlv) = (0.0f64, 0.0f64, 0.0f64);
        let mut flips = 0;
        let mut sign = 1.0;
        for _ in 0..20_000 {
            x = step(&quad, &x, &off, 1e-3, m).unwrap();
            let l = quad.angular_momentum_world(&x);
            max_dl = max_dl.max((l.norm() - l0.norm()).abs() / l0.norm());
            max_dlv = max_dlv.max((l - l0).amax() / l0.norm());
            max_de = max_de.max((quad.kinetic_energy(&x) - e0).abs() / e0);
            if x.omega.y() * sign < -4.0 {
                flips += 1;
                sign = -sign;
            }
        }
        println!("{m:?}: dL {max_dl:e} dLv {max_dlv:e} dE {max_de:e} flips {flips}");
        assert!(
            max_dl < tol::CONSERVATION_REL_RK4,
            "{m:?} |L| drift {max_dl}"
        );
        assert!(
            max_dlv < tol::MOMENTUM_VECTOR_REL_RK4,
            "{m:?} L drift {max_dlv}"
        );
        assert!(
            max_de < tol::CONSERVATION_REL_RK4,
            "{m:?} energy drift {max_de}"
        );
        assert!(
            flips >= 2,
            "{m:?}: the intermediate axis must flip (flips = {flips})"
        );
    }
    // The same motion about the major axis is stable: no flip.
    let mut x = x0;
    x.omega = Vector3::new(0.01, 0.01, 5.0);
    let mut min_wz = f64::MAX;
    for _ in 0..20_000 {
        x = step(&quad, &x, &off, 1e-3, Integrator::Rk4).unwrap();
        min_wz = min_wz.min(x.omega.z());
    }
    assert!(min_wz > 4.9);
}

#[test]
fn quaternion_renormalisation_policy() {
    let quad = Quadrotor::<f64>::new(&torque_free([1e-5, 2e-5, 3e-5])).unwrap();
    let off = MotorInput::Rpm([0.0; 4]);
    let mut x0 = quad.hover_state(Vector3::zeros());
    x0.omega = Vector3::new(0.0, 0.0, 5.0);
    let h = 1e-3;
    for m in Integrator::ALL {
        let mut x = x0;
        for _ in 0..5000 {
            x = step(&quad, &x, &off, h, m).unwrap();
            assert!(
                (x.attitude.norm() - 1.0).abs() <= tol::QUAT_NORM_F64,
                "{m:?}"
            );
        }
    }
    // Without projection, explicit Euler grows |q| by exactly sqrt(1 + h²|ω|²/4) per
    // step (q̇ ⊥ q): the reason for the policy.
    let mut x = x0;
    let n = 1000;
    for _ in 0..n {
        x = step_raw(&quad, &x, &off, h, Integrator::Euler).unwrap();
    }
    let expect = (1.0 + h * h * 25.0 / 4.0).powf(n as f64 / 2.0);
    assert!((x.attitude.norm() - expect).abs() < tol::EULER_NORM_GROWTH);
    assert!(expect - 1.0 > 3e-3);
    // The exp-map methods keep the norm without projection (to rounding).
    let mut x = x0;
    for _ in 0..n {
        x = step_raw(&quad, &x, &off, h, Integrator::ExpRk4).unwrap();
    }
    assert!((x.attitude.norm() - 1.0).abs() < tol::EXP_MAP_RAW_NORM);
}

#[test]
fn vertical_model_matches_closed_form() {
    let (m, g, d) = (0.0347, 9.81, 0.02);
    let model = Vertical::new(m, g, d, 0.5).unwrap();
    let u = 0.4; // climbs
    let x0 = VerticalState { z: 1.0, vz: -0.5 };
    let v_inf = (u - m * g) / d;
    let k = d / m;
    let exact = |t: f64| {
        let e = (-k * t).exp();
        VerticalState {
            z: x0.z + v_inf * t + (x0.vz - v_inf) * (1.0 - e) / k,
            vz: v_inf + (x0.vz - v_inf) * e,
        }
    };
    for method in [Integrator::Rk4, Integrator::ExpRk4] {
        let x = sim::simulate(&model, &x0, &u, 1e-3, 3000, method).unwrap();
        let e = exact(3.0);
        assert!((x.z - e.z).abs() < tol::ANALYTIC_1D_2D_ABS, "{method:?}");
        assert!((x.vz - e.vz).abs() < tol::ANALYTIC_1D_2D_ABS, "{method:?}");
    }
    // The thrust limit is honoured: a huge command equals the limit.
    let a = sim::simulate(&model, &x0, &1e9, 1e-3, 100, Integrator::Rk4).unwrap();
    let b = sim::simulate(&model, &x0, &0.5, 1e-3, 100, Integrator::Rk4).unwrap();
    assert_eq!(a, b);
    assert!(Vertical::new(0.0, g, d, 0.5).is_err());
    assert!(Vertical::new(m, g, -1.0, 0.5).is_err());
}

#[test]
fn planar_model_matches_closed_form() {
    let (m, i, l, g) = (0.0347, 1.66e-5, 0.0325, 9.81);
    let model = Planar::new(m, i, l, g, 0.5).unwrap();
    // Equal thrusts, fixed tilt: constant acceleration.
    let th = 0.3;
    let x0 = PlanarState {
        y: 0.5,
        z: 1.0,
        theta: th,
        vy: 0.2,
        vz: -0.1,
        theta_rate: 0.0,
    };
    let f = 0.2;
    let t = 2.0;
    let x = sim::simulate(&model, &x0, &[f, f], 1e-3, 2000, Integrator::Rk4).unwrap();
    let ay = -2.0 * f * th.sin() / m;
    let az = 2.0 * f * th.cos() / m - g;
    assert!((x.y - (x0.y + x0.vy * t + 0.5 * ay * t * t)).abs() < tol::ANALYTIC_1D_2D_ABS);
    assert!((x.z - (x0.z + x0.vz * t + 0.5 * az * t * t)).abs() < tol::ANALYTIC_1D_2D_ABS);
    assert!((x.theta - th).abs() < tol::ANALYTIC_1D_2D_ABS);
    // Differential thrust: θ = θ0 + ω0 t + ½ α t² with α = l (f1 − f0) / I.
    let (f0, f1) = (0.08, 0.0801);
    let x0 = PlanarState {
        theta_rate: 0.5,
        ..x0
    };
    let x = sim::simulate(&model, &x0, &[f0, f1], 1e-3, 2000, Integrator::Rk4).unwrap();
    let alpha = l * (f1 - f0) / i;
    let expect = th + 0.5 * t + 0.5 * alpha * t * t;
    assert!((x.theta - expect).abs() < tol::ANALYTIC_1D_2D_ABS);
    // Sign convention: more thrust on the left (+y) rolls positive, and a positive roll
    // accelerates towards −y.
    assert!(alpha > 0.0 && ay < 0.0);
}

#[test]
fn mixer_matches_motor_geometry_and_firmware_power_distribution() {
    let quad = Quadrotor::<f64>::new(&QuadrotorParams::crazyflie21_logging()).unwrap();
    let a = 0.046 / 2f64.sqrt();
    assert!(rel_close(quad.lever(), a));
    // Motor positions: M1 front-right, M2 back-right, M3 back-left, M4 front-left.
    let pos = [
        Vector3::new(a, -a, 0.0),
        Vector3::new(-a, -a, 0.0),
        Vector3::new(-a, a, 0.0),
        Vector3::new(a, a, 0.0),
    ];
    // Yaw reaction sign per motor: τz = κ(−f1 + f2 − f3 + f4).
    let spin = [-1.0, 1.0, -1.0, 1.0];
    let f = [0.07, 0.09, 0.11, 0.085];
    let mut torque = Vector3::zeros();
    for k in 0..4 {
        torque += pos[k].cross(&Vector3::new(0.0, 0.0, f[k]));
        torque += Vector3::new(0.0, 0.0, spin[k] * 0.0069929 * f[k]);
    }
    let w = quad.wrench_from_forces(&f);
    assert!(rel_close(w.thrust, f.iter().sum::<f64>()));
    assert!((w.torque - torque).amax() <= tol::ALGEBRA_REL * torque.amax());
    // Firmware power distribution (CRAZYFLIE.md): r = τx/(4 arm), p = τy/(4 arm),
    // y = τz/(4 κ); m1 = T/4 − r − p − y, m2 = T/4 − r + p + y, m3 = T/4 + r + p − y,
    // m4 = T/4 + r − p + y.
    let wr = Wrench {
        thrust: 0.35,
        torque: Vector3::new(1e-4, -2e-4, 3e-5),
    };
    let (r, p, y) = (
        0.25 * wr.torque.x() / a,
        0.25 * wr.torque.y() / a,
        0.25 * wr.torque.z() / 0.0069929,
    );
    let t4 = wr.thrust / 4.0;
    let fw = [
        t4 - r - p - y,
        t4 - r + p + y,
        t4 + r + p - y,
        t4 + r - p + y,
    ];
    let ours = quad.forces_from_wrench(&wr);
    for k in 0..4 {
        assert!(rel_close(ours[k], fw[k]));
    }
    let back = quad.wrench_from_forces(&ours);
    assert!(rel_close(back.thrust, wr.thrust));
    assert!((back.torque - wr.torque).amax() <= tol::ALGEBRA_REL * wr.torque.amax());
    // Physical check: a higher front-right motor pitches nose-up? No: M1 at (+x, −y)
    // pushing up gives τx < 0 (right side up → roll left) and τy < 0 (nose up).
    let w1 = quad.wrench_from_forces(&[0.1, 0.0, 0.0, 0.0]);
    assert!(w1.torque.x() < 0.0 && w1.torque.y() < 0.0 && w1.torque.z() < 0.0);
}

#[test]
fn motor_conversions_and_limits() {
    let p = QuadrotorParams::crazyflie21_logging();
    let quad = Quadrotor::<f64>::new(&p).unwrap();
    let rpm = 15_000.0;
    let f = quad.rpm_to_force(rpm);
    assert!(rel_close(f, 2.2e-10 * rpm * rpm));
    assert!(rel_close(quad.force_to_rpm(f), rpm));
    assert!(rel_close(quad.max_motor_force(), 0.12));
    assert_eq!(quad.force_to_rpm(-1.0), 0.0);
    assert_eq!(quad.rpm_to_force(1e9), quad.max_motor_force());
    assert_eq!(
        quad.command_rpm(&MotorInput::Rpm([f64::NAN, -5.0, 1e9, rpm])),
        [0.0, 0.0, quad.max_rpm(), rpm]
    );
    // Hover consistency of the logging configuration: 4 kf rpm² = m g.
    assert!(rel_close(
        4.0 * quad.rpm_to_force(quad.hover_rpm()),
        0.0347 * 9.81
    ));
}

#[test]
fn first_order_motor_reaches_command() {
    let p = QuadrotorParams {
        motor_time_constant: 0.05,
        ..QuadrotorParams::crazyflie21_logging()
    };
    let quad = Quadrotor::<f64>::new(&p).unwrap();
    let mut x = quad.hover_state(Vector3::new(0.0, 0.0, 1.0));
    x.motor_rpm = [10_000.0; 4];
    let cmd = MotorInput::Rpm([20_000.0; 4]);
    let t = 0.05; // one time constant
    let y = sim::simulate(&quad, &x, &cmd, 1e-4, 500, Integrator::Rk4).unwrap();
    let expect = 20_000.0 - 10_000.0 * (-t / 0.05f64).exp();
    assert!((y.motor_rpm[0] - expect).abs() < tol::MOTOR_LAG_RPM);
    // With τ = 0 the motor state equals the (clamped) command after any step.
    let q0 = Quadrotor::<f64>::new(&QuadrotorParams::crazyflie21_logging()).unwrap();
    let y = step(&q0, &x, &cmd, 1e-3, Integrator::Euler).unwrap();
    assert_eq!(y.motor_rpm, [20_000.0; 4]);
}

#[test]
fn f32_agrees_with_f64_over_a_short_flight() {
    let p = full_params();
    let q64 = Quadrotor::<f64>::new(&p).unwrap();
    let q32 = Quadrotor::<f32>::new(&p).unwrap();
    let (mut a, mut b) = (smooth_initial(&q64), smooth_initial(&q32));
    let (u64_, u32_) = (smooth_command(&q64), smooth_command(&q32));
    for _ in 0..2000 {
        a = q64.step(&a, &u64_, 1e-3, Integrator::Rk4).unwrap();
        b = q32.step(&b, &u32_, 1e-3, Integrator::Rk4).unwrap();
    }
    let bp = Vector3::new(
        b.position.x() as f64,
        b.position.y() as f64,
        b.position.z() as f64,
    );
    let bq = Quaternion::new(
        b.attitude.w as f64,
        b.attitude.x as f64,
        b.attitude.y as f64,
        b.attitude.z as f64,
    );
    let dp = (a.position - bp).amax();
    let da = angle_between(&a.attitude, &bq);
    assert!(dp < tol::F32_VS_F64_POSITION, "position {dp}");
    assert!(da < tol::F32_VS_F64_ANGLE, "angle {da}");
    // The flight went somewhere (the check is not trivial).
    assert!((a.position - Vector3::new(0.1, -0.2, 1.0)).norm() > 0.1);
}

#[test]
fn invalid_inputs_give_typed_errors() {
    let quad = Quadrotor::<f64>::new(&QuadrotorParams::crazyflie21_logging()).unwrap();
    let x = quad.hover_state(Vector3::zeros());
    let u = quad.hover_command();
    for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        assert_eq!(
            quad.step(&x, &u, dt, Integrator::Rk4),
            Err(sim::StepError::InvalidDt)
        );
    }
    let mut bad = x;
    bad.velocity = Vector3::new(f64::NAN, 0.0, 0.0);
    assert_eq!(
        quad.step(&bad, &u, 1e-3, Integrator::Rk4),
        Err(sim::StepError::NonFinite)
    );
    // A NaN command is a defined input (clamped to 0 rpm), never NaN in the state.
    let y = quad
        .step(&x, &MotorInput::Force([f64::NAN; 4]), 1e-3, Integrator::Rk4)
        .unwrap();
    assert!(y.velocity.z() < 0.0);
    let _: QuadrotorState<f64> = y;
}

#[test]
fn fast_paths_agree_with_the_general_path() {
    // No aerodynamic terms and a diagonal inertia take shortcuts; a tiny non-zero drag
    // and product of inertia force the general code. Both must agree to rounding.
    let fast = QuadrotorParams::crazyflie21_logging();
    let mut general = fast.clone();
    general.linear_drag = [0.0, 0.0, 1e-300];
    general.airframe.inertia[0][1] = 1e-300;
    general.airframe.inertia[1][0] = 1e-300;
    let (a, b) = (
        Quadrotor::<f64>::new(&fast).unwrap(),
        Quadrotor::<f64>::new(&general).unwrap(),
    );
    let x = smooth_initial(&a);
    let u = smooth_command(&a);
    let (da, db) = (a.derivative(&x, &u), b.derivative(&x, &u));
    let scale = da.acceleration.norm() + da.angular_acceleration.norm();
    assert!((da.acceleration - db.acceleration).amax() <= tol::FAST_PATH_REL * scale);
    assert!(
        (da.angular_acceleration - db.angular_acceleration).amax() <= tol::FAST_PATH_REL * scale
    );
    assert!(da.angular_acceleration.norm() > 1.0 && da.acceleration.norm() > 1.0);
}

#[test]
fn inherent_step_equals_generic_step() {
    let quad = Quadrotor::<f64>::new(&full_params()).unwrap();
    let x = smooth_initial(&quad);
    let u = MotorInput::Force([0.08, 0.09, 0.085, 0.2]); // one above the limit
    for m in Integrator::ALL {
        assert_eq!(
            quad.step(&x, &u, 1e-3, m),
            step(&quad, &x, &u, 1e-3, m),
            "{m:?}"
        );
    }
}

#[test]
fn exp_map_retraction_matches_linalg_exp() {
    // The integrators' own exp (Taylor below 0.05 rad) against linalg's Quaternion::exp,
    // on both sides of the switch, through a single ExpEuler step of a torque-free body.
    let quad = Quadrotor::<f64>::new(&torque_free([1e-5, 1e-5, 1e-5])).unwrap();
    let off = MotorInput::Rpm([0.0; 4]);
    for theta in [1e-9, 1e-4, 0.01, 0.0499, 0.0501, 0.3, 2.0] {
        let mut x = quad.hover_state(Vector3::zeros());
        x.attitude = Quaternion::from_euler(0.3, 0.2, -0.5);
        let axis = Vector3::new(0.48, -0.6, 0.64); // unit
        x.omega = axis * (theta / 1e-3);
        let y = step(&quad, &x, &off, 1e-3, Integrator::ExpEuler).unwrap();
        let expect = x.attitude * Quaternion::exp(&(axis * theta));
        assert!(
            angle_between(&y.attitude, &expect) <= tol::EXP_MAP_AGREEMENT,
            "θ = {theta}"
        );
    }
}
