//! The exercises' tolerances, each with its reason.

/// Agreement with rfr's code in f64 (quaternion exp, attitude error, RK4, Mahony,
/// polynomial derivatives): a correct answer may order its operations differently, which
/// moves the result by a few ULP of values of order 1; 1e-12 leaves room for that and for
/// the Mahony reference's bias-as-gyro replay, and still rejects any wrong term.
pub const F64_AGREE: f64 = 1e-12;

/// Relative agreement of the derivatives of a degree-7 polynomial at |t| ≤ 2 with
/// coefficients of order 1: terms up to 7!/3!·2³ ≈ 7e3 cancel, so the absolute error of
/// a correct Horner or power-sum evaluation reaches ~1e-12; relative 1e-10 covers it.
pub const POLY_REL: f64 = 1e-10;

/// f32 agreement of the world acceleration (values of order 1 G): a different operation
/// order moves it by a few f32 ULP (1.2e-7 each).
pub const F32_AGREE: f32 = 1e-6;

/// The measured global order of RK4 on the harmonic oscillator between h = 0.1 and 0.05
/// must be within this of 4 (it is 4.0 ± 0.05 for the classical method; Euler gives 1,
/// a midpoint method 2).
pub const RK4_ORDER: f64 = 0.3;

/// Agreement after 100 RK4 steps of a damped pendulum: each step may differ by
/// [`F64_AGREE`] (operation order) and the differences add up over the run, at most
/// linearly for this stable system: 100 steps, 100 × [`F64_AGREE`].
pub const RK4_RUN_AGREE: f64 = 100.0 * F64_AGREE;

/// Agreement of a 2000-step Mahony run (attitude and bias integral) with the
/// estimators crate: per-step differences of [`F64_AGREE`] are damped by the filter's
/// feedback rather than summed, but the integral term keeps some of them; 1000 ×
/// [`F64_AGREE`] bounds the run while a wrong gain or sign is off by ≥ 1e-4 at once.
pub const MAHONY_RUN_AGREE: f64 = 1e3 * F64_AGREE;
