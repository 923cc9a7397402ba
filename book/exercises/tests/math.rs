//! Part 1: the quaternion exponential (book: math-exercises.md).

use linalg::{Quaternion, Vector3};
use rfr_exercises::solution::quat_exp;
use rfr_exercises::tolerances::F64_AGREE;
use testkit::XorShift;

fn close(a: &Quaternion<f64>, b: &Quaternion<f64>) -> bool {
    a.to_array()
        .iter()
        .zip(b.to_array())
        .all(|(x, y)| (x - y).abs() <= F64_AGREE)
}

#[test]
fn matches_linalg_on_random_rotation_vectors() {
    let mut rng = XorShift::new(11);
    for _ in 0..1000 {
        let phi = Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()) * 3.0;
        let (got, want) = (quat_exp(&phi), Quaternion::exp(&phi));
        assert!(close(&got, &want), "exp({phi:?}) = {got:?}, want {want:?}");
    }
}

#[test]
fn is_a_unit_quaternion_rotating_about_the_axis() {
    let phi = Vector3::new(0.0, 0.0, core::f64::consts::FRAC_PI_2);
    let q = quat_exp(&phi);
    assert!((q.norm() - 1.0).abs() <= F64_AGREE, "|q| = {}", q.norm());
    let x = q.rotate(&Vector3::new(1.0, 0.0, 0.0));
    assert!(
        (x - Vector3::new(0.0, 1.0, 0.0)).norm() <= F64_AGREE,
        "R e_x = {x:?}"
    );
}

#[test]
fn small_and_zero_angles_are_finite() {
    for s in [0.0, 1e-300, 1e-12, 1e-8, 1e-4] {
        let phi = Vector3::new(s, -s, 0.5 * s);
        let (got, want) = (quat_exp(&phi), Quaternion::exp(&phi));
        assert!(
            got.is_finite() && close(&got, &want),
            "exp({phi:?}) = {got:?}"
        );
    }
}
