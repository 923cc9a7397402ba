//! Error type shared by the filters.

use core::fmt;

/// Why a filter refused an input. The filter state is unchanged when this is returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilterError {
    /// A measurement, rate or time step contained NaN or ±∞.
    NonFinite,
    /// The time step was zero, negative or too large.
    InvalidTimeStep,
    /// An initial quaternion was zero (or not finite): it has no attitude.
    InvalidQuaternion,
    /// A configuration value was out of its documented range.
    InvalidConfig,
}

impl fmt::Display for FilterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::NonFinite => "non-finite input",
            Self::InvalidTimeStep => "time step not in (0, 1] s",
            Self::InvalidQuaternion => "zero or non-finite quaternion",
            Self::InvalidConfig => "invalid filter configuration",
        })
    }
}

/// Checks a time step: finite and in (0, 1] s.
#[inline]
pub(crate) fn check_dt<T: linalg::Real>(dt: T) -> Result<(), FilterError> {
    // 0 < dt ≤ 1 already excludes NaN and ±∞ (an explicit finiteness test cost the
    // complementary filters a dozen integer instructions per call on the M4); as one
    // range test of the bits it is four instructions instead of seven.
    if dt.in_open_closed(T::ZERO, T::ONE) {
        Ok(())
    } else {
        Err(FilterError::InvalidTimeStep)
    }
}
