//! Part 6: the firmware's world acceleration (book: deploy-exercises.md).

use linalg::{Quaternion, Vector3};
use rfr_exercises::solution::acc_world_g;
use rfr_exercises::tolerances::F32_AGREE;
use testkit::XorShift;

#[test]
fn matches_the_firmware_crate() {
    let mut rng = XorShift::new(9);
    for _ in 0..500 {
        let q = Quaternion::<f32>::from_euler(
            rng.symmetric() as f32,
            rng.symmetric() as f32,
            3.0 * rng.symmetric() as f32,
        );
        let f = Vector3::new(
            rng.symmetric() as f32,
            rng.symmetric() as f32,
            9.81 + rng.symmetric() as f32,
        ) * 2.0;
        let r = q.to_rotation_matrix();
        let (got, want) = (acc_world_g(&r, &f), firmware::convert::acc_world_g(&r, &f));
        assert!(
            (got - want).norm() <= F32_AGREE,
            "got {got:?}, want {want:?}"
        );
    }
}

#[test]
fn is_zero_at_rest_whatever_the_attitude() {
    let q = Quaternion::<f32>::from_euler(0.4, -0.3, 2.0);
    let r = q.to_rotation_matrix();
    // At rest the accelerometer reads +g along world z, expressed in the body.
    let f = r.transpose() * Vector3::new(0.0, 0.0, 9.81);
    let a = acc_world_g(&r, &f);
    assert!(a.norm() <= F32_AGREE, "state_t.acc at rest = {a:?}");
}
