// Stacking needs equal column counts: 3 against 4.
use linalg::Matrix;

fn main() {
    let a = Matrix::<f64, 2, 3>::zeros();
    let b = Matrix::<f64, 1, 4>::zeros();
    let _ = a.vstack(&b);
}
