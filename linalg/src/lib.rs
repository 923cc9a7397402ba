//! `linalg`: the const-generic, `no_std`, allocation-free math of rfr.
//!
//! * [`Real`] — the scalar trait (f32, f64), `libm`-backed (f32 sine and cosine: [`trig`]), with FPU `vsqrt.f32` /
//!   `vfma.f32` on the Cortex-M4F;
//! * [`Matrix`] / [`Vector`] — fixed-size, row-major, `Copy`;
//! * [`Quaternion`] — Hamilton, `(w, x, y, z)`, body → world;
//! * [`so3`] — hat, vee, exp, log on rotation matrices;
//! * [`decomp`] — Cholesky, LDLᵀ, LU with partial pivoting, solve and inverse;
//! * [`dim`] — dimension arithmetic: stacking, block-diagonal, KKT, Kronecker and
//!   splits whose result size the compiler derives (`typenum` bridged to const generics).
//!
//! Nothing here allocates or panics on numeric input: degenerate cases (zero norm,
//! singular or indefinite matrices, non-finite values) return `None` or a documented
//! fallback.
#![no_std]
#![deny(missing_docs)]
#![deny(unsafe_code)] // one audited exception: the FPU leaf instructions in `real`

pub mod decomp;
pub mod dim;
mod matrix;
pub mod quaternion;
mod real;
pub mod so3;
#[doc(hidden)]
pub mod tolerances;
pub mod trig;

pub use matrix::*;
pub use quaternion::Quaternion;
pub use real::{sym_rank2_sub9_generic, Real};
