//! The one tolerance table of the on-target cases: how far a target f32 result may be from
//! the host's f32 result, in units in the last place (ULP). Each entry says why.

/// An allowed target-vs-host distance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tolerance {
    /// Largest allowed distance per value, in ULP.
    pub max_ulp: u32,
    /// Why this bound is right.
    pub reason: &'static str,
}

/// Only IEEE-754 basic operations (+ − × ÷, sqrt, fused multiply-add) in the same order:
/// each is correctly rounded on both machines (x86-64 SSE; Cortex-M4F FPU with
/// `vsqrt.f32`/`vfma.f32`, round-to-nearest, no flush-to-zero on the values used), and
/// rustc never contracts or reorders float operations. Results must be bit-identical.
pub const BASIC_OPS: Tolerance = Tolerance {
    max_ulp: 0,
    reason: "IEEE basic ops, same order: bit-exact",
};

/// Code that also calls `libm` transcendental functions (sin, cos, atan2, asin). `libm`
/// is the same Rust source on both machines and is built from basic operations (its f32
/// kernels evaluate in f64, which is IEEE on both: SSE2 on the host, compiler-builtins'
/// soft-float on the M4F), so we expect identical bits too and demand them. If a future
/// `libm` used a host-only intrinsic, a bound of a few ULP per call would be the honest
/// relaxation — with the measured value recorded here.
pub const LIBM: Tolerance = Tolerance {
    max_ulp: 0,
    reason: "libm is the same software on both: bit-exact",
};

/// Unit roundoff of f32 (round to nearest): u = 2⁻²⁴.
pub const U32: f32 = 1.0 / 16_777_216.0;

/// Higham's γₖ = k u / (1 − k u) (Higham 2002, "Accuracy and Stability of Numerical
/// Algorithms", 2nd ed., §3.1, eq. 3.8): the bound on the relative error of a sum or
/// product chain of k rounded operations.
pub fn gamma(k: usize) -> f32 {
    let ku = k as f32 * U32;
    ku / (1.0 - ku)
}

/// Backward-error bound of a Cholesky solve, computed in f32 on the target:
/// `‖b − A x̂‖∞ ≤ γ(3N+1) ‖|L||Lᵀ||x̂|‖∞ + γ(N+1) ‖|A||x̂| + |b|‖∞`.
/// First term: Higham 2002, Theorem 10.4 (the computed x̂ solves (A + ΔA) x̂ = b with
/// |ΔA| ≤ γ(3N+1)|L||Lᵀ|); second term: the rounding of the residual's own evaluation
/// (§3.5, inner products).
pub fn cholesky_residual_bound(n: usize, llx: f32, ax_plus_b: f32) -> f32 {
    gamma(3 * n + 1) * llx + gamma(n + 1) * ax_plus_b
}

/// Bound on `‖A X − I‖∞` for the inverse of an SPD matrix by `X = L⁻ᵀ L⁻¹`:
/// `γ(3N+1) κ∞(A) + γ(N+1) ‖|A||X|‖∞`. Higham 2002 §14.3 shows the residual of the
/// computed inverse is of order c_N u κ(A); we take c_N = 3N+1, the constant of one
/// Cholesky solve per column (Theorem 10.4), and add the residual's own rounding. This is
/// a first-order bound, not a rigorous one — the golden check (bit-exact with the host)
/// is the strict test; this one catches gross errors on the target alone.
pub fn spd_inverse_residual_bound(n: usize, kappa_inf: f32, ax_abs: f32) -> f32 {
    gamma(3 * n + 1) * kappa_inf + gamma(n + 1) * ax_abs
}

/// Bound on the rotation-angle error after integrating a constant body rate exactly for
/// `steps` steps in f32: each step `q ⊗ exp(ω dt)` then normalise costs ≤ 4u per
/// component in the product (four-term inner products, γ₄), ≤ 3u in the normalisation and
/// ≤ 2 ULP from `sin`/`cos` in `exp`, i.e. ≲ 10u per component and an angle error of at
/// most twice that. Worst-case linear growth: `steps · 20u`.
pub fn quaternion_drift_bound(steps: usize) -> f32 {
    steps as f32 * 20.0 * U32
}

/// An allowed distance between rfr and the Crazyflie firmware's own C on the same inputs
/// (not a target-vs-host bound: two implementations of the same formulas).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeerTolerance {
    /// Largest relative thrust difference.
    pub thrust_rel: f32,
    /// Largest torque difference per component, relative to the C torque's largest one.
    pub torque_rel: f32,
    /// Why this bound is right.
    pub reason: &'static str,
}

/// rfr's firmware-compatible Lee step (firmware gains, run in f64 on the widened f32
/// inputs) against `controllerLee` in f32, one step from zeroed integrators. Same
/// formulas; the difference is the C's own f32 rounding: R from the unnormalised
/// quaternion, newlib's `sinf`/`cosf` for the yaw (≈1 ULP), e_R as a difference of
/// rotation-matrix entries (the inputs' errors are a few degrees, so ≈10 u of entry
/// rounding is ≈2e-6 relative in e_R), and a torque that sums terms of either sign. The
/// f32-vs-f32 comparison measured 5.6e-7 (torque) and 2.2e-7 (thrust); the limits are
/// ≈20× and ≈10× that, i.e. ≈170 u and ≈34 u. Twice or half Lee's e_R (the error this
/// check exists for) moves the torque by a k_R e_R term of ≳10 % of it.
pub const LEE_VS_FIRMWARE_C: PeerTolerance = PeerTolerance {
    thrust_rel: 2e-6,
    torque_rel: 1e-5,
    reason: "C's f32 rounding (unnormalised quaternion, newlib sinf/cosf) vs rfr in f64",
};
