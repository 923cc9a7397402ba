// A 3-row matrix has no first 4 rows.
use linalg::Matrix;

fn main() {
    let a = Matrix::<f64, 3, 3>::zeros();
    let (_top, _bottom) = a.split_rows::<4, _>();
}
