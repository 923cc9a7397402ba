"""Print sympy expressions as no_std Rust generic over ``T: Real`` (linalg's scalar trait).

Rules of the emitted code:

* every numeric constant is hoisted once per function as ``let k_<n>: T = T::from_f64(..);``
  (``T::ONE``/``T::ZERO`` are used directly);
* integer powers are expanded into multiplications (``x * x``; a compound base is squared
  with ``Real::sq``), ``x**(1/2)`` is ``x.sqrt()`` — never ``powf``;
* functions go through ``Real`` methods (``y.atan2(x)``, ``x.sin()`` ...), no std floats;
* nothing allocates; inputs are loaded into locals first, outputs are written at the end.

``Function`` collects one Rust function: scalar inputs (name -> Rust access expression),
outputs (Rust place -> sympy expression), and prints it after common-subexpression
elimination, counting the operations of the printed code (adds/subs, muls, divs, calls).
Everything is sorted by stable names so the output is deterministic.
"""

from __future__ import annotations

import dataclasses
import re

import sympy as sp

_FUNCS = {
    sp.sin: "sin",
    sp.cos: "cos",
    sp.tan: "tan",
    sp.exp: "exp",
    sp.log: "ln",
    sp.atan: "atan",
    sp.asin: "asin",
    sp.acos: "acos",
}


@dataclasses.dataclass
class Ops:
    """Operation count of printed code."""

    add: int = 0
    mul: int = 0
    div: int = 0
    call: int = 0

    def __iadd__(self, o: "Ops") -> "Ops":
        self.add += o.add
        self.mul += o.mul
        self.div += o.div
        self.call += o.call
        return self

    def __str__(self) -> str:
        return f"{self.add} add, {self.mul} mul, {self.div} div, {self.call} call"


def _const_name(v: float) -> str:
    s = repr(float(v)).replace("-", "m").replace(".", "p").replace("+", "").replace("e", "e")
    return "k_" + s


class _Printer:
    """Recursive expression printer; returns (text, precedence). Precedence: 3 atom,
    2 product/quotient, 1 sum, 0 leading unary minus."""

    def __init__(self) -> None:
        self.consts: dict[str, float] = {}
        self.ops = Ops()

    def const(self, v: float) -> str:
        if v == 1.0:
            return "T::ONE"
        if v == 0.0:
            return "T::ZERO"
        if v == 2.0:
            return "T::TWO"
        if v == 0.5:
            return "T::HALF"
        name = _const_name(v)
        self.consts[name] = float(v)
        return name

    def paren(self, e: sp.Expr, min_prec: int) -> str:
        s, p = self.expr(e)
        return f"({s})" if p < min_prec else s

    def expr(self, e: sp.Expr) -> tuple[str, int]:
        if e.is_Symbol:
            return e.name, 3
        if e.is_Number:
            v = float(e)
            if v < 0:
                return "-" + self.const(-v), 0
            return self.const(v), 3
        if e.is_Add:
            return self.add(e)
        if e.is_Mul:
            return self.mul(e)
        if e.is_Pow:
            return self.mul(e, [e])
        if isinstance(e, sp.atan2):
            y, x = e.args
            self.ops.call += 1
            return f"{self.paren(y, 3)}.atan2({self.expr(x)[0]})", 3
        for f, name in _FUNCS.items():
            if isinstance(e, f):
                self.ops.call += 1
                return f"{self.paren(e.args[0], 3)}.{name}()", 3
        raise NotImplementedError(f"cannot print {type(e).__name__}: {e}")

    @staticmethod
    def _split_sign(t: sp.Expr) -> tuple[bool, sp.Expr]:
        c, rest = t.as_coeff_Mul()
        if c.is_Number and c < 0:
            return True, (-c) * rest
        return False, t

    def add(self, e: sp.Expr) -> tuple[str, int]:
        terms = sorted(e.args, key=sp.default_sort_key)
        signed = [self._split_sign(t) for t in terms]
        # Start with a positive term when there is one.
        signed.sort(key=lambda st: st[0])
        out = ""
        for k, (neg, t) in enumerate(signed):
            s = self.paren(t, 2)
            if k == 0:
                out = ("-" + s) if neg else s
            else:
                self.ops.add += 1
                out += (" - " if neg else " + ") + s
        return out, 1

    def _factor(self, b: sp.Expr, n: int) -> tuple[str, int]:
        """b**n for a positive integer n, printed as products; returns (text, n_mul)."""
        if n == 1:
            return self.paren(b, 3 if not b.is_Symbol else 3), 0
        if b.is_Symbol:
            return " * ".join([b.name] * n), n - 1
        inner = self.paren(b, 3)
        if n == 2:
            return f"{inner}.sq()", 1
        return " * ".join([f"{inner}.sq()"] * (n // 2) + ([inner] if n % 2 else [])), n - 1

    def mul(self, e: sp.Expr, factors: list | None = None) -> tuple[str, int]:
        coeff = sp.Integer(1)
        num: list[tuple[str, int]] = []
        den: list[tuple[str, int]] = []
        args = sorted(e.args if factors is None else factors, key=sp.default_sort_key)
        for a in args:
            if a.is_Number:
                coeff *= a
                continue
            if a.is_Pow:
                b, x = a.args
                if x.is_Integer:
                    n = int(x)
                    (num if n > 0 else den).append(self._factor(b, abs(n)))
                    continue
                if x == sp.Rational(1, 2) or x == sp.Rational(-1, 2):
                    self.ops.call += 1
                    s = f"{self.paren(b, 3)}.sqrt()"
                    (num if x > 0 else den).append((s, 0))
                    continue
                raise NotImplementedError(f"power {x} (use integer or 1/2 powers)")
            num.append((self.paren(a, 2), 0))
        neg = coeff < 0
        c = abs(coeff)
        parts = []
        if c != 1:
            parts.append(self.const(float(c)))
        parts += [s for s, _ in num]
        self.ops.mul += sum(m for _, m in num) + max(len(parts) - 1, 0)
        text = " * ".join(parts) if parts else "T::ONE"
        prec = 2 if len(parts) > 1 else 3
        if den:
            self.ops.div += 1
            self.ops.mul += sum(m for _, m in den) + len(den) - 1
            dtext = " * ".join(s for s, _ in den)
            wrapped = dtext.startswith("(") and dtext.endswith(")") and len(den) == 1
            if len(den) > 1 or (" " in dtext and not wrapped):
                dtext = f"({dtext})"
            text = f"{text} / {dtext}"
            prec = 2
        if neg:
            return f"-{text}" if prec >= 2 else f"-({text})", 0
        return text, prec


@dataclasses.dataclass
class Function:
    """One generated Rust function."""

    name: str
    doc: str
    signature: str  # parameters, e.g. "r: &Matrix3<T>, h: &mut [T; 9]"
    inputs: dict[sp.Symbol, str]  # symbol -> Rust expression that reads it
    outputs: list[tuple[str, sp.Expr]]  # Rust place or "return" -> expression
    returns: str = ""  # Rust return type, "" for none
    # Intermediates (symbol, expression) evaluated before the outputs, which may use them.
    pre: list[tuple[sp.Symbol, sp.Expr]] = dataclasses.field(default_factory=list)
    # Emit every intermediate just before the first store that needs it (stores in their
    # given order) instead of all intermediates first: the same expressions, so the same
    # results, but fewer values live at once (fewer register spills on small FPUs).
    lazy: bool = False
    ops: Ops = dataclasses.field(default_factory=Ops)

    def render(self) -> str:
        pr = _Printer()
        used: set = set()
        lets: list[str] = []
        if self.pre:
            ptemps, preduced = sp.cse([e for _, e in self.pre],
                                      symbols=sp.numbered_symbols("s"), order="canonical")
            for sym, e in ptemps:
                used |= e.free_symbols
                lets.append(f"    let {sym.name}: T = {pr.expr(e)[0]};")
            for (sym, _), e in zip(self.pre, preduced):
                e = sp.sympify(e)
                used |= e.free_symbols
                lets.append(f"    let {sym.name}: T = {pr.expr(e)[0]};")
        exprs = [sp.sympify(e) for _, e in self.outputs]
        temps, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("t"), order="canonical")
        for _, e in temps:
            used |= e.free_symbols
        for e in reduced:
            used |= sp.sympify(e).free_symbols
        body: list[str] = []
        for s in sorted(self.inputs, key=lambda s: s.name):
            if s in used:
                body.append(f"    let {s.name}: T = {self.inputs[s]};")
        for sym, e in temps:
            text, _ = pr.expr(e)
            lets.append(f"    let {sym.name}: T = {text};")
        ret = None
        stores: list[str] = []
        for (place, _), e in zip(self.outputs, reduced):
            text, _ = pr.expr(sp.sympify(e))
            if place == "return":
                ret = text
            else:
                stores.append(f"    {place} = {text};")
        consts = [f"    let {n}: T = T::from_f64({v!r});" for n, v in sorted(pr.consts.items())]
        self.ops = pr.ops
        ret_ty = f" -> {self.returns}" if self.returns else ""
        lines = [f"/// {line}" if line else "///" for line in self.doc.strip().splitlines()]
        lines.append(f"/// Operation count (after CSE): {self.ops}.")
        lines.append("#[inline]")
        lines.append(f"pub fn {self.name}<T: Real>({self.signature}){ret_ty} {{")
        if self.lazy:
            lets, stores = _lazy_order(lets, stores), []
        lines += consts + body + lets + stores
        if ret is not None:
            lines.append(f"    {ret}")
        lines.append("}")
        return "\n".join(lines) + "\n"


_LET = re.compile(r"^    let (\w+): T = ")
_NAME = re.compile(r"\b[a-z]\w*\b")


def _lazy_order(lets: list[str], stores: list[str]) -> list[str]:
    """The stores in order, each preceded by the `let`s it needs (transitively) that are
    not emitted yet, in their original relative order."""
    defs = {}
    for i, line in enumerate(lets):
        defs[_LET.match(line).group(1)] = i
    deps = [[defs[n] for n in _NAME.findall(line.split(" = ", 1)[1]) if n in defs]
            for line in lets]
    done: set[int] = set()
    out: list[str] = []

    def need(i: int) -> None:
        if i in done:
            return
        done.add(i)
        for d in sorted(set(deps[i])):
            need(d)
        out.append(lets[i])

    for st in stores:
        for d in sorted({defs[n] for n in _NAME.findall(st.split(" = ", 1)[1]) if n in defs}):
            need(d)
        out.append(st)
    return out


def render_file(generator: str, title: str, inputs: list[str], outputs: list[str],
                uses: str, functions: list[Function]) -> str:
    """A complete generated Rust module with the project's header."""
    bodies = [f.render() for f in functions]
    head = [
        f"//! {title}",
        "//!",
        f"//! Generated by `{generator}` — DO NOT EDIT; regenerate with",
        "//! `python -m rfr_codegen` in `codegen/` (`--check` verifies this file is current).",
        "//!",
        "//! Inputs:",
    ]
    head += [f"//! * {i}" for i in inputs]
    head += ["//!", "//! Outputs:"]
    head += [f"//! * {o}" for o in outputs]
    head += ["//!", "//! Operation count per function (CSE'd code as printed: add/sub, mul, div, calls):"]
    head += [f"//! * `{f.name}`: {f.ops}" for f in functions]
    head += ["", uses, ""]
    return "\n".join(head) + "\n" + "\n".join(bodies)
