//! The minimum-snap QP problems of planning's tests, for the benchmarks: the generated
//! files of `planning/tests/problems/` (`codegen/rfr_codegen/qp.py`, do not edit), each
//! the problem's builder and, for problems with inequalities, the solver data (scaled
//! reduced QP, KKT factors) in f64 with f32 twins derived at compile time.
#![no_std]
#![deny(missing_docs)]

/// Problem structure `course`: equality-only, the pre-factored KKT re-solve.
#[rustfmt::skip]
#[path = "../../../planning/tests/problems/qp_course.rs"]
pub mod qp_course;
/// Problem structure `slalom`: the corridor problem, solved by ADMM.
#[rustfmt::skip]
#[path = "../../../planning/tests/problems/qp_slalom.rs"]
pub mod qp_slalom;
