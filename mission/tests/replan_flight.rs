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

fn bits(f: &Flight) -> Vec<u64> {
    f.samples
        .iter()
        .flat_map(|s| {
            let mut v: Vec<u64> = s.pwm.iter().map(|p| u64::from(*p)).collect();
            v.extend(s.x.position.to_array().map(f64::to_bits));
            v.extend(s.p_est.to_array().map(f64::to_bits));
            v.extend(s.v_est.to_array().map(f64::to_bits));
            v.push(s.thrust.to_bits());
            v.extend(s.torque.to_array().map(f64::to_bits));
            v
        })
        .collect()
}

/// Bytes the SIL image paints below its stack pointer with `replan` (4 × the
/// stm32f405 crate's `stack::PAINT_WORDS`, read from its source): a high-water reading
/// of this depth is a floor (every painted word overwritten), not a measurement.
fn painted_bytes() -> u32 {
    let src = include_str!("../../firmware/stm32f405/src/stack.rs");
    let line = src
        .lines()
        .find(|l| l.starts_with("pub const PAINT_WORDS"))
        .expect("PAINT_WORDS in stack.rs");
    let words: u32 = line
        .split("replan\") { ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|w| w.parse().ok())
        .expect("the replan paint depth");
    4 * words
}

#[test]
#[ignore = "needs QEMU and the SIL image built with --features replan; run by scripts/test.sh qemu"]
fn sil_replanned_flight_equals_the_abi_flight_bit_for_bit() {
    let opts = mission::sil::SilOptions::from_env();
    let qemu = std::process::Command::new(&opts.qemu)
        .arg("--version")
        .output()
        .is_ok();
    if !(qemu && opts.image.is_file()) {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI is set but QEMU or the SIL image is missing"
        );
        eprintln!("skipped: no QEMU or no SIL image");
        return;
    }
    let m = scenario::build(&Scenario::Gates, 1.0, None).unwrap();
    let s = [shift()];
    let (abi, _) = replan::fly_replanned(&m, &config(), false, &s).unwrap();
    let start = std::time::Instant::now();
    let (sil, stack) = replan::fly_replanned(&m, &config(), true, &s).unwrap();
    let p = replan::gate_passages(&sil, &replan::moved_gates(&s));
    show(
        "SIL, gate 1 moved",
        &p.iter().flatten().copied().collect::<Vec<_>>(),
    );
    println!(
        "SIL re-planned gates flight: {} controller ticks over {:.1} s simulated, {:.2} s \
         wall, stack high-water {stack} B",
        sil.samples.len(),
        m.duration,
        start.elapsed().as_secs_f64()
    );
    assert!(stack > 0);
    assert!(
        stack < painted_bytes(),
        "stack {stack} B reaches the painted {} B: a floor, not a measurement",
        painted_bytes()
    );
    assert_eq!(sil.samples.len(), abi.samples.len());
    let (a, b) = (bits(&abi), bits(&sil));
    if let Some(i) = a.iter().zip(&b).position(|(x, y)| x != y) {
        let per = a.len() / abi.samples.len();
        panic!(
            "the SIL flight differs from the ABI flight first at t = {} s (word {})",
            abi.samples[i / per].t,
            i % per
        );
    }
    let g = p[1].unwrap();
    assert!(g.offset <= tol::GATE_PASSAGE_M && g.angle_deg <= tol::GATE_PASSAGE_DEG);
}
