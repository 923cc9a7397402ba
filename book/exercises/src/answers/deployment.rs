use linalg::{Matrix3, Vector3};

/// Part 6: the firmware's `state_t.acc` from the body specific force `f` (m/s², what an
/// accelerometer measures) and the attitude `R` (body → world): world frame, in G
/// (`estimators::units::GRAVITY` m/s² per G), with gravity removed, so that it is zero
/// at rest. f32, as on the Crazyflie.
///
/// Check: `cargo test -p rfr-exercises --test deployment`.
pub fn acc_world_g(r: &Matrix3<f32>, f: &Vector3<f32>) -> Vector3<f32> {
    let _ = (r, f);
    todo!("exercise 6: the firmware's world acceleration")
}
