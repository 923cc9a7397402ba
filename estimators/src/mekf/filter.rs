//! Construction, state access, IMU accumulation and the prediction.

use super::*;

impl<T: Real> Mekf<T> {
    /// A placeholder, not a usable filter: every field zero (an invalid, all-zero
    /// configuration), for a `static` that [`Self::reinit`] initialises in place before
    /// any use. With it the ≈0.6 KB filter is never built on a stack (the Crazyflie's
    /// first estimator init runs on its 1.2 KB system task), and the static, all bytes
    /// zero, costs RAM in `.bss` but no flash for an initial value. Updates on the
    /// placeholder are not meaningful; the caller tracks whether `reinit` succeeded.
    pub const fn unset() -> Self {
        let z = T::ZERO;
        let v3 = Vector3::new(z, z, z);
        Self {
            config: MekfConfig {
                predict_rate_hz: z,
                proc_noise_acc_xy: z,
                proc_noise_acc_z: z,
                proc_noise_vel: z,
                proc_noise_pos: z,
                proc_noise_att: z,
                meas_noise_gyro_roll_pitch: z,
                meas_noise_gyro_yaw: z,
                init_std_xy: z,
                init_std_z: z,
                init_std_vel: z,
                init_std_roll_pitch: z,
                init_std_yaw: z,
                attitude_reversion: z,
                thrust_only_when_flying: false,
                gate_sigma: z,
                cov_min: z,
                cov_max: z,
                tof_cone_half_angle: z,
                tof_max_range: z,
                tof_min_r22: z,
                tof_reacquire_after: 0,
                flow_min_height: z,
                flow_max_pixels: z,
                max_abs_position: z,
                supervisor_max_position: z,
                supervisor_max_velocity: z,
                supervisor_gated_positions: 0,
                supervisor_tof_relosses: 0,
            },
            x: Matrix::from_rows([[z]; 9]),
            q: Quaternion::new(z, z, z, z),
            q_init: Quaternion::new(z, z, z, z),
            p_init: v3,
            r: Matrix::from_rows([[z; 3]; 3]),
            p: Matrix::from_rows([[z; 9]; 9]),
            gyro_sum: v3,
            acc_sum: v3,
            imu_count: 0,
            imu_time: z,
            gyro_latest: v3,
            flying: false,
            tof_gated_run: 0,
            position_gated_run: 0,
            tof_reloss_run: 0,
            att_gated_run: 0,
            unflushed: 0,
            stats: MekfStats {
                predictions: 0,
                fused: 0,
                gated: 0,
                rejected_non_finite: 0,
                rejected_out_of_range: 0,
                rejected_numeric: 0,
                tof_reacquired: 0,
                supervisor_resets: 0,
                attitude_reacquired: 0,
            },
        }
    }

    /// A filter at `position` (world, m) and `attitude` (body → world, normalised), at
    /// rest, with the configured initial covariance; flagged as flying. Returns the
    /// ≈0.6 KB (f32) struct by value: where stack is short (the Crazyflie's stabilizer
    /// task), build once and use [`Self::reinit`] in place.
    ///
    /// # Errors
    /// [`FilterError::InvalidConfig`] for an invalid configuration,
    /// [`FilterError::InvalidQuaternion`] for a zero/non-finite attitude,
    /// [`FilterError::NonFinite`] for a non-finite position.
    pub fn new(
        config: MekfConfig<T>,
        position: Vector3<T>,
        attitude: Quaternion<T>,
    ) -> Result<Self, FilterError> {
        let mut f = Self {
            config,
            x: Vector9::zeros(),
            q: Quaternion::identity(),
            q_init: Quaternion::identity(),
            p_init: Vector3::zeros(),
            r: Matrix3::identity(),
            p: Matrix9::zeros(),
            gyro_sum: Vector3::zeros(),
            acc_sum: Vector3::zeros(),
            imu_count: 0,
            imu_time: T::ZERO,
            gyro_latest: Vector3::zeros(),
            flying: true,
            tof_gated_run: 0,
            position_gated_run: 0,
            tof_reloss_run: 0,
            att_gated_run: 0,
            unflushed: 0,
            stats: MekfStats::default(),
        };
        f.reinit(&config, position, attitude)?;
        Ok(f)
    }

    /// Resets this filter in place to the state [`Self::new`] would build from the same
    /// arguments (configuration, state, covariance, IMU accumulator, counters, flying
    /// flag), without a second filter on the stack. All arguments are checked before
    /// anything is written: on error the filter is unchanged.
    ///
    /// # Errors
    /// As [`Self::new`].
    pub fn reinit(
        &mut self,
        config: &MekfConfig<T>,
        position: Vector3<T>,
        attitude: Quaternion<T>,
    ) -> Result<(), FilterError> {
        config.validate()?;
        let q = attitude
            .try_normalize()
            .ok_or(FilterError::InvalidQuaternion)?;
        if !position.is_finite() {
            return Err(FilterError::NonFinite);
        }
        self.config = *config;
        let c = &self.config;
        let sq = |s: T| s * s;
        let diag = [
            sq(c.init_std_xy),
            sq(c.init_std_xy),
            sq(c.init_std_z),
            sq(c.init_std_vel),
            sq(c.init_std_vel),
            sq(c.init_std_vel),
            sq(c.init_std_roll_pitch),
            sq(c.init_std_roll_pitch),
            sq(c.init_std_yaw),
        ];
        for (i, row) in self.p.data.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = if i == j { diag[i] } else { T::ZERO };
            }
        }
        for i in 0..9 {
            self.x[i] = T::ZERO;
        }
        self.x.set_fixed_rows::<3, 0>(&position);
        self.q = q;
        self.q_init = q;
        self.p_init = position;
        self.r = q.to_rotation_matrix();
        self.gyro_sum = Vector3::zeros();
        self.acc_sum = Vector3::zeros();
        self.imu_count = 0;
        self.imu_time = T::ZERO;
        self.gyro_latest = Vector3::zeros();
        self.flying = true;
        self.tof_gated_run = 0;
        self.position_gated_run = 0;
        self.tof_reloss_run = 0;
        self.att_gated_run = 0;
        self.unflushed = 0;
        self.stats = MekfStats::default();
        self.bound_covariance();
        Ok(())
    }

    /// Replaces the covariance (symmetrised and bounded). For tests and re-initialisation.
    pub fn set_covariance(&mut self, p: &Matrix9<T>) {
        self.p = *p;
        for i in 0..9 {
            for j in (i + 1)..9 {
                self.p.data[i][j] = (p.data[i][j] + p.data[j][i]) * T::HALF;
            }
        }
        self.bound_covariance();
    }

    /// Sets the body velocity (m/s), e.g. when starting from a known motion.
    pub fn set_velocity_body(&mut self, v: &Vector3<T>) -> Result<(), FilterError> {
        if !v.is_finite() {
            return Err(FilterError::NonFinite);
        }
        self.x.set_fixed_rows::<3, 3>(v);
        Ok(())
    }

    /// Flags whether the vehicle flies (selects the firmware's thrust-only prediction
    /// and disables attitude reversion).
    pub fn set_flying(&mut self, flying: bool) {
        self.flying = flying;
    }

    /// Configuration in use.
    pub fn config(&self) -> &MekfConfig<T> {
        &self.config
    }
    /// Position (world, m).
    pub fn position(&self) -> Vector3<T> {
        self.x.fixed_rows::<3, 0>()
    }
    /// Velocity (body, m/s).
    pub fn velocity_body(&self) -> Vector3<T> {
        self.x.fixed_rows::<3, 3>()
    }
    /// Velocity (world, m/s), rotated by the nominal attitude (see [`Self::attitude`]).
    pub fn velocity_world(&self) -> Vector3<T> {
        self.r * self.velocity_body()
    }
    /// Attitude (body → world): the nominal one, without an attitude error that
    /// measurement updates left pending; call [`Self::finalize`] after the updates of a
    /// cycle before reading it (every prediction does so first).
    pub fn attitude(&self) -> Quaternion<T> {
        self.q
    }
    /// Rotation matrix of the nominal attitude (see [`Self::attitude`]).
    pub fn rotation(&self) -> &Matrix3<T> {
        &self.r
    }
    /// Covariance of the error state (p, v, δ).
    pub fn covariance(&self) -> &Matrix9<T> {
        &self.p
    }
    /// Error-state vector (p, v, δ); δ is zero between measurements.
    pub fn state(&self) -> &Vector9<T> {
        &self.x
    }
    /// Counters.
    pub fn stats(&self) -> &MekfStats {
        &self.stats
    }

    /// Accumulates one IMU sample (gyro rad/s, specific force m/s², both body) covering
    /// `dt` seconds, and predicts when the accumulated time reaches the prediction
    /// period. Returns whether a prediction ran.
    ///
    /// # Errors
    /// Non-finite samples ([`FilterError::NonFinite`], counted) or a bad `dt`; nothing
    /// is accumulated then.
    pub fn add_imu(
        &mut self,
        gyro: &Vector3<T>,
        acc: &Vector3<T>,
        dt: T,
    ) -> Result<bool, FilterError> {
        check_dt(dt)?;
        if !gyro.is_finite() || !acc.is_finite() {
            bump(&mut self.stats.rejected_non_finite);
            return Err(FilterError::NonFinite);
        }
        self.gyro_sum += *gyro;
        self.acc_sum += *acc;
        self.imu_count = self.imu_count.saturating_add(1);
        self.imu_time += dt;
        self.gyro_latest = *gyro;
        let period = T::ONE / self.config.predict_rate_hz;
        if self.imu_time + dt * T::HALF >= period {
            let n = T::ONE / T::from_f64(f64::from(self.imu_count));
            let (g, a, t) = (self.gyro_sum * n, self.acc_sum * n, self.imu_time);
            self.gyro_sum = Vector3::zeros();
            self.acc_sum = Vector3::zeros();
            self.imu_count = 0;
            self.imu_time = T::ZERO;
            self.predict(&g, &a, t.min(T::ONE))?;
            return Ok(true);
        }
        Ok(false)
    }

    /// One prediction over `dt` with mean gyro `omega` (rad/s) and specific force `acc`
    /// (m/s²). Use [`Self::add_imu`] for the firmware's accumulate-and-predict scheme.
    ///
    /// # Errors
    /// Non-finite input or a bad `dt`; the state is unchanged then.
    pub fn predict(
        &mut self,
        omega: &Vector3<T>,
        acc: &Vector3<T>,
        dt: T,
    ) -> Result<(), FilterError> {
        check_dt(dt)?;
        if !omega.is_finite() || !acc.is_finite() {
            bump(&mut self.stats.rejected_non_finite);
            return Err(FilterError::NonFinite);
        }
        // F is derived at δ = 0: a reset still pending from the updates goes first.
        self.reset_attitude();
        let a = if self.flying && self.config.thrust_only_when_flying {
            Vector3::new(T::ZERO, T::ZERO, acc[2])
        } else {
            *acc
        };
        let c = &self.config;
        let dt2 = dt * dt;
        let sq = |s: T| s * s;
        let qn = [
            sq(c.proc_noise_acc_xy * dt2 + c.proc_noise_vel * dt + c.proc_noise_pos),
            sq(c.proc_noise_acc_xy * dt2 + c.proc_noise_vel * dt + c.proc_noise_pos),
            sq(c.proc_noise_acc_z * dt2 + c.proc_noise_vel * dt + c.proc_noise_pos),
            sq(c.proc_noise_acc_xy * dt + c.proc_noise_vel),
            sq(c.proc_noise_acc_xy * dt + c.proc_noise_vel),
            sq(c.proc_noise_acc_z * dt + c.proc_noise_vel),
            sq(c.meas_noise_gyro_roll_pitch * dt + c.proc_noise_att),
            sq(c.meas_noise_gyro_roll_pitch * dt + c.proc_noise_att),
            sq(c.meas_noise_gyro_yaw * dt + c.proc_noise_att),
        ];
        let v = self.velocity_body();
        // Covariance first: F is evaluated at the prior (R, v).
        mekf_predict::predict_covariance(&self.r, &v, omega, &a, dt, &qn, &mut self.p);
        self.bound_covariance();
        // `self.r` is the rotation matrix of `self.q` (kept so wherever q changes).
        let (p, vn, mut q) = propagate_with(&self.r, &self.position(), &v, &self.q, omega, &a, dt);
        if !self.flying && self.config.attitude_reversion > T::ZERO {
            let k = self.config.attitude_reversion;
            let qi = if q.dot(&self.q_init) < T::ZERO {
                -self.q_init
            } else {
                self.q_init
            };
            let keep = T::ONE - k;
            q = Quaternion::new(
                keep * q.w + k * qi.w,
                keep * q.x + k * qi.x,
                keep * q.y + k * qi.y,
                keep * q.z + k * qi.z,
            )
            .normalize();
        }
        self.x.set_fixed_rows::<3, 0>(&p);
        self.x.set_fixed_rows::<3, 3>(&vn);
        self.q = q;
        self.r = q.to_rotation_matrix();
        bump(&mut self.stats.predictions);
        if !self.state_within_bounds() {
            self.supervisor_reset(None);
        }
        Ok(())
    }
}

/// The mean prediction of the MEKF (the model derived in `codegen/rfr_codegen/mekf.py`):
/// position `p` (world), body velocity `v`, attitude `q`, mean rate `omega` and the
/// specific force `acc` used (body) over `dt`; returns `(p⁺, v⁺, q⁺)`.
pub fn propagate<T: Real>(
    p: &Vector3<T>,
    v: &Vector3<T>,
    q: &Quaternion<T>,
    omega: &Vector3<T>,
    acc: &Vector3<T>,
    dt: T,
) -> (Vector3<T>, Vector3<T>, Quaternion<T>) {
    propagate_with(&q.to_rotation_matrix(), p, v, q, omega, acc, dt)
}

/// [`propagate`] with the rotation matrix `r` of `q` given.
#[inline(always)]
fn propagate_with<T: Real>(
    r: &Matrix3<T>,
    p: &Vector3<T>,
    v: &Vector3<T>,
    q: &Quaternion<T>,
    omega: &Vector3<T>,
    acc: &Vector3<T>,
    dt: T,
) -> (Vector3<T>, Vector3<T>, Quaternion<T>) {
    let r = *r;
    let g = T::from_f64(GRAVITY);
    let dt2 = dt * dt;
    let s = *v * dt + *acc * (dt2 * T::HALF);
    let mut pn = *p + r * s;
    pn[2] -= g * dt2 * T::HALF;
    let up_body = Vector3::new(r[(2, 0)], r[(2, 1)], r[(2, 2)]);
    let vn = *v + (*acc - omega.cross(v) - up_body * g) * dt;
    (pn, vn, q.integrate(omega, dt))
}
