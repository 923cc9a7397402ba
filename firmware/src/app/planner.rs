//! On-board planning of the gates mission (feature `replan`): the minimum-snap slalom
//! through three gates, planned and re-planned on the vehicle in f32 with
//! `planning::minsnap` (equality-constrained, one factored KKT solve), and evaluated each
//! tick into the controller's full-state setpoint (position, velocity, acceleration, jerk:
//! the derivatives the controller's flatness feed-forward uses).
//!
//! The mission is the host's `gates` scenario: rest at `START`, through each of
//! `GATES` along +x at `GATE_SPEED`, rest at `END`, `LEG_S` per leg, continuity
//! through snap, flown from tick `T_START_TICKS` (a hover before).
//!
//! A measured gate position (`planner_gate`) is re-planned by `planner_run`: it solves the remaining trajectory from the planned
//! state (position … snap) at the switch tick, `LATENCY_TICKS` after the announcement,
//! through the gates still ahead; `planner_setpoint` switches to it at that tick, so
//! the setpoint stays continuous through snap. The solve takes longer than one tick's
//! spare time, hence the latency (the instruction count is in the benchmark firmware).
//! A result whose switch tick has passed when the solve ends is refused (`RUN_TOO_LATE`),
//! and a refused move is forgotten (the accepted plan's gates stay).
//!
//! `planner_run` and `planner_setpoint` must not preempt each other: the planner's state
//! is a [`StabilizerCell`], not a lock, and today's SIL and host call them one after
//! the other. Running the solve in a lower-priority task than the stabilizer needs the
//! snapshot and the publication made critical sections, and the next plan and its
//! switch tick handed over with a Release flag the setpoint reads with Acquire.
//!
//! Cannot: move a gate less than `MIN_LEAD_S` before it is reached, re-plan again while
//! a re-plan waits for its switch (`RUN_BUSY`: the move stays pending), change the
//! durations, plan yaw (zero) or honour corridors (equalities only).

use super::StabilizerCell;
use crate::abi::*;
use linalg::Vector3;
use planning::minsnap::{KktSolver, PlanError, Problem, Solution};

/// Gates of the mission, centres \[m\] (world frame), crossed along +x.
pub const GATES: [[f32; 3]; 3] = [[1.0, 0.4, 1.0], [2.0, -0.4, 1.0], [3.0, 0.4, 1.0]];
/// Rest point before the first gate \[m\].
pub const START: [f32; 3] = [0.0, 0.0, 1.0];
/// Rest point after the last gate \[m\].
pub const END: [f32; 3] = [4.0, 0.0, 1.0];
/// Speed through each gate along +x \[m/s\].
pub const GATE_SPEED: f32 = 0.8;
/// Duration of each leg (start → gate, gate → gate, gate → end) \[s\].
pub const LEG_S: f32 = 2.0;
/// Stabilizer tick at which the trajectory starts (1 kHz; hover at [`START`] before).
pub const T_START_TICKS: u32 = 1000;
/// Ticks from a gate announcement to the switch onto the re-planned trajectory: the
/// solve's time in the spare cycles of the 1 kHz loop, with margin.
pub const LATENCY_TICKS: u32 = 50;
/// Shortest time between the switch and the moved gate \[s\].
pub const MIN_LEAD_S: f32 = 0.3;

/// Legs of the mission.
const LEGS: usize = GATES.len() + 1;
/// Decision variables per axis (8 per piece; one piece per leg).
pub const NV: usize = 8 * LEGS;
/// Constraint rows: start and end state (5 each), continuity through snap at the
/// gates (5 each), gate position and velocity (2 each).
pub const M: usize = 32;
/// KKT dimension.
pub const K: usize = NV + M;

/// [`planner_run`]'s result: nothing to do.
pub const RUN_IDLE: i32 = 0;
/// [`planner_run`]'s result: a re-planned trajectory is waiting for its switch tick.
pub const RUN_REPLANNED: i32 = 1;
/// [`planner_run`]'s result: the planner was not initialised.
pub const RUN_NOT_READY: i32 = -1;
/// [`planner_run`]'s result: the moved gate is passed or too close (the plan is kept).
pub const RUN_TOO_LATE: i32 = -2;
/// [`planner_run`]'s result: the solver failed (the plan is kept).
pub const RUN_FAILED: i32 = -3;
/// [`planner_run`]'s result: a re-plan is still waiting for its switch tick; the move
/// stays pending for a later run.
pub const RUN_BUSY: i32 = -4;

/// `i! / (i − order)!`: the factor of `t^(i − order)` in the `order`-th derivative of
/// `t^i`.
const FALLING: [[f32; 8]; 4] = [
    [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
    [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0],
    [0.0, 0.0, 2.0, 6.0, 12.0, 20.0, 30.0, 42.0],
    [0.0, 0.0, 0.0, 6.0, 24.0, 60.0, 120.0, 210.0],
];

/// A trajectory valid from trajectory time `t0` (s after [`T_START_TICKS`]): per piece
/// and axis the monomial coefficients in local time (ascending powers), so a tick's
/// setpoint is a few Horner sums.
#[derive(Clone, Debug)]
struct Plan {
    mono: [[[f32; 8]; 3]; LEGS],
    dur: [f32; LEGS],
    pieces: usize,
    t0: f32,
}

impl Plan {
    fn new(sol: &Solution<f32, NV>, t0: f32) -> Self {
        let mut plan = Self {
            mono: [[[0.0; 8]; 3]; LEGS],
            dur: [1.0; LEGS],
            pieces: sol.pieces.clamp(1, LEGS),
            t0,
        };
        let pieces = plan.pieces;
        for (p, (mono, dur)) in plan.mono.iter_mut().zip(&mut plan.dur).enumerate() {
            if p < pieces {
                (*mono, *dur) = sol.piece_monomial(p);
            }
        }
        plan
    }

    /// The piece (`< LEGS`) and local time of trajectory time `t` (clamped to the plan).
    fn locate(&self, t: f32) -> (usize, f32) {
        let mut t = (t - self.t0).max(0.0);
        let last = self.pieces.clamp(1, LEGS) - 1;
        for (p, &d) in self.dur.iter().enumerate() {
            if p >= last || t <= d {
                return (p, t.min(d));
            }
            t -= d;
        }
        (0, 0.0)
    }

    /// The `order`-th derivative (0 … 3) at trajectory time `t`.
    fn eval(&self, t: f32, order: usize) -> Vector3<f32> {
        let (p, t) = self.locate(t);
        let f = &FALLING[order.min(3)];
        let mut out = Vector3::zeros();
        for (a, c) in self.mono[p.min(LEGS - 1)].iter().enumerate() {
            let mut acc = 0.0f32;
            for i in (order..8).rev() {
                acc = acc * t + c[i] * f[i];
            }
            out[a] = acc;
        }
        out
    }

    /// Position … snap at trajectory time `t` (the state a re-plan starts from).
    fn state(&self, t: f32) -> [Vector3<f32>; 5] {
        let (p, t) = self.locate(t);
        core::array::from_fn(|order| {
            let mut out = Vector3::zeros();
            for (a, c) in self.mono[p.min(LEGS - 1)].iter().enumerate() {
                // order-th derivative: Σ_{i ≥ order} c_i · i!/(i − order)! · t^(i − order)
                let mut acc = 0.0f32;
                for i in (order..8).rev() {
                    let mut f = 1.0f32;
                    for j in 0..order {
                        f *= (i - j) as f32;
                    }
                    acc = acc * t + c[i] * f;
                }
                out[a] = acc;
            }
            out
        })
    }
}

struct State {
    ready: bool,
    active: Plan,
    next: Plan,
    /// Tick at which `next` becomes active.
    switch_tick: Option<u32>,
    gates: [[f32; 3]; 3],
    /// The gates of the last accepted plan (`active`, or `next` once it is set).
    accepted: [[f32; 3]; 3],
    /// A gate moved since the last [`planner_run`].
    pending: bool,
    /// Bit k: gate k moved since the last re-plan.
    moved: u32,
    /// The last tick a setpoint was asked for.
    tick: u32,
}

impl State {
    /// A refused re-plan: its gates go back to the accepted plan's, except those
    /// announced again since (pending for the next run).
    fn refuse(&mut self) {
        for (k, (g, a)) in self.gates.iter_mut().zip(&self.accepted).enumerate() {
            if self.moved & (1 << k) == 0 {
                *g = *a;
            }
        }
    }
}

/// No plan (all bits zero).
const EMPTY: Plan = Plan {
    mono: [[[0.0; 8]; 3]; LEGS],
    dur: [0.0; LEGS],
    pieces: 0,
    t0: 0.0,
};

/// The planner before `planner_init` (all bits zero, so the static is `.bss`).
const UNSET: State = State {
    ready: false,
    active: EMPTY,
    next: EMPTY,
    switch_tick: None,
    gates: [[0.0; 3]; 3],
    accepted: [[0.0; 3]; 3],
    pending: false,
    moved: 0,
    tick: 0,
};

static KKT: StabilizerCell<KktSolver<f32, K>> = StabilizerCell::new(KktSolver::UNFACTORED);
static PLANNER: StabilizerCell<State> = StabilizerCell::new(UNSET);

fn v3(a: [f32; 3]) -> Vector3<f32> {
    Vector3::new(a[0], a[1], a[2])
}

/// Trajectory time of stabilizer tick `tick` \[s\] (negative before the start).
pub fn trajectory_time(tick: u32) -> f32 {
    (tick as f32 - T_START_TICKS as f32) * 1e-3
}

/// Knot `i`'s trajectory time (0 = start, `LEGS` = end).
fn knot_time(i: usize) -> f32 {
    LEG_S * i as f32
}

/// The minimum-snap trajectory from trajectory time `ts`, where position … snap are
/// `from`, through the gates still ahead to the rest at [`END`].
fn solve_tail(
    kkt: &mut KktSolver<f32, K>,
    ts: f32,
    from: &[Vector3<f32>; 5],
    gates: &[[f32; 3]; 3],
) -> Result<Solution<f32, NV>, PlanError> {
    // First knot strictly after ts (1 … LEGS).
    let first = (1..=LEGS).find(|&i| knot_time(i) > ts).unwrap_or(LEGS);
    let legs = LEGS + 1 - first;
    // Pieces of n legs hold 8n coefficients for 7n + 3 rows (start and end state, snap
    // continuity, gate position and velocity): under 3 legs the first is split in two.
    let split = usize::from(legs < 3);
    let n = (legs + split).min(LEGS);
    let mut d = [1.0f32; LEGS];
    for (k, dk) in d.iter_mut().enumerate().take(n) {
        // Leg of piece k (the split first leg's two halves are pieces 0 and 1).
        let leg = k.saturating_sub(split);
        let start = if leg == 0 {
            ts
        } else {
            knot_time(first + leg - 1)
        };
        let halves = if leg == 0 && split == 1 { 2.0 } else { 1.0 };
        *dk = (knot_time(first + leg) - start) / halves;
    }
    let Some(durations) = d.get(..n) else {
        return Err(PlanError::PieceCount {
            pieces: n,
            capacity: LEGS,
        });
    };
    let mut p = Problem::<f32, NV, M>::new(durations)?;
    p.add_continuity(4)?;
    for (order, v) in from.iter().enumerate() {
        p.fix(0, order, *v)?;
    }
    // Knot `first + i` of the mission (i = 0 …) is gate `first + i - 1`, piece knot
    // `i + 1 + split` of the tail.
    for (i, g) in gates.iter().skip(first - 1).enumerate() {
        p.fix(i + 1 + split, 0, v3(*g))?;
        p.fix(i + 1 + split, 1, Vector3::new(GATE_SPEED, 0.0, 0.0))?;
    }
    p.rest(n, v3(END), 4)?;
    kkt.factor(&p)?;
    kkt.solve(&p)
}

/// Plans the mission (the gates at their nominal places) and clears any re-plan;
/// false if the solver failed. Called once before flight (it is as costly as a re-plan).
pub fn planner_init() -> bool {
    let rest = [
        v3(START),
        Vector3::zeros(),
        Vector3::zeros(),
        Vector3::zeros(),
        Vector3::zeros(),
    ];
    let sol = KKT.with(|k| solve_tail(k, 0.0, &rest, &GATES));
    PLANNER.with(|s| {
        *s = UNSET;
        let Ok(sol) = sol else {
            return false;
        };
        s.ready = true;
        s.active = Plan::new(&sol, 0.0);
        s.gates = GATES;
        s.accepted = GATES;
        true
    })
}

/// Clears the planner (for tests).
pub fn planner_reset() {
    PLANNER.with(|s| *s = UNSET);
}

/// Announces the measured centre of gate `k` (0 … 2) \[m\]; false (ignored) for a bad
/// index, a non-finite value or an uninitialised planner.
pub fn planner_gate(k: u32, x: f32, y: f32, z: f32) -> bool {
    let k = k as usize;
    if k >= GATES.len() || !(x.is_finite() && y.is_finite() && z.is_finite()) {
        return false;
    }
    PLANNER.with(|s| {
        if s.ready {
            s.gates[k] = [x, y, z];
            s.pending = true;
            s.moved |= 1 << k;
        }
        s.ready
    })
}

/// Re-plans after a gate announcement (one of the `RUN_*` values): the planner task's
/// body, to be called when no [`planner_setpoint`] can run (see the module docs).
pub fn planner_run() -> i32 {
    run(|| ())
}

/// [`planner_run`] with `during_solve` called between the solve and the publication
/// of its result (tests stand in a slow solve with it).
pub(crate) fn run(during_solve: impl FnOnce()) -> i32 {
    let snapshot = PLANNER.with(|s| {
        if !s.ready {
            return Err(RUN_NOT_READY);
        }
        if !s.pending {
            return Err(RUN_IDLE);
        }
        if s.switch_tick.is_some() {
            return Err(RUN_BUSY);
        }
        s.pending = false;
        let switch = s.tick.saturating_add(LATENCY_TICKS);
        let ts = trajectory_time(switch).max(0.0);
        // Every moved gate must still be far enough ahead of the switch.
        let moved = core::mem::take(&mut s.moved);
        let late =
            (0..GATES.len()).any(|k| moved & (1 << k) != 0 && knot_time(k + 1) - ts < MIN_LEAD_S);
        if late || ts >= knot_time(LEGS - 1) {
            s.refuse();
            return Err(RUN_TOO_LATE);
        }
        Ok((switch, ts, s.active.state(ts), s.gates))
    });
    let (switch, ts, from, gates) = match snapshot {
        Ok(snapshot) => snapshot,
        Err(code) => return code,
    };
    let sol = KKT.with(|k| solve_tail(k, ts, &from, &gates));
    during_solve();
    PLANNER.with(|s| {
        let Ok(sol) = sol else {
            s.refuse();
            return RUN_FAILED;
        };
        // A solve that outlasted its switch tick would switch late: a setpoint jump.
        if s.tick >= switch {
            s.refuse();
            return RUN_TOO_LATE;
        }
        s.next = Plan::new(&sol, ts);
        s.switch_tick = Some(switch);
        s.accepted = gates;
        RUN_REPLANNED
    })
}

/// The setpoint of stabilizer tick `tick` from the on-board plan (full state, absolute
/// position and yaw, as the commander writes it); switches to a re-planned trajectory at
/// its tick. False (setpoint untouched) when the planner is not initialised.
pub fn planner_setpoint(sp: &mut RfrSetpoint, tick: u32) -> bool {
    PLANNER.with(|s| {
        if !s.ready {
            return false;
        }
        s.tick = tick;
        if s.switch_tick.is_some_and(|t| tick >= t) {
            core::mem::swap(&mut s.active, &mut s.next);
            s.switch_tick = None;
        }
        let t = trajectory_time(tick);
        let v = |order: usize| {
            let v = s.active.eval(t, order);
            RfrVec3 {
                timestamp: tick,
                x: v[0],
                y: v[1],
                z: v[2],
            }
        };
        *sp = RfrSetpoint {
            timestamp: tick,
            attitude: RfrAttitude {
                timestamp: tick,
                ..RfrAttitude::default()
            },
            position: v(0),
            velocity: v(1),
            acceleration: v(2),
            jerk: v(3),
            mode: RfrSetpointMode {
                x: MODE_ABS,
                y: MODE_ABS,
                z: MODE_ABS,
                yaw: MODE_ABS,
                ..RfrSetpointMode::default()
            },
            ..RfrSetpoint::default()
        };
        true
    })
}
