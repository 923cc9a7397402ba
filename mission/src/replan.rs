//! On-board re-planning of the gates scenario: the firmware plans the slalom itself
//! (`firmware::app::planner`, through the C ABI on the host or in the SIL image), gate
//! moves measured during the flight ([`GateShift`]) are announced to it, and
//! [`gate_passages`] measures where the vehicle crosses each gate's plane.
//!
//! The lab set-up: the estimator fuses motion-capture positions instead of flow (flow's
//! drift of several cm would hide the planner). The flight's samples carry the on-board
//! plan's setpoints as their reference (so tracking is measured against what the vehicle
//! was asked to fly); the crash check during the flight uses the host's static plan.
//! Cannot: other scenarios than `gates`, time scales other than 1.

use crate::firmware_abi::{AbiFlightCode, OnBoardPlanning};
use crate::flight::{fly_with, Flight, FlightConfig, SIM_DT};
use crate::scenario::{Gate, Mission, GATES};
use anyhow::{bail, Result};
use firmware::app::planner;

/// A gate's measured centre differs from the planned one by `delta`, announced to the
/// vehicle at mission time `at`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GateShift {
    /// Gate index (0 … 2, in flight order).
    pub gate: usize,
    /// Offset of the measured centre from the planned one \[m\].
    pub delta: [f64; 3],
    /// Mission time of the announcement \[s\]; `None`: [`GateShift::default_time`].
    pub at: Option<f64>,
}

/// Ticks from an announcement to the switch onto the re-planned trajectory.
pub const LATENCY_TICKS: u32 = planner::LATENCY_TICKS;

/// Seconds before a gate's planned passage at which its move is announced by default.
pub const DEFAULT_LEAD_S: f64 = 1.5;

impl GateShift {
    /// The default announcement time: [`DEFAULT_LEAD_S`] before the gate's planned passage.
    pub fn default_time(gate: usize) -> f64 {
        passage_time(gate) - DEFAULT_LEAD_S
    }

    /// The announcement's mission time \[s\].
    pub fn time(&self) -> f64 {
        self.at.unwrap_or_else(|| Self::default_time(self.gate))
    }

    /// The tick after which the move is announced.
    pub fn tick(&self) -> u32 {
        (self.time() / SIM_DT).round() as u32
    }

    /// The measured centre \[m\].
    pub fn center(&self) -> [f64; 3] {
        let c = GATES[self.gate.min(GATES.len() - 1)].center;
        core::array::from_fn(|i| c[i] + self.delta[i])
    }
}

/// Mission time of gate `k`'s planned passage \[s\].
pub fn passage_time(gate: usize) -> f64 {
    (f64::from(planner::T_START_TICKS) * SIM_DT) + f64::from(planner::LEG_S) * (gate as f64 + 1.0)
}

impl std::str::FromStr for GateShift {
    type Err = String;
    /// `K:dx,dy,dz[@t]` (gate index, offset in m, announcement time in s).
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("gate shift `{s}`: expected K:dx,dy,dz[@t] (gate 0–2, m, s)");
        let (k, rest) = s.split_once(':').ok_or_else(bad)?;
        let gate: usize = k.trim().parse().map_err(|_| bad())?;
        if gate >= GATES.len() {
            return Err(format!("gate shift `{s}`: gate must be 0, 1 or 2"));
        }
        let (d, at) = match rest.split_once('@') {
            Some((d, t)) => (d, Some(t.trim().parse::<f64>().map_err(|_| bad())?)),
            None => (rest, None),
        };
        let v: Vec<f64> = d
            .split(',')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| bad())?;
        let [dx, dy, dz] = v[..] else {
            return Err(bad());
        };
        let delta = [dx, dy, dz];
        if !delta.iter().all(|v| v.is_finite() && v.abs() <= 0.5) {
            return Err(format!("gate shift `{s}`: offsets must be within ±0.5 m"));
        }
        if at.is_some_and(|t| !(t.is_finite() && t >= 0.0)) {
            return Err(format!("gate shift `{s}`: the time must be ≥ 0 s"));
        }
        Ok(Self { gate, delta, at })
    }
}

/// The announcements of `shifts` for the flight code.
pub fn planning(shifts: &[GateShift]) -> OnBoardPlanning {
    let mut announcements: Vec<(u32, u32, [f32; 3])> = shifts
        .iter()
        .map(|s| (s.tick(), s.gate as u32, s.center().map(|v| v as f32)))
        .collect();
    announcements.sort_by_key(|a| a.0);
    OnBoardPlanning { announcements }
}

/// The gates as the vehicle should meet them: the built-in ones, moved by `shifts`.
pub fn moved_gates(shifts: &[GateShift]) -> [Gate; 3] {
    let mut g = GATES;
    for s in shifts {
        g[s.gate].center = s.center();
    }
    g
}

/// Flies the gates `mission` with on-board planning through the firmware's C ABI on the
/// host (`sil` false) or on the STM32F405 image (`sil` true), announcing `shifts`.
///
/// # Errors
/// As [`crate::flight::fly_with`]; the on-board planner refusing a move ends the flight
/// with an error naming the tick.
pub fn fly_replanned(
    mission: &Mission,
    config: &FlightConfig,
    sil: bool,
    shifts: &[GateShift],
) -> Result<(Flight, u32)> {
    if (mission.t_start - f64::from(planner::T_START_TICKS) * SIM_DT).abs() > 1e-12 {
        bail!("on-board planning flies the gates scenario only");
    }
    let plan = planning(shifts);
    let ticks = (mission.duration / SIM_DT).round() as u32;
    let reference = crate::firmware_abi::onboard_setpoints(&plan, ticks)?;
    let (mut f, stack) = fly_code(mission, config, sil, plan)?;
    for s in &mut f.samples {
        if let Some([p, v]) = reference.get((s.t / SIM_DT).round() as usize) {
            s.p_ref = *p;
            s.v_ref = *v;
        }
    }
    // Tracking against the on-board plan (the estimates do not depend on the reference).
    let n = f.samples.len().max(1) as f64;
    let (mut sq, mut max, mut ctrl) = (0.0f64, 0.0f64, 0.0f64);
    for s in &f.samples {
        let e = (s.x.position - s.p_ref).norm();
        sq += e * e;
        max = max.max(e);
        ctrl += (s.p_est - s.p_ref).norm_squared();
    }
    f.summary.tracking_rms = (sq / n).sqrt();
    f.summary.tracking_max = max;
    f.summary.control_rms = (ctrl / n).sqrt();
    Ok((f, stack))
}

fn fly_code(
    mission: &Mission,
    config: &FlightConfig,
    sil: bool,
    plan: OnBoardPlanning,
) -> Result<(Flight, u32)> {
    if sil {
        let opts = crate::sil::SilOptions::from_env();
        let mut code = None;
        let f = fly_with(mission, config, |x0| {
            Ok(code.insert(crate::sil::SilFlightCode::with_planning(
                config, x0, &opts, plan,
            )?))
        })?;
        let stack = code.map_or(0, |c| c.stack_high_water());
        Ok((f, stack))
    } else {
        let f = fly_with(mission, config, |x0| {
            AbiFlightCode::with_planning(config, x0, plan)
        })?;
        Ok((f, 0))
    }
}

/// Where the vehicle crossed a gate's plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GatePassage {
    /// Gate index.
    pub gate: usize,
    /// Mission time of the crossing \[s\].
    pub t: f64,
    /// Distance of the crossing point from the gate's centre \[m\].
    pub offset: f64,
    /// Angle between the vehicle's velocity and the gate's normal \[deg\].
    pub angle_deg: f64,
}

/// The first crossing of each gate's plane (along its normal, in the normal's direction)
/// by the true state of `flight`, linearly interpolated between samples; `None` for a
/// gate never crossed.
pub fn gate_passages(flight: &Flight, gates: &[Gate]) -> Vec<Option<GatePassage>> {
    gates
        .iter()
        .enumerate()
        .map(|(k, g)| {
            let (s, c) = g.yaw.sin_cos();
            let n = linalg::Vector3::new(c, s, 0.0);
            let centre = linalg::Vector3::new(g.center[0], g.center[1], g.center[2]);
            let side = |p: &linalg::Vector3<f64>| (*p - centre).dot(&n);
            flight.samples.windows(2).find_map(|w| {
                let (a, b) = (side(&w[0].x.position), side(&w[1].x.position));
                if !(a < 0.0 && b >= 0.0) {
                    return None;
                }
                let u = a / (a - b);
                let p = w[0].x.position + (w[1].x.position - w[0].x.position) * u;
                let v = w[0].x.velocity + (w[1].x.velocity - w[0].x.velocity) * u;
                let along = v.dot(&n);
                let across = (v - n * along).norm();
                Some(GatePassage {
                    gate: k,
                    t: w[0].t + (w[1].t - w[0].t) * u,
                    offset: (p - centre).norm(),
                    angle_deg: across.atan2(along).to_degrees(),
                })
            })
        })
        .collect()
}
