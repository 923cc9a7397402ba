//! The course book's exercises (book/src/*-exercises.md).
//!
//! Each exercise is a function in [`answers`] that starts as a stub (`todo!()`); the
//! student fills it in and runs its check, e.g. `cargo test -p rfr-exercises --test
//! math`. The checks call [`solution`], which is [`answers`] by default and
//! [`reference`](mod@reference) — thin wrappers around rfr's own code — with the `reference` feature.
//! The checks compare with rfr's code and with properties that hold whatever the
//! implementation (unit norm, convergence order, zero error at the setpoint), within
//! [`tolerances`].
#![deny(missing_docs)]

pub mod answers;
pub mod reference;
pub mod tolerances;

/// What the checks test: the student's answers, or with the `reference` feature rfr's own
/// code.
#[cfg(not(feature = "reference"))]
pub use answers as solution;
/// What the checks test: the student's answers, or with the `reference` feature rfr's own
/// code.
#[cfg(feature = "reference")]
pub use reference as solution;

pub use answers::MahonyState;
