//! `rfr replay`: an estimator run on a real uSD log, compared with the on-board estimate
//! and, where logged, motion capture.
//!
//! The MEKF replays are [`mekf`]'s (flow + ToF logs, IMU + motion-capture logs). The attitude-only filters (Mahony, Madgwick) have no replay there; this module
//! feeds them the logged IMU in time order and compares attitudes only.
//!
//! What it cannot do: replay the attitude filters with the on-board estimator's exact
//! sample timing (ties are broken IMU first), or give them position or velocity.

use crate::flight::EstimatorKind;
use anyhow::{bail, Context, Result};
pub mod mekf;

use estimators::units::{acc_from_g, gyro_from_deg_s, quat_from_xyzw};
use estimators::{Madgwick, Mahony};
use flightlog::{Event, Log};
use linalg::{Quaternion, Vector3};
pub use mekf::{
    detect, flow_tof_config, replay_flow_tof, replay_flow_tof_vs_mocap, replay_mocap,
    replay_mocap_settings, replay_mocap_with, rms, tilt_rms_deg, FlowMapping, MocapFusion,
    MocapSettings, Replay, ReplayError, ReplayKind, Rms, Row, ACC_BIAS_START_S,
    FLOW_STD_DEFAULT_DECK, LAB_MOCAP_STD_M,
};
use std::path::Path;

/// A replay's result, whatever the estimator.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Which log layout was replayed.
    pub kind: ReplayKind,
    /// Rows against the on-board estimate.
    pub vs_onboard: Vec<Row>,
    /// Rows against motion capture (empty without it).
    pub vs_mocap: Vec<Row>,
    /// The on-board estimate against the same motion-capture poses (MEKF motion-capture
    /// replays; empty otherwise): the on-board filter's own error, for comparison.
    pub onboard_vs_mocap: Vec<Row>,
    /// True for the attitude-only filters (position and velocity are NaN).
    pub attitude_only: bool,
    /// Samples the filter refused (bad time step, non-finite values).
    pub skipped: u32,
    /// Measurements the MEKF gated or rejected (0 for the attitude filters).
    pub rejected: u64,
    /// What the MEKF fused of the motion capture (`None`: nothing — flow + ToF, or an
    /// attitude filter).
    pub mocap: Option<MocapSettings>,
    /// Where a damaged log was cut (it was read up to its first damage), if it was.
    pub warning: Option<String>,
}

/// How `rfr replay` runs: what of the motion capture the MEKF fuses and how.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReplayOptions {
    /// Fusion of the poses; `None` chooses: the full pose when the log's `estPose` has
    /// quaternions (as the on-board filter had), else positions.
    pub mocap: Option<MocapFusion>,
    /// Standard deviation of a mocap position \[m\].
    pub position_std_m: f64,
    /// Standard deviation of a mocap attitude \[rad\].
    pub quat_std_rad: f64,
    /// Per-axis gyro calibration (scale) applied before the filter.
    pub gyro_scale: [f64; 3],
    /// Accelerometer calibration (bias per axis, m/s²); with it the MEKF uses the whole
    /// calibrated specific force ([`MocapSettings::acc_bias`]).
    pub acc_bias: Option<[f64; 3]>,
    /// Start calibration window \[s\]: the accelerometer and gyro biases are estimated
    /// from the flight's first seconds instead ([`MocapSettings::start_calibration_s`]).
    pub start_calibration_s: Option<f64>,
    /// Refuse a damaged log instead of reading it up to its first damage.
    pub strict: bool,
}

impl Default for ReplayOptions {
    fn default() -> Self {
        Self {
            mocap: None,
            position_std_m: LAB_MOCAP_STD_M,
            quat_std_rad: mekf::MOCAP_QUAT_STD_RAD,
            gyro_scale: [1.0; 3],
            acc_bias: None,
            start_calibration_s: None,
            strict: true,
        }
    }
}

/// Reads a uSD log up to its first damage ([`flightlog::Log::parse_partial`]), with the
/// warning that says where, or strictly like [`read_log`].
pub fn read_log_partial(path: &Path, strict: bool) -> Result<(Log, Option<String>)> {
    if strict {
        return Ok((read_log(path)?, None));
    }
    let p = Log::from_file_partial(path).map_err(|e| name_path(e, path))?;
    let w = p.damage.map(|d| format!("{}: {d}", path.display()));
    Ok((p.log, w))
}

/// Reads a uSD log; the error names the path once (the reader's I/O errors already do).
pub fn read_log(path: &Path) -> Result<Log> {
    Log::from_file(path).map_err(|e| name_path(e, path))
}

/// `e` with `cannot read log <path>` as its context, unless its message names the path
/// already.
fn name_path(e: flightlog::LogError, path: &Path) -> anyhow::Error {
    let named = e.to_string().contains(&path.display().to_string());
    let e = anyhow::Error::new(e);
    if named {
        e
    } else {
        e.context(format!("cannot read log {}", path.display()))
    }
}

/// Replays the log at `path` through `estimator` (`Truth` is refused: there is no
/// truth in a real log beyond what the comparison already uses).
///
/// # Errors
/// An unreadable log, one with neither layout, or a refused initial state.
pub fn run(path: &Path, estimator: EstimatorKind) -> Result<Outcome> {
    run_with(path, estimator, &ReplayOptions::default())
}

/// [`run`] with `options` (motion-capture fusion, gyro calibration, strictness).
///
/// # Errors
/// As [`run`].
pub fn run_with(path: &Path, estimator: EstimatorKind, options: &ReplayOptions) -> Result<Outcome> {
    let (log, warning) = read_log_partial(path, options.strict)?;
    let mut out = run_log(&log, path, estimator, options)?;
    out.warning = warning;
    Ok(out)
}

fn run_log(
    log: &Log,
    path: &Path,
    estimator: EstimatorKind,
    options: &ReplayOptions,
) -> Result<Outcome> {
    let kind = mekf::detect(log).with_context(|| {
        format!(
            "{} has neither IMU + flow + ToF events nor fixedFrequency + estPose (motion capture)",
            path.display()
        )
    })?;
    match estimator {
        EstimatorKind::Truth => {
            bail!("a real log has no truth estimator: choose mekf, mahony or madgwick")
        }
        EstimatorKind::Mekf => {
            let mut settings = None;
            let r = match kind {
                ReplayKind::FlowTof => {
                    mekf::replay_flow_tof(log, &mekf::flow_tof_config(), mekf::FlowMapping::Correct)
                }
                ReplayKind::FlowTofMocap => {
                    mekf::replay_flow_tof_vs_mocap(log, &mekf::flow_tof_config())
                }
                ReplayKind::Mocap => {
                    let has_quat = log.event("estPose").is_some_and(|e| {
                        ["qx", "qy", "qz", "qw"]
                            .iter()
                            .all(|c| e.column(&format!("locSrv.{c}")).is_some())
                    });
                    let fusion = options.mocap.unwrap_or(if has_quat {
                        MocapFusion::Pose
                    } else {
                        MocapFusion::Position
                    });
                    let s = MocapSettings {
                        position_std_m: options.position_std_m,
                        quat_std_rad: options.quat_std_rad,
                        gyro_scale: options.gyro_scale,
                        acc_bias: options.acc_bias,
                        start_calibration_s: options.start_calibration_s,
                        ..MocapSettings::lab(fusion)
                    };
                    let r = mekf::replay_mocap_settings(log, &Default::default(), &s);
                    // What was subtracted (estimated when the start calibration ran).
                    settings = r.as_ref().ok().map(|r| MocapSettings {
                        acc_bias: r.acc_bias,
                        gyro_bias: r.gyro_bias,
                        ..s
                    });
                    r
                }
            }
            .map_err(|e| anyhow::anyhow!("replay of {} failed: {e}", path.display()))?;
            let s = r.stats;
            Ok(Outcome {
                kind,
                vs_onboard: r.vs_onboard,
                vs_mocap: r.vs_mocap,
                onboard_vs_mocap: r.onboard_vs_mocap,
                attitude_only: false,
                skipped: r.skipped,
                rejected: u64::from(s.gated)
                    + u64::from(s.rejected_non_finite)
                    + u64::from(s.rejected_out_of_range)
                    + u64::from(s.rejected_numeric),
                mocap: settings,
                warning: None,
            })
        }
        EstimatorKind::Mahony | EstimatorKind::Madgwick => {
            if kind == ReplayKind::FlowTofMocap {
                bail!(
                    "{}: the attitude filters start from the on-board estimate (fixedFrequency), which this log lacks; replay it with --estimator mekf",
                    path.display()
                );
            }
            attitude_replay(log, kind, estimator)
        }
    }
}

fn col<'a>(e: &'a Event, name: &str) -> Result<&'a [f64]> {
    Ok(e.get(name)?)
}

enum Item {
    Imu(Vector3<f64>, Vector3<f64>),
    Onboard(Vector3<f64>, Vector3<f64>, Quaternion<f64>),
    Mocap(Vector3<f64>, Quaternion<f64>),
}

fn attitude_replay(log: &Log, kind: ReplayKind, which: EstimatorKind) -> Result<Outcome> {
    let ff = log.get_event("fixedFrequency")?;
    let mut items: Vec<(u64, u8, Item)> = Vec::new();
    // IMU: the estimator's own events where logged (flow-deck logs), else fixedFrequency.
    let (gy, ac) = match (log.event("estGyroscope"), log.event("estAcceleration")) {
        (Some(g), Some(a)) => (g, a),
        _ => (ff, ff),
    };
    if gy.len() != ac.len() {
        bail!("gyro and accelerometer sample counts differ");
    }
    let g = [col(gy, "gyro.x")?, col(gy, "gyro.y")?, col(gy, "gyro.z")?];
    let a = [col(ac, "acc.x")?, col(ac, "acc.y")?, col(ac, "acc.z")?];
    for i in 0..gy.len() {
        items.push((
            gy.timestamps[i],
            0,
            Item::Imu(
                gyro_from_deg_s([g[0][i], g[1][i], g[2][i]]),
                acc_from_g([a[0][i], a[1][i], a[2][i]]),
            ),
        ));
    }
    let s = |n: &str| col(ff, &format!("stateEstimate.{n}"));
    let (x, y, z) = (s("x")?, s("y")?, s("z")?);
    let (vx, vy, vz) = (s("vx")?, s("vy")?, s("vz")?);
    let (qx, qy, qz, qw) = (s("qx")?, s("qy")?, s("qz")?, s("qw")?);
    for i in 0..ff.len() {
        items.push((
            ff.timestamps[i],
            1,
            Item::Onboard(
                Vector3::new(x[i], y[i], z[i]),
                Vector3::new(vx[i], vy[i], vz[i]),
                quat_from_xyzw([qx[i], qy[i], qz[i], qw[i]]),
            ),
        ));
    }
    if let Some(p) = log.event("estPose") {
        let c = |n: &str| col(p, &format!("locSrv.{n}"));
        let (x, y, z) = (c("x")?, c("y")?, c("z")?);
        let (qx, qy, qz, qw) = (c("qx")?, c("qy")?, c("qz")?, c("qw")?);
        for i in 0..p.len() {
            items.push((
                p.timestamps[i],
                2,
                Item::Mocap(
                    Vector3::new(x[i], y[i], z[i]),
                    quat_from_xyzw([qx[i], qy[i], qz[i], qw[i]]),
                ),
            ));
        }
    }
    items.sort_by_key(|(t, k, _)| (*t, *k));
    let Some(q0) = items.iter().find_map(|(_, _, it)| match it {
        Item::Onboard(_, _, q) => Some(*q),
        _ => None,
    }) else {
        bail!("no on-board estimate to start from");
    };
    let t0 = items.first().map_or(0, |i| i.0);
    enum F {
        Mahony(Mahony<f64>),
        Madgwick(Madgwick<f64>),
    }
    // The gains rfr fly uses (mission.rs): Mahony 2kp = 0.8, 2ki = 0.002; Madgwick β = 0.01.
    let mut f = match which {
        EstimatorKind::Madgwick => F::Madgwick(Madgwick::new(0.01)),
        _ => F::Mahony(Mahony::new(0.8, 0.002)),
    };
    let started = match &mut f {
        F::Mahony(m) => m.set_attitude(q0),
        F::Madgwick(m) => m.set_attitude(q0),
    };
    started.map_err(|e| anyhow::anyhow!("first on-board attitude refused: {e:?}"))?;
    let mut prev: Option<u64> = None;
    let mut out = Outcome {
        kind,
        vs_onboard: Vec::new(),
        vs_mocap: Vec::new(),
        onboard_vs_mocap: Vec::new(),
        attitude_only: true,
        skipped: 0,
        rejected: 0,
        mocap: None,
        warning: None,
    };
    let nan = Vector3::new(f64::NAN, f64::NAN, f64::NAN);
    for (t, _, it) in &items {
        let ts = (t - t0) as f64 * 1e-6;
        let q = match &f {
            F::Mahony(m) => m.attitude(),
            F::Madgwick(m) => m.attitude(),
        };
        match it {
            Item::Imu(g, a) => {
                let dt = prev.map(|p| t.saturating_sub(p) as f64 * 1e-6);
                prev = Some(*t);
                let Some(dt) = dt.filter(|&d| d > 0.0 && d <= 1.0) else {
                    if dt.is_some() {
                        out.skipped += 1;
                    }
                    continue;
                };
                let r = match &mut f {
                    F::Mahony(m) => m.update(g, a, dt),
                    F::Madgwick(m) => m.update(g, a, dt),
                };
                if r.is_err() {
                    out.skipped += 1;
                }
            }
            Item::Onboard(p, v, rq) => out.vs_onboard.push(Row {
                t: ts,
                p: nan,
                v: nan,
                q,
                ref_p: *p,
                ref_v: *v,
                ref_q: *rq,
            }),
            Item::Mocap(p, rq) => out.vs_mocap.push(Row {
                t: ts,
                p: nan,
                v: nan,
                q,
                ref_p: *p,
                ref_v: nan,
                ref_q: *rq,
            }),
        }
    }
    Ok(out)
}
