//! C ABI of the rfr stack for the Crazyflie firmware: the Lee controller (`control`)
//! and the MEKF (`estimators`) as an out-of-tree controller and estimator.
//!
//! * [`abi`] — `#[repr(C)]` mirrors of `control_t`, `setpoint_t`, `sensorData_t`,
//!   `state_t`, `measurement_t`, sizes and offsets asserted at compile time;
//! * [`convert`] — every unit and frame conversion between the firmware and rfr's SI;
//! * [`app`] — the state (statics), rates and bad-input policy;
//! * [`ffi`] — the `#[no_mangle] extern "C"` functions of `include/rfr.h`.
//!
//! Built as a `staticlib` for thumbv7em-none-eabihf (panic handler included, feature
//! `panic-handler`) and as an `rlib` for host tests and the QEMU runner. No heap; no
//! panicking path is reachable from the ABI (the panic handler only spins, and
//! `firmware/c-test/run.sh` checks that the linked archive does not reference it).
//! Cannot: run from more than one task (see [`app::StabilizerCell`]).
#![cfg_attr(not(test), no_std)]
#![deny(missing_docs)]
#![deny(unsafe_op_in_unsafe_fn)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

// Host builds of the staticlib need std's panic runtime; the crate itself uses only core.
#[cfg(all(not(test), not(target_os = "none")))]
extern crate std;

pub mod abi;
pub mod app;
pub mod convert;
pub mod ffi;
/// Software-in-the-loop frames between the host simulator and the STM32F405 image.
///
/// cbindgen:ignore
pub mod sil;
#[doc(hidden)]
pub mod tolerances;

/// Bare-metal panic handler of the staticlib. No ABI path is meant to panic (no unwrap,
/// no unchecked indexing); should one ever be reached, the stabilizer task stops here —
/// the motors keep their last command until the firmware notices the stalled task —
/// which is why the tests feed NaN, ∞, bursts and null pointers through the ABI.
#[cfg(all(
    target_os = "none",
    feature = "panic-handler",
    not(feature = "semihosting-panic")
))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {
        core::hint::spin_loop();
    }
}

// The QEMU runner's handler (prints the message, exits through semihosting).
#[cfg(all(target_os = "none", feature = "semihosting-panic"))]
use panic_semihosting as _;

#[cfg(test)]
mod tests;
