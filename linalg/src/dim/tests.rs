use super::*;
use crate::{Matrix, Vector};

fn m23() -> Matrix<f64, 2, 3> {
    Matrix::from_fn(|i, j| (10 * i + j) as f64)
}

#[test]
fn sizes_are_derived() {
    assert_eq!(<Sum<24, 22> as DimName>::DIM, 46);
    assert_eq!(<Diff<9, 3> as DimName>::DIM, 6);
    assert_eq!(<Prod<9, 3> as DimName>::DIM, 27);
    assert_eq!(<Sum<1000, 24> as DimName>::DIM, 1024);
}

#[test]
fn stacking_and_splitting() {
    let a = m23();
    let b = Matrix::<f64, 1, 3>::from_rows([[7.0, 8.0, 9.0]]);
    let v = a.vstack(&b);
    let _: &Matrix<f64, 3, 3> = &v;
    assert_eq!(v.row(0), a.row(0));
    assert_eq!(v.row(2), b.row(0));
    let (top, bottom) = v.split_rows::<2, 1>();
    assert_eq!((top, bottom), (a, b));
    let tail: Matrix<f64, 1, 3> = v.rows_from::<2, _>();
    assert_eq!(tail, b);

    let c = Vector::<f64, 2>::new(5.0, 6.0);
    let h = a.hstack(&c);
    let _: &Matrix<f64, 2, 4> = &h;
    assert_eq!(h.row(1), [10.0, 11.0, 12.0, 6.0]);
    let (l, r) = h.split_cols::<3, 1>();
    assert_eq!((l, r), (a, c));
}

#[test]
fn block_diagonal_and_kron() {
    let a = m23();
    let b = Matrix::<f64, 2, 2>::from_rows([[1.0, 2.0], [3.0, 4.0]]);
    let d = a.block_diag(&b);
    let _: &Matrix<f64, 4, 5> = &d;
    for i in 0..4 {
        for j in 0..5 {
            let want = match (i < 2, j < 3) {
                (true, true) => a[(i, j)],
                (false, false) => b[(i - 2, j - 3)],
                _ => 0.0,
            };
            assert_eq!(d[(i, j)], want);
        }
    }
    let k = a.kron(&b);
    let _: &Matrix<f64, 4, 6> = &k;
    for i in 0..4 {
        for j in 0..6 {
            assert_eq!(k[(i, j)], a[(i / 2, j / 2)] * b[(i % 2, j % 2)]);
        }
    }
}

#[test]
fn kkt_layout() {
    let p = Matrix::<f64, 3, 3>::from_fn(|i, j| (1 + i + j) as f64);
    let a = m23();
    let k = p.kkt(&a);
    let _: &Matrix<f64, 5, 5> = &k;
    let want = p
        .hstack(&a.transpose())
        .vstack(&a.hstack(&Matrix::<f64, 2, 2>::zeros()));
    assert_eq!(k, want);
}
