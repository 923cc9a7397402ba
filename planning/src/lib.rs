//! Piecewise polynomials, differential flatness and the minimum-snap QP planner.
//!
//! * [`poly`] — one polynomial, ascending powers, value and derivatives by Horner;
//! * [`poly4d`] — [`Piece`] / [`Trajectory`]: the Crazyflie's `poly4d` x/y/z/yaw pieces
//!   (degree 7), fixed capacity, evaluation clamped at the ends, time scaling, offsets;
//! * [`minsnap`] — the minimum-snap QP: construction, direct KKT solve, embedded ADMM;
//! * `csv` (feature `std`) — the Crazyswarm/cflib CSV interchange format;
//! * [`flatness`] — flat output → rotation, ω, ω̇, thrust, torques, motor forces.
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

#[cfg(feature = "std")]
pub mod csv;
pub mod flatness;
pub mod minsnap;
pub mod poly;
pub mod poly4d;

#[cfg(test)]
#[path = "../tests/common/tolerances.rs"]
mod tolerances;

pub use flatness::{flat_state, FlatFlags, FlatState, Vehicle, VehicleError};
pub use poly::Polynomial;
pub use poly4d::{
    CfTrajectory, FlatOutput, Piece, Trajectory, TrajectoryError, CF_MAX_PIECES, POLY4D_COEFFS,
    POLY4D_PIECE_BYTES,
};
