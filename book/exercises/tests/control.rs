//! Part 3: the Lee attitude error (book: control-exercises.md).

use linalg::{so3, Quaternion, Vector3};
use rfr_exercises::solution::attitude_error;
use rfr_exercises::tolerances::F64_AGREE;
use testkit::XorShift;

#[test]
fn matches_the_controllers_diagnostics() {
    let mut rng = XorShift::new(3);
    for _ in 0..200 {
        let q = Quaternion::exp(
            &(Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()) * 2.0),
        );
        let qd = Quaternion::exp(
            &(Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()) * 2.0),
        );
        let (r, rd) = (q.to_rotation_matrix(), qd.to_rotation_matrix());
        let got = attitude_error(&r, &rd);
        let want = rfr_exercises::reference::attitude_error(&r, &rd);
        assert!(
            (got - want).norm() <= 1e3 * F64_AGREE,
            "e_R = {got:?}, controller {want:?}"
        );
    }
}

#[test]
fn is_zero_on_the_setpoint_and_the_rotation_vector_for_small_errors() {
    let rd = Quaternion::from_euler(0.3, -0.2, 1.0).to_rotation_matrix();
    assert!(attitude_error(&rd, &rd).norm() <= F64_AGREE);
    // R = R_d exp([φ]×) with a small φ: e_R ≈ φ (first order), in the body frame.
    let phi = Vector3::new(1e-4, -2e-4, 3e-4);
    let r = rd * so3::exp(&phi);
    let e = attitude_error(&r, &rd);
    assert!((e - phi).norm() <= 1e-10, "e_R = {e:?}, φ = {phi:?}");
}
