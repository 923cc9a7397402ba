//! The crate's one tolerance table (used by its tests). Each entry says why it has its
//! value. Not part of the API.
/// Golden CSV replays: values are printed with 9 significant digits; rebuilt numbers may
/// differ in the last printed digit between compilers/targets (libm, FMA contraction).
pub const GOLDEN_RELATIVE: f64 = 1e-6;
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
/// Constraint satisfaction of a direct (KKT) solve in f64, in the row's units
/// (m, m/s, m/s²; snap rows carry 840/T⁴ factors): backward-stable LU on the
/// equilibrated KKT (κ ≈ 1e4 after scaling) leaves ≈ κ·ε ≈ 1e-12; bound 1e-8 (the same
/// bound as planning's minimum-snap tests).
pub const EQ_RESIDUAL_F64: f64 = 1e-8;
/// Simulated flow log with motion capture: a pose every this many 1 kHz ticks (100 Hz,
/// the rate motion-capture labs stream at).
pub const SIM_MOCAP_PERIOD_TICKS: u64 = 10;
/// ... the replay never fuses the poses, so its position error must exceed the mocap
/// floor by far: flow-only drift over a figure-8 is centimetres; 5 mm is 5× the
/// quantisation of real mocap logs.
pub const FLOW_VS_MOCAP_MIN_DRIFT_M: f64 = 5e-3;
/// ... and lie within this factor band of the in-flight filter's own error on the same
/// flight (f64 replay of the logged, int16-quantised flow vs f32 on-board filter of the
/// exact values: the same drift, not the same bits).
pub const FLOW_REPLAY_VS_INFLIGHT: (f64, f64) = (0.33, 3.0);
/// ... with the attitude (yaw unobserved without a heading source, tilt from the
/// accelerometer) within this many degrees RMS of the mocap attitude.
pub const FLOW_REPLAY_ATTITUDE_DEG: f64 = 5.0;
/// A log whose flow axes are swapped must drift at least this many times more.
pub const FLOW_WRONG_AXES_FACTOR: f64 = 2.0;
/// The built-in figure-8 flown by the firmware's C ABI (MEKF on flow + ToF, seed 1),
/// tracking RMS (m). The host flight code's flight of the same mission tracks to
/// 78.9 mm, almost all of it the flow-only filter's drift; the ABI's flight measured
/// 71.5 mm. 0.10 m: the host's figure plus a quarter, so a broken queue, unit or rate
/// (metres off within a second) fails while the two filters' drift may differ.
pub const ABI_FLIGHT_TRACKING_M: f64 = 0.10;
/// The simulated figure-8 the on-target replay's inputs are recorded from
/// (`recording::figure8`): rfr's Lee controller (tuned gains) on the true state of
/// `sim`'s Crazyflie, 0.4 m × 0.2 m figure-8 in 4 s. After the first second (the start
/// from hover with the reference already moving at 0.63 m/s) the closed-loop tests
/// track such references within a few cm; 5 cm says the recording is a flight along the
/// figure-8, not a crash (measured: 1.8 cm, printed by the test).
pub const RECORDED_FIGURE8_TRACKING_M: f64 = 0.05;
/// SIL flight vs the on-target benchmark's tick (`firmware/rfr/tick_1khz`): the mean
/// and the heaviest tick's instructions agree within this factor. The benchmark replays
/// recorded figure-8 inputs that include motion-capture positions (its heaviest tick,
/// 10,247, fuses one); the SIL flight fuses flow and ToF only, from the closed loop.
/// Measured (the 10 s `rfr fly --sil`): mean 2,448 vs 2,603 (0.94×), heaviest 6,042 vs
/// 10,247 (0.59×). A tick no longer counted, or counting the host link's frame
/// handling, is off by far more.
pub const SIL_VS_BENCH_TICK: f64 = 2.0;

/// Tolerances of the run-time planner (`plan`), each with its reason.
pub mod plan {
    /// Requirement: host-planned cost = Clarabel's optimum (1e-12 tolerances), relative.
    /// The host answer is a polished KKT point, so it is met by orders of magnitude
    /// whenever polishing finds Clarabel's active set.
    pub const COST_VS_CLARABEL: f64 = 1e-6;
    /// Largest constraint violation of a polished answer, in the rows' units (m, m/s,
    /// m/s², snap-continuity rows carry 840/T⁴ factors): a dense LU on the scaled KKT
    /// leaves ≈ κ·ε ≈ 1e-10; bound 1e-7, the polish acceptance threshold.
    pub const VIOLATION: f64 = 1e-7;
    /// The planned trajectory (poly4d pieces) against the mission file's own numbers
    /// (waypoints, boxes, bounds at their samples), in m, m/s, m/s²: the solver's
    /// [`VIOLATION`] bound; the conversion to poly4d and its evaluation add ≈ 1e-13.
    pub const FILE_CONSTRAINT: f64 = VIOLATION;
    /// The tilt kept at a gate posed as a thrust direction (deg), and the thrust's
    /// component off the gate's tilt plane (fraction of ‖thrust‖): two equality rows met
    /// to [`VIOLATION`] in m/s² on a ≈ 10 m/s² thrust, i.e. ≈ 1e-8 rad; bound 1e-6.
    pub const GATE_TILT: f64 = 1e-6;
}
/// On-board re-planning: how close the vehicle passes a gate's centre (m) — the static
/// plan's flight and the re-planned flight through the moved gate alike (lab set-up,
/// motion-capture positions fused). The goal set for the planner in the loop.
pub const GATE_PASSAGE_M: f64 = 0.02;
/// On-board re-planning: angle of the velocity to the gate's normal at the passage (deg).
pub const GATE_PASSAGE_DEG: f64 = 3.0;
