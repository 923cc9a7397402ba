"""Minimum-snap QP data for the embedded OSQP-style solver in ``planning``.

For each problem structure below (piece durations + constraint pattern) this module

1. builds the QP exactly like ``planning::minsnap::Problem`` (Bernstein control points,
   degree 7, rows in builder-call order; a Rust test compares the matrices), in exact
   rational arithmetic, each input float taken as the decimal literal it prints as;
2. eliminates the equalities exactly (x = X b + Z ξ; ``reduce``): canonical RREF
   null-space basis, exact Gram–Schmidt, the reduced Hessian and constraint matrix formed
   exactly from the once-rounded Z;
3. computes the solver's setup in its own fixed-order float64 code (``setup``): OSQP's
   Ruiz equilibration (D, E, c) in OSQP's operation order, the ρ vector (10³ρ on
   equality rows), and the LDLᵀ factor of ``[P̄+σI, Āᵀ; Ā, −diag(ρ)⁻¹]`` permuted by the
   AMD order osqp computes (an integer result of the sparsity pattern alone);
4. checks every array of that setup against osqp's own C codegen for the same inputs
   (``oracle``: patterns and permutation equal, values within ``ORACLE_RTOL``);
5. uses ρ values pinned in ``PINNED`` (a main ρ, and a larger one for the
   infeasibility-detection phase of the Rust solver), chosen by OSQP iteration-count
   sweeps that ``check_pins`` repeats on every run;
6. writes Python OSQP's solutions and iteration counts as test fixtures under
   ``planning/tests/fixtures`` (compared within a tolerance, not byte for byte).

Machine independence: numpy and OpenBLAS choose kernels by CPU, so nothing that reaches
the solver data goes through them; the only float operations on that path are Python's
IEEE-754 operations and correctly rounded conversions (``exact``). numpy serves only to
hand arrays to osqp for the oracle, the sweeps and the fixtures.

Output: ``planning/tests/problems/qp_<name>.rs`` and ``mod.rs`` (the solver data of test
and benchmark problems: with the tests, not in the library; ``benches/qp-problems``
includes the same files for the benchmarks); ``planning/tests/fixtures/qp_<name>.rs`` and
``mod.rs``.
"""

from __future__ import annotations

import math
import re
import tempfile
from dataclasses import dataclass, field
from fractions import Fraction

import mpmath
import numpy as np
import osqp
import scipy.sparse as sp

from . import Fixture
from . import exact as ex

GENERATOR = "codegen/rfr_codegen/qp.py"
# The solver data of the test and benchmark problems: with planning's tests (not in the
# library); the benchmarks reach them through the benches/qp-problems crate.
OUT_DIR = "planning/tests/problems"
DEG = 7
NC = DEG + 1
INFTY = 1e30
G = 9.81

# ---------------------------------------------------------------------------------------
# The QP (mirror of planning/src/minsnap/{basis,problem}.rs), in exact rationals
# ---------------------------------------------------------------------------------------


def bernstein(m: int, tau: Fraction) -> list[Fraction]:
    b = [Fraction(0)] * NC
    b[0] = Fraction(1)
    s = 1 - tau
    for d in range(1, m + 1):
        for k in range(d, 0, -1):
            b[k] = s * b[k] + tau * b[k - 1]
        b[0] = s * b[0]
    return b


def derivative_row(tau: Fraction, r: int) -> list[Fraction]:
    w = [Fraction(0)] * NC
    if r > DEG:
        return w
    m = DEG - r
    b = bernstein(m, tau)
    f = math.perm(DEG, r)
    for k in range(m + 1):
        for j in range(r + 1):
            w[k + j] += f * (-1) ** (r - j) * math.comb(r, j) * b[k]
    return w


def snap_hessian_unit() -> ex.Mat:
    """∫₀¹ (d⁴/dτ⁴ of the Bernstein polynomial)² as a quadratic form in the 8 control
    points: f² Dᵀ G D with D the 4th forward difference and G the degree-3 Bernstein Gram
    matrix G_kl = C(3,k) C(3,l) / (7 C(6,k+l)) (Farouki 2012, "The Bernstein polynomial basis: a centennial retrospective",
    CAGD 29, product and integral identities), exact."""
    d = ex.zeros(4, NC)
    for k in range(4):
        for j in range(5):
            d[k][k + j] = Fraction((-1) ** (4 - j) * math.comb(4, j))
    g = [[Fraction(math.comb(3, k) * math.comb(3, l), 7 * math.comb(6, k + l)) for l in range(4)]
         for k in range(4)]
    f = math.perm(DEG, 4)
    h = ex.matmul(ex.matmul(ex.transpose(d), g), d)
    return [[f * f * v for v in row] for row in h]


@dataclass
class Qp:
    """Rows shared by x, y, z: (kind, exact coefficient row, lower[3], upper[3]); bounds
    are the floats the builder calls print, their exact values taken by `ex.dec`."""

    durations: list[float]
    calls: list[str] = field(default_factory=list)  # Rust builder calls, replayed in build()
    fixed_rows: list[int] = field(default_factory=list)
    rows: list[tuple[str, list[Fraction], list[float], list[float]]] = field(default_factory=list)

    @property
    def n(self) -> int:
        return NC * len(self.durations)

    def time_row(self, piece: int, tau: Fraction, order: int) -> list[Fraction]:
        w = [Fraction(0)] * self.n
        t = ex.dec(self.durations[piece])
        for k, v in enumerate(derivative_row(tau, order)):
            w[piece * NC + k] = v / t**order
        return w

    def add_continuity(self, max_order: int) -> None:
        self.calls.append(f"p.add_continuity({max_order})?;")
        for knot in range(1, len(self.durations)):
            for r in range(max_order + 1):
                a = self.time_row(knot - 1, Fraction(1), r)
                b = self.time_row(knot, Fraction(0), r)
                self.rows.append(("eq", [x - y for x, y in zip(a, b)], [0.0] * 3, [0.0] * 3))

    def _fix(self, knot: int, order: int, v: list[float]) -> None:
        piece, tau = (0, Fraction(0)) if knot == 0 else (knot - 1, Fraction(1))
        self.fixed_rows.append(len(self.rows))
        self.rows.append(("eq", self.time_row(piece, tau, order), list(v), list(v)))

    def fix(self, knot: int, order: int, v: list[float]) -> None:
        self.calls.append(f"p.fix({knot}, {order}, {vec3(v)})?;")
        self._fix(knot, order, v)

    def rest(self, knot: int, pos: list[float], orders: int) -> None:
        self.calls.append(f"p.rest({knot}, {vec3(pos)}, {orders})?;")
        self._fix(knot, 0, pos)
        for r in range(1, orders + 1):
            self._fix(knot, r, [0.0] * 3)

    def _bounds(self, call: str, piece: int, samples: int, order: int, lo, hi) -> None:
        self.calls.append(call)
        for s in range(samples):
            tau = Fraction(s + 1, samples + 1)
            self.rows.append(("ineq", self.time_row(piece, tau, order), list(lo), list(hi)))

    def corridor(self, piece: int, samples: int, lo, hi) -> None:
        self._bounds(f"p.corridor({piece}, {samples}, {vec3(lo)}, {vec3(hi)})?;", piece, samples, 0, lo, hi)

    def velocity_bound(self, piece: int, samples: int, vmax) -> None:
        c = f"p.velocity_bound({piece}, {samples}, {vec3(vmax)})?;"
        self._bounds(c, piece, samples, 1, [-v for v in vmax], vmax)

    def acceleration_bound(self, piece: int, samples: int, amax) -> None:
        c = f"p.acceleration_bound({piece}, {samples}, {vec3(amax)})?;"
        self._bounds(c, piece, samples, 2, [-v for v in amax], amax)

    def hessian(self) -> ex.Mat:
        """P (n × n, block diagonal): 2 H / T⁷ per piece (the Rust builder's scaling)."""
        n = self.n
        p = ex.zeros(n, n)
        h = snap_hessian_unit()
        for i, t in enumerate(self.durations):
            s = 2 / ex.dec(t) ** 7
            for r in range(NC):
                for c in range(NC):
                    p[i * NC + r][i * NC + c] = s * h[r][c]
        return p


# ---------------------------------------------------------------------------------------
# Problem structures
# ---------------------------------------------------------------------------------------


def course() -> Qp:
    """The course example (equality-only): 3 pieces of 1 s, rest at [0,0,0] and
    [0,1,0], through [0,0.5,0] with acceleration [8.66025404, 0, −4.81] (60° tilt)."""
    q = Qp([1.0, 1.0, 1.0])
    q.add_continuity(4)
    q.rest(0, [0.0, 0.0, 0.0], 4)
    q.rest(3, [0.0, 1.0, 0.0], 4)
    q.fix(1, 0, [0.0, 0.5, 0.0])
    q.fix(1, 2, [8.66025404, 0.0, -4.81])
    return q


SLALOM_ROLL_DEG = [25.0, -25.0, 25.0]
SLALOM_GATES = [[1.0, 0.25, 1.0], [2.0, -0.25, 1.0], [3.0, 0.25, 1.0]]
SLALOM_HALF_WIDTH = 0.3
SLALOM_VMAX_X = 2.0


def slalom() -> Qp:
    """Slalom through 3 narrow windows rolled ±25° (corridor problem): 8 pieces of
    0.6 s (two per segment), rest at [0,0,1] and [4,0,1]; at each gate the position and
    the acceleration a = (0, −g tan φ, 0) that gives roll φ at zero yaw; corridor boxes
    sampled 3× per piece (a lane |y| ≤ SLALOM_HALF_WIDTH, z ∈ [0.95, 1.05] m, x within a
    0.7 m stretch per piece) and per-axis velocity bounds (3 samples per piece)."""
    q = Qp([0.6] * 8)
    q.add_continuity(4)
    q.rest(0, [0.0, 0.0, 1.0], 4)
    q.rest(8, [4.0, 0.0, 1.0], 4)
    for i, (g, roll) in enumerate(zip(SLALOM_GATES, SLALOM_ROLL_DEG)):
        knot = 2 * (i + 1)
        q.fix(knot, 0, g)
        q.fix(knot, 2, [0.0, -tilt_acceleration(roll), 0.0])
    for piece in range(8):
        x0 = 0.5 * piece - 0.1
        q.corridor(piece, 3, [x0, -SLALOM_HALF_WIDTH, 0.95], [x0 + 0.7, SLALOM_HALF_WIDTH, 1.05])
        q.velocity_bound(piece, 3, [SLALOM_VMAX_X, 2.0, 0.5])
    return q


def tilt_acceleration(roll_deg: float) -> float:
    """g·tan(φ), the lateral acceleration that tilts the thrust by φ at zero yaw, from
    200-bit mpmath (libm's tan may round differently on another platform)."""
    with mpmath.workprec(200):
        return float(mpmath.mpf(repr(G)) * mpmath.tan(mpmath.radians(mpmath.mpf(repr(roll_deg)))))


# OSQP settings fixed at generation (everything else: OSQP 1.x defaults).
SETTINGS = dict(
    sigma=1e-6,
    alpha=1.6,
    eps_abs=1e-5,
    eps_rel=1e-5,
    eps_prim_inf=1e-4,
    eps_dual_inf=1e-4,
    max_iter=1000,
    check_termination=5,
    scaling=10,
    adaptive_rho=False,
    polishing=False,
    warm_starting=False,
    verbose=False,
)
# OSQP 1.x constants the setup uses (osqp's constants.h): scaling clamp, ρ of equality
# rows and of free rows, the bound gap below which a row counts as an equality.
MIN_SCALING = 1e-4
MAX_SCALING = 1e4
RHO_EQ_OVER_RHO_INEQ = 1e3
RHO_MIN = 1e-6
RHO_TOL = 1e-4
# f32 tables use looser tolerances: the residuals of an f32 iteration floor near
# ε_f32 · ‖Ā‖·‖x̄‖ · κ ≈ 1e-5 relative on these problems (measured), so 1e-5 is not reached
# reliably; 1e-4 on the residuals still puts the cost within ≈1e-5 relative of the optimum.
F32_EPS = 1e-4
# ρ grids: 10^(k/4); the main ρ from 1e-4 to 1e2, the detection ρ from 0.1 to 100.
RHO_GRID_K = range(-16, 9)
RHO_DETECT_GRID_K = range(-4, 9)
# Infeasibility-detection phase (planning::minsnap::admm::Detect): a second factor at a
# larger ρ. With fixed ρ, OSQP needs ∝ 1/ρ iterations until δy certifies infeasibility
# (slalom QP, a corridor box out of reach: 23 690 iterations at ρ = 1e-3, 240 at 0.1,
# 30–300 for ρ ≥ 0.3, measured with this package). The detection phase may take
# DETECT_MARGIN times the worst count over a family of infeasible variants.
DETECT_MARGIN = 2
# The ρ values are generator inputs, pinned here: they were chosen by counting OSQP's
# iterations over the grids above (fewest in the worst axis, then in total; detection:
# fewest to a certificate in the worst infeasible variant), and iteration counts come from
# osqp's compiled code, which a compiler may contract into FMAs on another architecture, so
# they are not allowed to decide solver data. `--check` re-runs both sweeps and fails only
# if a pinned value stops being within PIN_SLACK of the sweep's best (see check_pins).
# name: (k of ρ = 10^(k/4), k of the detection ρ, worst detection iterations of the family)
PINNED = {"slalom": (-9, 4, 125)}
PIN_SLACK = 1.25


def rho_of(k: int) -> float:
    return ex.pow10_quarter(k)


# ---------------------------------------------------------------------------------------
# Equality elimination, exact: x = X b + Z ξ
# ---------------------------------------------------------------------------------------


@dataclass
class Reduced:
    """The reduced QP of one problem structure. Exact parts are Fractions; the float parts
    are their correctly rounded binary64 values, the same on every machine."""

    n: int
    eq: list[int]
    fixed: list[int]
    ine: list[int]
    p: ex.Mat  # full-space Hessian (exact)
    xmap: list[list[float]]  # X, n × nf
    zmap: list[list[float]]  # Z, n × nr (orthonormal to ≤ 1 ulp per entry)
    gmap: list[list[float]]  # G = A_in X, mi × nf
    pr: list[list[float]]  # Zᵀ P Z (Z the rounded basis), nr × nr, symmetric
    ar: list[list[float]]  # A_in Z, mi × nr
    x0: list[list[float]]  # X b per axis: the equality-only optimum (fixture)
    lr: list[list[float]]  # l − G b per axis
    ur: list[list[float]]  # u − G b per axis
    x0_exact: list[list[Fraction]] = field(repr=False, default_factory=list)
    z_exact: ex.Mat = field(repr=False, default_factory=list)

    @property
    def nr(self) -> int:
        return len(self.pr)

    @property
    def mi(self) -> int:
        return len(self.ine)


def reduce(qp: Qp) -> Reduced:
    """Eliminate the equalities (null-space method, Nocedal & Wright 2006, §16.2), exactly.

    X is the solution map of the equality-only problem: with R the particular solution of
    the RREF of A_eq and W an exact orthogonal basis of null(A_eq) (Gram–Schmidt on the
    RREF basis: canonical, no sign or rotation freedom),
    X = (I − W (WᵀPW)⁻¹ WᵀP) R. Z is W with each column divided by its norm, rounded once
    per entry; the reduced Hessian and constraint matrix are then formed exactly from that
    rounded Z, so they describe exactly the parametrisation the Rust solver evaluates."""
    n = qp.n
    p = qp.hessian()
    eq = [i for i, r in enumerate(qp.rows) if r[0] == "eq"]
    fixed = [i for i in eq if i in qp.fixed_rows]
    ine = [i for i, r in enumerate(qp.rows) if r[0] == "ineq"]
    nf = len(fixed)
    # [A_eq | S] with S selecting which prescribed value feeds each equality row
    aug = []
    for i in eq:
        sel = [Fraction(1) if i == f else Fraction(0) for f in fixed]
        aug.append(qp.rows[i][1][:] + sel)
    red, piv = ex.rref(aug)
    if any(c >= n for c in piv):
        raise ValueError("the equality constraints are inconsistent or rank-deficient")
    r_map = ex.zeros(n, nf)
    for i, c in enumerate(piv):
        r_map[c] = red[i][n:]
    v, _ = ex.null_space([row[:n] for row in red], n)
    w = ex.gram_schmidt(v)
    wt = ex.transpose(w)
    pw = ex.matmul(p, w)
    wpw = ex.matmul(wt, pw)
    wpr = ex.matmul(wt, ex.matmul(p, r_map))
    y = ex.solve(wpw, wpr) if w and w[0] else ex.zeros(0, nf)
    wy = ex.matmul(w, y) if y else ex.zeros(n, nf)
    x_exact = [[r_map[i][j] - wy[i][j] for j in range(nf)] for i in range(n)]
    nr = len(wt)
    norms = [ex.dot(col, col) for col in wt]
    zmap = [[ex.div_sqrt_f64(w[i][k], norms[k]) for k in range(nr)] for i in range(n)]
    zq = [[Fraction(v) for v in row] for row in zmap]  # the rounded basis, exactly
    a_in = [qp.rows[i][1] for i in ine]
    pr_exact = ex.matmul(ex.transpose(zq), ex.matmul(p, zq))
    ar_exact = ex.matmul(a_in, zq)
    g_exact = ex.matmul(a_in, x_exact)
    x0_exact, lr, ur = [], [], []
    for ax in range(3):
        b = [ex.dec(qp.rows[i][2][ax]) for i in fixed]
        x0 = [ex.dot(x_exact[i], b) for i in range(n)]
        x0_exact.append(x0)
        gb = [ex.dot(g_exact[k], b) for k in range(len(ine))]

        def shifted(v: float, k: int) -> float:
            return v if abs(v) >= INFTY else ex.f64(ex.dec(v) - gb[k])

        lr.append([shifted(qp.rows[i][2][ax], k) for k, i in enumerate(ine)])
        ur.append([shifted(qp.rows[i][3][ax], k) for k, i in enumerate(ine)])

    def rnd(m):
        return [[ex.f64(v) for v in row] for row in m]

    return Reduced(
        n=n, eq=eq, fixed=fixed, ine=ine, p=p,
        xmap=rnd(x_exact), zmap=zmap, gmap=rnd(g_exact), pr=rnd(pr_exact), ar=rnd(ar_exact),
        x0=rnd(x0_exact), lr=lr, ur=ur, x0_exact=x0_exact, z_exact=zq,
    )


# ---------------------------------------------------------------------------------------
# The solver's setup, in the generator's own fixed-order float64 code
# ---------------------------------------------------------------------------------------


@dataclass
class Setup:
    """What OSQP's setup computes for one ρ (Stellato et al. 2020, "OSQP: an operator
    splitting solver for quadratic programs", Math. Prog. Comp. 12, §5.1 scaling, §3.1 the
    KKT system): scaled data, scaling vectors, ρ vectors and the permuted LDLᵀ factor of
    [P̄ + σI, Āᵀ; Ā, −diag(ρ)⁻¹]. CSC arrays as OSQP's codegen names them."""

    p_colptr: list[int]
    p_rowind: list[int]
    p_val: list[float]
    a_colptr: list[int]
    a_rowind: list[int]
    a_val: list[float]
    d: list[float]
    e: list[float]
    dinv: list[float]
    einv: list[float]
    c: float
    cinv: float
    rho_vec: list[float]
    rho_inv_vec: list[float]
    perm: list[int]
    l_colptr: list[int]
    l_rowind: list[int]
    l_val: list[float]
    l_dinv: list[float]


def _limit(v: float) -> float:
    return 1.0 if v < MIN_SCALING else (MAX_SCALING if v > MAX_SCALING else v)


def ruiz(pr, ar, scaling: int):
    """Ruiz equilibration of the KKT matrix with OSQP's cost normalisation (Stellato et al.
    2020, Algorithm 2; Ruiz 2001), in OSQP's operation order: per iteration the ∞-norms of
    the KKT columns, clamped to [1e-4, 1e4] (osqp 1.x takes a column norm of P over its
    stored upper triangle only, and so does this), δ = 1/√norm, P ← (δ_i P_ij) δ_j,
    A ← (ε_i A_ij) δ_j, D ← D δ, E ← E ε, then c ← c / max(mean_j ‖P̄_:j‖∞, 1).
    Every step is one IEEE operation, so Python's floats give the same bits everywhere."""
    n, m = len(pr), len(ar)
    p = [row[:] for row in pr]
    a = [row[:] for row in ar]
    d, e, c = [1.0] * n, [1.0] * m, 1.0
    for _ in range(scaling):
        dt = [max(abs(p[i][j]) for i in range(j + 1)) for j in range(n)]
        for j in range(n):
            dt[j] = max(dt[j], max((abs(a[i][j]) for i in range(m)), default=0.0))
        et = [max((abs(v) for v in row), default=0.0) for row in a]
        dt = [1.0 / math.sqrt(_limit(v)) for v in dt]
        et = [1.0 / math.sqrt(_limit(v)) for v in et]
        for i in range(n):
            for j in range(n):
                p[i][j] = (p[i][j] * dt[i]) * dt[j]
        for i in range(m):
            for j in range(n):
                a[i][j] = (a[i][j] * et[i]) * dt[j]
        d = [x * y for x, y in zip(d, dt)]
        e = [x * y for x, y in zip(e, et)]
        norms = [max(abs(p[i][j]) for i in range(j + 1)) for j in range(n)]
        mean = 0.0
        for v in norms:
            mean += v
        mean /= n
        ct = 1.0 / _limit(max(mean, _limit(0.0)))  # ‖q‖∞ = 0 counts as 1
        p = [[v * ct for v in row] for row in p]
        c *= ct
    return p, a, d, e, c


def _csc(m: list[list[float]], upper: bool):
    """CSC of a dense matrix (exact zeros dropped; only i ≤ j when upper)."""
    rows, cols = len(m), len(m[0]) if m else 0
    colptr, rowind, val = [0], [], []
    for j in range(cols):
        for i in range(rows):
            if (not upper or i <= j) and m[i][j] != 0.0:
                rowind.append(i)
                val.append(m[i][j])
        colptr.append(len(rowind))
    return colptr, rowind, val


def ldlt(kp: list[list[float]]):
    """Dense LDLᵀ of the (quasi-definite) permuted KKT matrix, column by column with the
    sums in increasing index order: L_ij = (K_ij − Σ_k L_ik (L_jk D_k)) / D_j. Returns the
    strict lower L in CSC over its symbolic pattern (the fill of the structural
    elimination, as QDLDL's elimination tree gives it), D⁻¹, and asserts that no value lies
    outside that pattern."""
    k = len(kp)
    struct = [[kp[i][j] != 0.0 for j in range(k)] for i in range(k)]
    lo = [[0.0] * k for _ in range(k)]
    dg = [0.0] * k
    for j in range(k):
        ld = [lo[j][q] * dg[q] for q in range(j)]
        dj = kp[j][j]
        for q in range(j):
            if lo[j][q] != 0.0:
                dj -= lo[j][q] * ld[q]
        dg[j] = dj
        dinv = 1.0 / dj
        for i in range(j + 1, k):
            s = struct[i][j] or any(struct[i][q] and struct[j][q] for q in range(j))
            struct[i][j] = s
            t = kp[i][j]
            li = lo[i]
            for q in range(j):
                if li[q] != 0.0 and ld[q] != 0.0:
                    t -= li[q] * ld[q]
            lo[i][j] = t * dinv
            if not s and lo[i][j] != 0.0:
                raise AssertionError(f"L[{i}][{j}] outside the symbolic pattern")
    colptr, rowind, val = [0], [], []
    for j in range(k):
        for i in range(j + 1, k):
            if struct[i][j]:
                rowind.append(i)
                val.append(lo[i][j])
        colptr.append(len(rowind))
    return colptr, rowind, val, [1.0 / v for v in dg]


def rho_vector(e: list[float], lo: list[float], hi: list[float], rho: float) -> list[float]:
    """OSQP's ρ per row from the bounds scaled by E: free rows RHO_MIN, rows with (almost)
    equal bounds the equality ρ, the others ρ."""
    out = []
    for ei, l, u in zip(e, lo, hi):
        l = l if abs(l) >= INFTY else ei * l
        u = u if abs(u) >= INFTY else ei * u
        if l <= -INFTY * MIN_SCALING and u >= INFTY * MIN_SCALING:
            out.append(RHO_MIN)
        elif u - l < RHO_TOL:
            out.append(RHO_EQ_OVER_RHO_INEQ * rho)
        else:
            out.append(rho)
    return out


def setup(red: Reduced, rho: float, perm: list[int]) -> Setup:
    """The solver data for ρ: Ruiz scaling, ρ vector, KKT, LDLᵀ in the given (AMD) order.
    One factor serves all three axes, so the ρ vector must not depend on which axis'
    bounds it is computed from (raises otherwise)."""
    st = SETTINGS
    p, a, d, e, c = ruiz(red.pr, red.ar, st["scaling"])
    n, m = len(p), len(a)
    rho_vec = rho_vector(e, red.lr[0], red.ur[0], rho)
    for ax in range(1, len(red.lr)):
        if rho_vector(e, red.lr[ax], red.ur[ax], rho) != rho_vec:
            raise AssertionError(f"the ρ vector of axis {ax} differs from axis 0's")
    rho_inv = [1.0 / v for v in rho_vec]
    k = n + m
    kkt = [[0.0] * k for _ in range(k)]
    for i in range(n):
        for j in range(i, n):
            kkt[i][j] = kkt[j][i] = p[i][j]
        kkt[i][i] = p[i][i] + st["sigma"]
    for i in range(m):
        for j in range(n):
            kkt[n + i][j] = kkt[j][n + i] = a[i][j]
        kkt[n + i][n + i] = -rho_inv[i]
    kp = [[kkt[perm[r]][perm[s]] for s in range(k)] for r in range(k)]
    l_p, l_i, l_x, l_dinv = ldlt(kp)
    p_p, p_i, p_x = _csc(p, upper=True)
    a_p, a_i, a_x = _csc(a, upper=False)
    return Setup(
        p_colptr=p_p, p_rowind=p_i, p_val=p_x, a_colptr=a_p, a_rowind=a_i, a_val=a_x,
        d=d, e=e, dinv=[1.0 / v for v in d], einv=[1.0 / v for v in e], c=c, cinv=1.0 / c,
        rho_vec=rho_vec, rho_inv_vec=rho_inv, perm=list(perm),
        l_colptr=l_p, l_rowind=l_i, l_val=l_x, l_dinv=l_dinv,
    )


# ---------------------------------------------------------------------------------------
# osqp as the oracle: its setup and codegen, its iterations (fixtures and ρ sweeps only)
# ---------------------------------------------------------------------------------------


def _np(m):
    return np.array(m, dtype=float)


def _osqp(pr, ar, lo, hi, rho, **over):
    s = osqp.OSQP()
    pr, ar = _np(pr), _np(ar)
    s.setup(sp.csc_matrix(np.triu(pr)), np.zeros(pr.shape[0]), sp.csc_matrix(ar), _np(lo), _np(hi),
            rho=rho, **dict(SETTINGS, **over))
    return s


_ARRAY = re.compile(r"OSQP(Float|Int) (\w+)\[(\d+)\] = \{(.*?)\};", re.S)
_SCALING = re.compile(r"OSQPScaling \w+ = \{\s*\(OSQPFloat\)([^,]+),.*?\(OSQPFloat\)([^,]+),", re.S)


def read_codegen(solver) -> dict:
    """Run OSQP's C code generation and parse the arrays of its workspace file."""
    with tempfile.TemporaryDirectory() as d:
        solver.codegen(d, parameters="vectors", extension_name=None, include_codegen_src=False,
                       force_rewrite=True, prefix="qp_")
        with open(f"{d}/qp_workspace.c") as f:
            text = f.read()
    arrays = {}
    for kind, name, _n, body in _ARRAY.findall(text):
        vals = [v.strip().replace("(OSQPFloat)", "") for v in body.split(",") if v.strip()]
        arrays[name[3:]] = [float(v) if kind == "Float" else int(v) for v in vals]
    m = _SCALING.search(text)
    arrays["c"] = float(m.group(1))
    arrays["cinv"] = float(m.group(2))
    return arrays


# Our setup against osqp's codegen output for the same inputs: integer arrays (patterns,
# permutation) must be equal; the scaling vectors D, E and c follow OSQP's own operation
# sequence and come out bit-equal to osqp's on x86-64 (the scaled P̄, Ā and E⁻¹ differ
# from osqp's in the last bit: another order of the same products); the factor is
# computed in another (dense) order. Every value array must lie within ORACLE_RTOL of
# osqp's, relative to its largest entry (a KKT condition number of ≈1e6 times a few ulp;
# measured worst 4.8e-16).
ORACLE_RTOL = 1e-9
_ORACLE_KEYS = [
    ("p_colptr", "data_P_csc_p"), ("p_rowind", "data_P_csc_i"), ("p_val", "data_P_csc_x"),
    ("a_colptr", "data_A_csc_p"), ("a_rowind", "data_A_csc_i"), ("a_val", "data_A_csc_x"),
    ("d", "scaling_D_val"), ("e", "scaling_E_val"), ("dinv", "scaling_Dinv_val"),
    ("einv", "scaling_Einv_val"), ("rho_vec", "work_rho_vec_val"),
    ("rho_inv_vec", "work_rho_inv_vec_val"), ("perm", "linsys_P"), ("l_colptr", "linsys_L_p"),
    ("l_rowind", "linsys_L_i"), ("l_val", "linsys_L_x"), ("l_dinv", "linsys_Dinv"),
]


def osqp_workspace(red: Reduced, rho: float) -> dict:
    """osqp's setup of the same reduced QP, as its C codegen writes it."""
    return read_codegen(_osqp(red.pr, red.ar, red.lr[0], red.ur[0], rho))


def oracle(ours: Setup, w: dict) -> str:
    """One line comparing every array of our setup with osqp's workspace `w` (raises
    beyond the tolerances)."""
    worst, equal, compared = 0.0, 0, 0
    for mine, theirs in _ORACLE_KEYS + [("c", "c"), ("cinv", "cinv")]:
        x, y = getattr(ours, mine), w[theirs]
        x, y = (x, y) if isinstance(x, list) else ([x], [y])
        if len(x) != len(y):
            raise AssertionError(f"{mine}: {len(x)} entries, osqp has {len(y)}")
        if mine in ("p_colptr", "p_rowind", "a_colptr", "a_rowind", "perm", "l_colptr", "l_rowind"):
            if x != y:
                raise AssertionError(f"{mine} differs from osqp's")
            continue
        scale = max((abs(v) for v in y), default=0.0) or 1.0
        dev = max((abs(u - v) for u, v in zip(x, y)), default=0.0) / scale
        if dev > ORACLE_RTOL:
            raise AssertionError(f"{mine} differs from osqp's by {dev:.2e} (> {ORACLE_RTOL:.0e})")
        worst = max(worst, dev)
        equal += x == y
        compared += 1
    return (f"osqp {osqp.__version__} setup agrees: patterns and order equal, {equal} of {compared} "
            f"value arrays bit-equal, worst {worst:.1e} relative")


def sweep_rho(red: Reduced) -> tuple[tuple[int, int], int]:
    """(worst-axis, total) OSQP iterations per grid k; the best k."""
    keys = {}
    for k in RHO_GRID_K:
        rs = [_osqp(red.pr, red.ar, red.lr[ax], red.ur[ax], rho_of(k)).solve() for ax in range(3)]
        if all(r.info.status == "solved" for r in rs):
            keys[k] = (max(r.info.iter for r in rs), sum(r.info.iter for r in rs))
    if not keys:
        raise RuntimeError("no rho in the grid solves the problem")
    best = min(keys, key=lambda k: (keys[k], k))
    return keys, best


def infeasible_variants(red: Reduced):
    """Per piece and axis, the reduced bounds with the middle corridor sample of that piece
    moved 2–3 m beyond its upper bound: unreachable within 0.15 s of the lane under the
    velocity bounds (Clarabel certifies such cases infeasible in the Rust test)."""
    out = []
    for ax in range(3):
        for k in range(red.mi)[1::6]:  # rows per piece: 3 corridor samples, 3 velocity samples
            lo, hi = red.lr[ax][:], red.ur[ax][:]
            lo[k], hi[k] = hi[k] + 2.0, hi[k] + 3.0
            out.append((lo, hi))
    return out


def detect_iterations(red: Reduced, variants, rho: float) -> int:
    """Worst iterations to a primal-infeasibility certificate over the variants (cold)."""
    worst = 0
    for lo, hi in variants:
        r = _osqp(red.pr, red.ar, lo, hi, rho, max_iter=5000).solve()
        worst = max(worst, r.info.iter if r.info.status == "primal infeasible" else 10**9)
    return worst


def check_pins(name: str, red: Reduced) -> str:
    """The pinned ρ values against fresh sweeps: the pinned ρ must solve every axis within
    PIN_SLACK × the best grid point's worst-axis iterations (+ one termination-check
    interval), and the pinned detection ρ must certify every infeasible variant within the
    detection budget DETECT_MARGIN × the pinned worst. Raises otherwise."""
    k_rho, k_det, det_worst = PINNED[name]
    keys, best = sweep_rho(red)
    if k_rho not in keys:
        raise AssertionError(f"{name}: pinned ρ = 10^({k_rho}/4) no longer solves every axis")
    allowed = PIN_SLACK * keys[best][0] + SETTINGS["check_termination"]
    if keys[k_rho][0] > allowed:
        raise AssertionError(f"{name}: pinned ρ needs {keys[k_rho][0]} iterations, the sweep's best "
                             f"(k = {best}) {keys[best][0]}: re-pin PINNED")
    variants = infeasible_variants(red)
    det = detect_iterations(red, variants, rho_of(k_det))
    if det > DETECT_MARGIN * det_worst:
        raise AssertionError(f"{name}: detection ρ needs {det} iterations, budget {DETECT_MARGIN * det_worst}")
    return (f"pins hold: ρ k = {k_rho} ({keys[k_rho][0]} iterations, sweep best k = {best}: "
            f"{keys[best][0]}); detection k = {k_det}: {det} ≤ {DETECT_MARGIN * det_worst}")


# ---------------------------------------------------------------------------------------
# Rust emission
# ---------------------------------------------------------------------------------------


def fmt(v: float) -> str:
    """Shortest round-trip literal with a decimal point or exponent."""
    s = repr(float(v))
    if s in ("inf", "-inf", "nan"):
        raise ValueError(f"non-finite literal {s}")
    if "." not in s and "e" not in s:
        s += ".0"
    return s


def vec3(v) -> str:
    return "Vector3::new(" + ", ".join(fmt(x) for x in v) + ")"


def _wrap(items: list[str], indent: str = "    ", width: int = 100) -> str:
    """Comma-separated items on lines of at most `width` characters."""
    lines, cur = [], indent
    for it in items:
        piece = it + ","
        if len(cur) + len(piece) + 1 > width and cur.strip():
            lines.append(cur.rstrip())
            cur = indent
        cur += piece + " "
    if cur.strip():
        lines.append(cur.rstrip())
    return "\n".join(lines)


def _flat(vals) -> list:
    out = []
    for v in vals:
        out.extend(_flat(v) if isinstance(v, (list, tuple)) else [v])
    return out


# The element type of the index tables (column pointers, row indices, permutations, row
# lists): `planning::minsnap::admm::Index`, 16 bits. Every table is checked here, and each
# generated file asserts its dimensions and nonzero counts fit at compile time.
INDEX_MAX = 0xFFFF


def _arr(name: str, ty: str, vals, hidden: bool = True) -> str:
    vals = _flat(vals)
    if ty == "Index":
        if any(not 0 <= int(v) <= INDEX_MAX for v in vals):
            raise ValueError(f"{name}: an index exceeds {INDEX_MAX} (planning's Index is u16)")
        items = [str(int(v)) for v in vals]
    elif ty in ("usize", "u32"):
        items = [str(int(v)) for v in vals]
    else:
        items = [fmt(v) for v in vals]
    h = "#[doc(hidden)]\n" if hidden else ""
    if not items:
        return f"{h}pub static {name}: [{ty}; 0] = [];\n"
    return f"{h}pub static {name}: [{ty}; {len(vals)}] = [\n{_wrap(items)}\n];\n"


def _arr_f64(name: str, ty: str, vals, hidden: bool = True) -> str:
    return _arr(name, ty, vals, hidden)


def _f32_derived(name: str, ty: str, vals, hidden: bool = True) -> str:
    """An f32 table as the compile-time rounding of its f64 twin (`NAME_F64`): one
    precision is emitted. The rounding (`as`, to nearest) gave the same bits as the f32
    literals the generator emitted before (checked when they were dropped)."""
    n = len(_flat(vals))
    twin = name[: -len("_F32")] + "_F64"
    h = "#[doc(hidden)]\n" if hidden else ""
    return f"{h}pub static {name}: [f32; {n}] = f32_table(&{twin});\n"


def _mat(name: str, doc: str, m) -> str:
    rows = "\n".join(f"    [\n{_wrap([fmt(v) for v in r], indent='        ')}\n    ]," for r in m)
    return f"/// {doc}\npub static {name}: [[f64; {len(m[0])}]; {len(m)}] = [\n{rows}\n];\n"


def _doc_escape(line: str) -> str:
    """Brackets as rustdoc text, not intra-doc links (`[0,0,1]`, `[m]`)."""
    return line.replace("[", "\\[").replace("]", "\\]")


def _doc_lines(text: str) -> list[str]:
    return [f"//! {_doc_escape(line.strip())}\n" for line in text.strip().splitlines()]


FIXTURE_DIR = "planning/tests/fixtures"
# Fixture files are compared by `--check` number by number, not byte for byte: they hold
# osqp's compiled iterations (solutions, iteration counts), which another architecture's
# compiler may round differently. Each number must lie within FIXTURE_RTOL of the committed
# one, relative to the largest entry of its array (the committed solutions converge to
# ε = 1e-5; a different rounding of the same ≤ 50 iterations moves them by ≈1e-13 relative),
# and each iteration count within one termination-check interval.
FIXTURE_RTOL = 1e-8
FIXTURE_ITER_SLACK = SETTINGS["check_termination"]


def build_fn(qp: Qp) -> str:
    out = ["/// The problem this data was generated for (the same builder calls as the generator).\n",
           "pub fn build<T: Real>() -> Result<Problem<T, N, M>, PlanError> {\n"]
    d = ", ".join(f"T::from_f64({fmt(t)})" for t in qp.durations)
    out.append(f"    let d = [\n{_wrap([f'T::from_f64({fmt(t)})' for t in qp.durations], indent='        ')}\n    ];\n"
               if len(d) > 80 else f"    let d = [{d}];\n")
    out.append("    let mut p = Problem::new(&d)?;\n")
    for c in qp.calls:
        c = re.sub(r"Vector3::new\(([^)]*)\)", lambda mm: "Vector3::new(" + ", ".join(
            f"T::from_f64({x.strip()})" for x in mm.group(1).split(",")) + ")", c)
        if len(c) > 96:  # one argument per line
            head, args = c.split("(", 1)
            c = head + "(\n" + args.replace("), Vector3", "),\n        Vector3").replace(
                ", Vector3", ",\n        Vector3", 1)
            c = c.replace("(\n", "(\n        ", 1)
        out.append(f"    {c}\n")
    out.append("    Ok(p)\n}\n\n")
    return "".join(out)


def emit(name: str, qp: Qp, doc: str) -> tuple[str, str, list[str]]:
    """(solver data file, fixture file, check notes) of one problem structure."""
    red = reduce(qp)
    n, m, nr, mi, nf = red.n, len(qp.rows), red.nr, red.mi, len(red.fixed)
    st = SETTINGS
    notes = []
    out = [f"//! Generated by `{GENERATOR}` — DO NOT EDIT (run `python -m rfr_codegen` in codegen/).\n",
           "//!\n", *_doc_lines(doc), "//!\n",
           f"//! Inputs: durations {_doc_escape(str(qp.durations))}; {n} variables per axis, {m} rows ({len(red.eq)} "
           f"equalities, of them {nf} prescribed values; {mi} inequalities).\n"]
    if mi:
        k_rho, k_det, det_worst = PINNED[name]
        rho, rho_det = rho_of(k_rho), rho_of(k_det)
        det_max_iter = DETECT_MARGIN * det_worst
        # osqp's AMD order (an integer function of the sparsity pattern) is used as ours
        w = osqp_workspace(red, rho)
        ws = setup(red, rho, w["linsys_P"])
        wd = setup(red, rho_det, w["linsys_P"])
        notes.append(oracle(ws, w))
        notes.append(check_pins(name, red))
        nnz_p, nnz_a, nnz_l = len(ws.p_val), len(ws.a_val), len(ws.l_val)
        k = nr + mi
        iter_ops = 2 * nnz_l + k + 6 * nr + 8 * mi
        check_ops = 4 * nnz_a + 2 * nnz_p + 6 * k
        out += [
            f"//! Reduced QP (equalities eliminated, x = X·b + Z·ξ): {nr} variables ξ, {mi} rows.\n",
            "//! X, Z and the reduced matrices in exact rational arithmetic (canonical RREF null-space\n",
            "//! basis, exact Gram–Schmidt), rounded once; Ruiz scaling, ρ vector and the permuted\n",
            f"//! LDLᵀ factor in the generator's own fixed-order float64 code (AMD order and the\n",
            f"//! check of every array: osqp {osqp.__version__}, within {ORACLE_RTOL:.0e}). "
            f"No numpy/BLAS result enters.\n",
            f"//! ρ = {fmt(rho)} (= 10^({k_rho}/4), pinned: the fewest OSQP iterations of a "
            f"{len(RHO_GRID_K)}-point sweep); σ = {fmt(st['sigma'])}, α = {fmt(st['alpha'])},\n",
            f"//! ε_abs = ε_rel = {fmt(st['eps_abs'])} (f32 tables: {fmt(F32_EPS)}), check every "
            f"{st['check_termination']}, at most {st['max_iter']} iterations; infeasibility-detection\n",
            f"//! factor at ρ = {fmt(rho_det)} (= 10^({k_det}/4), pinned) for at most {det_max_iter} more "
            f"({DETECT_MARGIN}× the worst of {len(infeasible_variants(red))} infeasible variants: {det_worst}).\n",
            f"//! Sizes: nnz(P̄) = {nnz_p}, nnz(Ā) = {nnz_a}, nnz(L) = {nnz_l}, K = {k}.\n",
            f"//! Operation count: ≈{iter_ops} multiply-adds per ADMM iteration (KKT solve "
            f"2·nnz(L) + K), ≈{check_ops} per termination check;\n",
            f"//! bound update {mi * nf} (G·b), recovery {n * (nr + nf)} (X·b + Z·ξ).\n",
        ]
    out.append("\n")
    if mi:
        out.append("use linalg::{Real, Vector3};\n"
                   "use planning::minsnap::{KktOf, PlanError, Problem, ReducedOf};\n")
    else:
        out.append("use linalg::{Real, Vector3};\nuse planning::minsnap::{KktOf, PlanError, Problem};\n")
    if mi:
        out.append("use planning::minsnap::admm::{\n    f32_table, Detect, GenScalar, Index, QpData, Settings,\n};\n")
        out.append("use planning::minsnap::reduced::Reduction;\n")
    else:
        out.append("use planning::minsnap::admm::Index;\n")
    out.append("\n")
    out.append(f"/// Decision variables per axis.\npub const N: usize = {n};\n")
    out.append(f"/// Constraint rows.\npub const M: usize = {m};\n")
    out.append(f"/// Prescribed-value rows (the right-hand side b of the equalities).\npub const NF: usize = {nf};\n")
    out.append(f"/// Reduced variables (null-space dimension of the equalities).\npub const NR: usize = {nr};\n")
    out.append(f"/// Inequality rows.\npub const MI: usize = {mi};\n")
    out.append(f"/// KKT dimension of the reduced QP, NR + MI.\npub const K: usize = {nr + mi};\n")
    out.append(f"/// Pieces.\npub const PIECES: usize = {len(qp.durations)};\n")
    # The solver types, sized by the compiler from the constants above (no sum spelled).
    out.append("/// The KKT solver of the full problem (storage N + M, derived).\n"
               "pub type Kkt<T> = KktOf<T, N, M>;\n")
    if mi:
        out.append("/// The reduced solver of this structure (ADMM storage NR + MI, derived).\n"
                   "pub type Solver<'a, T> = ReducedOf<'a, T, N, NF, NR, MI>;\n")
    out.append("\n")
    out.append(build_fn(qp))
    out.append("// The dimensions fit the index type (the nonzero counts do: they are column-pointer\n"
               "// entries, whose literals the compiler checks).\n")
    for x in ("N", "M", "K"):
        out.append(f"const _: () = assert!({x} <= Index::MAX as usize);\n")
    out.append("\n")
    out.append("/// Problem rows holding prescribed values, in the order of `b`.\n")
    out.append(_arr("FIX_ROWS", "Index", red.fixed, hidden=False))
    out.append("/// Problem rows that are inequalities, in reduced-QP row order.\n")
    out.append(_arr("INEQ_ROWS", "Index", red.ine, hidden=False))
    if mi:
        def tables(ty: str) -> str:
            T = ty.upper()
            eps = st["eps_abs"] if ty == "f64" else F32_EPS
            s = ""
            if ty == "f32":
                s += "// The f32 tables: the f64 ones rounded to nearest at compile time.\n"
                _arr = _f32_derived
            else:
                _arr = _arr_f64
            s += _arr(f"P_X_{T}", ty, ws.p_val)
            s += _arr(f"A_X_{T}", ty, ws.a_val)
            s += _arr(f"SCALE_D_{T}", ty, ws.d)
            s += _arr(f"SCALE_E_{T}", ty, ws.e)
            s += _arr(f"SCALE_DINV_{T}", ty, ws.dinv)
            s += _arr(f"SCALE_EINV_{T}", ty, ws.einv)
            s += _arr(f"XMAP_{T}", ty, red.xmap)
            s += _arr(f"ZMAP_{T}", ty, red.zmap)
            s += _arr(f"GMAP_{T}", ty, red.gmap)
            s += _arr(f"L_X_{T}", ty, ws.l_val)
            s += _arr(f"L_DINV_{T}", ty, ws.l_dinv)
            s += _arr(f"RHO_{T}", ty, ws.rho_vec)
            s += _arr(f"RHO_INV_{T}", ty, ws.rho_inv_vec)
            s += _arr(f"DET_L_X_{T}", ty, wd.l_val)
            s += _arr(f"DET_L_DINV_{T}", ty, wd.l_dinv)
            s += _arr(f"DET_RHO_{T}", ty, wd.rho_vec)
            s += _arr(f"DET_RHO_INV_{T}", ty, wd.rho_inv_vec)
            s += f"/// Reduction tables in {ty}.\n"
            s += f"pub static REDUCTION_{T}: Reduction<'static, {ty}> = Reduction {{\n"
            s += "    fix_rows: &FIX_ROWS,\n    ineq_rows: &INEQ_ROWS,\n"
            s += f"    xmap: &XMAP_{T},\n    zmap: &ZMAP_{T},\n    gmap: &GMAP_{T},\n}};\n"
            s += f"/// OSQP data (all axes) in {ty}.\n"
            s += f"pub static DATA_{T}: QpData<'static, {ty}> = QpData {{\n"
            s += "    n: NR,\n    m: MI,\n"
            s += f"    p_colptr: &P_P,\n    p_rowind: &P_I,\n    p_val: &P_X_{T},\n"
            s += f"    a_colptr: &A_P,\n    a_rowind: &A_I,\n    a_val: &A_X_{T},\n"
            s += f"    l_colptr: &L_P,\n    l_rowind: &L_I,\n    l_val: &L_X_{T},\n"
            s += f"    l_dinv: &L_DINV_{T},\n    perm: &PERM,\n"
            s += f"    scale_d: &SCALE_D_{T},\n    scale_e: &SCALE_E_{T},\n"
            s += f"    scale_dinv: &SCALE_DINV_{T},\n    scale_einv: &SCALE_EINV_{T},\n"
            s += f"    c: {fmt(ws.c)},\n    cinv: {fmt(ws.cinv)},\n"
            s += f"    rho_vec: &RHO_{T},\n    rho_inv_vec: &RHO_INV_{T},\n"
            s += "    settings: Settings {\n"
            s += f"        rho: {fmt(rho)},\n        sigma: {fmt(st['sigma'])},\n"
            s += f"        alpha: {fmt(st['alpha'])},\n"
            s += f"        eps_abs: {fmt(eps)},\n        eps_rel: {fmt(eps)},\n"
            s += f"        eps_prim_inf: {fmt(st['eps_prim_inf'])},\n"
            s += f"        eps_dual_inf: {fmt(st['eps_dual_inf'])},\n"
            s += f"        max_iter: {st['max_iter']},\n"
            s += f"        check_termination: {st['check_termination']},\n"
            s += "    },\n"
            s += f"    detect: Some(Detect {{\n        rho: {fmt(rho_det)},\n"
            s += f"        l_val: &DET_L_X_{T},\n        l_dinv: &DET_L_DINV_{T},\n"
            s += f"        rho_vec: &DET_RHO_{T},\n        rho_inv_vec: &DET_RHO_INV_{T},\n"
            s += f"        max_iter: {det_max_iter},\n    }}),\n}};\n"
            return s

        out.append("// Sparsity (shared by both precisions).\n")
        out.append(_arr("P_P", "Index", ws.p_colptr))
        out.append(_arr("P_I", "Index", ws.p_rowind))
        out.append(_arr("A_P", "Index", ws.a_colptr))
        out.append(_arr("A_I", "Index", ws.a_rowind))
        out.append(_arr("L_P", "Index", ws.l_colptr))
        out.append(_arr("L_I", "Index", ws.l_rowind))
        out.append(_arr("PERM", "Index", ws.perm))
        for ty in ("f64", "f32"):
            out.append(tables(ty))
        out.append("\n/// The OSQP data of precision `T` (shared by the three axes).\n")
        out.append("pub fn data<T: GenScalar>() -> &'static QpData<'static, T> {\n")
        out.append("    T::pick(&DATA_F32, &DATA_F64)\n}\n\n")
        out.append("/// The reduction tables of precision `T`.\n")
        out.append("pub fn reduction<T: GenScalar>() -> &'static Reduction<'static, T> {\n")
        out.append("    T::pick_reduction(&REDUCTION_F32, &REDUCTION_F64)\n}\n")
    return "".join(out), fixture(name, qp, red), notes


def fixture(name: str, qp: Qp, red: Reduced) -> str:
    """The cross-check fixtures of one problem: the exact equality-only optimum and, for
    inequality problems, Python OSQP's solution with the generated solver's settings."""
    out = [f"//! Generated by `{GENERATOR}` — DO NOT EDIT (run `python -m rfr_codegen` in codegen/).\n",
           "//!\n",
           f"//! Test fixtures of the problem structure `{name}` (tests/problems/qp_{name}.rs):\n",
           "//! reference values, not solver data. `--check` compares them number by number\n",
           f"//! (within {FIXTURE_RTOL:.0e} of each array's largest entry; iteration counts within "
           f"{FIXTURE_ITER_SLACK}), since\n",
           "//! osqp's compiled iterations may round differently on another architecture.\n\n"]
    out.append(_mat("KKT_X", "Equality-only optimum per axis (exact rational solve, rounded once).",
                    red.x0))
    if red.mi:
        rho = rho_of(PINNED[name][0])
        res = [_osqp(red.pr, red.ar, red.lr[ax], red.ur[ax], rho).solve() for ax in range(3)]
        xs = [[red.x0[ax][i] + sum(red.zmap[i][k] * float(res[ax].x[k]) for k in range(red.nr))
               for i in range(red.n)] for ax in range(3)]
        out.append(_mat("OSQP_XI", "Python OSQP reduced solution ξ per axis (same data and settings, f64).",
                        [[float(v) for v in r.x] for r in res]))
        out.append(_mat("OSQP_X", "Python OSQP full solution x = X·b + Z·ξ per axis.", xs))
        out.append("/// Python OSQP iterations per axis.\n")
        out.append(f"pub static OSQP_ITER: [u32; 3] = [{', '.join(str(r.info.iter) for r in res)}];\n")
        costs = []
        for x in xs:
            px = [sum(red.p[i][j] * Fraction(x[j]) for j in range(red.n) if red.p[i][j]) for i in range(red.n)]
            costs.append(ex.f64(sum(Fraction(x[i]) * px[i] for i in range(red.n)) / 2))
        out.append("/// ∫‖snap‖² dt of the Python OSQP solution per axis (exact ½ xᵀPx, rounded).\n")
        out.append(f"pub static OSQP_COST: [f64; 3] = [{', '.join(fmt(c) for c in costs)}];\n")
    return "".join(out)


PROBLEMS = [("course", course), ("slalom", slalom)]


def _wrap_docs(text: str, width: int = 100) -> str:
    """Every `//!` line longer than `width` characters broken at spaces."""
    out = []
    for line in text.split("\n"):
        while line.startswith("//! ") and len(line) > width and " " in line[4:width]:
            cut = line.rindex(" ", 4, width)
            out.append(line[:cut])
            line = "//! " + line[cut + 1:]
        out.append(line)
    return "\n".join(out)


def generate() -> dict:
    """{path: text} of the solver data (byte-compared) and {path: Fixture} of the test
    fixtures (compared number by number)."""
    files: dict = {}
    mods = []
    notes = []
    for name, make in PROBLEMS:
        text, fix, nt = emit(name, make(), make.__doc__)
        text, fix = _wrap_docs(text), _wrap_docs(fix)
        files[f"{OUT_DIR}/qp_{name}.rs"] = text
        files[f"{FIXTURE_DIR}/qp_{name}.rs"] = Fixture(fix, FIXTURE_RTOL, FIXTURE_ITER_SLACK)
        notes += [f"qp_{name}: {x}" for x in nt]
        mods.append(name)
    mod = (f"//! Generated by `{GENERATOR}` — DO NOT EDIT.\n//!\n"
           "//! Minimum-snap QP data (scaled reduced QP and its KKT factor) per problem structure:\n"
           "//! test and benchmark problems (benches/qp-problems includes the same files).\n"
           "#![allow(dead_code)]\n\n")
    for name in mods:
        mod += f"/// Problem structure `{name}`.\n#[rustfmt::skip]\npub mod qp_{name};\n"
    files[f"{OUT_DIR}/mod.rs"] = mod
    fmod = (f"//! Generated by `{GENERATOR}` — DO NOT EDIT.\n//!\n"
            "//! Cross-check fixtures of the generated QP structures (reference values for tests).\n"
            "#![allow(dead_code)]\n\n")
    for name in mods:
        fmod += f"#[rustfmt::skip]\npub mod qp_{name};\n"
    files[f"{FIXTURE_DIR}/mod.rs"] = fmod
    for nt in notes:
        print(f"note  {nt}")
    return files


# Directories this generator owns: every file in them must be one it writes.
OWNED_DIRS = [OUT_DIR, FIXTURE_DIR]
