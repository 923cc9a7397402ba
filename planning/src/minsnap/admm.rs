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
//! solves without refactorisation. No adaptive ρ, no polishing.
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

use super::reduced::Reduction;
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

/// Solver parameters (the OSQP settings fixed at generation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings<T> {
    /// ADMM step ρ for inequality rows (equality rows use 10³ρ, stored in the data).
    pub rho: T,
    /// Regularisation σ of the x-update.
    pub sigma: T,
    /// Over-relaxation α ∈ (0, 2).
    pub alpha: T,
    /// Absolute tolerance ε_abs.
    pub eps_abs: T,
    /// Relative tolerance ε_rel.
    pub eps_rel: T,
    /// Primal infeasibility tolerance.
    pub eps_prim_inf: T,
    /// Dual infeasibility tolerance.
    pub eps_dual_inf: T,
    /// Iteration limit.
    pub max_iter: u32,
    /// Check termination every this many iterations (≥ 1).
    pub check_termination: u32,
}

/// The second KKT factor of the infeasibility-detection phase: the same sparsity pattern,
/// permutation and scaling as the main factor, another ρ.
#[derive(Clone, Copy, Debug)]
pub struct Detect<'a, T> {
    /// ρ of this phase (inequality rows).
    pub rho: T,
    /// Values of L (pattern of [`QpData::l_colptr`], [`QpData::l_rowind`]).
    pub l_val: &'a [T],
    /// 1 / D.
    pub l_dinv: &'a [T],
    /// ρ per constraint.
    pub rho_vec: &'a [T],
    /// 1 / ρ per constraint.
    pub rho_inv_vec: &'a [T],
    /// Iteration limit of this phase (added to [`Settings::max_iter`]).
    pub max_iter: u32,
}

/// Scaled problem data and the KKT factor, as produced by OSQP's setup (see
/// `codegen/rfr_codegen/qp.py`). All matrices are CSC with 0-based indices.
#[derive(Clone, Copy, Debug)]
pub struct QpData<'a, T> {
    /// Variables.
    pub n: usize,
    /// Constraints.
    pub m: usize,
    /// Column pointers of P̄ = c·D P D (upper triangle).
    pub p_colptr: &'a [usize],
    /// Row indices of P̄.
    pub p_rowind: &'a [usize],
    /// Values of P̄.
    pub p_val: &'a [T],
    /// Column pointers of Ā = E A D.
    pub a_colptr: &'a [usize],
    /// Row indices of Ā.
    pub a_rowind: &'a [usize],
    /// Values of Ā.
    pub a_val: &'a [T],
    /// Column pointers of L (strictly lower, permuted KKT).
    pub l_colptr: &'a [usize],
    /// Row indices of L.
    pub l_rowind: &'a [usize],
    /// Values of L.
    pub l_val: &'a [T],
    /// 1 / D of the LDLᵀ factor.
    pub l_dinv: &'a [T],
    /// Fill-reducing permutation (AMD): permuted entry j is original entry `perm[j]`.
    pub perm: &'a [usize],
    /// Variable scaling D.
    pub scale_d: &'a [T],
    /// Constraint scaling E.
    pub scale_e: &'a [T],
    /// D⁻¹.
    pub scale_dinv: &'a [T],
    /// E⁻¹.
    pub scale_einv: &'a [T],
    /// Cost scaling c.
    pub c: T,
    /// 1 / c.
    pub cinv: T,
    /// ρ per constraint.
    pub rho_vec: &'a [T],
    /// 1 / ρ per constraint.
    pub rho_inv_vec: &'a [T],
    /// Settings.
    pub settings: Settings<T>,
    /// Optional infeasibility-detection factor (module docs).
    pub detect: Option<Detect<'a, T>>,
}

/// A scalar type for which generated data exist in both precisions: picks the table of
/// its own precision (the generator emits every table in f32 and f64).
pub trait GenScalar: Real {
    /// Pick the OSQP data of this precision.
    fn pick<'a>(f32: &'a QpData<'a, f32>, f64: &'a QpData<'a, f64>) -> &'a QpData<'a, Self>;
    /// Pick the reduction tables of this precision.
    fn pick_reduction<'a>(
        f32: &'a Reduction<'a, f32>,
        f64: &'a Reduction<'a, f64>,
    ) -> &'a Reduction<'a, Self>;
}

impl GenScalar for f32 {
    fn pick<'a>(f32: &'a QpData<'a, f32>, _: &'a QpData<'a, f64>) -> &'a QpData<'a, f32> {
        f32
    }
    fn pick_reduction<'a>(
        f32: &'a Reduction<'a, f32>,
        _: &'a Reduction<'a, f64>,
    ) -> &'a Reduction<'a, f32> {
        f32
    }
}

impl GenScalar for f64 {
    fn pick<'a>(_: &'a QpData<'a, f32>, f64: &'a QpData<'a, f64>) -> &'a QpData<'a, f64> {
        f64
    }
    fn pick_reduction<'a>(
        _: &'a Reduction<'a, f32>,
        f64: &'a Reduction<'a, f64>,
    ) -> &'a Reduction<'a, f64> {
        f64
    }
}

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
}

fn csc_ok(colptr: &[usize], rowind: &[usize], nval: usize, cols: usize, rows: usize) -> bool {
    if colptr.len() != cols + 1 || rowind.len() != nval {
        return false;
    }
    if colptr.first() != Some(&0) || colptr.last() != Some(&nval) {
        return false;
    }
    colptr.windows(2).all(|w| w[0] <= w[1]) && rowind.iter().all(|&i| i < rows)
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
            && data.perm.iter().all(|&p| p < K)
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
        })
    }

    /// New bounds (unscaled; ±∞ allowed, clamped to ±[`OSQP_INFTY`]). NaN →
    /// [`Status::NonFiniteInput`], l > u → [`Status::PrimalInfeasible`]; the bounds are then
    /// left unchanged and the next [`Self::solve`] reports the same status.
    pub fn update_bounds(&mut self, l: &[T; M], u: &[T; M]) -> Status {
        if l.iter().chain(u.iter()).any(|v| v.is_nan()) {
            self.status = Status::NonFiniteInput;
            self.rejected = Some(self.status);
            return self.status;
        }
        if l.iter().zip(u).any(|(a, b)| a > b) {
            self.status = Status::PrimalInfeasible;
            self.rejected = Some(self.status);
            return self.status;
        }
        self.rejected = None;
        let inf = infty::<T>();
        for i in 0..M {
            let e = self.data.scale_e[i];
            self.l[i] = e * l[i].max(-inf);
            self.u[i] = e * u[i].min(inf);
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

    /// y = Ā x.
    fn a_mul(d: &QpData<'_, T>, x: &[T; N], y: &mut [T; M]) {
        *y = [T::ZERO; M];
        for j in 0..N {
            let (s, e) = (d.a_colptr[j], d.a_colptr[j + 1]);
            let xj = x[j];
            for (&i, &v) in d.a_rowind[s..e].iter().zip(&d.a_val[s..e]) {
                y[i] += v * xj;
            }
        }
    }

    /// x = Āᵀ y.
    fn at_mul(d: &QpData<'_, T>, y: &[T; M], x: &mut [T; N]) {
        for j in 0..N {
            let (s, e) = (d.a_colptr[j], d.a_colptr[j + 1]);
            let mut acc = T::ZERO;
            for (&i, &v) in d.a_rowind[s..e].iter().zip(&d.a_val[s..e]) {
                acc += v * y[i];
            }
            x[j] = acc;
        }
    }

    /// y = P̄ x from the upper triangle.
    fn p_mul(d: &QpData<'_, T>, x: &[T; N], y: &mut [T; N]) {
        *y = [T::ZERO; N];
        for j in 0..N {
            let (s, e) = (d.p_colptr[j], d.p_colptr[j + 1]);
            let xj = x[j];
            let mut acc = T::ZERO;
            for (&i, &v) in d.p_rowind[s..e].iter().zip(&d.p_val[s..e]) {
                y[i] += v * xj;
                if i != j {
                    acc += v * x[i];
                }
            }
            y[j] += acc;
        }
    }

    /// (L values, D⁻¹, ρ, ρ⁻¹) of the active phase.
    fn factor(&self) -> (&'a [T], &'a [T], &'a [T], &'a [T]) {
        let d = self.data;
        match (self.detecting, d.detect) {
            (true, Some(f)) => (f.l_val, f.l_dinv, f.rho_vec, f.rho_inv_vec),
            _ => (d.l_val, d.l_dinv, d.rho_vec, d.rho_inv_vec),
        }
    }

    /// Solve the KKT system in place on `sol` (QDLDL: permute, L, D⁻¹, Lᵀ, permute back).
    /// Column slices are cut once per column so the inner loops carry one bounds check.
    fn kkt_solve(&mut self) {
        let d = self.data;
        let (l_val, l_dinv, _, _) = self.factor();
        let bp = &mut self.bp;
        for (b, &p) in bp.iter_mut().zip(d.perm) {
            *b = self.sol[p];
        }
        for j in 0..K {
            let (s, e) = (d.l_colptr[j], d.l_colptr[j + 1]);
            let bj = bp[j];
            for (&i, &v) in d.l_rowind[s..e].iter().zip(&l_val[s..e]) {
                bp[i] -= v * bj;
            }
        }
        for (b, &di) in bp.iter_mut().zip(l_dinv) {
            *b *= di;
        }
        for j in (0..K).rev() {
            let (s, e) = (d.l_colptr[j], d.l_colptr[j + 1]);
            let mut acc = bp[j];
            for (&i, &v) in d.l_rowind[s..e].iter().zip(&l_val[s..e]) {
                acc -= v * bp[i];
            }
            bp[j] = acc;
        }
        for (b, &p) in bp.iter().zip(d.perm) {
            self.sol[p] = *b;
        }
    }

    /// One ADMM iteration (Algorithm 1, steps 3–7).
    fn iterate(&mut self) {
        let s = &self.data.settings;
        let (_, _, rho_vec, rho_inv_vec) = self.factor();
        self.x_prev = self.x;
        self.z_prev = self.z;
        // rhs of eq. (24): [σ x_k − q; z_k − ρ⁻¹ y_k]
        for i in 0..N {
            self.sol[i] = s.sigma * self.x_prev[i] - self.q[i];
        }
        for i in 0..M {
            self.sol[N + i] = self.z_prev[i] - rho_inv_vec[i] * self.y[i];
        }
        self.kkt_solve();
        // x̃ = sol[..N]; z̃ = rhs_z + ρ⁻¹ ν
        for i in 0..N {
            self.x[i] = s.alpha * self.sol[i] + (T::ONE - s.alpha) * self.x_prev[i];
            self.delta_x[i] = self.x[i] - self.x_prev[i];
        }
        for i in 0..M {
            let rhs_z = self.z_prev[i] - rho_inv_vec[i] * self.y[i];
            let zt = rhs_z + rho_inv_vec[i] * self.sol[N + i];
            let zr = s.alpha * zt + (T::ONE - s.alpha) * self.z_prev[i];
            let v = zr + rho_inv_vec[i] * self.y[i];
            let zn = v.max(self.l[i]).min(self.u[i]);
            self.z[i] = zn;
            self.delta_y[i] = rho_vec[i] * (zr - zn);
            self.y[i] += self.delta_y[i];
        }
    }

    /// Residuals (eqs. 11–13, unscaled) and the convergence test.
    fn converged(&mut self) -> bool {
        let d = self.data;
        let s = &d.settings;
        let xs = self.x;
        let ys = self.y;
        Self::a_mul(d, &xs, &mut self.ax);
        Self::p_mul(d, &xs, &mut self.px);
        Self::at_mul(d, &ys, &mut self.aty);
        let mut prim = T::ZERO;
        for i in 0..M {
            prim = prim.max((d.scale_einv[i] * (self.ax[i] - self.z[i])).abs());
        }
        let prim_tol = s.eps_abs
            + s.eps_rel
                * scaled_norm_inf(d.scale_einv, &self.z)
                    .max(scaled_norm_inf(d.scale_einv, &self.ax));
        let mut dual = T::ZERO;
        for i in 0..N {
            dual = dual.max((d.scale_dinv[i] * (self.q[i] + self.px[i] + self.aty[i])).abs());
        }
        dual *= d.cinv;
        let dual_tol = s.eps_abs
            + s.eps_rel
                * d.cinv
                * scaled_norm_inf(d.scale_dinv, &self.q)
                    .max(scaled_norm_inf(d.scale_dinv, &self.aty))
                    .max(scaled_norm_inf(d.scale_dinv, &self.px));
        self.prim_res = prim;
        self.dual_res = dual;
        self.prim_ok = prim < prim_tol;
        self.dual_ok = dual < dual_tol;
        // Duality gap (OSQP 1.x `check_dualgap`): xᵀPx + qᵀx + S_C(y), with the support
        // function S_C(y) = uᵀ(y)₊ + lᵀ(y)₋ after projecting y onto the polar of the
        // recession cone of [l, u] (components on infinite bounds dropped).
        let big = infty::<T>() * T::from_f64(OSQP_MIN_SCALING);
        let dz = zero_deadzone::<T>();
        let mut xpx = T::ZERO;
        let mut qx = T::ZERO;
        for i in 0..N {
            xpx += self.px[i] * self.x[i];
            qx += self.q[i] * self.x[i];
        }
        let mut sc = T::ZERO;
        for i in 0..M {
            let mut yi = self.y[i];
            let (lo_inf, hi_inf) = (self.l[i] < -big, self.u[i] > big);
            if hi_inf && lo_inf {
                yi = T::ZERO;
            } else if hi_inf {
                yi = yi.min(T::ZERO);
            } else if lo_inf {
                yi = yi.max(T::ZERO);
            }
            if yi.abs() < dz {
                yi = T::ZERO;
            }
            if yi > T::ZERO {
                sc += self.u[i] * yi;
            } else if yi < T::ZERO {
                sc += self.l[i] * yi;
            }
        }
        let gap = d.cinv * (xpx + qx + sc);
        let gap_tol = s.eps_abs + s.eps_rel * d.cinv * xpx.abs().max(qx.abs()).max(sc.abs());
        self.prim_ok && self.dual_ok && gap.abs() < gap_tol
    }

    /// Primal infeasibility certificate (eq. 14) from δy.
    fn primal_infeasible(&mut self) -> bool {
        let d = self.data;
        let big = infty::<T>() * T::from_f64(OSQP_MIN_SCALING);
        // project δy onto the polar of the recession cone of [l, u]
        for i in 0..M {
            if self.u[i] >= big {
                self.delta_y[i] = self.delta_y[i].min(T::ZERO);
            }
            if self.l[i] <= -big {
                self.delta_y[i] = self.delta_y[i].max(T::ZERO);
            }
        }
        let norm_dy = scaled_norm_inf(d.scale_e, &self.delta_y);
        if norm_dy <= T::from_f64(DIVISION_TOL) {
            return false;
        }
        let mut lhs = T::ZERO;
        for i in 0..M {
            let dy = self.delta_y[i];
            if dy > T::ZERO {
                lhs += self.u[i] * dy;
            } else {
                lhs += self.l[i] * dy;
            }
        }
        if lhs >= T::ZERO {
            return false;
        }
        let dys = self.delta_y;
        let mut atdy = [T::ZERO; N];
        Self::at_mul(d, &dys, &mut atdy);
        scaled_norm_inf(d.scale_dinv, &atdy) < d.settings.eps_prim_inf * norm_dy
    }

    /// Dual infeasibility certificate (eq. 15) from δx.
    fn dual_infeasible(&mut self) -> bool {
        let d = self.data;
        let norm_dx = scaled_norm_inf(d.scale_d, &self.delta_x);
        if norm_dx <= T::from_f64(DIVISION_TOL) {
            return false;
        }
        let qdx = (0..N).fold(T::ZERO, |s, i| s + self.q[i] * self.delta_x[i]);
        if qdx >= T::ZERO {
            return false;
        }
        let dx = self.delta_x;
        let mut pdx = [T::ZERO; N];
        Self::p_mul(d, &dx, &mut pdx);
        let eps = d.settings.eps_dual_inf;
        if scaled_norm_inf(d.scale_dinv, &pdx) >= d.c * eps * norm_dx {
            return false;
        }
        let mut adx = [T::ZERO; M];
        Self::a_mul(d, &dx, &mut adx);
        let big = infty::<T>() * T::from_f64(OSQP_MIN_SCALING);
        let tol = eps * norm_dx;
        (0..M).all(|i| {
            let v = d.scale_einv[i] * adx[i];
            let lo_ok = self.l[i] <= -big || v > -tol;
            let hi_ok = self.u[i] >= big || v < tol;
            lo_ok && hi_ok
        })
    }

    fn iterates_finite(&self) -> bool {
        self.x
            .iter()
            .chain(self.z.iter())
            .chain(self.y.iter())
            .all(|v| v.is_finite())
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
            }
        }
        Status::MaxIterations
    }

    /// The data this solver runs on.
    pub fn data(&self) -> &QpData<'a, T> {
        self.data
    }
}

#[cfg(test)]
#[allow(clippy::expect_used)]
mod tests {
    use super::*;

    /// LDLᵀ (no permutation) of a small dense symmetric matrix: (L strictly lower CSC, 1/D).
    fn ldl(k: &[[f64; 3]; 3], n: usize) -> ([usize; 4], [usize; 3], [f64; 3], [f64; 3]) {
        let mut l = [[0.0; 3]; 3];
        let mut d = [0.0; 3];
        for j in 0..n {
            let mut s = k[j][j];
            for p in 0..j {
                s -= l[j][p] * l[j][p] * d[p];
            }
            d[j] = s;
            for i in (j + 1)..n {
                let mut s = k[i][j];
                for p in 0..j {
                    s -= l[i][p] * l[j][p] * d[p];
                }
                l[i][j] = s / d[j];
            }
        }
        let mut colptr = [0usize; 4];
        let mut rowind = [0usize; 3];
        let mut val = [0.0; 3];
        let mut nz = 0;
        for j in 0..n {
            for i in (j + 1)..n {
                rowind[nz] = i;
                val[nz] = l[i][j];
                nz += 1;
            }
            colptr[j + 1] = nz;
        }
        let mut dinv = [0.0; 3];
        for j in 0..n {
            dinv[j] = 1.0 / d[j];
        }
        (colptr, rowind, val, dinv)
    }

    fn settings() -> Settings<f64> {
        Settings {
            rho: 0.1,
            sigma: 1e-6,
            alpha: 1.6,
            eps_abs: 1e-6,
            eps_rel: 1e-6,
            eps_prim_inf: 1e-4,
            eps_dual_inf: 1e-4,
            max_iter: 4000,
            check_termination: 5,
        }
    }

    #[test]
    fn one_variable_two_rows_solved_and_primal_infeasible() {
        // min ½x² s.t. l ≤ [x; x] ≤ u, unscaled (D = E = c = 1)
        let (rho, sigma) = (0.1, 1e-6);
        let k = [
            [1.0 + sigma, 1.0, 1.0],
            [1.0, -1.0 / rho, 0.0],
            [1.0, 0.0, -1.0 / rho],
        ];
        let (lp, li, lx, dinv) = ldl(&k, 3);
        let one = [1.0];
        let ones = [1.0, 1.0];
        let data = QpData {
            n: 1,
            m: 2,
            p_colptr: &[0, 1],
            p_rowind: &[0],
            p_val: &one,
            a_colptr: &[0, 2],
            a_rowind: &[0, 1],
            a_val: &ones,
            l_colptr: &lp,
            l_rowind: &li[..3],
            l_val: &lx[..3],
            l_dinv: &dinv,
            perm: &[0, 1, 2],
            scale_d: &one,
            scale_e: &ones,
            scale_dinv: &one,
            scale_einv: &ones,
            c: 1.0,
            cinv: 1.0,
            rho_vec: &[rho, rho],
            rho_inv_vec: &[1.0 / rho, 1.0 / rho],
            settings: settings(),
            detect: None,
        };
        let mut s = Admm::<f64, 1, 2, 3>::new(&data).expect("data");
        // feasible: x ≥ 1, x ≤ 2 → x = 1
        assert_eq!(
            s.update_bounds(&[1.0, f64::NEG_INFINITY], &[f64::INFINITY, 2.0]),
            Status::Unsolved
        );
        assert_eq!(s.solve(), Status::Solved);
        let x = s.solution().expect("x");
        assert!((x[0] - 1.0).abs() < 1e-5, "{}", x[0]);
        // 0 ∈ [l, u] with q = 0: the origin is optimal, no iterations
        s.update_bounds(&[-1.0, f64::NEG_INFINITY], &[f64::INFINITY, 2.0]);
        assert_eq!(s.solve(), Status::Solved);
        assert_eq!(s.iterations(), 0);
        assert_eq!(s.solution(), Some([0.0]));
        // … but not with a linear cost: min ½x² + x on x ≥ −0.5 → x = −0.5
        s.update_lin_cost(&[1.0]);
        s.update_bounds(&[-0.5, f64::NEG_INFINITY], &[f64::INFINITY, 2.0]);
        assert_eq!(s.solve(), Status::Solved);
        assert!(s.iterations() > 0);
        let x = s.solution().expect("x");
        assert!((x[0] + 0.5).abs() < 1e-5, "{}", x[0]);
        s.update_lin_cost(&[0.0]);
        // infeasible: x ≥ 1 and x ≤ 0
        s.update_bounds(&[1.0, f64::NEG_INFINITY], &[f64::INFINITY, 0.0]);
        assert_eq!(s.solve(), Status::PrimalInfeasible);
        assert!(s.solution().is_none());
        // l > u is refused before iterating
        assert_eq!(
            s.update_bounds(&[1.0, 0.0], &[0.0, 1.0]),
            Status::PrimalInfeasible
        );
        assert_eq!(s.solve(), Status::PrimalInfeasible);
        assert_eq!(s.iterations(), 0);
    }

    #[test]
    fn unbounded_problem_is_dual_infeasible() {
        // min −x s.t. x ≥ 0 (P = 0): unbounded
        let (rho, sigma) = (0.1, 1e-6);
        let k = [[sigma, 1.0, 0.0], [1.0, -1.0 / rho, 0.0], [0.0, 0.0, 1.0]];
        let (lp, li, lx, dinv) = ldl(&k, 2);
        let one = [1.0];
        let data = QpData {
            n: 1,
            m: 1,
            p_colptr: &[0, 0],
            p_rowind: &[],
            p_val: &[],
            a_colptr: &[0, 1],
            a_rowind: &[0],
            a_val: &one,
            l_colptr: &lp[..3],
            l_rowind: &li[..1],
            l_val: &lx[..1],
            l_dinv: &dinv[..2],
            perm: &[0, 1],
            scale_d: &one,
            scale_e: &one,
            scale_dinv: &one,
            scale_einv: &one,
            c: 1.0,
            cinv: 1.0,
            rho_vec: &[rho],
            rho_inv_vec: &[1.0 / rho],
            settings: settings(),
            detect: None,
        };
        let mut s = Admm::<f64, 1, 1, 2>::new(&data).expect("data");
        s.update_bounds(&[0.0], &[f64::INFINITY]);
        s.update_lin_cost(&[-1.0]);
        assert_eq!(s.solve(), Status::DualInfeasible);
        assert!(s.solution().is_none());
        assert_eq!(s.update_lin_cost(&[f64::NAN]), Status::NonFiniteInput);
        assert_eq!(s.solve(), Status::NonFiniteInput);
        // malformed data is refused
        assert_eq!(
            Admm::<f64, 2, 1, 3>::new(&data).err(),
            Some(DataError::Dimensions)
        );
    }
}
