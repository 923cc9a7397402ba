//! Run-time minimum-snap planning on the host (feature `std`): any number of pieces,
//! any constraint structure, no generation step.
//!
//! The three axes are solved as one QP (`3 × 8 × pieces` Bernstein control points,
//! axis-major), because a gate's thrust direction couples them: (a + g e₃) ∥ z_b is the
//! pair of linear equalities t₁·(a + g e₃) = t₂·(a + g e₃) = 0 for t₁, t₂ ⊥ z_b
//! ([`HostProblem::thrust_direction`]). Rows are general sparse rows `l ≤ a·x ≤ u`, each
//! tagged with the [`Group`] that errors name.
//!
//! Solver: the OSQP algorithm (Stellato et al. 2020, Algorithm 1) over heap-backed dense
//! data — the same method as the embedded [`super::admm`], with what the embedded
//! variant fixes at generation done here at run time: Ruiz equilibration (§5.1), adaptive
//! ρ with refactorisation (§5.2), the δy primal-infeasibility certificate (§3.4) and
//! polishing (§4: one equality QP on the guessed active set, accepted only when it is
//! feasible and its multipliers have the right signs), so the returned cost is that of
//! an exact KKT point, not of an ADMM iterate. Chosen over a solver crate so the host and
//! the embedded solver share one algorithm and one set of residual definitions;
//! Clarabel stays the independent reference of the tests.
//!
//! Before iterating, the equality rows are checked exactly (Gaussian elimination with
//! partial pivoting): a row that contradicts earlier ones is reported by group
//! ([`HostError::Inconsistent`]), a repeated one is dropped, and a cost that leaves
//! directions free on the equality set is [`HostError::Underdetermined`].
//!
//! Limits: dense linear algebra (n³ per factorisation; 31 pieces are n = 744, a few ms
//! in release); corridors and bounds hold at their samples only; yaw is not planned.

extern crate std;

use super::basis::{derivative_row, snap_hessian_unit, to_monomial, NCOEF};
use crate::poly4d::{Piece, Trajectory, TrajectoryError};
use core::fmt;
use std::string::String;
use std::vec;
use std::vec::Vec;

/// Bounds at or beyond this magnitude are infinite.
pub const HOST_INFTY: f64 = 1e20;

/// The constraint group a row belongs to (what errors and reports name).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    /// Continuity of derivative `order` at interior `knot`.
    Continuity {
        /// Knot (1 … pieces−1).
        knot: usize,
        /// Derivative order.
        order: usize,
    },
    /// A prescribed derivative at a waypoint.
    Fixed {
        /// Waypoint (knot) index.
        knot: usize,
        /// Derivative order (0 position, 1 velocity, …).
        order: usize,
    },
    /// The corridor box of a segment (piece).
    Corridor {
        /// Piece.
        piece: usize,
    },
    /// The velocity bound of a segment.
    Velocity {
        /// Piece.
        piece: usize,
    },
    /// The acceleration bound of a segment.
    Acceleration {
        /// Piece.
        piece: usize,
    },
    /// A gate's plane (the position crosses it at the knot).
    GatePlane {
        /// Knot.
        knot: usize,
    },
    /// A gate's opening (position within the gate's size, in its plane).
    GateOpening {
        /// Knot.
        knot: usize,
    },
    /// A gate's required thrust direction (two equalities).
    ThrustDirection {
        /// Knot.
        knot: usize,
    },
    /// The thrust along the gate's body z is non-negative.
    ThrustPositive {
        /// Knot.
        knot: usize,
    },
    /// The collective thrust bound of a segment.
    Thrust {
        /// Piece.
        piece: usize,
    },
}

impl fmt::Display for Group {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const ORD: [&str; 8] = [
            "position",
            "velocity",
            "acceleration",
            "jerk",
            "snap",
            "crackle",
            "pop",
            "7th derivative",
        ];
        let o = |k: usize| ORD[k.min(7)];
        match *self {
            Group::Continuity { knot, order } => {
                write!(f, "continuity of {} at waypoint {knot}", o(order))
            }
            Group::Fixed { knot, order } => write!(f, "fixed {} at waypoint {knot}", o(order)),
            Group::Corridor { piece } => write!(f, "corridor box of segment {piece}"),
            Group::Velocity { piece } => write!(f, "velocity bound of segment {piece}"),
            Group::Acceleration { piece } => write!(f, "acceleration bound of segment {piece}"),
            Group::GatePlane { knot } => write!(f, "gate plane at waypoint {knot}"),
            Group::GateOpening { knot } => write!(f, "gate opening at waypoint {knot}"),
            Group::ThrustDirection { knot } => {
                write!(f, "gate thrust direction at waypoint {knot}")
            }
            Group::ThrustPositive { knot } => {
                write!(f, "positive thrust through the gate at waypoint {knot}")
            }
            Group::Thrust { piece } => write!(f, "thrust bound of segment {piece}"),
        }
    }
}

/// One constraint row `lower ≤ Σ c·x[j] ≤ upper` over the stacked variables.
#[derive(Clone, Debug, PartialEq)]
pub struct HostRow {
    /// Group of the row.
    pub group: Group,
    /// Sparse coefficients `(variable, value)`.
    pub coef: Vec<(usize, f64)>,
    /// Lower bound (≤ −[`HOST_INFTY`] for none).
    pub lower: f64,
    /// Upper bound (≥ [`HOST_INFTY`] for none).
    pub upper: f64,
}

impl HostRow {
    /// Row value at `x`.
    pub fn dot(&self, x: &[f64]) -> f64 {
        self.coef.iter().map(|&(j, c)| c * x[j]).sum()
    }

    /// True for an equality row.
    pub fn is_equality(&self) -> bool {
        self.lower == self.upper
    }

    /// How far `v` lies outside [lower, upper] (0 inside).
    pub fn violation(&self, v: f64) -> f64 {
        (self.lower - v).max(v - self.upper).max(0.0)
    }
}

/// Errors of the host planner: bad input, a contradiction, or no convergence.
#[derive(Clone, Debug, PartialEq)]
pub enum HostError {
    /// Input that is not a problem (bad durations, indices, non-finite numbers).
    Input(String),
    /// An equality contradicts the equalities before it.
    Inconsistent {
        /// The group of the contradicting row.
        group: Group,
    },
    /// The cost leaves directions free on the equality set (fix more derivatives).
    Underdetermined,
    /// Certified primal infeasible; the groups carrying the certificate, largest first.
    Infeasible {
        /// Groups of the certificate's support.
        groups: Vec<Group>,
    },
    /// Neither solved nor certified within the iteration limit.
    NotConverged {
        /// Iterations run.
        iterations: usize,
    },
}

impl fmt::Display for HostError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            HostError::Input(s) => write!(f, "{s}"),
            HostError::Inconsistent { group } => {
                write!(f, "contradictory constraints: the {group} contradicts the constraints before it")
            }
            HostError::Underdetermined => write!(
                f,
                "underdetermined: the snap cost leaves the trajectory free on the constraints (fix more end derivatives)"
            ),
            HostError::Infeasible { groups } => {
                write!(f, "infeasible: no trajectory satisfies the ")?;
                for (i, g) in groups.iter().enumerate() {
                    if i > 0 {
                        write!(f, "{}", if i + 1 == groups.len() { " and the " } else { ", the " })?;
                    }
                    write!(f, "{g}")?;
                }
                write!(f, " together")
            }
            HostError::NotConverged { iterations } => {
                write!(f, "the solver did not converge in {iterations} iterations")
            }
        }
    }
}

/// Solver settings (OSQP names and defaults where they exist).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HostSettings {
    /// Initial ρ.
    pub rho: f64,
    /// σ (proximal term).
    pub sigma: f64,
    /// Relaxation α.
    pub alpha: f64,
    /// Absolute and relative residual tolerance of the ADMM phase (polishing then
    /// makes the answer exact).
    pub eps: f64,
    /// Primal infeasibility tolerance.
    pub eps_pinf: f64,
    /// Iteration limit.
    pub max_iter: usize,
    /// Ruiz equilibration passes.
    pub scaling: usize,
}

impl Default for HostSettings {
    fn default() -> Self {
        Self {
            rho: 0.1,
            sigma: 1e-6,
            alpha: 1.6,
            eps: 1e-6,
            eps_pinf: 1e-5,
            max_iter: 20_000,
            scaling: 25,
        }
    }
}

/// A solved plan.
#[derive(Clone, Debug, PartialEq)]
pub struct HostSolution {
    /// Stacked control points: `x[axis·8·pieces + 8·piece + i]` (m).
    pub x: Vec<f64>,
    /// Piece durations (s).
    pub durations: Vec<f64>,
    /// ∫‖snap‖² dt summed over the axes.
    pub cost: f64,
    /// ADMM iterations (0 when the equality solve was already optimal).
    pub iterations: usize,
    /// Largest constraint violation over all rows, in each row's units.
    pub max_violation: f64,
    /// The group of the row with the largest violation (None without rows).
    pub worst: Option<Group>,
    /// True when the answer is the polished (exact KKT) point.
    pub polished: bool,
}

impl HostSolution {
    /// The trajectory as `poly4d` pieces (yaw 0).
    pub fn to_trajectory<const MAXP: usize>(
        &self,
    ) -> Result<Trajectory<f64, MAXP>, TrajectoryError> {
        let np = self.durations.len();
        let nv = NCOEF * np;
        let mut t = Trajectory::new();
        for (p, &d) in self.durations.iter().enumerate() {
            let mut m = [[0.0; NCOEF]; 4];
            for (a, ma) in m.iter_mut().take(3).enumerate() {
                let mut b = [0.0; NCOEF];
                b.copy_from_slice(&self.x[a * nv + p * NCOEF..a * nv + (p + 1) * NCOEF]);
                *ma = to_monomial(&b, d);
            }
            t.push(Piece::new(m, d))?;
        }
        Ok(t)
    }
}

/// A minimum-snap problem of run-time size.
#[derive(Clone, Debug, PartialEq)]
pub struct HostProblem {
    durations: Vec<f64>,
    rows: Vec<HostRow>,
}

fn input(s: String) -> HostError {
    HostError::Input(s)
}

impl HostProblem {
    /// A problem over pieces of the given durations (s), no constraints yet.
    pub fn new(durations: &[f64]) -> Result<Self, HostError> {
        if durations.is_empty() {
            return Err(input("a plan needs at least one piece".into()));
        }
        for (i, &d) in durations.iter().enumerate() {
            if !(d.is_finite() && d > 0.0) {
                return Err(input(std::format!(
                    "duration of segment {i} must be finite and > 0, got {d}"
                )));
            }
        }
        Ok(Self {
            durations: durations.to_vec(),
            rows: Vec::new(),
        })
    }

    /// Number of pieces.
    pub fn pieces(&self) -> usize {
        self.durations.len()
    }

    /// Piece durations (s).
    pub fn durations(&self) -> &[f64] {
        &self.durations
    }

    /// Decision variables (3 × 8 × pieces).
    pub fn unknowns(&self) -> usize {
        3 * NCOEF * self.pieces()
    }

    /// The rows in order.
    pub fn rows(&self) -> &[HostRow] {
        &self.rows
    }

    /// Index of control point `i` of `piece` on `axis`.
    pub fn index(&self, axis: usize, piece: usize, i: usize) -> usize {
        axis * NCOEF * self.pieces() + piece * NCOEF + i
    }

    /// Adds a raw row (checked for finite coefficients and a non-empty interval).
    pub fn push(&mut self, row: HostRow) -> Result<(), HostError> {
        let n = self.unknowns();
        if row.coef.iter().any(|&(j, c)| j >= n || !c.is_finite())
            || row.lower.is_nan()
            || row.upper.is_nan()
            || (row.is_equality() && !row.lower.is_finite())
        {
            return Err(input(std::format!(
                "the {} has a non-finite number or an index out of range",
                row.group
            )));
        }
        if row.lower > row.upper {
            return Err(input(std::format!(
                "the {} has lower bound {} above upper bound {}",
                row.group,
                row.lower,
                row.upper
            )));
        }
        self.rows.push(row);
        Ok(())
    }

    /// Time-derivative row (order `order`, time τ of `piece`) on one axis' 8 points.
    fn time_row(&self, piece: usize, tau: f64, order: usize) -> [f64; NCOEF] {
        let mut w = derivative_row::<f64>(tau, order);
        let s = self.durations[piece].powi(-(order as i32));
        for v in w.iter_mut() {
            *v *= s;
        }
        w
    }

    /// Piece and τ of a knot (0 = start, pieces = end).
    fn knot_at(&self, knot: usize) -> Result<(usize, f64), HostError> {
        let n = self.pieces();
        if knot > n {
            return Err(input(std::format!(
                "waypoint {knot} is past the last one ({n})"
            )));
        }
        Ok(if knot < n { (knot, 0.0) } else { (n - 1, 1.0) })
    }

    /// Row of `dir · d^order p / dt^order` at a knot.
    fn knot_row(
        &self,
        knot: usize,
        order: usize,
        dir: [f64; 3],
    ) -> Result<Vec<(usize, f64)>, HostError> {
        let (p, tau) = self.knot_at(knot)?;
        let w = self.time_row(p, tau, order);
        let mut coef = Vec::new();
        for (a, &d) in dir.iter().enumerate() {
            if d != 0.0 {
                for (i, &wi) in w.iter().enumerate() {
                    coef.push((self.index(a, p, i), d * wi));
                }
            }
        }
        Ok(coef)
    }

    /// Continuity of derivatives 0…`max_order` (≤ 6) at every interior knot.
    pub fn add_continuity(&mut self, max_order: usize) -> Result<(), HostError> {
        if max_order > 6 {
            return Err(input(std::format!(
                "continuity {max_order} is above 6, the most a degree-7 piece carries"
            )));
        }
        for knot in 1..self.pieces() {
            for order in 0..=max_order {
                let a = self.time_row(knot - 1, 1.0, order);
                let b = self.time_row(knot, 0.0, order);
                for axis in 0..3 {
                    let mut coef = Vec::with_capacity(2 * NCOEF);
                    for i in 0..NCOEF {
                        coef.push((self.index(axis, knot - 1, i), a[i]));
                        coef.push((self.index(axis, knot, i), -b[i]));
                    }
                    self.push(HostRow {
                        group: Group::Continuity { knot, order },
                        coef,
                        lower: 0.0,
                        upper: 0.0,
                    })?;
                }
            }
        }
        Ok(())
    }

    /// The `order`-th derivative at `knot` equals `value` on the axes where it is `Some`.
    pub fn fix(
        &mut self,
        knot: usize,
        order: usize,
        value: [Option<f64>; 3],
    ) -> Result<(), HostError> {
        if order > 7 {
            return Err(input(std::format!("derivative order {order} is above 7")));
        }
        for (a, v) in value.iter().enumerate() {
            if let Some(v) = *v {
                let mut dir = [0.0; 3];
                dir[a] = 1.0;
                let coef = self.knot_row(knot, order, dir)?;
                self.push(HostRow {
                    group: Group::Fixed { knot, order },
                    coef,
                    lower: v,
                    upper: v,
                })?;
            }
        }
        Ok(())
    }

    /// The `order`-th derivative of `piece` at each normalised time τ ∈ [0, 1] of `taus`
    /// stays within [lo, hi] per axis (±∞ allowed). Sampled: between samples it may not.
    pub fn derivative_box(
        &mut self,
        group: Group,
        piece: usize,
        order: usize,
        taus: &[f64],
        lo: [f64; 3],
        hi: [f64; 3],
    ) -> Result<(), HostError> {
        if piece >= self.pieces() {
            return Err(input(std::format!("the {group} names a missing segment")));
        }
        for &tau in taus {
            if !(0.0..=1.0).contains(&tau) {
                return Err(input(std::format!(
                    "the {group} has sample time {tau} outside [0, 1]"
                )));
            }
            let w = self.time_row(piece, tau, order);
            for a in 0..3 {
                if lo[a] <= -HOST_INFTY && hi[a] >= HOST_INFTY {
                    continue;
                }
                let coef = (0..NCOEF)
                    .map(|i| (self.index(a, piece, i), w[i]))
                    .collect();
                self.push(HostRow {
                    group,
                    coef,
                    lower: lo[a],
                    upper: hi[a],
                })?;
            }
        }
        Ok(())
    }

    /// A gate at `knot`: centre `c`, frame `r` (columns: passage direction, width axis,
    /// height axis). With `size = Some([w, h])` the position lies on the gate plane within
    /// ±w/2, ±h/2 of the centre; with `None` it is the centre exactly.
    pub fn gate(
        &mut self,
        knot: usize,
        c: [f64; 3],
        r: [[f64; 3]; 3],
        size: Option<[f64; 2]>,
    ) -> Result<(), HostError> {
        let col = |k: usize| [r[0][k], r[1][k], r[2][k]];
        let dot = |u: [f64; 3]| u[0] * c[0] + u[1] * c[1] + u[2] * c[2];
        match size {
            None => self.fix(knot, 0, [Some(c[0]), Some(c[1]), Some(c[2])]),
            Some([w, h]) => {
                let n = col(0);
                let coef = self.knot_row(knot, 0, n)?;
                self.push(HostRow {
                    group: Group::GatePlane { knot },
                    coef,
                    lower: dot(n),
                    upper: dot(n),
                })?;
                for (k, half) in [(1, 0.5 * w), (2, 0.5 * h)] {
                    let u = col(k);
                    let coef = self.knot_row(knot, 0, u)?;
                    self.push(HostRow {
                        group: Group::GateOpening { knot },
                        coef,
                        lower: dot(u) - half,
                        upper: dot(u) + half,
                    })?;
                }
                Ok(())
            }
        }
    }

    /// The thrust direction at `knot` is `zb` (unit): (a + g e₃) ∥ zb as two equalities
    /// tᵢ·a = −g tᵢ·e₃ for tᵢ ⊥ zb, and zb·(a + g e₃) ≥ 0 (thrust cannot pull). The
    /// acceleration's magnitude stays free, so the constraint survives re-timing.
    pub fn thrust_direction(&mut self, knot: usize, zb: [f64; 3], g: f64) -> Result<(), HostError> {
        let nrm = (zb[0] * zb[0] + zb[1] * zb[1] + zb[2] * zb[2]).sqrt();
        if !(nrm.is_finite() && nrm > 0.0 && g.is_finite()) {
            return Err(input(std::format!(
                "the gate thrust direction at waypoint {knot} is not a finite non-zero vector"
            )));
        }
        let z = [zb[0] / nrm, zb[1] / nrm, zb[2] / nrm];
        // t1 = the unit vector ⊥ z from the axis z is least aligned with; t2 = z × t1.
        let k = (0..3)
            .min_by(|&i, &j| z[i].abs().total_cmp(&z[j].abs()))
            .unwrap_or(0);
        let mut e = [0.0; 3];
        e[k] = 1.0;
        let d = z[k];
        let mut t1 = [e[0] - d * z[0], e[1] - d * z[1], e[2] - d * z[2]];
        let n1 = (t1[0] * t1[0] + t1[1] * t1[1] + t1[2] * t1[2]).sqrt();
        for v in t1.iter_mut() {
            *v /= n1;
        }
        let t2 = [
            z[1] * t1[2] - z[2] * t1[1],
            z[2] * t1[0] - z[0] * t1[2],
            z[0] * t1[1] - z[1] * t1[0],
        ];
        for t in [t1, t2] {
            let coef = self.knot_row(knot, 2, t)?;
            self.push(HostRow {
                group: Group::ThrustDirection { knot },
                coef,
                lower: -g * t[2],
                upper: -g * t[2],
            })?;
        }
        let coef = self.knot_row(knot, 2, z)?;
        self.push(HostRow {
            group: Group::ThrustPositive { knot },
            coef,
            lower: -g * z[2],
            upper: f64::INFINITY,
        })
    }

    /// Collective thrust bound ‖a + g e₃‖ ≤ `tmax` \[m/s²\] at the samples `taus` of
    /// `piece`, as the 26 linear rows d·(a + g e₃) ≤ tmax for the unit vectors d of
    /// {−1, 0, 1}³ ∖ {0}: a polytope around the ball that reaches at most 1/cos 22.5°… ≈
    /// 1.13 × `tmax` between the directions, so the bound is approximate from outside
    /// (the feasibility check of the trajectory is what certifies it).
    pub fn thrust_bound(
        &mut self,
        piece: usize,
        taus: &[f64],
        tmax: f64,
        g: f64,
    ) -> Result<(), HostError> {
        if !(tmax.is_finite() && tmax > 0.0 && g.is_finite()) {
            return Err(input(std::format!(
                "the thrust bound of segment {piece} must be finite and > 0, got {tmax}"
            )));
        }
        if piece >= self.pieces() {
            return Err(input(std::format!(
                "the thrust bound names a missing segment {piece}"
            )));
        }
        for &tau in taus {
            if !(0.0..=1.0).contains(&tau) {
                return Err(input(std::format!(
                    "the thrust bound of segment {piece} has sample time {tau} outside [0, 1]"
                )));
            }
            let w = self.time_row(piece, tau, 2);
            for dx in -1i32..=1 {
                for dy in -1i32..=1 {
                    for dz in -1i32..=1 {
                        if dx == 0 && dy == 0 && dz == 0 {
                            continue;
                        }
                        let n = f64::from(dx * dx + dy * dy + dz * dz).sqrt();
                        let d = [f64::from(dx) / n, f64::from(dy) / n, f64::from(dz) / n];
                        let mut coef = Vec::with_capacity(3 * NCOEF);
                        for (a, &da) in d.iter().enumerate() {
                            if da != 0.0 {
                                for (i, &wi) in w.iter().enumerate() {
                                    coef.push((self.index(a, piece, i), da * wi));
                                }
                            }
                        }
                        self.push(HostRow {
                            group: Group::Thrust { piece },
                            coef,
                            lower: f64::NEG_INFINITY,
                            upper: tmax - g * d[2],
                        })?;
                    }
                }
            }
        }
        Ok(())
    }

    /// ½xᵀPx = ∫‖snap‖² dt summed over axes.
    pub fn cost(&self, x: &[f64]) -> f64 {
        let h = snap_hessian_unit::<f64>();
        let mut c = 0.0;
        for a in 0..3 {
            for p in 0..self.pieces() {
                let s = self.durations[p].powi(-7);
                let o = self.index(a, p, 0);
                for i in 0..NCOEF {
                    for j in 0..NCOEF {
                        c += x[o + i] * h[i][j] * s * x[o + j];
                    }
                }
            }
        }
        c
    }

    /// Dense P (n × n, row-major) with cost ½xᵀPx = [`Self::cost`].
    pub fn dense_p(&self) -> Vec<f64> {
        let n = self.unknowns();
        let h = snap_hessian_unit::<f64>();
        let mut out = vec![0.0; n * n];
        for a in 0..3 {
            for p in 0..self.pieces() {
                let s = 2.0 * self.durations[p].powi(-7);
                let o = self.index(a, p, 0);
                for i in 0..NCOEF {
                    for j in 0..NCOEF {
                        out[(o + i) * n + o + j] = s * h[i][j];
                    }
                }
            }
        }
        out
    }

    /// Dense A (rows × n, row-major).
    pub fn dense_a(&self) -> Vec<f64> {
        let n = self.unknowns();
        let mut out = vec![0.0; self.rows.len() * n];
        for (r, row) in self.rows.iter().enumerate() {
            for &(j, c) in &row.coef {
                out[r * n + j] += c;
            }
        }
        out
    }

    /// Largest violation over the rows at `x` and the group of that row.
    pub fn max_violation(&self, x: &[f64]) -> (f64, Option<Group>) {
        let mut worst = (0.0, None);
        for r in &self.rows {
            let v = r.violation(r.dot(x));
            if worst.1.is_none() || v > worst.0 {
                worst = (v, Some(r.group));
            }
        }
        worst
    }

    /// Solves the QP (see the module documentation).
    pub fn solve(&self, s: &HostSettings) -> Result<HostSolution, HostError> {
        super::host_solver::solve(self, s)
    }
}
