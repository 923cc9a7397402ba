//! The controller and the estimator behind the C ABI: their state in statics, the
//! rate handling, the unit conversions (through [`crate::convert`]) and the bad-input
//! policy. [`crate::ffi`] only null-checks pointers and calls these functions; the QEMU
//! runner calls them directly (it forbids `unsafe`).
//!
//! * Controller: runs on ticks divisible by 2 of the 1 kHz stabilizer loop (500 Hz,
//!   `dt` = 2 ms) and writes the last command on every tick, in force/torque mode. A
//!   gap of more than [`GAP_TICKS`] since its last run (controller just selected, tick
//!   counter restarted) zeroes its integrators first.
//! * Estimator: each gyro + accelerometer pair pushed is one IMU sample of
//!   [`IMU_DT`]; the MEKF accumulates them and predicts at its configured rate (100 Hz);
//!   flow, ToF, position, full pose (position + attitude), yaw-error and absolute-height
//!   entries are fused when pushed. `estimator_step` runs the attitude reset of the
//!   tick's updates once (`Mekf::finalize`, the firmware's `kalmanCoreFinalize`) and
//!   writes `state_t`.
//! * Bad input: non-finite values are never fused and are counted ([`RfrLog`]); IMU
//!   entries beyond the BMI088's range are refused like non-finite ones, and setpoint
//!   angles beyond ±10⁶° are refused by the controller ([`convert::angle_rad`]); the
//!   controller holds its last valid command for 50 rejected steps, then commands zero
//!   thrust; a non-finite estimate is never written (the last valid one is, and the
//!   filter is re-initialised there). Nothing here can panic.
//!
//! Cannot: run from two tasks (see [`StabilizerCell`]), re-read estimator noise
//! parameters without a reset (`est_reset`), or use TDoA, UWB distance, sweep-angle or
//! barometer entries (ignored; counted in `est_ignored` and per type in `est_ign_*`).

use crate::abi::*;
use crate::convert;
use control::{
    AttitudeSetpoint, Command, Config, LeeController, LeeGains, Mixer, Params, RateSetpoint,
    Reference, Setpoint, VehicleState,
};
use core::cell::UnsafeCell;
use core::mem::MaybeUninit;
use core::ptr::{addr_of, addr_of_mut};
use core::sync::atomic::{AtomicBool, Ordering};
use estimators::mekf::UpdateOutcome;
use estimators::{Mekf, MekfConfig};
use linalg::{Quaternion, Vector3};

/// Controller period in stabilizer ticks (1 kHz / 500 Hz).
pub const CONTROL_DIVIDER: u32 = 2;
/// Controller time step (s).
pub const CONTROL_DT: f32 = 0.002;
/// IMU sample period (s): the BMI088 driver enqueues one gyro + one acc entry per tick.
pub const IMU_DT: f32 = 0.001;
/// More ticks than this between two controller runs resets its integrators (20 ms).
pub const GAP_TICKS: u32 = 20;

/// Interior mutability for the statics of this FFI layer.
///
/// `Sync` is claimed because **the stabilizer task is the only caller** of the C ABI
/// (the Crazyflie firmware calls the out-of-tree controller and estimator from that one
/// task, never from an interrupt) and no function here re-enters another while it holds
/// the cell. Host tests serialise themselves with a mutex.
pub struct StabilizerCell<T>(UnsafeCell<T>);

// SAFETY: see the type's docs — a single caller, no re-entrance.
unsafe impl<T> Sync for StabilizerCell<T> {}

impl<T> StabilizerCell<T> {
    /// Wraps a value.
    pub const fn new(v: T) -> Self {
        Self(UnsafeCell::new(v))
    }

    fn with<R>(&self, f: impl FnOnce(&mut T) -> R) -> R {
        // SAFETY: single caller, never nested for the same cell (see the type's docs),
        // so this is the only live reference.
        f(unsafe { &mut *self.0.get() })
    }
}

impl<T> core::fmt::Debug for StabilizerCell<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("StabilizerCell")
    }
}

mod controller;
mod estimator;
mod params_log;
/// cbindgen:ignore
#[cfg(feature = "replan")]
pub mod planner;

pub use controller::*;
pub use estimator::*;
pub use params_log::*;

/// Clears every static (controller, estimator, parameters, log): for tests.
pub fn reset_all() {
    CONTROLLER.with(|c| c.ready = false);
    ESTIMATOR.with(|e| *e = NO_ESTIMATOR);
    PARAMS_SET.store(false, Ordering::Relaxed);
    set_params(&RfrParams::default());
    // SAFETY: as in `params`.
    unsafe { addr_of_mut!(rfr_log).write_volatile(RfrLog::default()) }
    #[cfg(feature = "replan")]
    planner::planner_reset();
}
