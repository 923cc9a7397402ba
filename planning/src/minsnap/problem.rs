//! Construction of the minimum-snap QP: cost, equality and inequality rows.
//!
//! The three axes x, y, z share one cost matrix and one constraint matrix (the boxes are
//! axis-aligned), so the QP is built once and solved per axis with different bounds —
//! this is what lets the generated solver reuse one KKT factorisation for all axes.
//! Row order is the order of the builder calls; the code generator
//! (`codegen/rfr_codegen/qp.py`) replays the same calls, and a test compares the matrices.
//!
//! Limits: yaw is not planned; boxes are axis-aligned; piece durations are fixed inputs
//! (see [`allocate_durations`]).

use super::basis::{derivative_row, snap_hessian_unit, NCOEF};
use linalg::{Real, Vector3};

/// Highest continuity order a degree-7 piece can carry through a knot.
pub const MAX_CONTINUITY: usize = 6;
/// Bound value standing for "no bound" (OSQP's `OSQP_INFTY`).
pub const INFTY: f64 = 1e30;

/// What a constraint row means; errors name the row by this.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RowKind {
    /// Equality of the `order`-th derivative across interior `knot`.
    Continuity {
        /// Knot index (1 … pieces−1).
        knot: usize,
        /// Derivative order.
        order: usize,
    },
    /// A prescribed `order`-th derivative at `knot` (0 = start, pieces = end).
    Fixed {
        /// Knot index.
        knot: usize,
        /// Derivative order (0 position, 1 velocity, 2 acceleration …).
        order: usize,
    },
    /// Corridor box on the position at a sample of a piece.
    Corridor {
        /// Piece index.
        piece: usize,
        /// Sample index within the piece.
        sample: usize,
    },
    /// Velocity bound at a sample.
    Velocity {
        /// Piece index.
        piece: usize,
        /// Sample index within the piece.
        sample: usize,
    },
    /// Acceleration bound at a sample.
    Acceleration {
        /// Piece index.
        piece: usize,
        /// Sample index within the piece.
        sample: usize,
    },
}

impl RowKind {
    /// True for equality rows (continuity and prescribed derivatives).
    pub fn is_equality(&self) -> bool {
        matches!(self, RowKind::Continuity { .. } | RowKind::Fixed { .. })
    }
}

/// Planner errors: bad input or an ill-posed constraint set, never a numeric accident.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlanError {
    /// No pieces, or more than the storage holds.
    PieceCount {
        /// Requested pieces.
        pieces: usize,
        /// Capacity (`NV / 8`).
        capacity: usize,
    },
    /// A duration is not finite and > 0.
    BadDuration {
        /// Piece index.
        piece: usize,
    },
    /// More rows than the storage `M` holds.
    TooManyRows {
        /// Capacity.
        capacity: usize,
    },
    /// A value (waypoint, bound) is NaN or infinite where a finite number is needed.
    NonFinite {
        /// The row it belongs to.
        row: RowKind,
    },
    /// A knot or piece index outside the trajectory.
    OutOfRange {
        /// The row it belongs to.
        row: RowKind,
    },
    /// A derivative order above what degree 7 supports (continuity ≤ 6, fixed ≤ 7).
    OrderTooHigh {
        /// The requested order.
        order: usize,
    },
    /// A box with lower > upper.
    EmptyBox {
        /// The row.
        row: RowKind,
    },
    /// More independent equalities requested than coefficients exist.
    OverConstrained {
        /// Equality rows.
        equalities: usize,
        /// Decision variables per axis.
        unknowns: usize,
    },
    /// An equality row is a combination of earlier ones but asks for a different value.
    Inconsistent {
        /// The offending row.
        row: RowKind,
        /// Axis (0 x, 1 y, 2 z) on which the values disagree.
        axis: usize,
    },
    /// An equality row repeats what earlier rows already fix (the KKT system is singular).
    Redundant {
        /// The offending row.
        row: RowKind,
    },
    /// Equalities are independent, but the cost leaves some coefficients free (e.g. a
    /// piece whose cubic part nothing pins down).
    Underdetermined,
    /// The equality-only solver was given inequality rows.
    HasInequalities,
    /// Internal storage (`K` of the KKT solver) too small.
    KktCapacity {
        /// Needed `K`.
        needed: usize,
    },
    /// The solution came out non-finite (overflow in the direct solve).
    NotSolved,
    /// The problem's rows do not match the generated structure.
    StructureMismatch,
    /// The ADMM solver of one axis did not return a solution.
    Solver {
        /// Axis (0 x, 1 y, 2 z).
        axis: usize,
        /// Its status.
        status: super::admm::Status,
    },
}

impl core::fmt::Display for PlanError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{self:?}")
    }
}

/// One constraint row (same for all axes): `lower ≤ a·b_piece (+ a2·b_piece2) ≤ upper`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row<T> {
    /// Meaning of the row.
    pub kind: RowKind,
    /// First piece touched.
    pub piece: usize,
    /// Coefficients on that piece's control points.
    pub coef: [T; NCOEF],
    /// Second piece and coefficients (continuity rows), if any.
    pub second: Option<(usize, [T; NCOEF])>,
    /// Lower bound per axis.
    pub lower: Vector3<T>,
    /// Upper bound per axis.
    pub upper: Vector3<T>,
}

impl<T: Real> Row<T> {
    fn empty() -> Self {
        Self {
            kind: RowKind::Continuity { knot: 0, order: 0 },
            piece: 0,
            coef: [T::ZERO; NCOEF],
            second: None,
            lower: Vector3::zeros(),
            upper: Vector3::zeros(),
        }
    }

    /// Row value for the stacked control points `x` of one axis (piece-major).
    pub fn dot(&self, x: &[T]) -> T {
        let mut s = T::ZERO;
        for i in 0..NCOEF {
            s += self.coef[i] * x.get(self.piece * NCOEF + i).copied().unwrap_or(T::ZERO);
        }
        if let Some((p, c)) = self.second {
            for i in 0..NCOEF {
                s += c[i] * x.get(p * NCOEF + i).copied().unwrap_or(T::ZERO);
            }
        }
        s
    }
}

/// A minimum-snap problem with `NV` decision variables per axis (8 per piece, so at most
/// `NV / 8` pieces) and at most `M` constraint rows. Fixed-size storage, no heap.
#[derive(Clone, Debug)]
pub struct Problem<T, const NV: usize, const M: usize> {
    pieces: usize,
    durations: [T; NV],
    rows: [Row<T>; M],
    n_rows: usize,
}

fn finite3<T: Real>(v: &Vector3<T>) -> bool {
    v.is_finite()
}

impl<T: Real, const NV: usize, const M: usize> Problem<T, NV, M> {
    const NV_MULTIPLE_OF_8: () = assert!(NV % NCOEF == 0 && NV > 0, "NV must be 8 × pieces");

    /// A problem over pieces of the given durations (s), no constraints yet.
    pub fn new(durations: &[T]) -> Result<Self, PlanError> {
        let () = Self::NV_MULTIPLE_OF_8;
        let cap = NV / NCOEF;
        if durations.is_empty() || durations.len() > cap {
            return Err(PlanError::PieceCount {
                pieces: durations.len(),
                capacity: cap,
            });
        }
        let mut d = [T::ONE; NV];
        for (i, &t) in durations.iter().enumerate() {
            if !(t.is_finite() && t > T::ZERO) {
                return Err(PlanError::BadDuration { piece: i });
            }
            d[i] = t;
        }
        Ok(Self {
            pieces: durations.len(),
            durations: d,
            rows: core::array::from_fn(|_| Row::empty()),
            n_rows: 0,
        })
    }

    /// Number of pieces.
    pub fn pieces(&self) -> usize {
        self.pieces
    }

    /// Decision variables per axis (8 × pieces).
    pub fn unknowns(&self) -> usize {
        self.pieces * NCOEF
    }

    /// Duration of piece `i` (s); 1 for an index out of range.
    pub fn duration(&self, i: usize) -> T {
        if i < self.pieces {
            self.durations[i]
        } else {
            T::ONE
        }
    }

    /// The constraint rows in order.
    pub fn rows(&self) -> &[Row<T>] {
        &self.rows[..self.n_rows]
    }

    /// Number of equality rows.
    pub fn equalities(&self) -> usize {
        self.rows().iter().filter(|r| r.kind.is_equality()).count()
    }

    fn push(&mut self, row: Row<T>) -> Result<(), PlanError> {
        if self.n_rows >= M {
            return Err(PlanError::TooManyRows { capacity: M });
        }
        self.rows[self.n_rows] = row;
        self.n_rows += 1;
        Ok(())
    }

    /// Row of the `order`-th time derivative of piece `piece` at τ.
    fn time_row(&self, piece: usize, tau: T, order: usize) -> [T; NCOEF] {
        let mut w = derivative_row(tau, order);
        let inv = T::ONE / self.durations[piece];
        let s = inv.powi(order as i32);
        for v in w.iter_mut() {
            *v *= s;
        }
        w
    }

    /// Continuity of derivatives 0…`max_order` at every interior knot (default use: 4,
    /// through snap). Errors if `max_order` > 6.
    pub fn add_continuity(&mut self, max_order: usize) -> Result<(), PlanError> {
        if max_order > MAX_CONTINUITY {
            return Err(PlanError::OrderTooHigh { order: max_order });
        }
        for knot in 1..self.pieces {
            for order in 0..=max_order {
                let a = self.time_row(knot - 1, T::ONE, order);
                let mut b = self.time_row(knot, T::ZERO, order);
                for v in b.iter_mut() {
                    *v = -*v;
                }
                self.push(Row {
                    kind: RowKind::Continuity { knot, order },
                    piece: knot - 1,
                    coef: a,
                    second: Some((knot, b)),
                    lower: Vector3::zeros(),
                    upper: Vector3::zeros(),
                })?;
            }
        }
        Ok(())
    }

    /// Prescribe the `order`-th derivative at `knot` (0 … pieces). At an interior knot the
    /// row is written on the end of the piece that ends there.
    pub fn fix(&mut self, knot: usize, order: usize, value: Vector3<T>) -> Result<(), PlanError> {
        let kind = RowKind::Fixed { knot, order };
        if knot > self.pieces {
            return Err(PlanError::OutOfRange { row: kind });
        }
        if order > super::basis::DEGREE {
            return Err(PlanError::OrderTooHigh { order });
        }
        if !finite3(&value) {
            return Err(PlanError::NonFinite { row: kind });
        }
        let (piece, tau) = if knot == 0 {
            (0, T::ZERO)
        } else {
            (knot - 1, T::ONE)
        };
        let coef = self.time_row(piece, tau, order);
        self.push(Row {
            kind,
            piece,
            coef,
            second: None,
            lower: value,
            upper: value,
        })
    }

    /// Position `pos` at `knot` and derivatives 1…`orders` zero there (rest).
    pub fn rest(&mut self, knot: usize, pos: Vector3<T>, orders: usize) -> Result<(), PlanError> {
        self.fix(knot, 0, pos)?;
        for r in 1..=orders {
            self.fix(knot, r, Vector3::zeros())?;
        }
        Ok(())
    }

    /// Sample times τ_s = (s+1)/(samples+1) strictly inside a piece.
    fn sample_tau(s: usize, samples: usize) -> T {
        T::from_i32((s + 1) as i32) / T::from_i32((samples + 1) as i32)
    }

    fn add_bounds(
        &mut self,
        piece: usize,
        samples: usize,
        order: usize,
        lo: Vector3<T>,
        hi: Vector3<T>,
        kind: fn(usize, usize) -> RowKind,
    ) -> Result<(), PlanError> {
        for s in 0..samples {
            let k = kind(piece, s);
            if piece >= self.pieces {
                return Err(PlanError::OutOfRange { row: k });
            }
            if lo.data.iter().chain(hi.data.iter()).any(|v| v[0].is_nan()) {
                return Err(PlanError::NonFinite { row: k });
            }
            if (0..3).any(|i| lo[i] > hi[i]) {
                return Err(PlanError::EmptyBox { row: k });
            }
            let coef = self.time_row(piece, Self::sample_tau(s, samples), order);
            self.push(Row {
                kind: k,
                piece,
                coef,
                second: None,
                lower: lo,
                upper: hi,
            })?;
        }
        Ok(())
    }

    /// Corridor: the position at `samples` points inside `piece` stays in [lo, hi]
    /// (±∞ allowed per axis). Sampled: between samples the path may leave the box.
    pub fn corridor(
        &mut self,
        piece: usize,
        samples: usize,
        lo: Vector3<T>,
        hi: Vector3<T>,
    ) -> Result<(), PlanError> {
        self.add_bounds(piece, samples, 0, lo, hi, |piece, sample| {
            RowKind::Corridor { piece, sample }
        })
    }

    /// |velocity| ≤ vmax per axis at `samples` points inside `piece`.
    pub fn velocity_bound(
        &mut self,
        piece: usize,
        samples: usize,
        vmax: Vector3<T>,
    ) -> Result<(), PlanError> {
        self.add_bounds(piece, samples, 1, -vmax, vmax, |piece, sample| {
            RowKind::Velocity { piece, sample }
        })
    }

    /// |acceleration| ≤ amax per axis at `samples` points inside `piece`.
    pub fn acceleration_bound(
        &mut self,
        piece: usize,
        samples: usize,
        amax: Vector3<T>,
    ) -> Result<(), PlanError> {
        self.add_bounds(piece, samples, 2, -amax, amax, |piece, sample| {
            RowKind::Acceleration { piece, sample }
        })
    }

    /// Replace the bounds of row `i` (vector-update mode: new waypoints or boxes without
    /// rebuilding the matrices). Equality rows need `lower == upper`.
    pub fn set_bounds(
        &mut self,
        i: usize,
        lower: Vector3<T>,
        upper: Vector3<T>,
    ) -> Result<(), PlanError> {
        let n = self.n_rows;
        let row = self
            .rows
            .get_mut(i)
            .filter(|_| i < n)
            .ok_or(PlanError::TooManyRows { capacity: n })?;
        if lower
            .data
            .iter()
            .chain(upper.data.iter())
            .any(|v| v[0].is_nan())
            || (row.kind.is_equality() && !(finite3(&lower) && lower == upper))
        {
            return Err(PlanError::NonFinite { row: row.kind });
        }
        if (0..3).any(|k| lower[k] > upper[k]) {
            return Err(PlanError::EmptyBox { row: row.kind });
        }
        row.lower = lower;
        row.upper = upper;
        Ok(())
    }

    /// A copy with the inequality rows removed (the corridor-free problem).
    pub fn equalities_only(&self) -> Self {
        let mut out = self.clone();
        out.n_rows = 0;
        for r in self.rows() {
            if r.kind.is_equality() {
                out.rows[out.n_rows] = *r;
                out.n_rows += 1;
            }
        }
        out
    }

    /// Count check before any solve: more equalities than unknowns is an error.
    pub fn check_counts(&self) -> Result<(), PlanError> {
        let e = self.equalities();
        if e > self.unknowns() {
            return Err(PlanError::OverConstrained {
                equalities: e,
                unknowns: self.unknowns(),
            });
        }
        Ok(())
    }

    /// Block `i` of the block-diagonal cost matrix: the time-domain snap Hessian of piece
    /// `i`, T⁻⁷ H (cost = ½ xᵀPx with P = 2 × this; see [`Self::cost`]).
    pub fn hessian_block(&self, i: usize) -> [[T; NCOEF]; NCOEF] {
        let mut h = snap_hessian_unit::<T>();
        let s = T::ONE / self.duration(i).powi(7);
        for r in h.iter_mut() {
            for v in r.iter_mut() {
                *v *= s;
            }
        }
        h
    }

    /// ∫‖snap‖² dt of one axis' stacked control points `x`.
    pub fn cost(&self, x: &[T]) -> T {
        let mut c = T::ZERO;
        for p in 0..self.pieces {
            let h = self.hessian_block(p);
            for i in 0..NCOEF {
                for j in 0..NCOEF {
                    let a = x.get(p * NCOEF + i).copied().unwrap_or(T::ZERO);
                    let b = x.get(p * NCOEF + j).copied().unwrap_or(T::ZERO);
                    c += a * h[i][j] * b;
                }
            }
        }
        c
    }

    /// Bounds of one axis in row order, infinite values clamped to ±[`INFTY`] (the
    /// representation OSQP uses). `l`, `u` must hold at least `rows().len()` entries.
    pub fn axis_bounds(&self, axis: usize, l: &mut [T], u: &mut [T]) {
        let inf = T::from_f64(INFTY);
        for (i, r) in self.rows().iter().enumerate() {
            if let (Some(li), Some(ui)) = (l.get_mut(i), u.get_mut(i)) {
                *li = r.lower[axis.min(2)].max(-inf);
                *ui = r.upper[axis.min(2)].min(inf);
            }
        }
    }
}

/// Time allocation heuristic: durations proportional to the square root of the distance
/// between consecutive waypoints (rest-to-rest time under a bang-bang acceleration
/// profile scales as √d), scaled so the total is `total` seconds; a floor of 10 % of the
/// mean keeps coincident waypoints from producing zero-length pieces.
///
/// Returns the number of pieces written, `min(waypoints − 1, out.len())`. A non-finite
/// waypoint or a `total` that is not finite and > 0 writes NaN durations, which
/// [`Problem::new`] refuses with [`PlanError::BadDuration`] (never a plausible plan).
pub fn allocate_durations<T: Real>(waypoints: &[Vector3<T>], total: T, out: &mut [T]) -> usize {
    let n = waypoints.len().saturating_sub(1).min(out.len());
    if n == 0 {
        return 0;
    }
    let bad_point = waypoints
        .iter()
        .take(n + 1)
        .any(|w| !(w[0].is_finite() && w[1].is_finite() && w[2].is_finite()));
    if bad_point || !(total.is_finite() && total > T::ZERO) {
        for v in out.iter_mut().take(n) {
            *v = T::NAN;
        }
        return n;
    }
    let mut sum = T::ZERO;
    for i in 0..n {
        let d = (waypoints[i + 1] - waypoints[i]).norm().sqrt();
        out[i] = d;
        sum += d;
    }
    let mean = sum / T::from_i32(n as i32);
    let floor = T::from_f64(0.1) * mean.max(T::EPSILON);
    let mut s2 = T::ZERO;
    for v in out.iter_mut().take(n) {
        *v = v.max(floor);
        s2 += *v;
    }
    for v in out.iter_mut().take(n) {
        *v = *v * total / s2;
    }
    n
}
