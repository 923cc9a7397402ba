//! The OSQP algorithm for `min ½xᵀPx + qᵀx s.t. l ≤ Ax ≤ u` on generated problem data.
//!
//! Stellato, Banjac, Goulart, Bemporad & Boyd 2020, "OSQP: an operator splitting solver
//! for quadratic programs", Math. Prog. Comp. 12: Algorithm 1 (ADMM iteration, with the
//! reduced KKT system of eq. (24) solved by a fixed LDLᵀ factor), §3.4 termination on the
//! unscaled residuals (eqs. 11–12 with eq. 13 tolerances) plus OSQP 1.x's duality-gap test, §3.4 infeasibility
//! certificates (eqs. 14–15 with δy, δx), §5.1 Ruiz scaling (data arrives already scaled).
//! Like OSQP's "embedded mode 1" code generation (vector updates only): ρ, σ, α, the
//! scaling and the permuted LDLᵀ factor of
//! `[P̄ + σI, Āᵀ; Ā, −diag(ρ)⁻¹]` are fixed at generation; q, l and u may change between
//! solves without refactorisation. No adaptive ρ. Polishing (module `polish`): before the
//! first iteration and at every termination check whose active-set guess is new, a few
//! active-set steps solve equality QPs exactly; a result is accepted only if it passes the
//! termination test. Needs a positive definite P̄.
//!
//! Storage is fixed: `N` variables, `M` constraints and `K = N + M` (checked by
//! [`Admm::new`]). The solver never returns coefficients unless the status is
//! [`Status::Solved`].
//!
//! Infeasibility detection: with a fixed ρ, the number of iterations until δy certifies
//! infeasibility grows like 1/ρ (measured on the slalom QP with Python OSQP: 23 690
//! iterations at ρ = 10⁻³, 240 at 0.1, ≈ 60 at ρ ≥ 1), while the ρ that solves feasible
//! corridor problems fastest is small (10⁻³: 45 iterations). OSQP's adaptive ρ would
//! handle this but needs a refactorisation. Here the generator stores a second factor at
//! a large ρ ([`Detect`]); when the main phase ends at its iteration limit, ADMM continues
//! from its iterates with that factor for at most `Detect::max_iter` iterations, where the
//! certificates (or the residual test) resolve quickly. An extension of OSQP's embedded
//! mode 1, which has no such phase.
//!
//! Shortcut: with q = 0 and 0 ∈ [l, u] on every row the origin satisfies the KKT
//! conditions exactly, so [`Admm::solve`] returns it with 0 iterations (the reduced
//! corridor QP of an axis whose corridors are inactive at the equality optimum).
//!
//! Limits: P and A cannot change (durations and the constraint pattern are fixed);
//! a row that is an equality (l = u) at generation must stay one, because its ρ is 10³
//! times larger (OSQP's `RHO_EQ_OVER_RHO_INEQ`).

mod data;
mod iterate;
mod polish;
#[cfg(test)]
mod tests;

pub use data::{f32_table, Detect, GenScalar, Index, QpData, Settings};

use linalg::Real;

/// Bound magnitude treated as infinite (OSQP `OSQP_INFTY` of the double build).
pub const OSQP_INFTY: f64 = 1e30;
/// `OSQP_INFTY` of OSQP's float build (products with it must not overflow f32).
pub const OSQP_INFTY_F32: f64 = 1e17;
/// OSQP `OSQP_ZERO_DEADZONE` (double build; the float build uses 1e-10).
const ZERO_DEADZONE_F64: f64 = 1e-15;

/// `OSQP_INFTY` of the precision of `T`.
pub fn infty<T: Real>() -> T {
    if T::EPSILON > T::from_f64(1e-10) {
        T::from_f64(OSQP_INFTY_F32)
    } else {
        T::from_f64(OSQP_INFTY)
    }
}

fn zero_deadzone<T: Real>() -> T {
    if T::EPSILON > T::from_f64(1e-10) {
        T::from_f64(1e-10)
    } else {
        T::from_f64(ZERO_DEADZONE_F64)
    }
}
/// OSQP `OSQP_MIN_SCALING`: bounds above `INFTY · MIN_SCALING` count as infinite after scaling.
const OSQP_MIN_SCALING: f64 = 1e-4;
/// OSQP `OSQP_DIVISION_TOL`.
const DIVISION_TOL: f64 = 1e-30;

/// Solver status.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// No solve yet (or the data changed since).
    Unsolved,
    /// Primal and dual residuals within tolerance.
    Solved,
    /// Iteration limit reached first.
    MaxIterations,
    /// Certificate of primal infeasibility found (or l > u given).
    PrimalInfeasible,
    /// Certificate of dual infeasibility (unbounded problem) found.
    DualInfeasible,
    /// NaN in q, l or u (the update was rejected).
    NonFiniteInput,
    /// An iterate became non-finite (overflow); nothing is returned.
    NumericalError,
}

/// Why [`Admm::new`] rejected the data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DataError {
    /// `n`, `m` differ from `N`, `M`, or `K ≠ N + M`.
    Dimensions,
    /// A CSC array is inconsistent (pointer, index or length).
    Malformed,
}

/// The embedded ADMM solver (all storage inline).
#[derive(Clone, Debug)]
pub struct Admm<'a, T, const N: usize, const M: usize, const K: usize> {
    data: &'a QpData<'a, T>,
    q: [T; N],
    l: [T; M],
    u: [T; M],
    x: [T; N],
    z: [T; M],
    y: [T; M],
    x_prev: [T; N],
    z_prev: [T; M],
    delta_x: [T; N],
    delta_y: [T; M],
    sol: [T; K],
    bp: [T; K],
    ax: [T; M],
    px: [T; N],
    aty: [T; N],
    iter: u32,
    status: Status,
    prim_res: T,
    dual_res: T,
    rejected: Option<Status>,
    prim_ok: bool,
    dual_ok: bool,
    detecting: bool,
    chol: Option<[[T; N]; N]>,
    polishing: bool,
    guess: [i8; M],
    guess_tried: bool,
}

fn csc_ok(colptr: &[Index], rowind: &[Index], nval: usize, cols: usize, rows: usize) -> bool {
    if colptr.len() != cols + 1 || rowind.len() != nval {
        return false;
    }
    if colptr.first() != Some(&0) || colptr.last().map(|&e| usize::from(e)) != Some(nval) {
        return false;
    }
    colptr.windows(2).all(|w| w[0] <= w[1]) && rowind.iter().all(|&i| usize::from(i) < rows)
}

fn scaled_norm_inf<T: Real>(s: &[T], v: &[T]) -> T {
    s.iter()
        .zip(v)
        .fold(T::ZERO, |m, (a, b)| m.max((*a * *b).abs()))
}

impl<'a, T: Real, const N: usize, const M: usize, const K: usize> Admm<'a, T, N, M, K> {
    /// A cold-started solver on `data` with q = 0 and the generated bounds unset (l = −∞,
    /// u = +∞ until [`Self::update_bounds`]).
    pub fn new(data: &'a QpData<'a, T>) -> Result<Self, DataError> {
        if data.n != N || data.m != M || K != N + M {
            return Err(DataError::Dimensions);
        }
        let ok = csc_ok(data.p_colptr, data.p_rowind, data.p_val.len(), N, N)
            && csc_ok(data.a_colptr, data.a_rowind, data.a_val.len(), N, M)
            && csc_ok(data.l_colptr, data.l_rowind, data.l_val.len(), K, K)
            && data.l_dinv.len() == K
            && data.perm.len() == K
            && data.perm.iter().all(|&p| usize::from(p) < K)
            && data.scale_d.len() == N
            && data.scale_dinv.len() == N
            && data.scale_e.len() == M
            && data.scale_einv.len() == M
            && data.rho_vec.len() == M
            && data.rho_inv_vec.len() == M
            && data.settings.check_termination >= 1
            && data.detect.is_none_or(|f| {
                f.l_val.len() == data.l_val.len()
                    && f.l_dinv.len() == K
                    && f.rho_vec.len() == M
                    && f.rho_inv_vec.len() == M
            });
        if !ok {
            return Err(DataError::Malformed);
        }
        let inf = infty::<T>();
        let chol = polish::cholesky::<T, N>(data);
        Ok(Self {
            data,
            q: [T::ZERO; N],
            l: [-inf; M],
            u: [inf; M],
            x: [T::ZERO; N],
            z: [T::ZERO; M],
            y: [T::ZERO; M],
            x_prev: [T::ZERO; N],
            z_prev: [T::ZERO; M],
            delta_x: [T::ZERO; N],
            delta_y: [T::ZERO; M],
            sol: [T::ZERO; K],
            bp: [T::ZERO; K],
            ax: [T::ZERO; M],
            px: [T::ZERO; N],
            aty: [T::ZERO; N],
            iter: 0,
            status: Status::Unsolved,
            prim_res: T::ZERO,
            dual_res: T::ZERO,
            rejected: None,
            prim_ok: false,
            dual_ok: false,
            detecting: false,
            polishing: chol.is_some(),
            chol,
            guess: [polish::INACTIVE; M],
            guess_tried: false,
        })
    }

    /// New bounds (unscaled; ±∞ allowed, clamped to ±[`OSQP_INFTY`]). NaN →
    /// [`Status::NonFiniteInput`], l > u → [`Status::PrimalInfeasible`]; the bounds are then
    /// left unchanged and the next [`Self::solve`] reports the same status.
    pub fn update_bounds(&mut self, l: &[T; M], u: &[T; M]) -> Status {
        // one pass for both tests (branch-free), NaN reported first
        let (mut nan, mut inverted) = (false, false);
        for (a, b) in l.iter().zip(u) {
            nan |= a.is_nan() | b.is_nan();
            inverted |= a > b;
        }
        if nan {
            self.status = Status::NonFiniteInput;
            self.rejected = Some(self.status);
            return self.status;
        }
        if inverted {
            self.status = Status::PrimalInfeasible;
            self.rejected = Some(self.status);
            return self.status;
        }
        self.rejected = None;
        let inf = infty::<T>();
        for i in 0..M {
            let e = self.data.scale_e[i];
            // no NaN here, so a plain comparison clamps as max / min would
            let (lo, hi) = (l[i], u[i]);
            self.l[i] = e * if lo < -inf { -inf } else { lo };
            self.u[i] = e * if hi > inf { inf } else { hi };
        }
        self.status = Status::Unsolved;
        self.status
    }

    /// New linear cost q (unscaled). NaN or ±∞ → [`Status::NonFiniteInput`].
    pub fn update_lin_cost(&mut self, q: &[T; N]) -> Status {
        if q.iter().any(|v| !v.is_finite()) {
            self.status = Status::NonFiniteInput;
            self.rejected = Some(self.status);
            return self.status;
        }
        self.rejected = None;
        for i in 0..N {
            self.q[i] = self.data.c * self.data.scale_d[i] * q[i];
        }
        self.status = Status::Unsolved;
        self.status
    }

    /// Warm start from an unscaled primal `x` and dual `y` (OSQP `osqp_warm_start`:
    /// x̄ = D⁻¹x, ȳ = c E⁻¹ y, z̄ = Āx̄). Non-finite values → cold start.
    pub fn warm_start(&mut self, x: &[T; N], y: &[T; M]) {
        if x.iter().chain(y.iter()).any(|v| !v.is_finite()) {
            self.cold_start();
            return;
        }
        for i in 0..N {
            self.x[i] = self.data.scale_dinv[i] * x[i];
        }
        for i in 0..M {
            self.y[i] = self.data.c * self.data.scale_einv[i] * y[i];
        }
        let xs = self.x;
        Self::a_mul(self.data, &xs, &mut self.z);
    }

    /// Zero iterates.
    pub fn cold_start(&mut self) {
        self.x = [T::ZERO; N];
        self.z = [T::ZERO; M];
        self.y = [T::ZERO; M];
    }

    /// Status of the last solve.
    pub fn status(&self) -> Status {
        self.status
    }

    /// Iterations of the last solve.
    pub fn iterations(&self) -> u32 {
        self.iter
    }

    /// Unscaled primal and dual residuals at the last termination check.
    pub fn residuals(&self) -> (T, T) {
        (self.prim_res, self.dual_res)
    }

    /// The unscaled primal solution, only when solved.
    pub fn solution(&self) -> Option<[T; N]> {
        if self.status != Status::Solved {
            return None;
        }
        let mut x = [T::ZERO; N];
        for i in 0..N {
            x[i] = self.data.scale_d[i] * self.x[i];
        }
        Some(x)
    }

    /// The unscaled dual solution y = c⁻¹ E ȳ, only when solved.
    pub fn dual(&self) -> Option<[T; M]> {
        if self.status != Status::Solved {
            return None;
        }
        let mut y = [T::ZERO; M];
        for i in 0..M {
            y[i] = self.data.cinv * self.data.scale_e[i] * self.y[i];
        }
        Some(y)
    }

    /// Unscaled objective ½xᵀPx + qᵀx at the current iterate.
    pub fn objective(&mut self) -> T {
        let xs = self.x;
        Self::p_mul(self.data, &xs, &mut self.px);
        let mut o = T::ZERO;
        for i in 0..N {
            o += self.x[i] * (T::HALF * self.px[i] + self.q[i]);
        }
        o * self.data.cinv
    }

    /// Run ADMM from the current iterates (warm start: the previous solution) until the
    /// termination test, an infeasibility certificate, or `max_iter`; then, if the data
    /// has a [`Detect`] factor, continue with it for at most its `max_iter` (module docs).
    /// [`Self::iterations`] counts both phases.
    pub fn solve(&mut self) -> Status {
        if let Some(st) = self.rejected {
            self.iter = 0;
            self.status = st;
            return st;
        }
        // q = 0 and l ≤ 0 ≤ u: x = 0, y = 0 satisfies the KKT conditions exactly
        // (P x + q + Aᵀy = 0, A x ∈ [l, u], y = 0 on every row). This is the reduced
        // corridor QP whose equality optimum already meets every corridor row.
        if self.q.iter().all(|v| *v == T::ZERO)
            && self
                .l
                .iter()
                .zip(&self.u)
                .all(|(l, u)| *l <= T::ZERO && *u >= T::ZERO)
        {
            self.cold_start();
            self.iter = 0;
            self.prim_res = T::ZERO;
            self.dual_res = T::ZERO;
            self.status = Status::Solved;
            return self.status;
        }
        let mut k = 0u32;
        self.detecting = false;
        self.guess_tried = false;
        self.status = self.run(self.data.settings.max_iter, &mut k);
        if self.status == Status::MaxIterations {
            if let Some(f) = self.data.detect {
                self.detecting = true;
                self.status = self.run(f.max_iter, &mut k);
                self.detecting = false;
            }
        }
        self.iter = k;
        if self.status != Status::Solved {
            // Never leave a diverged iterate behind for the next warm start.
            if !self.iterates_finite() {
                self.cold_start();
            }
        }
        self.status
    }

    /// ADMM for at most `max_iter` iterations with the active factor; `total` counts them.
    fn run(&mut self, max_iter: u32, total: &mut u32) -> Status {
        let check = self.data.settings.check_termination;
        let mut k = 0u32;
        if self.try_polish() {
            return Status::Solved;
        }
        while k < max_iter {
            k += 1;
            *total = total.saturating_add(1);
            self.iterate();
            if k % check == 0 || k == max_iter {
                if !self.iterates_finite() {
                    return Status::NumericalError;
                }
                if self.converged() {
                    return Status::Solved;
                }
                // as OSQP: certificates are only tested when the residual test failed
                if !self.prim_ok && self.primal_infeasible() {
                    return Status::PrimalInfeasible;
                }
                if !self.dual_ok && self.dual_infeasible() {
                    return Status::DualInfeasible;
                }
                if self.try_polish() {
                    return Status::Solved;
                }
            }
        }
        Status::MaxIterations
    }

    /// Polishing, in the main phase only (the detection phase runs plain ADMM).
    fn try_polish(&mut self) -> bool {
        self.polishing && !self.detecting && self.polish()
    }

    /// Turn solution polishing on or off (on by default when P̄ is positive definite;
    /// without it, the solver runs OSQP's iteration alone).
    pub fn set_polishing(&mut self, on: bool) {
        self.polishing = on && self.chol.is_some();
    }

    /// The data this solver runs on.
    pub fn data(&self) -> &QpData<'a, T> {
        self.data
    }
}
