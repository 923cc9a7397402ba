//! Every threshold and data-handling constant of the crate, with its reason.

/// A sample is airborne when every motor turns faster than this \[rpm\] (idle is ≈ 0 on
/// the ground; hover ≈ 19,000–21,000 rpm in the shared flights).
pub const AIRBORNE_MIN_RPM: f64 = 8000.0;
/// ... and the on-board height exceeds this \[m\]: below ≈ 3 rotor diameters ground
/// effect changes thrust (jana20 descends to 6 cm).
pub const AIRBORNE_MIN_Z: f64 = 0.15;
/// A channel reading exactly 0 in more than this fraction of airborne samples is broken
/// (jana20 rpm.m1: ≈ 2,400 of ≈ 7,800; healthy channels: none).
pub const BROKEN_RPM_FRACTION: f64 = 0.01;
/// Longest log step treated as regular \[s\]: the median is 1.97 ms, gaps are 12–80 ms;
/// windows containing a longer step are not used (ZOH across a gap is meaningless).
pub const MAX_STEP_S: f64 = 0.005;
/// Longest motion-capture gap interpolated across \[s\]: records come every ≈ 10–20 ms in
/// bursts; 40 ms still bounds the interpolation error by a few mm at 1 m/s.
pub const MOCAP_MAX_GAP_S: f64 = 0.04;
/// Half-width of the local quadratic fit for ω̇ \[samples\] (±20 ms: the gyro is noisy and
/// firmware-filtered; shorter windows amplify noise, longer ones smear manoeuvres).
pub const DIFF_HALF_WINDOW: usize = 10;
/// Longest prediction horizon \[steps\] (≈ 100 ms at the log's ≈ 507 Hz).
pub const K_MAX: usize = 50;
/// Candidate windows of the causal torque trim \[samples\] (≈ 50 ms to 1 s at ≈ 507 Hz);
/// the one used for a flight is chosen on the other flights
/// (`validate::select_trim_window`). Shorter than ≈ 50 ms averages the gyro-derivative
/// noise over too few samples; 1 s was the single fixed window before.
pub const TRIM_WINDOWS: [usize; 5] = [25, 50, 100, 200, 500];
/// Motors exchanged by the swap test (0-based: M2 back-right ↔ M3 back-left).
pub const SWAP: (usize, usize) = (1, 2);
/// Swap test: the k = 50 ω error with swapped motors must be at least this many times the
/// unswapped one for the identified model (validation goal) and below it for the naive model.
pub const SWAP_RATIO: f64 = 1.5;
/// Trim window of a one-log validation \[samples\]: with no other flights to choose it
/// on, the value leave-one-flight-out chooses for every one of the five shared flights.
pub const TRIM_WINDOW_ONE_LOG: usize = 50;
/// Candidate time constants of the PWM → rpm lag used to reconstruct a broken rpm
/// channel \[s\]: 0 (static map) to 150 ms in 10 ms steps; the healthy motors of the
/// shared flights fit best at 50–80 ms.
pub const MOTOR_LAG_GRID_S: [f64; 16] = [
    0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.10, 0.11, 0.12, 0.13, 0.14, 0.15,
];
/// Gyro calibration windows: consecutive motion-capture records this far apart \[s\]
/// (min, max). Long enough that the 1 mm / ≈ 0.1° mocap quantisation is small against the
/// rotation (≈ 20° at the continuously yawing flight's 110°/s), short enough that the
/// body rates' axis barely moves within a window (integrated rates ≈ rotation vector).
pub const GYRO_CAL_WINDOW_S: (f64, f64) = (0.15, 0.3);
/// The gyro z scale identified from motion capture must lie in this band: the shared
/// data's README measures jana01's integrated gyro z ≈ 1.2 % short of the mocap yaw, so a
/// scale ≥ 1.005 is a real, identified error, and beyond 1.04 something else (a wrong
/// unit, windows across gaps) would be at work.
pub const GYRO_Z_SCALE_BAND: (f64, f64) = (1.005, 1.04);
/// ... and it must cut the z window error by at least this factor (it is the dominant
/// z error on the yawing flight, not a fit of noise).
pub const GYRO_Z_RMS_GAIN: f64 = 0.85;
/// Horizons reported in the tables.
pub const REPORT_K: [usize; 8] = [1, 2, 3, 5, 10, 20, 30, 50];
/// Thrust-stand kf must lie in this band \[N/rpm²\] (CRAZYFLIE.md: ≈ 2.2e-10).
pub const KF_BAND: (f64, f64) = (2.0e-10, 2.4e-10);
/// Hover consistency: Σ kf_stand rpm² / (m g) within ±8 % of 1 on the flights with a
/// healthy rpm deck. The pure-quadratic stand kf comes out ≈ 5–6 % above the in-flight
/// value (the stand's thrust curve is not exactly quadratic; other propellers and
/// battery); ±8 % still catches a wrong mass, unit or rpm scaling (≥ 10 %).
pub const HOVER_RATIO_TOL: f64 = 0.08;
/// In-flight kf (`m a_z = kf Σrpm²`) within ±5 % of the data README's ≈ 2.2e-10 on the
/// flights with a healthy rpm deck.
pub const KF_FLIGHT: (f64, f64) = (2.2e-10, 0.05);
/// Thrust-stand fit must explain the thrust: R² above this. The quadratic-through-tare
/// model leaves ≈ 12 mN RMS of 490 mN (curvature of the real thrust curve), R² ≈ 0.993.
pub const STAND_R2_MIN: f64 = 0.99;
/// Reconstructed rpm channel (jana20 m1): the PWM → rpm map fitted on the healthy motors
/// must fit them to better than this RMS \[rpm\] (≈ 1.5 % of hover speed).
pub const RPM_MAP_RMS_MAX: f64 = 500.0;
/// Regenerated parameters must equal the committed file to this relative precision
/// (TOML prints f64 with round-trip precision; only platform libm differences remain).
pub const PARAMS_REL: f64 = 1e-9;
/// PWM-map thrust ratio (predicted / m a_z) may differ by at most this between jana00 and
/// jana10 for a map that models the battery voltage (the two fly ≈ 0.28 V apart, which
/// changes thrust at fixed PWM by ≈ 15 %); the PWM-only map must differ by more.
pub const PWM_MAP_SPREAD_MAX: f64 = 0.05;
/// The motor-voltage map must predict in-flight thrust within ±15 %: the stand's
/// propellers and battery differ from the flight vehicle's (measured bias ≈ +9 %).
pub const PWM_MAP_FLIGHT_TOL: f64 = 0.15;
/// Half-span of the mocap second difference that gives the specific force for the
/// accelerometer bias \[s\]: with 1 mm position quantisation, ± 50 ms keeps the per-sample noise
/// ≈ 0.5 m/s², which averages out over the ≈ 10⁴ samples of a flight, while manoeuvres
/// (≈ 1 s) are still resolved.
pub const ACC_BIAS_DIFF_S: f64 = 0.05;
/// The horizontal accelerometer bias identified from motion capture must lie in this band
/// \[m/s²\]: above 0.05 it is far beyond the statistical error of the mean (≈ 0.5 m/s²
/// per sample over ≈ 3·10⁴ samples: < 0.01), a real offset; the BMI088's zero-g offset is
/// ± 20 mg typical (0.2 m/s² per axis, 0.28 horizontally), so beyond 0.3 a unit or frame
/// error would be at work.
pub const ACC_BIAS_HORIZONTAL_BAND: (f64, f64) = (0.05, 0.3);
