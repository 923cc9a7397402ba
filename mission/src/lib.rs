//! The closed loop of rfr on the host, and the replays of real logs.
//!
//! * [`flight`] — one simulated mission at the Crazyflie's rates: the `sim` plant (f64,
//!   RK4, 1 kHz), its sensors and their rates, injected faults, the estimator of choice,
//!   the Lee controller and the mixer (f32, as on the STM32F405), the log of the flight;
//! * [`flight_code`] — the flight code behind one interface ([`flight_code::FlightCode`]:
//!   sensor readings in, motor command out), with the host build of the flight stack;
//! * [`firmware_abi`] — the same interface over the firmware's C ABI, run on the host;
//! * [`closed_loop`] — the loop of [`flight`] with perfect state and the controller in f32 or
//!   f64, step by step (the closed-loop tests and figures);
//! * [`scenario`], [`plan`] — the references a mission flies (built-in scenarios, poly4d
//!   CSV files, minimum-snap plans from TOML); [`feasibility`] — whether the Crazyflie
//!   can fly a plan (motors, rates, tilt) and the shortest timing it can;
//! * [`estimator_loop`] — the estimators on simulated sensors of an analytic truth (no
//!   plant, no controller), scored by RMS errors and NEES;
//! * [`sweep`] — Monte Carlo over seeds and perturbations;
//! * [`recording`] — the figure-8 whose simulated sensors the on-target replay feeds
//!   through the firmware (its own mode of the loop, kept for the committed recording);
//! * [`summary`] — the summary tables `rfr` prints;
//! * [`replay`] — Crazyflie uSD logs replayed through every estimator.
//!
//! `std` only: the flight code it drives (`control`, `estimators`, `planning`,
//! `firmware`) stays `no_std`, and nothing here is flown.
#![deny(missing_docs)]
// `unsafe` only where the firmware's C ABI is called (`firmware_abi`).
#![deny(unsafe_code)]

pub mod closed_loop;
pub mod estimator_loop;
pub mod feasibility;
pub mod firmware_abi;
pub mod flight;
pub mod flight_code;
pub mod plan;
pub mod recording;
pub mod replan;
pub mod replay;
pub mod scenario;
pub mod sil;
pub mod summary;
pub mod sweep;
#[doc(hidden)]
pub mod tolerances;
