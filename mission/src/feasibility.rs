//! Dynamic feasibility of a planned trajectory: through the flatness map
//! (`planning::flat_state`) and the Crazyflie mixer, every millisecond of the
//! trajectory is checked against the per-motor thrust range, a body-rate limit and a
//! tilt limit; [`feasible_scale`] finds the shortest uniform time scaling (re-planned,
//! so boxes, bounds and gate directions hold at the new timing) that keeps a margin.
//!
//! Margins are fractions: a motor's is min(f, f_max − f)/f_max (0 at either end of its
//! range), the rate's 1 − ‖ω‖/ω_max, the tilt's 1 − tilt/tilt_max. The worst margin is
//! the smallest of them over the samples. Limits: nominal (flatness) inputs only — no
//! tracking error, no motor dynamics; yaw is whatever the trajectory says (0 here).

use crate::closed_loop::controller_params;
use crate::plan::{PlanFile, Planned};
use crate::scenario::MissionTrajectory;
use anyhow::{bail, Result};
use planning::{flat_state, Vehicle};

/// Sample period of the check \[s\] (the controller's 1 kHz).
pub const CHECK_DT: f64 = 1e-3;

/// The vehicle limits and the margin to keep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Body-rate limit ‖ω‖ \[rad/s\].
    pub max_rate: f64,
    /// Tilt limit (angle of body z from vertical) \[deg\].
    pub max_tilt_deg: f64,
    /// Margin the feasible timing keeps on every quantity (fraction, 0 … 0.5).
    pub margin: f64,
}

impl Default for Limits {
    /// 20 rad/s, the controller's tilt clamp (`control::Params::max_tilt_tan` of
    /// `rfr fly`'s controller: 60°, beyond which the commanded force is clipped and the
    /// trajectory is not tracked), margin 0.05.
    fn default() -> Self {
        Self {
            max_rate: 20.0,
            max_tilt_deg: controller_max_tilt_deg(),
            margin: 0.05,
        }
    }
}

/// The tilt at which `rfr fly`'s controller clamps the commanded force \[deg\].
pub fn controller_max_tilt_deg() -> f64 {
    controller_params::<f64>().max_tilt_tan.atan().to_degrees()
}

/// What limits the margin.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Limiter {
    /// Motor (1-based, M1..M4) near its maximum force.
    MotorHigh(usize),
    /// Motor near zero force.
    MotorLow(usize),
    /// Body rate.
    Rate,
    /// Tilt.
    Tilt,
}

impl core::fmt::Display for Limiter {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Limiter::MotorHigh(m) => write!(f, "motor M{m} at its maximum"),
            Limiter::MotorLow(m) => write!(f, "motor M{m} near zero thrust"),
            Limiter::Rate => write!(f, "body rate"),
            Limiter::Tilt => write!(f, "tilt"),
        }
    }
}

/// The result of a check.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Feasibility {
    /// Smallest margin over the trajectory (negative: a limit is exceeded).
    pub worst: f64,
    /// What sets it.
    pub limiter: Limiter,
    /// When \[s\].
    pub t: f64,
    /// In which segment (piece).
    pub piece: usize,
    /// Largest motor force over the trajectory \[N\].
    pub max_motor_force: f64,
    /// Smallest motor force \[N\].
    pub min_motor_force: f64,
    /// Largest body rate \[rad/s\].
    pub max_rate: f64,
    /// Largest tilt \[deg\].
    pub max_tilt_deg: f64,
}

impl Feasibility {
    /// True when every margin is at least `margin`.
    pub fn flyable(&self, margin: f64) -> bool {
        self.worst >= margin
    }
}

/// The vehicle of `rfr fly` (the simulator's default Crazyflie 2.1).
pub fn default_vehicle() -> Vehicle<f64> {
    Vehicle::crazyflie21_logging()
}

/// Checks `traj` every [`CHECK_DT`] and at its end.
pub fn check(traj: &MissionTrajectory, vehicle: &Vehicle<f64>, limits: &Limits) -> Feasibility {
    let fmax = vehicle.motor_max_force();
    let dur = traj.duration();
    let n = (dur / CHECK_DT).ceil() as usize;
    let mut out = Feasibility {
        worst: f64::INFINITY,
        limiter: Limiter::Tilt,
        t: 0.0,
        piece: 0,
        max_motor_force: f64::NEG_INFINITY,
        min_motor_force: f64::INFINITY,
        max_rate: 0.0,
        max_tilt_deg: 0.0,
    };
    for k in 0..=n {
        let t = (k as f64 * CHECK_DT).min(dur);
        let s = flat_state(vehicle, &traj.eval(t));
        let mut cands = [(0.0, Limiter::Tilt); 10];
        for (i, &f) in s.motor_forces.iter().enumerate() {
            cands[2 * i] = ((fmax - f) / fmax, Limiter::MotorHigh(i + 1));
            cands[2 * i + 1] = (f / fmax, Limiter::MotorLow(i + 1));
            out.max_motor_force = out.max_motor_force.max(f);
            out.min_motor_force = out.min_motor_force.min(f);
        }
        let rate = s.omega.norm();
        let tilt = s.rotation[(2, 2)].clamp(-1.0, 1.0).acos().to_degrees();
        out.max_rate = out.max_rate.max(rate);
        out.max_tilt_deg = out.max_tilt_deg.max(tilt);
        cands[8] = (1.0 - rate / limits.max_rate, Limiter::Rate);
        cands[9] = (1.0 - tilt / limits.max_tilt_deg, Limiter::Tilt);
        for (m, what) in cands {
            if m < out.worst || m.is_nan() {
                out.worst = if m.is_nan() { f64::NEG_INFINITY } else { m };
                out.limiter = what;
                out.t = t;
                out.piece = piece_at(traj, t);
            }
        }
    }
    out
}

fn piece_at(traj: &MissionTrajectory, t: f64) -> usize {
    let mut t0 = 0.0;
    for (i, p) in traj.pieces().iter().enumerate() {
        t0 += p.duration;
        if t <= t0 {
            return i;
        }
    }
    traj.len().saturating_sub(1)
}

/// The shortest uniform time scaling s (durations × s, re-planned at each s) whose
/// trajectory keeps `limits.margin`, to 0.1 %, searched in [1/8, 8] by bracketing and
/// bisection (assumes the margin grows with s near the answer). Returns s, the plan and
/// its check.
pub fn feasible_scale(
    f: &PlanFile,
    durations: &[f64],
    vehicle: &Vehicle<f64>,
    limits: &Limits,
) -> Result<(f64, Planned, Feasibility)> {
    let eval = |s: f64| -> Result<(Planned, Feasibility)> {
        let d: Vec<f64> = durations.iter().map(|v| v * s).collect();
        let p = crate::plan::plan_with(f, &d)?;
        let c = check(&p.trajectory, vehicle, limits);
        Ok((p, c))
    };
    let ok = |r: &Result<(Planned, Feasibility)>| {
        r.as_ref().is_ok_and(|(_, c)| c.flyable(limits.margin))
    };
    let (mut lo, mut hi);
    let mut best;
    let first = eval(1.0);
    if ok(&first) {
        hi = 1.0;
        best = first?;
        lo = 1.0;
        loop {
            lo /= 1.25;
            if lo < 0.125 {
                break;
            }
            let r = eval(lo);
            if !ok(&r) {
                break;
            }
            hi = lo;
            best = r?;
        }
    } else {
        lo = 1.0;
        hi = 1.0;
        loop {
            hi *= 1.25;
            if hi > 8.0 {
                bail!(
                    "no flyable timing up to 8× the given durations with margin {}",
                    limits.margin
                );
            }
            let r = eval(hi);
            if ok(&r) {
                best = r?;
                break;
            }
            lo = hi;
        }
    }
    while hi - lo > 1e-3 * hi {
        let mid = 0.5 * (lo + hi);
        let r = eval(mid);
        if ok(&r) {
            hi = mid;
            best = r?;
        } else {
            lo = mid;
        }
    }
    Ok((hi, best.0, best.1))
}
