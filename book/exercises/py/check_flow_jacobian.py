"""Check of exercise 4b (flow_jacobian.py) against rfr's own derivation.

    .venv/bin/python book/exercises/py/check_flow_jacobian.py              # your answer
    .venv/bin/python book/exercises/py/check_flow_jacobian.py --reference  # rfr's (must pass)

Exit status 0 when every entry equals the generator's (symbolically), 1 otherwise.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "codegen"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import sympy as sp  # noqa: E402
from rfr_codegen import mekf  # noqa: E402


def reference_row() -> list[sp.Expr]:
    """The row that codegen/rfr_codegen/mekf.py generates into mekf_flow.rs (flow_x)."""
    fx = mekf.flow_functions()[0]
    jac = {name: expr for name, expr in fx.outputs if name.startswith("jac[")}
    return [jac[f"jac[{i}]"] for i in range(9)]


def main() -> int:
    if "--reference" in sys.argv[1:]:
        got = reference_row()
    else:
        import flow_jacobian

        try:
            got = flow_jacobian.flow_x_row()
        except NotImplementedError as e:
            print(f"check failed: not implemented ({e})")
            return 1
    want = reference_row()
    if len(got) != 9:
        print(f"check failed: {len(got)} entries, want 9 (px … d2)")
        return 1
    bad = [
        (mekf.STATE[i], g, w)
        for i, (g, w) in enumerate(zip(got, want))
        if sp.simplify(sp.sympify(g) - w) != 0
    ]
    for name, g, w in bad:
        print(f"check failed: ∂h_x/∂{name} = {g}, want {w}")
    if bad:
        return 1
    print("flow Jacobian: all 9 entries equal rfr's derivation")
    return 0


if __name__ == "__main__":
    sys.exit(main())
