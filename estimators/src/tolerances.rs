//! The crate's one tolerance table (used by unit and integration tests). Each entry says
//! why it has its value. Not part of the API.

/// Generated Jacobian vs central finite differences of the generated h (f64, step 1e-6):
/// truncation O(h²·h''') ≈ 1e-12 plus rounding ε/h ≈ 1e-10, on O(1) values.
pub const JACOBIAN_FD: f64 = 1e-7;
/// Generated F P Fᵀ + Q vs the dense product (f64): different summation order, entries
/// O(100) (P ≤ 100), 9-term sums: ≈ 100 · 9 · ε ≈ 2e-13 relative; absolute bound.
pub const COVARIANCE_PRODUCT: f64 = 1e-10;
/// F vs finite differences of the hand-written mean prediction (f64, step 1e-6): F takes
/// exp(−[ω dt]×) to third order, error |ω dt|⁴/24 ≤ 3e-7 for |ω dt| ≤ 0.05 (the test's
/// rates reach 3 rad/s at dt = 0.01 s); FD error ≈ 1e-10.
pub const TRANSITION_FD: f64 = 1e-6;
/// Sequential scalar updates vs the Cholesky vector update on independent measurements
/// (f64): identical in exact arithmetic; rounding over 3 updates on P entries ≤ 100.
pub const SEQUENTIAL_VS_VECTOR: f64 = 1e-9;
/// Scalar Joseph update (symmetric expansion) vs the dense
/// (I − k hᵀ) P (I − k hᵀ)ᵀ + r k kᵀ (f64): summation order only, entries O(0.1).
pub const JOSEPH_VS_DENSE: f64 = 1e-14;
/// Reset covariance correction vs the dense G P Gᵀ (f64): summation order only.
pub const RESET_PRODUCT: f64 = 1e-12;
/// f32 vs f64 MEKF over 60 s of simulated figure-8 laps (flow + ToF + 1 Hz yaw, 1 kHz
/// IMU): position difference. Measured 2.5e-5 m: f32 rounding of the position integral
/// (ε·|p| ≈ 1e-7 m per step, partly corrected by the measurements) and of the gains. 1 mm
/// leaves a 40× margin yet fails on a real f32 defect (cancellation in P, lost
/// symmetry), which shows up as centimetres.
pub const F32_F64_POSITION_M: f64 = 1e-3;
/// f32 vs f64 over the same run: attitude difference (rad). Measured 1.3e-6 rad (a few
/// f32 ε of the quaternion per re-normalisation); 1e-4 rad gives a 75× margin.
pub const F32_F64_ATTITUDE_RAD: f64 = 1e-4;
/// Golden CSV replays: values are printed with 9 significant digits; rebuilt numbers may
/// differ in the last printed digit between compilers/targets (libm, FMA contraction).
pub const GOLDEN_RELATIVE: f64 = 1e-6;
/// Simulated flight with IMU + flow + ToF only, mean position RMS over 20 seeds of one
/// 7.28 s figure-8 lap. NOT the 5 cm, which this sensor set cannot reach:
/// horizontal position is unobservable with flow, its error is the integral of the
/// velocity error, and the velocity error is set by the flow noise (0.2 px per 10 ms,
/// i.e. ≈0.4 m/s per sample at 1 m) while the filter learns the tilt from flow (tilt
/// error → velocity error through gravity). Measured (example `sim_error_budget`):
/// hover 8.3 cm, figure-8 7.4 cm; insensitive to the process noise (×0.25–×2: ±0.1 cm),
/// the covariance floor (cov_min 1e-12: same), the IMU bias walk (off: same) and the
/// initial error (none: 8.0/7.1 cm); it scales with the flow noise (0.1 px: 4.6/4.4 cm,
/// 0.05 px: 2.8 cm) and with the horizon (half lap 5.6/4.9 cm, two laps 12.6/11.9 cm).
/// Firmware default noise: 9.1/9.2 cm. 10 cm bounds all of these; the 5 cm goal is
/// asserted where position is observed (the motion-capture scenario).
pub const SIM_POSITION_FLOW_ONLY_M: f64 = 0.10;
/// Simulated flight (flow + ToF) with the firmware's default noise parameters: mean
/// velocity RMS over 20 seeds. Measured 7.6 cm/s (hover) and 7.5 cm/s (figure-8): the
/// firmware's gyro process noise (0.1 rad/s, 20× the simulated BMI088's) lets the 0.2 px
/// flow noise move the tilt estimate, and tilt error drives horizontal velocity error
/// through gravity. 10 cm/s bounds it; the matched filter meets the 5 cm/s.
pub const SIM_VELOCITY_FIRMWARE_NOISE_M_S: f64 = 0.10;
/// fr00 replay (IMU + flow + ToF, firmware defaults and ToF cone) vs the on-board
/// estimate, position RMS (m). Measured 0.069 m (the replay integrates flow with slightly
/// different gains and from a fresh covariance). The flow mapping mistakes give 1.14 m
/// (axes not swapped) and 1.55 m (sign flipped): 0.10 m separates them by > 10×.
pub const FR00_POSITION_M: f64 = 0.10;
/// fr00 vs on-board, world velocity RMS (m/s). Measured 0.121 m/s (the replay follows
/// the flow more closely); swap 1.40, sign 2.06 m/s.
pub const FR00_VELOCITY_M_S: f64 = 0.15;
/// fr00 vs on-board, attitude RMS (deg). Measured 0.74°; swap 6.3°, sign 9.6°.
pub const FR00_ATTITUDE_DEG: f64 = 1.0;
/// Flights (IMU + mocap positions): position vs each motion-capture pose before it is
/// fused, i.e. the prediction error over the ≈18 ms between poses. Measured 1.9–6.7 mm
/// (jana00 worst, the fastest flight).
pub const FLIGHT_VS_MOCAP_POSITION_M: f64 = 0.01;
/// Flights: attitude vs motion capture (deg). Measured 1.4–2.9°: yaw is observed only
/// through the accelerations, and jana00 starts with the mocap's own attitude noise. (The
/// on-board estimate itself differs from mocap by 4.1–8.0° RMS on these flights.)
pub const FLIGHT_VS_MOCAP_ATTITUDE_DEG: f64 = 4.0;
/// Flights, full pose fused (position + quaternion, the firmware's extpose defaults):
/// attitude vs motion capture at each pose before fusing it (deg). The goal a lab sets
/// for a motion-capture-aided filter: 1°, tighter than the position-only 4° above.
pub const POSE_REPLAY_ATTITUDE_DEG: f64 = 1.0;
/// Flights: position vs on-board (m). Measured 2.2–6.5 mm (both fuse the same mocap).
pub const FLIGHT_VS_ONBOARD_POSITION_M: f64 = 0.01;
/// Flights: velocity vs on-board (m/s). Measured 13–18 mm/s.
pub const FLIGHT_VS_ONBOARD_VELOCITY_M_S: f64 = 0.03;
/// Flights: attitude vs on-board (deg). Measured 2.2–7.5°, dominated by the on-board
/// estimate's own 4–8° disagreement with motion capture (see above); 10° catches a frame
/// or sign error (≥ 90° off) without asserting the on-board estimate is right.
pub const FLIGHT_VS_ONBOARD_ATTITUDE_DEG: f64 = 10.0;
/// A measurement with 2.5 mm std against a 1 m prior pulls the estimate to within
/// (σ_m²/σ_p²)·|innovation| ≈ 2e-5 m of it; 1 mm checks that it was fused.
pub const FUSED_PULL_M: f64 = 1e-3;
/// Re-normalised quaternion: unit norm to a few ε (f64).
pub const UNIT_NORM: f64 = 1e-15;
/// Yaw after 20 precise yaw updates from a 1 rad prior: within 0.01 rad of the
/// measurement (the first update is nonlinear; the rest converge quadratically).
pub const YAW_CONVERGED_RAD: f64 = 1e-2;
/// Attitude reversion: remaining fraction vs (1 − 0.001)^1000 — the blend of normalised
/// quaternions is first order in the angle, 0.5 rad gives ≈1 % deviation; 0.02.
pub const REVERSION_RATIO: f64 = 0.02;
/// Quantities that must not change (or must equal a closed form) up to rounding of a
/// few hundred f64 operations.
pub const ROUNDING_F64: f64 = 1e-9;
/// Complementary filters after 10–20 s with a constant gravity reference: converged to
/// 1e-3 rad (the error decays as exp(−k t) with k ≥ 0.5/s; exp(−10) ≈ 5e-5 of 0.3 rad).
pub const COMPLEMENTARY_CONVERGED_RAD: f64 = 1e-3;
/// Madgwick with β = 0 vs the exact exponential for 1 s at 0.6 rad/s with 1 ms Euler
/// steps: first-order integration error ≈ |ω|² dt · t / 2 ≈ 2e-4 rad.
pub const EULER_INTEGRATION_RAD: f64 = 1e-3;
/// Complementary filters against their former implementation (exponential-map
/// integration, normalised accelerometer): the replayed attitude may move by at most
/// 0.01° RMS further from the rounding-free (f64) former filter than the former f32
/// filter is (the accuracy kept when their instruction counts were cut; the former f32
/// filter is itself ≈0.01° RMS from its f64 twin on the real logs).
pub const COMPLEMENTARY_VS_FORMER_DEG: f64 = 0.01;
/// Converged hover at 1 m on exact ToF readings (2.5 mm std), then runs of gated
/// outliers: the height must not move. A fused outlier of 0.1–3 m would move it by at
/// least ≈ (P_zz/(P_zz + r))·0.1 m, i.e. centimetres with the converged P_zz ≈ r; drift
/// from the exact hover IMU is ≈ 0. 1 mm.
pub const TOF_OUTLIER_HOLD_M: f64 = 1e-3;
/// State supervisor: 2 s of all-zero IMU samples (free fall integrated) while hovering at
/// 1 m, then exact hover IMU with exact 100 Hz mocap (1 cm std) and ToF: position error
/// once re-converged, m. Measured 0 (f32) 0.44 s after the burst; without the supervisor
/// 0.19 m at the end (−19.4 m/s, height saw-tooth). 1 cm is the mocap std.
pub const SUPERVISOR_RECONVERGED_M: f32 = 0.01;
/// Same runs: velocity error once re-converged (with flow + ToF: velocity and height,
/// m/s and m). Measured 1e-5 (flow + ToF, 0.91 s after the burst); without the
/// supervisor 19.6 m/s. 5 cm/s is the velocity goal.
pub const SUPERVISOR_RECONVERGED_M_S: f32 = 0.05;
/// Same runs: time after the burst by which the error must have settled for good, s.
/// Measured 0.44 s (mocap) and 0.91 s (flow): 2 s is ≥ 2× margin, and a filter that
/// needs longer would have crashed a hovering Crazyflie (1 m above the floor).
pub const SUPERVISOR_RECONVERGE_S: f32 = 2.0;
/// Attitude kept across a reset: |q·q₀| within f32 rounding of 1 (plus the attitude
/// reversion's pull towards the same q₀, which does not move it).
pub const SUPERVISOR_ATTITUDE_KEPT: f32 = 1e-5;
