//! Multirotor simulator: 1D/2D/3D dynamics, integrators, motor and sensor models.
//!
//! # Public API (stable)
//!
//! * [`Dynamics`] — the interface of every model: `State`, `Action`,
//!   `derivative(&x, &u)`; [`OdeState`] / [`Tangent`] give the integrators what they need.
//! * [`step`]`(&model, &x, &u, dt, Integrator::Rk4) -> Result<State, StepError>` — one
//!   zero-order-hold step with [`Integrator`] `Euler | Rk4 | ExpEuler | ExpRk4`; no
//!   allocation; the quaternion is re-normalised once per step (see [`dynamics`]).
//! * Models: [`Vertical`] (1D, [`VerticalState`], action = thrust \[N\]), [`Planar`]
//!   (2D y–z, [`PlanarState`], action = `[f_right, f_left]` \[N\]) and [`Quadrotor`] (3D,
//!   [`QuadrotorState`]: position/velocity world, quaternion body→world, body ω, rotor
//!   rpm; action [`MotorInput`] `Rpm([..;4])` or `Force([..;4])`).
//! * [`Quadrotor`] helpers: `new(&QuadrotorParams)`, `step`, `wrench_from_forces`,
//!   `forces_from_wrench` (Crazyflie mixer), `rpm_to_force` / `force_to_rpm`
//!   (`f = kf·rpm²`), `hover_state`, `hover_command`, `specific_force`, `motor_wrench`.
//! * [`QuadrotorParams`] — `crazyflie21_stock()`, `crazyflie21_logging()` (34.7 g, the
//!   shared flights), `validate()`; with feature `std`: `load`, `save`,
//!   `from_toml_str`, `to_toml_string`.
//! * [`sensors`] — seeded IMU, PMW3901 flow, VL53L1x ToF, motion capture, each with a
//!   [`sensors::Schedule`] (`due(t)`).
//!
//! Units are SI; frames world z up, body x forward / y left / z up.
//!
//! ```
//! use sim::{Integrator, Quadrotor, QuadrotorParams};
//! use linalg::Vector3;
//! let quad = Quadrotor::<f64>::new(&QuadrotorParams::crazyflie21_logging()).unwrap();
//! let mut x = quad.hover_state(Vector3::new(0.0, 0.0, 1.0));
//! let u = quad.hover_command();
//! for _ in 0..1000 {
//!     x = quad.step(&x, &u, 1e-3, Integrator::Rk4).unwrap();
//! }
//! assert!((x.position.z() - 1.0).abs() < 1e-9);
//! ```
//!
//! A closed loop at 1 kHz with sensors at their own rates (what controller and
//! estimator tests do):
//!
//! ```
//! use sim::sensors::{Imu, ImuParams, TofParams, TofReading, TofSensor};
//! use sim::{Integrator, MotorInput, Quadrotor, QuadrotorParams, Wrench};
//! use linalg::Vector3;
//! let quad = Quadrotor::<f64>::new(&QuadrotorParams::crazyflie21_logging()).unwrap();
//! let mut imu = Imu::<f64>::new(&ImuParams::default(), 1).unwrap();
//! let mut tof = TofSensor::<f64>::new(&TofParams::default(), 2).unwrap();
//! let mut x = quad.hover_state(Vector3::new(0.0, 0.0, 0.5));
//! let (mut n_imu, mut n_tof) = (0, 0);
//! for k in 0..1000 {
//!     let t = k as f64 * 1e-3;
//!     // A controller would compute this wrench; the mixer turns it into motor forces.
//!     let w = Wrench { thrust: quad.mass() * quad.gravity(), torque: Vector3::zeros() };
//!     let u = MotorInput::Force(quad.forces_from_wrench(&w));
//!     if imu.poll(t, &quad.specific_force(&x, &u), &x.omega).is_some() { n_imu += 1; }
//!     if let Some(TofReading::Range { .. }) = tof.poll(t, &x) { n_tof += 1; }
//!     x = quad.step(&x, &u, 1e-3, Integrator::Rk4).unwrap();
//! }
//! assert_eq!((n_imu, n_tof), (1000, 40));
//! assert!((x.position.z() - 0.5).abs() < 1e-9);
//! ```
//!
//! What it cannot do: ground contact, rotor gyroscopic torques, ground effect, battery
//! dynamics, wind.
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod dynamics;
pub mod params;
pub mod planar;
pub mod quadrotor;
pub mod sensors;
pub mod tolerances;
pub mod vertical;

pub use dynamics::{simulate, step, step_raw, Dynamics, Integrator, OdeState, StepError, Tangent};
#[cfg(feature = "std")]
pub use params::LoadError;
pub use params::{ParamError, QuadrotorParams};
pub use planar::{Planar, PlanarState};
pub use quadrotor::{MotorInput, Quadrotor, QuadrotorDeriv, QuadrotorState, Wrench};
/// The physical description [`QuadrotorParams`] wraps (from the `vehicle` crate).
pub use vehicle::Airframe;
pub use vertical::{Vertical, VerticalState};
