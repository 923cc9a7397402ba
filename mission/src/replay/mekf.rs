//! Replays of Crazyflie uSD logs through the [`Mekf`].
//!
//! Two kinds of log are understood (see [`detect`]):
//!
//! * **flow + ToF** (`crazyflie/mekf/*`): the logged IMU (`estGyroscope`,
//!   `estAcceleration`), optical flow (`estFlow`) and ToF (`estTOF`) are fed in time
//!   order, and the estimate is compared with the on-board `stateEstimate.*` at each
//!   `fixedFrequency` row ([`replay_flow_tof`]);
//! * **IMU + motion capture** (`crazyflie/flights/*`): the `fixedFrequency` IMU and the
//!   motion-capture poses of `estPose`, fused as the lab sent them ([`MocapFusion`]:
//!   position and quaternion, the firmware's full pose, or position only;
//!   [`replay_mocap_with`]); compared with the pose (just before fusing it) and with the
//!   on-board estimate.
//!
//! Units are converted by [`estimators::units`] only. Samples the filter refuses (a time step
//! of zero or above 1 s, non-finite values) are skipped and counted, never fatal; a log
//! that lacks an event or a column is a [`ReplayError`]. What it cannot do: the on-board
//! estimator's exact sample timing (the replay sorts the logged timestamps, ties in log
//! order of kind) and the firmware's bias-free assumptions are reproduced only as far as
//! the logs record them.

use core::fmt;
use estimators::mekf::{tof_std, MekfStats};
use estimators::units::{
    acc_from_g, flow_from_deck, flow_std_from_deck, gyro_from_deg_s, quat_from_xyzw, range_from_mm,
    FLOW_RESOLUTION, GRAVITY,
};
use estimators::{FilterError, Mekf, MekfConfig};
use flightlog::{Event, Log, LogError};
use linalg::{Quaternion, Vector3};
use std::vec::Vec;

mod mocap;
pub use mocap::*;

/// One compared instant: the replayed estimate and the reference (on-board estimate or
/// motion capture). Position world (m), velocity world (m/s), attitude body → world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// Time since the first reference sample, s.
    pub t: f64,
    /// Replayed position.
    pub p: Vector3<f64>,
    /// Replayed world velocity.
    pub v: Vector3<f64>,
    /// Replayed attitude.
    pub q: Quaternion<f64>,
    /// Reference position.
    pub ref_p: Vector3<f64>,
    /// Reference world velocity (for motion-capture rows: the on-board estimate's, the
    /// mocap has none).
    pub ref_v: Vector3<f64>,
    /// Reference attitude.
    pub ref_q: Quaternion<f64>,
}

/// RMS differences over a set of [`Row`]s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rms {
    /// Position, m (norm of the 3-D difference).
    pub position_m: f64,
    /// World velocity, m/s.
    pub velocity_m_s: f64,
    /// Attitude, degrees (angle of the relative rotation).
    pub attitude_deg: f64,
}

/// RMS differences of position, world velocity and attitude; `None` without rows.
pub fn rms(rows: &[Row]) -> Option<Rms> {
    if rows.is_empty() {
        return None;
    }
    let n = rows.len() as f64;
    let mean = |f: &dyn Fn(&Row) -> f64| rows.iter().map(f).sum::<f64>() / n;
    Some(Rms {
        position_m: mean(&|r| (r.p - r.ref_p).norm_squared()).sqrt(),
        velocity_m_s: mean(&|r| (r.v - r.ref_v).norm_squared()).sqrt(),
        attitude_deg: mean(&|r| (r.q.conjugate() * r.ref_q).log().norm_squared())
            .sqrt()
            .to_degrees(),
    })
}

/// RMS angle between the body z axes of estimate and reference over `rows`, degrees:
/// the tilt (roll/pitch) part of the attitude error, which an IMU observes; yaw is left
/// out. 0 without rows.
pub fn tilt_rms_deg(rows: &[Row]) -> f64 {
    let ez = Vector3::new(0.0, 0.0, 1.0);
    let sq: f64 = rows
        .iter()
        .map(|x| {
            let c = x.q.rotate(&ez).dot(&x.ref_q.rotate(&ez)).clamp(-1.0, 1.0);
            c.acos().powi(2)
        })
        .sum();
    (sq / rows.len().max(1) as f64).sqrt().to_degrees()
}

/// The result of a replay.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Replay {
    /// The estimate against the on-board estimate, at each `fixedFrequency` row.
    pub vs_onboard: Vec<Row>,
    /// The estimate against each motion-capture pose, before that pose is fused (empty
    /// for flow + ToF replays).
    pub vs_mocap: Vec<Row>,
    /// The on-board estimate (last row at or before the pose) against each pose, the
    /// same instants as [`Self::vs_mocap`]: the on-board filter's own error, for
    /// comparison (empty for flow + ToF replays).
    pub onboard_vs_mocap: Vec<Row>,
    /// The filter's counters at the end.
    pub stats: MekfStats,
    /// IMU samples and measurements the filter refused (bad time step, non-finite).
    pub skipped: u32,
    /// The accelerometer bias the replay subtracted \[m/s²\] (given, or estimated at
    /// the start of the flight), `None` when it used the thrust only.
    pub acc_bias: Option<[f64; 3]>,
    /// The gyro bias the replay subtracted \[rad/s\] (given, or estimated at the start).
    pub gyro_bias: [f64; 3],
    /// Start of the comparison with motion capture \[s\] after the first pose: the end
    /// of the start calibration window ([`MocapSettings::start_calibration_s`]), else 0.
    pub judged_from_s: f64,
}

/// Why a log cannot be replayed.
#[derive(Debug)]
#[non_exhaustive]
pub enum ReplayError {
    /// Reading the log, or a missing event/column.
    Log(LogError),
    /// The initial state taken from the log was refused by the filter.
    Filter(FilterError),
    /// The log's content does not fit the replay (says what).
    Inconsistent(&'static str),
}

impl fmt::Display for ReplayError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Log(e) => write!(f, "{e}"),
            Self::Filter(e) => write!(f, "initial state from the log: {e}"),
            Self::Inconsistent(what) => write!(f, "log not replayable: {what}"),
        }
    }
}

impl std::error::Error for ReplayError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Log(e) => Some(e),
            _ => None,
        }
    }
}

impl From<LogError> for ReplayError {
    fn from(e: LogError) -> Self {
        Self::Log(e)
    }
}

impl From<FilterError> for ReplayError {
    fn from(e: FilterError) -> Self {
        Self::Filter(e)
    }
}

/// Which replay a log supports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReplayKind {
    /// IMU, flow and ToF events: [`replay_flow_tof`].
    FlowTof,
    /// `fixedFrequency` IMU and `estPose` motion capture: [`replay_mocap`].
    Mocap,
    /// IMU, flow and ToF events and motion-capture poses but no `fixedFrequency` (no
    /// on-board estimate): [`replay_flow_tof_vs_mocap`], the flow-only filter's drift
    /// against motion capture.
    FlowTofMocap,
}

/// The replay the log's events allow (flow + ToF preferred), `None` if neither.
pub fn detect(log: &Log) -> Option<ReplayKind> {
    let has = |n: &str| log.event(n).is_some();
    if [
        "estGyroscope",
        "estAcceleration",
        "estFlow",
        "estTOF",
        "fixedFrequency",
    ]
    .iter()
    .all(|n| has(n))
    {
        Some(ReplayKind::FlowTof)
    } else if has("fixedFrequency") && has("estPose") {
        Some(ReplayKind::Mocap)
    } else if [
        "estGyroscope",
        "estAcceleration",
        "estFlow",
        "estTOF",
        "estPose",
    ]
    .iter()
    .all(|n| has(n))
    {
        Some(ReplayKind::FlowTofMocap)
    } else {
        None
    }
}

/// How the deck's raw flow `(deltaX, deltaY)` is mapped to body pixels: the correct
/// mapping ([`flow_from_deck`]) and two deliberate mistakes, for tests that show a
/// wrong mapping is detected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FlowMapping {
    /// [`flow_from_deck`].
    Correct,
    /// Sign-corrected but x and y not swapped (a wrong deck mounting).
    AxesNotSwapped,
    /// Swapped but with both signs flipped.
    SignFlipped,
}

fn map_flow(m: FlowMapping, dx: f64, dy: f64) -> (f64, f64) {
    let (x, y) = flow_from_deck(dx, dy);
    match m {
        FlowMapping::Correct => (x, y),
        FlowMapping::AxesNotSwapped => (-dx * FLOW_RESOLUTION, -dy * FLOW_RESOLUTION),
        FlowMapping::SignFlipped => (-x, -y),
    }
}

/// The firmware defaults with the firmware's ToF cone model (7.5° half field of view),
/// so that a flow + ToF replay compares like with like.
pub fn flow_tof_config() -> MekfConfig<f64> {
    MekfConfig {
        tof_cone_half_angle: 7.5f64.to_radians(),
        ..MekfConfig::default()
    }
}

/// The flow deck's `motion.std` when a log does not carry it: the firmware's default
/// `flowStdFixed` (`flowdeck_v1v2.c`), raw counts.
pub const FLOW_STD_DEFAULT_DECK: f64 = 2.0;

struct Onboard<'a> {
    cols: [&'a [f64]; 10],
}

impl<'a> Onboard<'a> {
    fn new(e: &'a Event) -> Result<Self, LogError> {
        let n = ["x", "y", "z", "vx", "vy", "vz", "qx", "qy", "qz", "qw"];
        let mut cols: [&[f64]; 10] = [&[]; 10];
        for (c, name) in cols.iter_mut().zip(n) {
            *c = e.get(&std::format!("stateEstimate.{name}"))?;
        }
        Ok(Self { cols })
    }
    fn at(&self, i: usize) -> (Vector3<f64>, Vector3<f64>, Quaternion<f64>) {
        let c = |k: usize| self.cols[k][i];
        (
            Vector3::new(c(0), c(1), c(2)),
            Vector3::new(c(3), c(4), c(5)),
            quat_from_xyzw([c(6), c(7), c(8), c(9)]),
        )
    }
}

fn cols3<'a>(e: &'a Event, names: [&str; 3]) -> Result<[&'a [f64]; 3], LogError> {
    Ok([e.get(names[0])?, e.get(names[1])?, e.get(names[2])?])
}

/// The estimate at `t` against the reference `r`, after the pending attitude reset.
fn row(f: &mut Mekf<f64>, t: f64, r: (Vector3<f64>, Vector3<f64>, Quaternion<f64>)) -> Row {
    f.finalize();
    Row {
        t,
        p: f.position(),
        v: f.velocity_world(),
        q: f.attitude(),
        ref_p: r.0,
        ref_v: r.1,
        ref_q: r.2,
    }
}

fn micros(t: u64, t0: u64) -> f64 {
    t.saturating_sub(t0) as f64 * 1e-6
}

/// Feeds IMU row `i` (gyro `g`, accelerometer `a` columns, log units) logged at `t`,
/// integrated over the time since the previous one (the first only sets the clock); a
/// sample the filter refuses is counted in `out.skipped`.
fn feed_imu(
    f: &mut Mekf<f64>,
    out: &mut Replay,
    last_imu: &mut Option<u64>,
    t: u64,
    gai: (&[&[f64]; 3], &[&[f64]; 3], usize),
) {
    feed_imu_scaled(f, out, last_imu, t, gai, ([1.0; 3], [0.0; 3], None));
}

/// [`feed_imu`] with the gyro multiplied by `scale` per axis less `gyro_bias` \[rad/s\]
/// (×1 and 0 leave it bit-equal) and `bias` \[m/s²\] subtracted from the accelerometer
/// (`None` leaves it untouched).
fn feed_imu_scaled(
    f: &mut Mekf<f64>,
    out: &mut Replay,
    last_imu: &mut Option<u64>,
    t: u64,
    (g, a, i): (&[&[f64]; 3], &[&[f64]; 3], usize),
    (scale, gyro_bias, bias): ([f64; 3], [f64; 3], Option<Vector3<f64>>),
) {
    // One attitude reset for the updates since the last IMU sample, as the firmware's
    // estimator loop (one iteration per IMU sample) finalizes once after its updates.
    f.finalize();
    if let Some(tp) = *last_imu {
        let w = gyro_from_deg_s([g[0][i] * scale[0], g[1][i] * scale[1], g[2][i] * scale[2]])
            - Vector3::new(gyro_bias[0], gyro_bias[1], gyro_bias[2]);
        let mut s = acc_from_g([a[0][i], a[1][i], a[2][i]]);
        if let Some(b) = bias {
            s -= b;
        }
        if f.add_imu(&w, &s, micros(t, tp)).is_err() {
            out.skipped = out.skipped.saturating_add(1);
        }
    }
    *last_imu = Some(t);
}

/// Flow + ToF replay: the logged IMU, flow and ToF in time order through an MEKF with
/// `config`, started from the first on-board estimate (position, velocity, attitude);
/// compared with the on-board estimate at each `fixedFrequency` row
/// ([`Replay::vs_onboard`]). ToF std from [`tof_std`], flow std from the log.
///
/// # Errors
/// A missing event or column, gyro and accelerometer counts that differ, no
/// `fixedFrequency` row, or a first on-board state the filter refuses.
pub fn replay_flow_tof(
    log: &Log,
    config: &MekfConfig<f64>,
    mapping: FlowMapping,
) -> Result<Replay, ReplayError> {
    let ev = FlowTof::new(log)?;
    let st = log.get_event("fixedFrequency")?;
    let onboard = Onboard::new(st)?;
    let Some(&t0) = st.timestamps.first() else {
        return Err(ReplayError::Inconsistent("no fixedFrequency rows"));
    };
    let (p0, v0, q0) = onboard.at(0);
    let mut f = Mekf::new(*config, p0, q0)?;
    f.set_velocity_body(&q0.inverse_rotate(&v0))?;
    let mut out = Replay {
        vs_onboard: Vec::with_capacity(st.len()),
        ..Replay::default()
    };
    let mut clocks = (None::<u64>, None::<u64>);
    for (t, kind, i) in ev.items(&st.timestamps) {
        if !ev.feed(&mut f, &mut out, &mut clocks, mapping, (t, kind, i)) {
            out.vs_onboard
                .push(row(&mut f, micros(t, t0), onboard.at(i)));
        }
    }
    out.stats = *f.stats();
    Ok(out)
}

/// The flow deck's events of a log: IMU, flow, ToF (log units; converted at the feed).
struct FlowTof<'a> {
    g: [&'a [f64]; 3],
    a: [&'a [f64]; 3],
    imu_t: &'a [u64],
    flow_t: &'a [u64],
    tof_t: &'a [u64],
    fdx: &'a [f64],
    fdy: &'a [f64],
    /// `motion.std` where logged (else [`FLOW_STD_DEFAULT_DECK`]).
    fstd: Option<&'a [f64]>,
    zr: &'a [f64],
}

impl<'a> FlowTof<'a> {
    fn new(log: &'a Log) -> Result<Self, ReplayError> {
        let gy = log.get_event("estGyroscope")?;
        let ac = log.get_event("estAcceleration")?;
        let fl = log.get_event("estFlow")?;
        let tf = log.get_event("estTOF")?;
        if gy.len() != ac.len() {
            return Err(ReplayError::Inconsistent(
                "estGyroscope and estAcceleration have different sample counts",
            ));
        }
        Ok(Self {
            g: cols3(gy, ["gyro.x", "gyro.y", "gyro.z"])?,
            a: cols3(ac, ["acc.x", "acc.y", "acc.z"])?,
            imu_t: &gy.timestamps,
            flow_t: &fl.timestamps,
            tof_t: &tf.timestamps,
            fdx: fl.get("motion.deltaX")?,
            fdy: fl.get("motion.deltaY")?,
            fstd: fl.get("motion.std").ok(),
            zr: tf.get("range.zrange")?,
        })
    }

    /// Every sample in time order: kinds 0 IMU pair (gyro time), 1 flow, 2 ToF, 3 the
    /// reference rows at `reference` (compared, not fed).
    fn items(&self, reference: &[u64]) -> Vec<(u64, u8, usize)> {
        let mut items: Vec<(u64, u8, usize)> = Vec::with_capacity(
            self.imu_t.len() + self.flow_t.len() + self.tof_t.len() + reference.len(),
        );
        for (k, ts) in [self.imu_t, self.flow_t, self.tof_t, reference]
            .iter()
            .enumerate()
        {
            items.extend(ts.iter().enumerate().map(|(i, &t)| (t, k as u8, i)));
        }
        items.sort_unstable();
        items
    }

    /// Feeds a sample of kind 0–2 (`clocks`: the last IMU and flow times); false for a
    /// reference row, which the caller compares.
    fn feed(
        &self,
        f: &mut Mekf<f64>,
        out: &mut Replay,
        (last_imu, last_flow): &mut (Option<u64>, Option<u64>),
        mapping: FlowMapping,
        (t, kind, i): (u64, u8, usize),
    ) -> bool {
        match kind {
            0 => feed_imu(f, out, last_imu, t, (&self.g, &self.a, i)),
            1 => {
                if let Some(tp) = *last_flow {
                    let (px, py) = map_flow(mapping, self.fdx[i], self.fdy[i]);
                    let sd = self.fstd.map_or(FLOW_STD_DEFAULT_DECK, |c| c[i]);
                    f.update_flow(px, py, flow_std_from_deck(sd), micros(t, tp));
                }
                *last_flow = Some(t);
            }
            2 => {
                let d = range_from_mm(self.zr[i]);
                f.update_tof(d, tof_std(d));
            }
            _ => return false,
        }
        true
    }
}

/// Flow + ToF replay judged by motion capture, for logs without an on-board estimate
/// (`fixedFrequency`): the logged IMU, flow and ToF in time order through an MEKF with
/// `config`, started at the first motion-capture pose (position, attitude; velocity from
/// the first two poses at least [`FLOW_MOCAP_V0_SPAN_S`] apart), and compared with every
/// later pose, which is never fused ([`Replay::vs_mocap`]; its velocity reference is the
/// mocap finite difference over the same span). Flow std from `motion.std` where logged,
/// else [`FLOW_STD_DEFAULT_DECK`].
///
/// # Errors
/// A missing event or column, gyro and accelerometer counts that differ, fewer than two
/// poses, or a first pose the filter refuses.
pub fn replay_flow_tof_vs_mocap(
    log: &Log,
    config: &MekfConfig<f64>,
) -> Result<Replay, ReplayError> {
    let ev = FlowTof::new(log)?;
    let pose = log.get_event("estPose")?;
    let pos = cols3(pose, ["locSrv.x", "locSrv.y", "locSrv.z"])?;
    let quat = [
        pose.get("locSrv.qx")?,
        pose.get("locSrv.qy")?,
        pose.get("locSrv.qz")?,
        pose.get("locSrv.qw")?,
    ];
    let mocap = |i: usize| {
        (
            Vector3::new(pos[0][i], pos[1][i], pos[2][i]),
            quat_from_xyzw([quat[0][i], quat[1][i], quat[2][i], quat[3][i]]),
        )
    };
    let ts = &pose.timestamps;
    let Some(&t0) = ts.first() else {
        return Err(ReplayError::Inconsistent("no estPose rows"));
    };
    // Mocap velocity at pose i: finite difference to the first pose a span later
    // (earlier near the end of the log).
    let span_us = (FLOW_MOCAP_V0_SPAN_S * 1e6) as u64;
    let mocap_vel = |i: usize| -> Option<Vector3<f64>> {
        let j = ts.partition_point(|&t| t < ts[i] + span_us);
        let (a, b) = if j < ts.len() {
            (i, j)
        } else {
            (ts[..i].iter().rposition(|&t| t + span_us <= ts[i])?, i)
        };
        let dt = micros(ts[b], ts[a]);
        (dt > 0.0).then(|| (mocap(b).0 - mocap(a).0) * (1.0 / dt))
    };
    let (p0, q0) = mocap(0);
    let v0 = mocap_vel(0).ok_or(ReplayError::Inconsistent(
        "fewer than two motion-capture poses",
    ))?;
    let mut f = Mekf::new(*config, p0, q0)?;
    f.set_velocity_body(&q0.inverse_rotate(&v0))?;
    let mut out = Replay::default();
    let (mut clocks, mut last_pose) = ((None::<u64>, None::<u64>), t0);
    for (t, kind, i) in ev.items(ts) {
        if t < t0
            || ev.feed(
                &mut f,
                &mut out,
                &mut clocks,
                FlowMapping::Correct,
                (t, kind, i),
            )
        {
            continue;
        }
        if i > 0 && t != last_pose {
            let (p, q) = mocap(i);
            let v = mocap_vel(i).unwrap_or(Vector3::new(f64::NAN, f64::NAN, f64::NAN));
            out.vs_mocap.push(row(&mut f, micros(t, t0), (p, v, q)));
        }
        last_pose = t;
    }
    out.stats = *f.stats();
    Ok(out)
}

/// Span of the motion-capture finite difference that gives a flow + ToF replay its start
/// velocity and its velocity reference \[s\]: poses come every ≈ 10–20 ms with 1 mm
/// quantisation, so 50 ms keeps the quantisation error of the velocity ≈ 0.03 m/s.
pub const FLOW_MOCAP_V0_SPAN_S: f64 = 0.05;
