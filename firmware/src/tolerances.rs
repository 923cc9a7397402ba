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
