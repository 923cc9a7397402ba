//! Every numeric tolerance of the `planning` tests, with its reason. Shared by the unit
//! tests (included by `src/lib.rs` under `cfg(test)`) and the integration tests.
#![allow(dead_code)]

/// f64 polynomial evaluation vs. a closed-form sum, relative to (1 + |value|): degree 7,
/// coefficients O(1), |t| < 2 — Horner's forward error is a few ulp × Σ|cᵢ tⁱ| ≈ 1e-14.
pub const POLY_EVAL_REL_F64: f64 = 1e-12;

/// f64 identities after time scaling / translation of a trajectory (s = 0.6, snap carries
/// s⁻⁴ ≈ 7.7 and factorials up to 7!/3! = 840 on the coefficients): ≈1e-13 observed level.
pub const TRAJ_IDENTITY_F64: f64 = 1e-10;

/// f32 vs. f64 position of a trajectory with O(1) coefficients, t ≤ 1 s: ≈8 terms of
/// ε_f32 = 1.2e-7 each.
pub const TRAJ_POS_F32: f64 = 1e-6;

/// f32 vs. f64 snap: the snap coefficients carry factors up to 7·6·5·4 = 840, so the
/// absolute error is ≈ 840 × 8 × ε_f32 ≈ 1e-4 worst case.
pub const TRAJ_SNAP_F32: f64 = 1e-3;

/// Position jump between consecutive pieces of a CSV trajectory: every coefficient is
/// printed with six decimals (error ≤ 5e-7), so p(T) with T ≤ 1.06 s carries up to
/// Σᵢ 5e-7·Tⁱ ≈ 6e-6 m.
pub const CSV_CONTINUITY_POS: f64 = 1e-5;

/// Velocity jump between consecutive CSV pieces: Σᵢ i·5e-7·Tⁱ⁻¹ ≈ 3e-5 m/s.
pub const CSV_CONTINUITY_VEL: f64 = 1e-4;

/// f32 vs. f64 figure-8 position over 7 s: f32 rounding of the coefficients (|c| ≤ 1.4,
/// half-ulp 6e-8) plus 8 rounded Horner steps, absolute position |p| ≤ 1 m: ≈1e-6 m.
pub const FIG8_POS_F32: f64 = 2e-6;

/// ω from the flatness map vs. vee(Rᵀ Ṙ) with Ṙ by central differences (h = 1e-5 s) of
/// the map's own R, relative to (1 + |ω|): truncation h²/6·|R⃛| ≈ 1e-10·(≤100) plus
/// rounding ε/h ≈ 2e-11; observed ≤ 1.0e-9 on the aggressive test pieces (|ω| ≤ 2.9 rad/s).
pub const FD_OMEGA_REL: f64 = 1e-7;

/// ω̇ from the map vs. central differences of the map's ω (h = 1e-5 s), relative to
/// (1 + |ω̇|): same budget as ω, one derivative higher; observed ≤ 3.3e-9 (|ω̇| ≤ 10.5).
pub const FD_OMEGA_DOT_REL: f64 = 1e-7;

/// Algebraic identities of the flatness output in f64 (RᵀR = I, Σf = T, mixer inverse,
/// R e₃ ∥ a + g e₃): a few rounding steps on O(10) quantities.
pub const FLAT_IDENTITY_F64: f64 = 1e-12;

/// `planning::flat_state` against the Lee-construction map of the `vehicle` crate (the
/// flight controller's): the same construction, ω̇ written differently (planning forms
/// `ω_yω_z − y_b·z̈_b`, vehicle differentiates `−y_b·ż_b`), f64, relative to
/// (1 + |value|): rounding of ≈200 flops on O(10) quantities.
pub const FLAT_VS_VEHICLE_F64: f64 = 1e-9;

/// The library's flatness maps (`planning::flat_state`, `vehicle::flat_attitude`) and the
/// torque against the test's textbook oracle (projection-matrix derivatives, skew parts
/// of `RᵀṘ` and `RᵀR̈`), f64, relative to (1 + |value|): the same quantities through a
/// different ≈300-flop sequence on O(10) values. Observed ≤ 8.8e-16 on the test pieces
/// (the controller's ω̇); bound ≈1000× that.
pub const FLAT_VS_ORACLE_F64: f64 = 1e-12;

/// f32 vs. f64 flatness on the same trajectory (f32-rounded coefficients), relative to
/// (1 + |value|): the map divides by ‖a + g e₃‖ ≈ g and by ‖z_b × x_c‖, ≈50 flops deep,
/// ω̇ through two such divisions of snap-level terms. Observed on the aggressive test
/// pieces: R 1.2e-7, ω 2.6e-7, ω̇ 1.9e-6, motor forces 2.7e-8; bound 10× the worst.
pub const FLAT_F32_REL: f64 = 2e-5;

/// Simulator derivative under the nominal motor forces vs. the flatness reference (f64),
/// relative to (1 + |value|): v̇ vs. a, ω̇ vs. the map's ω̇, q̇ = ½ q ⊗ ω vs. the
/// reference. The forces go through rpm = √(f/kf) and back (two roundings) and the
/// inverse inertia; ≈ 10 ε on O(10) quantities.
pub const SIM_DERIV_REL_F64: f64 = 1e-11;

/// q̇ of the simulator vs. central differences (h = 1e-5 s) of the reference attitude:
/// truncation h²/6·|q⃛| with |ω| ≤ 3, |ω̇| ≤ 11 ⇒ ≲ 1e-9.
pub const SIM_QDOT_FD: f64 = 1e-8;

/// Open-loop figure-8 (f64, RK4 with stage-time inputs, 1 kHz) before the first piece
/// boundary, where the reference is one smooth polynomial: errors are RK4 truncation
/// (∝ dt⁴) and rounding. Observed at ×1.0: pos 4.7e-13 m, vel 6.2e-13 m/s, rot 3.0e-13
/// rad, ω 3.4e-13 rad/s; at ×0.6 (forces up to 0.117 N): 4.9e-12, 2.0e-11, 1.8e-11,
/// 1.0e-10. One bound for both, ~10× above the ×0.6 values.
pub const OPENLOOP_SMOOTH_POS: f64 = 1e-10;
/// See [`OPENLOOP_SMOOTH_POS`] (velocity, m/s).
pub const OPENLOOP_SMOOTH_VEL: f64 = 3e-10;
/// See [`OPENLOOP_SMOOTH_POS`] (rotation angle, rad).
pub const OPENLOOP_SMOOTH_ROT: f64 = 3e-10;
/// See [`OPENLOOP_SMOOTH_POS`] (body rate, rad/s).
pub const OPENLOOP_SMOOTH_OMEGA: f64 = 1e-9;

/// RK4 is 4th order: halving dt divides the smooth-phase position error by 2⁴ = 16
/// (observed 16.0 at both time scales). Accept [8, 32]: a model mismatch (wrong mixer,
/// wrong torque) would give a ratio ≈ 1, a lower-order input hold ≈ 2–4.
pub const RK4_RATIO_RANGE: (f64, f64) = (8.0, 32.0);

/// Full-trajectory open-loop drift vs. the drift the reference's own jumps at piece
/// boundaries explain (`openloop::drift_bound`, linearised): observed ratio 0.69–1.01.
/// Allowed: ≤ 2× the bound (products of errors, the 3-axis coupling the linear
/// bound ignores) plus the smooth-phase floor; and ≥ 0.25× at the end, so the bound is
/// an explanation and not just a loose envelope.
pub const DRIFT_BOUND_FACTOR: f64 = 2.0;
/// See [`DRIFT_BOUND_FACTOR`].
pub const DRIFT_EXPLAINED_MIN: f64 = 0.25;

/// f32 open loop before the first boundary (1 kHz): f32 rounding of the state
/// (ε·|p| ≈ 1e-7 per step, random-walk over 1000 steps) — observed pos 7.6e-7 m.
pub const OPENLOOP_SMOOTH_POS_F32: f64 = 1e-5;

/// Tolerances of the minimum-snap tests, each with its reason.
pub mod minsnap {
    /// Rust KKT (LU, f64) vs the generator's exact rational solve (rounded once): the LU is
    /// backward stable on an equilibrated system of condition ≈1e8 (Bernstein basis, T⁻⁴
    /// snap rows): 1e-16 × 1e8 ≈ 1e-8 relative to the largest coefficient.
    pub const KKT_VS_EXACT: f64 = 1e-7;
    /// Requirement: Rust f64 ADMM = Python OSQP on the same data.
    pub const ADMM_VS_OSQP: f64 = 1e-6;
    /// Requirement: optimal cost = Clarabel's, relative.
    pub const COST_VS_CLARABEL: f64 = 1e-4;
    /// Requirement: f32 cost vs the f64 optimum, relative.
    pub const COST_F32: f64 = 1e-3;
    /// Requirement: f32 iterations on corridor problems.
    pub const MAX_ITER_F32: u32 = 200;
    /// Constraint satisfaction of a direct (KKT) solve in f64, in the row's units
    /// (m, m/s, m/s²; snap rows carry 840/T⁴ factors): backward-stable LU on the
    /// equilibrated KKT (κ ≈ 1e4 after scaling) leaves ≈ κ·ε ≈ 1e-12; bound 1e-8.
    pub const EQ_RESIDUAL_F64: f64 = 1e-8;
    /// f32 direct solve vs f64 (position, m): condition ≈1e8 of the unscaled KKT is
    /// reduced by equilibration to ≈1e4; 1e4 × 6e-8 ≈ 1e-3 m worst case (estimate).
    pub const KKT_F32_POS: f64 = 2e-3;
    /// Corridor violation of an ADMM solution (m): ε_abs + ε_rel·|bound| = 1e-5·(1 + 4 m)
    /// on the scaled residual, unscaling can amplify by E⁻¹ ≲ 10.
    pub const CORRIDOR_SLACK: f64 = 5e-4;
    /// Same in f32.
    pub const CORRIDOR_SLACK_F32: f64 = 2e-3;
    /// Time allocation vs its closed form (s): a handful of f64 operations on O(1)
    /// values, rounding ≈ 1e-15; 1e-12 leaves room and still catches any wrong share.
    pub const ALLOC: f64 = 1e-12;
    /// Refined durations vs the best point of a grid over the durations (relative cost):
    /// the gradient method stops when an Armijo step no longer decreases the cost, which
    /// near the (flat, quadratic) optimum leaves ≲ 1e-4 relative; 1e-3 still separates
    /// "converged" from the heuristic's ≥ 5 % excess.
    pub const REFINE_VS_GRID: f64 = 1e-3;
}
