//! Part 4: a Mahony step (book: est-exercises.md).

use estimators::Mahony;
use linalg::{Quaternion, Vector3};
use rfr_exercises::solution::mahony_step;
use rfr_exercises::tolerances::{F64_AGREE, MAHONY_RUN_AGREE};
use rfr_exercises::MahonyState;
use testkit::XorShift;

#[test]
fn a_run_matches_the_estimators_crate() {
    let mut rng = XorShift::new(5);
    let (two_kp, two_ki, dt) = (0.8, 0.002, 0.001);
    let mut filter = Mahony::new(two_kp, two_ki);
    let q0 = Quaternion::from_euler(0.2, -0.1, 0.4);
    filter.set_attitude(q0).unwrap();
    let mut s = MahonyState {
        q: q0,
        integral: Vector3::zeros(),
    };
    for i in 0..2000 {
        let gyro = Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()) * 0.5;
        let acc = Vector3::new(0.3 * rng.symmetric(), 0.3 * rng.symmetric(), 9.81);
        filter.update(&gyro, &acc, dt).unwrap();
        s = mahony_step(&s, &gyro, &acc, dt, two_kp, two_ki);
        let dq = (s.q.to_array().iter().zip(filter.attitude().to_array()))
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let di = (s.integral - filter.integral()).norm();
        assert!(
            dq <= MAHONY_RUN_AGREE && di <= MAHONY_RUN_AGREE,
            "step {i}: Δq {dq:e}, Δb {di:e}"
        );
    }
}

#[test]
fn levels_a_tilted_estimate_at_rest() {
    let mut s = MahonyState {
        q: Quaternion::from_euler(0.3, 0.0, 0.0),
        integral: Vector3::zeros(),
    };
    for _ in 0..20_000 {
        s = mahony_step(
            &s,
            &Vector3::zeros(),
            &Vector3::new(0.0, 0.0, 9.81),
            0.001,
            2.0,
            0.0,
        );
    }
    let (roll, pitch, _) = s.q.to_euler();
    assert!(
        roll.abs() < 1e-6 && pitch.abs() < 1e-6,
        "roll {roll}, pitch {pitch}"
    );
}

#[test]
fn zero_acceleration_integrates_the_gyro_only() {
    let s = MahonyState {
        q: Quaternion::identity(),
        integral: Vector3::new(0.01, 0.0, 0.0),
    };
    let w = Vector3::new(0.0, 0.0, 1.0);
    let n = mahony_step(&s, &w, &Vector3::zeros(), 0.01, 0.8, 0.002);
    assert_eq!(n.integral, s.integral);
    let (_, _, yaw) = n.q.to_euler();
    assert!(
        (yaw - 2.0 * (0.005f64).atan()).abs() <= F64_AGREE,
        "yaw {yaw}"
    );
}
