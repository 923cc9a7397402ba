//! Duration refinement by outer iterations: redistribute a fixed total time among the
//! pieces so that the planned cost (∫‖snap‖² dt summed over the axes) decreases.
//!
//! Mellinger & Kumar 2011, "Minimum snap trajectory generation and control for
//! quadrotors", §IV-B: with the total time fixed, the cost is differentiated numerically
//! along the directions gᵢ (1 in entry i, −1/(m−1) elsewhere, so Σ gᵢ = 0 keeps the total),
//! and the durations follow the negative gradient with a backtracking line search.
//! Richter, Bry & Roy 2013, "Polynomial trajectory planning for aggressive quadrotor flight
//! in dense indoor environments", §3.3 use the same outer loop (with a time penalty
//! instead of the fixed total).
//!
//! The caller supplies the cost as a closure that plans with the given durations (for
//! example [`super::KktSolver`] on a rebuilt [`super::Problem`]): one evaluation per piece
//! and per line-search trial, so each iteration costs `m + (≤ 8)` solves.
//!
//! Limits: a local method on a non-convex function of the durations (it finds the
//! nearest local minimum of the start, usually [`super::allocate_durations`]'s); the
//! finite-difference step is 10⁻⁴ of the mean duration (too small for f32 costs, use f64).

use linalg::Real;

/// Result of [`refine_durations`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Refinement<T> {
    /// Cost at the start durations.
    pub initial_cost: T,
    /// Cost at the returned durations (≤ `initial_cost`).
    pub cost: T,
    /// Accepted gradient steps.
    pub steps: usize,
    /// Cost evaluations.
    pub evaluations: usize,
}

/// Why [`refine_durations`] did not run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RefineError {
    /// More pieces than the scratch storage `MAXP`, or none.
    PieceCount,
    /// A duration is not finite and > 0, or `min_fraction` is not in [0, 1).
    BadInput,
    /// The cost closure failed (returned `None` or a non-finite value) at the start.
    StartInfeasible,
}

/// Refines `durations` in place for at most `iterations` gradient steps, keeping their sum
/// and keeping each piece ≥ `min_fraction` · mean duration. `cost` returns the planned cost
/// for a set of durations, or `None` when planning fails (such trial points are rejected).
/// The durations only change when the cost decreases.
pub fn refine_durations<T: Real, const MAXP: usize>(
    durations: &mut [T],
    iterations: usize,
    min_fraction: T,
    mut cost: impl FnMut(&[T]) -> Option<T>,
) -> Result<Refinement<T>, RefineError> {
    let m = durations.len();
    if m == 0 || m > MAXP {
        return Err(RefineError::PieceCount);
    }
    if durations.iter().any(|d| !(d.is_finite() && *d > T::ZERO))
        || !(min_fraction >= T::ZERO && min_fraction < T::ONE)
    {
        return Err(RefineError::BadInput);
    }
    let mut evals = 0usize;
    let mut eval = |d: &[T], evals: &mut usize| -> Option<T> {
        *evals += 1;
        cost(d).filter(|c| c.is_finite())
    };
    let f_start = eval(durations, &mut evals).ok_or(RefineError::StartInfeasible)?;
    let mut out = Refinement {
        initial_cost: f_start,
        cost: f_start,
        steps: 0,
        evaluations: 0,
    };
    if m == 1 {
        out.evaluations = evals;
        return Ok(out);
    }
    let total = durations.iter().fold(T::ZERO, |s, d| s + *d);
    let mean = total / T::from_i32(m as i32);
    let floor = min_fraction * mean;
    let h = T::from_f64(1e-4) * mean;
    let other = -T::ONE / T::from_i32(m as i32 - 1);
    let mut grad = [T::ZERO; MAXP];
    let mut dir = [T::ZERO; MAXP];
    let mut trial = [T::ZERO; MAXP];
    let mut f0 = f_start;
    for _ in 0..iterations {
        // directional derivatives along gᵢ (forward differences)
        for i in 0..m {
            for (j, t) in trial.iter_mut().enumerate().take(m) {
                *t = durations[j] + h * if i == j { T::ONE } else { other };
            }
            grad[i] = match eval(&trial[..m], &mut evals) {
                Some(f) => (f - f0) / h,
                None => T::ZERO,
            };
        }
        // descent direction −Σ ∂ᵢ gᵢ (its entries sum to zero)
        let gsum = grad.iter().take(m).fold(T::ZERO, |s, g| s + *g);
        let mut dnorm2 = T::ZERO;
        for j in 0..m {
            // −(∂_j + other·(Σ∂ − ∂_j))
            dir[j] = -(grad[j] + other * (gsum - grad[j]));
            dnorm2 += dir[j] * dir[j];
        }
        if dnorm2 <= T::ZERO {
            break;
        }
        // largest step that keeps every piece ≥ floor, and a first trial of ¼ of it
        let mut amax = T::from_f64(f64::MAX);
        for j in 0..m {
            if dir[j] < T::ZERO {
                amax = amax.min((durations[j] - floor) / -dir[j]);
            }
        }
        let mut alpha = amax * T::from_f64(0.25);
        let mut accepted = false;
        for _ in 0..8 {
            for j in 0..m {
                trial[j] = durations[j] + alpha * dir[j];
            }
            if let Some(f) = eval(&trial[..m], &mut evals) {
                // Armijo condition with c = 10⁻⁴
                if f < f0 - T::from_f64(1e-4) * alpha * dnorm2 {
                    durations.copy_from_slice(&trial[..m]);
                    f0 = f;
                    accepted = true;
                    break;
                }
            }
            alpha *= T::HALF;
        }
        if !accepted {
            break;
        }
        out.steps += 1;
    }
    // restore the exact total (rounding of the steps)
    let now = durations.iter().fold(T::ZERO, |s, d| s + *d);
    if now > T::ZERO && out.steps > 0 {
        for d in durations.iter_mut() {
            *d = *d * total / now;
        }
        if let Some(f) = eval(durations, &mut evals) {
            f0 = f;
        }
    }
    out.cost = f0;
    out.evaluations = evals;
    Ok(out)
}
