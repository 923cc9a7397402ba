//! The student's answers: one file per part of the book. Each function is a stub until
//! filled in; its check is named in the book's exercise page.

mod control;
mod deployment;
mod estimation;
mod math;
mod planning;
mod sim;

pub use control::attitude_error;
pub use deployment::acc_world_g;
pub use estimation::{mahony_step, MahonyState};
pub use math::quat_exp;
pub use planning::eval_derivatives;
pub use sim::rk4_step;
