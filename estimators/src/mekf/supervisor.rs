//! The state supervisor: the bound check after each prediction and the re-initialisation.

use super::*;

impl<T: Real> Mekf<T> {
    /// Whether the state is within the supervisor's bounds (a bound of 0 or ∞ is not
    /// checked) and finite (the attitude, normalised by the prediction, always is; the
    /// only caller is the prediction). The covariance is not checked: the
    /// bound pass at the end of every prediction leaves it finite (NaN → `cov_max`,
    /// clamped to ±`cov_max`, which the config check requires finite).
    pub(super) fn state_within_bounds(&self) -> bool {
        // An inactive bound becomes `MAX`: `|x| ≤ bound` is then the finiteness test,
        // and with a finite bound it fails for NaN and ±∞ too, so one comparison per
        // position and velocity component covers both. Active: `0 < b ≤ MAX`.
        let limit = |b: T| {
            if b.in_open_closed(T::ZERO, T::MAX) {
                b
            } else {
                T::MAX
            }
        };
        let (bp, bv) = (
            limit(self.config.supervisor_max_position),
            limit(self.config.supervisor_max_velocity),
        );
        // The attitude needs no test: the prediction leaves it normalised, and
        // `normalize` returns a finite quaternion for every input.
        let mut ok = true;
        for i in 0..3 {
            ok &= self.x[i].abs() <= bp;
            ok &= self.x[3 + i].abs() <= bv;
            ok &= self.x[6 + i].is_finite();
        }
        ok
    }

    /// The state supervisor's reset (module docs), in place, at `at` (a measured
    /// position) or else the current position. A position that is not finite or outside
    /// the bound goes back to the initial one (as the firmware's supervisor does):
    /// clamped onto the bound, a drifting estimate crossed it again at the next
    /// prediction and was reset on every prediction.
    /// Keeps the counters (plus one reset), the flying flag and the config. Out of line
    /// and cold: its copies (config, counters) stay off the stack of the common path.
    #[cold]
    #[inline(never)]
    pub(super) fn supervisor_reset(&mut self, at: Option<Vector3<T>>) {
        let bp = self.config.supervisor_max_position;
        let bp = if bp > T::ZERO { bp } else { T::INFINITY };
        let mut pos = at.unwrap_or_else(|| self.position());
        if !pos.is_finite() || pos.amax() > bp {
            pos = self.p_init;
        }
        for i in 0..3 {
            pos[i] = pos[i].max(-bp).min(bp);
        }
        let q = self.q.try_normalize().unwrap_or_else(Quaternion::identity);
        let (stats, flying, config) = (self.stats, self.flying, self.config);
        // Cannot fail: the config was validated when set, q is normalised (or identity)
        // and pos is finite. Should it fail, leave the filter as it is.
        if self.reinit(&config, pos, q).is_ok() {
            self.stats = stats;
            self.flying = flying;
            bump(&mut self.stats.supervisor_resets);
            // The velocity is unknown, not "at rest" (`init_std_vel`, meant for a start on
            // the ground): with that prior every measurement after a divergence is gated
            // again. Its variance becomes the bound², so the next measurements set it.
            let bv = config.supervisor_max_velocity;
            if bv > T::ZERO && bv.is_finite() {
                for i in 3..6 {
                    self.p.data[i][i] = self.p.data[i][i].max(bv * bv);
                }
                self.bound_covariance();
            }
        }
    }
}
