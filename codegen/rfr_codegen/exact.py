"""Machine-independent arithmetic for the generators.

Everything a generator writes into committed Rust must come out bit for bit the same on
any machine. numpy and OpenBLAS choose their kernels by CPU (SIMD width, FMA), so a matrix
product, a solve or an SVD computed through them can differ in the last bits between two
machines, and a null-space basis or an equilibration amplifies that (measured: 1e-7
relative on the slalom tables between OpenBLAS's Prescott and Haswell kernels). This module
therefore does the generators' linear algebra in

* exact rational arithmetic (``fractions.Fraction``) for the structural matrices, rounded
  to float64 once at the end (``Fraction.__float__`` is correctly rounded), and
* plain Python floats (IEEE-754 binary64, one rounding per operation, never fused) in a
  fixed operation order where a float algorithm is the point (Ruiz equilibration, LDLᵀ).

No numpy here. The matrices are small (≤ 115 × 115), so exactness costs about a second.
"""

from __future__ import annotations

from fractions import Fraction
from math import isqrt

Q = Fraction
Mat = list[list[Fraction]]


def dec(x: float) -> Fraction:
    """The exact value of the decimal literal Python (and the Rust emitter) prints for x:
    the problem is defined by its literals, so 0.6 means 3/5, not the binary64 nearest."""
    return Fraction(repr(float(x)))


def f64(q: Fraction) -> float:
    """Correctly rounded binary64 of an exact rational."""
    return float(q)


def zeros(r: int, c: int) -> Mat:
    return [[Q(0)] * c for _ in range(r)]


def transpose(a: Mat) -> Mat:
    return [list(col) for col in zip(*a)]


def matmul(a: Mat, b: Mat) -> Mat:
    """Exact product, skipping zero entries of a (the structural matrices are sparse)."""
    bc = len(b[0]) if b else 0
    out = []
    for row in a:
        acc = [Q(0)] * bc
        for k, v in enumerate(row):
            if v:
                bk = b[k]
                for j in range(bc):
                    if bk[j]:
                        acc[j] += v * bk[j]
        out.append(acc)
    return out


def dot(u: list[Fraction], v: list[Fraction]) -> Fraction:
    return sum((x * y for x, y in zip(u, v) if x and y), Q(0))


def rref(a: Mat) -> tuple[Mat, list[int]]:
    """Reduced row echelon form (exact Gauss–Jordan, first nonzero pivot in row order) and
    the pivot columns. Canonical: it depends only on the row space, not on any choice."""
    m = [row[:] for row in a]
    rows, cols = len(m), len(m[0]) if m else 0
    piv = []
    r = 0
    for c in range(cols):
        k = next((i for i in range(r, rows) if m[i][c] != 0), None)
        if k is None:
            continue
        m[r], m[k] = m[k], m[r]
        inv = 1 / m[r][c]
        m[r] = [v * inv for v in m[r]]
        for i in range(rows):
            if i != r and m[i][c] != 0:
                f = m[i][c]
                mi, mr = m[i], m[r]
                m[i] = [x - f * y if y else x for x, y in zip(mi, mr)]
        piv.append(c)
        r += 1
        if r == rows:
            break
    return m, piv


def solve(a: Mat, b: Mat) -> Mat:
    """x with a x = b for square nonsingular a (exact)."""
    n = len(a)
    aug = [a[i][:] + b[i][:] for i in range(n)]
    red, piv = rref(aug)
    if piv[:n] != list(range(n)):
        raise ValueError("singular matrix")
    return [row[n:] for row in red[:n]]


def null_space(a: Mat, ncols: int) -> tuple[Mat, list[int]]:
    """Canonical basis of null(a) from its RREF (one vector per free column, that column
    = 1, other free columns 0), as columns of an ncols × nfree matrix, and the pivots."""
    red, piv = rref(a) if a else ([], [])
    free = [c for c in range(ncols) if c not in piv]
    basis = zeros(ncols, len(free))
    for j, f in enumerate(free):
        basis[f][j] = Q(1)
        for i, p in enumerate(piv):
            basis[p][j] = -red[i][f]
    return basis, piv


def gram_schmidt(v: Mat) -> Mat:
    """Exact orthogonalisation of the columns of v in order (classical Gram–Schmidt is
    exact in rational arithmetic): columns w_k with w_iᵀ w_k = 0 for i ≠ k, unnormalised."""
    cols = transpose(v)
    out: list[list[Fraction]] = []
    norms: list[Fraction] = []
    for c in cols:
        w = c[:]
        for u, nu in zip(out, norms):
            f = dot(c, u) / nu
            if f:
                w = [x - f * y for x, y in zip(w, u)]
        out.append(w)
        norms.append(dot(w, w))
    return transpose(out)


def div_sqrt_f64(x: Fraction, s: Fraction, bits: int = 120) -> float:
    """binary64 of x / √s (s > 0), from an integer square root carried to `bits` bits:
    deterministic on every machine, and correctly rounded unless the exact value lies
    within 2^-(bits-53) ulp of a rounding boundary."""
    if x == 0:
        return 0.0
    r = x * x / s
    # scale r by 4^e so that √(r·4^e) has about `bits` bits before the point
    e = max(0, (bits - (r.numerator.bit_length() - r.denominator.bit_length()) // 2))
    y = isqrt(r.numerator * 4**e // r.denominator)
    v = float(Fraction(y, 2**e))
    return v if x > 0 else -v


def pow10_quarter(k: int, bits: int = 200) -> float:
    """binary64 of 10^(k/4), from exact integer roots (deterministic; libm's pow is not
    guaranteed to round the same on every platform): ⌊⌊√n⌋^½⌋ = ⌊n^¼⌋ for integers."""
    r = Fraction(10) ** k
    y = isqrt(isqrt(r.numerator * 2 ** (4 * bits) // r.denominator))
    return float(Fraction(y, 2**bits))
