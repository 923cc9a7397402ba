//! The dense OSQP-type solver behind [`super::host::HostProblem::solve`].

extern crate std;

use super::host::{Group, HostError, HostProblem, HostSettings, HostSolution};
use std::vec;
use std::vec::Vec;

/// Relative size below which an eliminated row counts as zero (rows are normalised to
/// unit ∞-norm first; the Bernstein rows are O(1)…O(10³), so 1e-9 is far above the f64
/// rounding of the elimination and far below any independent row).
const RANK_TOL: f64 = 1e-9;
/// A dependent equality whose reduced right-hand side exceeds this (relative to its own
/// scale) contradicts the rows before it.
const CONSISTENCY_TOL: f64 = 1e-7;
/// Primal feasibility a polished point must reach, in the rows' units relative to
/// 1 + |bound|.
const POLISH_FEAS_TOL: f64 = 1e-7;

/// Forward elimination basis: rows normalised to a unit pivot, in insertion order.
struct Echelon {
    n: usize,
    rows: Vec<(usize, Vec<f64>, f64)>,
}

enum Insert {
    Independent,
    Dependent { residual_rhs: f64 },
}

impl Echelon {
    fn new(n: usize) -> Self {
        Self {
            n,
            rows: Vec::new(),
        }
    }

    /// Reduces `row` (with right-hand side `rhs`) against the basis and keeps it when
    /// independent.
    fn insert(&mut self, mut row: Vec<f64>, mut rhs: f64) -> Insert {
        let s = row.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if s == 0.0 {
            return Insert::Dependent { residual_rhs: rhs };
        }
        for v in row.iter_mut() {
            *v /= s;
        }
        rhs /= s;
        for (pc, b, br) in &self.rows {
            let f = row[*pc];
            if f != 0.0 {
                for (v, bv) in row.iter_mut().zip(b.iter()) {
                    *v -= f * bv;
                }
                rhs -= f * br;
            }
        }
        let (pc, mx) = row.iter().enumerate().fold((0, 0.0f64), |(k, m), (j, v)| {
            if v.abs() > m {
                (j, v.abs())
            } else {
                (k, m)
            }
        });
        if mx <= RANK_TOL {
            return Insert::Dependent { residual_rhs: rhs };
        }
        let p = row[pc];
        for v in row.iter_mut() {
            *v /= p;
        }
        self.rows.push((pc, row, rhs / p));
        Insert::Independent
    }

    fn rank(&self) -> usize {
        self.rows.len()
    }

    fn full(&self) -> bool {
        self.rows.len() == self.n
    }
}

/// Dense Cholesky factor (lower, row-major) of an SPD matrix; None if not SPD.
fn cholesky(a: &[f64], n: usize) -> Option<Vec<f64>> {
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            if i == j {
                if s.is_nan() || s <= 0.0 {
                    return None;
                }
                l[i * n + i] = s.sqrt();
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
    }
    Some(l)
}

fn chol_solve(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * n + k] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

/// Solves the square system `a x = b` by LU with partial pivoting; None if singular.
fn lu_solve(mut a: Vec<f64>, n: usize, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for k in 0..n {
        let (p, mx) = (k..n).fold((k, 0.0f64), |(pi, m), i| {
            let v = a[i * n + k].abs();
            if v > m {
                (i, v)
            } else {
                (pi, m)
            }
        });
        if mx <= 1e-14 * scale {
            return None;
        }
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
            b.swap(k, p);
        }
        let d = a[k * n + k];
        for i in k + 1..n {
            let f = a[i * n + k] / d;
            if f != 0.0 {
                for j in k..n {
                    a[i * n + j] -= f * a[k * n + j];
                }
                b[i] -= f * b[k];
            }
        }
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for j in i + 1..n {
            s -= a[i * n + j] * b[j];
        }
        b[i] = s / a[i * n + i];
    }
    Some(b)
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Scaled problem data.
struct Scaled {
    n: usize,
    m: usize,
    p: Vec<f64>,
    a: Vec<f64>,
    l: Vec<f64>,
    u: Vec<f64>,
    d: Vec<f64>,
    e: Vec<f64>,
    c: f64,
    eq: Vec<bool>,
}

fn clamp_scale(v: f64) -> f64 {
    if v < 1e-4 {
        1.0
    } else {
        (1.0 / v.sqrt()).clamp(1e-4, 1e4)
    }
}

fn scale(prob: &HostProblem, passes: usize) -> Scaled {
    let n = prob.unknowns();
    let m = prob.rows().len();
    let mut p = prob.dense_p();
    let mut a = prob.dense_a();
    let mut d = vec![1.0; n];
    let mut e = vec![1.0; m];
    for _ in 0..passes {
        let mut cn = vec![0.0f64; n];
        let mut rn = vec![0.0f64; m];
        for i in 0..n {
            for j in 0..n {
                cn[j] = cn[j].max(p[i * n + j].abs());
            }
        }
        for r in 0..m {
            for j in 0..n {
                let v = a[r * n + j].abs();
                cn[j] = cn[j].max(v);
                rn[r] = rn[r].max(v);
            }
        }
        let dd: Vec<f64> = cn.iter().map(|&v| clamp_scale(v)).collect();
        let de: Vec<f64> = rn.iter().map(|&v| clamp_scale(v)).collect();
        for i in 0..n {
            for j in 0..n {
                p[i * n + j] *= dd[i] * dd[j];
            }
        }
        for r in 0..m {
            for j in 0..n {
                a[r * n + j] *= de[r] * dd[j];
            }
        }
        for j in 0..n {
            d[j] *= dd[j];
        }
        for r in 0..m {
            e[r] *= de[r];
        }
    }
    let mean = (0..n)
        .map(|j| (0..n).fold(0.0f64, |mx, i| mx.max(p[i * n + j].abs())))
        .sum::<f64>()
        / n as f64;
    let c = clamp_scale(mean).powi(2);
    for v in p.iter_mut() {
        *v *= c;
    }
    let rows = prob.rows();
    Scaled {
        n,
        m,
        l: (0..m).map(|r| rows[r].lower * e[r]).collect(),
        u: (0..m).map(|r| rows[r].upper * e[r]).collect(),
        eq: rows.iter().map(|r| r.is_equality()).collect(),
        p,
        a,
        d,
        e,
        c,
    }
}

impl Scaled {
    fn a_mul(&self, x: &[f64]) -> Vec<f64> {
        (0..self.m)
            .map(|r| {
                let row = &self.a[r * self.n..(r + 1) * self.n];
                row.iter().zip(x).map(|(a, b)| a * b).sum()
            })
            .collect()
    }

    fn at_mul(&self, y: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.n];
        for (r, &yr) in y.iter().enumerate() {
            if yr != 0.0 {
                let row = &self.a[r * self.n..(r + 1) * self.n];
                for (o, a) in out.iter_mut().zip(row) {
                    *o += a * yr;
                }
            }
        }
        out
    }

    fn p_mul(&self, x: &[f64]) -> Vec<f64> {
        (0..self.n)
            .map(|i| {
                let row = &self.p[i * self.n..(i + 1) * self.n];
                row.iter().zip(x).map(|(a, b)| a * b).sum()
            })
            .collect()
    }

    fn factor(&self, rho: &[f64], sigma: f64) -> Option<Vec<f64>> {
        let n = self.n;
        let mut k = self.p.clone();
        for i in 0..n {
            k[i * n + i] += sigma;
        }
        for r in 0..self.m {
            let row = &self.a[r * n..(r + 1) * n];
            let nz: Vec<(usize, f64)> = row
                .iter()
                .enumerate()
                .filter(|(_, v)| **v != 0.0)
                .map(|(j, v)| (j, *v))
                .collect();
            for &(i, vi) in &nz {
                for &(j, vj) in &nz {
                    k[i * n + j] += rho[r] * vi * vj;
                }
            }
        }
        cholesky(&k, n)
    }

    /// Equality QP on the active set: `act[r]` = Some(bound) for active rows (scaled).
    /// Returns (x̄, ȳ) or None when the active rows are inconsistent or the system is
    /// singular.
    fn polish(&self, act: &[Option<f64>]) -> Option<(Vec<f64>, Vec<f64>)> {
        let n = self.n;
        let mut ech = Echelon::new(n);
        let mut keep = Vec::new();
        for (r, b) in act.iter().enumerate() {
            if let Some(b) = *b {
                let row = self.a[r * n..(r + 1) * n].to_vec();
                match ech.insert(row, b) {
                    Insert::Independent => keep.push(r),
                    Insert::Dependent { residual_rhs } => {
                        if residual_rhs.abs() > CONSISTENCY_TOL * (1.0 + b.abs()) {
                            return None;
                        }
                    }
                }
            }
        }
        let k = keep.len();
        let nk = n + k;
        let mut kkt = vec![0.0; nk * nk];
        for i in 0..n {
            kkt[i * nk..i * nk + n].copy_from_slice(&self.p[i * n..(i + 1) * n]);
        }
        let mut rhs = vec![0.0; nk];
        for (s, &r) in keep.iter().enumerate() {
            for j in 0..n {
                let v = self.a[r * n + j];
                kkt[(n + s) * nk + j] = v;
                kkt[j * nk + n + s] = v;
            }
            rhs[n + s] = act[r].unwrap_or(0.0);
        }
        let sol = lu_solve(kkt, nk, rhs)?;
        let mut y = vec![0.0; self.m];
        for (s, &r) in keep.iter().enumerate() {
            y[r] = sol[n + s];
        }
        Some((sol[..n].to_vec(), y))
    }
}

/// Exact checks of the equality rows before any iteration.
fn check_equalities(prob: &HostProblem) -> Result<(), HostError> {
    let n = prob.unknowns();
    let mut ech = Echelon::new(n);
    for r in prob.rows().iter().filter(|r| r.is_equality()) {
        let mut row = vec![0.0; n];
        for &(j, c) in &r.coef {
            row[j] += c;
        }
        let scale = inf_norm(&row);
        if let Insert::Dependent { residual_rhs } = ech.insert(row, r.lower) {
            let rel = if scale > 0.0 {
                r.lower.abs() / scale
            } else {
                r.lower.abs()
            };
            if residual_rhs.abs() > CONSISTENCY_TOL * (1.0 + rel) {
                return Err(HostError::Inconsistent { group: r.group });
            }
        }
    }
    // The snap Hessian must be definite on the equality set: rank [A_eq; P] = n.
    let p = prob.dense_p();
    for i in 0..n {
        if ech.full() {
            break;
        }
        let _ = ech.insert(p[i * n..(i + 1) * n].to_vec(), 0.0);
    }
    if ech.rank() < n {
        return Err(HostError::Underdetermined);
    }
    Ok(())
}

fn finish(
    prob: &HostProblem,
    sc: &Scaled,
    xs: &[f64],
    iterations: usize,
    polished: bool,
) -> HostSolution {
    let x: Vec<f64> = xs.iter().zip(&sc.d).map(|(v, d)| v * d).collect();
    let (max_violation, worst) = prob.max_violation(&x);
    HostSolution {
        cost: prob.cost(&x),
        durations: prob.durations().to_vec(),
        x,
        iterations,
        max_violation,
        worst,
        polished,
    }
}

/// True when the polished point is feasible and its multipliers have the signs of
/// their active bounds.
fn polish_ok(prob: &HostProblem, sc: &Scaled, xs: &[f64], ys: &[f64], side: &[i8]) -> bool {
    let x: Vec<f64> = xs.iter().zip(&sc.d).map(|(v, d)| v * d).collect();
    for r in prob.rows() {
        let bound = if r.lower.is_finite() {
            r.lower.abs()
        } else {
            0.0
        }
        .max(if r.upper.is_finite() {
            r.upper.abs()
        } else {
            0.0
        });
        if r.violation(r.dot(&x)) > POLISH_FEAS_TOL * (1.0 + bound) {
            return false;
        }
    }
    let ymax = inf_norm(ys).max(1e-300);
    side.iter().zip(ys).all(|(&s, &y)| match s {
        -1 => y <= 1e-9 * ymax,
        1 => y >= -1e-9 * ymax,
        _ => true,
    })
}

pub(super) fn solve(prob: &HostProblem, s: &HostSettings) -> Result<HostSolution, HostError> {
    check_equalities(prob)?;
    let sc = scale(prob, s.scaling);
    let (n, m) = (sc.n, sc.m);
    // The equality QP first: optimal as it stands when it violates no inequality.
    let act: Vec<Option<f64>> = (0..m).map(|r| sc.eq[r].then_some(sc.l[r])).collect();
    if let Some((xs, ys)) = sc.polish(&act) {
        let side = vec![0i8; m];
        if polish_ok(prob, &sc, &xs, &ys, &side) {
            return Ok(finish(prob, &sc, &xs, 0, true));
        }
    }
    let rho_of = |rho: f64, r: usize| {
        if sc.eq[r] {
            1e3 * rho
        } else if sc.l[r] <= -1e19 && sc.u[r] >= 1e19 {
            1e-6
        } else {
            rho
        }
    };
    let mut rho = s.rho;
    let mut rv: Vec<f64> = (0..m).map(|r| rho_of(rho, r)).collect();
    let mut chol = sc.factor(&rv, s.sigma).ok_or(HostError::Underdetermined)?;
    let mut x = vec![0.0; n];
    let mut z = vec![0.0; m];
    let mut y = vec![0.0; m];
    let mut eps = s.eps;
    let alpha = s.alpha;
    let mut last_polish: Option<Vec<i8>> = None;
    // y at the previous check: the certificate uses the change over a check interval,
    // a steadier direction than one step's (the relaxation makes single steps oscillate).
    let mut y_check = vec![0.0; m];
    for k in 1..=s.max_iter {
        let w: Vec<f64> = (0..m).map(|r| rv[r] * z[r] - y[r]).collect();
        let mut xt = sc.at_mul(&w);
        for (v, xi) in xt.iter_mut().zip(&x) {
            *v += s.sigma * xi;
        }
        chol_solve(&chol, n, &mut xt);
        let zt = sc.a_mul(&xt);
        for j in 0..n {
            x[j] = alpha * xt[j] + (1.0 - alpha) * x[j];
        }
        for r in 0..m {
            let zr = alpha * zt[r] + (1.0 - alpha) * z[r];
            let zn = (zr + y[r] / rv[r]).clamp(sc.l[r], sc.u[r]);
            y[r] += rv[r] * (zr - zn);
            z[r] = zn;
        }
        if k % 5 != 0 {
            continue;
        }
        // Primal infeasibility certificate (unscaled δy = E δȳ up to the cost scale).
        let dy: Vec<f64> = y.iter().zip(&y_check).map(|(a, b)| a - b).collect();
        y_check.clone_from(&y);
        let dyu: Vec<f64> = dy.iter().zip(&sc.e).map(|(v, e)| v * e).collect();
        let ndy = inf_norm(&dyu);
        if ndy > 1e-30 {
            let atdy = sc.at_mul(&dy);
            let lhs = atdy
                .iter()
                .zip(&sc.d)
                .fold(0.0f64, |mx, (v, d)| mx.max((v / d).abs()));
            let mut sup = 0.0;
            for (r, &v) in dyu.iter().enumerate() {
                let row = &prob.rows()[r];
                if v > 0.0 {
                    sup += v * row.upper;
                } else if v < 0.0 {
                    sup += v * row.lower;
                }
            }
            if lhs <= s.eps_pinf * ndy && sup < -s.eps_pinf * ndy {
                return Err(HostError::Infeasible {
                    groups: certificate_groups(prob, &dyu),
                });
            }
        }
        let ax = sc.a_mul(&x);
        let px = sc.p_mul(&x);
        let aty = sc.at_mul(&y);
        let unsc = |v: &[f64], f: &[f64], div: bool| -> f64 {
            v.iter().zip(f).fold(0.0f64, |mx, (a, b)| {
                mx.max(if div { (a / b).abs() } else { (a * b).abs() })
            })
        };
        let einv: Vec<f64> = sc.e.clone();
        let rp_vec: Vec<f64> = ax.iter().zip(&z).map(|(a, b)| a - b).collect();
        let rp = unsc(&rp_vec, &einv, true);
        let rd_vec: Vec<f64> = px.iter().zip(&aty).map(|(a, b)| a + b).collect();
        let rd = unsc(&rd_vec, &sc.d, true) / sc.c;
        let ep = eps + eps * unsc(&ax, &einv, true).max(unsc(&z, &einv, true));
        let ed = eps + eps * (unsc(&px, &sc.d, true).max(unsc(&aty, &sc.d, true)) / sc.c);
        let converged = rp <= ep && rd <= ed;
        // Polish on convergence, and every 25 iterations on a new active-set guess: the
        // exact equality QP usually lands on the optimum long before the residuals do.
        if converged || k % 25 == 0 {
            let mut side = vec![0i8; m];
            let act: Vec<Option<f64>> = (0..m)
                .map(|r| {
                    if sc.eq[r] {
                        Some(sc.l[r])
                    } else if z[r] - sc.l[r] < -y[r] {
                        side[r] = -1;
                        Some(sc.l[r])
                    } else if sc.u[r] - z[r] < y[r] {
                        side[r] = 1;
                        Some(sc.u[r])
                    } else {
                        None
                    }
                })
                .collect();
            if last_polish.as_ref() != Some(&side) {
                if let Some((xs, ys)) = sc.polish(&act) {
                    if polish_ok(prob, &sc, &xs, &ys, &side) {
                        return Ok(finish(prob, &sc, &xs, k, true));
                    }
                }
                last_polish = Some(side);
            }
        }
        if converged {
            if eps <= 1e-10 {
                return Ok(finish(prob, &sc, &x, k, false));
            }
            eps *= 0.1;
        }
        if k % 25 == 0 {
            // Adaptive ρ (OSQP §5.2) on the scaled residuals.
            let nrm = |v: &[f64]| inf_norm(v).max(1e-30);
            let num = nrm(&rp_vec) / nrm(&ax).max(nrm(&z));
            let den = nrm(&rd_vec) / nrm(&px).max(nrm(&aty));
            let mut new = (rho * (num / den.max(1e-30)).sqrt()).clamp(1e-6, 1e6);
            // Stalled: a large ρ resolves the infeasibility certificate in few
            // iterations (δy converges like 1/ρ), and a feasible problem re-adapts.
            if k % 200 == 0 {
                new = (rho * 10.0).min(100.0).max(new);
            }
            if new > 5.0 * rho || new < 0.2 * rho {
                rho = new;
                rv = (0..m).map(|r| rho_of(rho, r)).collect();
                chol = sc.factor(&rv, s.sigma).ok_or(HostError::Underdetermined)?;
            }
        }
    }
    Err(HostError::NotConverged {
        iterations: s.max_iter,
    })
}

/// Up to three groups carrying the certificate (|δy| ≥ 10⁻³ of its largest entry),
/// inequality groups first, each class by decreasing |δy|.
fn certificate_groups(prob: &HostProblem, dyu: &[f64]) -> Vec<Group> {
    let mx = inf_norm(dyu);
    let mut order: Vec<usize> = (0..dyu.len())
        .filter(|&r| dyu[r].abs() >= 1e-3 * mx)
        .collect();
    order.sort_by(|&a, &b| dyu[b].abs().total_cmp(&dyu[a].abs()));
    // Bounds and boxes first (what a user relaxes), then prescribed values, then the
    // continuity rows that only transmit the conflict.
    let rank = |g: &Group| match g {
        Group::Continuity { .. } => 2,
        Group::Fixed { .. } | Group::GatePlane { .. } | Group::ThrustDirection { .. } => 1,
        _ => 0,
    };
    let mut out: Vec<Group> = Vec::new();
    for pass in 0..3 {
        for &r in &order {
            let g = prob.rows()[r].group;
            if rank(&g) == pass && !out.contains(&g) && out.len() < 3 {
                out.push(g);
            }
        }
    }
    out
}
