//! The one tolerance table of the firmware crate's host tests; each entry says why.

/// A tolerance and its reason.
#[derive(Debug, Clone, Copy)]
pub struct Tolerance {
    /// The bound.
    pub value: f32,
    /// Why.
    pub reason: &'static str,
}

/// Unit conversions in f32: one or two rounded products (or a libm atan2/asin of a
/// correctly-rounded input) per value, relative error ≤ a few 2⁻²⁴; 1e-5 leaves room
/// for the Euler round trip (quaternion from Euler, then back).
pub const CONVERSION_REL: Tolerance = Tolerance {
    value: 1e-5,
    reason: "f32 conversion chains and Euler round trips: a few ULP",
};

/// The C ABI vs the library called directly with the same f32 inputs: the same
/// operations in the same order, so bit-exact.
pub const ABI_VS_LIBRARY: Tolerance = Tolerance {
    value: 0.0,
    reason: "same f32 code path behind the ABI: bit-exact",
};

/// The simulated figure-8 the on-target replay's inputs are recorded from
/// (`tests/record_figure8.rs`): rfr's Lee controller (tuned gains) on the true state of
/// `sim`'s Crazyflie, 0.4 m × 0.2 m figure-8 in 4 s. After the first second (the start
/// from hover with the reference already moving at 0.63 m/s) the closed-loop tests of
/// `control` track such references within a few cm; 5 cm says the recording is a flight
/// along the figure-8, not a crash (measured: 1.8 cm, printed by the test).
pub const RECORDED_FIGURE8_TRACKING_M: Tolerance = Tolerance {
    value: 0.05,
    reason: "recorded flight follows the figure-8 after its first second",
};
