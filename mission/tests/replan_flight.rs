//! On-board re-planning of the gates scenario ([`mission::replan`]): the firmware plans
//! the slalom itself and, when gate 1's measured centre is announced 1.5 s before it is
//! reached, re-plans the rest of the flight; the vehicle (lab set-up: motion-capture
//! positions fused) passes the moved gate as close as the static plan's flight passes the
//! planned one (≤ 2 cm from the centre, ≤ 3° off the normal). Flown through the C ABI on
//! the host here; `scripts/test.sh qemu` flies the same on the SIL image and checks it is
//! the same flight bit for bit.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mission::flight::{EstimatorKind, Faults, Flight, FlightConfig};
use mission::replan::{self, GatePassage, GateShift};
use mission::scenario::{self, Scenario, GATES};
use mission::tolerances as tol;

fn config() -> FlightConfig {
    FlightConfig {
        params: sim::QuadrotorParams::crazyflie21_stock(),
        mass_scale: 1.0,
        inertia_scale: 1.0,
        motor_tau: None,
        noise_scale: 1.0,
        estimator: EstimatorKind::Mekf,
        seed: 1,
        gains: mission::closed_loop::tuned_gains(),
        faults: Faults::default(),
    }
}

/// The shift of the tests: gate 1 moved 10 cm in y and 5 cm up, announced by default.
pub fn shift() -> GateShift {
    "1:0.0,0.1,0.05".parse().unwrap()
}

fn fly(shifts: &[GateShift]) -> (Flight, Vec<GatePassage>) {
    let m = scenario::build(&Scenario::Gates, 1.0, None).unwrap();
    let (f, _) = replan::fly_replanned(&m, &config(), false, shifts).unwrap();
    let p = replan::gate_passages(&f, &replan::moved_gates(shifts))
        .into_iter()
        .map(|p| p.expect("every gate crossed"))
        .collect();
    (f, p)
}

fn show(what: &str, p: &[GatePassage]) {
    for g in p {
        println!(
            "{what}: gate {} at t = {:.3} s, {:.1} mm from the centre, {:.2}° off the normal",
            g.gate,
            g.t,
            g.offset * 1e3,
            g.angle_deg
        );
    }
}

#[test]
fn the_vehicle_flies_through_the_moved_gate() {
    let (fs, ps) = fly(&[]);
    show("static plan", &ps);
    assert_eq!(fs.summary.crash, None);
    let s = shift();
    let (f, p) = fly(&[s]);
    show("gate 1 moved", &p);
    assert_eq!(f.summary.crash, None);
    for (a, b) in ps.iter().zip(&p) {
        assert!(a.offset <= tol::GATE_PASSAGE_M, "static plan: {a:?}");
        assert!(a.angle_deg <= tol::GATE_PASSAGE_DEG, "static plan: {a:?}");
        assert!(b.offset <= tol::GATE_PASSAGE_M, "moved gate: {b:?}");
        assert!(b.angle_deg <= tol::GATE_PASSAGE_DEG, "moved gate: {b:?}");
    }
    // The static plan's flight misses the moved gate by about the shift.
    let missed = replan::gate_passages(&fs, &replan::moved_gates(&[s]))[1].unwrap();
    println!(
        "static plan vs the moved gate: {:.1} mm",
        missed.offset * 1e3
    );
    assert!(missed.offset > 0.1, "{missed:?}");
    // Untouched before the announcement.
    let n = fs.samples.iter().take_while(|x| x.t <= s.time()).count();
    assert!(n > 1000);
    for (a, b) in fs.samples[..n].iter().zip(&f.samples[..n]) {
        assert_eq!(a.pwm, b.pwm, "t = {}", a.t);
    }
    assert!(GATES.len() == p.len());
}

#[test]
fn a_late_announcement_ends_the_flight_with_the_tick() {
    let m = scenario::build(&Scenario::Gates, 1.0, None).unwrap();
    let late: GateShift = "1:0.0,0.1,0.0@4.9".parse().unwrap();
    let e = replan::fly_replanned(&m, &config(), false, &[late]).unwrap_err();
    let msg = format!("{e:#}");
    assert!(msg.contains("gate 1") && msg.contains("tick 4900"), "{msg}");
}

#[test]
fn gate_shift_arguments() {
    let s: GateShift = "2:0.01,-0.02,0.03@6".parse().unwrap();
    assert_eq!(
        (s.gate, s.delta, s.at, s.tick()),
        (2, [0.01, -0.02, 0.03], Some(6.0), 6000)
    );
    assert_eq!("0:0,0,0".parse::<GateShift>().unwrap().tick(), 1500);
    for bad in [
        "3:0,0,0",
        "1:0,0",
        "x:0,0,0",
        "1:0,0,0@-1",
        "1:1,0,0",
        "1:0,0,nan",
    ] {
        assert!(bad.parse::<GateShift>().is_err(), "{bad}");
    }
}
