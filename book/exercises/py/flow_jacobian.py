"""Exercise 4b: derive the optical-flow Jacobian of the MEKF in sympy.

Fill in ``flow_x_row`` and check it with (from the repository root):

    .venv/bin/python book/exercises/py/check_flow_jacobian.py

The model (Mueller, Hehn, D'Andrea 2015; the Crazyflie's kalman core): over ``dt`` the
PMW3901 counts ``h_x = dt · N/θ · (v_x R22 / z − ω_y)`` pixels, with the body velocity
``v``, the body rate ``ω``, ``R22`` the (3, 3) entry of the true rotation
``R_true = R (I + [δ]×)`` (first order in the attitude error δ), N = 35 px, θ = 0.71674 rad,
and ``z`` the height as the caller clamps it (≥ 0.1 m) — so ∂h/∂p_z is ∂h/∂z.
"""

from __future__ import annotations

import sympy as sp

# The symbols of rfr's derivation (codegen/rfr_codegen/mekf.py): R (3×3 nominal rotation,
# entries r00 … r22), the error state X = (px, py, pz, vx, vy, vz, d0, d1, d2) as P, V, D,
# the body rate W = (wx, wy, wz), DT, the constants N_PIX, THETA_PIX, and hat().
from rfr_codegen.mekf import D_, DT, N_PIX, P_, R, THETA_PIX, V_, W_, X_, hat  # noqa: F401

Z = sp.Symbol("zc", positive=True)  # the clamped height


def flow_x_row() -> list[sp.Expr]:
    """The nine partial derivatives of h_x with respect to (px, py, pz, vx, vy, vz, d0, d1,
    d2), evaluated at δ = 0, as sympy expressions in the symbols above."""
    raise NotImplementedError("exercise 4b: the flow Jacobian")
