use linalg::Vector;

/// Part 2: one classical Runge–Kutta step of `h` for the autonomous ODE `ẋ = f(x)`:
/// `k₁ = f(x)`, `k₂ = f(x + h/2 k₁)`, `k₃ = f(x + h/2 k₂)`, `k₄ = f(x + h k₃)`,
/// `x + h/6 (k₁ + 2k₂ + 2k₃ + k₄)`.
///
/// Check: `cargo test -p rfr-exercises --test sim`.
pub fn rk4_step<const N: usize>(
    f: &dyn Fn(&Vector<f64, N>) -> Vector<f64, N>,
    x: &Vector<f64, N>,
    h: f64,
) -> Vector<f64, N> {
    let _ = (f, x, h);
    todo!("exercise 2: the RK4 step")
}
