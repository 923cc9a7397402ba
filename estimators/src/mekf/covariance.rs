//! Bounds on the covariance: the diagonal range, flushed tiny entries, scaled rows.

use super::joseph::{each_diag9, each_upper9};
use super::*;

impl<T: Real> Mekf<T> {
    /// `(cov_min, cov_max, tiny)`: the bounds of the module docs; off-diagonal entries
    /// below `tiny = cov_min · ε²` are set to zero: their correlation coefficient is
    /// below ε², and left alone they decay into subnormal numbers, which are 10–100×
    /// slower on most FPUs.
    #[inline]
    pub(super) fn bounds(&self) -> (T, T, T) {
        let (lo, hi) = (self.config.cov_min, self.config.cov_max);
        (lo, hi, lo * T::EPSILON * T::EPSILON)
    }

    /// Bounds (see the module docs) on the whole matrix.
    ///
    /// A variance above `cov_max` scales its whole row and column by `√(cov_max/P_ii)`
    /// (the congruence `D P D`, which keeps `P` positive semi-definite) instead of
    /// clamping the diagonal entry alone as the firmware does: the entry-wise clamp left
    /// correlations above 1 after a long outage (crazyflie-firmware #320), and a fused
    /// z position then moved x by metres. Every off-diagonal entry is also held to
    /// `|P_ij| ≤ √(P_ii P_jj)` (a correlation of at most 1). Both are no-ops on the
    /// covariance of a normal flight.
    pub(super) fn bound_covariance(&mut self) {
        if !self.bound_covariance_in_range() {
            self.bound_covariance_full();
        }
    }

    /// The common case of [`Self::bound_covariance`], straight-line: when every
    /// variance is within `[cov_min, cov_max]`, no row is scaled and the pass only
    /// flushes tiny off-diagonal entries and mirrors the upper triangle; an entry that
    /// would be clamped (beyond `±cov_max`, NaN, or a correlation above 1) is left as it
    /// is and `false` is returned, and the full pass then gives the result it gives on
    /// the unmodified matrix (flushed entries stay flushed, the upper triangle is its
    /// input). Reads the upper triangle and the diagonal only.
    #[inline(always)]
    pub(super) fn bound_covariance_in_range(&mut self) -> bool {
        let (lo, hi, tiny) = self.bounds();
        let mut diag_ok = true;
        each_diag9!(|i| {
            let d = self.p.data[i][i];
            diag_ok &= d >= lo && d <= hi;
        });
        if !diag_ok {
            return false;
        }
        let p = &mut self.p.data;
        let mut ok = true;
        each_upper9!(|i, j| {
            let v = p[i][j];
            let a = v.abs();
            // False for NaN too.
            ok &= (a <= hi) & (a * a <= p[i][i] * p[j][j]);
            let v = if a < tiny { T::ZERO } else { v };
            p[i][j] = v;
            p[j][i] = v;
        });
        ok
    }

    /// [`Self::bound_covariance`] entry by entry (any matrix).
    pub(super) fn bound_covariance_full(&mut self) {
        let (lo, hi, tiny) = self.bounds();
        let mut scale = [T::ONE; 9];
        let mut scaled = false;
        for (i, s) in scale.iter_mut().enumerate() {
            let d = self.p.data[i][i];
            if d > hi && d.is_finite() {
                *s = (hi / d).sqrt();
                scaled = true;
            }
        }
        if scaled {
            for (i, row) in self.p.data.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    *v = *v * scale[i] * scale[j];
                }
            }
        }
        for i in 0..9 {
            self.p.data[i][i] = bound_diag(self.p.data[i][i], lo, hi);
        }
        for i in 0..9 {
            for j in (i + 1)..9 {
                let mut b = bound_off(self.p.data[i][j], hi, tiny);
                let limit2 = self.p.data[i][i] * self.p.data[j][j];
                if b * b > limit2 {
                    b = limit2.sqrt().copysign(b);
                }
                self.p.data[i][j] = b;
                self.p.data[j][i] = b;
            }
        }
    }
}

/// A diagonal entry bounded to `[lo, hi]`; NaN becomes `hi` (the firmware's rule).
/// Common case first: two comparisons; NaN fails every comparison and ends in the
/// last branch.
#[inline(always)]
pub(super) fn bound_diag<T: Real>(d: T, lo: T, hi: T) -> T {
    if d >= lo && d <= hi {
        d
    } else if d > hi {
        hi
    } else if d < lo {
        lo
    } else {
        hi
    }
}

/// An off-diagonal entry clamped to `±hi` (NaN → `hi`), zero below `tiny` in magnitude.
#[inline(always)]
pub(super) fn bound_off<T: Real>(v: T, hi: T, tiny: T) -> T {
    let a = v.abs();
    if a <= hi && a >= tiny {
        v
    } else if a < tiny {
        T::ZERO
    } else if v > T::ZERO {
        hi
    } else if v < T::ZERO {
        -hi
    } else {
        hi
    }
}
