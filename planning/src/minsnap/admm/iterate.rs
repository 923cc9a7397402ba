//! One ADMM iteration and its tests: the sparse products, the KKT solve with the fixed
//! factor, the termination test and the infeasibility certificates.

use super::{infty, scaled_norm_inf, zero_deadzone, Admm, QpData, DIVISION_TOL, OSQP_MIN_SCALING};
use linalg::Real;

impl<'a, T: Real, const N: usize, const M: usize, const K: usize> Admm<'a, T, N, M, K> {
    /// y = Ā x.
    pub(super) fn a_mul(d: &QpData<'_, T>, x: &[T; N], y: &mut [T; M]) {
        *y = [T::ZERO; M];
        for j in 0..N {
            let (s, e) = (usize::from(d.a_colptr[j]), usize::from(d.a_colptr[j + 1]));
            let xj = x[j];
            for (&i, &v) in d.a_rowind[s..e].iter().zip(&d.a_val[s..e]) {
                y[usize::from(i)] += v * xj;
            }
        }
    }

    /// x = Āᵀ y.
    pub(super) fn at_mul(d: &QpData<'_, T>, y: &[T; M], x: &mut [T; N]) {
        for j in 0..N {
            let (s, e) = (usize::from(d.a_colptr[j]), usize::from(d.a_colptr[j + 1]));
            let mut acc = T::ZERO;
            for (&i, &v) in d.a_rowind[s..e].iter().zip(&d.a_val[s..e]) {
                acc += v * y[usize::from(i)];
            }
            x[j] = acc;
        }
    }

    /// y = P̄ x from the upper triangle.
    pub(super) fn p_mul(d: &QpData<'_, T>, x: &[T; N], y: &mut [T; N]) {
        *y = [T::ZERO; N];
        for j in 0..N {
            let (s, e) = (usize::from(d.p_colptr[j]), usize::from(d.p_colptr[j + 1]));
            let xj = x[j];
            let mut acc = T::ZERO;
            for (&i, &v) in d.p_rowind[s..e].iter().zip(&d.p_val[s..e]) {
                let i = usize::from(i);
                y[i] += v * xj;
                if i != j {
                    acc += v * x[i];
                }
            }
            y[j] += acc;
        }
    }

    /// (L values, D⁻¹, ρ, ρ⁻¹) of the active phase.
    pub(super) fn factor(&self) -> (&'a [T], &'a [T], &'a [T], &'a [T]) {
        let d = self.data;
        match (self.detecting, d.detect) {
            (true, Some(f)) => (f.l_val, f.l_dinv, f.rho_vec, f.rho_inv_vec),
            _ => (d.l_val, d.l_dinv, d.rho_vec, d.rho_inv_vec),
        }
    }

    /// Solve the KKT system in place on `sol` (QDLDL: permute, L, D⁻¹, Lᵀ, permute back).
    /// Column slices are cut once per column so the inner loops carry one bounds check.
    pub(super) fn kkt_solve(&mut self) {
        let d = self.data;
        let (l_val, l_dinv, _, _) = self.factor();
        let bp = &mut self.bp;
        for (b, &p) in bp.iter_mut().zip(d.perm) {
            *b = self.sol[usize::from(p)];
        }
        for j in 0..K {
            let (s, e) = (usize::from(d.l_colptr[j]), usize::from(d.l_colptr[j + 1]));
            let bj = bp[j];
            for (&i, &v) in d.l_rowind[s..e].iter().zip(&l_val[s..e]) {
                bp[usize::from(i)] -= v * bj;
            }
        }
        for (b, &di) in bp.iter_mut().zip(l_dinv) {
            *b *= di;
        }
        for j in (0..K).rev() {
            let (s, e) = (usize::from(d.l_colptr[j]), usize::from(d.l_colptr[j + 1]));
            let mut acc = bp[j];
            for (&i, &v) in d.l_rowind[s..e].iter().zip(&l_val[s..e]) {
                acc -= v * bp[usize::from(i)];
            }
            bp[j] = acc;
        }
        for (b, &p) in bp.iter().zip(d.perm) {
            self.sol[usize::from(p)] = *b;
        }
    }

    /// One ADMM iteration (Algorithm 1, steps 3–7).
    pub(super) fn iterate(&mut self) {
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
    pub(super) fn converged(&mut self) -> bool {
        let xs = self.x;
        let ys = self.y;
        Self::a_mul(self.data, &xs, &mut self.ax);
        Self::at_mul(self.data, &ys, &mut self.aty);
        self.converged_test()
    }

    /// [`Self::converged`] with `ax` = Ā x and `aty` = Āᵀ y already computed (out of line:
    /// polishing calls it rarely, and inlined there it deepens the stack).
    #[inline(never)]
    pub(super) fn converged_products(&mut self) -> bool {
        self.converged_test()
    }

    /// The test itself, inlined into the iteration's checks (out of line it cost the
    /// unpolished slalom solve ≈7,000 instructions on the M4).
    #[inline(always)]
    fn converged_test(&mut self) -> bool {
        let d = self.data;
        let s = &d.settings;
        let xs = self.x;
        Self::p_mul(d, &xs, &mut self.px);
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
    pub(super) fn primal_infeasible(&mut self) -> bool {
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
    pub(super) fn dual_infeasible(&mut self) -> bool {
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

    pub(super) fn iterates_finite(&self) -> bool {
        self.x
            .iter()
            .chain(self.z.iter())
            .chain(self.y.iter())
            .all(|v| v.is_finite())
    }
}
