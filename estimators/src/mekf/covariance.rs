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
        self.unflushed = 0;
        if !self.bound_covariance_in_range() {
            self.bound_covariance_full();
        }
    }

    /// The common case of [`Self::bound_covariance`], straight-line: when every
    /// variance is within `[cov_min, cov_max]` and no off-diagonal entry would be clamped
    /// (beyond `±cov_max`, NaN, or a correlation above 1), no row is scaled and the pass
    /// only flushes tiny off-diagonal entries and mirrors the upper triangle. Otherwise
    /// returns `false` with nothing written. Reads the upper triangle and the diagonal.
    /// Checks first, writes after in a separate function: interleaved, or with the writes
    /// inlined, the optimiser kept every value in a register for the other pass and
    /// spilled them (a 184–328 B frame on the stabilizer task's deepest path).
    ///
    /// An off-diagonal entry needs no `|P_ij| ≤ cov_max` test of its own when `cov_max²`
    /// is a normal number: with both variances in range, `P_ii P_jj ≤ cov_max²`, and any
    /// `|P_ij| > cov_max` has `fl(P_ij²) > fl(cov_max²)` (the next float above `cov_max`
    /// squares at least one rounding step higher), so the correlation test already fails.
    /// Other bounds (`cov_max²` overflowing or subnormal) take the full pass.
    #[inline(always)]
    pub(super) fn bound_covariance_in_range(&mut self) -> bool {
        let (lo, hi, tiny) = self.bounds();
        let hi2 = hi * hi;
        let p = &self.p.data;
        let mut ok = hi2 >= T::MIN_POSITIVE && hi2 < T::INFINITY;
        each_diag9!(|i| {
            ok &= p[i][i] >= lo && p[i][i] <= hi;
        });
        each_upper9!(|i, j| {
            let v = p[i][j];
            // False for NaN too.
            ok &= v * v <= p[i][i] * p[j][j];
        });
        if ok {
            flush_and_mirror(&mut self.p, tiny);
        }
        ok
    }

    /// [`Self::bound_covariance`] entry by entry (any matrix). Out of line: its frame
    /// stays off the common path.
    #[cold]
    #[inline(never)]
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

/// Off-diagonal entries below `tiny` in magnitude set to zero, the upper triangle
/// mirrored into the lower one. The common entry costs a load, a compare, a branch not
/// taken and one store; an entry to flush (rare) is written on a cold path.
#[inline(never)]
fn flush_and_mirror<T: Real>(p: &mut Matrix9<T>, tiny: T) {
    // `below` needs `tiny ≥ +0`, not NaN; any other `tiny` flushes nothing, as +0 does.
    let tiny = tiny.max(T::ZERO);
    each_upper9!(|i, j| {
        let v = p.data[i][j];
        if v.below(tiny) {
            cold();
            p.data[i][j] = T::ZERO;
            p.data[j][i] = T::ZERO;
        } else {
            p.data[j][i] = v;
        }
    });
}

/// Marks the branch that calls it as rarely taken (`core::hint::cold_path` is newer than
/// the crate's minimum Rust version).
#[cold]
#[inline(always)]
fn cold() {}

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
