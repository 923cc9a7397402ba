//! Unit tests of the decompositions.
#![allow(clippy::unwrap_used)] // tests: a panic is the failure report

use super::*;
use crate::{Matrix3, Vector3};

fn spd3() -> Matrix3<f64> {
    Matrix3::from_rows([[4.0, 2.0, 0.6], [2.0, 5.0, 1.0], [0.6, 1.0, 3.0]])
}

#[test]
fn cholesky_reconstructs_and_solves() {
    let a = spd3();
    let c = Cholesky::new(&a).unwrap();
    assert!((c.l().mul_transpose(&c.l()) - a).amax() < 1e-14);
    let b = Vector3::new(1.0, -2.0, 0.5);
    assert!((a * c.solve(&b) - b).amax() < 1e-14);
    assert!((a * c.inverse() - Matrix3::identity()).amax() < 1e-14);
    assert_eq!(c.inverse().asymmetry(), 0.0);
    assert!((c.determinant() - a.determinant()).abs() < 1e-12);
    assert!((c.ln_determinant() - a.determinant().ln()).abs() < 1e-14);
}

#[test]
fn lu_pivots_and_solves() {
    // Zero leading entry: needs a row swap.
    let a = Matrix3::from_rows([[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]]);
    let lu = Lu::new(&a).unwrap();
    assert_eq!(lu.permutation()[0], 2);
    assert!((lu.determinant() - a.determinant()).abs() < 1e-14);
    assert!((a * a.try_inverse().unwrap() - Matrix3::identity()).amax() < 1e-14);
    let b = Vector3::new(1.0, 2.0, 3.0);
    assert!((a * lu_solve(&a, &b).unwrap() - b).amax() < 1e-14);
}

/// Factorising in place gives the factor of `from_matrix`, bit for bit, and the
/// same verdict on a singular matrix.
#[test]
fn lu_in_place_equals_from_matrix() {
    let a = Matrix3::from_rows([[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]]);
    let mut f = Lu::ZEROED;
    assert!(f.factor_in_place(|m| *m = a));
    assert_eq!(Some(f), Lu::from_matrix(a));
    let singular = Matrix3::from_rows([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]]);
    assert!(!f.factor_in_place(|m| *m = singular));
    assert!(Lu::from_matrix(singular).is_none());
}

#[test]
fn ldlt_handles_quasi_definite() {
    // [[H, aᵀ], [a, −δ]] with H = I₂.
    let k = Matrix3::from_rows([[1.0, 0.0, 1.0], [0.0, 1.0, 2.0], [1.0, 2.0, -0.1]]);
    assert!(Cholesky::new(&k).is_none());
    let f = Ldlt::new(&k).unwrap();
    assert_eq!(f.negative_pivots(), 1);
    let b = Vector3::new(0.3, -1.0, 2.0);
    assert!((k * f.solve(&b) - b).amax() < 1e-13);
    assert!((f.determinant() - k.determinant()).abs() < 1e-13);
    let l = f.l();
    let rebuilt = l * Matrix3::from_diagonal(&f.d()) * l.transpose();
    assert!((rebuilt - k).amax() < 1e-14);
}

#[test]
fn degenerate_inputs_return_none() {
    let singular = Matrix3::from_rows([[1.0f32, 2.0, 3.0], [2.0, 4.0, 6.0], [1.0, 0.0, 1.0]]);
    assert!(Lu::new(&singular).is_none());
    assert!(singular.try_inverse().is_none());
    // Positive semi-definite (rank 1): rounding noise must not pass as a pivot.
    let v = Vector3::new(1.0f32, 2.0, 3.0);
    let psd = v.outer(&v);
    assert!(Cholesky::new(&psd).is_none());
    assert!(Ldlt::new(&psd).is_none());
    let indefinite = Matrix3::from_diagonal_array([1.0f32, -1.0, 1.0]);
    assert!(Cholesky::new(&indefinite).is_none());
    assert!(Matrix3::<f32>::zeros().try_inverse().is_none());
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let mut m = Matrix3::<f32>::identity() * 2.0;
        m[(2, 1)] = bad;
        m[(1, 2)] = bad;
        assert!(Cholesky::new(&m).is_none(), "{bad}");
        assert!(Ldlt::new(&m).is_none(), "{bad}");
        assert!(Lu::new(&m).is_none(), "{bad}");
        let mut d = Matrix3::<f32>::identity();
        d[(0, 0)] = bad;
        assert!(Cholesky::new(&d).is_none(), "{bad}");
        assert!(Ldlt::new(&d).is_none(), "{bad}");
        assert!(Lu::new(&d).is_none(), "{bad}");
    }
    // Overflowing solution is rejected by the checked helpers.
    let tiny = Matrix3::<f32>::identity() * 1e-30;
    let b = Vector3::new(1e30f32, 0.0, 0.0);
    assert!(cholesky_solve(&tiny, &b).is_none());
    assert!(lu_solve(&tiny, &b).is_none());
}
