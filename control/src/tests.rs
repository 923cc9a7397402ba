//! Unit tests of the Lee controller (single steps, no simulator).

use crate::tolerances::*;
use crate::*;
use linalg::{Quaternion, Vector3};

const DT: f64 = 0.002;

fn ctrl(ff: FeedForward) -> LeeController<f64> {
    LeeController::new(
        LeeGains::firmware(),
        Params::crazyflie(0.034),
        Config {
            feed_forward: ff,
            ..Config::default()
        },
    )
}

fn hover_sp() -> Setpoint<f64> {
    Setpoint::Position(Reference::hover(Vector3::new(0.0, 0.0, 1.0), 0.0))
}

#[test]
fn hover_at_reference_gives_weight_and_zero_torque() {
    for ff in [FeedForward::Full, FeedForward::FirmwareCompat] {
        let mut c = ctrl(ff);
        let s = VehicleState::at_rest(Vector3::new(0.0, 0.0, 1.0));
        let o = c.step(&s, &hover_sp(), DT);
        assert_eq!(o.fault, None);
        assert!((o.command.thrust - 0.034 * 9.81).abs() < F64_IDENTITY);
        assert!(o.command.torque.amax() < F64_IDENTITY);
    }
}

/// The firmware's position gains are accelerations (it multiplies them by the mass):
/// the thrust change for a 1 cm altitude error is m·kp·0.01, proportional to mass.
#[test]
fn position_gains_are_accelerations() {
    for m in [0.027, 0.040] {
        let mut c = LeeController::new(
            LeeGains::firmware(),
            Params::crazyflie(m),
            Config::default(),
        );
        let s = VehicleState::at_rest(Vector3::new(0.0, 0.0, 0.99));
        let o = c.step(&s, &hover_sp(), DT);
        let expect = m * (9.81 + 7.0 * 0.01);
        assert!((o.command.thrust - expect).abs() < F64_IDENTITY, "{m}");
    }
}

/// Thrust is the projection of the desired force on the *current* body z.
#[test]
fn thrust_is_projection_on_body_z() {
    let mut c = ctrl(FeedForward::Full);
    let mut s = VehicleState::at_rest(Vector3::new(0.0, 0.0, 1.0));
    let tilt = 0.3;
    s.attitude = Quaternion::from_euler(tilt, 0.0, 0.0);
    let o = c.step(&s, &hover_sp(), DT);
    assert!((o.command.thrust - 0.034 * 9.81 * tilt.cos()).abs() < F64_IDENTITY);
}

/// A positive roll error produces a negative (restoring) roll torque; same for pitch
/// and yaw; a lateral position error tilts the desired thrust towards the reference.
#[test]
fn restoring_signs() {
    let mut c = ctrl(FeedForward::Full);
    for (k, (r, p, y)) in [(0.1, 0.0, 0.0), (0.0, 0.1, 0.0), (0.0, 0.0, 0.1)]
        .into_iter()
        .enumerate()
    {
        c.reset();
        let mut s = VehicleState::at_rest(Vector3::new(0.0, 0.0, 1.0));
        s.attitude = Quaternion::from_euler(r, p, y);
        let o = c.step(&s, &hover_sp(), DT);
        assert!(
            o.command.torque[k] < 0.0,
            "axis {k}: {:?}",
            o.command.torque
        );
    }
    // Vehicle at x = −0.1 (reference ahead in +x): desired attitude pitches forward,
    // i.e. positive pitch (nose down rotates thrust to +x), so the torque about y is > 0.
    c.reset();
    let s = VehicleState::at_rest(Vector3::new(-0.1, 0.0, 1.0));
    let (o, d) = c.step_with_diagnostics(&s, &hover_sp(), DT);
    assert!(d.desired_rotation.col(2)[0] > 0.0);
    assert!(o.command.torque[1] > 0.0);
}

/// e_R, e_Ω and the torque against a direct transcription of Lee 2010 Eq. (16) for a
/// random attitude error and angular velocities (attitude mode, explicit Ω_d, Ω̇_d).
#[test]
fn attitude_torque_matches_eq16() {
    let mut c = ctrl(FeedForward::Full);
    c.gains.ki_att = Vector3::zeros();
    let q = Quaternion::from_euler(0.4, -0.3, 1.1);
    let qd = Quaternion::from_euler(-0.2, 0.5, 0.3);
    let w = Vector3::new(1.0, -2.0, 0.5);
    let wd = Vector3::new(-0.5, 0.7, 1.2);
    let dwd = Vector3::new(3.0, -1.0, 2.0);
    let s = VehicleState {
        attitude: q,
        angular_velocity: w,
        ..VehicleState::at_rest(Vector3::zeros())
    };
    let sp = Setpoint::Attitude(AttitudeSetpoint {
        attitude: qd,
        angular_velocity: wd,
        angular_acceleration: dwd,
        thrust: 0.3,
    });
    let (o, d) = c.step_with_diagnostics(&s, &sp, DT);
    let r = q.to_rotation_matrix();
    let rd = qd.to_rotation_matrix();
    // Eq. (10), e_R = ½ (R_dᵀR − RᵀR_d)^∨, with ^∨ the inverse of the hat map read
    // off the skew matrix directly (not `so3::vee`, which halves once more).
    let a = rd.transpose() * r - r.transpose() * rd;
    let e_r = Vector3::new(a[(2, 1)], a[(0, 2)], a[(1, 0)]) * 0.5;
    let e_w = w - r.transpose() * rd * wd;
    let j = linalg::Matrix3::from_diagonal(&c.params.inertia);
    let kr = linalg::Matrix3::from_diagonal(&c.gains.kr);
    let kw = linalg::Matrix3::from_diagonal(&c.gains.kw);
    let tau = -(kr * e_r) - kw * e_w + w.cross(&(j * w))
        - j * (w.hat() * r.transpose() * rd * wd - r.transpose() * rd * dwd);
    assert!((d.e_r - e_r).amax() < F64_IDENTITY);
    assert!((d.e_w - e_w).amax() < F64_IDENTITY);
    assert!(
        (o.command.torque - tau).amax() < F64_IDENTITY * 1e-2,
        "{:?} vs {tau:?}",
        o.command.torque
    );
    assert_eq!(o.command.thrust, 0.3);
}

/// FirmwareCompat drops exactly −J(Ω̂ RᵀR_d Ω_d − RᵀR_d Ω̇_d), and that term is not small
/// for an aggressive reference (here comparable to the feedback torque).
#[test]
fn firmware_compat_drops_the_last_feed_forward_term() {
    let q = Quaternion::from_euler(0.2, 0.1, 0.0);
    let qd = Quaternion::from_euler(0.25, 0.05, 0.1);
    let w = Vector3::new(4.0, -3.0, 1.0);
    let wd = Vector3::new(5.0, -2.0, 0.5);
    let dwd = Vector3::new(40.0, 30.0, -5.0);
    let s = VehicleState {
        attitude: q,
        angular_velocity: w,
        ..VehicleState::at_rest(Vector3::zeros())
    };
    let sp = Setpoint::Attitude(AttitudeSetpoint {
        attitude: qd,
        angular_velocity: wd,
        angular_acceleration: dwd,
        thrust: 0.3,
    });
    let full = ctrl(FeedForward::Full).step(&s, &sp, DT).command.torque;
    let fw = ctrl(FeedForward::FirmwareCompat)
        .step(&s, &sp, DT)
        .command
        .torque;
    let r = q.to_rotation_matrix();
    let rtrd = r.transpose() * qd.to_rotation_matrix();
    let j = Params::<f64>::crazyflie(0.034).inertia;
    let term = -(w.cross(&(rtrd * wd)) - rtrd * dwd).component_mul(&j);
    assert!(((full - fw) - term).amax() < F64_IDENTITY * 1e-3);
    assert!(term.norm() > 0.2 * (fw - w.cross(&w.component_mul(&j))).norm());
}

/// Integral windup: 20 s with a constant 0.5 m error. The full controller clamps ∫eₓ at
/// `i_pos_limit`; the firmware-compatible one integrates without bound.
#[test]
fn position_integral_is_clamped_only_in_full_mode() {
    let mut full = ctrl(FeedForward::Full);
    let mut fw = ctrl(FeedForward::FirmwareCompat);
    for c in [&mut full, &mut fw] {
        c.gains.ki = Vector3::new(1.0, 1.0, 1.0);
    }
    // 5 cm error: inside the integration zone
    let s = VehicleState::at_rest(Vector3::new(0.0, 0.0, 0.95));
    for _ in 0..10_000 {
        full.step(&s, &hover_sp(), DT);
        fw.step(&s, &hover_sp(), DT);
    }
    let lim = full.gains.i_pos_limit[2];
    assert!((full.position_integral()[2] + lim).abs() < F64_IDENTITY);
    assert!((fw.position_integral()[2] + 0.05 * 20.0).abs() < 1e-9 * 20.0);
    // 0.5 m error: outside the zone, the full controller does not integrate at all
    full.reset();
    let far = VehicleState::at_rest(Vector3::new(0.0, 0.0, 0.5));
    for _ in 0..100 {
        full.step(&far, &hover_sp(), DT);
    }
    assert_eq!(full.position_integral(), Vector3::zeros());
}

/// A rotation error of θ about one body axis gives e_R = sin θ on that axis (Lee 2010
/// Eq. (10): R_dᵀR = exp(θ ê), ½ (X − Xᵀ)^∨ = sin θ e), for each axis and both signs.
#[test]
fn attitude_error_is_sin_of_angle() {
    let qd = Quaternion::from_euler(0.2, -0.1, 0.7);
    for axis in 0..3 {
        for theta in [0.3, -1.2] {
            let mut phi = Vector3::zeros();
            phi[axis] = theta;
            let r = qd.to_rotation_matrix() * linalg::so3::exp(&phi);
            let mut c = ctrl(FeedForward::Full);
            let s = VehicleState {
                attitude: Quaternion::from_rotation_matrix(&r),
                ..VehicleState::at_rest(Vector3::zeros())
            };
            let sp = Setpoint::Attitude(AttitudeSetpoint {
                attitude: qd,
                angular_velocity: Vector3::zeros(),
                angular_acceleration: Vector3::zeros(),
                thrust: 0.3,
            });
            let d = c.step_with_diagnostics(&s, &sp, DT).1;
            let mut want = Vector3::zeros();
            want[axis] = f64::sin(theta);
            assert!(
                (d.e_r - want).amax() < F64_IDENTITY,
                "{:?} vs {want:?}",
                d.e_r
            );
        }
    }
}

#[test]
fn attitude_integral_is_clamped() {
    let mut c = ctrl(FeedForward::Full);
    let mut s = VehicleState::at_rest(Vector3::new(0.0, 0.0, 1.0));
    s.attitude = Quaternion::from_euler(0.5, 0.0, 0.0);
    for _ in 0..10_000 {
        c.step(&s, &Setpoint::Attitude(level_attitude(0.0, 0.3)), DT);
    }
    assert!((c.attitude_integral()[0] - c.gains.i_att_limit[0]).abs() < F64_IDENTITY);
}

/// Rate mode: τ = −k_Ω (Ω − Ω_d) + Ω × JΩ; thrust passes through, clipped to the limit.
#[test]
fn rate_mode() {
    let mut c = ctrl(FeedForward::Full);
    let mut s = VehicleState::at_rest(Vector3::zeros());
    s.angular_velocity = Vector3::new(1.0, 2.0, 3.0);
    let wd = Vector3::new(0.5, 2.0, 2.0);
    let sp = Setpoint::Rate(RateSetpoint {
        angular_velocity: wd,
        thrust: 1.0,
    });
    let o = c.step(&s, &sp, DT);
    let w = s.angular_velocity;
    let j = c.params.inertia;
    let tau = -(w - wd).component_mul(&c.gains.kw) + w.cross(&w.component_mul(&j));
    assert!((o.command.torque - tau).amax() < F64_IDENTITY);
    assert_eq!(o.command.thrust, c.params.max_thrust);
}

#[test]
fn bad_input_holds_then_cuts_and_never_nans() {
    let mut c = ctrl(FeedForward::Full);
    c.config.fault_hold_steps = 3;
    let good = VehicleState::at_rest(Vector3::new(0.0, 0.0, 0.9));
    let valid = c.step(&good, &hover_sp(), DT);
    assert_eq!(valid.fault, None);
    let i_before = c.position_integral();

    let mut nan_state = good;
    nan_state.velocity[1] = f64::NAN;
    let mut zero_q = good;
    zero_q.attitude = Quaternion::new(0.0, 0.0, 0.0, 0.0);
    let mut inf_ref = Reference::hover(Vector3::new(0.0, 0.0, 1.0), 0.0);
    inf_ref.snap = Some(Vector3::new(0.0, f64::INFINITY, 0.0));
    let cases = [
        (good, hover_sp(), 0.0, Fault::BadDt),
        (good, hover_sp(), -DT, Fault::BadDt),
        (good, hover_sp(), f64::NAN, Fault::BadDt),
        (nan_state, hover_sp(), DT, Fault::NonFiniteState),
        (zero_q, hover_sp(), DT, Fault::NonFiniteState),
        (
            good,
            Setpoint::Position(inf_ref),
            DT,
            Fault::NonFiniteSetpoint,
        ),
    ];
    for (k, (s, sp, dt, f)) in cases.iter().enumerate() {
        let o = c.step(s, sp, *dt);
        assert_eq!(o.fault, Some(*f), "case {k}");
        if k < 3 {
            assert_eq!(o.command, valid.command, "held, case {k}");
        } else {
            assert_eq!(o.command, Command::zero(), "cut, case {k}");
        }
    }
    assert_eq!(c.fault_count(), cases.len() as u32);
    assert_eq!(c.position_integral(), i_before);
    // Absurd gains overflow → NonFiniteOutput, not NaN.
    c.gains.kw = Vector3::new(f64::MAX, f64::MAX, f64::MAX);
    let mut spinning = good;
    spinning.angular_velocity = Vector3::new(2.0, 0.0, 0.0);
    let o = c.step(&spinning, &hover_sp(), DT);
    assert_eq!(o.fault, Some(Fault::NonFiniteOutput));
    assert!(o.command.thrust.is_finite() && o.command.torque.is_finite());
    // A valid step clears the hold counter.
    c.gains = LeeGains::firmware();
    assert_eq!(c.step(&good, &hover_sp(), DT).fault, None);
    let o = c.step(&good, &hover_sp(), 0.0);
    assert_ne!(o.command, Command::zero());
}

/// f32 against f64 on an aggressive flat reference with tracking errors.
#[test]
fn f32_matches_f64() {
    let r64 = Reference {
        position: Vector3::new(0.3, -0.2, 1.0),
        velocity: Vector3::new(1.0, 0.5, 0.0),
        acceleration: Vector3::new(3.0, -2.0, 1.0),
        jerk: Vector3::new(10.0, 5.0, -3.0),
        snap: Some(Vector3::new(-50.0, 20.0, 10.0)),
        yaw: 0.3,
        yaw_rate: 0.5,
        yaw_acceleration: -0.2,
        angular_velocity: None,
        angular_acceleration: None,
    };
    let s64 = VehicleState {
        position: Vector3::new(0.31, -0.21, 0.98),
        velocity: Vector3::new(0.9, 0.55, 0.05),
        attitude: Quaternion::from_euler(0.1, 0.2, 0.25),
        angular_velocity: Vector3::new(1.0, -0.5, 0.3),
    };
    let v32 = |v: Vector3<f64>| Vector3::new(v[0] as f32, v[1] as f32, v[2] as f32);
    let r32 = Reference {
        position: v32(r64.position),
        velocity: v32(r64.velocity),
        acceleration: v32(r64.acceleration),
        jerk: v32(r64.jerk),
        snap: r64.snap.map(v32),
        yaw: 0.3,
        yaw_rate: 0.5,
        yaw_acceleration: -0.2,
        angular_velocity: None,
        angular_acceleration: None,
    };
    let q = s64.attitude;
    let s32 = VehicleState {
        position: v32(s64.position),
        velocity: v32(s64.velocity),
        attitude: Quaternion::new(q.w as f32, q.x as f32, q.y as f32, q.z as f32),
        angular_velocity: v32(s64.angular_velocity),
    };
    let mut c64 = ctrl(FeedForward::Full);
    let mut c32 = LeeController::<f32>::new(
        LeeGains::firmware(),
        Params::crazyflie(0.034),
        Config::default(),
    );
    for _ in 0..10 {
        let a = c64.step(&s64, &Setpoint::Position(r64), DT).command;
        let b = c32.step(&s32, &Setpoint::Position(r32), DT as f32).command;
        assert!((b.thrust as f64 - a.thrust).abs() < F32_VS_F64_REL * a.thrust);
        let scale = a.torque.amax();
        for i in 0..3 {
            assert!((b.torque[i] as f64 - a.torque[i]).abs() < F32_VS_F64_REL * scale);
        }
    }
}

/// The thrust limit keeps the vertical component and shrinks the horizontal one.
#[test]
fn thrust_limit_keeps_altitude_priority() {
    let mut c = ctrl(FeedForward::Full);
    let s = VehicleState::at_rest(Vector3::new(-5.0, 0.0, 1.0)); // 5 m away: 35 m/s² demanded
    let (o, d) = c.step_with_diagnostics(&s, &hover_sp(), DT);
    let zd = d.desired_rotation.col(2);
    let a_max = c.params.max_thrust / c.params.mass;
    // vertical component of the limited force is still m g
    let a_vert = a_max * zd[2];
    assert!((a_vert - 9.81).abs() < 1e-9, "{a_vert}");
    assert!(o.command.thrust <= c.params.max_thrust);
}
