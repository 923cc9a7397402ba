//! Unit tests of the matrix type and its operators.

use super::*;

#[test]
fn product_and_transpose() {
    let a = Matrix::<f64, 2, 3>::from_rows([[1., 2., 3.], [4., 5., 6.]]);
    let b = a.transpose();
    let c = a * b;
    assert_eq!(c, Matrix2::from_rows([[14., 32.], [32., 77.]]));
    assert_eq!(a.mul_transpose(&a), c);
    assert_eq!(b.transpose_mul(&b), c);
    let v = Vector3::new(1., 0., -1.);
    assert_eq!(a * v, Vector2::new(-2., -2.));
}

#[test]
fn blocks_and_vectors() {
    let mut m = Matrix::<f32, 4, 4>::identity();
    let b = Matrix2::from_rows([[5., 6.], [7., 8.]]);
    m.set_fixed_view::<2, 2, 1, 2>(&b);
    assert_eq!(m.fixed_view::<2, 2, 1, 2>(), b);
    assert_eq!(m[(2, 3)], 8.0);
    let v = Vector3::new(1.0f32, 2.0, 3.0);
    assert_eq!(
        v.cross(&Vector3::new(0., 0., 1.)),
        Vector3::new(2., -1., 0.)
    );
    assert_eq!(v.outer(&v).trace(), v.norm_squared());
    assert_eq!(Vector3::<f32>::zeros().normalize(), Vector3::zeros());
    assert!(Vector3::new(f32::NAN, 0., 0.).try_normalize().is_none());
}

#[test]
fn sandwich_is_symmetric() {
    let a = Matrix3::from_fn(|i, j| (i * 3 + j) as f64 * 0.1 + 1.0);
    let p = Matrix3::from_diagonal_array([1.0, 2.0, 3.0]);
    let s = a.sandwich(&p);
    assert_eq!(s.asymmetry(), 0.0);
    let d = s - a * p * a.transpose();
    assert!(d.amax() < 1e-12);
}
