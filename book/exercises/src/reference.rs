//! The reference solutions: rfr's own code behind the exercises' signatures.

use crate::answers::MahonyState;
use control::{AttitudeSetpoint, LeeController, Setpoint, VehicleState};
use estimators::Mahony;
use linalg::{Matrix3, Quaternion, Vector, Vector3};
use planning::poly::Polynomial;
use sim::{Dynamics, Integrator, OdeState, Tangent};

/// `linalg::Quaternion::exp`.
pub fn quat_exp(phi: &Vector3<f64>) -> Quaternion<f64> {
    Quaternion::exp(phi)
}

/// A vector state for `sim`'s integrators.
#[derive(Clone, Copy, Debug)]
struct State<const N: usize>(Vector<f64, N>);

impl<const N: usize> Tangent<f64> for State<N> {
    fn zero() -> Self {
        Self(Vector::zeros())
    }
    fn add_scaled(&self, o: &Self, h: f64) -> Self {
        Self(self.0 + o.0 * h)
    }
}

impl<const N: usize> OdeState<f64> for State<N> {
    type Deriv = Self;
    fn add_scaled(&self, d: &Self, h: f64) -> Self {
        Self(self.0 + d.0 * h)
    }
    fn is_finite(&self) -> bool {
        self.0.is_finite()
    }
}

struct Ode<'a, const N: usize>(&'a dyn Fn(&Vector<f64, N>) -> Vector<f64, N>);

impl<const N: usize> Dynamics<f64> for Ode<'_, N> {
    type State = State<N>;
    type Action = ();
    fn derivative(&self, x: &State<N>, _: &()) -> State<N> {
        State((self.0)(&x.0))
    }
}

/// `sim::step_raw` with [`Integrator::Rk4`] (returns NaN for an invalid `h`).
pub fn rk4_step<const N: usize>(
    f: &dyn Fn(&Vector<f64, N>) -> Vector<f64, N>,
    x: &Vector<f64, N>,
    h: f64,
) -> Vector<f64, N> {
    sim::step_raw(&Ode(f), &State(*x), &(), h, Integrator::Rk4)
        .map(|s| s.0)
        .unwrap_or(Vector::from_fn(|_, _| f64::NAN))
}

/// The `e_r` of `control::LeeController`'s attitude loop (its diagnostics): the paper's
/// `e_R` (Lee, Leok, McClamroch 2010, Eq. 10), as the firmware's `controller_lee.c`
/// (`0.5 · (eRM₂₁, eRM₀₂, eRM₁₀)`).
pub fn attitude_error(r: &Matrix3<f64>, rd: &Matrix3<f64>) -> Vector3<f64> {
    let mut c = LeeController::<f64>::default();
    let mut state = VehicleState::at_rest(Vector3::zeros());
    state.attitude = Quaternion::from_rotation_matrix(r);
    let sp = Setpoint::Attitude(AttitudeSetpoint {
        attitude: Quaternion::from_rotation_matrix(rd),
        angular_velocity: Vector3::zeros(),
        angular_acceleration: Vector3::zeros(),
        thrust: 0.3,
    });
    c.step_with_diagnostics(&state, &sp, 0.002).1.e_r
}

/// `estimators::Mahony::update` from the given state. The filter starts with a zero
/// integral and cannot be given another, so a non-zero `s.integral` is replayed as a
/// gyro offset for the one step (the filter adds both the same way) and added back after;
/// without a usable accelerometer the filter integrates the bare gyro.
pub fn mahony_step(
    s: &MahonyState,
    gyro: &Vector3<f64>,
    acc: &Vector3<f64>,
    dt: f64,
    two_kp: f64,
    two_ki: f64,
) -> MahonyState {
    let mut m = Mahony::new(two_kp, two_ki);
    let corrected = acc.norm_squared() >= f64::MIN_POSITIVE;
    let w = if corrected { *gyro + s.integral } else { *gyro };
    if m.set_attitude(s.q).is_err() || m.update(&w, acc, dt).is_err() {
        return MahonyState {
            q: Quaternion::new(f64::NAN, f64::NAN, f64::NAN, f64::NAN),
            integral: Vector3::new(f64::NAN, f64::NAN, f64::NAN),
        };
    }
    MahonyState {
        q: m.attitude(),
        integral: s.integral + m.integral(),
    }
}

/// `planning::poly::Polynomial::eval_derivatives` (extended Horner).
pub fn eval_derivatives(coeffs: &[f64; 8], t: f64) -> [f64; 5] {
    Polynomial::new(*coeffs).eval_derivatives::<5>(t)
}

/// `firmware::convert::acc_world_g`.
pub fn acc_world_g(r: &Matrix3<f32>, f: &Vector3<f32>) -> Vector3<f32> {
    firmware::convert::acc_world_g(r, f)
}
