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

/// The on-board planner's constraints (gate positions and velocities; position … jerk
/// at a re-plan's switch) in f32: a dense LU of the equilibrated 64 × 64 KKT system.
/// Measured: gate positions within 2e-5 m, the switch state (jerk up to a few m/s³)
/// within 2e-4 but not 2e-5; 2e-4 bounds both.
#[cfg(feature = "replan")]
pub const PLANNER_GATE: Tolerance = Tolerance {
    value: 2e-4,
    reason: "f32 dense KKT solve of the gates mission: relative residuals of ~1e-5",
};
