//! Dynamic feasibility of planned missions (flatness map + mixer).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mission::feasibility::{check, default_vehicle, feasible_scale, Limiter, Limits};
use mission::plan::{durations_of, plan_mission, plan_with, read_file, PlanFile};
use std::path::{Path, PathBuf};

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../examples")
        .join(name)
}

/// The corridor without its velocity and acceleration bounds: only the vehicle limits
/// the timing.
fn free_corridor() -> PlanFile {
    let text = std::fs::read_to_string(example("corridor.toml"))
        .unwrap()
        .replace("velocity_max = [2.0, 2.0, 2.0]", "")
        .replace("acceleration_max = [4.0, 4.0, 4.0]", "");
    toml::from_str(&text).unwrap()
}

/// The shortest flyable scaling keeps the margin, and 1 % faster does not: the search
/// found the boundary, not just some flyable timing.
#[test]
fn feasible_scale_is_the_shortest_flyable() {
    let f = free_corridor();
    let d = durations_of(&f).unwrap();
    let v = default_vehicle();
    let limits = Limits {
        margin: 0.2,
        ..Limits::default()
    };
    let (s, planned, c) = feasible_scale(&f, &d, &v, &limits).unwrap();
    assert!(c.flyable(limits.margin), "{c:?}");
    assert!(
        s < 1.0,
        "the free corridor is flyable faster than given: {s}"
    );
    let faster: Vec<f64> = d.iter().map(|x| x * s * 0.99).collect();
    let p = plan_with(&f, &faster).unwrap();
    let c2 = check(&p.trajectory, &v, &limits);
    assert!(!c2.flyable(limits.margin), "{c2:?}");
    let total: f64 = d.iter().sum::<f64>() * s;
    assert!((planned.trajectory.duration() - total).abs() < 1e-9);
}

/// The course's own structure (three 1 s pieces) with its 60° gate as a thrust
/// direction and no thrust bound is not flyable by a Crazyflie 2.1 at any uniform
/// scaling: the direction pins the acceleration at the gate to g-sized values whatever
/// the timing (measured: a = [4.25, 0, −7.36] m/s² at every scale), and a motor needs
/// ≈ 0.16 N (limit 0.12 N) after the gate. The check and the search say so.
#[test]
fn course_structure_with_60_degree_gate_is_reported_not_flyable() {
    let f: PlanFile = toml::from_str(
        "[[waypoint]]\nposition = [0.0, 0.0, 1.0]\n\
         [[waypoint]]\nposition = [0.0, 0.5, 1.0]\nduration = 1.0\n\
         gate = { rpy_deg = [60.0, 0.0, 90.0] }\n\
         [[waypoint]]\nduration = 1.0\n\
         [[waypoint]]\nposition = [0.0, 1.0, 1.0]\nduration = 1.0\n",
    )
    .unwrap();
    let v = default_vehicle();
    let p = plan_mission(&f).unwrap();
    let c = check(&p.trajectory, &v, &Limits::default());
    assert!(c.worst < 0.0, "{c:?}");
    assert!(matches!(c.limiter, Limiter::MotorHigh(_)), "{c:?}");
    assert!(c.max_motor_force > v.motor_max_force());
    let d = durations_of(&f).unwrap();
    let e = feasible_scale(&f, &d, &v, &Limits::default()).unwrap_err();
    assert!(e.to_string().contains("no flyable timing"), "{e}");
}

/// examples/course_gate.toml's gate asks for a 60° tilt, exactly the controller's clamp:
/// with the default limits (the clamp, margin 0.05, i.e. at most 57°) no timing is
/// flyable. With the tilt limit lifted to 75° (motors and rate alone) it is at ×1.089,
/// the gate still at 60° — flown at the clamp, with no room for feedback.
#[test]
fn course_gate_example_is_flyable_only_at_the_tilt_clamp() {
    let f = read_file(&example("course_gate.toml")).unwrap();
    let d = durations_of(&f).unwrap();
    let v = default_vehicle();
    let limits = Limits::default();
    assert!(feasible_scale(&f, &d, &v, &limits).is_err());
    let lifted = Limits {
        max_tilt_deg: 75.0,
        ..limits
    };
    let (s, planned, c) = feasible_scale(&f, &d, &v, &lifted).unwrap();
    assert!(c.flyable(lifted.margin), "{c:?}");
    assert!(
        c.max_tilt_deg > limits.max_tilt_deg * (1.0 - limits.margin),
        "{c:?}"
    );
    let t_gate = (d[0] + d[1]) * s;
    let st = planned.trajectory.eval(t_gate);
    let thrust = st.acc + linalg::Vector3::new(0.0, 0.0, mission::plan::gravity());
    let tilt = (thrust.z() / thrust.norm()).acos().to_degrees();
    assert!(
        (tilt - 60.0).abs() < mission::tolerances::plan::GATE_TILT,
        "tilt {tilt} at scale {s}"
    );
}

/// The default tilt limit is the controller's clamp (tan 60°).
#[test]
fn default_tilt_limit_is_the_controllers_clamp() {
    let l = Limits::default().max_tilt_deg;
    assert!((l - 60.0).abs() < 1e-9, "{l}");
}
