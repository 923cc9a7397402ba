//! The geometric tracking controller on SE(3).
//!
//! Lee, Leok, McClamroch 2010, "Geometric tracking control of a quadrotor UAV on SE(3)",
//! CDC (arXiv:1003.2005): errors Eqs. (6)–(7) (`eₓ = x − x_d`, `eᵥ = v − v_d`),
//! (10)–(11) (`e_R = ½ (R_dᵀR − RᵀR_d)^∨`, `e_Ω = Ω − RᵀR_d Ω_d`), thrust Eq. (15)
//! (`f = F_d · R e₃`), moment Eq. (16)
//! `M = −k_R e_R − k_Ω e_Ω + Ω × JΩ − J(Ω̂ RᵀR_d Ω_d − RᵀR_d Ω̇_d)`, and the desired
//! attitude of Sec. IV (`b₃d = F_d/‖F_d‖`, `b₂d = b₃d × b₁c / ‖·‖`, `b₁d = b₂d × b₃d`).
//! (Equation numbers as recalled for arXiv:1003.2005; not re-checked against the print.)
//! The paper's frame is z down; here z is up, so `+g e₃` appears in `F_d`. The integral
//! terms follow Goodarzi, Lee, Lee 2013 ("Geometric nonlinear PID control of a quadrotor
//! UAV on SE(3)", ECC), here with conditional integration (only while the position and
//! velocity errors are small) and per-component clamps as anti-windup.
//!
//! Cannot do: it assumes the state is perfect (no delay compensation), the force limits
//! (vertical part ≥ `min_vertical_acc`, tilt ≤ 60°, norm ≤ `max_thrust`) are a fixed
//! priority (vertical first), not an optimisation, and the feed-forward is that of the
//! *reference* attitude used with the commanded one (standard, exact only when tracking
//! errors vanish).

use crate::flat::flat_attitude_sc;
use crate::gains::{Config, FeedForward, LeeGains, Params};
use crate::types::{
    AttitudeSetpoint, Command, Fault, Output, RateSetpoint, Reference, Setpoint, VehicleState,
};
use linalg::{so3, Matrix3, Quaternion, Real, Vector3};

/// Lee controller state: gains, model, two integrators, the last valid command and the
/// fault counters (≈40 scalars; `step` uses a few hundred bytes of stack for f32).
///
/// Bad input policy (non-finite state/setpoint, zero-norm quaternion, `dt ≤ 0` or
/// non-finite, or a non-finite result): the step is rejected, integrators are not
/// touched, [`Output::fault`] says why, [`Self::fault_count`] increments, and the
/// command is the last valid one for up to `Config::fault_hold_steps` consecutive
/// rejections, then zero thrust and zero torque. The output is always finite.
#[derive(Clone, Copy, Debug)]
pub struct LeeController<T: Real> {
    /// Gains (may be changed between steps).
    pub gains: LeeGains<T>,
    /// Model parameters (may be changed between steps).
    pub params: Params<T>,
    /// Options.
    pub config: Config,
    i_pos: Vector3<T>,
    i_att: Vector3<T>,
    last: Command<T>,
    consecutive_faults: u32,
    fault_count: u32,
}

/// Diagnostic quantities of the last valid step (for logs and plots).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Diagnostics<T: Real> {
    /// Desired attitude R_d, body → world.
    pub desired_rotation: Matrix3<T>,
    /// e_R (rad, small-angle: ≈ rotation error vector).
    pub e_r: Vector3<T>,
    /// e_Ω (rad/s).
    pub e_w: Vector3<T>,
}

/// `x.sin_cos()` in its own frame: libm's `sincosf` carries ≈0.5 KB of stack for its
/// large-argument reduction, which must not be added to the position loop's frame.
#[inline(never)]
fn sin_cos_outlined<T: Real>(x: T) -> (T, T) {
    x.sin_cos()
}

#[inline]
fn cmul<T: Real>(a: &Vector3<T>, b: &Vector3<T>) -> Vector3<T> {
    a.component_mul(b)
}

#[inline]
fn clamp3<T: Real>(v: &Vector3<T>, lim: &Vector3<T>) -> Vector3<T> {
    Vector3::new(
        v[0].clamp(-lim[0], lim[0]),
        v[1].clamp(-lim[1], lim[1]),
        v[2].clamp(-lim[2], lim[2]),
    )
}

impl<T: Real> LeeController<T> {
    /// A controller with zeroed integrators.
    pub fn new(gains: LeeGains<T>, params: Params<T>, config: Config) -> Self {
        Self {
            gains,
            params,
            config,
            i_pos: Vector3::zeros(),
            i_att: Vector3::zeros(),
            last: Command::zero(),
            consecutive_faults: 0,
            fault_count: 0,
        }
    }

    /// Zeroes the integrators and the held command (e.g. on arming).
    pub fn reset(&mut self) {
        self.i_pos = Vector3::zeros();
        self.i_att = Vector3::zeros();
        self.last = Command::zero();
        self.consecutive_faults = 0;
    }

    /// Total number of rejected steps (saturating).
    pub fn fault_count(&self) -> u32 {
        self.fault_count
    }

    /// ∫eₓ dt (m·s).
    pub fn position_integral(&self) -> Vector3<T> {
        self.i_pos
    }

    /// ∫e_R dt (rad·s).
    pub fn attitude_integral(&self) -> Vector3<T> {
        self.i_att
    }

    /// One control step of length `dt` (s). See the type's docs for bad input.
    pub fn step(&mut self, state: &VehicleState<T>, setpoint: &Setpoint<T>, dt: T) -> Output<T> {
        self.step_with_diagnostics(state, setpoint, dt).0
    }

    /// [`Self::step`], also returning the internal errors (default on a fault).
    pub fn step_with_diagnostics(
        &mut self,
        state: &VehicleState<T>,
        setpoint: &Setpoint<T>,
        dt: T,
    ) -> (Output<T>, Diagnostics<T>) {
        match self.try_step(state, setpoint, dt) {
            Ok((cmd, i_pos, i_att, diag)) => {
                self.i_pos = i_pos;
                self.i_att = i_att;
                self.last = cmd;
                self.consecutive_faults = 0;
                (
                    Output {
                        command: cmd,
                        fault: None,
                    },
                    diag,
                )
            }
            Err(f) => {
                self.fault_count = self.fault_count.saturating_add(1);
                self.consecutive_faults = self.consecutive_faults.saturating_add(1);
                let command = if self.consecutive_faults <= self.config.fault_hold_steps {
                    self.last
                } else {
                    Command::zero()
                };
                (
                    Output {
                        command,
                        fault: Some(f),
                    },
                    Diagnostics::default(),
                )
            }
        }
    }

    /// The pure part of a step: the command and the new integrators, or a fault.
    #[allow(clippy::type_complexity)]
    fn try_step(
        &self,
        state: &VehicleState<T>,
        setpoint: &Setpoint<T>,
        dt: T,
    ) -> Result<(Command<T>, Vector3<T>, Vector3<T>, Diagnostics<T>), Fault> {
        if !(dt.is_finite() && dt > T::ZERO) {
            return Err(Fault::BadDt);
        }
        if !state.is_finite() {
            return Err(Fault::NonFiniteState);
        }
        if !setpoint.is_finite() {
            return Err(Fault::NonFiniteSetpoint);
        }
        let q = state
            .attitude
            .try_normalize()
            .ok_or(Fault::NonFiniteState)?;
        let r = q.to_rotation_matrix();
        let w = state.angular_velocity;
        let mut i_pos = self.i_pos;
        let (thrust, torque, diag, i_att) = match setpoint {
            Setpoint::Position(reference) => {
                let (thrust, rd, wd, dwd, ip) = self.position_loop(state, &r, reference, dt)?;
                i_pos = ip;
                let (tau, i_att, diag) = self.attitude_loop(&r, &w, &rd, &wd, &dwd, dt);
                (thrust, tau, diag, i_att)
            }
            Setpoint::Attitude(AttitudeSetpoint {
                attitude,
                angular_velocity,
                angular_acceleration,
                thrust,
            }) => {
                let qd = attitude.try_normalize().ok_or(Fault::NonFiniteSetpoint)?;
                let rd = qd.to_rotation_matrix();
                let (tau, i_att, diag) =
                    self.attitude_loop(&r, &w, &rd, angular_velocity, angular_acceleration, dt);
                (*thrust, tau, diag, i_att)
            }
            Setpoint::Rate(RateSetpoint {
                angular_velocity,
                thrust,
            }) => {
                let e_w = w - *angular_velocity;
                let j = self.params.inertia;
                let tau = -cmul(&self.gains.kw, &e_w) + w.cross(&cmul(&j, &w));
                let diag = Diagnostics {
                    desired_rotation: r,
                    e_r: Vector3::zeros(),
                    e_w,
                };
                (*thrust, tau, diag, self.i_att)
            }
        };
        let cmd = Command {
            thrust: thrust.clamp(T::ZERO, self.params.max_thrust),
            torque,
        };
        if !(cmd.thrust.is_finite()
            && cmd.torque.is_finite()
            && i_pos.is_finite()
            && i_att.is_finite())
        {
            return Err(Fault::NonFiniteOutput);
        }
        Ok((cmd, i_pos, i_att, diag))
    }

    /// Position loop: thrust, R_d, Ω_d, Ω̇_d and the new position integral.
    #[allow(clippy::type_complexity)]
    fn position_loop(
        &self,
        state: &VehicleState<T>,
        r: &Matrix3<T>,
        rf: &Reference<T>,
        dt: T,
    ) -> Result<(T, Matrix3<T>, Vector3<T>, Vector3<T>, Vector3<T>), Fault> {
        let g = &self.gains;
        let p = &self.params;
        let compat = self.config.feed_forward == FeedForward::FirmwareCompat;
        let ex = state.position - rf.position;
        let ev = state.velocity - rf.velocity;
        let i_pos = if compat {
            self.i_pos + ex * dt
        } else {
            let quiet = ex.norm_squared() <= g.i_pos_zone * g.i_pos_zone
                && ev.norm_squared() <= g.i_vel_zone * g.i_vel_zone;
            if quiet {
                clamp3(&(self.i_pos + ex * dt), &g.i_pos_limit)
            } else {
                self.i_pos
            }
        };
        let ge3 = Vector3::new(T::ZERO, T::ZERO, p.gravity);
        // ANCHOR: lee_force
        // Desired mass-normalised force (Lee 2010 Eq. (15) with z up, plus −kᵢ∫eₓ).
        let mut a_cmd =
            -cmul(&g.kp, &ex) - cmul(&g.kd, &ev) - cmul(&g.ki, &i_pos) + rf.acceleration + ge3;
        if !compat {
            a_cmd = limit_thrust_acc(
                &a_cmd,
                p.max_thrust / p.mass,
                p.min_vertical_acc,
                p.max_tilt_tan,
            );
        }
        let zd = a_cmd
            .try_normalize()
            .unwrap_or(Vector3::new(T::ZERO, T::ZERO, T::ONE));
        let thrust = p.mass * a_cmd.dot(&r.col(2));
        // ANCHOR_END: lee_force

        let sc_yaw = sin_cos_outlined(rf.yaw);
        let (sy, cy) = sc_yaw;
        let xc = Vector3::new(cy, sy, T::ZERO);
        // b₂d = b₃d × b₁c; if b₃d ∥ b₁c use the current body x as heading instead.
        let yd = zd
            .cross(&xc)
            .try_normalize()
            .or_else(|| zd.cross(&r.col(0)).try_normalize())
            .unwrap_or(Vector3::new(T::ZERO, T::ONE, T::ZERO));
        let xd = yd.cross(&zd);
        let mut rd = Matrix3::zeros();
        rd.set_col(0, &xd);
        rd.set_col(1, &yd);
        rd.set_col(2, &zd);

        let (wd, dwd) = if compat {
            // Firmware: h_ω = m/f (j − (z_d·j) z_d), ω_d = (−h_ω·y_d, h_ω·x_d, ψ̇ z_d·e₃).
            let hw = if thrust > T::from_f64(1e-6) {
                (rf.jerk - zd * zd.dot(&rf.jerk)) * (p.mass / thrust)
            } else {
                Vector3::zeros()
            };
            (
                Vector3::new(-hw.dot(&yd), hw.dot(&xd), rf.yaw_rate * zd[2]),
                Vector3::zeros(),
            )
        } else {
            match (rf.angular_velocity, rf.angular_acceleration) {
                (Some(w), Some(dw)) => (w, dw),
                (w_opt, dw_opt) => {
                    let fa = flat_attitude_sc(
                        &rf.acceleration,
                        &rf.jerk,
                        rf.snap.as_ref(),
                        sc_yaw,
                        rf.yaw_rate,
                        rf.yaw_acceleration,
                        p.gravity,
                    );
                    let (w0, dw0) = fa
                        .map(|f| (f.angular_velocity, f.angular_acceleration))
                        .unwrap_or((Vector3::zeros(), Vector3::zeros()));
                    (w_opt.unwrap_or(w0), dw_opt.unwrap_or(dw0))
                }
            }
        };
        Ok((thrust, rd, wd, dwd, i_pos))
    }

    // ANCHOR: lee_attitude
    /// Attitude loop (Lee 2010 Eq. (16), plus the clamped integral of e_R).
    fn attitude_loop(
        &self,
        r: &Matrix3<T>,
        w: &Vector3<T>,
        rd: &Matrix3<T>,
        wd: &Vector3<T>,
        dwd: &Vector3<T>,
        dt: T,
    ) -> (Vector3<T>, Vector3<T>, Diagnostics<T>) {
        let g = &self.gains;
        let j = self.params.inertia;
        let rtrd = r.transpose_mul(rd);
        // Eq. (10): e_R = ½ (R_dᵀR − RᵀR_d)^∨. `vee(X)` reads ½ (X − Xᵀ)^∨, so for
        // X = R_dᵀR it is e_R itself (no second product, no subtraction).
        let e_r = so3::vee(&rtrd.transpose());
        let w_ref = rtrd * *wd;
        let e_w = *w - w_ref;
        let i_att = clamp3(&(self.i_att + e_r * dt), &g.i_att_limit);
        let mut tau = -cmul(&g.kr, &e_r) - cmul(&g.kw, &e_w) - cmul(&g.ki_att, &i_att)
            + w.cross(&cmul(&j, w));
        if self.config.feed_forward == FeedForward::Full {
            // −J(Ω̂ RᵀR_d Ω_d − RᵀR_d Ω̇_d)
            tau -= cmul(&j, &(w.cross(&w_ref) - rtrd * *dwd));
        }
        let diag = Diagnostics {
            desired_rotation: *rd,
            e_r,
            e_w,
        };
        (tau, i_att, diag)
    }
    // ANCHOR_END: lee_attitude
}

impl<T: Real> Default for LeeController<T> {
    fn default() -> Self {
        Self::new(LeeGains::default(), Params::default(), Config::default())
    }
}

// ANCHOR: thrust_limit
/// Limits the mass-normalised force: vertical component in `[a_min_z, a_max]`, tilt
/// from vertical at most `atan(tan_tilt)`, norm at most `a_max` — the vertical part
/// first, the horizontal part shrunk to fit (altitude before horizontal position, the
/// usual priority for multirotors).
fn limit_thrust_acc<T: Real>(a: &Vector3<T>, a_max: T, a_min_z: T, tan_tilt: T) -> Vector3<T> {
    let az = a[2].max(a_min_z).min(a_max);
    let hn = (a[0] * a[0] + a[1] * a[1]).sqrt();
    let h_norm = (a_max * a_max - az * az).max(T::ZERO).sqrt();
    let h_max = h_norm.min(az * tan_tilt.max(T::ZERO));
    let k = if hn > h_max { h_max / hn } else { T::ONE };
    Vector3::new(a[0] * k, a[1] * k, az)
}
// ANCHOR_END: thrust_limit

/// The attitude setpoint that makes the attitude loop hold `yaw` level with `thrust`.
pub fn level_attitude<T: Real>(yaw: T, thrust: T) -> AttitudeSetpoint<T> {
    AttitudeSetpoint {
        attitude: Quaternion::from_euler(T::ZERO, T::ZERO, yaw),
        angular_velocity: Vector3::zeros(),
        angular_acceleration: Vector3::zeros(),
        thrust,
    }
}
