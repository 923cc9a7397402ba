//! The flatness map against finite differences of its own outputs, its algebraic
//! identities and its singular-case fallbacks.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::test_pieces as pieces;
use common::tolerances::*;
use linalg::{so3, Matrix3, Vector3};
use planning::{flat_state, FlatOutput, Piece, Vehicle};

fn vehicle() -> Vehicle<f64> {
    Vehicle::crazyflie21_logging()
}

fn rel(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    (*a - *b).amax() / (1.0 + b.amax())
}

#[test]
fn omega_and_omega_dot_match_finite_differences() {
    let v = vehicle();
    let h = 1e-5;
    let mut checked = 0;
    for p in pieces() {
        for k in 1..20 {
            let t = k as f64 * 0.05;
            let (m, c, pl) = (
                flat_state(&v, &p.eval(t - h)),
                flat_state(&v, &p.eval(t)),
                flat_state(&v, &p.eval(t + h)),
            );
            if c.flags.degenerate() || m.flags.degenerate() || pl.flags.degenerate() {
                continue;
            }
            let rdot = (pl.rotation - m.rotation) / (2.0 * h);
            let w_fd = so3::vee(&(c.rotation.transpose() * rdot));
            assert!(
                rel(&c.omega, &w_fd) < FD_OMEGA_REL,
                "t={t} ω={:?} fd={w_fd:?}",
                c.omega
            );
            let wd_fd = (pl.omega - m.omega) / (2.0 * h);
            assert!(
                rel(&c.omega_dot, &wd_fd) < FD_OMEGA_DOT_REL,
                "t={t} ω̇={:?} fd={wd_fd:?}",
                c.omega_dot
            );
            checked += 1;
        }
    }
    assert!(checked > 100, "only {checked} regular samples");
}

#[test]
fn identities_hold_on_the_regular_path() {
    let v = vehicle();
    let l = 0.046 / 2f64.sqrt();
    let kappa = 0.0069929;
    for p in pieces() {
        for k in 0..=20 {
            let out = p.eval(k as f64 * 0.05);
            let s = flat_state(&v, &out);
            let r = s.rotation;
            assert!((r.transpose() * r - Matrix3::identity()).amax() < FLAT_IDENTITY_F64);
            assert!((r.determinant() - 1.0).abs() < FLAT_IDENTITY_F64);
            // Thrust along z_b equals m (a + g e₃).
            let mut t = out.acc;
            t[2] += 9.81;
            let zb = r.col(2);
            assert!((zb * s.thrust - t * v.mass()).amax() < FLAT_IDENTITY_F64);
            // Heading: y_b ⊥ x_c.
            let xc = Vector3::new(out.yaw.cos(), out.yaw.sin(), 0.0);
            assert!(r.col(1).dot(&xc).abs() < FLAT_IDENTITY_F64);
            // Euler's equation.
            let j = v.inertia();
            let tau = j * s.omega_dot + s.omega.cross(&(j * s.omega));
            assert!((tau - s.torque).amax() < FLAT_IDENTITY_F64 * 1e-3);
            // Motor forces reproduce the wrench with the documented X layout.
            let f = s.motor_forces;
            assert!((f.iter().sum::<f64>() - s.thrust).abs() < FLAT_IDENTITY_F64);
            let tau_m = Vector3::new(
                l * (-f[0] - f[1] + f[2] + f[3]),
                l * (-f[0] + f[1] + f[2] - f[3]),
                kappa * (-f[0] + f[1] - f[2] + f[3]),
            );
            assert!((tau_m - s.torque).amax() < FLAT_IDENTITY_F64 * 1e-3);
            assert!(!s.flags.degenerate());
        }
    }
}

#[test]
fn hover_is_level_with_equal_motor_forces() {
    let v = vehicle();
    let s = flat_state(&v, &FlatOutput::hover(Vector3::new(0.0, 0.0, 1.0), 0.0));
    assert!((s.rotation - Matrix3::identity()).amax() < FLAT_IDENTITY_F64);
    assert_eq!(s.omega, Vector3::zeros());
    let fh = 0.0347 * 9.81 / 4.0;
    for f in s.motor_forces {
        assert!((f - fh).abs() < FLAT_IDENTITY_F64);
    }
    assert_eq!(s.flags, Default::default());
    // Yawed hover: R = Rz(ψ).
    let s = flat_state(&v, &FlatOutput::hover(Vector3::zeros(), 0.7));
    let rz = so3::exp(&Vector3::new(0.0, 0.0, 0.7));
    assert!((s.rotation - rz).amax() < FLAT_IDENTITY_F64);
}

fn all_finite(s: &planning::FlatState<f64>) -> bool {
    s.rotation.is_finite()
        && s.omega.is_finite()
        && s.omega_dot.is_finite()
        && s.thrust.is_finite()
        && s.torque.is_finite()
        && s.motor_forces.iter().all(|f| f.is_finite())
}

#[test]
fn free_fall_falls_back_to_upright() {
    let v = vehicle();
    let mut out = FlatOutput::hover(Vector3::zeros(), 0.4);
    out.acc = Vector3::new(0.0, 0.0, -9.81);
    out.jerk = Vector3::new(1.0, -2.0, 0.5);
    out.snap = Vector3::new(3.0, 0.0, -1.0);
    out.yaw_rate = 0.3;
    out.yaw_acc = -0.2;
    let s = flat_state(&v, &out);
    assert!(s.flags.free_fall && !s.flags.invalid_input);
    assert!(all_finite(&s));
    let rz = so3::exp(&Vector3::new(0.0, 0.0, 0.4));
    assert!((s.rotation - rz).amax() < FLAT_IDENTITY_F64);
    assert!((s.omega - Vector3::new(0.0, 0.0, 0.3)).amax() < FLAT_IDENTITY_F64);
    assert!((s.omega_dot - Vector3::new(0.0, 0.0, -0.2)).amax() < FLAT_IDENTITY_F64);
    assert!(s.thrust.abs() < FLAT_IDENTITY_F64);
    // Just above the threshold the regular path is taken.
    out.acc[2] = -9.81 + 2.0 * Vehicle::<f64>::DEFAULT_MIN_THRUST_ACC;
    assert!(!flat_state(&v, &out).flags.free_fall);
}

#[test]
fn heading_singularity_uses_the_y_c_construction_consistently() {
    let v = vehicle();
    // Thrust along +x (a = (g, 0, −g)) with heading ψ = 0: z_b ∥ x_c.
    let mk = |t: f64| {
        let mut o = FlatOutput::hover(Vector3::zeros(), 0.01 * t);
        o.acc = Vector3::new(9.81 + 0.1 * t, 0.02 * t, -9.81 + 0.05 * t * t);
        o.jerk = Vector3::new(0.1, 0.02, 0.1 * t);
        o.snap = Vector3::new(0.0, 0.0, 0.1);
        o.yaw_rate = 0.01;
        o
    };
    let s = flat_state(&v, &mk(0.0));
    assert!(s.flags.yaw_singular && !s.flags.free_fall);
    assert!(all_finite(&s));
    let r = s.rotation;
    assert!((r.transpose() * r - Matrix3::identity()).amax() < FLAT_IDENTITY_F64);
    assert!((r.col(2) - Vector3::new(1.0, 0.0, 0.0)).amax() < FLAT_IDENTITY_F64);
    // x_b ⊥ y_c = (−sin ψ, cos ψ, 0) in the fallback.
    assert!(r.col(0).dot(&Vector3::new(0.0, 1.0, 0.0)).abs() < FLAT_IDENTITY_F64);
    // Within the fallback branch ω and ω̇ are still the derivatives of R.
    let h = 1e-5;
    let (m, p) = (flat_state(&v, &mk(-h)), flat_state(&v, &mk(h)));
    assert!(m.flags.yaw_singular && p.flags.yaw_singular);
    let w_fd = so3::vee(&(r.transpose() * ((p.rotation - m.rotation) / (2.0 * h))));
    assert!(rel(&s.omega, &w_fd) < FD_OMEGA_REL);
    let wd_fd = (p.omega - m.omega) / (2.0 * h);
    assert!(rel(&s.omega_dot, &wd_fd) < FD_OMEGA_DOT_REL);
}

#[test]
fn non_finite_input_gives_flagged_hover() {
    let v = vehicle();
    let mut out = FlatOutput::hover(Vector3::new(1.0, 2.0, 3.0), 0.0);
    out.jerk[1] = f64::NAN;
    out.yaw_rate = f64::INFINITY;
    let s = flat_state(&v, &out);
    assert!(s.flags.invalid_input);
    assert!(all_finite(&s) && s.output.is_finite());
    assert_eq!(s.output.pos, Vector3::new(1.0, 2.0, 3.0));
    assert!((s.thrust - 0.0347 * 9.81).abs() < FLAT_IDENTITY_F64);
}

#[test]
fn overflowing_finite_input_gives_flagged_hover() {
    // finite fields whose products overflow: ψ̇² (ω̇, torques), ‖a + g‖ (thrust)
    let v = vehicle();
    let mut yaw = FlatOutput::hover(Vector3::new(0.0, 0.0, 1.0), 0.0);
    yaw.yaw_rate = 1e300;
    let mut acc = FlatOutput::hover(Vector3::new(0.0, 0.0, 1.0), 0.0);
    acc.acc = Vector3::new(1e308, 1e308, 0.0);
    for out in [yaw, acc] {
        let s = flat_state(&v, &out);
        assert!(s.flags.invalid_input, "{:?}", s.flags);
        assert!(all_finite(&s));
    }
    // f32 overflows much earlier (ψ̇ = 1e20: ψ̇² = 1e40 > f32::MAX)
    let v32 = Vehicle::<f32>::crazyflie21_logging();
    let mut y32 = FlatOutput::<f32>::hover(Vector3::new(0.0, 0.0, 1.0), 0.0);
    y32.yaw_rate = 1e20;
    let s = flat_state(&v32, &y32);
    assert!(s.flags.invalid_input);
    assert!(s.motor_forces.iter().all(|f| f.is_finite()) && s.omega_dot.is_finite());
}

#[test]
fn f32_agrees_with_f64() {
    let v64 = vehicle();
    let v32 = Vehicle::<f32>::crazyflie21_logging();
    let r = |a: f64, b: f32| (a - b as f64).abs() / (1.0 + a.abs());
    for p in pieces() {
        let mut p32 = Piece::<f32>::default();
        for a in 0..4 {
            for i in 0..8 {
                p32.p[a][i] = p.p[a][i] as f32;
            }
        }
        p32.duration = 1.0;
        for k in 0..=10 {
            let t = k as f64 * 0.1;
            let a = flat_state(&v64, &p.eval(t));
            let b = flat_state(&v32, &p32.eval(t as f32));
            if a.flags.degenerate() {
                continue;
            }
            for i in 0..3 {
                for j in 0..3 {
                    assert!(r(a.rotation[(i, j)], b.rotation[(i, j)]) < FLAT_F32_REL);
                }
                assert!(r(a.omega[i], b.omega[i]) < FLAT_F32_REL, "ω t={t}");
                assert!(r(a.omega_dot[i], b.omega_dot[i]) < FLAT_F32_REL, "ω̇ t={t}");
            }
            for i in 0..4 {
                assert!(r(a.motor_forces[i], b.motor_forces[i]) < FLAT_F32_REL);
            }
        }
    }
}

#[test]
fn vehicle_validation_rejects_bad_constants() {
    let j = Matrix3::from_diagonal_array([1e-5, 1e-5, 2e-5]);
    assert!(Vehicle::new(0.03, j, 0.046, 0.007, 9.81, 0.12).is_ok());
    assert!(Vehicle::new(0.0, j, 0.046, 0.007, 9.81, 0.12).is_err());
    assert!(Vehicle::new(0.03, j, f64::NAN, 0.007, 9.81, 0.12).is_err());
    assert!(Vehicle::new(0.03, -j, 0.046, 0.007, 9.81, 0.12).is_err());
    let mut asym = j;
    asym[(0, 1)] = 1e-6;
    assert!(Vehicle::new(0.03, asym, 0.046, 0.007, 9.81, 0.12).is_err());
    assert!(Vehicle::<f64>::crazyflie21(-1.0).is_none());
    let cf = Vehicle::<f64>::crazyflie21(0.0347).unwrap();
    assert_eq!(cf, Vehicle::crazyflie21_logging());
}

/// The flight controller's map (`vehicle::flat`, which `control::flat` re-exports): the
/// same construction with ω̇ differentiated from ω instead of taken from `RᵀR̈`; on every
/// regular sample of the test pieces both give the same attitude, thrust acceleration, ω
/// and ω̇ (the independent oracle is in `flat_oracle.rs`).
#[test]
fn agrees_with_the_flight_controllers_map() {
    let v = vehicle();
    let mut checked = 0;
    for p in pieces() {
        for k in 0..40 {
            let f = p.eval(k as f64 * 0.025);
            let s = flat_state(&v, &f);
            let (a, j, sn, g) = (&f.acc, &f.jerk, Some(&f.snap), v.gravity());
            let c = vehicle::flat_attitude(a, j, sn, f.yaw, f.yaw_rate, f.yaw_acc, g);
            let Some(c) = c else {
                assert!(s.flags.degenerate(), "vehicle map refused a regular sample");
                continue;
            };
            if s.flags.degenerate() {
                continue;
            }
            assert!((s.rotation - c.rotation).amax() < FLAT_VS_VEHICLE_F64);
            assert!((s.thrust_acc(&v) - c.thrust_acc).abs() < FLAT_VS_VEHICLE_F64 * 10.0);
            assert!(rel(&s.omega, &c.angular_velocity) < FLAT_VS_VEHICLE_F64);
            assert!(rel(&s.omega_dot, &c.angular_acceleration) < FLAT_VS_VEHICLE_F64);
            checked += 1;
        }
    }
    assert!(checked > 100, "only {checked} regular samples");
}
