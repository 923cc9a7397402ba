//! System identification on the shared data (RFR_DATA): numbers against the documented
//! physics, and the committed parameter file against a fresh fit.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use sysid::stand::PwmModel;
use sysid::tolerances as tol;

#[test]
fn thrust_stand_kf_is_about_2_2e_minus_10() {
    let Some(id) = common::ident() else { return };
    let k = &id.stand_kf;
    assert!(
        k.kf > tol::KF_BAND.0 && k.kf < tol::KF_BAND.1,
        "kf = {:e}",
        k.kf
    );
    assert!(k.r2 > tol::STAND_R2_MIN, "R² = {}", k.r2);
    assert!(k.n > 2000, "rows used {}", k.n);
}

#[test]
fn battery_voltage_makes_the_pwm_map_consistent_across_flights() {
    // The flights hover at different battery voltages (jana00 ≈ 3.58 V, jana10 ≈ 3.30 V).
    // A map that models the voltage must give the same thrust ratio on both; the
    // PWM-only map cannot. (The stand-only CV prefers the bilinear map, which extrapolates
    // badly to flight voltages: it is reported, not used.)
    let Some(id) = common::ident() else { return };
    let ratio = |f: &str, m: PwmModel| {
        id.pwm_on_flights
            .iter()
            .find(|(n, mm, _)| n == f && *mm == m)
            .unwrap()
            .2
    };
    let spread = |m: PwmModel| (ratio("jana00", m) - ratio("jana10", m)).abs();
    assert!(
        spread(PwmModel::MotorVoltageCubic) < tol::PWM_MAP_SPREAD_MAX,
        "{}",
        spread(PwmModel::MotorVoltageCubic)
    );
    assert!(
        spread(PwmModel::PwmQuadratic) > tol::PWM_MAP_SPREAD_MAX,
        "{}",
        spread(PwmModel::PwmQuadratic)
    );
    let r = ratio("jana00", PwmModel::MotorVoltageCubic);
    assert!(
        (r - 1.0).abs() < tol::PWM_MAP_FLIGHT_TOL,
        "motor-voltage map on jana00: {r}"
    );
    // On the stand itself, adding the voltage lowers the held-out error.
    let get = |m: PwmModel| id.pwm.iter().find(|p| p.model == m).unwrap().cv_rms;
    assert!(get(PwmModel::PwmVbatBilinear) < get(PwmModel::PwmQuadratic));
}

#[test]
fn hover_consistency_on_flights_with_healthy_rpm() {
    let Some(id) = common::ident() else { return };
    for h in id.hover.iter().filter(|h| h.flight != "jana20") {
        assert!(
            (h.stand_thrust_ratio - 1.0).abs() < tol::HOVER_RATIO_TOL,
            "{}: {}",
            h.flight,
            h.stand_thrust_ratio
        );
        let (kf, rel) = tol::KF_FLIGHT;
        assert!(
            (h.kf_flight / kf - 1.0).abs() < rel,
            "{}: kf {:e}",
            h.flight,
            h.kf_flight
        );
        assert!(h.n > 4000);
    }
}

#[test]
fn broken_rpm_channel_of_jana20_is_found_and_rebuilt() {
    let Some(id) = common::ident() else { return };
    assert_eq!(
        id.repairs.len(),
        1,
        "exactly one broken channel in the shared flights"
    );
    let (f, r) = &id.repairs[0];
    assert_eq!(f, "jana20");
    assert_eq!(r.motor, 0);
    assert!(r.zero_samples > 1000);
    assert!(r.rms < tol::RPM_MAP_RMS_MAX, "map RMS {}", r.rms);
    // The rebuilt channel balances gravity like the healthy flights do.
    let h = id.hover.iter().find(|h| h.flight == "jana20").unwrap();
    assert!(
        (h.stand_thrust_ratio - 1.0).abs() < tol::HOVER_RATIO_TOL,
        "{}",
        h.stand_thrust_ratio
    );
}

#[test]
fn roll_torque_offset_transfers_leave_one_flight_out() {
    // The roll offset is the dominant, consistent term; on every held-out flight it must
    // remove most of the roll residual. (Pitch and yaw do not transfer: see docs/sysid.md.)
    let Some(id) = common::ident() else { return };
    for (_, h) in &id.loo {
        let (before, after) = h.torque_rms[0];
        assert!(
            after < 0.5 * before,
            "{}: τx {before:e} → {after:e}",
            h.flight
        );
    }
}

#[test]
fn committed_parameter_file_matches_a_fresh_fit() {
    let Some(id) = common::ident() else { return };
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("params/cf21-logging-identified.toml");
    let committed = sim::QuadrotorParams::load(&path).unwrap();
    let fresh = &id.params;
    let close = |a: f64, b: f64| (a - b).abs() <= tol::PARAMS_REL * a.abs().max(b.abs()).max(1e-30);
    assert!(
        close(
            committed.airframe.thrust_coefficient,
            fresh.airframe.thrust_coefficient
        ),
        "stale: rerun `cargo run -p sysid --release -- fit $RFR_DATA`"
    );
    for ax in 0..3 {
        assert!(
            close(committed.torque_offset[ax], fresh.torque_offset[ax]),
            "stale torque_offset"
        );
        assert!(
            close(committed.linear_drag[ax], fresh.linear_drag[ax]),
            "stale linear_drag"
        );
        for c in 0..2 {
            assert!(
                close(
                    committed.velocity_moment[ax][c],
                    fresh.velocity_moment[ax][c]
                ),
                "stale velocity_moment"
            );
        }
    }
    assert_eq!(committed.airframe.mass, 0.0347);
}
