//! Faults and bad input (RELIABILITY.md, section 2): the Lee controller, the power
//! distribution and the flatness map fed NaN, ±∞, subnormal and huge values in every input
//! (f32, the firmware's type). What must hold: outputs always finite, thrust within its
//! limits, motor forces in `[0, THRUST_MAX]`, PWM ≤ 65535, and every rejected step counted.
//! RELIABILITY.md lists each fault and the test here that shows it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use control::flat::flat_attitude;
use control::power::{compensate, THRUST_MAX};
use control::{
    AttitudeSetpoint, Config, Fault, LeeController, LeeGains, Mixer, Mixing, Params, RateSetpoint,
    Reference, Setpoint, VehicleState,
};
use linalg::{Quaternion, Vector3};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use proptest::test_runner::TestRunner;

fn nasty() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -3f32..3.0,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => Just(0.0f32),
        1 => prop_oneof![Just(1e-40f32), Just(-1e-45f32), Just(f32::MIN_POSITIVE)],
        1 => prop_oneof![Just(3e38f32), Just(-3e38f32), Just(1e20f32), Just(-1e15f32)],
        1 => any::<f32>(),
    ]
}

fn v3() -> impl Strategy<Value = Vector3<f32>> {
    (nasty(), nasty(), nasty()).prop_map(|(a, b, c)| Vector3::new(a, b, c))
}

fn quat() -> impl Strategy<Value = Quaternion<f32>> {
    prop_oneof![
        3 => (-1f32..1.0, -1f32..1.0, -1f32..1.0, -1f32..1.0).prop_map(|(w, x, y, z)| Quaternion::new(w, x, y, z)),
        1 => (nasty(), nasty(), nasty(), nasty()).prop_map(|(w, x, y, z)| Quaternion::new(w, x, y, z)),
        1 => Just(Quaternion::new(0.0, 0.0, 0.0, 0.0)),
    ]
}

fn state() -> impl Strategy<Value = VehicleState<f32>> {
    (v3(), v3(), quat(), v3()).prop_map(|(p, v, q, w)| VehicleState {
        position: p,
        velocity: v,
        attitude: q,
        angular_velocity: w,
    })
}

fn opt3() -> impl Strategy<Value = Option<Vector3<f32>>> {
    prop_oneof![Just(None), v3().prop_map(Some)]
}

fn setpoint() -> impl Strategy<Value = Setpoint<f32>> {
    let reference = (
        (v3(), v3(), v3(), v3(), opt3()),
        (nasty(), nasty(), nasty(), opt3(), opt3()),
    )
        .prop_map(|((p, v, a, j, s), (y, yr, ya, w, dw))| {
            Setpoint::Position(Reference {
                position: p,
                velocity: v,
                acceleration: a,
                jerk: j,
                snap: s,
                yaw: y,
                yaw_rate: yr,
                yaw_acceleration: ya,
                angular_velocity: w,
                angular_acceleration: dw,
            })
        });
    let attitude = (quat(), v3(), v3(), nasty()).prop_map(|(q, w, dw, t)| {
        Setpoint::Attitude(AttitudeSetpoint {
            attitude: q,
            angular_velocity: w,
            angular_acceleration: dw,
            thrust: t,
        })
    });
    let rate = (v3(), nasty()).prop_map(|(w, t)| {
        Setpoint::Rate(RateSetpoint {
            angular_velocity: w,
            thrust: t,
        })
    });
    prop_oneof![2 => reference, 1 => attitude, 1 => rate]
}

fn finite_input(st: &VehicleState<f32>, sp: &Setpoint<f32>, dt: f32) -> bool {
    st.is_finite() && sp.is_finite() && dt.is_finite() && dt > 0.0
}

fn controller(firmware: bool) -> LeeController<f32> {
    let (gains, config) = if firmware {
        (
            LeeGains::firmware(),
            Config {
                feed_forward: control::FeedForward::FirmwareCompat,
                ..Config::default()
            },
        )
    } else {
        (LeeGains::tuned(), Config::default())
    };
    LeeController::new(gains, Params::default(), config)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None,
 rng_seed: RngSeed::Fixed(1114113), ..ProptestConfig::default() })]

    /// Power distribution on its own: any thrust/torque/battery voltage, both mixings.
    #[test]
    fn mixer_never_sends_nan_to_motors(
        thrust in nasty(), torque in v3(), vbat in prop_oneof![Just(None), nasty().prop_map(Some)],
        yaw_priority in any::<bool>(),
    ) {
        let mixer = Mixer::<f32> {
            mixing: if yaw_priority { Mixing::YawPriority } else { Mixing::Firmware },
            ..Mixer::crazyflie()
        };
        let m = mixer.distribute(thrust, &torque, vbat);
        for f in m.forces {
            prop_assert!(f.is_finite() && f >= 0.0 && f <= THRUST_MAX as f32 * 1.0001, "{:?}", m);
        }
        prop_assert!(m.yaw_scale.is_finite());
        if !(thrust.is_finite() && torque.is_finite()) {
            prop_assert_eq!(m.forces, [0.0; 4]);
            prop_assert_eq!(m.pwm, [0; 4]);
            prop_assert!(m.saturated);
        }
    }

    /// Battery compensation: a duty cycle in [0, 1] for any force and voltage.
    #[test]
    fn battery_compensation_duty_is_defined(force in nasty(), vbat in nasty()) {
        let d = compensate(force, vbat);
        prop_assert!(d.is_finite() && (0.0..=1.0).contains(&d), "compensate({force}, {vbat}) = {d}");
    }

    /// Flatness map: `None` (documented: free fall, undefined heading, bad input) or a
    /// finite attitude, rate and angular acceleration — never a `Some` holding NaN.
    #[test]
    fn flat_attitude_is_none_or_finite(
        acc in v3(), jerk in v3(), snap in opt3(), yaw in nasty(), yaw_rate in nasty(), yaw_acc in nasty(),
    ) {
        if let Some(f) = flat_attitude(&acc, &jerk, snap.as_ref(), yaw, yaw_rate, yaw_acc, 9.81f32) {
            prop_assert!(
                f.rotation.is_finite() && f.thrust_acc.is_finite()
                    && f.angular_velocity.is_finite() && f.angular_acceleration.is_finite(),
                "Some with non-finite values: {:?}", f
            );
        }
    }
}

/// Lee, both feed-forward versions, sequences of arbitrary steps: the command is
/// finite, thrust in `[0, max_thrust]`; a non-finite input is a fault (counted), and the
/// motor forces of the mixer are finite and within the motors' range. (Run on a thread
/// with a large stack: the strategy's value tree is too deep for the test thread's 2 MB.)
#[test]
fn lee_and_mixer_give_finite_bounded_commands() {
    std::thread::Builder::new()
        .stack_size(256 << 20)
        .spawn(|| {
            let mut runner = TestRunner::new(ProptestConfig {
                cases: 256,
                failure_persistence: None,
                rng_seed: RngSeed::Fixed(1114114),
                ..ProptestConfig::default()
            });
            let strat = (
                prop::collection::vec(
                    (
                        state(),
                        setpoint(),
                        prop_oneof![3 => Just(0.002f32), 1 => nasty()],
                    ),
                    1..12,
                ),
                any::<bool>(),
            );
            runner
                .run(&strat, |(steps, firmware)| {
                    let mut c = controller(firmware);
                    let mixer = Mixer::<f32>::crazyflie();
                    for (st, sp, dt) in steps {
                        let n0 = c.fault_count();
                        let out = c.step(&st, &sp, dt);
                        let cmd = out.command;
                        prop_assert!(
                            cmd.thrust.is_finite() && cmd.torque.is_finite(),
                            "{:?}",
                            out
                        );
                        prop_assert!(cmd.thrust >= 0.0 && cmd.thrust <= c.params.max_thrust);
                        prop_assert!(
                            c.position_integral().is_finite() && c.attitude_integral().is_finite()
                        );
                        if !finite_input(&st, &sp, dt) {
                            prop_assert!(
                                out.fault.is_some(),
                                "non-finite input accepted: {:?}",
                                out
                            );
                        }
                        prop_assert_eq!(c.fault_count() - n0, u32::from(out.fault.is_some()));
                        let m = mixer.distribute(cmd.thrust, &cmd.torque, Some(3.7));
                        for f in m.forces {
                            prop_assert!(
                                f.is_finite() && f >= 0.0 && f <= THRUST_MAX as f32 * 1.0001,
                                "{:?}",
                                m
                            );
                        }
                    }
                    Ok(())
                })
                .unwrap();
        })
        .unwrap()
        .join()
        .unwrap();
}

/// crazyflie-firmware #453 at the controller: a zero attitude quaternion in the state (an
/// estimator that lost its attitude) or in an attitude setpoint is a fault, counted; the
/// last valid command is held for `fault_hold_steps` steps, then zero thrust.
#[test]
fn zero_quaternion_state_holds_then_cuts_thrust_firmware_453() {
    let mut c = controller(false);
    let hover = Setpoint::Position(Reference::hover(Vector3::new(0.0, 0.0, 1.0), 0.0));
    let good = VehicleState::at_rest(Vector3::new(0.0, 0.0, 1.0));
    let valid = c.step(&good, &hover, 0.002).command;
    assert!(valid.thrust > 0.0);
    let bad = VehicleState {
        attitude: Quaternion::new(0.0, 0.0, 0.0, 0.0),
        ..good
    };
    let hold = c.config.fault_hold_steps;
    for k in 1..=hold + 5 {
        let out = c.step(&bad, &hover, 0.002);
        assert_eq!(out.fault, Some(Fault::NonFiniteState));
        if k <= hold {
            assert_eq!(out.command, valid, "step {k}: last valid command not held");
        } else {
            assert_eq!(out.command.thrust, 0.0, "step {k}: thrust not cut");
            assert_eq!(out.command.torque, Vector3::zeros());
        }
    }
    assert_eq!(c.fault_count(), hold + 5);
    let sp = Setpoint::Attitude(AttitudeSetpoint {
        attitude: Quaternion::new(0.0, 0.0, 0.0, 0.0),
        thrust: 0.3,
        ..AttitudeSetpoint::default()
    });
    assert_eq!(
        c.step(&good, &sp, 0.002).fault,
        Some(Fault::NonFiniteSetpoint)
    );
    // Valid input again: control resumes at once.
    let out = c.step(&good, &hover, 0.002);
    assert_eq!(out.fault, None);
    assert!(out.command.thrust > 0.0);
}

/// Huge but finite inputs (a diverged estimate 1e30 m away, a planner's 1e20 m/s²):
/// the force limits keep the command finite — or the step is refused as
/// `NonFiniteOutput` — but never a NaN.
#[test]
fn huge_finite_state_gives_limited_command() {
    for firmware in [false, true] {
        let mut c = controller(firmware);
        for big in [1e6f32, 1e20, 1e30, 3e38] {
            let st = VehicleState::at_rest(Vector3::new(big, -big, big));
            let sp = Setpoint::Position(Reference {
                acceleration: Vector3::new(big, 0.0, -big),
                jerk: Vector3::new(0.0, big, 0.0),
                ..Reference::hover(Vector3::zeros(), 0.0)
            });
            let out = c.step(&st, &sp, 0.002);
            assert!(out.command.thrust.is_finite() && out.command.torque.is_finite());
            assert!(out.command.thrust <= c.params.max_thrust);
            assert!(
                matches!(out.fault, None | Some(Fault::NonFiniteOutput)),
                "{big}: {:?}",
                out.fault
            );
        }
    }
}
