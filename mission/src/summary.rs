//! The summary tables of a flight, a sweep and a replay: (label, value) rows as `rfr`
//! prints them and its HTML reports show them.

use crate::flight::{EstimatorKind, Summary};
use crate::replay::{rms, Outcome, ReplayKind};
use crate::sweep::{self, Perturbations, Run, Stats};

/// Label and value rows.
pub type Table = Vec<(String, String)>;

/// The summary of one flight of `scenario` (its name) with `estimator`.
pub fn flight_table(scenario: &str, estimator: EstimatorKind, s: &Summary) -> Table {
    vec![
        ("scenario".to_string(), scenario.to_string()),
        ("estimator".to_string(), format!("{estimator:?}")),
        (
            "tracking RMS / max".to_string(),
            format!(
                "{:.1} / {:.1} mm",
                s.tracking_rms * 1e3,
                s.tracking_max * 1e3
            ),
        ),
        (
            "control RMS (est − ref)".to_string(),
            format!("{:.1} mm", s.control_rms * 1e3),
        ),
        (
            "estimation RMS: position".to_string(),
            format!("{:.1} mm", s.est_pos_rms * 1e3),
        ),
        (
            "estimation RMS: velocity".to_string(),
            format!("{:.1} mm/s", s.est_vel_rms * 1e3),
        ),
        (
            "estimation RMS: attitude".to_string(),
            format!("{:.2} deg", s.est_att_rms_deg),
        ),
        (
            "motor saturation".to_string(),
            format!("{:.3} s", s.saturation_time),
        ),
        (
            "controller faults".to_string(),
            s.controller_faults.to_string(),
        ),
        (
            "estimator rejections".to_string(),
            s.estimator_rejections.to_string(),
        ),
        (
            "NaN motor commands".to_string(),
            s.nan_motor_commands.to_string(),
        ),
        ("NaN estimates".to_string(), s.nan_estimates.to_string()),
        (
            "crashed".to_string(),
            s.crash.clone().unwrap_or_else(|| "no".into()),
        ),
    ]
}

/// What a sweep was asked to do, for its summary table.
#[derive(Clone, Debug)]
pub struct SweepInfo<'a> {
    /// The scenario's name.
    pub scenario: String,
    /// The scenario as an `rfr fly --scenario` argument.
    pub scenario_arg: String,
    /// The estimator.
    pub estimator: EstimatorKind,
    /// The perturbations drawn.
    pub perturb: &'a Perturbations,
    /// First seed.
    pub seed: u64,
    /// Number of runs.
    pub runs: u64,
    /// Flight duration override \[s\], if any.
    pub duration: Option<f64>,
    /// Tracking bound \[mm\] (RMS).
    pub tracking_bound_mm: f64,
    /// Wall time \[s\].
    pub wall_s: f64,
    /// Worker threads.
    pub threads: usize,
}

/// The summary of a sweep: statistics, then the five worst runs with the `rfr fly`
/// flags that replay each.
pub fn sweep_table(i: &SweepInfo<'_>, st: &Stats, runs: &[Run]) -> Table {
    let pct = |k: usize| 100.0 * k as f64 / st.runs.max(1) as f64;
    let mut table = vec![
        ("scenario".to_string(), i.scenario.clone()),
        ("estimator".to_string(), format!("{:?}", i.estimator)),
        ("perturbations".to_string(), i.perturb.describe()),
        (
            "runs (seeds)".to_string(),
            format!(
                "{} ({}..={})",
                st.runs,
                i.seed,
                i.seed.wrapping_add(i.runs - 1)
            ),
        ),
        (
            "NaN motor commands / NaN estimates".to_string(),
            format!("{} / {}", st.nan_commands, st.nan_estimates),
        ),
        (
            "crashed".to_string(),
            format!("{} ({:.1} %)", st.crashes, pct(st.crashes)),
        ),
        (
            format!("within {:.0} mm RMS, no crash", i.tracking_bound_mm),
            format!("{} ({:.1} %)", st.within_bound, pct(st.within_bound)),
        ),
        (
            format!(
                "controller alone: est. within {:.0} mm, no crash",
                i.tracking_bound_mm
            ),
            format!(
                "{} ({:.1} %)",
                st.control_within_bound,
                pct(st.control_within_bound)
            ),
        ),
        (
            "tracking RMS median / p95 (no crash)".to_string(),
            format!(
                "{:.1} / {:.1} mm",
                st.tracking_rms_p50_p95.0 * 1e3,
                st.tracking_rms_p50_p95.1 * 1e3
            ),
        ),
    ];
    if st.failed_to_start > 0 {
        table.push((
            "failed to start".to_string(),
            st.failed_to_start.to_string(),
        ));
    }
    if let Some((n, mean, med, p95)) = st.nees {
        table.push((
            "MEKF NEES per run (9 dof; consistent ≈ 9)".to_string(),
            format!("mean {mean:.2}, median {med:.2}, p95 {p95:.2} over {n} runs"),
        ));
    }
    if st.nees_undefined_runs > 0 {
        table.push((
            "runs with NEES undefined (P not pos. def.)".to_string(),
            st.nees_undefined_runs.to_string(),
        ));
    }
    table.push((
        "wall time".to_string(),
        format!("{:.1} s on {} threads", i.wall_s, i.threads),
    ));
    let base_flags = format!(
        "--scenario {} --estimator {}{}",
        i.scenario_arg,
        format!("{:?}", i.estimator).to_lowercase(),
        if let Some(d) = i.duration {
            format!(" --duration {d}")
        } else {
            String::new()
        }
    );
    let worst = sweep::worst(runs, 5);
    for (i, r) in worst.iter().enumerate() {
        let outcome = match &r.summary {
            Ok(s) => match &s.crash {
                Some(c) => c.clone(),
                None => format!("tracking RMS {:.1} mm", s.tracking_rms * 1e3),
            },
            Err(e) => format!("failed to start: {e}"),
        };
        table.push((
            format!("worst #{} (seed {})", i + 1, r.draw.seed),
            format!("{outcome}; rfr fly {base_flags} {}", r.draw.fly_flags()),
        ));
    }
    table
}

/// The summary of the replay of the log `log` (its name) through `estimator`.
pub fn replay_table(log: &str, estimator: EstimatorKind, r: &Outcome) -> Table {
    let fmt = |x: Option<crate::replay::Rms>| match x {
        None => "–".to_string(),
        Some(m) if r.attitude_only => format!("attitude {:.2} deg", m.attitude_deg),
        Some(m) => format!(
            "position {:.1} mm, velocity {:.1} mm/s, attitude {:.2} deg",
            m.position_m * 1e3,
            m.velocity_m_s * 1e3,
            m.attitude_deg
        ),
    };
    let mut table = vec![
        ("log".to_string(), log.to_string()),
        (
            "layout".to_string(),
            match r.kind {
                ReplayKind::FlowTof => "IMU + optical flow + ToF (no motion capture)".into(),
                ReplayKind::Mocap => "IMU + motion capture".into(),
                ReplayKind::FlowTofMocap => {
                    "IMU + optical flow + ToF, judged by motion capture (no on-board estimate)"
                        .into()
                }
            },
        ),
        ("estimator".to_string(), format!("{estimator:?}")),
        (
            "motion capture fused".to_string(),
            match (&r.mocap, r.kind) {
                (Some(m), _) => {
                    let mut g = if m.gyro_scale == [1.0; 3] {
                        String::new()
                    } else {
                        format!("; gyro scale {:?}", m.gyro_scale)
                    };
                    match (m.acc_bias, m.start_calibration_s) {
                        (Some(b), Some(w)) => {
                            let (a, r) = (fmt3(b), fmt3(m.gyro_bias.map(|x| x * 1e3)));
                            g += &format!(
                                "; accelerometer bias {a} m/s² and gyro bias {r} mrad/s from the first {w} s (compared after them), whole specific force used"
                            );
                        }
                        (Some(b), None) => {
                            g += &format!(
                                "; accelerometer bias {b:?} m/s², whole specific force used"
                            );
                        }
                        (None, _) => {}
                    }
                    match m.fusion {
                        crate::replay::MocapFusion::Pose => format!(
                            "pose: position (σ {} mm) + quaternion as attitude error (σ {:.1e} rad){g}",
                            m.position_std_m * 1e3,
                            m.quat_std_rad
                        ),
                        crate::replay::MocapFusion::Position => {
                            format!("position only (σ {} mm){g}", m.position_std_m * 1e3)
                        }
                    }
                }
                (None, ReplayKind::FlowTofMocap) => {
                    "none (flow + ToF only; motion capture is the reference)".into()
                }
                (None, _) => "none".into(),
            },
        ),
        (
            format!("RMS vs on-board ({} rows)", r.vs_onboard.len()),
            fmt(rms(&r.vs_onboard)),
        ),
    ];
    if !r.vs_mocap.is_empty() {
        let mut m = rms(&r.vs_mocap);
        if let Some(x) = m.as_mut() {
            // Motion capture has no velocity: the rows carry the on-board one.
            x.velocity_m_s = f64::NAN;
        }
        table.push((
            format!("RMS vs motion capture ({} poses)", r.vs_mocap.len()),
            fmt(m).replace(", velocity NaN mm/s", ""),
        ));
        if let Some(o) = rms(&r.onboard_vs_mocap) {
            table.push((
                "on-board filter vs the same poses".to_string(),
                format!(
                    "position {:.1} mm, attitude {:.2} deg",
                    o.position_m * 1e3,
                    o.attitude_deg
                ),
            ));
        }
        if r.kind == ReplayKind::FlowTofMocap {
            // Drift over time: the error at the last pose, and its growth per 10 s.
            if let (Some(first), Some(last)) = (r.vs_mocap.first(), r.vs_mocap.last()) {
                let e = |x: &crate::replay::Row| (x.p - x.ref_p).norm();
                let span = (last.t - first.t).max(1e-9);
                table.push((
                    "drift vs motion capture".to_string(),
                    format!(
                        "{:.1} mm after {:.1} s ({:.1} mm per 10 s on average); max {:.1} mm",
                        e(last) * 1e3,
                        last.t,
                        (e(last) - e(first)) / span * 10.0 * 1e3,
                        r.vs_mocap.iter().map(e).fold(0.0, f64::max) * 1e3
                    ),
                ));
            }
        }
    }
    // Tilt (body z axis direction) is what an IMU observes; yaw drifts without a heading
    // source, so the attitude RMS of the attitude-only filters is mostly yaw.
    let tilt = crate::replay::tilt_rms_deg;
    let mut t = format!("vs on-board {:.2} deg", tilt(&r.vs_onboard));
    if !r.vs_mocap.is_empty() {
        t += &format!(", vs motion capture {:.2} deg", tilt(&r.vs_mocap));
    }
    table.push(("tilt RMS (roll/pitch part)".to_string(), t));
    table.push(("samples refused".to_string(), r.skipped.to_string()));
    if !r.attitude_only {
        table.push((
            "measurements gated/rejected".to_string(),
            r.rejected.to_string(),
        ));
    }
    table
}

/// `[x, y, z]` with three decimals (an estimated calibration).
fn fmt3(v: [f64; 3]) -> String {
    format!("[{:.3}, {:.3}, {:.3}]", v[0], v[1], v[2])
}
