//! The crate's tolerance table (used by unit tests). Each entry says why it has its
//! value. Not part of the API.

/// `f32` sine/cosine ([`crate::trig`]) vs the f64 reference rounded to f32, in ULPs: the
/// f64 evaluation errs by < 1.1·10⁻¹¹ relative (Taylor truncation on |r| ≤ π/4 plus a
/// few f64 roundings), so the one f32 rounding is the correct one except within that
/// distance of a halfway point: at most 1 ULP apart. The f32 kernel of |x| ≤ π/4 rounds
/// a few times in f32 (the correction terms are below 0.2 of the result, the cosine's
/// leading term compensated), so it too stays within 1 ULP of the correctly rounded value.
pub const TRIG_ULPS: u32 = 1;
