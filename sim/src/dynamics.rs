//! The interface shared by the 1D, 2D and 3D models, and the four integrators.
//!
//! A model implements [`Dynamics`]: a state type (implementing [`OdeState`]), an action
//! type (held constant over a step, zero-order hold), and the time derivative. The
//! derivative type implements [`Tangent`] (linear combinations).
//!
//! # Integrators ([`Integrator`])
//!
//! * `Euler`, `Rk4` — the classical methods in the state's embedding space: a unit
//!   quaternion is advanced as a 4-vector with `q̇ = ½ q ⊗ (0, ω)`.
//! * `ExpEuler`, `ExpRk4` — Lie-group methods: the quaternion is advanced by the
//!   exponential map, `q ⊗ exp(φ)`. `ExpRk4` is Runge–Kutta–Munthe-Kaas (Munthe-Kaas
//!   1998, "Runge–Kutta methods on Lie groups", BIT 38) with `dexp⁻¹` truncated after
//!   the second commutator; in the body-side form `q = q_n ⊗ exp(φ)` that is the series
//!   of the inverse right Jacobian, `φ̇ = ω + ½ φ×ω + 1/12 φ×(φ×ω)`, which keeps order 4
//!   (truncating at order ≥ p − 2 suffices, Munthe-Kaas 1998).
//!
//! For models without rotation (1D, 2D) the exp-map variants equal the classical ones.
//!
//! # Re-normalisation policy
//!
//! The quaternion is re-normalised exactly once, at the end of every step
//! ([`OdeState::project`]), for all four integrators; stage states inside RK4 are not
//! normalised (the derivative is a smooth function of a non-unit `q` whose exact flow
//! keeps `|q|` constant, so the order is not affected). The Euclidean methods drift off
//! the unit sphere by O(h²) per step without it; the exp-map methods only by rounding.
//! [`step_raw`] skips the projection, for studying exactly that.

use linalg::Real;

/// A time derivative (or a tangent vector) that can be combined linearly.
pub trait Tangent<T: Real>: Copy {
    /// The zero derivative.
    fn zero() -> Self;
    /// `self + h·o`.
    fn add_scaled(&self, o: &Self, h: T) -> Self;
    /// `h·self`.
    fn scale(&self, h: T) -> Self {
        Self::zero().add_scaled(self, h)
    }
}

/// A model state: a vector space, optionally with a rotation (unit quaternion) part.
pub trait OdeState<T: Real>: Copy {
    /// The derivative / tangent type.
    type Deriv: Tangent<T>;
    /// Vector-space update `x + h·d` (a quaternion is added as a 4-vector, not
    /// normalised).
    fn add_scaled(&self, d: &Self::Deriv, h: T) -> Self;
    /// Group update: like [`Self::add_scaled`], but the rotation part advances by
    /// `q ⊗ exp(h·ω)` with `ω` the rotation tangent carried in `d`. Default: additive.
    fn retract(&self, d: &Self::Deriv, h: T) -> Self {
        self.add_scaled(d, h)
    }
    /// The `dexp⁻¹` correction of RKMK: maps the stage derivative `d` at the stage
    /// offset `offset` (whose rotation tangent is the rotation vector φ, already scaled
    /// by the step) to the derivative of the local coordinates. Default: `d`.
    fn dexp_inv(d: &Self::Deriv, offset: &Self::Deriv) -> Self::Deriv {
        let _ = offset;
        *d
    }
    /// Projection back onto the state manifold (quaternion normalisation). Default:
    /// identity.
    fn project(&self) -> Self {
        *self
    }
    /// True unless some component is NaN or ±∞.
    fn is_finite(&self) -> bool;
}

// ANCHOR: dynamics_trait
/// A continuous-time model `ẋ = f(x, u)`.
pub trait Dynamics<T: Real> {
    /// State type.
    type State: OdeState<T>;
    /// Action (input), held constant over one integration step.
    type Action: Copy;
    /// The time derivative `f(x, u)`.
    fn derivative(&self, x: &Self::State, u: &Self::Action) -> <Self::State as OdeState<T>>::Deriv;
    /// Applied after every step: algebraic parts of the state (e.g. a motor with zero
    /// time constant that follows its command). Default: identity.
    fn after_step(&self, x: Self::State, u: &Self::Action) -> Self::State {
        let _ = u;
        x
    }
}
// ANCHOR_END: dynamics_trait

/// Integration method; see the [module docs](self).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Integrator {
    /// Explicit Euler in the embedding space (order 1).
    Euler,
    /// Classical 4th-order Runge–Kutta in the embedding space (order 4).
    Rk4,
    /// Euler with the quaternion advanced by the exponential map (order 1).
    ExpEuler,
    /// Runge–Kutta–Munthe-Kaas, 4th order, quaternion by the exponential map.
    ExpRk4,
}

impl Integrator {
    /// All four, in a fixed order (for tables and tests).
    pub const ALL: [Integrator; 4] = [
        Integrator::Euler,
        Integrator::Rk4,
        Integrator::ExpEuler,
        Integrator::ExpRk4,
    ];
    /// Theoretical global order of accuracy.
    pub fn order(self) -> u32 {
        match self {
            Integrator::Euler | Integrator::ExpEuler => 1,
            Integrator::Rk4 | Integrator::ExpRk4 => 4,
        }
    }
    /// Derivative evaluations per step.
    pub fn stages(self) -> u32 {
        match self {
            Integrator::Euler | Integrator::ExpEuler => 1,
            Integrator::Rk4 | Integrator::ExpRk4 => 4,
        }
    }
    /// Short name (`euler`, `rk4`, `exp-euler`, `exp-rk4`).
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Euler => "euler",
            Integrator::Rk4 => "rk4",
            Integrator::ExpEuler => "exp-euler",
            Integrator::ExpRk4 => "exp-rk4",
        }
    }
}

/// Why a step was refused or failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepError {
    /// `dt` was not finite and positive.
    InvalidDt,
    /// The resulting state had a NaN or infinite component (input state, action or
    /// parameters were unusable).
    NonFinite,
}

impl core::fmt::Display for StepError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            StepError::InvalidDt => f.write_str("time step must be finite and positive"),
            StepError::NonFinite => f.write_str("integration produced a non-finite state"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for StepError {}

/// One step of `dt` seconds with the action held constant, then the re-normalisation
/// policy ([`OdeState::project`]) and [`Dynamics::after_step`].
///
/// Never allocates. Errors: `dt` not finite/positive, or a non-finite result.
#[inline]
pub fn step<T: Real, D: Dynamics<T>>(
    model: &D,
    x: &D::State,
    u: &D::Action,
    dt: T,
    method: Integrator,
) -> Result<D::State, StepError> {
    let raw = step_raw(model, x, u, dt, method)?;
    let next = model.after_step(raw.project(), u);
    if next.is_finite() {
        Ok(next)
    } else {
        Err(StepError::NonFinite)
    }
}

/// [`step`] without the projection, the `after_step` hook and the finiteness check:
/// for studying normalisation drift. Errors only on an invalid `dt`.
#[inline]
pub fn step_raw<T: Real, D: Dynamics<T>>(
    model: &D,
    x: &D::State,
    u: &D::Action,
    dt: T,
    method: Integrator,
) -> Result<D::State, StepError> {
    if !(dt.is_finite() && dt > T::ZERO) {
        return Err(StepError::InvalidDt);
    }
    let h = dt;
    let h2 = h * T::HALF;
    let sixth = T::ONE / T::from_f64(6.0);
    Ok(match method {
        Integrator::Euler => {
            let k1 = model.derivative(x, u);
            x.add_scaled(&k1, h)
        }
        Integrator::ExpEuler => {
            let k1 = model.derivative(x, u);
            x.retract(&k1, h)
        }
        // ANCHOR: rk4
        Integrator::Rk4 => {
            let k1 = model.derivative(x, u);
            let k2 = model.derivative(&x.add_scaled(&k1, h2), u);
            let k3 = model.derivative(&x.add_scaled(&k2, h2), u);
            let k4 = model.derivative(&x.add_scaled(&k3, h), u);
            let k = k1
                .add_scaled(&k2, T::TWO)
                .add_scaled(&k3, T::TWO)
                .add_scaled(&k4, T::ONE);
            x.add_scaled(&k, h * sixth)
            // ANCHOR_END: rk4
        }
        Integrator::ExpRk4 => {
            // RKMK4: stages in local coordinates θ around x (Munthe-Kaas 1998).
            let k1 = model.derivative(x, u);
            let th2 = k1.scale(h2);
            let k2 = D::State::dexp_inv(&model.derivative(&x.retract(&th2, T::ONE), u), &th2);
            let th3 = k2.scale(h2);
            let k3 = D::State::dexp_inv(&model.derivative(&x.retract(&th3, T::ONE), u), &th3);
            let th4 = k3.scale(h);
            let k4 = D::State::dexp_inv(&model.derivative(&x.retract(&th4, T::ONE), u), &th4);
            let k = k1
                .add_scaled(&k2, T::TWO)
                .add_scaled(&k3, T::TWO)
                .add_scaled(&k4, T::ONE);
            x.retract(&k, h * sixth)
        }
    })
}

/// Integrates `n` steps of `dt` with a constant action; stops at the first error.
pub fn simulate<T: Real, D: Dynamics<T>>(
    model: &D,
    x0: &D::State,
    u: &D::Action,
    dt: T,
    n: usize,
    method: Integrator,
) -> Result<D::State, StepError> {
    let mut x = *x0;
    for _ in 0..n {
        x = step(model, &x, u, dt, method)?;
    }
    Ok(x)
}
