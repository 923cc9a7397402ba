// The KKT matrix of a 24-variable, 22-row problem is 46 × 46, not 48 × 48.
use linalg::Matrix;

fn main() {
    let p = Matrix::<f64, 24, 24>::zeros();
    let a = Matrix::<f64, 22, 24>::zeros();
    let _k: Matrix<f64, 48, 48> = p.kkt(&a);
}
