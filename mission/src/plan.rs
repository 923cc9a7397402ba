//! `rfr plan`: a mission file (TOML) → a minimum-snap trajectory → a poly4d CSV ready
//! for upload.
//!
//! File format (SI units; every field but `position` on the ends is optional):
//!
//! ```toml
//! total_time = 3.0          # s; split by planning::minsnap::allocate_durations
//! continuity = 4            # derivatives kept continuous at knots (default 4: snap)
//! ends = "rest"             # "rest": derivatives 1–4 zero at both ends unless given;
//!                           # "free": only what the end waypoints give
//! samples = 8               # samples per segment of boxes and bounds (default 8)
//! velocity_max = [2.0, 2.0, 1.0]       # |v| per axis on every segment, m/s
//! acceleration_max = [6.0, 6.0, 4.0]   # |a| per axis on every segment, m/s²
//! thrust_max = 12.0                    # ‖a + g e₃‖ on every segment, m/s²
//! [[waypoint]]
//! position = [0.0, 0.0, 1.0]
//! [[waypoint]]                   # a gate: position on its plane within `size`, the
//! position = [0.0, 0.5, 1.0]     # thrust along its body z (rpy: roll, pitch, yaw °;
//! gate = { rpy_deg = [60.0, 0.0, 90.0], size = [0.4, 0.4] }   # passage = rotated x)
//! duration = 1.0                 # time from the previous waypoint (all or none)
//! box = { lower = [-0.1, -0.1, 0.9], upper = [0.1, 0.6, 1.1] }  # segment ending here
//! tau = [0.25, 0.5, 0.75]        # its sample times (τ ∈ [0, 1]; default: `samples`)
//! velocity_max = [1.0, 1.0, 1.0] # per-segment bounds override the file's
//! [[waypoint]]                   # a free knot: adds a piece, no constraint
//! duration = 1.0
//! [[waypoint]]
//! position = [0.0, 1.0, 1.0]
//! velocity = [0.0, 0.0, 0.0]     # also acceleration, jerk, snap
//! duration = 1.0
//! ```
//!
//! A file that only uses positions, velocities, accelerations, rest ends and at most 12
//! pieces is solved as before by the direct KKT solve of `planning::minsnap` (one
//! factorisation, bit-identical to earlier releases); anything else by the run-time
//! solver `planning::minsnap::host`, which couples the axes. Sampled boxes and bounds
//! hold at their samples only.

use anyhow::{bail, Context, Result};
use linalg::Vector3;
use planning::minsnap::host::{Group, HostProblem, HostSettings, HostSolution, HOST_INFTY};
use planning::minsnap::{allocate_durations, KktOf, Problem};
use serde::Deserialize;
use std::path::Path;

/// Maximum pieces of the direct (equality-only, fixed-size) path.
pub const MAX_PIECES: usize = 12;
/// Maximum pieces of any mission: the Crazyflie's trajectory memory (4 KB).
pub const MAX_MISSION_PIECES: usize = planning::CF_MAX_PIECES;
/// Default samples per segment of boxes and bounds.
pub const DEFAULT_SAMPLES: usize = 8;
/// Most samples per segment (a sample is up to 26 dense rows; beyond this the file is
/// more likely a mistake than a corridor).
pub const MAX_SAMPLES: usize = 256;
const NV: usize = 8 * MAX_PIECES;
const M: usize = 160;

/// A gate at a waypoint.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GateSpec {
    /// Orientation, roll–pitch–yaw in degrees (R = Rz(yaw)·Ry(pitch)·Rx(roll)): the
    /// passage direction is R e₁, the opening spans R e₂ (width) and R e₃ (height), and
    /// the vehicle's body z through the gate is R e₃ (its thrust direction).
    pub rpy_deg: [f64; 3],
    /// Opening \[m\] (width, height): the position at the waypoint lies on the gate plane
    /// within ± half of each. Omitted: exactly the waypoint's position.
    pub size: Option<[f64; 2]>,
}

/// An axis-aligned box \[m\].
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Lower corner.
    pub lower: [f64; 3],
    /// Upper corner.
    pub upper: [f64; 3],
}

/// End conditions.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Ends {
    /// Derivatives 1–4 zero at both ends unless the waypoint gives them.
    #[default]
    Rest,
    /// Only the derivatives the end waypoints give.
    Free,
}

/// One waypoint of the plan file; the segment fields (`duration`, `box`, `tau`,
/// `samples`, bounds) describe the segment from the previous waypoint to this one.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Position \[m\]; may be omitted on an interior knot (a free knot that only adds a
    /// piece, which gives the optimiser room), then every waypoint needs a duration.
    pub position: Option<[f64; 3]>,
    /// Velocity \[m/s\] at the waypoint (optional).
    pub velocity: Option<[f64; 3]>,
    /// Acceleration \[m/s²\] at the waypoint (optional; fixes the tilt *and* the thrust
    /// through flatness — a gate's `rpy_deg` fixes only the tilt).
    pub acceleration: Option<[f64; 3]>,
    /// Jerk \[m/s³\] (optional).
    #[serde(default)]
    pub jerk: Option<[f64; 3]>,
    /// Snap \[m/s⁴\] (optional).
    #[serde(default)]
    pub snap: Option<[f64; 3]>,
    /// Time from the previous waypoint \[s\] (optional; all or none).
    pub duration: Option<f64>,
    /// A gate here (needs `position`, its centre).
    #[serde(default)]
    pub gate: Option<GateSpec>,
    /// Corridor box of the segment ending here.
    #[serde(default, rename = "box")]
    pub corridor: Option<BoxSpec>,
    /// Sample times τ ∈ \[0, 1\] of that segment's box and bounds.
    #[serde(default)]
    pub tau: Option<Vec<f64>>,
    /// Evenly spaced interior samples of that segment (when `tau` is not given).
    #[serde(default)]
    pub samples: Option<usize>,
    /// Velocity bound of the segment \[m/s\] per axis.
    #[serde(default)]
    pub velocity_max: Option<[f64; 3]>,
    /// Acceleration bound of the segment \[m/s²\] per axis.
    #[serde(default)]
    pub acceleration_max: Option<[f64; 3]>,
}

/// The plan file.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlanFile {
    /// Total time \[s\] when the waypoints carry no durations.
    pub total_time: Option<f64>,
    /// Continuity order at interior knots (default 4, through snap; at most 6).
    pub continuity: Option<usize>,
    /// End conditions (default rest).
    #[serde(default)]
    pub ends: Option<Ends>,
    /// Default samples per segment of boxes and bounds.
    #[serde(default)]
    pub samples: Option<usize>,
    /// Velocity bound on every segment \[m/s\] per axis.
    #[serde(default)]
    pub velocity_max: Option<[f64; 3]>,
    /// Acceleration bound on every segment \[m/s²\] per axis.
    #[serde(default)]
    pub acceleration_max: Option<[f64; 3]>,
    /// Collective thrust bound ‖a + g e₃‖ on every segment \[m/s²\] (26 linear rows
    /// per sample, approximate from outside by ≤ 13 %).
    #[serde(default)]
    pub thrust_max: Option<f64>,
    /// Waypoints in order (at least two).
    pub waypoint: Vec<Waypoint>,
}

/// A planned mission: the trajectory, the QP it solves and the solver's report.
#[derive(Clone, Debug)]
pub struct Planned {
    /// The trajectory (poly4d pieces, yaw 0).
    pub trajectory: Box<crate::scenario::MissionTrajectory>,
    /// The QP (rows, groups) the trajectory solves.
    pub problem: HostProblem,
    /// Cost, iterations and constraint violation.
    pub solution: HostSolution,
    /// Which solver produced it ("direct KKT" or "host ADMM").
    pub solver: &'static str,
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

/// Reads a plan file.
pub fn read_file(path: &Path) -> Result<PlanFile> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    toml::from_str(&text).with_context(|| format!("invalid plan file {}", path.display()))
}

/// Reads and plans a plan file.
pub fn plan_file(path: &Path) -> Result<crate::scenario::MissionTrajectory> {
    plan(&read_file(path)?)
}

/// Plans the waypoints of `f`: the trajectory of [`plan_mission`] (without building the
/// report's host problem on the direct path, which keeps the stack small).
pub fn plan(f: &PlanFile) -> Result<crate::scenario::MissionTrajectory> {
    validate(f)?;
    let durations = durations_of(f)?;
    if is_direct(f) {
        return plan_direct(f, &durations);
    }
    plan_host(f, &durations)
}

/// The host path of [`plan`], kept out of its frame (the direct path's frames are large).
#[inline(never)]
fn plan_host(f: &PlanFile, durations: &[f64]) -> Result<crate::scenario::MissionTrajectory> {
    Ok(*plan_with(f, durations)?.trajectory)
}

/// The gravity of the thrust-direction constraints \[m/s²\] (the vehicle model's).
pub fn gravity() -> f64 {
    planning::Vehicle::<f64>::crazyflie21_logging().gravity()
}

/// R = Rz(yaw)·Ry(pitch)·Rx(roll) of roll–pitch–yaw in degrees (row-major).
pub fn rpy_matrix(rpy_deg: [f64; 3]) -> [[f64; 3]; 3] {
    let [r, p, y] = rpy_deg.map(f64::to_radians);
    let (sr, cr) = r.sin_cos();
    let (sp, cp) = p.sin_cos();
    let (sy, cy) = y.sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

fn finite(name: &str, k: usize, v: &[f64]) -> Result<()> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        bail!("waypoint {k}: {name} has a non-finite number {v:?}")
    }
}

/// Input checks that need no solve: finite numbers, piece count, durations, boxes,
/// gates inside their segments' boxes and below 90° of tilt.
#[inline(never)]
pub fn validate(f: &PlanFile) -> Result<()> {
    let n = f.waypoint.len();
    if n < 2 {
        bail!("a plan needs at least two waypoints, got {n}");
    }
    if n - 1 > MAX_MISSION_PIECES {
        bail!(
            "the mission has {} pieces; the Crazyflie's trajectory memory holds at most {MAX_MISSION_PIECES}",
            n - 1
        );
    }
    for (name, v) in [
        ("velocity_max", f.velocity_max),
        ("acceleration_max", f.acceleration_max),
    ] {
        if let Some(v) = v {
            if !v.iter().all(|x| x.is_finite() && *x >= 0.0) {
                bail!("{name} must be finite and non-negative, got {v:?}");
            }
        }
    }
    if f.samples.is_some_and(|n| n > MAX_SAMPLES) {
        bail!("samples must be at most {MAX_SAMPLES}");
    }
    if let Some(t) = f.thrust_max {
        if !(t.is_finite() && t > 0.0) {
            bail!("thrust_max must be finite and positive, got {t}");
        }
    }
    if let Some(t) = f.total_time {
        if !(t.is_finite() && t > 0.0) {
            bail!("total_time must be finite and positive, got {t}");
        }
    }
    for (k, w) in f.waypoint.iter().enumerate() {
        for (name, v) in [
            ("position", w.position),
            ("velocity", w.velocity),
            ("acceleration", w.acceleration),
            ("jerk", w.jerk),
            ("snap", w.snap),
        ] {
            if let Some(v) = v {
                finite(name, k, &v)?;
            }
        }
        if let Some(d) = w.duration {
            if !(d.is_finite() && d > 0.0) {
                bail!("waypoint {k}: duration must be finite and positive, got {d}");
            }
        }
        for (name, v) in [
            ("velocity_max", w.velocity_max),
            ("acceleration_max", w.acceleration_max),
        ] {
            if let Some(v) = v {
                if !v.iter().all(|x| x.is_finite() && *x >= 0.0) {
                    bail!("waypoint {k}: {name} must be finite and non-negative, got {v:?}");
                }
            }
        }
        if let Some(b) = &w.corridor {
            if k == 0 {
                bail!("waypoint 0: a box belongs to the segment ending at a waypoint; the first has none");
            }
            for (name, v) in [("box lower", b.lower), ("box upper", b.upper)] {
                if v.iter().any(|x| x.is_nan()) {
                    bail!("waypoint {k}: {name} has a non-finite number {v:?}");
                }
            }
            if (0..3).any(|i| b.lower[i] > b.upper[i]) {
                bail!(
                    "contradictory constraints: the box of segment {} has lower {:?} above upper {:?}",
                    k - 1,
                    b.lower,
                    b.upper
                );
            }
        }
        if w.samples.is_some_and(|n| n > MAX_SAMPLES)
            || w.tau.as_ref().is_some_and(|t| t.len() > MAX_SAMPLES)
        {
            bail!("waypoint {k}: at most {MAX_SAMPLES} samples per segment");
        }
        if let Some(t) = &w.tau {
            if t.iter().any(|x| !(0.0..=1.0).contains(x)) {
                bail!("waypoint {k}: tau must lie in [0, 1], got {t:?}");
            }
        }
        if let Some(g) = &w.gate {
            finite("gate rpy_deg", k, &g.rpy_deg)?;
            let Some(c) = w.position else {
                bail!("waypoint {k}: a gate needs the waypoint's position (its centre)");
            };
            if let Some(s) = g.size {
                if !s.iter().all(|x| x.is_finite() && *x >= 0.0) {
                    bail!("waypoint {k}: gate size must be finite and non-negative, got {s:?}");
                }
            }
            let zb = rpy_matrix(g.rpy_deg)[2][2];
            if zb <= 1e-6 {
                bail!(
                    "gate at waypoint {k} cannot be reached: it asks for a tilt of {:.1}° (body z at or below the horizon)",
                    zb.clamp(-1.0, 1.0).acos().to_degrees()
                );
            }
            // The waypoint closes segment k−1 and opens segment k: a box there that the
            // gate's opening cannot meet makes the gate unreachable.
            for seg in [k, k + 1] {
                let Some(b) = f.waypoint.get(seg).and_then(|w| w.corridor.as_ref()) else {
                    continue;
                };
                let half = g.size.map_or(0.0, |s| 0.5 * s[0].max(s[1]));
                if (0..3).any(|i| c[i] + half < b.lower[i] || c[i] - half > b.upper[i]) {
                    bail!(
                        "gate at waypoint {k} cannot be reached: its opening around {c:?} lies outside the box of segment {} ({:?} … {:?})",
                        seg - 1,
                        b.lower,
                        b.upper
                    );
                }
            }
        }
    }
    Ok(())
}

/// True when the file uses only what the direct KKT path supported.
fn is_direct(f: &PlanFile) -> bool {
    f.waypoint.len() - 1 <= MAX_PIECES
        && f.ends.unwrap_or_default() == Ends::Rest
        && f.velocity_max.is_none()
        && f.acceleration_max.is_none()
        && f.thrust_max.is_none()
        && f.waypoint.iter().all(|w| {
            w.jerk.is_none()
                && w.snap.is_none()
                && w.gate.is_none()
                && w.corridor.is_none()
                && w.velocity_max.is_none()
                && w.acceleration_max.is_none()
        })
}

/// The piece durations of `f` (given, or `total_time` allocated).
#[inline(never)]
pub fn durations_of(f: &PlanFile) -> Result<Vec<f64>> {
    let n = f.waypoint.len();
    let pts: Vec<Option<Vector3<f64>>> = f.waypoint.iter().map(|w| w.position.map(v3)).collect();
    let given: Vec<f64> = f
        .waypoint
        .iter()
        .skip(1)
        .filter_map(|w| w.duration)
        .collect();
    let mut durations = vec![0.0; n - 1];
    if given.len() == n - 1 {
        durations.copy_from_slice(&given);
    } else if given.is_empty() {
        let total = f
            .total_time
            .context("give `total_time` or a `duration` on every waypoint after the first")?;
        if !(total.is_finite() && total > 0.0) {
            bail!("total_time must be positive, got {total}");
        }
        let known: Option<Vec<Vector3<f64>>> = pts.iter().copied().collect();
        let known = known.context("a waypoint without position needs durations everywhere")?;
        allocate_durations(&known, total, &mut durations);
    } else {
        bail!("give a duration on every waypoint after the first, or none");
    }
    Ok(durations)
}

/// The mission's QP for given piece durations (any structure).
pub fn build_problem(f: &PlanFile, durations: &[f64]) -> Result<HostProblem> {
    let n = f.waypoint.len();
    let e = |e: planning::minsnap::host::HostError| anyhow::anyhow!("{e}");
    let mut p = HostProblem::new(durations).map_err(e)?;
    p.add_continuity(f.continuity.unwrap_or(4)).map_err(e)?;
    let rest = f.ends.unwrap_or_default() == Ends::Rest;
    let g = gravity();
    let mut gates = Vec::new();
    for (k, w) in f.waypoint.iter().enumerate() {
        let end = k == 0 || k == n - 1;
        if end && w.position.is_none() {
            bail!("the first and last waypoints need a position");
        }
        let derivs = [w.velocity, w.acceleration, w.jerk, w.snap];
        match (&w.gate, w.position) {
            (Some(gs), Some(c)) => {
                let r = rpy_matrix(gs.rpy_deg);
                let size = gs.size.filter(|s| s[0] > 0.0 || s[1] > 0.0);
                p.gate(k, c, r, size).map_err(e)?;
                gates.push((k, [r[0][2], r[1][2], r[2][2]]));
            }
            (_, Some(c)) => p.fix(k, 0, c.map(Some)).map_err(e)?,
            _ => {}
        }
        for (i, d) in derivs.iter().enumerate() {
            match d {
                Some(v) => p.fix(k, i + 1, v.map(Some)).map_err(e)?,
                None if end && rest => p.fix(k, i + 1, [Some(0.0); 3]).map_err(e)?,
                None => {}
            }
        }
    }
    // Thrust directions after the fixed derivatives, so a contradiction names the gate.
    for (k, zb) in gates {
        p.thrust_direction(k, zb, g).map_err(e)?;
    }
    for (k, w) in f.waypoint.iter().enumerate().skip(1) {
        let piece = k - 1;
        let samples = w.samples.or(f.samples).unwrap_or(DEFAULT_SAMPLES);
        let taus: Vec<f64> = match &w.tau {
            Some(t) => t.clone(),
            None => (0..samples)
                .map(|s| (s + 1) as f64 / (samples + 1) as f64)
                .collect(),
        };
        if let Some(b) = &w.corridor {
            let lo = b.lower.map(|v| v.max(-HOST_INFTY));
            let hi = b.upper.map(|v| v.min(HOST_INFTY));
            p.derivative_box(Group::Corridor { piece }, piece, 0, &taus, lo, hi)
                .map_err(e)?;
        }
        if let Some(v) = w.velocity_max.or(f.velocity_max) {
            p.derivative_box(Group::Velocity { piece }, piece, 1, &taus, v.map(|x| -x), v)
                .map_err(e)?;
        }
        if let Some(a) = w.acceleration_max.or(f.acceleration_max) {
            p.derivative_box(
                Group::Acceleration { piece },
                piece,
                2,
                &taus,
                a.map(|x| -x),
                a,
            )
            .map_err(e)?;
        }
        if let Some(t) = f.thrust_max {
            p.thrust_bound(piece, &taus, t, g).map_err(e)?;
        }
    }
    Ok(p)
}

/// Plans `f` with piece durations `durations`: the direct KKT path when the file only
/// uses what it supports (bit-identical to earlier releases), otherwise the host solver.
pub fn plan_with(f: &PlanFile, durations: &[f64]) -> Result<Planned> {
    if is_direct(f) {
        let trajectory = Box::new(plan_direct(f, durations)?);
        let problem = build_problem(f, durations)?;
        // The same coefficients in the host layout, for cost and violation.
        let np = durations.len();
        let mut x = vec![0.0; problem.unknowns()];
        for (p, pc) in trajectory.pieces().iter().enumerate().take(np) {
            for a in 0..3 {
                let o = problem.index(a, p, 0);
                x[o..o + 8].copy_from_slice(&monomial_to_bernstein(&pc.p[a], pc.duration));
            }
        }
        let (max_violation, worst) = problem.max_violation(&x);
        let solution = HostSolution {
            cost: problem.cost(&x),
            durations: durations.to_vec(),
            x,
            iterations: 0,
            max_violation,
            worst,
            polished: true,
        };
        return Ok(Planned {
            trajectory,
            problem,
            solution,
            solver: "direct KKT",
        });
    }
    let problem = build_problem(f, durations)?;
    let solution = problem
        .solve(&HostSettings::default())
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let trajectory = Box::new(
        solution
            .to_trajectory()
            .map_err(|e| anyhow::anyhow!("planning produced an invalid trajectory: {e}"))?,
    );
    Ok(Planned {
        trajectory,
        problem,
        solution,
        solver: "host ADMM",
    })
}

/// Plans `f` (validated first; errors are one line).
pub fn plan_mission(f: &PlanFile) -> Result<Planned> {
    validate(f)?;
    let durations = durations_of(f)?;
    plan_with(f, &durations)
}

/// Bernstein control points of a monomial piece (ascending powers in local time).
fn monomial_to_bernstein(c: &[f64; 8], dur: f64) -> [f64; 8] {
    // a_j = c_j T^j are the τ-monomial coefficients; b_k = Σ_{j≤k} C(k,j)/C(7,j) a_j.
    let binom = |n: usize, k: usize| -> f64 {
        (0..k).fold(1.0, |r, i| r * (n - i) as f64 / (i + 1) as f64)
    };
    let mut a = [0.0; 8];
    let mut s = 1.0;
    for j in 0..8 {
        a[j] = c[j] * s;
        s *= dur;
    }
    let mut b = [0.0; 8];
    for (k, bk) in b.iter_mut().enumerate() {
        *bk = (0..=k).map(|j| binom(k, j) / binom(7, j) * a[j]).sum();
    }
    b
}

/// The direct path (rest at both ends, derivatives 1–4 zero there). Not inlined: its
/// fixed-size problem (≈40 KB) stays out of the callers' frames.
fn plan_direct(f: &PlanFile, durations: &[f64]) -> Result<crate::scenario::MissionTrajectory> {
    let n = f.waypoint.len();
    let (Some(first), Some(last)) = (f.waypoint[0].position, f.waypoint[n - 1].position) else {
        bail!("the first and last waypoints need a position");
    };
    let pts: Vec<Option<Vector3<f64>>> = f.waypoint.iter().map(|w| w.position.map(v3)).collect();
    let mut p = Problem::<f64, NV, M>::new(durations).map_err(|e| anyhow::anyhow!("{e}"))?;
    let e = |e: planning::minsnap::PlanError| anyhow::anyhow!("{e}");
    p.add_continuity(f.continuity.unwrap_or(4)).map_err(e)?;
    p.rest(0, v3(first), 4).map_err(e)?;
    for (k, w) in f.waypoint.iter().enumerate().skip(1).take(n - 2) {
        if let Some(q) = pts[k] {
            p.fix(k, 0, q).map_err(e)?;
        }
        if let Some(v) = w.velocity {
            p.fix(k, 1, v3(v)).map_err(e)?;
        }
        if let Some(a) = w.acceleration {
            p.fix(k, 2, v3(a)).map_err(e)?;
        }
    }
    p.rest(n - 1, v3(last), 4).map_err(e)?;
    // The KKT factor is K² scalars (0.5 MB): factorised in place on the heap, so planning
    // needs no large stack.
    let mut kkt = Box::new(KktOf::<f64, NV, M>::UNFACTORED);
    let sol = kkt
        .factor(&p)
        .and_then(|()| kkt.solve(&p))
        .map_err(|e| anyhow::anyhow!("planning failed: {e}"))?;
    sol.to_trajectory()
        .map_err(|e| anyhow::anyhow!("planning produced an invalid trajectory: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn course_gate_is_met() {
        let f: PlanFile = toml::from_str(
            "[[waypoint]]\nposition = [0.0, 0.0, 1.0]\n\
             [[waypoint]]\nposition = [0.0, 0.5, 1.0]\nacceleration = [8.66025404, 0.0, -4.81]\nduration = 1.0\n\
             [[waypoint]]\nduration = 1.0\n\
             [[waypoint]]\nposition = [0.0, 1.0, 1.0]\nduration = 1.0\n",
        )
        .unwrap();
        let t = plan(&f).unwrap();
        let g = t.eval(1.0);
        assert!((g.pos - Vector3::new(0.0, 0.5, 1.0)).norm() < 1e-6);
        assert!((g.acc - Vector3::new(8.66025404, 0.0, -4.81)).norm() < 1e-5);
        let end = t.eval(3.0);
        assert!(end.vel.norm() < 1e-6 && (end.pos - Vector3::new(0.0, 1.0, 1.0)).norm() < 1e-6);
    }

    /// The KKT factor (K² scalars, 0.5 MB) is factorised in place on the heap: the
    /// largest plan the CLI accepts runs on a 256 KB stack (it once needed a 64 MB
    /// thread).
    #[test]
    fn plans_on_a_small_stack() {
        let text = "[[waypoint]]\nposition = [0.0, 0.0, 1.0]\n\
             [[waypoint]]\nposition = [0.0, 0.5, 1.0]\nduration = 1.0\n\
             [[waypoint]]\nposition = [0.0, 1.0, 1.0]\nduration = 1.0\n";
        let ok = std::thread::Builder::new()
            .stack_size(256 << 10)
            .spawn(move || {
                let f: PlanFile = toml::from_str(text).unwrap();
                plan(&f).is_ok()
            })
            .unwrap()
            .join()
            .unwrap();
        assert!(ok);
    }

    /// Free ends: only the given derivatives are fixed (here a velocity at each end);
    /// positions alone leave the snap cost a free cubic, which is an error.
    #[test]
    fn free_ends_fix_only_what_is_given() {
        let f: PlanFile = toml::from_str(
            "ends = \"free\"\ntotal_time = 2\n[[waypoint]]\nposition = [0.0, 0.0, 1.0]\n\
             velocity = [0.0, 0.0, 0.0]\n[[waypoint]]\nposition = [1.0, 0.0, 1.0]\n\
             velocity = [0.5, 0.0, 0.0]\n",
        )
        .unwrap();
        let t = plan(&f).unwrap();
        let end = t.eval(2.0);
        assert!((end.vel - Vector3::new(0.5, 0.0, 0.0)).norm() < 1e-9);
        assert!(
            end.acc.norm() > 0.1,
            "the end acceleration is free, not zero"
        );
    }

    #[test]
    fn bad_files_are_errors() {
        for text in [
            "[[waypoint]]\nposition = [0.0, 0.0, 1.0]\n",
            "total_time = -1\n[[waypoint]]\nposition = [0,0,1]\n[[waypoint]]\nposition = [1,0,1]\n",
            "[[waypoint]]\nposition = [0.0, 0.0, 1.0]\n[[waypoint]]\nposition = [1.0, 0.0, 1.0]\n",
            "continuity = 9\ntotal_time = 2\n[[waypoint]]\nposition = [0,0,1]\n[[waypoint]]\nposition = [1,0,1]\n",
            "samples = 1000000000\nvelocity_max = [1, 1, 1]\ntotal_time = 2\n[[waypoint]]\nposition = [0,0,1]\n[[waypoint]]\nposition = [1,0,1]\n",
            "ends = \"free\"\ntotal_time = 2\n[[waypoint]]\nposition = [0,0,1]\n[[waypoint]]\nposition = [1,0,1]\n",
        ] {
            if let Ok(f) = toml::from_str::<PlanFile>(text) {
                assert!(plan(&f).is_err(), "{text}");
            }
        }
    }
}
