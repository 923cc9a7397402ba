//! Closed-loop tests: `control` flying the `sim` quadrotor with perfect state
//! (sim 1 kHz RK4, controller 500 Hz, PWM quantisation in the loop). Tolerances and
//! their reasons: `control::tolerances`. Run with `--nocapture` to see the numbers.

#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::{figure8, rfr_data};
use control::tolerances::*;
use control::*;
use linalg::{Quaternion, Vector3};
use mission::closed_loop::*;
use sim::QuadrotorParams;

fn cfg(ff: FeedForward) -> Config {
    Config {
        feed_forward: ff,
        ..Config::default()
    }
}

fn hold(p: Vector3<f64>) -> impl FnMut(f64) -> (Setpoint<f64>, Option<planning::FlatOutput<f64>>) {
    move |_t| {
        (
            Setpoint::Position(Reference::hover(p, 0.0)),
            Some(planning::FlatOutput::hover(p, 0.0)),
        )
    }
}

/// Deterministic unit vectors (64-bit LCG, Knuth MMIX constants), no rand dependency.
fn random_axes(n: usize, seed: u64) -> Vec<Vector3<f64>> {
    let mut s = seed;
    let mut u = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut out = Vec::new();
    while out.len() < n {
        let v = Vector3::new(u(), u(), u());
        let norm = v.norm();
        if norm > 0.1 && norm <= 1.0 {
            out.push(v / norm);
        }
    }
    out
}

fn max_dev(log: &[Sample], from: f64, p: Vector3<f64>) -> f64 {
    log.iter()
        .filter(|s| s.t >= from)
        .map(|s| (s.x.position - p).norm())
        .fold(0.0, f64::max)
}

#[test]
fn hover_holds_within_1mm() {
    let p = Vector3::new(0.3, -0.2, 1.0);
    for (name, gains) in [("firmware", LeeGains::firmware()), ("tuned", tuned_gains())] {
        let plant = nominal_plant();
        let mut cl = ClosedLoop::<f64>::new(
            &plant,
            gains,
            Config::default(),
            ClosedLoop::<f64>::hover_at(&plant, p),
        );
        cl.run(10.0, &mut hold(p));
        let dev = max_dev(&cl.log, 0.0, p);
        println!("hover nominal, {name} gains: max deviation {:.2e} m", dev);
        assert!(dev < HOVER_HOLD_M, "{name}: {dev}");
        assert!(cl.log.iter().all(|s| s.out.fault.is_none()));
    }
    // Mismatched plant: the position integral must absorb the 10 % mass error.
    let plant = mismatched_plant();
    let mut cl = ClosedLoop::<f64>::new(
        &plant,
        tuned_gains(),
        Config::default(),
        ClosedLoop::<f64>::hover_at(&plant, p),
    );
    cl.run(12.0, &mut hold(p));
    let settle = max_dev(&cl.log, 0.0, p);
    let dev = max_dev(&cl.log, 8.0, p);
    println!("hover mismatched, tuned gains: max deviation {dev:.2e} m from 8 s to 12 s ({settle:.3} m while settling)");
    assert!(dev < HOVER_HOLD_MISMATCH_M, "{dev}");
    // and without an integral it cannot: the firmware gains (Kpos_I = 0) sag ≈14 cm
    let mut cl = ClosedLoop::<f64>::new(
        &plant,
        LeeGains::firmware(),
        Config::default(),
        ClosedLoop::<f64>::hover_at(&plant, p),
    );
    cl.run(12.0, &mut hold(p));
    let sag = max_dev(&cl.log, 8.0, p);
    println!("hover mismatched, firmware gains: {sag:.3} m");
    assert!(sag > 10.0 * HOVER_HOLD_MISMATCH_M);
}

/// Settling time into the ±2 % band and overshoot of a 1 m step along `dir`.
fn step_response(gains: LeeGains<f64>, dir: Vector3<f64>) -> (f64, f64) {
    let plant = nominal_plant();
    let p0 = Vector3::new(0.0, 0.0, 1.0);
    let p1 = p0 + dir;
    let mut cl = ClosedLoop::<f64>::new(
        &plant,
        gains,
        Config::default(),
        ClosedLoop::<f64>::hover_at(&plant, p0),
    );
    cl.run(5.0, &mut hold(p1));
    let mut settle = 0.0;
    let mut overshoot = 0.0f64;
    for s in &cl.log {
        let along = (s.x.position - p0).dot(&dir);
        overshoot = overshoot.max(along - 1.0);
        if (s.x.position - p1).norm() > STEP_BAND_M {
            settle = s.t;
        }
    }
    (settle, overshoot)
}

#[test]
fn one_metre_step_settles_without_overshoot() {
    for (name, dir) in [
        ("x", Vector3::new(1.0, 0.0, 0.0)),
        ("y", Vector3::new(0.0, -1.0, 0.0)),
        ("z up", Vector3::new(0.0, 0.0, 1.0)),
        ("z down", Vector3::new(0.0, 0.0, -0.5)),
        ("diagonal", Vector3::new(1.0, 1.0, 0.0) / 2f64.sqrt()),
    ] {
        // the z-down step is 0.5 m (start at 1 m, no ground model): scale to 1 m
        let d = dir / dir.norm();
        let (settle, overshoot) =
            step_response(tuned_gains(), if name == "z down" { d } else { dir });
        println!(
            "step {name}: settles in {settle:.2} s, overshoot {:.1} %",
            overshoot * 100.0
        );
        assert!(settle < STEP_SETTLE_S, "{name}: {settle}");
        assert!(overshoot < STEP_OVERSHOOT, "{name}: {overshoot}");
    }
}

fn data() -> Option<std::path::PathBuf> {
    rfr_data()
}

#[test]
fn figure8_tracking() {
    let Some(data) = data() else { return };
    for scale in [1.0, 0.6] {
        let tr = figure8(&data, scale);
        let nom = fly_trajectory::<f64>(
            &tr,
            &nominal_plant(),
            tuned_gains(),
            Config::default(),
            3.0,
            1.0,
        );
        let mis = fly_trajectory::<f64>(
            &tr,
            &mismatched_plant(),
            tuned_gains(),
            Config::default(),
            3.0,
            1.0,
        );
        println!(
            "figure-8 ×{scale}: nominal RMS {:.2} mm (max {:.2} mm); mismatch RMS {:.1} mm (max {:.1} mm)",
            nom.rms * 1e3,
            nom.max * 1e3,
            mis.rms * 1e3,
            mis.max * 1e3
        );
        assert!(
            nom.rms <= FIG8_NOMINAL_RMS_M,
            "×{scale} nominal {}",
            nom.rms
        );
        assert!(
            mis.rms <= FIG8_MISMATCH_RMS_M,
            "×{scale} mismatch {}",
            mis.rms
        );
        assert!(nom
            .log
            .iter()
            .chain(&mis.log)
            .all(|s| s.out.fault.is_none()));
        // f32 controller (the firmware's scalar) in the same loop
        let n32 = fly_trajectory::<f32>(
            &tr,
            &nominal_plant(),
            tuned_gains(),
            Config::default(),
            3.0,
            1.0,
        );
        println!("  f32 controller: nominal RMS {:.3} mm", n32.rms * 1e3);
        assert!((n32.rms - nom.rms).abs() < F32_LOOP_RMS_DIFF_M);
    }
}

/// The full feed-forward (Ω̇_d and −J(Ω̂ RᵀR_d Ω_d − RᵀR_d Ω̇_d)) tracks an aggressive
/// reference better than the firmware's version, with the firmware's own gains.
#[test]
fn full_feed_forward_beats_firmware_version() {
    let Some(data) = data() else { return };
    let tr = figure8(&data, 0.6);
    let full = fly_trajectory::<f64>(
        &tr,
        &nominal_plant(),
        LeeGains::firmware(),
        cfg(FeedForward::Full),
        3.0,
        1.0,
    );
    let fw = fly_trajectory::<f64>(
        &tr,
        &nominal_plant(),
        LeeGains::firmware(),
        cfg(FeedForward::FirmwareCompat),
        3.0,
        1.0,
    );
    println!(
        "figure-8 ×0.6, firmware gains: full RMS {:.3} mm, firmware-compatible RMS {:.2} mm",
        full.rms * 1e3,
        fw.rms * 1e3
    );
    assert!(
        full.rms <= FF_IMPROVEMENT_RATIO * fw.rms,
        "{} vs {}",
        full.rms,
        fw.rms
    );
}

/// Long obstruction: the vehicle is held 8 cm below the reference (inside the
/// integration zone, so only the clamp limits the integral) for 5 s or 10 s, then
/// released. With the clamp the overshoot after release does not depend on how long
/// the obstruction lasted; the firmware's unclamped integral keeps winding up.
#[test]
fn integral_clamp_prevents_windup() {
    let plant = nominal_plant();
    let p_ref = Vector3::new(0.0, 0.0, 1.0);
    let p_held = Vector3::new(0.0, 0.0, 0.92);
    let mut over = [[0.0; 2]; 2];
    for (k, ff) in [FeedForward::Full, FeedForward::FirmwareCompat]
        .into_iter()
        .enumerate()
    {
        for (m, held_for) in [5.0, 10.0].into_iter().enumerate() {
            let x0 = ClosedLoop::<f64>::hover_at(&plant, p_held);
            let mut cl = ClosedLoop::<f64>::new(&plant, tuned_gains(), cfg(ff), x0);
            cl.pinned = Some(x0);
            cl.run(held_for, &mut hold(p_ref));
            let i_release = cl.ctrl.position_integral().z();
            cl.pinned = None;
            let t_release = cl.t;
            cl.run(5.0, &mut hold(p_ref));
            over[k][m] = cl
                .log
                .iter()
                .filter(|s| s.t >= t_release)
                .map(|s| s.x.position.z() - p_ref.z())
                .fold(0.0, f64::max);
            println!(
                "windup {ff:?}, held {held_for} s: ∫e_z at release {i_release:.3} m·s, overshoot {:.1} mm",
                over[k][m] * 1e3
            );
        }
    }
    let [[c5, c10], [f5, f10]] = over;
    assert!(
        (c10 - c5).abs() < WINDUP_DURATION_INDEPENDENT_M,
        "{c5} vs {c10}"
    );
    assert!(f10 > WINDUP_GROWTH * f5, "{f5} vs {f10}");
    assert!(c5 < WINDUP_CLAMPED_FRACTION * f5, "{c5} vs {f5}");
}

/// Lee's almost-global attitude stability: from errors up to 170° about random axes the
/// attitude loop alone converges, with the motors' limits (0..0.12 N each) in the loop.
#[test]
fn attitude_recovery_up_to_170_degrees() {
    let plant = nominal_plant();
    let hover_thrust = plant.airframe.mass * plant.airframe.gravity;
    let mut worst = 0.0f64;
    for (i, axis) in random_axes(12, 5).into_iter().enumerate() {
        for deg in [30.0, 90.0, 150.0, 170.0] {
            let angle = f64::to_radians(deg);
            let mut x0 = ClosedLoop::<f64>::hover_at(&plant, Vector3::new(0.0, 0.0, 10.0));
            x0.attitude = Quaternion::from_axis_angle(&axis, angle);
            let qd = Quaternion::from_euler(0.0, 0.0, 0.3 * i as f64);
            let mut cl = ClosedLoop::<f64>::new(&plant, tuned_gains(), Config::default(), x0);
            x0.attitude = qd * x0.attitude; // error relative to the setpoint
            cl.x = x0;
            let mut sp = |_t: f64| {
                (
                    Setpoint::Attitude(AttitudeSetpoint {
                        attitude: qd,
                        thrust: hover_thrust,
                        ..AttitudeSetpoint::default()
                    }),
                    None,
                )
            };
            cl.run(3.0, &mut sp);
            let err = cl.x.attitude.angle_to(&qd);
            let sat = cl
                .log
                .iter()
                .any(|s| s.pwm.contains(&0) || s.pwm.contains(&65535));
            worst = worst.max(err);
            assert!(err < ATT_RECOVERY_RAD, "axis {i} {deg}°: {err} rad");
            if deg == 170.0 {
                assert!(sat, "170° should saturate the motors (limits active)");
            }
        }
    }
    println!(
        "attitude recovery: worst final error {:.3}° after 3 s (48 cases)",
        worst.to_degrees()
    );
}

/// The full controller returns from a 60° tilt with a 1 m position offset to within
/// 2 cm in 3 s, with the controller's thrust limit and the motors' limits active.
#[test]
fn full_recovery_from_60_degree_tilt_and_1m_offset() {
    let plant: QuadrotorParams = nominal_plant();
    let p_ref = Vector3::new(0.0, 0.0, 1.0);
    let mut worst = 0.0f64;
    for (i, axis) in random_axes(8, 11).into_iter().enumerate() {
        let tilt_axis = Vector3::new(axis.x(), axis.y(), 0.0).normalize();
        let off_dir = random_axes(1, 100 + i as u64)[0];
        let mut x0 = ClosedLoop::<f64>::hover_at(&plant, p_ref + off_dir);
        x0.attitude = Quaternion::from_axis_angle(&tilt_axis, f64::to_radians(60.0));
        let mut cl = ClosedLoop::<f64>::new(&plant, tuned_gains(), Config::default(), x0);
        cl.run(3.0, &mut hold(p_ref));
        let err = (cl.x.position - p_ref).norm();
        let limited = cl.log.iter().any(|s| {
            s.out.command.thrust >= 4.0 * plant.airframe.motor_max_thrust - 1e-9
                || s.pwm.contains(&65535)
                || s.pwm.contains(&0)
        });
        worst = worst.max(err);
        assert!(err < FULL_RECOVERY_M, "case {i}: {err} m");
        assert!(
            limited,
            "case {i}: thrust limits never reached — not a test of them"
        );
    }
    println!(
        "full recovery: worst position error {:.1} mm after 3 s (8 cases)",
        worst * 1e3
    );
}

/// Saturation in an aggressive manoeuvre (20° roll + 86° yaw at hover thrust): at
/// every step where the roll/pitch part of the mix fits the motors, yaw-priority mixing
/// delivers the commanded roll/pitch torque exactly (to PWM quanta) and cuts yaw; the
/// firmware mixing distorts roll/pitch in those same situations, and the tilt
/// converges later.
#[test]
fn yaw_authority_is_sacrificed_before_roll_pitch() {
    let plant = nominal_plant();
    let qd = Quaternion::from_euler(0.35, 0.0, 1.5);
    let zd = qd.to_rotation_matrix().col(2);
    let th = plant.airframe.mass * plant.airframe.gravity;
    let mixer = Mixer::<f64>::crazyflie();
    let rp_fits = |c: &Command<f64>| {
        let (r, p) = (
            0.25 * c.torque[0] / mixer.arm,
            0.25 * c.torque[1] / mixer.arm,
        );
        let b = 0.25 * c.thrust;
        [b - r - p, b - r + p, b + r + p, b + r - p]
            .iter()
            .all(|f| (0.0..=power::THRUST_MAX).contains(f))
    };
    let mut t_tilt = [0.0; 2];
    for (k, mixing) in [Mixing::YawPriority, Mixing::Firmware]
        .into_iter()
        .enumerate()
    {
        let x0 = ClosedLoop::<f64>::hover_at(&plant, Vector3::new(0.0, 0.0, 10.0));
        let mut cl = ClosedLoop::<f64>::new(&plant, tuned_gains(), Config::default(), x0);
        cl.mixer.mixing = mixing;
        let mut sp = |_t: f64| {
            let a = AttitudeSetpoint {
                attitude: qd,
                thrust: th,
                ..AttitudeSetpoint::default()
            };
            (Setpoint::Attitude(a), None)
        };
        cl.run(1.0, &mut sp);
        let mut rp_err_max = 0.0f64;
        let mut yaw_cut_steps = 0;
        for s in cl.log.iter().filter(|s| rp_fits(&s.out.command)) {
            let f = s.pwm.map(|p| p as f64 / 65535.0 * power::THRUST_MAX);
            let (_, tau) = mixer.wrench(&f);
            let c = s.out.command.torque;
            rp_err_max = rp_err_max
                .max((tau[0] - c[0]).abs())
                .max((tau[1] - c[1]).abs());
            if s.yaw_scale < 1.0 {
                yaw_cut_steps += 1;
                assert!(tau[2].abs() < c[2].abs());
            }
        }
        let first = cl
            .log
            .iter()
            .position(|s| {
                s.x.attitude
                    .to_rotation_matrix()
                    .col(2)
                    .dot(&zd)
                    .clamp(-1.0, 1.0)
                    .acos()
                    < 0.035
            })
            .unwrap_or(usize::MAX);
        t_tilt[k] = first as f64 * CTRL_DT;
        println!(
            "{mixing:?}: max roll/pitch torque error {rp_err_max:.2e} N·m, yaw cut in {yaw_cut_steps} steps, tilt within 2° at {:.3} s",
            t_tilt[k]
        );
        if mixing == Mixing::YawPriority {
            assert!(yaw_cut_steps > 10, "the manoeuvre must saturate yaw");
            assert!(rp_err_max < MIX_ROLL_PITCH_NM, "{rp_err_max}");
        } else {
            assert!(rp_err_max > 10.0 * MIX_ROLL_PITCH_NM, "{rp_err_max}");
        }
    }
    assert!(t_tilt[0] < t_tilt[1], "{t_tilt:?}");
}

/// Faults in flight: a burst of NaN state samples is survived (last command held) and
/// never reaches the motors as NaN.
#[test]
fn nan_burst_in_flight_is_survived() {
    let plant = nominal_plant();
    let p = Vector3::new(0.0, 0.0, 1.0);
    let mut cl = ClosedLoop::<f64>::new(
        &plant,
        tuned_gains(),
        Config::default(),
        ClosedLoop::<f64>::hover_at(&plant, p),
    );
    cl.run(1.0, &mut hold(p));
    // 10 corrupted controller inputs (20 ms): feed NaN references
    let mut bad = |_t: f64| {
        (
            Setpoint::Position(Reference::hover(Vector3::new(f64::NAN, 0.0, 1.0), 0.0)),
            None,
        )
    };
    cl.run(0.02, &mut bad);
    cl.run(2.0, &mut hold(p));
    assert_eq!(cl.ctrl.fault_count(), 10);
    assert!(cl.log.iter().all(|s| s.out.command.thrust.is_finite()));
    assert!((cl.x.position - p).norm() < HOVER_HOLD_M);
}

/// The controller's own flatness map agrees with `planning::flatness` (written
/// independently) on the figure-8, and the loop flown with planning's ω, ω̇ given in the
/// reference tracks as well as with the controller's own.
#[test]
fn planning_flatness_agrees_and_flies() {
    let Some(data) = data() else { return };
    let tr = figure8(&data, 0.6);
    let vehicle = planning::Vehicle::<f64>::crazyflie21_logging();
    let mut worst = [0.0f64; 3];
    let n = 2000;
    for k in 0..=n {
        let f = tr.eval(tr.duration() * k as f64 / n as f64);
        let p = planning::flat_state(&vehicle, &f);
        let c = control::flat::flat_attitude(
            &f.acc,
            &f.jerk,
            Some(&f.snap),
            f.yaw,
            f.yaw_rate,
            f.yaw_acc,
            vehicle.gravity(),
        )
        .unwrap();
        worst[0] = worst[0].max((p.rotation - c.rotation).amax());
        worst[1] = worst[1].max((p.omega - c.angular_velocity).amax());
        worst[2] = worst[2]
            .max((p.omega_dot - c.angular_acceleration).amax() / p.omega_dot.amax().max(1.0));
    }
    println!("control::flat vs planning::flatness on figure-8 ×0.6: |ΔR| {:.1e}, |Δω| {:.1e} rad/s, |Δω̇| {:.1e} (rel)", worst[0], worst[1], worst[2]);
    assert!(worst.iter().all(|w| *w < FLATNESS_CROSS_CHECK), "{worst:?}");

    let plant = nominal_plant();
    let (p0, _) = tr.start();
    let prelude = 1.0;
    let mut cl = ClosedLoop::<f64>::new(
        &plant,
        tuned_gains(),
        Config::default(),
        ClosedLoop::<f64>::hover_at(&plant, p0),
    );
    let mut sp = |t: f64| {
        let f = tr.eval(t - prelude);
        let fs = planning::flat_state(&vehicle, &f);
        let mut r = reference::<f64>(&f);
        r.angular_velocity = Some(fs.omega);
        r.angular_acceleration = Some(fs.omega_dot);
        (Setpoint::Position(r), Some(f))
    };
    cl.run(prelude + tr.duration(), &mut sp);
    let errs: Vec<f64> = cl
        .log
        .iter()
        .filter(|s| s.t >= prelude)
        .map(|s| (s.x.position - s.p_ref).norm())
        .collect();
    let rms = (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt();
    println!(
        "figure-8 ×0.6 nominal with planning's ω, ω̇: RMS {:.3} mm",
        rms * 1e3
    );
    assert!(rms <= FIG8_NOMINAL_RMS_M);
}
