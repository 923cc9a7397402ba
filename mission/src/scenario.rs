//! Mission scenarios: the reference trajectory a simulated flight follows.
//!
//! Every scenario becomes a poly4d [`Trajectory`] (the Crazyflie's on-board format), so
//! what `rfr fly` flies is exactly what could be uploaded to a real vehicle.

use anyhow::{bail, Context, Result};
use linalg::{decomp::Lu, Matrix4, Real, Vector3, Vector4};
use planning::{Piece, Trajectory};
use std::path::Path;

/// Capacity of a mission trajectory (pieces).
pub const MAX_PIECES: usize = 64;
/// A mission trajectory in f64 (the flight code evaluates it in f32 per tick).
pub type MissionTrajectory = Trajectory<f64, MAX_PIECES>;

/// Flight height of the built-in scenarios \[m\].
pub const FLIGHT_HEIGHT: f64 = 1.0;

/// The built-in scenarios, or a poly4d CSV file.
#[derive(Clone, Debug, PartialEq)]
pub enum Scenario {
    /// Hover at (0, 0, 1 m).
    Hover,
    /// Hover, then a 1 m step in x at t = 1 s.
    Step,
    /// The built-in figure-8 (see [`figure8`]).
    Figure8,
    /// A slalom through the built-in [`GATES`], planned by `rfr plan`'s minimum-snap
    /// planner (see [`gates_plan`]).
    Gates,
    /// A poly4d CSV (Crazyswarm/cflib format), flown offset to `FLIGHT_HEIGHT`
    /// if it starts on the ground.
    Csv(std::path::PathBuf),
}

impl std::str::FromStr for Scenario {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Ok(match s {
            "hover" => Scenario::Hover,
            "step" => Scenario::Step,
            "figure8" => Scenario::Figure8,
            "gates" => Scenario::Gates,
            p if p.ends_with(".csv") => Scenario::Csv(p.into()),
            other => {
                return Err(format!(
                "unknown scenario `{other}` (expected hover, step, figure8, gates or a .csv file)"
            ))
            }
        })
    }
}

impl Scenario {
    /// The command-line spelling (`--scenario` value).
    pub fn arg(&self) -> String {
        match self {
            Scenario::Hover => "hover".into(),
            Scenario::Step => "step".into(),
            Scenario::Figure8 => "figure8".into(),
            Scenario::Gates => "gates".into(),
            Scenario::Csv(p) => p.display().to_string(),
        }
    }
}

/// A reference to fly: a trajectory started at `t_start` after a hover at its start
/// point, total mission length `duration`.
#[derive(Clone, Debug)]
pub struct Mission {
    /// Trajectory (time local to the trajectory).
    pub trajectory: MissionTrajectory,
    /// Mission time at which the trajectory starts \[s\].
    pub t_start: f64,
    /// Mission length \[s\].
    pub duration: f64,
}

impl Mission {
    /// The reference at mission time `t` (clamped hover before and after).
    pub fn reference(&self, t: f64) -> planning::FlatOutput<f64> {
        self.trajectory.eval(t - self.t_start)
    }
}

/// Builds the mission of a scenario. `time_scale` > 1 slows the trajectory down.
pub fn build(scenario: &Scenario, time_scale: f64, duration: Option<f64>) -> Result<Mission> {
    if !(time_scale.is_finite() && time_scale > 0.0) {
        bail!("time scale must be a positive number, got {time_scale}");
    }
    let hover_at = |p: Vector3<f64>| -> Result<MissionTrajectory> {
        Ok(MissionTrajectory::from_pieces(&[hover_piece(p, 1.0)])?)
    };
    let (traj, t_start, default_len) = match scenario {
        Scenario::Hover => (hover_at(Vector3::new(0.0, 0.0, FLIGHT_HEIGHT))?, 0.0, 5.0),
        Scenario::Step => (step_trajectory()?, 0.0, 4.0),
        Scenario::Figure8 => {
            let t = figure8(8.0, 16)?.time_scaled(time_scale)?;
            let len = t.duration() + 2.0;
            (t, 1.0, len)
        }
        Scenario::Gates => {
            let t = gates_plan()?.time_scaled(time_scale)?;
            let len = t.duration() + 2.0;
            (t, 1.0, len)
        }
        Scenario::Csv(path) => {
            let t = load_csv(path)?.time_scaled(time_scale)?;
            let len = t.duration() + 2.0;
            (t, 1.0, len)
        }
    };
    let duration = duration.unwrap_or(default_len);
    if !(duration.is_finite() && duration > 0.0 && duration <= 600.0) {
        bail!("duration must be in (0, 600] s, got {duration}");
    }
    Ok(Mission {
        trajectory: traj,
        t_start,
        duration,
    })
}

/// A square gate the vehicle flies through: centre, heading of its normal (yaw, the
/// flight direction through it) and inner side length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gate {
    /// Centre \[m\].
    pub center: [f64; 3],
    /// Yaw of the gate's normal \[rad\].
    pub yaw: f64,
    /// Inner side length \[m\].
    pub size: f64,
}

/// The gates of the built-in slalom: three 0.5 m gates at ±0.4 m off the x axis.
pub const GATES: [Gate; 3] = [
    Gate {
        center: [1.0, 0.4, FLIGHT_HEIGHT],
        yaw: 0.0,
        size: 0.5,
    },
    Gate {
        center: [2.0, -0.4, FLIGHT_HEIGHT],
        yaw: 0.0,
        size: 0.5,
    },
    Gate {
        center: [3.0, 0.4, FLIGHT_HEIGHT],
        yaw: 0.0,
        size: 0.5,
    },
];

/// Speed through each gate of the slalom \[m/s\], along its normal.
pub const GATE_SPEED: f64 = 0.8;

/// The slalom: rest at (0, 0, 1 m), through each of [`GATES`] along its normal at
/// [`GATE_SPEED`], rest at (4, 0, 1 m); 2 s per leg, minimum snap (`crate::plan`).
pub fn gates_plan() -> Result<MissionTrajectory> {
    use crate::plan::{PlanFile, Waypoint};
    let wp = |p: [f64; 3], v: Option<[f64; 3]>| Waypoint {
        position: Some(p),
        velocity: v,
        acceleration: None,
        duration: Some(2.0),
        ..Default::default()
    };
    let mut waypoint = vec![Waypoint {
        duration: None,
        ..wp([0.0, 0.0, FLIGHT_HEIGHT], None)
    }];
    for g in &GATES {
        let (s, c) = g.yaw.sin_cos();
        waypoint.push(wp(g.center, Some([GATE_SPEED * c, GATE_SPEED * s, 0.0])));
    }
    waypoint.push(wp([4.0, 0.0, FLIGHT_HEIGHT], None));
    crate::plan::plan(&PlanFile {
        total_time: None,
        continuity: None,
        waypoint,
        ..Default::default()
    })
}

/// The gates a scenario flies through (empty for all but [`Scenario::Gates`]).
pub fn gates_of(s: &Scenario) -> &'static [Gate] {
    match s {
        Scenario::Gates => &GATES,
        _ => &[],
    }
}

/// Reads a poly4d CSV; a trajectory starting below 0.2 m is lifted by `FLIGHT_HEIGHT`
/// (the public figure-8 starts at the origin and was flown offset).
pub fn load_csv(path: &Path) -> Result<MissionTrajectory> {
    let t: MissionTrajectory = planning::csv::read_csv_file(path)
        .with_context(|| format!("cannot read trajectory {}", path.display()))?;
    let (p0, _) = t.start();
    if p0.z() < 0.2 {
        Ok(t.translated(&Vector3::new(0.0, 0.0, FLIGHT_HEIGHT), 0.0)?)
    } else {
        Ok(t)
    }
}

/// A 1 m step: hover at x = 0 for 1 s, then the reference jumps to x = 1 m.
fn step_trajectory() -> Result<MissionTrajectory> {
    let a = hover_piece(Vector3::new(0.0, 0.0, FLIGHT_HEIGHT), 1.0);
    let b = hover_piece(Vector3::new(1.0, 0.0, FLIGHT_HEIGHT), 1.0);
    Ok(MissionTrajectory::from_pieces(&[a, b])?)
}

/// A piece standing still at `p` (yaw 0) for `duration` seconds.
pub fn hover_piece(p: Vector3<f64>, duration: f64) -> Piece<f64> {
    let mut c = [[0.0; 8]; 4];
    for axis in 0..3 {
        c[axis][0] = p[axis];
    }
    Piece::new(c, duration)
}

/// Smoothstep of degree 7, `σ(s) = 35s⁴ − 84s⁵ + 70s⁶ − 20s⁷`, and its first three
/// derivatives; σ', σ'', σ''' vanish at s = 0 and s = 1.
fn smoothstep7(s: f64) -> [f64; 4] {
    let s = s.clamp(0.0, 1.0);
    let (s2, s3) = (s * s, s * s * s);
    [
        s2 * s2 * (35.0 - 84.0 * s + 70.0 * s2 - 20.0 * s3),
        s3 * (140.0 - 420.0 * s + 420.0 * s2 - 140.0 * s3),
        s2 * (420.0 - 1680.0 * s + 2100.0 * s2 - 840.0 * s3),
        s * (840.0 - 5040.0 * s + 8400.0 * s2 - 4200.0 * s3),
    ]
}

/// `a·sin(k φ(t))` and its first three time derivatives (Faà di Bruno) for the phase
/// `φ = 2π σ(t/T)`.
fn sin_phase(a: f64, k: f64, t: f64, total: f64) -> [f64; 4] {
    let s = smoothstep7(t / total);
    let w = 2.0 * core::f64::consts::PI * k;
    let (p, p1, p2, p3) = (
        w * s[0],
        w * s[1] / total,
        w * s[2] / (total * total),
        w * s[3] / (total * total * total),
    );
    let (sn, cs) = p.sin_cos();
    [
        a * sn,
        a * cs * p1,
        a * (-sn * p1 * p1 + cs * p2),
        a * (-cs * p1 * p1 * p1 - 3.0 * sn * p1 * p2 + cs * p3),
    ]
}

/// The built-in figure-8: the Gerono lemniscate `x = sin φ`, `y = ½ sin 2φ` (1 m × 0.5 m
/// half-widths, like the classic Crazyswarm figure-8) at `FLIGHT_HEIGHT`, with the phase
/// `φ = 2π σ(t/T)` eased in and out so it starts and ends at rest, sampled into `pieces`
/// degree-7 Hermite pieces (position through jerk match the curve at every knot, so the
/// result is C³ and within ~1e-6 m of the curve for 16 pieces).
pub fn figure8(total: f64, pieces: usize) -> Result<MissionTrajectory> {
    if pieces == 0 || pieces > MAX_PIECES || !total.is_finite() || total <= 0.0 {
        bail!("figure-8 needs 1..={MAX_PIECES} pieces and a positive duration");
    }
    let h = total / pieces as f64;
    let knot = |t: f64| -> [[f64; 4]; 3] {
        [
            sin_phase(1.0, 1.0, t, total),
            sin_phase(0.5, 2.0, t, total),
            [FLIGHT_HEIGHT, 0.0, 0.0, 0.0],
        ]
    };
    let mut out = MissionTrajectory::new();
    for i in 0..pieces {
        let (a, b) = (knot(i as f64 * h), knot((i + 1) as f64 * h));
        let mut piece = hover_piece(Vector3::zeros(), h);
        for axis in 0..3 {
            piece.p[axis] = hermite7(&a[axis], &b[axis], h)?;
        }
        out.push(piece)?;
    }
    Ok(out)
}

/// Degree-7 polynomial (ascending powers, local time) with value and derivatives 1–3
/// equal to `y0` at 0 and `y1` at `h`.
fn hermite7(y0: &[f64; 4], y1: &[f64; 4], h: f64) -> Result<[f64; 8]> {
    let fact = [1.0, 1.0, 2.0, 6.0];
    let mut c = [0.0; 8];
    for d in 0..4 {
        c[d] = y0[d] / fact[d];
    }
    // d-th derivative of τ^k at τ = h: k!/(k−d)! h^(k−d).
    let dk = |k: usize, d: usize| -> f64 {
        if k < d {
            return 0.0;
        }
        let mut f = 1.0;
        for j in 0..d {
            f *= (k - j) as f64;
        }
        f * h.powi((k - d) as i32)
    };
    let m = Matrix4::from_fn(|d, j| dk(j + 4, d));
    let rhs = Vector4::from_fn(|d, _| {
        let mut r = y1[d];
        for k in 0..4 {
            r -= c[k] * dk(k, d);
        }
        r
    });
    let lu = Lu::new(&m).context("singular Hermite system (piece duration too small)")?;
    let x = lu.solve(&rhs);
    for j in 0..4 {
        c[4 + j] = x[j];
    }
    if !c.iter().all(|v| Real::is_finite(*v)) {
        bail!("non-finite Hermite coefficients");
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figure8_matches_the_curve_and_is_smooth() {
        let total = 8.0;
        let t = figure8(total, 16).unwrap();
        assert!((t.duration() - total).abs() < 1e-12);
        let mut worst = 0.0f64;
        for i in 0..=800 {
            let tt = i as f64 * total / 800.0;
            let r = t.eval(tt);
            let x = sin_phase(1.0, 1.0, tt, total);
            let y = sin_phase(0.5, 2.0, tt, total);
            worst = worst
                .max((r.pos.x() - x[0]).abs())
                .max((r.pos.y() - y[0]).abs())
                .max((r.vel.x() - x[1]).abs());
        }
        // Hermite interpolation error of degree 7 on h = 0.5 s pieces: O(h⁸ f⁽⁸⁾).
        assert!(worst < 1e-4, "worst deviation {worst}");
        let end = t.eval(total);
        assert!(end.pos.x().abs() < 1e-9 && end.vel.norm() < 1e-9);
    }

    #[test]
    fn bad_arguments_are_errors() {
        assert!(build(&Scenario::Figure8, 0.0, None).is_err());
        assert!(build(&Scenario::Hover, 1.0, Some(-1.0)).is_err());
        assert!("nonsense".parse::<Scenario>().is_err());
    }

    #[test]
    fn the_slalom_passes_every_gate_along_its_normal() {
        let t = gates_plan().unwrap();
        for (k, g) in GATES.iter().enumerate() {
            let r = t.eval(2.0 * (k + 1) as f64);
            let c = Vector3::new(g.center[0], g.center[1], g.center[2]);
            assert!((r.pos - c).norm() < 1e-6, "gate {k}: {:?}", r.pos);
            let dir = Vector3::new(g.yaw.cos(), g.yaw.sin(), 0.0);
            assert!(
                (r.vel - dir * GATE_SPEED).norm() < 1e-6,
                "gate {k}: {:?}",
                r.vel
            );
        }
        assert!(t.eval(t.duration()).vel.norm() < 1e-6);
    }
}
