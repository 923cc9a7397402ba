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

/// The course's 60° gate as a thrust direction is not flyable by a Crazyflie 2.1 at any
/// uniform scaling of its degree-7 pieces: the direction pins the acceleration at the
/// gate to g-sized values whatever the timing (measured: a = [4.25, 0, −7.36] m/s² at
/// every scale), and a motor needs ≈ 0.16 N (limit 0.12 N) after the gate.
#[test]
fn course_gate_at_60_degrees_is_reported_not_flyable() {
    let f = read_file(&example("course_gate.toml")).unwrap();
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
