//! The symmetric Joseph update kernels of `fuse`.

use super::*;

// ANCHOR: joseph_full_rows
/// The Joseph update of `fuse`, `P ← P − (k wᵀ + w kᵀ)`, over full rows, the diagonal
/// then bounded to `[lo, hi]`; returns whether every entry was within `±hi` before
/// (false for NaN). Needs a symmetric `p`; keeps it exactly symmetric. Tiny entries are
/// not flushed here: the bound pass of the next prediction does it.
#[inline(always)]
pub(super) fn joseph_full_rows<T: Real>(
    p: &mut Matrix9<T>,
    k: &[T; 9],
    w: &[T; 9],
    (lo, hi): (T, T),
) -> bool {
    let mut in_bounds = true;
    for (i, row) in p.data.iter_mut().enumerate() {
        let (ki, wi) = (k[i], w[i]);
        for ((p, kj), wj) in row.iter_mut().zip(k).zip(w) {
            let v = *p - (ki * *wj + wi * *kj);
            // False for NaN too.
            in_bounds &= v.abs() <= hi;
            *p = v;
        }
        row[i] = bound_diag(row[i], lo, hi);
    }
    in_bounds
}
// ANCHOR_END: joseph_full_rows

/// Runs `$body` once for each `($i, $j)` of the strict upper triangle of a 9×9 matrix,
/// with `$i`, `$j` constants: straight-line code with fixed offsets (LLVM does not
/// unroll the nested triangular loop by itself; the loop's index arithmetic cost about
/// a third of each entry's instructions on the Cortex-M4).
macro_rules! each_upper9 {
    (|$i:ident, $j:ident| $body:block) => {
        each_upper9!(@ $i $j $body; (0 1) (0 2) (0 3) (0 4) (0 5) (0 6) (0 7) (0 8) (1 2) (1 3) (1 4) (1 5) (1 6) (1 7) (1 8) (2 3) (2 4) (2 5) (2 6) (2 7) (2 8) (3 4) (3 5) (3 6) (3 7) (3 8) (4 5) (4 6) (4 7) (4 8) (5 6) (5 7) (5 8) (6 7) (6 8) (7 8))
    };
    (@ $i:ident $j:ident $body:block; $(($a:literal $b:literal))*) => {
        $({
            let $i: usize = $a;
            let $j: usize = $b;
            $body
        })*
    };
}

/// Runs `$body` once for each diagonal index `$i` of a 9×9 matrix (a constant).
macro_rules! each_diag9 {
    (|$i:ident| $body:block) => {
        each_diag9!(@ $i $body; (0) (1) (2) (3) (4) (5) (6) (7) (8))
    };
    (@ $i:ident $body:block; $(($a:literal))*) => {
        $({
            let $i: usize = $a;
            $body
        })*
    };
}
pub(super) use {each_diag9, each_upper9};

/// [`joseph_full_rows`] on the upper triangle, mirrored: the same value in every entry
/// (each entry's expression is symmetric under the swap of i and j, and IEEE addition
/// and multiplication commute). The arithmetic is [`Real::sym_rank2_sub9`] (an assembly
/// kernel on the Cortex-M4F, the same operations in the same order).
#[inline(always)]
pub(super) fn joseph_upper_mirror<T: Real>(
    p: &mut Matrix9<T>,
    k: &[T; 9],
    w: &[T; 9],
    (lo, hi): (T, T),
) -> bool {
    // The off-diagonal check `|v| ≤ hi` as one sum: a rounded sum of non-negative
    // terms is at least each term, so `Σ|v| ≤ hi` proves every `|v| ≤ hi` (NaN or ∞
    // fail it); only when the sum exceeds hi are the entries checked one by one.
    let sum = T::sym_rank2_sub9(&mut p.data, k, w);
    let in_bounds = if lo > T::ZERO && lo <= hi && hi <= T::INFINITY {
        // The diagonal bounded as `bound_diag` does, in integer compares of the bits.
        T::bound_diagonal9(&mut p.data, lo, hi)
    } else {
        // Other bounds: two float comparisons each; if one is outside `[lo, hi]` (or NaN)
        // the out-of-line pass bounds it, entry by entry as `joseph_full_rows`.
        let mut diag_in = true;
        each_diag9!(|i| {
            let d = p.data[i][i];
            diag_in &= (d >= lo) & (d <= hi);
        });
        diag_in || bound_diagonal(p, lo, hi)
    };
    in_bounds && (sum <= hi || all_within(p, hi))
}

/// The diagonal bounded to `[lo, hi]` (NaN → `hi`); returns whether every diagonal entry
/// was within `±hi` before (false for NaN). Out of line: taken when an update leaves a
/// variance at the floor (common with millimetre fixes), so the common path stays short.
#[inline(never)]
pub(super) fn bound_diagonal<T: Real>(p: &mut Matrix9<T>, lo: T, hi: T) -> bool {
    let mut in_bounds = true;
    if !(lo >= -hi) {
        // An entry within [lo, hi] may lie beyond ±hi: test every one.
        for i in 0..9 {
            in_bounds &= p.data[i][i].abs() <= hi;
            p.data[i][i] = bound_diag(p.data[i][i], lo, hi);
        }
        return in_bounds;
    }
    // With lo ≥ −hi every entry within [lo, hi] is within ±hi, so only the entries
    // bounded here need the ±hi test.
    for i in 0..9 {
        let d = p.data[i][i];
        // `bound_diag`, with the in-range case (most entries here) first.
        if !((d >= lo) & (d <= hi)) {
            in_bounds &= d.abs() <= hi;
            p.data[i][i] = if d < lo { lo } else { hi };
        }
    }
    in_bounds
}

/// Whether every entry of `p` is within `±hi` (false for NaN): after the Joseph pass the
/// same answer as for its strict upper triangle (the diagonal is bounded, the lower
/// triangle its mirror). Cold and compact.
#[cold]
#[inline(never)]
pub(super) fn all_within<T: Real>(p: &Matrix9<T>, hi: T) -> bool {
    p.data.iter().flatten().all(|v| v.abs() <= hi)
}
