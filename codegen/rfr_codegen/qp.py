"""Minimum-snap QP data for the embedded OSQP solver in ``planning``.

For each problem structure below (piece durations + constraint pattern) this module

1. builds the QP exactly like ``planning::minsnap::Problem`` (Bernstein control points,
   degree 7, rows in builder-call order; a Rust test compares the matrices);
2. hands it to the osqp Python package (1.x) and lets OSQP do its setup: Ruiz
   equilibration (D, E, c), the ρ vector (10³ρ on equality rows), and the permuted
   LDLᵀ factorisation (AMD + QDLDL) of the KKT matrix ``[P̄+σI, Āᵀ; Ā, −diag(ρ)⁻¹]``;
3. runs OSQP's own C code generator (``OSQP.codegen``, embedded mode 1 = vector
   updates) into a temporary folder and reads the numbers back from the emitted
   ``workspace.c`` — so the Rust tables are literally what OSQP's C codegen writes
   (scaled P̄, Ā, D, E, c, ρ vectors, L, D⁻¹ and the permutation, settings);
4. chooses ρ: OSQP's embedded code never adapts ρ, so the generator sweeps ρ over a
   log grid (adaptive_rho off, the generated tolerances) and keeps the one with the
   fewest iterations summed over the x, y, z solves;
5. emits a second factor at a larger ρ for the infeasibility-detection phase of the Rust
   solver (``choose_rho_detect``: fewest iterations to OSQP's δy certificate on a family
   of infeasible variants of the problem), because the iterations to a certificate grow
   like 1/ρ and the fast-solving ρ is small;
6. solves each axis with Python OSQP (same settings, f64) and stores the solutions and
   iteration counts as the fixture of the Rust cross-check test.

Output: ``planning/src/generated/qp_<name>.rs`` and ``planning/src/generated/mod.rs``.
Deterministic: fixed inputs, no timestamps, shortest round-trip float printing.
"""

from __future__ import annotations

import math
import re
import tempfile
from dataclasses import dataclass, field

import numpy as np
import osqp
import scipy.linalg as sl
import scipy.sparse as sp

GENERATOR = "codegen/rfr_codegen/qp.py"
OUT_DIR = "planning/src/generated"
DEG = 7
NC = DEG + 1
INFTY = 1e30
G = 9.81

# ---------------------------------------------------------------------------------------
# The QP (mirror of planning/src/minsnap/{basis,problem}.rs)
# ---------------------------------------------------------------------------------------


def bernstein(m: int, tau: float) -> np.ndarray:
    b = np.zeros(NC)
    b[0] = 1.0
    s = 1.0 - tau
    for d in range(1, m + 1):
        for k in range(d, 0, -1):
            b[k] = s * b[k] + tau * b[k - 1]
        b[0] = s * b[0]
    return b


def derivative_row(tau: float, r: int) -> np.ndarray:
    w = np.zeros(NC)
    if r > DEG:
        return w
    m = DEG - r
    b = bernstein(m, tau)
    f = math.perm(DEG, r)
    for k in range(m + 1):
        for j in range(r + 1):
            w[k + j] += f * (-1) ** (r - j) * math.comb(r, j) * b[k]
    return w


def snap_hessian_unit() -> np.ndarray:
    d = np.zeros((4, NC))
    for k in range(4):
        for j in range(5):
            d[k, k + j] = (-1) ** (4 - j) * math.comb(4, j)
    g = np.array(
        [[math.comb(3, k) * math.comb(3, l) / (7 * math.comb(6, k + l)) for l in range(4)] for k in range(4)]
    )
    f = math.perm(DEG, 4)
    return f * f * (d.T @ g @ d)


@dataclass
class Qp:
    """Rows shared by x, y, z: (kind, dense coefficient row, lower[3], upper[3])."""

    durations: list[float]
    calls: list[str] = field(default_factory=list)  # Rust builder calls, replayed in build()
    fixed_rows: list[int] = field(default_factory=list)
    rows: list[tuple[str, np.ndarray, list[float], list[float]]] = field(default_factory=list)

    @property
    def n(self) -> int:
        return NC * len(self.durations)

    def time_row(self, piece: int, tau: float, order: int) -> np.ndarray:
        w = np.zeros(self.n)
        w[piece * NC : (piece + 1) * NC] = derivative_row(tau, order) / self.durations[piece] ** order
        return w

    def add_continuity(self, max_order: int) -> None:
        self.calls.append(f"p.add_continuity({max_order})?;")
        for knot in range(1, len(self.durations)):
            for r in range(max_order + 1):
                w = self.time_row(knot - 1, 1.0, r) - self.time_row(knot, 0.0, r)
                self.rows.append(("eq", w, [0.0] * 3, [0.0] * 3))

    def _fix(self, knot: int, order: int, v: list[float]) -> None:
        piece, tau = (0, 0.0) if knot == 0 else (knot - 1, 1.0)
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
            tau = (s + 1) / (samples + 1)
            self.rows.append(("ineq", self.time_row(piece, tau, order), list(lo), list(hi)))

    def corridor(self, piece: int, samples: int, lo, hi) -> None:
        self._bounds(f"p.corridor({piece}, {samples}, {vec3(lo)}, {vec3(hi)})?;", piece, samples, 0, lo, hi)

    def velocity_bound(self, piece: int, samples: int, vmax) -> None:
        c = f"p.velocity_bound({piece}, {samples}, {vec3(vmax)})?;"
        self._bounds(c, piece, samples, 1, [-v for v in vmax], vmax)

    def acceleration_bound(self, piece: int, samples: int, amax) -> None:
        c = f"p.acceleration_bound({piece}, {samples}, {vec3(amax)})?;"
        self._bounds(c, piece, samples, 2, [-v for v in amax], amax)

    def matrices(self):
        n = self.n
        p = np.zeros((n, n))
        h = snap_hessian_unit()
        for i, t in enumerate(self.durations):
            p[i * NC : (i + 1) * NC, i * NC : (i + 1) * NC] = 2.0 * h / t**7
        a = np.array([r[1] for r in self.rows])
        lo = np.array([[max(r[2][ax], -INFTY) for r in self.rows] for ax in range(3)])
        hi = np.array([[min(r[3][ax], INFTY) for r in self.rows] for ax in range(3)])
        return p, a, lo, hi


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
        q.fix(knot, 2, [0.0, -G * math.tan(math.radians(roll)), 0.0])
    for piece in range(8):
        x0 = 0.5 * piece - 0.1
        q.corridor(piece, 3, [x0, -SLALOM_HALF_WIDTH, 0.95], [x0 + 0.7, SLALOM_HALF_WIDTH, 1.05])
        q.velocity_bound(piece, 3, [SLALOM_VMAX_X, 2.0, 0.5])
    return q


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
# f32 tables use looser tolerances: the residuals of an f32 iteration floor near
# ε_f32 · ‖Ā‖·‖x̄‖ · κ ≈ 1e-5 relative on these problems (measured), so 1e-5 is not reached
# reliably; 1e-4 on the residuals still puts the cost within ≈1e-5 relative of the optimum.
F32_EPS = 1e-4
RHO_GRID = [10.0 ** (k / 4.0) for k in range(-16, 9)]  # 1e-4 … 1e2
# Infeasibility-detection phase (planning::minsnap::admm::Detect): a second factor at a
# larger ρ. With fixed ρ, OSQP needs ∝ 1/ρ iterations until δy certifies infeasibility
# (slalom QP, a corridor box out of reach: 23 690 iterations at ρ = 1e-3, 240 at 0.1,
# 30–300 for ρ ≥ 0.3, measured with this package). choose_rho_detect() picks ρ from this
# grid on a family of infeasible variants of the problem; the phase may take twice the
# worst count of that family.
RHO_DETECT_GRID = [10.0 ** (k / 4.0) for k in range(-4, 9)]  # 0.1 … 100
DETECT_MARGIN = 2


def _setup(p, a, lo, hi, rho):
    s = osqp.OSQP()
    s.setup(sp.csc_matrix(np.triu(p)), np.zeros(p.shape[0]), sp.csc_matrix(a), lo, hi, rho=rho, **SETTINGS)
    return s


def choose_rho(p, a, los, his) -> float:
    """One ρ for all axes: the fewest iterations in the worst axis, then in total (ties:
    the smaller ρ)."""
    best = None
    for rho in RHO_GRID:
        rs = [_setup(p, a, lo, hi, rho).solve() for lo, hi in zip(los, his)]
        if any(r.info.status != "solved" for r in rs):
            continue
        key = (max(r.info.iter for r in rs), sum(r.info.iter for r in rs))
        if best is None or key < best[0]:
            best = (key, rho)
    if best is None:
        raise RuntimeError("no rho in the grid solves the problem")
    return best[1]


def infeasible_variants(lo, hi, ine, mi: int):
    """Per piece and axis, the bounds with the middle corridor sample of that piece moved
    2–3 m beyond its upper bound: unreachable within 0.15 s of the lane under the
    velocity bounds (Clarabel certifies such cases infeasible in the Rust test)."""
    out = []
    corridor = [k for k in range(mi)]
    for ax in range(3):
        for k in corridor[1::6]:  # rows per piece: 3 corridor samples, 3 velocity samples
            l = lo[ax][ine].copy()
            u = hi[ax][ine].copy()
            l[k], u[k] = u[k] + 2.0, u[k] + 3.0
            out.append((ax, l, u))
    return out


def choose_rho_detect(p, a, variants) -> tuple[float, int]:
    """ρ of the detection phase: the fewest iterations to a primal-infeasibility
    certificate in the worst variant (cold start). Returns (ρ, worst iterations)."""
    best = None
    for rho in RHO_DETECT_GRID:
        worst = 0
        for l, u in variants:
            s = osqp.OSQP()
            st = dict(SETTINGS, max_iter=5000)
            s.setup(sp.csc_matrix(np.triu(p)), np.zeros(p.shape[0]), sp.csc_matrix(a), l, u, rho=rho, **st)
            r = s.solve()
            worst = max(worst, r.info.iter if r.info.status == "primal infeasible" else 10**9)
        if best is None or worst < best[1]:
            best = (rho, worst)
    if best is None or best[1] >= 10**9:
        raise RuntimeError("no detection rho certifies every infeasible variant")
    return best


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
        arrays[name[3:]] = np.array([float(v) if kind == "Float" else int(v) for v in vals])
    m = _SCALING.search(text)
    arrays["c"] = float(m.group(1))
    arrays["cinv"] = float(m.group(2))
    return arrays


def _arr(name: str, ty: str, vals, hidden: bool = True) -> str:
    vals = list(np.asarray(vals).ravel())
    if ty == "usize":
        body = ", ".join(str(int(v)) for v in vals)
    else:
        body = ", ".join(fmt(v) for v in vals)
    h = "#[doc(hidden)]\n" if hidden else ""
    return f"{h}pub static {name}: [{ty}; {len(vals)}] = [{body}];\n"


def _mat(name: str, doc: str, m: np.ndarray) -> str:
    rows = ", ".join("[" + ", ".join(fmt(v) for v in r) + "]" for r in m)
    return f"/// {doc}\npub static {name}: [[f64; {m.shape[1]}]; {m.shape[0]}] = [{rows}];\n"


def reduce(qp: Qp):
    """Eliminate the equalities: x = X b_fix + Z ξ with X the KKT solution map of the
    equality-only problem and Z an orthonormal null-space basis of A_eq."""
    p, a, lo, hi = qp.matrices()
    n = p.shape[0]
    eq = [i for i, r in enumerate(qp.rows) if r[0] == "eq"]
    # the value of a continuity row is always 0: only "fixed" rows feed x0
    fixed = [i for i, r in enumerate(qp.rows) if r[0] == "eq" and i in qp.fixed_rows]
    ine = [i for i, r in enumerate(qp.rows) if r[0] == "ineq"]
    ae = a[eq]
    me = len(eq)
    kkt = np.block([[p, ae.T], [ae, np.zeros((me, me))]])
    sel = np.zeros((me, len(fixed)))
    for j, i in enumerate(fixed):
        sel[eq.index(i), j] = 1.0
    xmap = np.linalg.solve(kkt, np.vstack([np.zeros((n, len(fixed))), sel]))[:n]
    z = sl.null_space(ae)
    # deterministic sign: largest-magnitude entry of each column positive
    for j in range(z.shape[1]):
        k = int(np.argmax(np.abs(z[:, j])))
        if z[k, j] < 0:
            z[:, j] = -z[:, j]
    return p, a, lo, hi, eq, fixed, ine, xmap, z


def emit(name: str, qp: Qp, doc: str) -> str:
    p, a, lo, hi, eq, fixed, ine, xmap, z = reduce(qp)
    n, m = p.shape[0], a.shape[0]
    x0 = [xmap @ lo[ax][fixed] for ax in range(3)]
    st = SETTINGS
    out = []
    out.append(f"//! Generated by `{GENERATOR}` — DO NOT EDIT (run `python -m rfr_codegen` in codegen/).\n")
    out.append("//!\n")
    for line in doc.strip().splitlines():
        out.append(f"//! {line.strip()}\n")
    out.append("//!\n")
    out.append(f"//! Inputs: durations {qp.durations}; {n} variables per axis, {m} rows "
               f"({len(eq)} equalities, of them {len(fixed)} prescribed values; {len(ine)} inequalities).\n")
    nr = z.shape[1]
    mi = len(ine)
    info = {}
    if mi:
        pr = z.T @ p @ z
        pr = 0.5 * (pr + pr.T)
        ar = a[ine] @ z
        g = a[ine] @ xmap
        lr = [lo[ax][ine] - a[ine] @ x0[ax] for ax in range(3)]
        ur = [hi[ax][ine] - a[ine] @ x0[ax] for ax in range(3)]
        rho = choose_rho(pr, ar, lr, ur)
        rhos = [rho] * 3
        ws = [read_codegen(_setup(pr, ar, lr[ax], ur[ax], rho)) for ax in range(3)]
        variants = [(l - a[ine] @ x0[ax], u - a[ine] @ x0[ax])
                    for ax, l, u in infeasible_variants(lo, hi, ine, mi)]
        rho_det, det_worst = choose_rho_detect(pr, ar, variants)
        det_max_iter = DETECT_MARGIN * det_worst
        wd = read_codegen(_setup(pr, ar, lr[0], ur[0], rho_det))
        # the detection factor shares the main factor's pattern, permutation and scaling
        for key in ("linsys_L_p", "linsys_L_i", "linsys_P", "scaling_D_val", "scaling_E_val", "c"):
            assert np.array_equal(wd[key], ws[0][key]), f"{key} differs between the two factors"
        res = [_setup(pr, ar, lr[ax], ur[ax], rho).solve() for ax in range(3)]
        # One factor serves all axes: the setup (scaling, ρ vector, factor) must not
        # depend on which axis' bounds it saw.
        for ax in range(3):
            for key in ws[0]:
                if key.startswith(("data_P", "data_A", "scaling", "linsys_L", "linsys_Dinv", "linsys_P",
                                   "work_rho")) or key in ("c", "cinv"):
                    assert np.array_equal(ws[ax][key], ws[0][key]), f"{key} differs between axes"
        nnz_p, nnz_a = len(ws[0]["data_P_csc_x"]), len(ws[0]["data_A_csc_x"])
        nnz_l = [len(ws[0]["linsys_L_x"])]
        k = nr + mi
        iter_ops = 2 * max(nnz_l) + k + 6 * nr + 8 * mi
        check_ops = 4 * nnz_a + 2 * nnz_p + 6 * k
        out.append(f"//! Reduced QP (equalities eliminated, x = X·b + Z·ξ): {nr} variables ξ, {mi} rows.\n")
        out.append(f"//! osqp {osqp.__version__} setup + C codegen (embedded mode 1); ρ = "
                   f"{fmt(rho)} for all axes (fewest iterations of a {len(RHO_GRID)}-point sweep); "
                   f"σ = {fmt(st['sigma'])}, α = {fmt(st['alpha'])}, ε_abs = ε_rel = {fmt(st['eps_abs'])} "
                   f"(f32 tables: {fmt(F32_EPS)}), "
                   f"check every {st['check_termination']}, at most {st['max_iter']} iterations; "
                   f"infeasibility-detection factor at ρ = {fmt(rho_det)} for at most {det_max_iter} more "
                   f"({DETECT_MARGIN}× the worst of {len(variants)} infeasible variants: {det_worst}).\n")
        out.append(f"//! Sizes: nnz(P̄) = {nnz_p}, nnz(Ā) = {nnz_a}, nnz(L) = {nnz_l}, K = {k}.\n")
        out.append(f"//! Operation count: ≈{iter_ops} multiply-adds per ADMM iteration (KKT solve "
                   f"2·nnz(L) + K), ≈{check_ops} per termination check; bound update "
                   f"{mi * len(fixed)} (G·b), recovery {n * (nr + len(fixed))} (X·b + Z·ξ).\n")
        out.append(f"//! Python OSQP iterations at generation (x, y, z): {', '.join(str(r.info.iter) for r in res)}.\n")
    out.append("\n")
    out.append("use crate::minsnap::{PlanError, Problem};\nuse linalg::{Real, Vector3};\n")
    if mi:
        out.append("use crate::minsnap::admm::{Detect, GenScalar, QpData, Settings};\n")
        out.append("use crate::minsnap::reduced::Reduction;\n")
    out.append("\n")
    out.append(f"/// Decision variables per axis.\npub const N: usize = {n};\n")
    out.append(f"/// Constraint rows.\npub const M: usize = {m};\n")
    out.append(f"/// Prescribed-value rows (the right-hand side b of the equalities).\npub const NF: usize = {len(fixed)};\n")
    out.append(f"/// Reduced variables (null-space dimension of the equalities).\npub const NR: usize = {nr};\n")
    out.append(f"/// Inequality rows.\npub const MI: usize = {mi};\n")
    out.append(f"/// KKT dimension of the reduced QP, NR + MI.\npub const K: usize = {nr + mi};\n")
    out.append(f"/// Pieces.\npub const PIECES: usize = {len(qp.durations)};\n\n")
    out.append("/// The problem this data was generated for (the same builder calls as the generator).\n")
    out.append("pub fn build<T: Real>() -> Result<Problem<T, N, M>, PlanError> {\n")
    out.append("    let d = [" + ", ".join(f"T::from_f64({fmt(t)})" for t in qp.durations) + "];\n")
    out.append("    let mut p = Problem::new(&d)?;\n")
    for c in qp.calls:
        c = re.sub(r"Vector3::new\(([^)]*)\)", lambda mm: "Vector3::new(" + ", ".join(
            f"T::from_f64({x.strip()})" for x in mm.group(1).split(",")) + ")", c)
        out.append(f"    {c}\n")
    out.append("    Ok(p)\n}\n\n")
    out.append("/// Problem rows holding prescribed values, in the order of `b`.\n")
    out.append(_arr("FIX_ROWS", "usize", fixed, hidden=False))
    out.append("/// Problem rows that are inequalities, in reduced-QP row order.\n")
    out.append(_arr("INEQ_ROWS", "usize", ine, hidden=False))
    out.append(_mat("KKT_X", "Equality-only solution per axis (numpy KKT solve, f64): the cross-check fixture.",
                    np.array(x0)))
    if mi:
        def tables(ty: str) -> str:
            T = ty.upper()
            eps = st["eps_abs"] if ty == "f64" else F32_EPS
            s = ""
            s += _arr(f"P_X_{T}", ty, ws[0]["data_P_csc_x"])
            s += _arr(f"A_X_{T}", ty, ws[0]["data_A_csc_x"])
            s += _arr(f"SCALE_D_{T}", ty, ws[0]["scaling_D_val"])
            s += _arr(f"SCALE_E_{T}", ty, ws[0]["scaling_E_val"])
            s += _arr(f"SCALE_DINV_{T}", ty, ws[0]["scaling_Dinv_val"])
            s += _arr(f"SCALE_EINV_{T}", ty, ws[0]["scaling_Einv_val"])
            s += _arr(f"XMAP_{T}", ty, xmap)
            s += _arr(f"ZMAP_{T}", ty, z)
            s += _arr(f"GMAP_{T}", ty, g)
            w = ws[0]
            s += _arr(f"L_X_{T}", ty, w["linsys_L_x"])
            s += _arr(f"L_DINV_{T}", ty, w["linsys_Dinv"])
            s += _arr(f"RHO_{T}", ty, w["work_rho_vec_val"])
            s += _arr(f"RHO_INV_{T}", ty, w["work_rho_inv_vec_val"])
            s += _arr(f"DET_L_X_{T}", ty, wd["linsys_L_x"])
            s += _arr(f"DET_L_DINV_{T}", ty, wd["linsys_Dinv"])
            s += _arr(f"DET_RHO_{T}", ty, wd["work_rho_vec_val"])
            s += _arr(f"DET_RHO_INV_{T}", ty, wd["work_rho_inv_vec_val"])
            s += f"/// Reduction tables in {ty}.\n"
            s += f"pub static REDUCTION_{T}: Reduction<'static, {ty}> = Reduction {{\n"
            s += f"    fix_rows: &FIX_ROWS,\n    ineq_rows: &INEQ_ROWS,\n"
            s += f"    xmap: &XMAP_{T},\n    zmap: &ZMAP_{T},\n    gmap: &GMAP_{T},\n}};\n"
            s += f"/// OSQP data (all axes) in {ty}.\n"
            s += f"pub static DATA_{T}: QpData<'static, {ty}> =\n"
            for ax in range(1):
                w = ws[ax]
                s += "    QpData {\n        n: NR,\n        m: MI,\n"
                s += f"        p_colptr: &P_P,\n        p_rowind: &P_I,\n        p_val: &P_X_{T},\n"
                s += f"        a_colptr: &A_P,\n        a_rowind: &A_I,\n        a_val: &A_X_{T},\n"
                s += f"        l_colptr: &L_P,\n        l_rowind: &L_I,\n        l_val: &L_X_{T},\n"
                s += f"        l_dinv: &L_DINV_{T},\n        perm: &PERM,\n"
                s += f"        scale_d: &SCALE_D_{T},\n        scale_e: &SCALE_E_{T},\n"
                s += f"        scale_dinv: &SCALE_DINV_{T},\n        scale_einv: &SCALE_EINV_{T},\n"
                s += f"        c: {fmt(w['c'])},\n        cinv: {fmt(w['cinv'])},\n"
                s += f"        rho_vec: &RHO_{T},\n        rho_inv_vec: &RHO_INV_{T},\n"
                s += "        settings: Settings {\n"
                s += f"            rho: {fmt(rhos[ax])},\n            sigma: {fmt(st['sigma'])},\n"
                s += f"            alpha: {fmt(st['alpha'])},\n"
                s += f"            eps_abs: {fmt(eps)},\n            eps_rel: {fmt(eps)},\n"
                s += f"            eps_prim_inf: {fmt(st['eps_prim_inf'])},\n"
                s += f"            eps_dual_inf: {fmt(st['eps_dual_inf'])},\n"
                s += f"            max_iter: {st['max_iter']},\n"
                s += f"            check_termination: {st['check_termination']},\n"
                s += "        },\n"
                s += f"        detect: Some(Detect {{\n            rho: {fmt(rho_det)},\n"
                s += f"            l_val: &DET_L_X_{T},\n            l_dinv: &DET_L_DINV_{T},\n"
                s += f"            rho_vec: &DET_RHO_{T},\n            rho_inv_vec: &DET_RHO_INV_{T},\n"
                s += f"            max_iter: {det_max_iter},\n        }}),\n    }};\n"
            return s

        w0 = ws[0]
        out.append("// Sparsity (shared by both precisions).\n")
        out.append(_arr("P_P", "usize", w0["data_P_csc_p"]))
        out.append(_arr("P_I", "usize", w0["data_P_csc_i"]))
        out.append(_arr("A_P", "usize", w0["data_A_csc_p"]))
        out.append(_arr("A_I", "usize", w0["data_A_csc_i"]))
        out.append(_arr("L_P", "usize", w0["linsys_L_p"]))
        out.append(_arr("L_I", "usize", w0["linsys_L_i"]))
        out.append(_arr("PERM", "usize", w0["linsys_P"]))
        for ty in ("f64", "f32"):
            out.append(tables(ty))
        out.append("\n/// The OSQP data of precision `T` (shared by the three axes).\n")
        out.append("pub fn data<T: GenScalar>() -> &'static QpData<'static, T> {\n")
        out.append("    T::pick(&DATA_F32, &DATA_F64)\n}\n\n")
        out.append("/// The reduction tables of precision `T`.\n")
        out.append("pub fn reduction<T: GenScalar>() -> &'static Reduction<'static, T> {\n")
        out.append("    T::pick_reduction(&REDUCTION_F32, &REDUCTION_F64)\n}\n\n")
        out.append(_mat("OSQP_XI", "Python OSQP reduced solution ξ per axis (same data and settings, f64).",
                        np.array([r.x for r in res])))
        out.append(_mat("OSQP_X", "Python OSQP full solution x = X·b + Z·ξ per axis.",
                        np.array([x0[ax] + z @ res[ax].x for ax in range(3)])))
        out.append("/// Python OSQP iterations per axis.\n")
        out.append(f"pub static OSQP_ITER: [u32; 3] = [{', '.join(str(r.info.iter) for r in res)}];\n")
        out.append("/// ∫‖snap‖² dt of the Python OSQP solution per axis.\n")
        costs = [0.5 * (x0[ax] + z @ res[ax].x) @ p @ (x0[ax] + z @ res[ax].x) for ax in range(3)]
        out.append(f"pub static OSQP_COST: [f64; 3] = [{', '.join(fmt(c) for c in costs)}];\n")
    return "".join(out)


def generate() -> dict[str, str]:
    files = {}
    mods = []
    for name, qp, doc in [
        ("course", course(), course.__doc__),
        ("slalom", slalom(), slalom.__doc__),
    ]:
        text = emit(name, qp, doc)
        files[f"{OUT_DIR}/qp_{name}.rs"] = text
        mods.append(name)
    mod = (f"//! Generated by `{GENERATOR}` — DO NOT EDIT.\n//!\n"
           "//! Minimum-snap QP data (OSQP setup and KKT factor) per problem structure.\n")
    mod += "\n"
    for name in mods:
        mod += f"/// Problem structure `{name}`.\n#[rustfmt::skip]\npub mod qp_{name};\n"
    files[f"{OUT_DIR}/mod.rs"] = mod
    return files
