//! 1D model: height and vertical velocity, action = upward thrust \[N\].
//!
//! `ż = v`, `v̇ = clamp(u, 0, u_max)/m − g − (d/m) v` (linear drag `d` \[N/(m/s)\]).
//! No ground contact.

use crate::dynamics::{Dynamics, OdeState, Tangent};
use crate::params::ParamError;
use linalg::Real;

/// State (and derivative) of the 1D model.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct VerticalState<T> {
    /// Height \[m\] (or its rate, in a derivative).
    pub z: T,
    /// Vertical velocity \[m/s\] (or acceleration).
    pub vz: T,
}

/// The 1D model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vertical<T> {
    /// Mass \[kg\].
    pub mass: T,
    /// Gravity \[m/s²\].
    pub gravity: T,
    /// Linear drag \[N/(m/s)\].
    pub drag: T,
    /// Thrust limit \[N\].
    pub max_thrust: T,
}

impl<T: Real> Vertical<T> {
    /// Validated constructor (mass, limit > 0; drag, gravity ≥ 0; all finite).
    pub fn new(mass: T, gravity: T, drag: T, max_thrust: T) -> Result<Self, ParamError> {
        check_pos("mass", mass)?;
        check_pos("max_thrust", max_thrust)?;
        check_nonneg("gravity", gravity)?;
        check_nonneg("drag", drag)?;
        Ok(Self {
            mass,
            gravity,
            drag,
            max_thrust,
        })
    }
}

pub(crate) fn check_pos<T: Real>(field: &'static str, v: T) -> Result<(), ParamError> {
    if !v.is_finite() {
        Err(ParamError::NonFinite { field })
    } else if v > T::ZERO {
        Ok(())
    } else {
        Err(ParamError::NotPositive { field })
    }
}
pub(crate) fn check_nonneg<T: Real>(field: &'static str, v: T) -> Result<(), ParamError> {
    if !v.is_finite() {
        Err(ParamError::NonFinite { field })
    } else if v >= T::ZERO {
        Ok(())
    } else {
        Err(ParamError::Negative { field })
    }
}

impl<T: Real> Tangent<T> for VerticalState<T> {
    fn zero() -> Self {
        Self {
            z: T::ZERO,
            vz: T::ZERO,
        }
    }
    #[inline]
    fn add_scaled(&self, o: &Self, h: T) -> Self {
        Self {
            z: self.z + h * o.z,
            vz: self.vz + h * o.vz,
        }
    }
}

impl<T: Real> OdeState<T> for VerticalState<T> {
    type Deriv = VerticalState<T>;
    #[inline]
    fn add_scaled(&self, d: &Self, h: T) -> Self {
        Tangent::add_scaled(self, d, h)
    }
    fn is_finite(&self) -> bool {
        self.z.is_finite() && self.vz.is_finite()
    }
}

impl<T: Real> Dynamics<T> for Vertical<T> {
    type State = VerticalState<T>;
    type Action = T;
    #[inline]
    fn derivative(&self, x: &VerticalState<T>, u: &T) -> VerticalState<T> {
        let f = u.clamp(T::ZERO, self.max_thrust);
        VerticalState {
            z: x.vz,
            vz: (f - self.drag * x.vz) / self.mass - self.gravity,
        }
    }
}
