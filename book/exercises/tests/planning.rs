//! Part 5: polynomial derivatives (book: plan-exercises.md).

use planning::Polynomial;
use rfr_exercises::solution::eval_derivatives;
use rfr_exercises::tolerances::POLY_REL;
use testkit::XorShift;

#[test]
fn matches_plannings_extended_horner() {
    let mut rng = XorShift::new(7);
    for _ in 0..500 {
        let c: [f64; 8] = core::array::from_fn(|_| rng.symmetric());
        let t = 2.0 * rng.symmetric();
        let got = eval_derivatives(&c, t);
        let want = Polynomial::new(c).eval_derivatives::<5>(t);
        for k in 0..5 {
            let tol = POLY_REL * want[k].abs().max(1.0);
            assert!(
                (got[k] - want[k]).abs() <= tol,
                "p^({k})({t}) = {}, want {}",
                got[k],
                want[k]
            );
        }
    }
}

#[test]
fn a_monomial_has_the_textbook_derivatives() {
    // p = t⁷: p⁽ᵏ⁾(t) = 7!/(7−k)! t^(7−k).
    let c = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    let got = eval_derivatives(&c, 2.0);
    let want = [128.0, 7.0 * 64.0, 42.0 * 32.0, 210.0 * 16.0, 840.0 * 8.0];
    assert_eq!(got, want);
}
