//! Measurement updates: checks, gating, the scalar fusion and the attitude reset
//! ([`Mekf::finalize`], once per estimator cycle).

use super::*;

impl<T: Real> Mekf<T> {
    /// Motion-capture position (world, m) with standard deviation `std` (m): three
    /// scalar updates (the attitude reset is left to [`Self::finalize`]).
    pub fn update_position(&mut self, pos: &Vector3<T>, std: T) -> [UpdateOutcome; 3] {
        if let Some(reason) = self.check_position(pos, std) {
            return [UpdateOutcome::Rejected(reason); 3];
        }
        let mut h = [T::ZERO; 9];
        let mut out = [UpdateOutcome::Fused; 3];
        let fns: [ScalarModel<T>; 3] = [
            mekf_position::position_x,
            mekf_position::position_y,
            mekf_position::position_z,
        ];
        for (i, f) in fns.iter().enumerate() {
            let pred = f(&self.x, &self.r, &mut h);
            let y = pos[i] - pred - self.pending_attitude(&h);
            out[i] = self.fuse(&h, y, std * std);
        }
        if out.contains(&UpdateOutcome::Gated) {
            bump(&mut self.position_gated_run);
            let n = self.config.supervisor_gated_positions;
            if n > 0 && self.position_gated_run >= n {
                // Re-initialised at this measurement (checked finite and in range above).
                self.supervisor_reset(Some(*pos));
            }
        } else {
            self.position_gated_run = self.position_gated_run.saturating_sub(1);
        }
        out
    }

    /// The same measurement as [`Self::update_position`] fused as one 3-vector with a
    /// Cholesky solve of the innovation covariance (Joseph form; 3×9 temporaries on the
    /// stack, ≈0.4 KB in f32 — for comparison, not for the stabilizer task). The gate is applied to
    /// the Mahalanobis distance `d²` against `3 · gate_sigma²`.
    pub fn update_position_vector(&mut self, pos: &Vector3<T>, std: T) -> UpdateOutcome {
        if let Some(reason) = self.check_position(pos, std) {
            return UpdateOutcome::Rejected(reason);
        }
        let r = std * std;
        let y = *pos - self.position();
        let mut s: Matrix3<T> = self.p.fixed_view::<3, 3, 0, 0>();
        for i in 0..3 {
            s.data[i][i] += r;
        }
        let Some(chol) = Cholesky::new(&s) else {
            bump(&mut self.stats.rejected_numeric);
            return UpdateOutcome::Rejected(RejectReason::Numeric);
        };
        let d2 = y.dot(&chol.solve(&y));
        let gate = self.config.gate_sigma;
        if !(d2 <= T::from_f64(3.0) * gate * gate) {
            bump(&mut self.stats.gated);
            return UpdateOutcome::Gated;
        }
        // P Hᵀ = the first three columns of P (its first three rows, P symmetric);
        // Kᵀ = S⁻¹ (P Hᵀ)ᵀ. Joseph form expanded as in `fuse`:
        // P ← P − (K (P Hᵀ)ᵀ + P Hᵀ Kᵀ) + K S Kᵀ, upper triangle, then mirrored and
        // bounded. 3×9 temporaries only.
        let pht: Matrix<T, 3, 9> = Matrix::from_fn(|i, j| self.p.data[i][j]);
        let kt = chol.solve_matrix(&pht);
        let dx = kt.transpose() * y;
        if !(kt.is_finite() && dx.is_finite()) {
            bump(&mut self.stats.rejected_numeric);
            return UpdateOutcome::Rejected(RejectReason::Numeric);
        }
        let skt = s * kt;
        for i in 0..9 {
            for j in i..9 {
                let mut v = self.p.data[i][j];
                for m in 0..3 {
                    v += kt.data[m][i] * skt.data[m][j]
                        - (kt.data[m][i] * pht.data[m][j] + pht.data[m][i] * kt.data[m][j]);
                }
                self.p.data[i][j] = v;
            }
        }
        self.bound_covariance();
        self.x += dx;
        self.stats.fused = self.stats.fused.saturating_add(3);
        UpdateOutcome::Fused
    }

    /// ToF range (m) along the body z axis, standard deviation `std` (m); see
    /// [`tof_std`] for the firmware's noise model.
    pub fn update_tof(&mut self, range: T, std: T) -> UpdateOutcome {
        if !range.is_finite() || !std.is_finite() || !(std > T::ZERO) {
            bump(&mut self.stats.rejected_non_finite);
            return UpdateOutcome::Rejected(RejectReason::NonFinite);
        }
        if range < T::ZERO
            || range > self.config.tof_max_range
            || self.r[(2, 2)] <= self.config.tof_min_r22
        {
            bump(&mut self.stats.rejected_out_of_range);
            return UpdateOutcome::Rejected(RejectReason::OutOfRange);
        }
        let mut h = [T::ZERO; 9];
        let mut pred = mekf_tof::tof(&self.x, &self.r, &mut h);
        if self.config.tof_cone_half_angle > T::ZERO {
            let r22 = self.r[(2, 2)].min(T::ONE);
            let alpha = (r22.acos() - self.config.tof_cone_half_angle).max(T::ZERO);
            let c = alpha.cos();
            h = [T::ZERO; 9];
            h[2] = T::ONE / c;
            pred = self.x[2] / c;
        }
        let y = range - pred - self.pending_attitude(&h);
        let mut out = self.fuse(&h, y, std * std);
        match out {
            UpdateOutcome::Fused => {
                self.tof_gated_run = 0;
                self.tof_reloss_run = 0;
            }
            UpdateOutcome::Gated => {
                bump(&mut self.tof_gated_run);
                let n = self.config.tof_reacquire_after;
                if n > 0 && self.tof_gated_run >= n {
                    self.tof_gated_run = 0;
                    self.reacquire_height();
                    bump(&mut self.stats.tof_reacquired);
                    // The state is unchanged, so h and y still hold; only P moved.
                    out = self.fuse(&h, y, std * std);
                    bump(&mut self.tof_reloss_run);
                    let m = self.config.supervisor_tof_relosses;
                    if m > 0 && self.tof_reloss_run >= m {
                        self.reset_attitude();
                        self.supervisor_reset(None);
                        return out;
                    }
                }
            }
            UpdateOutcome::Rejected(_) => {}
        }
        out
    }

    /// Height taken as unknown again: `P_zz = init_std_z²`, the z row and column
    /// otherwise zero (a principal submatrix with a positive diagonal entry beside it:
    /// P stays positive semi-definite).
    pub(super) fn reacquire_height(&mut self) {
        let v = self.config.init_std_z * self.config.init_std_z;
        for i in 0..9 {
            self.p.data[i][2] = T::ZERO;
            self.p.data[2][i] = T::ZERO;
        }
        self.p.data[2][2] = v;
        self.bound_covariance();
    }

    /// Optical flow: `dpx`, `dpy` model pixels (body axes, see [`crate::units`]) over
    /// `dt` seconds, standard deviation `std` (pixels); uses the latest gyro sample.
    /// Two scalar updates (x then y).
    pub fn update_flow(&mut self, dpx: T, dpy: T, std: T, dt: T) -> [UpdateOutcome; 2] {
        if !dpx.is_finite() || !dpy.is_finite() || !std.is_finite() || !(std > T::ZERO) {
            bump(&mut self.stats.rejected_non_finite);
            return [UpdateOutcome::Rejected(RejectReason::NonFinite); 2];
        }
        // On the ground the PMW3901 sees the floor from below its focus range and a
        // stuck or dark-floor sensor reports motion (crazyflie-firmware #617): flow is
        // refused while the vehicle is not flagged as flying, counted as out of range.
        let m = self.config.flow_max_pixels;
        if !self.flying
            || check_dt(dt).is_err()
            || dpx.abs() > m
            || dpy.abs() > m
            || self.r[(2, 2)] <= T::ZERO
        {
            bump(&mut self.stats.rejected_out_of_range);
            return [UpdateOutcome::Rejected(RejectReason::OutOfRange); 2];
        }
        let w = self.gyro_latest;
        let mut out = [UpdateOutcome::Fused; 2];
        let mut h = [T::ZERO; 9];
        for (i, meas) in [dpx, dpy].into_iter().enumerate() {
            let pz = self.x[2];
            let clamped = pz < self.config.flow_min_height;
            let z = pz.max(self.config.flow_min_height);
            let pred = if i == 0 {
                mekf_flow::flow_x(&self.x, &self.r, &w, z, dt, &mut h)
            } else {
                mekf_flow::flow_y(&self.x, &self.r, &w, z, dt, &mut h)
            };
            if clamped {
                h[2] = T::ZERO;
            }
            let y = meas - pred - self.pending_attitude(&h);
            out[i] = self.fuse(&h, y, std * std);
        }
        out
    }

    /// Absolute height (world z, m) with standard deviation `std` (m): one scalar
    /// update of the position's z (the firmware's `MeasurementTypeAbsoluteHeight`,
    /// `kalmanCoreUpdateWithAbsoluteHeight`). Refused (counted)
    /// when non-finite, `std` ≤ 0, or |z| beyond `max_abs_position`.
    pub fn update_height(&mut self, z: T, std: T) -> UpdateOutcome {
        if let Some(reason) = self.check_position(&Vector3::new(T::ZERO, T::ZERO, z), std) {
            return UpdateOutcome::Rejected(reason);
        }
        let mut h = [T::ZERO; 9];
        let pred = mekf_position::position_z(&self.x, &self.r, &mut h);
        let y = z - pred - self.pending_attitude(&h);
        self.fuse(&h, y, std * std)
    }

    /// Measured attitude `q_meas` (body → world, e.g. motion capture's full pose) with
    /// standard deviation `std` (rad) per axis of the attitude error: fused as a
    /// measurement of the error state's `δ`, not as Euler angles. The residual rotation
    /// in the body frame, `q⁻¹ ⊗ q_meas` (the MEKF's `q_true = q ⊗ exp(δ)`; sign chosen
    /// for the shorter rotation), becomes the rotation vector `δ_m` (exact log map, so
    /// large errors are not distorted; the firmware's `kalmanCoreUpdateWithPose` uses
    /// the small-angle `2·v/w`, a world-frame residual and the same `stdDevQuat`
    /// semantics); then three scalar updates with `h = e_δi`, innovation `δ_m,i − δ_i`
    /// (the reset is left to [`Self::finalize`]).
    ///
    /// Refused (counted, nothing fused): a non-finite quaternion or `std`, `std` ≤ 0
    /// (non-finite), a quaternion whose norm differs from 1 by more than
    /// [`ATTITUDE_UNIT_TOLERANCE`] (zero included; out of range).
    ///
    /// Re-acquisition: the gate alone would lock out a vehicle whose attitude is far
    /// from the estimate (placed at 90° yaw with the initial 0.01 rad yaw prior: every
    /// yaw scalar is 100σ off). After [`ATTITUDE_REACQUIRE_AFTER`] consecutive
    /// measurements with a gated scalar the measured attitude is taken (counted in
    /// [`MekfStats::attitude_reacquired`]), as the ToF height and the position
    /// supervisor do: the external attitude reference wins.
    pub fn update_attitude(&mut self, q_meas: &Quaternion<T>, std: T) -> [UpdateOutcome; 3] {
        let finite = q_meas.is_finite() && std.is_finite() && std > T::ZERO;
        if !finite {
            bump(&mut self.stats.rejected_non_finite);
            return [UpdateOutcome::Rejected(RejectReason::NonFinite); 3];
        }
        let n = q_meas.norm();
        if !((n - T::ONE).abs() <= T::from_f64(ATTITUDE_UNIT_TOLERANCE)) {
            bump(&mut self.stats.rejected_out_of_range);
            return [UpdateOutcome::Rejected(RejectReason::OutOfRange); 3];
        }
        let qm = Quaternion::new(q_meas.w / n, q_meas.x / n, q_meas.y / n, q_meas.z / n);
        let mut res = self.q.conjugate() * qm;
        if res.w < T::ZERO {
            res = -res;
        }
        let v = Vector3::new(res.x, res.y, res.z);
        let s = v.norm();
        // Rotation vector: angle 2·atan2(|v|, w) about v/|v| (→ 2v as |v| → 0).
        let k = if s > T::ZERO {
            T::TWO * s.atan2(res.w) / s
        } else {
            T::TWO
        };
        let mut out = [UpdateOutcome::Fused; 3];
        for (i, o) in out.iter_mut().enumerate() {
            let mut h = [T::ZERO; 9];
            h[6 + i] = T::ONE;
            let y = k * v[i] - self.pending_attitude(&h);
            *o = self.fuse(&h, y, std * std);
        }
        if out.contains(&UpdateOutcome::Gated) {
            bump(&mut self.att_gated_run);
            if self.att_gated_run >= ATTITUDE_REACQUIRE_AFTER {
                self.reacquire_attitude(&qm, std);
            }
        } else {
            self.att_gated_run = 0;
        }
        out
    }

    /// The attitude is lost (module docs of [`Self::update_attitude`]): take the
    /// measured one, attitude variances `max(std², cov_min)`, correlations with the other
    /// states dropped. The body-frame velocity is kept.
    #[cold]
    #[inline(never)]
    pub(super) fn reacquire_attitude(&mut self, qm: &Quaternion<T>, std: T) {
        self.q = *qm;
        self.r = qm.to_rotation_matrix();
        for i in 6..9 {
            self.x[i] = T::ZERO;
            for j in 0..9 {
                self.p.data[i][j] = T::ZERO;
                self.p.data[j][i] = T::ZERO;
            }
            self.p.data[i][i] = (std * std).max(self.config.cov_min);
        }
        self.bound_covariance();
        self.att_gated_run = 0;
        bump(&mut self.stats.attitude_reacquired);
    }

    /// Yaw (rad) with standard deviation `std` (rad); the innovation is wrapped to
    /// (−π, π].
    pub fn update_yaw(&mut self, yaw: T, std: T) -> UpdateOutcome {
        if !yaw.is_finite() || !std.is_finite() || !(std > T::ZERO) {
            bump(&mut self.stats.rejected_non_finite);
            return UpdateOutcome::Rejected(RejectReason::NonFinite);
        }
        let mut h = [T::ZERO; 9];
        let pred = mekf_yaw::yaw(&self.x, &self.r, &mut h);
        let mut y = yaw - pred;
        // Wrap (one step suffices for |yaw| ≤ 3π; larger inputs are out of range).
        if y.abs() > T::from_f64(4.0) * T::PI {
            bump(&mut self.stats.rejected_out_of_range);
            return UpdateOutcome::Rejected(RejectReason::OutOfRange);
        }
        while y > T::PI {
            y -= T::TAU;
        }
        while y <= -T::PI {
            y += T::TAU;
        }
        let y = y - self.pending_attitude(&h);
        self.fuse(&h, y, std * std)
    }

    pub(super) fn check_position(&mut self, pos: &Vector3<T>, std: T) -> Option<RejectReason> {
        if !pos.is_finite() || !std.is_finite() || !(std > T::ZERO) {
            bump(&mut self.stats.rejected_non_finite);
            return Some(RejectReason::NonFinite);
        }
        if pos.amax() > self.config.max_abs_position {
            bump(&mut self.stats.rejected_out_of_range);
            return Some(RejectReason::OutOfRange);
        }
        None
    }

    /// `H_δ · δ`: the first-order change of h from the not-yet-reset attitude error.
    pub(super) fn pending_attitude(&self, h: &[T; 9]) -> T {
        h[6] * self.x[6] + h[7] * self.x[7] + h[8] * self.x[8]
    }

    // ANCHOR: mekf_fuse
    /// Scalar Joseph-form update with measurement row `h`, innovation `y`, variance `r`.
    pub(super) fn fuse(&mut self, h: &[T; 9], y: T, r: T) -> UpdateOutcome {
        if !y.is_finite() {
            bump(&mut self.stats.rejected_non_finite);
            return UpdateOutcome::Rejected(RejectReason::NonFinite);
        }
        // P h as a sum of the rows of P for the non-zero h_j (P is exactly symmetric,
        // so row j is column j): contiguous 9-wide rows, no work for the zeros of h.
        let mut ph = [T::ZERO; 9];
        for (hj, row) in h.iter().zip(&self.p.data) {
            if *hj != T::ZERO {
                for (a, p) in ph.iter_mut().zip(row) {
                    *a += *p * *hj;
                }
            }
        }
        let mut s = r;
        for j in 0..9 {
            s += h[j] * ph[j];
        }
        // Finite and positive: one integer range test of the bits.
        if !s.in_open_closed(T::ZERO, T::MAX) {
            bump(&mut self.stats.rejected_numeric);
            return UpdateOutcome::Rejected(RejectReason::Numeric);
        }
        let gate = self.config.gate_sigma;
        if !(y * y <= gate * gate * s) {
            bump(&mut self.stats.gated);
            return UpdateOutcome::Gated;
        }
        // A subnormal s (e.g. a tiny std with a tiny flow interval) passes the checks
        // above but overflows 1/s or the gain: refuse before anything is written.
        let inv = T::ONE / s;
        let mut k = [T::ZERO; 9];
        let mut dx = [T::ZERO; 9];
        // `x · 0` is ±0 for every finite x and NaN for ±∞ and NaN, so the sum is zero
        // exactly when every increment is finite: one test instead of 18. A non-finite
        // gain makes its increment non-finite too (y is finite: ∞ · y is ±∞, ∞ · 0 and
        // NaN · y are NaN), so the gains need no test of their own.
        let mut nan_if_not_finite = T::ZERO;
        for i in 0..9 {
            k[i] = ph[i] * inv;
            dx[i] = k[i] * y;
            nan_if_not_finite += dx[i] * T::ZERO;
        }
        if nan_if_not_finite != T::ZERO {
            bump(&mut self.stats.rejected_numeric);
            return UpdateOutcome::Rejected(RejectReason::Numeric);
        }
        // Nothing below can fail or reads the state: the increments are applied now, so
        // they are not kept live across the covariance pass.
        for i in 0..9 {
            self.x[i] += dx[i];
        }
        // Joseph form (I − k hᵀ) P (I − k hᵀ)ᵀ + r k kᵀ with P h = ph and hᵀ P h + r = s:
        // P − (k phᵀ + ph kᵀ) + s k kᵀ = P − (k wᵀ + w kᵀ), w = ph − (s/2) k. The identity
        // holds for any gain k (it is not the short form P − k phᵀ, which needs
        // k = ph / s exactly), and (i, j) and (j, i) round identically (k_i w_j + w_i k_j
        // is symmetric under the swap): P stays exactly symmetric without a mirror pass.
        // Bounds in the same pass: the ±cov_max/NaN check as a flag (the full pass runs if
        // it fails) and the diagonal rule. Entries below `tiny` are left to the next
        // bound pass: every prediction's, or every `UPDATES_PER_FLUSH`th update's when
        // no prediction comes (a correlation shrinks by about half per update).
        let half_s = s * T::HALF;
        let mut w = [T::ZERO; 9];
        for i in 0..9 {
            w[i] = ph[i] - half_s * k[i];
        }
        let (lo, hi, _) = self.bounds();
        // Same entries, bit for bit, either way (`joseph_paths_are_bit_identical`): full
        // rows vectorise on the host; the Cortex-M4 has no SIMD for f32, so there the
        // upper triangle and a mirror store do 45 entries' arithmetic instead of 81.
        let in_bounds = if cfg!(target_arch = "arm") {
            joseph_upper_mirror(&mut self.p, &k, &w, (lo, hi))
        } else {
            joseph_full_rows(&mut self.p, &k, &w, (lo, hi))
        };
        self.unflushed = self.unflushed.saturating_add(1);
        if !in_bounds || self.unflushed >= UPDATES_PER_FLUSH {
            self.bound_covariance();
        }
        bump(&mut self.stats.fused);
        UpdateOutcome::Fused
    }
    // ANCHOR_END: mekf_fuse

    /// The attitude reset, once per estimator cycle after its measurement updates (the
    /// firmware's `kalmanCoreFinalize`): moves the attitude error δ that the updates
    /// left pending into the quaternion, `q ← q ⊗ exp(δ)`, and maps the covariance,
    /// `P ← G P Gᵀ`. Until then [`Self::attitude`] and [`Self::rotation`] are the
    /// nominal attitude, without δ; every prediction calls it first. No-op for δ = 0.
    pub fn finalize(&mut self) {
        self.reset_attitude();
    }

    /// Moves δ into the quaternion and corrects the covariance (no-op for δ = 0).
    pub(super) fn reset_attitude(&mut self) {
        let d = self.x.fixed_rows::<3, 6>();
        if d[0] == T::ZERO && d[1] == T::ZERO && d[2] == T::ZERO {
            return;
        }
        self.q = (self.q * Quaternion::exp(&d)).normalize();
        self.r = self.q.to_rotation_matrix();
        mekf_reset::reset_covariance(&d, &mut self.p);
        // Only the attitude columns (upper triangle, j ≥ 6) changed: mirror those and
        // check them as in `fuse` (the `±hi` check as one sum, the diagonal by two
        // comparisons, bounded only if out of range; no flush, as in `fuse`).
        let (lo, hi, _) = self.bounds();
        let mut sum = T::ZERO;
        let mut diag_in = true;
        for j in 6..9 {
            for i in 0..j {
                let v = self.p.data[i][j];
                sum += v.abs();
                self.p.data[j][i] = v;
            }
            let d = self.p.data[j][j];
            diag_in &= (d >= lo) & (d <= hi);
        }
        if !diag_in {
            for j in 6..9 {
                self.p.data[j][j] = bound_diag(self.p.data[j][j], lo, hi);
            }
        }
        if !(sum <= hi || attitude_columns_within(&self.p, hi)) {
            self.bound_covariance();
        }
        self.x.set_fixed_rows::<3, 6>(&Vector3::zeros());
    }
}

/// Whether every entry above the diagonal in the attitude columns (j ≥ 6) is within
/// `±hi` (false for NaN).
#[cold]
#[inline(never)]
fn attitude_columns_within<T: Real>(p: &Matrix9<T>, hi: T) -> bool {
    p.data[..8]
        .iter()
        .enumerate()
        .all(|(i, row)| row[6.max(i + 1)..].iter().all(|v| v.abs() <= hi))
}

/// The firmware's ToF standard deviation (m) for a range `d` (m):
/// `0.0025 (1 + exp(k (d − 2.5)))` with `k = ln(0.2 / 0.0025) / (4 − 2.5)` — std 0.0025 m
/// near, growing to 0.2 m at 4 m (the VL53L1x driver's exponential model).
pub fn tof_std<T: Real>(d: T) -> T {
    // k = ln(80) / 1.5
    let k = T::from_f64(2.921_351_089_782_587);
    T::from_f64(0.0025) * (T::ONE + (k * (d - T::from_f64(2.5))).exp())
}
