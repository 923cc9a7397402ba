//! `rfr plan`: waypoints and gates from a TOML file → a minimum-snap trajectory
//! (equality-constrained, solved through the pre-factored KKT system of
//! `planning::minsnap`) → a poly4d CSV ready for upload.
//!
//! File format (SI units):
//!
//! ```toml
//! total_time = 3.0          # seconds; split by planning::minsnap::allocate_durations
//! continuity = 4            # derivatives kept continuous at knots (default 4: snap)
//! [[waypoint]]
//! position = [0.0, 0.0, 1.0]      # first and last waypoints are rest points
//! [[waypoint]]
//! position = [0.0, 0.5, 1.0]
//! acceleration = [8.66025404, 0.0, -4.81]   # optional: a 60° tilt at this gate
//! velocity = [0.0, 1.0, 0.0]                # optional
//! duration = 1.0            # optional: time from the previous waypoint
//! [[waypoint]]                   # a free knot: adds a piece, no constraint
//! duration = 1.0
//! [[waypoint]]
//! position = [0.0, 1.0, 1.0]
//! duration = 1.0
//! ```
//!
//! Corridors and bounds (inequalities) are the generated ADMM solver's and are not
//! reachable from this file yet.

use anyhow::{bail, Context, Result};
use linalg::Vector3;
use planning::minsnap::{allocate_durations, KktSolver, Problem};
use serde::Deserialize;
use std::path::Path;

/// Maximum pieces of a planned trajectory.
pub const MAX_PIECES: usize = 12;
const NV: usize = 8 * MAX_PIECES;
const M: usize = 160;
const K: usize = NV + M;

/// One waypoint of the plan file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Position \[m\]; may be omitted on an interior knot (a free knot that only adds a
    /// piece, which gives the optimiser room), then every waypoint needs a duration.
    pub position: Option<[f64; 3]>,
    /// Velocity \[m/s\] at the waypoint (optional).
    pub velocity: Option<[f64; 3]>,
    /// Acceleration \[m/s²\] at the waypoint (optional; fixes the tilt through flatness).
    pub acceleration: Option<[f64; 3]>,
    /// Time from the previous waypoint \[s\] (optional; all or none).
    pub duration: Option<f64>,
}

/// The plan file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanFile {
    /// Total time \[s\] when the waypoints carry no durations.
    pub total_time: Option<f64>,
    /// Continuity order at interior knots (default 4, through snap; at most 6).
    pub continuity: Option<usize>,
    /// Waypoints in order (at least two).
    pub waypoint: Vec<Waypoint>,
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

/// Reads and plans a plan file.
pub fn plan_file(path: &Path) -> Result<crate::scenario::MissionTrajectory> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let f: PlanFile =
        toml::from_str(&text).with_context(|| format!("invalid plan file {}", path.display()))?;
    plan(&f)
}

/// Plans the waypoints of `f` (rest at both ends, derivatives 1–4 zero there).
pub fn plan(f: &PlanFile) -> Result<crate::scenario::MissionTrajectory> {
    let n = f.waypoint.len();
    if n < 2 {
        bail!("a plan needs at least two waypoints, got {n}");
    }
    if n - 1 > MAX_PIECES {
        bail!(
            "at most {} waypoints are supported, got {n}",
            MAX_PIECES + 1
        );
    }
    let (Some(first), Some(last)) = (f.waypoint[0].position, f.waypoint[n - 1].position) else {
        bail!("the first and last waypoints need a position");
    };
    let pts: Vec<Option<Vector3<f64>>> = f.waypoint.iter().map(|w| w.position.map(v3)).collect();
    if !pts.iter().flatten().all(|p| p.is_finite()) {
        bail!("waypoint positions must be finite");
    }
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
    let mut p = Problem::<f64, NV, M>::new(&durations).map_err(|e| anyhow::anyhow!("{e}"))?;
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
    let mut kkt = Box::new(KktSolver::<f64, K>::UNFACTORED);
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

    #[test]
    fn bad_files_are_errors() {
        for text in [
            "[[waypoint]]\nposition = [0.0, 0.0, 1.0]\n",
            "total_time = -1\n[[waypoint]]\nposition = [0,0,1]\n[[waypoint]]\nposition = [1,0,1]\n",
            "[[waypoint]]\nposition = [0.0, 0.0, 1.0]\n[[waypoint]]\nposition = [1.0, 0.0, 1.0]\n",
            "continuity = 9\ntotal_time = 2\n[[waypoint]]\nposition = [0,0,1]\n[[waypoint]]\nposition = [1,0,1]\n",
        ] {
            if let Ok(f) = toml::from_str::<PlanFile>(text) {
                assert!(plan(&f).is_err(), "{text}");
            }
        }
    }
}
