"""Symbolic derivation of the Crazyflie's multiplicative EKF (MEKF) and its Rust code.

Model (Mueller, Hehn, D'Andrea 2015, "Covariance correction step for Kalman filtering with
an attitude", J. Guidance Control Dyn. 40(9); and the same authors' 2015 ICRA paper
"A model-based approach to UWB localization" whose filter the Crazyflie's kalman core
implements):

* error state ``x = (p, v, δ)`` (9): position in the world frame, velocity in the **body**
  frame, attitude error ``δ`` in the body frame, ``R_true = R · exp([δ]×)``;
* the nominal attitude is a quaternion / rotation matrix ``R`` (body → world) kept beside;
* IMU-driven prediction over ``dt`` with specific force ``a`` and rate ``ω`` (body):
  ``p⁺ = p + R (v dt + a dt²/2) − g e_z dt²/2``,
  ``v⁺ = v + dt (a − ω × v − g Rᵀ e_z)``,
  ``R⁺ = R exp([ω dt]×)`` so that ``δ⁺ = exp(−[ω dt]×) δ`` (taken to third order,
  error |ω dt|⁴/24);
* covariance ``P⁺ = F P Fᵀ + diag(q)``; after a measurement update the attitude error is
  moved into ``R`` and ``P`` is mapped by the right Jacobian of SO(3),
  ``G = I − ½[δ]× + ⅙[δ]×²`` (Solà 2017, "Quaternion kinematics for the error-state Kalman
  filter", Eq. 143; second order), the covariance correction of Mueller et al. 2015.

Measurement models (each with its Jacobian H with respect to the 9 error states):

* ToF range ``h = z / R22`` (a downward ranger over flat ground). The firmware instead
  uses ``z / cos(α − 7.5°)`` (half the VL53L1x field of view subtracted from the tilt α,
  clamped at 0) and ignores the attitude part of H; this model is the plain geometric one.
* optical flow (PMW3901), pixels accumulated over ``dt``:
  ``h_x = dt·N/θ·(v_x R22 / z − ω_y)``, ``h_y = dt·N/θ·(v_y R22 / z + ω_x)``, N = 35 px,
  θ = 0.71674 rad. ``z`` is the caller's clamped height (≥ 0.1 m): the caller zeroes
  ``H[2]`` when the clamp is active.
* position (motion capture), three scalar models ``h = p_i``;
* yaw ``h = atan2(R_10, R_00)`` of ``R_true``.

Everything is differentiated at ``δ = 0`` with ``exp([δ]×) ≈ I + [δ]×`` (exact to first
order, which is all a Jacobian needs).
"""

from __future__ import annotations

import sympy as sp

from .rust_printer import Function, render_file

GENERATOR = "codegen/rfr_codegen/mekf.py"
OUT = "estimators/src/generated"
GRAVITY = sp.Float(9.81)  # m/s², as the Crazyflie firmware's GRAVITY_MAGNITUDE
N_PIX = sp.Float(35.0)  # PMW3901 pixels across the field of view
THETA_PIX = sp.Float(0.71674)  # PMW3901 field of view, rad

STATE = ["px", "py", "pz", "vx", "vy", "vz", "d0", "d1", "d2"]


def hat(w):
    return sp.Matrix([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def syms(names: str):
    return sp.symbols(names, real=True)


# Shared symbols -------------------------------------------------------------------------
R = sp.Matrix(3, 3, lambda i, j: sp.Symbol(f"r{i}{j}", real=True))
R_IN = {R[i, j]: f"r.data[{i}][{j}]" for i in range(3) for j in range(3)}
P_ = sp.Matrix(3, 1, syms("px py pz"))
V_ = sp.Matrix(3, 1, syms("vx vy vz"))
D_ = sp.Matrix(3, 1, syms("d0 d1 d2"))
X_ = sp.Matrix.vstack(P_, V_, D_)
X_IN = {X_[i]: f"x.data[{i}][0]" for i in range(9)}
W_ = sp.Matrix(3, 1, syms("wx wy wz"))
W_IN = {W_[i]: f"omega.data[{i}][0]" for i in range(3)}
A_ = sp.Matrix(3, 1, syms("ax ay az"))
A_IN = {A_[i]: f"acc.data[{i}][0]" for i in range(3)}
DT = sp.Symbol("dt", positive=True)
EZ = sp.Matrix([0, 0, 1])
ZERO3 = {d: 0 for d in D_}
R_TRUE = R * (sp.eye(3) + hat(D_))  # first order in δ


def pmat(name: str) -> tuple[sp.Matrix, dict]:
    """Symmetric 9×9 with symbols p_i_j (i ≤ j) read from the upper triangle of `name`."""
    m = sp.zeros(9, 9)
    inputs = {}
    for i in range(9):
        for j in range(i, 9):
            s = sp.Symbol(f"p{i}{j}", real=True)
            m[i, j] = m[j, i] = s
            inputs[s] = f"{name}.data[{i}][{j}]"
    return m, inputs


def upper_stores(name: str, m: sp.Matrix) -> list[tuple[str, sp.Expr]]:
    """Upper triangle of m into `name`, mirrored into the lower triangle (P symmetric)."""
    out = []
    for i in range(9):
        for j in range(i, 9):
            out.append((f"{name}.data[{i}][{j}]", m[i, j]))
    return out


# Prediction ------------------------------------------------------------------------------
def transition() -> sp.Matrix:
    """F = ∂x⁺/∂x at x = (p, v, 0) for the error state."""
    p_t, v_t = P_, V_
    p_next = p_t + R_TRUE * (v_t * DT + A_ * DT**2 / 2) - GRAVITY * EZ * DT**2 / 2
    v_next = v_t + DT * (A_ - W_.cross(v_t) - GRAVITY * R_TRUE.T * EZ)
    th = hat(W_ * DT)
    th2 = (W_.T * W_)[0] * DT**2
    # exp(−[θ]×) to third order: [θ]×³ = −|θ|² [θ]×.
    d_next = (sp.eye(3) - (1 - th2 / 6) * th + th * th / 2) * D_
    x_next = sp.Matrix.vstack(p_next, v_next, d_next)
    return x_next.jacobian(X_).subs(ZERO3)


def predict_functions() -> list[Function]:
    f = transition()
    ins = {**R_IN, **{V_[i]: f"v.data[{i}][0]" for i in range(3)}, **W_IN, **A_IN, DT: "dt"}
    fj = Function(
        name="transition_jacobian",
        doc="State-transition Jacobian F (9×9) of the error state over `dt` (written to `f`).",
        signature="r: &Matrix3<T>, v: &Vector3<T>, omega: &Vector3<T>, acc: &Vector3<T>, "
        "dt: T, f: &mut Matrix9<T>",
        inputs=ins,
        outputs=[(f"f.data[{i}][{j}]", f[i, j]) for i in range(9) for j in range(9)],
    )
    # F P Fᵀ + Q with the non-trivial entries of F as symbols: the product is formed with
    # the structural zeros and ones of F explicit, so they cost nothing after CSE.
    fs = sp.zeros(9, 9)
    outs = []
    for i in range(9):
        for j in range(9):
            e = f[i, j]
            if e.is_Number:
                fs[i, j] = e
            else:
                s = sp.Symbol(f"f{i}{j}", real=True)
                fs[i, j] = s
                outs.append((s, e))
    p, pin = pmat("p")
    qd = [sp.Symbol(f"q{i}", positive=True) for i in range(9)]
    qin = {qd[i]: f"q[{i}]" for i in range(9)}
    pn = fs * p * fs.T + sp.diag(*qd)
    stores = upper_stores("p", pn)
    cov = Function(
        name="predict_covariance",
        doc="Covariance prediction `P ← F P Fᵀ + diag(q)` in place. Reads only the upper\n"
        "triangle of `p` and writes only the upper triangle: the caller mirrors it.",
        signature="r: &Matrix3<T>, v: &Vector3<T>, omega: &Vector3<T>, acc: &Vector3<T>, "
        "dt: T, q: &[T; 9], p: &mut Matrix9<T>",
        inputs={**ins, **pin, **qin},
        outputs=stores,
        pre=outs,
        lazy=True,
    )
    return [fj, cov]


def reset_function() -> Function:
    """P ← G P Gᵀ, G = blockdiag(I₆, I − ½[δ]× + ⅙[δ]×²)."""
    dh = hat(D_)
    g3 = sp.eye(3) - dh / 2 + dh * dh / 6
    g = sp.eye(9)
    g[6:9, 6:9] = g3.applyfunc(sp.expand)
    gs = sp.eye(9)
    outs = {}
    for i in range(6, 9):
        for j in range(6, 9):
            s = sp.Symbol(f"g{i}{j}", real=True)
            gs[i, j] = s
            outs[s] = g[i, j]
    p, pin = pmat("p")
    pn = gs * p * gs.T
    stores = [(pl, e) for pl, e in upper_stores("p", pn) if not (e.is_Symbol and pin.get(e) == pl)]
    return Function(
        name="reset_covariance",
        doc="Covariance correction of the attitude reset, `P ← G P Gᵀ` with the right\n"
        "Jacobian `G = I − ½[δ]× + ⅙[δ]×²` on the attitude block (upper triangle written;\n"
        "the caller mirrors it). Rows/columns of p and v only change through the\n"
        "position/velocity–attitude cross terms.",
        signature="delta: &Vector3<T>, p: &mut Matrix9<T>",
        inputs={**{D_[i]: f"delta.data[{i}][0]" for i in range(3)}, **pin},
        outputs=stores,
        pre=sorted(outs.items(), key=lambda kv: kv[0].name),
    )


# Measurements ----------------------------------------------------------------------------
# ANCHOR: sympy_measurement
def measurement(name: str, doc: str, h: sp.Expr, extra_in: dict, extra_sig: str) -> Function:
    hx = sp.Matrix([h]).jacobian(X_)
    h0 = h.subs(ZERO3)
    outs = [(f"jac[{i}]", sp.simplify(hx[0, i].subs(ZERO3))) for i in range(9)]
    outs.append(("return", h0))
    return Function(
        name=name,
        doc=doc + "\nReturns h(x); writes ∂h/∂x (9, error state) to `jac`.",
        signature=f"x: &Vector9<T>, r: &Matrix3<T>{extra_sig}, jac: &mut [T; 9]",
        inputs={**X_IN, **R_IN, **extra_in},
        outputs=outs,
        returns="T",
    )
# ANCHOR_END: sympy_measurement


def tof_function() -> Function:
    return measurement(
        "tof",
        "ToF range to flat ground along the body z axis: `h = z / R22` (tilt-corrected).",
        P_[2] / R_TRUE[2, 2],
        {},
        "",
    )


# ANCHOR: sympy_flow
def flow_functions() -> list[Function]:
    z = sp.Symbol("zc", positive=True)
    k = DT * N_PIX / THETA_PIX
    hx = k * (V_[0] * R_TRUE[2, 2] / z - W_[1])
    hy = k * (V_[1] * R_TRUE[2, 2] / z + W_[0])
    ins = {z: "z", DT: "dt", **W_IN}
    sig = ", omega: &Vector3<T>, z: T, dt: T"
    fx = measurement("flow_x", "Optical flow, x pixels over `dt` (body axes, Mueller 2015).",
                     hx, ins, sig)
    fy = measurement("flow_y", "Optical flow, y pixels over `dt` (body axes, Mueller 2015).",
                     hy, ins, sig)
    # z enters as the clamped height, not the state pz: add the pz dependence by hand.
    for fn, h in ((fx, hx), (fy, hy)):
        fn.outputs[2] = ("jac[2]", sp.simplify(sp.diff(h, z).subs(ZERO3)))
    return [fx, fy]
# ANCHOR_END: sympy_flow


def position_functions() -> list[Function]:
    return [
        measurement(f"position_{ax}", f"Motion-capture position, {ax} (world): `h = p_{ax}`.",
                    P_[i], {}, "")
        for i, ax in enumerate("xyz")
    ]


def yaw_function() -> Function:
    return measurement(
        "yaw",
        "Yaw angle `atan2(R10, R00)` of the attitude (rad, in (−π, π]).",
        sp.atan2(R_TRUE[1, 0], R_TRUE[0, 0]),
        {},
        "",
    )


USES_MEAS = "use linalg::{Matrix3, Real, Vector9};"


def _render(generator, title, inputs, outputs, uses, functions):
    """`render_file` with the unit brackets of the input/output lists escaped (`\\[m\\]`),
    so that rustdoc does not read them as intra-doc links."""
    esc = lambda items: [t.replace("[", "\\[").replace("]", "\\]") for t in items]  # noqa: E731
    return render_file(generator, title, esc(inputs), esc(outputs), uses, functions)


def generate() -> dict[str, str]:
    files = {}
    ns = "estimators/src/generated"
    st = "`x`: error state (p world [m], v body [m/s], δ [rad]), linalg `Vector9`"
    rr = "`r`: nominal rotation body → world (`Matrix3`)"
    files[f"{ns}/mekf_predict.rs"] = _render(
        GENERATOR,
        "MEKF prediction: state-transition Jacobian and covariance prediction.",
        [rr, "`v`: body velocity [m/s]", "`omega`: body rate [rad/s]",
         "`acc`: specific force, body [m/s²]", "`dt`: step [s]",
         "`q`: diagonal process noise added after the propagation",
         "`p`: covariance (upper triangle read)", "constant g = 9.81 m/s²"],
        ["`f`: F (9×9)", "`p`: F P Fᵀ + diag(q), upper triangle"],
        "use linalg::{Matrix3, Matrix9, Real, Vector3};",
        predict_functions(),
    )
    files[f"{ns}/mekf_reset.rs"] = _render(
        GENERATOR,
        "MEKF attitude-reset covariance correction (Mueller, Hehn, D'Andrea 2015).",
        ["`delta`: attitude error being moved into the quaternion [rad]",
         "`p`: covariance (upper triangle read)"],
        ["`p`: G P Gᵀ, upper triangle"],
        "use linalg::{Matrix9, Real, Vector3};",
        [reset_function()],
    )
    files[f"{ns}/mekf_tof.rs"] = _render(
        GENERATOR, "MEKF measurement model: ToF range (VL53L1x).", [st, rr],
        ["h [m]", "`jac`: ∂h/∂x"], USES_MEAS, [tof_function()])
    files[f"{ns}/mekf_flow.rs"] = _render(
        GENERATOR, "MEKF measurement model: optical flow (PMW3901), x and y.",
        [st, rr, "`omega`: body rate [rad/s]", "`z`: height clamped ≥ 0.1 m [m]",
         "`dt`: flow integration time [s]", "constants N = 35 px, θ = 0.71674 rad"],
        ["h [pixels over dt]", "`jac`: ∂h/∂x"], "use linalg::{Matrix3, Real, Vector3, Vector9};",
        flow_functions())
    files[f"{ns}/mekf_position.rs"] = _render(
        GENERATOR, "MEKF measurement model: motion-capture position (three scalars).", [st, rr],
        ["h [m]", "`jac`: ∂h/∂x"], USES_MEAS, position_functions())
    files[f"{ns}/mekf_yaw.rs"] = _render(
        GENERATOR, "MEKF measurement model: yaw.", [st, rr], ["h [rad]", "`jac`: ∂h/∂x"],
        USES_MEAS, [yaw_function()])
    mods = sorted(p.rsplit("/", 1)[1][:-3] for p in files)
    mod_rs = [
        "//! Code generated from the sympy derivation in `codegen/rfr_codegen/mekf.py`.",
        "//!",
        "//! Generated by `codegen/rfr_codegen/mekf.py` — DO NOT EDIT; regenerate with",
        "//! `python -m rfr_codegen` in `codegen/`.",
        "#![allow(clippy::all, unused_variables, non_snake_case)]",
        "",
    ]
    mod_rs += [f"pub mod {m};" for m in mods]
    files[f"{ns}/mod.rs"] = "\n".join(mod_rs) + "\n"
    return files
