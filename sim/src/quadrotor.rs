//! 3D rigid-body quadrotor (Crazyflie 2.1 layout) with first-order motors and the
//! aerodynamic terms of [`QuadrotorParams`].
//!
//! Frames: world z up; body x forward, y left, z up. Motors (X layout, seen from
//! above): M1 front-right (+x, −y), M2 back-right (−x, −y), M3 back-left (−x, +y),
//! M4 front-left (+x, +y), lever `l = arm/√2` per axis. The wrench of motor forces
//! `f1..f4` (the inverse of the firmware's power distribution):
//!
//! * `T  = f1 + f2 + f3 + f4`
//! * `τx = l(−f1 − f2 + f3 + f4)`, `τy = l(−f1 + f2 + f3 − f4)`, `τz = κ(−f1 + f2 − f3 + f4)`.
//!
//! Equations of motion (state [`QuadrotorState`]):
//!
//! * `ṗ = v`
//! * `v̇ = R (T e_z − D v_b)/m − g e_z`, with `v_b = Rᵀ v`
//! * `q̇ = ½ q ⊗ (0, ω)`
//! * `J ω̇ = τ_motors + M [v_bx, v_by]ᵀ + τ_offset − ω × J ω`
//! * `ṙpm_i = (clamp(cmd_i) − rpm_i)/τ_m` (with `τ_m = 0` the motor state equals the
//!   clamped command and forces use the command directly).
//!
//! Thrust per motor `f = kf·rpm²`, speeds clamped to `[0, rpm_max]`. The motor state is
//! part of the rigid-body state (rpm), so one integrator advances everything.
//! Not modelled: ground contact (the vehicle falls through z = 0), rotor gyroscopic
//! torques, ground effect, battery voltage.

use crate::dynamics::{Dynamics, OdeState, Tangent};
use crate::params::{ParamError, QuadrotorParams};
use linalg::{Matrix3, Quaternion, Real, Vector3};
use vehicle::{motor, XMixer};

/// Full state of the 3D model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadrotorState<T> {
    /// Position of the centre of mass, world frame \[m\].
    pub position: Vector3<T>,
    /// Velocity, world frame \[m/s\].
    pub velocity: Vector3<T>,
    /// Attitude, unit quaternion body → world.
    pub attitude: Quaternion<T>,
    /// Angular velocity, body frame \[rad/s\].
    pub omega: Vector3<T>,
    /// Rotor speeds M1..M4 \[rpm\].
    pub motor_rpm: [T; 4],
}

/// Time derivative of [`QuadrotorState`] (also its tangent for the integrators).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadrotorDeriv<T> {
    /// `ṗ` \[m/s\].
    pub velocity: Vector3<T>,
    /// `v̇` \[m/s²\], world frame.
    pub acceleration: Vector3<T>,
    /// `q̇ = ½ q ⊗ (0, ω)` (used by the embedding-space integrators).
    pub attitude_rate: Quaternion<T>,
    /// Rotation tangent: body angular velocity ω \[rad/s\] (used by the exp-map ones).
    pub body_rate: Vector3<T>,
    /// `ω̇` \[rad/s²\], body frame.
    pub angular_acceleration: Vector3<T>,
    /// `ṙpm` \[rpm/s\].
    pub motor_rate: [T; 4],
}

/// Motor command, the action of the 3D model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MotorInput<T> {
    /// Rotor speeds M1..M4 \[rpm\].
    Rpm([T; 4]),
    /// Thrust forces M1..M4 \[N\] (converted with `rpm = sqrt(f/kf)`, negative → 0).
    Force([T; 4]),
}

/// Thrust and body torque.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wrench<T> {
    /// Collective thrust along body z \[N\].
    pub thrust: T,
    /// Body torque \[N·m\].
    pub torque: Vector3<T>,
}

/// The 3D model, built from validated [`QuadrotorParams`] (derived quantities cached).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quadrotor<T> {
    mass: T,
    inv_mass: T,
    inertia: Matrix3<T>,
    inertia_inv: Matrix3<T>,
    /// Lever and κ of the X mixer (wrench ↔ motor forces).
    mixer: XMixer<T>,
    kf: T,
    max_rpm: T,
    tau_m: T,
    inv_tau_m: T,
    gravity: T,
    drag: Vector3<T>,
    velocity_moment: [[T; 2]; 3],
    torque_offset: Vector3<T>,
    /// Cached: any drag or velocity-moment coefficient non-zero (else `v_b` is skipped).
    has_aero: bool,
    /// Cached: inertia is diagonal (3 products instead of 9 per `J ω`).
    diagonal_inertia: bool,
}

fn v3<T: Real>(a: [f64; 3]) -> Vector3<T> {
    Vector3::new(T::from_f64(a[0]), T::from_f64(a[1]), T::from_f64(a[2]))
}
fn m3<T: Real>(a: &[[f64; 3]; 3]) -> Matrix3<T> {
    Matrix3::from_fn(|i, j| T::from_f64(a[i][j]))
}

impl<T: Real> Quadrotor<T> {
    /// Validates `p` and builds the model.
    pub fn new(p: &QuadrotorParams) -> Result<Self, ParamError> {
        p.validate()?;
        let jinv = p
            .inertia_inverse()
            .ok_or(ParamError::InertiaNotPositiveDefinite)?;
        let vm = p.velocity_moment;
        Ok(Self {
            mass: T::from_f64(p.airframe.mass),
            inv_mass: T::from_f64(1.0 / p.airframe.mass),
            inertia: m3(&p.airframe.inertia),
            inertia_inv: m3(&jinv),
            mixer: XMixer {
                lever: T::from_f64(p.lever()),
                kappa: T::from_f64(p.airframe.torque_to_thrust),
            },
            kf: T::from_f64(p.airframe.thrust_coefficient),
            max_rpm: T::from_f64(p.max_rpm()),
            tau_m: T::from_f64(p.motor_time_constant),
            inv_tau_m: if p.motor_time_constant > 0.0 {
                T::from_f64(1.0 / p.motor_time_constant)
            } else {
                T::ZERO
            },
            gravity: T::from_f64(p.airframe.gravity),
            drag: v3(p.linear_drag),
            velocity_moment: core::array::from_fn(|i| {
                [T::from_f64(vm[i][0]), T::from_f64(vm[i][1])]
            }),
            torque_offset: v3(p.torque_offset),
            has_aero: p.linear_drag.iter().any(|d| *d != 0.0)
                || vm.iter().flatten().any(|m| *m != 0.0),
            diagonal_inertia: (0..3)
                .all(|i| (0..3).all(|j| i == j || p.airframe.inertia[i][j] == 0.0)),
        })
    }

    /// Mass \[kg\].
    pub fn mass(&self) -> T {
        self.mass
    }
    /// Inertia \[kg·m²\].
    pub fn inertia(&self) -> Matrix3<T> {
        self.inertia
    }
    /// Gravitational acceleration \[m/s²\].
    pub fn gravity(&self) -> T {
        self.gravity
    }
    /// Thrust coefficient kf \[N/rpm²\].
    pub fn thrust_coefficient(&self) -> T {
        self.kf
    }
    /// Rotor speed limit \[rpm\].
    pub fn max_rpm(&self) -> T {
        self.max_rpm
    }
    /// Thrust limit of one motor \[N\] (`kf·rpm_max²`).
    pub fn max_motor_force(&self) -> T {
        motor::thrust_from_rpm(self.kf, self.max_rpm)
    }
    /// Per-axis lever \[m\].
    pub fn lever(&self) -> T {
        self.mixer.lever
    }
    /// Torque-to-thrust ratio κ \[m\].
    pub fn torque_to_thrust(&self) -> T {
        self.mixer.kappa
    }

    /// Thrust of one rotor at `rpm` (clamped to the limits) \[N\].
    #[inline]
    pub fn rpm_to_force(&self, rpm: T) -> T {
        let r = rpm.clamp(T::ZERO, self.max_rpm);
        motor::thrust_from_rpm(self.kf, r)
    }
    /// Rotor speed for thrust `f` (clamped to `[0, max force]`) \[rpm\].
    #[inline]
    pub fn force_to_rpm(&self, f: T) -> T {
        motor::rpm_from_thrust(self.kf, f.clamp(T::ZERO, self.max_motor_force()))
    }
    /// The command as clamped rotor speeds \[rpm\] (NaN → 0).
    #[inline]
    pub fn command_rpm(&self, u: &MotorInput<T>) -> [T; 4] {
        match u {
            MotorInput::Rpm(r) => core::array::from_fn(|i| r[i].clamp(T::ZERO, self.max_rpm)),
            MotorInput::Force(f) => core::array::from_fn(|i| self.force_to_rpm(f[i])),
        }
    }

    /// Wrench of four motor forces (module docs).
    #[inline]
    pub fn wrench_from_forces(&self, f: &[T; 4]) -> Wrench<T> {
        let (thrust, torque) = self.mixer.wrench(f);
        Wrench { thrust, torque }
    }

    /// Motor forces producing a wrench exactly (the firmware's power distribution
    /// without clamping; may be negative or above the limit — callers clamp).
    /// With κ = 0 the yaw torque cannot be produced and is ignored.
    #[inline]
    pub fn forces_from_wrench(&self, w: &Wrench<T>) -> [T; 4] {
        self.mixer.forces(w.thrust, &w.torque)
    }

    /// Motor force needed for hover, each motor \[N\]: `m g / 4`.
    pub fn hover_force(&self) -> T {
        self.mass * self.gravity * T::from_f64(0.25)
    }
    /// Rotor speed for hover \[rpm\].
    pub fn hover_rpm(&self) -> T {
        self.force_to_rpm(self.hover_force())
    }
    /// Level hover at `position`, at rest, motors at hover speed.
    pub fn hover_state(&self, position: Vector3<T>) -> QuadrotorState<T> {
        QuadrotorState {
            position,
            velocity: Vector3::zeros(),
            attitude: Quaternion::identity(),
            omega: Vector3::zeros(),
            motor_rpm: [self.hover_rpm(); 4],
        }
    }
    /// The command that holds [`Self::hover_state`].
    pub fn hover_command(&self) -> MotorInput<T> {
        MotorInput::Rpm([self.hover_rpm(); 4])
    }

    /// Rotor speeds that act on the body now: the motor state, or with `τ_m = 0` the
    /// clamped command.
    #[inline]
    fn effective_rpm(&self, x: &QuadrotorState<T>, u: &MotorInput<T>) -> ([T; 4], [T; 4]) {
        let cmd = self.command_rpm(u);
        if self.tau_m > T::ZERO {
            (
                core::array::from_fn(|i| x.motor_rpm[i].clamp(T::ZERO, self.max_rpm)),
                cmd,
            )
        } else {
            (cmd, cmd)
        }
    }

    /// Body-frame force (thrust and drag) and torque acting now.
    #[inline(always)]
    fn body_loads(&self, x: &QuadrotorState<T>, rpm: &[T; 4]) -> (Vector3<T>, Vector3<T>) {
        let f: [T; 4] = core::array::from_fn(|i| motor::thrust_from_rpm(self.kf, rpm[i]));
        let w = self.wrench_from_forces(&f);
        if !self.has_aero {
            return (
                Vector3::new(T::ZERO, T::ZERO, w.thrust),
                w.torque + self.torque_offset,
            );
        }
        let vb = x.attitude.inverse_rotate(&x.velocity);
        let force_b = Vector3::new(
            -self.drag.x() * vb.x(),
            -self.drag.y() * vb.y(),
            w.thrust - self.drag.z() * vb.z(),
        );
        let vm = &self.velocity_moment;
        let torque = w.torque
            + self.torque_offset
            + Vector3::new(
                vm[0][0] * vb.x() + vm[0][1] * vb.y(),
                vm[1][0] * vb.x() + vm[1][1] * vb.y(),
                vm[2][0] * vb.x() + vm[2][1] * vb.y(),
            );
        (force_b, torque)
    }

    /// `J v` (3 products when `J` is diagonal).
    #[inline(always)]
    fn inertia_mul(&self, m: &Matrix3<T>, v: &Vector3<T>) -> Vector3<T> {
        if self.diagonal_inertia {
            let d = &m.data;
            Vector3::new(d[0][0] * v.x(), d[1][1] * v.y(), d[2][2] * v.z())
        } else {
            *m * *v
        }
    }

    /// Specific force (what an ideal accelerometer reads), body frame \[m/s²\]:
    /// `Rᵀ(v̇ + g e_z)` = body force / m.
    pub fn specific_force(&self, x: &QuadrotorState<T>, u: &MotorInput<T>) -> Vector3<T> {
        let (rpm, _) = self.effective_rpm(x, u);
        let (force_b, _) = self.body_loads(x, &rpm);
        force_b * self.inv_mass
    }

    /// Wrench of the rotors acting now (motor state, or the command when `τ_m = 0`).
    pub fn motor_wrench(&self, x: &QuadrotorState<T>, u: &MotorInput<T>) -> Wrench<T> {
        let (rpm, _) = self.effective_rpm(x, u);
        let f: [T; 4] = core::array::from_fn(|i| motor::thrust_from_rpm(self.kf, rpm[i]));
        self.wrench_from_forces(&f)
    }

    /// Kinetic energy of the rigid body \[J\] (translation + rotation).
    pub fn kinetic_energy(&self, x: &QuadrotorState<T>) -> T {
        T::HALF * (self.mass * x.velocity.norm_squared() + x.omega.dot(&(self.inertia * x.omega)))
    }
    /// Angular momentum about the centre of mass, world frame \[kg·m²/s\]: `R J ω`.
    pub fn angular_momentum_world(&self, x: &QuadrotorState<T>) -> Vector3<T> {
        x.attitude.rotate(&(self.inertia * x.omega))
    }
}

impl<T: Real> Dynamics<T> for Quadrotor<T> {
    type State = QuadrotorState<T>;
    type Action = MotorInput<T>;

    // ANCHOR: quadrotor_derivative
    #[inline]
    fn derivative(&self, x: &QuadrotorState<T>, u: &MotorInput<T>) -> QuadrotorDeriv<T> {
        let (rpm, cmd) = self.effective_rpm(x, u);
        let (force_b, torque) = self.body_loads(x, &rpm);
        let q = x.attitude;
        let mut acc = if self.has_aero {
            q.rotate(&force_b) * self.inv_mass
        } else {
            // Thrust only: R e_z T / m, the third column of R.
            let k = force_b.z() * self.inv_mass * T::TWO;
            Vector3::new(
                k * (q.x * q.z + q.w * q.y),
                k * (q.y * q.z - q.w * q.x),
                force_b.z() * self.inv_mass - k * (q.x * q.x + q.y * q.y),
            )
        };
        acc.data[2][0] -= self.gravity;
        let w = x.omega;
        let jw = self.inertia_mul(&self.inertia, &w);
        let alpha = self.inertia_mul(&self.inertia_inv, &(torque - w.cross(&jw)));
        let h = T::HALF;
        // ½ q ⊗ (0, ω)
        let qdot = Quaternion::new(
            -h * (q.x * w.x() + q.y * w.y() + q.z * w.z()),
            h * (q.w * w.x() + q.y * w.z() - q.z * w.y()),
            h * (q.w * w.y() - q.x * w.z() + q.z * w.x()),
            h * (q.w * w.z() + q.x * w.y() - q.y * w.x()),
        );
        let motor_rate = core::array::from_fn(|i| (cmd[i] - x.motor_rpm[i]) * self.inv_tau_m);
        QuadrotorDeriv {
            velocity: x.velocity,
            acceleration: acc,
            attitude_rate: qdot,
            body_rate: w,
            angular_acceleration: alpha,
            motor_rate,
        }
    }
    // ANCHOR_END: quadrotor_derivative

    #[inline]
    fn after_step(&self, mut x: QuadrotorState<T>, u: &MotorInput<T>) -> QuadrotorState<T> {
        if self.tau_m <= T::ZERO {
            x.motor_rpm = self.command_rpm(u);
        }
        x
    }
}

impl<T: Real> Quadrotor<T> {
    /// One step with an integrator; see [`crate::dynamics::step`] (same result, the
    /// command converted to clamped rpm once per step).
    #[inline]
    pub fn step(
        &self,
        x: &QuadrotorState<T>,
        u: &MotorInput<T>,
        dt: T,
        method: crate::Integrator,
    ) -> Result<QuadrotorState<T>, crate::StepError> {
        // Convert a force command to rpm once per step, not once per stage (4 sqrt).
        let u = MotorInput::Rpm(self.command_rpm(u));
        crate::dynamics::step(self, x, &u, dt, method)
    }
}

/// `exp(φ)` as a unit quaternion `(cos(θ/2), sin(θ/2) φ/θ)`. For θ < 0.05 rad (every
/// step at flight rates) a Taylor polynomial replaces `sin_cos`: with terms to θ⁶ the
/// truncation is below θ⁸/10⁷ < 4e-18, under f64 rounding. Not re-normalised (unit to
/// rounding; the step's projection removes the rest).
#[inline]
fn quat_exp<T: Real>(phi: &Vector3<T>) -> Quaternion<T> {
    let t2 = phi.norm_squared();
    let (c, k) = if t2 < T::from_f64(0.0025) {
        let f = T::from_f64;
        // cos(θ/2) = 1 − θ²/8 + θ⁴/384 − θ⁶/46080; sin(θ/2)/θ = ½ − θ²/48 + θ⁴/3840 − θ⁶/645120
        let c = T::ONE + t2 * (f(-1.0 / 8.0) + t2 * (f(1.0 / 384.0) + t2 * f(-1.0 / 46080.0)));
        let k = T::HALF + t2 * (f(-1.0 / 48.0) + t2 * (f(1.0 / 3840.0) + t2 * f(-1.0 / 645120.0)));
        (c, k)
    } else {
        let t = t2.sqrt();
        let (sn, cs) = (t * T::HALF).sin_cos();
        (cs, sn / t)
    };
    Quaternion::new(c, phi.x() * k, phi.y() * k, phi.z() * k)
}

#[inline]
fn q_add<T: Real>(a: &Quaternion<T>, b: &Quaternion<T>, h: T) -> Quaternion<T> {
    Quaternion::new(a.w + h * b.w, a.x + h * b.x, a.y + h * b.y, a.z + h * b.z)
}
#[inline]
fn arr_add<T: Real>(a: &[T; 4], b: &[T; 4], h: T) -> [T; 4] {
    [
        a[0] + h * b[0],
        a[1] + h * b[1],
        a[2] + h * b[2],
        a[3] + h * b[3],
    ]
}

impl<T: Real> Tangent<T> for QuadrotorDeriv<T> {
    fn zero() -> Self {
        Self {
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            attitude_rate: Quaternion::new(T::ZERO, T::ZERO, T::ZERO, T::ZERO),
            body_rate: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
            motor_rate: [T::ZERO; 4],
        }
    }
    #[inline]
    fn add_scaled(&self, o: &Self, h: T) -> Self {
        Self {
            velocity: self.velocity + o.velocity * h,
            acceleration: self.acceleration + o.acceleration * h,
            attitude_rate: q_add(&self.attitude_rate, &o.attitude_rate, h),
            body_rate: self.body_rate + o.body_rate * h,
            angular_acceleration: self.angular_acceleration + o.angular_acceleration * h,
            motor_rate: arr_add(&self.motor_rate, &o.motor_rate, h),
        }
    }
    #[inline]
    fn scale(&self, h: T) -> Self {
        Self {
            velocity: self.velocity * h,
            acceleration: self.acceleration * h,
            attitude_rate: Quaternion::new(
                self.attitude_rate.w * h,
                self.attitude_rate.x * h,
                self.attitude_rate.y * h,
                self.attitude_rate.z * h,
            ),
            body_rate: self.body_rate * h,
            angular_acceleration: self.angular_acceleration * h,
            motor_rate: self.motor_rate.map(|v| v * h),
        }
    }
}

impl<T: Real> OdeState<T> for QuadrotorState<T> {
    type Deriv = QuadrotorDeriv<T>;

    #[inline]
    fn add_scaled(&self, d: &QuadrotorDeriv<T>, h: T) -> Self {
        Self {
            position: self.position + d.velocity * h,
            velocity: self.velocity + d.acceleration * h,
            attitude: q_add(&self.attitude, &d.attitude_rate, h),
            omega: self.omega + d.angular_acceleration * h,
            motor_rpm: arr_add(&self.motor_rpm, &d.motor_rate, h),
        }
    }
    #[inline]
    fn retract(&self, d: &QuadrotorDeriv<T>, h: T) -> Self {
        Self {
            position: self.position + d.velocity * h,
            velocity: self.velocity + d.acceleration * h,
            attitude: self.attitude * quat_exp(&(d.body_rate * h)),
            omega: self.omega + d.angular_acceleration * h,
            motor_rpm: arr_add(&self.motor_rpm, &d.motor_rate, h),
        }
    }
    #[inline]
    fn dexp_inv(d: &QuadrotorDeriv<T>, offset: &QuadrotorDeriv<T>) -> QuadrotorDeriv<T> {
        let phi = offset.body_rate;
        let w = d.body_rate;
        let pw = phi.cross(&w);
        // Body-side (right-trivialised) form q = q_n ⊗ exp(φ): φ̇ = J_r⁻¹(φ) ω
        // = ω + ½ φ×ω + 1/12 φ×(φ×ω) + O(|φ|³) (series of the SO(3) right-Jacobian
        // inverse, Solà, Deray & Atchuthan 2018, "A micro Lie theory...", App. B).
        let corrected = w + pw * T::HALF + phi.cross(&pw) * T::from_f64(1.0 / 12.0);
        QuadrotorDeriv {
            body_rate: corrected,
            ..*d
        }
    }
    #[inline]
    fn project(&self) -> Self {
        Self {
            attitude: self.attitude.normalize(),
            ..*self
        }
    }
    #[inline]
    fn is_finite(&self) -> bool {
        self.position.is_finite()
            && self.velocity.is_finite()
            && self.attitude.is_finite()
            && self.omega.is_finite()
            && self.motor_rpm.iter().all(|v| v.is_finite())
    }
}
