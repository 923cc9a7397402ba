"""rfr code generators: sympy (MEKF) and exact arithmetic + osqp (planner QP) -> Rust.

Each generator module exposes ``generate()``, mapping a path relative to the repository
root (e.g. ``estimators/src/generated/mekf_predict.rs``) to the file's full text (compared
byte for byte) or to a ``Fixture`` (test reference values, compared number by number), and
may list ``OWNED_DIRS``: folders in which every file must be one it writes.
``python -m rfr_codegen`` writes them; ``--check`` regenerates into memory and fails if a
committed file differs or an owned folder holds a file no generator writes.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

# A number as the emitters print it (shortest round-trip repr, or an integer).
_NUM = re.compile(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?")
_STATIC = re.compile(r"pub static (\w+): [^=]*= \[(.*?)\];\n", re.S)


@dataclass(frozen=True)
class Fixture:
    """A generated file of reference values whose numbers may differ in their last bits
    between machines (results of a compiled solver's iterations): text outside the
    arrays must be equal, floats within ``rtol`` of their array's largest entry, integers
    within ``int_slack``."""

    text: str
    rtol: float
    int_slack: int

    def differences(self, committed: str) -> list[str]:
        """Why ``committed`` is not this fixture up to its tolerances (empty if it is)."""
        new, old = _STATIC.findall(self.text), _STATIC.findall(committed)
        skeleton = _STATIC.sub(lambda m: f"pub static {m.group(1)} = [..];\n", self.text)
        if skeleton != _STATIC.sub(lambda m: f"pub static {m.group(1)} = [..];\n", committed):
            return ["text outside the arrays differs"]
        out = []
        for (name, body), (oname, obody) in zip(new, old):
            a, b = _NUM.findall(body), _NUM.findall(obody)
            if name != oname or len(a) != len(b):
                out.append(f"{name}: shape differs")
                continue
            if all(re.fullmatch(r"-?\d+", x) for x in a + b):
                worst = max((abs(int(x) - int(y)) for x, y in zip(a, b)), default=0)
                if worst > self.int_slack:
                    out.append(f"{name}: integers differ by {worst} (> {self.int_slack})")
                continue
            fa, fb = [float(x) for x in a], [float(x) for x in b]
            scale = max((abs(v) for v in fb), default=0.0) or 1.0
            dev = max((abs(x - y) for x, y in zip(fa, fb)), default=0.0) / scale
            if dev > self.rtol:
                out.append(f"{name}: differs by {dev:.2e} of its largest entry (> {self.rtol:.0e})")
        return out
