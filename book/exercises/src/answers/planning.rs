/// Part 5: the value and the first four derivatives `[p, p′, p″, p‴, p⁗](t)` of the
/// degree-7 polynomial `p(t) = Σ cᵢ tⁱ` (ascending coefficients, as in the Crazyflie's
/// poly4d pieces).
///
/// Check: `cargo test -p rfr-exercises --test planning`.
pub fn eval_derivatives(coeffs: &[f64; 8], t: f64) -> [f64; 5] {
    let _ = (coeffs, t);
    todo!("exercise 5: polynomial derivatives")
}
