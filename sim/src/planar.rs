//! 2D planar model in the world y–z plane (roll θ about x), two thrusters.
//!
//! Thruster 0 sits at body `y = −l` (right), thruster 1 at `y = +l` (left); both push
//! along body z. With `F = f0 + f1` (each clamped to `[0, f_max]`):
//! `ÿ = −F sin θ / m`, `z̈ = F cos θ / m − g`, `θ̈ = l (f1 − f0) / I`.
//! No drag, no motor dynamics, no ground contact.

use crate::dynamics::{Dynamics, OdeState, Tangent};
use crate::params::ParamError;
use crate::vertical::{check_nonneg, check_pos};
use linalg::Real;

/// State (and derivative) of the planar model.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PlanarState<T> {
    /// Horizontal position \[m\].
    pub y: T,
    /// Height \[m\].
    pub z: T,
    /// Roll angle \[rad\] (positive rotates body z towards −y).
    pub theta: T,
    /// ẏ \[m/s\].
    pub vy: T,
    /// ż \[m/s\].
    pub vz: T,
    /// θ̇ \[rad/s\].
    pub theta_rate: T,
}

/// The planar model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Planar<T> {
    /// Mass \[kg\].
    pub mass: T,
    /// Moment of inertia about x \[kg·m²\].
    pub inertia: T,
    /// Lever of each thruster \[m\].
    pub lever: T,
    /// Gravity \[m/s²\].
    pub gravity: T,
    /// Thrust limit per thruster \[N\].
    pub max_thrust: T,
}

impl<T: Real> Planar<T> {
    /// Validated constructor.
    pub fn new(
        mass: T,
        inertia: T,
        lever: T,
        gravity: T,
        max_thrust: T,
    ) -> Result<Self, ParamError> {
        check_pos("mass", mass)?;
        check_pos("inertia", inertia)?;
        check_pos("lever", lever)?;
        check_pos("max_thrust", max_thrust)?;
        check_nonneg("gravity", gravity)?;
        Ok(Self {
            mass,
            inertia,
            lever,
            gravity,
            max_thrust,
        })
    }
}

impl<T: Real> Tangent<T> for PlanarState<T> {
    fn zero() -> Self {
        Self::default_zero()
    }
    #[inline]
    fn add_scaled(&self, o: &Self, h: T) -> Self {
        Self {
            y: self.y + h * o.y,
            z: self.z + h * o.z,
            theta: self.theta + h * o.theta,
            vy: self.vy + h * o.vy,
            vz: self.vz + h * o.vz,
            theta_rate: self.theta_rate + h * o.theta_rate,
        }
    }
}

impl<T: Real> PlanarState<T> {
    fn default_zero() -> Self {
        Self {
            y: T::ZERO,
            z: T::ZERO,
            theta: T::ZERO,
            vy: T::ZERO,
            vz: T::ZERO,
            theta_rate: T::ZERO,
        }
    }
}

impl<T: Real> OdeState<T> for PlanarState<T> {
    type Deriv = PlanarState<T>;
    #[inline]
    fn add_scaled(&self, d: &Self, h: T) -> Self {
        Tangent::add_scaled(self, d, h)
    }
    fn is_finite(&self) -> bool {
        [
            self.y,
            self.z,
            self.theta,
            self.vy,
            self.vz,
            self.theta_rate,
        ]
        .iter()
        .all(|v| v.is_finite())
    }
}

impl<T: Real> Dynamics<T> for Planar<T> {
    type State = PlanarState<T>;
    type Action = [T; 2];
    #[inline]
    fn derivative(&self, x: &PlanarState<T>, u: &[T; 2]) -> PlanarState<T> {
        let f0 = u[0].clamp(T::ZERO, self.max_thrust);
        let f1 = u[1].clamp(T::ZERO, self.max_thrust);
        let (s, c) = x.theta.sin_cos();
        let f = f0 + f1;
        PlanarState {
            y: x.vy,
            z: x.vz,
            theta: x.theta_rate,
            vy: -f * s / self.mass,
            vz: f * c / self.mass - self.gravity,
            theta_rate: self.lever * (f1 - f0) / self.inertia,
        }
    }
}
