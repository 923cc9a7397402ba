//! Differential flatness of the quadrotor: from the flat output (position and its
//! derivatives up to snap, yaw up to ψ̈) to the full nominal state and inputs —
//! rotation, body angular velocity and acceleration, collective thrust, body torques
//! and the four Crazyflie motor forces.
//!
//! ## Construction (z up, body → world rotation `R = [x_b y_b z_b]`)
//!
//! Mellinger & Kumar 2011 ("Minimum snap trajectory generation and control for
//! quadrotors", ICRA, Sec. III): with the thrust acceleration `t = a + g e₃`,
//! `z_b = t/‖t‖`, the heading `x_c = (cos ψ, sin ψ, 0)`, `y_b = z_b × x_c / ‖z_b × x_c‖`,
//! `x_b = y_b × z_b` (the same choice as Lee, Leok & McClamroch 2010 and the `control`
//! crate). ψ is therefore the heading of `x_c`; the Z-Y-X Euler yaw of `R` equals ψ only
//! when level.
//!
//! Derivatives: every unit vector `e = u/‖u‖` is differentiated exactly twice,
//! `ė = (u̇ − (e·u̇) e)/‖u‖`, `ë = (ü − n̈ e − 2ṅ ė)/‖u‖` with `ṅ = e·u̇`,
//! `n̈ = ė·u̇ + e·ü` (for `z_b`: `u = t`, `u̇ = jerk`, `ü = snap`). `RᵀṘ = ω̂` gives `ω`
//! from three entries (`ω_x = −y_b·ż_b`, `ω_y = x_b·ż_b`, `ω_z = −x_b·ẏ_b`), and `ω̇` is
//! their derivative (`vehicle::flat::body_acceleration`, the controller's formula too:
//! `ẋ_b = ẏ_b × z_b + y_b × ż_b` is formed by `x_axis_rate`, `ẍ_b` never). Same result
//! as the closed forms of Faessler, Franchi & Scaramuzza 2018 (RA-L, "Differential
//! flatness of quadrotor dynamics subject to rotor drag", Sec. IV, without drag), but
//! also exact for ω_z — Mellinger & Kumar's `ω_z = ψ̇ z_W·z_B` belongs to their Z-X-Y
//! Euler construction, not to the `x_c` one used here.
//!
//! Inputs: thrust `T = m‖t‖` along `z_b`; Euler's equation `τ = J ω̇ + ω × J ω`;
//! motor forces by the Crazyflie power distribution (CRAZYFLIE.md, "Power
//! distribution"): `r = τx/(4l)`, `p = τy/(4l)`, `y = τz/(4κ)`,
//! `f1 = T/4 − r − p − y`, `f2 = T/4 − r + p + y`, `f3 = T/4 + r + p − y`,
//! `f4 = T/4 + r − p + y` (X layout: M1 front-right (+x, −y), M2 back-right, M3
//! back-left, M4 front-left; lever `l = arm/√2`, κ the torque-to-thrust ratio). These are
//! the exact inverse of the rigid-body wrench, unclamped; [`FlatFlags::motor_limit`]
//! tells the caller when they leave `[0, f_max]`. The constants, the regular
//! construction (`vehicle::flat`: unit-vector derivatives, `x_b`, `y_b` from `z_b` and the
//! heading, ω) and the inverse mixer come from the `vehicle` crate, which `control`
//! shares, so `planning` stays independent of the controller crate.
//!
//! ## Singular cases (documented fallbacks, never NaN)
//!
//! * **Free fall** (`‖a + g e₃‖ < min_thrust_acc`): the thrust direction is undefined.
//!   Fallback: `z_b = e₃` (upright) with zero tilt rates, so `R = Rz(ψ)`,
//!   `ω = (0, 0, ψ̇)`, `ω̇ = (0, 0, ψ̈)`, thrust `m‖t‖` (tiny). Flag `free_fall`.
//! * **Heading singularity** (`‖z_b × x_c‖ < min_heading_sin`: the body z axis lies
//!   along the requested heading, pitch ≈ ±90°). Fallback: the alternative heading
//!   vector `y_c = (−sin ψ, cos ψ, 0)` with `x_b = y_c × z_b/‖·‖`, `y_b = z_b × x_b`
//!   (well defined there, since `y_c ⊥ x_c`), differentiated the same way. Flag
//!   `yaw_singular`. The rotation jumps when the construction switches.
//! * **Non-finite input**, or finite input whose products overflow (e.g. ψ̇ = 1e300:
//!   ψ̇² = ∞): level hover output (R = I, ω = ω̇ = 0, T = m g, equal motor forces),
//!   non-finite fields of the flat output replaced by 0; flag `invalid_input`.
//!
//! Cannot do: rotor drag, motor dynamics or saturation (forces are nominal), yaw
//! wrapping.

use crate::poly4d::FlatOutput;
use linalg::{Matrix3, Quaternion, Real, Vector3};
use vehicle::flat::{
    body_acceleration, body_rates, heading_axes, unit_derivs, x_axis_rate, UnitDerivs,
};
use vehicle::{Airframe, InverseX};

/// Vehicle constants the flatness map needs. Build with [`Vehicle::new`] (validated)
/// or a Crazyflie preset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vehicle<T> {
    mass: T,
    inertia: Matrix3<T>,
    gravity: T,
    lever: T,
    kappa: T,
    /// The inverse mixer with 1/(4l) and 1/(4κ) precomputed: it multiplies instead of
    /// dividing.
    inverse_mixer: InverseX<T>,
    motor_max_force: T,
    min_thrust_acc: T,
    min_heading_sin: T,
}

/// Invalid vehicle constants.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VehicleError {
    /// The named value is not finite or not in its allowed range.
    Invalid(&'static str),
}

impl core::fmt::Display for VehicleError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Invalid(name) => write!(f, "vehicle parameter {name} is invalid"),
        }
    }
}

impl core::error::Error for VehicleError {}

impl<T: Real> Vehicle<T> {
    /// Default free-fall threshold on ‖a + g e₃‖ [m/s²]: 1 % of g. Below it the thrust
    /// direction is numerically meaningless (ω ∝ ‖jerk‖/‖t‖).
    pub const DEFAULT_MIN_THRUST_ACC: f64 = 0.0981;
    /// Default heading-singularity threshold on ‖z_b × x_c‖ (sine of the angle between
    /// the body z axis and the heading): 1e-2, i.e. within ≈0.6° of the singularity.
    pub const DEFAULT_MIN_HEADING_SIN: f64 = 1e-2;

    /// Validated constants: `mass` \[kg\] > 0, `inertia` \[kg·m²\] symmetric with positive
    /// diagonal, `arm_length` \[m\] > 0 (centre → motor; lever `arm/√2`), `kappa` \[m\] > 0
    /// (torque-to-thrust ratio), `gravity` \[m/s²\] ≥ 0, `motor_max_force` \[N\] > 0.
    pub fn new(
        mass: T,
        inertia: Matrix3<T>,
        arm_length: T,
        kappa: T,
        gravity: T,
        motor_max_force: T,
    ) -> Result<Self, VehicleError> {
        let pos = |v: T, name| {
            if v.is_finite() && v > T::ZERO {
                Ok(())
            } else {
                Err(VehicleError::Invalid(name))
            }
        };
        pos(mass, "mass")?;
        pos(arm_length, "arm_length")?;
        pos(kappa, "kappa")?;
        pos(motor_max_force, "motor_max_force")?;
        if !(gravity.is_finite() && gravity >= T::ZERO) {
            return Err(VehicleError::Invalid("gravity"));
        }
        if !inertia.is_finite()
            || inertia.asymmetry() > T::EPSILON * inertia.amax()
            || (0..3).any(|i| inertia[(i, i)] <= T::ZERO)
        {
            return Err(VehicleError::Invalid("inertia"));
        }
        Ok(Self::build(
            mass,
            inertia,
            arm_length,
            kappa,
            gravity,
            motor_max_force,
        ))
    }

    /// Without validation (callers validated or pass constants).
    fn build(
        mass: T,
        inertia: Matrix3<T>,
        arm_length: T,
        kappa: T,
        gravity: T,
        motor_max_force: T,
    ) -> Self {
        let lever = arm_length * T::from_f64(core::f64::consts::FRAC_1_SQRT_2);
        Self {
            mass,
            inertia,
            gravity,
            lever,
            kappa,
            inverse_mixer: InverseX::new(lever, kappa),
            motor_max_force,
            min_thrust_acc: T::from_f64(Self::DEFAULT_MIN_THRUST_ACC),
            min_heading_sin: T::from_f64(Self::DEFAULT_MIN_HEADING_SIN),
        }
    }

    /// The flatness map's view of `airframe` (mass, inertia, arm, κ, gravity, motor
    /// limit converted to `T`), validated as by [`Vehicle::new`].
    pub fn from_airframe(airframe: &Airframe) -> Result<Self, VehicleError> {
        let f = T::from_f64;
        Self::new(
            f(airframe.mass),
            Matrix3::from_fn(|i, k| f(airframe.inertia[i][k])),
            f(airframe.arm_length),
            f(airframe.torque_to_thrust),
            f(airframe.gravity),
            f(airframe.motor_max_thrust),
        )
    }

    /// Crazyflie 2.1 ([`Airframe::crazyflie21_stock`]: Förster 2015 inertia, arm
    /// 0.046 m, κ = 0.0069929 m, g = 9.81, f_max = 0.12 N) with total mass `mass`
    /// \[kg\]. `None` if `mass` is not finite and > 0.
    pub fn crazyflie21(mass: T) -> Option<Self> {
        let mut v = Self::from_airframe(&Airframe::crazyflie21_stock()).ok()?;
        if !(mass.is_finite() && mass > T::ZERO) {
            return None;
        }
        v.mass = mass;
        Some(v)
    }

    /// The configuration of the shared flight logs ([`Airframe::crazyflie21_logging`]:
    /// 34.7 g).
    pub fn crazyflie21_logging() -> Self {
        let a = Airframe::crazyflie21_logging();
        let f = T::from_f64;
        Self::build(
            f(a.mass),
            Matrix3::from_fn(|i, k| f(a.inertia[i][k])),
            f(a.arm_length),
            f(a.torque_to_thrust),
            f(a.gravity),
            f(a.motor_max_thrust),
        )
    }

    /// Replaces the singularity thresholds (see the module docs); non-finite or
    /// negative values are rejected.
    pub fn with_thresholds(
        mut self,
        min_thrust_acc: T,
        min_heading_sin: T,
    ) -> Result<Self, VehicleError> {
        if !(min_thrust_acc.is_finite() && min_thrust_acc >= T::ZERO) {
            return Err(VehicleError::Invalid("min_thrust_acc"));
        }
        if !(min_heading_sin.is_finite() && min_heading_sin >= T::ZERO) {
            return Err(VehicleError::Invalid("min_heading_sin"));
        }
        self.min_thrust_acc = min_thrust_acc;
        self.min_heading_sin = min_heading_sin;
        Ok(self)
    }

    /// Mass \[kg\].
    pub fn mass(&self) -> T {
        self.mass
    }
    /// Inertia \[kg·m²\].
    pub fn inertia(&self) -> Matrix3<T> {
        self.inertia
    }
    /// Gravity \[m/s²\].
    pub fn gravity(&self) -> T {
        self.gravity
    }
    /// Per-axis lever `arm/√2` \[m\].
    pub fn lever(&self) -> T {
        self.lever
    }
    /// Torque-to-thrust ratio κ \[m\].
    pub fn kappa(&self) -> T {
        self.kappa
    }
    /// Motor force limit \[N\] (only used for [`FlatFlags::motor_limit`]).
    pub fn motor_max_force(&self) -> T {
        self.motor_max_force
    }

    /// Motor forces M1..M4 \[N\] for thrust `thrust` \[N\] and body torque `torque` [N·m]:
    /// the Crazyflie power distribution without clamping (module docs).
    #[inline]
    pub fn motor_forces(&self, thrust: T, torque: &Vector3<T>) -> [T; 4] {
        self.inverse_mixer.forces(thrust, torque)
    }
}

/// Which fallbacks were taken (all false on the regular path).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct FlatFlags {
    /// ‖a + g e₃‖ below the threshold: upright fallback attitude.
    pub free_fall: bool,
    /// Body z along the heading `x_c`: the `y_c` construction was used.
    pub yaw_singular: bool,
    /// A nominal motor force is < 0 or > the motor limit (the reference is not flyable
    /// exactly; the forces are still the exact inverse of the wrench).
    pub motor_limit: bool,
    /// The flat output had a NaN or ∞, or a result overflowed: hover output.
    pub invalid_input: bool,
}

impl FlatFlags {
    /// True if the attitude came from a fallback (free fall, heading singularity or bad
    /// input) rather than the regular construction.
    pub fn degenerate(&self) -> bool {
        self.free_fall || self.yaw_singular || self.invalid_input
    }
}

/// The full nominal state and inputs of a flat output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatState<T: Real> {
    /// The flat output this was computed from (sanitised if `invalid_input`).
    pub output: FlatOutput<T>,
    /// Attitude, body → world, columns `x_b, y_b, z_b`.
    pub rotation: Matrix3<T>,
    /// Body angular velocity ω \[rad/s\].
    pub omega: Vector3<T>,
    /// Body angular acceleration ω̇ \[rad/s²\].
    pub omega_dot: Vector3<T>,
    /// Collective thrust along `z_b` \[N\].
    pub thrust: T,
    /// Body torque \[N·m\].
    pub torque: Vector3<T>,
    /// Motor forces M1..M4 \[N\] (unclamped).
    pub motor_forces: [T; 4],
    /// Fallbacks taken.
    pub flags: FlatFlags,
}

impl<T: Real> FlatState<T> {
    /// Attitude as a unit quaternion (body → world).
    pub fn attitude(&self) -> Quaternion<T> {
        Quaternion::from_rotation_matrix(&self.rotation)
    }
    /// Mass-normalised thrust ‖a + g e₃‖ \[m/s²\].
    pub fn thrust_acc(&self, vehicle: &Vehicle<T>) -> T {
        self.thrust / vehicle.mass
    }
}

fn cols<T: Real>(x: &Vector3<T>, y: &Vector3<T>, z: &Vector3<T>) -> Matrix3<T> {
    Matrix3::from_rows([[x[0], y[0], z[0]], [x[1], y[1], z[1]], [x[2], y[2], z[2]]])
}

// ANCHOR: flat_state
/// The flatness map (module docs). Allocation-free, no panics; ≈ 250 flops, one
/// `sin_cos`, two square roots and two divisions.
pub fn flat_state<T: Real>(vehicle: &Vehicle<T>, out: &FlatOutput<T>) -> FlatState<T> {
    let mut flags = FlatFlags::default();
    if !out.is_finite() {
        return invalid(vehicle, out);
    }
    let g = vehicle.gravity;
    let mut t = out.acc;
    t.data[2][0] += g;

    let (s, c) = out.yaw.sin_cos();
    let (w1, w2) = (out.yaw_rate, out.yaw_acc);

    let zero = Vector3::zeros();
    let z = unit_derivs(&t, &out.jerk, &out.snap, vehicle.min_thrust_acc).unwrap_or_else(|| {
        flags.free_fall = true;
        UnitDerivs {
            n: t.norm(),
            e: Vector3::new(T::ZERO, T::ZERO, T::ONE),
            de: zero,
            dde: zero,
        }
    });
    let (zb, dzb, ddzb) = (z.e, z.de, z.dde);

    // Only x_b, y_b, ẏ_b, ÿ_b and z_b with its derivatives are needed (see below).
    let (xb, y) = match heading_axes(&z, (s, c), w1, w2, vehicle.min_heading_sin) {
        Some(h) => (h.x, [h.y, h.dy, h.ddy]),
        None => {
            // Fallback: x_b = unit(y_c × z_b), y_b = z_b × x_b. ‖y_c × z_b‖ ≥ 0.99 here
            // because z_b is within the threshold of ±x_c ⊥ y_c.
            // ẏ_c = −ψ̇ x_c, ÿ_c = −ψ̈ x_c − ψ̇² y_c.
            flags.yaw_singular = true;
            let xc = Vector3::new(c, s, T::ZERO);
            let yc = Vector3::new(-s, c, T::ZERO);
            let dyc = xc * (-w1);
            let ddyc = xc * (-w2) - yc * (w1 * w1);
            let u = yc.cross(&zb);
            let du = dyc.cross(&zb) + yc.cross(&dzb);
            let ddu = ddyc.cross(&zb) + dyc.cross(&dzb) * T::TWO + yc.cross(&ddzb);
            let xb = unit_derivs(&u, &du, &ddu, T::ZERO).unwrap_or(UnitDerivs {
                n: T::ONE,
                e: xc,
                de: zero,
                dde: zero,
            });
            let y = [
                zb.cross(&xb.e),
                dzb.cross(&xb.e) + zb.cross(&xb.de),
                ddzb.cross(&xb.e) + dzb.cross(&xb.de) * T::TWO + zb.cross(&xb.dde),
            ];
            (xb.e, y)
        }
    };
    let yb = y[0];
    let thrust_acc = z.n;
    let omega = body_rates(&xb, &yb, &y[1], &dzb);
    let dxb = x_axis_rate(&yb, &y[1], &zb, &dzb);
    let omega_dot = body_acceleration(&xb, &dxb, &yb, &y[1], &y[2], &dzb, &ddzb);
    let rotation = cols(&xb, &yb, &zb);

    let j = &vehicle.inertia;
    let torque = *j * omega_dot + omega.cross(&(*j * omega));
    let thrust = vehicle.mass * thrust_acc;
    let motor_forces = vehicle.motor_forces(thrust, &torque);
    // finite input can still overflow (ψ̇², ‖t‖ of a huge acceleration): never return a
    // non-finite state unflagged
    if !(rotation.is_finite()
        && omega.is_finite()
        && omega_dot.is_finite()
        && thrust.is_finite()
        && torque.is_finite()
        && motor_forces.iter().all(|f| f.is_finite()))
    {
        return invalid(vehicle, out);
    }
    flags.motor_limit = motor_forces
        .iter()
        .any(|f| *f < T::ZERO || *f > vehicle.motor_max_force);
    FlatState {
        output: *out,
        rotation,
        omega,
        omega_dot,
        thrust,
        torque,
        motor_forces,
        flags,
    }
}
// ANCHOR_END: flat_state

#[cold]
fn invalid<T: Real>(vehicle: &Vehicle<T>, out: &FlatOutput<T>) -> FlatState<T> {
    let fin = |v: Vector3<T>| v.map(|x| if x.is_finite() { x } else { T::ZERO });
    let sc = |x: T| if x.is_finite() { x } else { T::ZERO };
    let output = FlatOutput {
        pos: fin(out.pos),
        vel: fin(out.vel),
        acc: fin(out.acc),
        jerk: fin(out.jerk),
        snap: fin(out.snap),
        yaw: sc(out.yaw),
        yaw_rate: sc(out.yaw_rate),
        yaw_acc: sc(out.yaw_acc),
    };
    let thrust = vehicle.mass * vehicle.gravity;
    FlatState {
        output,
        rotation: Matrix3::identity(),
        omega: Vector3::zeros(),
        omega_dot: Vector3::zeros(),
        thrust,
        torque: Vector3::zeros(),
        motor_forces: [thrust * T::from_f64(0.25); 4],
        flags: FlatFlags {
            invalid_input: true,
            ..FlatFlags::default()
        },
    }
}
