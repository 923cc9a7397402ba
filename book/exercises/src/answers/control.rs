use linalg::{Matrix3, Vector3};

/// Part 3: the attitude error of the Lee controller (Lee, Leok, McClamroch 2010, Eq. 10),
/// `e_R = ½ (R_dᵀR − RᵀR_d)^∨`, for the attitude `R` and the desired attitude `R_d`
/// (both body → world). `linalg::so3::vee` is allowed.
///
/// Check: `cargo test -p rfr-exercises --test control`.
pub fn attitude_error(r: &Matrix3<f64>, rd: &Matrix3<f64>) -> Vector3<f64> {
    let _ = (r, rd);
    todo!("exercise 3: the Lee attitude error")
}
