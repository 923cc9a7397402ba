//! The expanded Joseph update kernels of `fuse`.

use super::*;

/// The expanded Joseph update of `fuse` over full rows; returns whether every entry is
/// within `±hi` (false for NaN). Needs a symmetric `p`; keeps it exactly symmetric.
#[inline(always)]
pub(super) fn joseph_full_rows<T: Real>(
    p: &mut Matrix9<T>,
    k: &[T; 9],
    ph: &[T; 9],
    s: T,
    (lo, hi, tiny): (T, T, T),
) -> bool {
    let mut in_bounds = true;
    for (i, row) in p.data.iter_mut().enumerate() {
        let (ki, phi) = (k[i], ph[i]);
        for ((p, kj), phj) in row.iter_mut().zip(k).zip(ph) {
            let v = *p - (ki * *phj + phi * *kj) + (ki * *kj) * s;
            let a = v.abs();
            // False for NaN too.
            in_bounds &= a <= hi;
            *p = if a < tiny { T::ZERO } else { v };
        }
        row[i] = bound_diag(row[i], lo, hi);
    }
    in_bounds
}

/// [`joseph_full_rows`] on the upper triangle, mirrored: the same value in every entry
/// (each entry's expression is symmetric under the swap of i and j, and IEEE addition
/// and multiplication commute).
#[inline(always)]
pub(super) fn joseph_upper_mirror<T: Real>(
    p: &mut Matrix9<T>,
    k: &[T; 9],
    ph: &[T; 9],
    s: T,
    (lo, hi, tiny): (T, T, T),
) -> bool {
    let mut in_bounds = true;
    for i in 0..9 {
        let (ki, phi) = (k[i], ph[i]);
        let d = p.data[i][i] - (ki * ph[i] + phi * k[i]) + (ki * k[i]) * s;
        in_bounds &= d.abs() <= hi;
        p.data[i][i] = bound_diag(if d.abs() < tiny { T::ZERO } else { d }, lo, hi);
        for j in (i + 1)..9 {
            let v = p.data[i][j] - (ki * ph[j] + phi * k[j]) + (ki * k[j]) * s;
            let a = v.abs();
            in_bounds &= a <= hi;
            let v = if a < tiny { T::ZERO } else { v };
            p.data[i][j] = v;
            p.data[j][i] = v;
        }
    }
    in_bounds
}
