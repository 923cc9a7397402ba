//! Part 2: the RK4 step (book: sim-exercises.md).

use linalg::{Vector, Vector2};
use rfr_exercises::solution::rk4_step;
use rfr_exercises::tolerances::{F64_AGREE, RK4_ORDER, RK4_RUN_AGREE};

/// The harmonic oscillator `ẍ = −x` as a first-order system.
fn oscillator(x: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(x[1], -x[0])
}

#[test]
fn one_step_matches_sims_rk4() {
    let x0 = Vector2::new(1.0, 0.0);
    let got = rk4_step(&oscillator, &x0, 0.1);
    // sim's integrator on the same problem (the reference solution).
    let want = rfr_exercises::reference::rk4_step(&oscillator, &x0, 0.1);
    assert!(
        (got - want).norm() <= F64_AGREE,
        "got {got:?}, want {want:?}"
    );
}

#[test]
fn a_nonlinear_system_matches_sims_rk4() {
    // A pendulum with damping, three states (angle, rate, an integrated cost).
    let f = |x: &Vector<f64, 3>| Vector::<f64, 3>::new(x[1], -x[0].sin() - 0.1 * x[1], x[0] * x[0]);
    let mut a = Vector::<f64, 3>::new(2.0, 0.0, 0.0);
    let mut b = a;
    for _ in 0..100 {
        a = rk4_step(&f, &a, 0.05);
        b = rfr_exercises::reference::rk4_step(&f, &b, 0.05);
    }
    assert!((a - b).norm() <= RK4_RUN_AGREE, "got {a:?}, want {b:?}");
}

/// Global error at t = 2π against the exact solution (cos t, −sin t).
fn error(h: f64) -> f64 {
    let n = (2.0 * core::f64::consts::PI / h).round() as usize;
    let h = 2.0 * core::f64::consts::PI / n as f64;
    let mut x = Vector2::new(1.0, 0.0);
    for _ in 0..n {
        x = rk4_step(&oscillator, &x, h);
    }
    (x - Vector2::new(1.0, 0.0)).norm()
}

#[test]
fn converges_with_order_four() {
    let order = (error(0.1) / error(0.05)).log2();
    assert!(
        (order - 4.0).abs() <= RK4_ORDER,
        "measured order {order:.3}, want 4"
    );
}
