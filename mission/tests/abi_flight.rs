//! The firmware's C ABI as flight code ([`mission::firmware_abi::AbiFlightCode`]): it
//! flies the built-in figure-8 with the MEKF without a NaN, a saturated mixer or a
//! controller fault, it is deterministic (two flights give the same bits), and the
//! distance to the host flight code's flight of the same mission (same plant, sensors
//! and seed) is printed: RMS of the PWM difference and of the position difference.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mission::flight::{self, EstimatorKind, Faults, Flight, FlightCodeKind, FlightConfig};
use mission::scenario::{self, Scenario};
use mission::tolerances as tol;

fn config(estimator: EstimatorKind) -> FlightConfig {
    FlightConfig {
        params: sim::QuadrotorParams::crazyflie21_stock(),
        mass_scale: 1.0,
        inertia_scale: 1.0,
        motor_tau: None,
        noise_scale: 1.0,
        estimator,
        seed: 1,
        gains: mission::closed_loop::tuned_gains(),
        faults: Faults::default(),
    }
}

fn fly(kind: FlightCodeKind) -> Flight {
    let m = scenario::build(&Scenario::Figure8, 1.0, None).unwrap();
    flight::fly_on(&m, &config(EstimatorKind::Mekf), kind).unwrap()
}

fn bits(f: &Flight) -> Vec<u64> {
    f.samples
        .iter()
        .flat_map(|s| {
            let mut v: Vec<u64> = s.pwm.iter().map(|p| u64::from(*p)).collect();
            v.extend(s.x.position.to_array().map(f64::to_bits));
            v.extend(s.p_est.to_array().map(f64::to_bits));
            v.push(s.thrust.to_bits());
            v
        })
        .collect()
}

#[test]
fn abi_flies_the_figure8_like_the_host_code() {
    let abi = fly(FlightCodeKind::Abi);
    let host = fly(FlightCodeKind::Host);
    let (a, h) = (&abi.summary, &host.summary);
    println!(
        "figure-8, MEKF, seed 1: ABI tracking {:.1} mm RMS (max {:.1}), estimation {:.1} mm; \
         host tracking {:.1} mm RMS (max {:.1}), estimation {:.1} mm",
        a.tracking_rms * 1e3,
        a.tracking_max * 1e3,
        a.est_pos_rms * 1e3,
        h.tracking_rms * 1e3,
        h.tracking_max * 1e3,
        h.est_pos_rms * 1e3
    );
    assert_eq!(a.crash, None);
    assert_eq!(a.nan_motor_commands, 0);
    assert_eq!(a.nan_estimates, 0);
    assert_eq!(a.saturation_time, 0.0, "the ABI flight saturated the mixer");
    assert_eq!(a.controller_faults, 0);
    assert!(
        a.tracking_rms <= tol::ABI_FLIGHT_TRACKING_M,
        "ABI tracking {} m",
        a.tracking_rms
    );
    assert_eq!(abi.samples.len(), host.samples.len());

    // Distance between the two flights, tick by tick.
    let n = abi.samples.len() as f64;
    let (mut pwm, mut pos, mut pwm_max, mut pos_max) = (0.0, 0.0, 0.0f64, 0.0f64);
    for (x, y) in abi.samples.iter().zip(&host.samples) {
        assert_eq!(x.t, y.t);
        for i in 0..4 {
            let d = f64::from(x.pwm[i]) - f64::from(y.pwm[i]);
            pwm += d * d / 4.0;
            pwm_max = pwm_max.max(d.abs());
        }
        let d = (x.x.position - y.x.position).norm();
        pos += d * d;
        pos_max = pos_max.max(d);
    }
    println!(
        "ABI vs host: PWM RMS {:.1} (max {:.0}) of 65535, position RMS {:.2} mm (max {:.2} mm) \
         over {} controller ticks",
        (pwm / n).sqrt(),
        pwm_max,
        (pos / n).sqrt() * 1e3,
        pos_max * 1e3,
        abi.samples.len()
    );
}

#[test]
fn abi_flight_is_deterministic() {
    let a = fly(FlightCodeKind::Abi);
    let b = fly(FlightCodeKind::Abi);
    assert!(!a.samples.is_empty());
    assert!(bits(&a) == bits(&b), "two ABI flights differ");
}

#[test]
fn abi_refuses_other_estimators() {
    let m = scenario::build(&Scenario::Hover, 1.0, Some(0.1)).unwrap();
    for e in [
        EstimatorKind::Truth,
        EstimatorKind::Mahony,
        EstimatorKind::Madgwick,
    ] {
        let r = flight::fly_on(&m, &config(e), FlightCodeKind::Abi);
        assert!(r.is_err(), "{e:?} accepted");
    }
}
