//! The on-board planner (feature `replan`): the static plan meets every gate, a re-plan
//! keeps the setpoint continuous at the switch and meets the moved gate.

use super::fresh;
use crate::abi::*;
use crate::app::planner::{self, GATES, GATE_SPEED, LATENCY_TICKS, LEG_S, T_START_TICKS};
use crate::ffi::*;
use crate::tolerances::PLANNER_GATE;

fn setpoint(tick: u32) -> RfrSetpoint {
    let mut sp = RfrSetpoint::default();
    // SAFETY: a valid, aligned reference.
    assert!(unsafe { rfr_planner_setpoint(&mut sp, tick) });
    sp
}

fn gate_tick(k: usize) -> u32 {
    T_START_TICKS + ((k as f32 + 1.0) * LEG_S * 1000.0) as u32
}

fn near(a: &RfrVec3, b: [f32; 3], tol: f32) -> bool {
    (a.x - b[0]).abs() <= tol && (a.y - b[1]).abs() <= tol && (a.z - b[2]).abs() <= tol
}

#[test]
fn static_plan_meets_every_gate_along_x() {
    let _g = fresh();
    assert!(rfr_planner_init());
    let sp = setpoint(0);
    assert!(near(&sp.position, planner::START, PLANNER_GATE.value));
    for (k, g) in GATES.iter().enumerate() {
        let sp = setpoint(gate_tick(k));
        assert!(
            near(&sp.position, *g, PLANNER_GATE.value),
            "gate {k}: {:?}",
            sp.position
        );
        assert!(near(
            &sp.velocity,
            [GATE_SPEED, 0.0, 0.0],
            PLANNER_GATE.value
        ));
    }
    let sp = setpoint(T_START_TICKS + 9000);
    assert!(near(&sp.position, planner::END, PLANNER_GATE.value));
    assert!(near(&sp.velocity, [0.0; 3], PLANNER_GATE.value));
}

#[test]
fn replan_is_continuous_and_meets_the_moved_gate() {
    let _g = fresh();
    assert!(rfr_planner_init());
    let announce = T_START_TICKS + 2500;
    let before: Vec<RfrSetpoint> = (0..=announce + LATENCY_TICKS + 1).map(setpoint).collect();
    // Fresh plan again, the same ticks with a move of gate 1 announced at `announce`.
    assert!(rfr_planner_init());
    let moved = [2.05, -0.3, 1.05];
    for t in 0..=announce {
        assert_eq!(setpoint(t), before[t as usize]);
    }
    assert_eq!(rfr_planner_run(), planner::RUN_IDLE);
    assert!(rfr_planner_gate(1, moved[0], moved[1], moved[2]));
    assert_eq!(rfr_planner_run(), planner::RUN_REPLANNED);
    let switch = announce + LATENCY_TICKS;
    // The old plan until the switch tick.
    for t in announce + 1..switch {
        assert_eq!(setpoint(t), before[t as usize]);
    }
    let a = setpoint(switch);
    let b = &before[switch as usize];
    for (x, y) in [
        (&a.position, &b.position),
        (&a.velocity, &b.velocity),
        (&a.acceleration, &b.acceleration),
        (&a.jerk, &b.jerk),
    ] {
        assert!(
            near(x, [y.x, y.y, y.z], PLANNER_GATE.value),
            "{x:?} vs {y:?}"
        );
    }
    let sp = setpoint(gate_tick(1));
    assert!(
        near(&sp.position, moved, PLANNER_GATE.value),
        "{:?}",
        sp.position
    );
    assert!(near(
        &sp.velocity,
        [GATE_SPEED, 0.0, 0.0],
        PLANNER_GATE.value
    ));
    let sp = setpoint(gate_tick(2));
    assert!(
        near(&sp.position, GATES[2], PLANNER_GATE.value),
        "{:?}",
        sp.position
    );
}

#[test]
fn bad_announcements_are_ignored() {
    let _g = fresh();
    assert!(!rfr_planner_gate(0, 1.0, 0.4, 1.0));
    assert_eq!(rfr_planner_run(), planner::RUN_NOT_READY);
    assert!(rfr_planner_init());
    assert!(!rfr_planner_gate(3, 1.0, 0.4, 1.0));
    assert!(!rfr_planner_gate(0, f32::NAN, 0.4, 1.0));
    // Gate 0 is reached at trajectory time 2 s: too late 1.8 s in.
    let _ = setpoint(T_START_TICKS + 1800);
    assert!(rfr_planner_gate(0, 1.0, 0.5, 1.0));
    assert_eq!(rfr_planner_run(), planner::RUN_TOO_LATE);
    // A passed gate cannot be moved, even with gates ahead.
    assert!(rfr_planner_init());
    let _ = setpoint(T_START_TICKS + 2500);
    assert!(rfr_planner_gate(0, 1.0, 0.5, 1.0));
    assert_eq!(rfr_planner_run(), planner::RUN_TOO_LATE);
    // One re-plan at a time: a second move waits until the first has switched.
    assert!(rfr_planner_init());
    let _ = setpoint(T_START_TICKS + 2500);
    assert!(rfr_planner_gate(1, 2.0, -0.3, 1.0));
    assert_eq!(rfr_planner_run(), planner::RUN_REPLANNED);
    assert!(rfr_planner_gate(2, 3.0, 0.5, 1.0));
    assert_eq!(rfr_planner_run(), planner::RUN_BUSY);
    let _ = setpoint(T_START_TICKS + 2500 + LATENCY_TICKS);
    assert_eq!(rfr_planner_run(), planner::RUN_REPLANNED);
    let _ = setpoint(T_START_TICKS + 2600 + LATENCY_TICKS);
    assert!(near(
        &setpoint(gate_tick(1)).position,
        [2.0, -0.3, 1.0],
        PLANNER_GATE.value
    ));
    assert!(near(
        &setpoint(gate_tick(2)).position,
        [3.0, 0.5, 1.0],
        PLANNER_GATE.value
    ));
    // SAFETY: null is allowed.
    assert!(!unsafe { rfr_planner_setpoint(core::ptr::null_mut(), 0) });
}

#[test]
fn every_gate_can_be_moved_while_ahead() {
    let _g = fresh();
    for (tick, gate) in [
        (100u32, 0u32),
        (900, 0),
        (1500, 1),
        (2500, 1),
        (3300, 1),
        (4200, 2),
        (5000, 2),
        (5500, 2),
    ] {
        assert!(rfr_planner_init());
        let _ = setpoint(T_START_TICKS + tick);
        let g = GATES[gate as usize];
        assert!(rfr_planner_gate(gate, g[0], g[1] + 0.05, g[2]));
        assert_eq!(
            rfr_planner_run(),
            planner::RUN_REPLANNED,
            "tick {tick}, gate {gate}"
        );
        let sp = setpoint(gate_tick(gate as usize));
        assert!(
            near(&sp.position, [g[0], g[1] + 0.05, g[2]], PLANNER_GATE.value),
            "tick {tick}: {:?}",
            sp.position
        );
    }
}

#[test]
fn a_solve_that_outlasts_its_switch_tick_is_refused() {
    let _g = fresh();
    assert!(rfr_planner_init());
    let announce = T_START_TICKS + 2500;
    let switch = announce + LATENCY_TICKS;
    let before: Vec<RfrSetpoint> = (0..=switch + 1).map(setpoint).collect();
    assert!(rfr_planner_init());
    for t in 0..=announce {
        let _ = setpoint(t);
    }
    assert!(rfr_planner_gate(1, 2.05, -0.3, 1.05));
    // The stabilizer reaches the switch tick while the solve is still running.
    let mut late = Vec::new();
    let code = planner::run(|| late.extend((announce + 1..=switch).map(setpoint)));
    assert_eq!(code, planner::RUN_TOO_LATE);
    // The old plan throughout: no switch, no jump.
    assert_eq!(late[..], before[announce as usize + 1..=switch as usize]);
    assert_eq!(setpoint(switch + 1), before[switch as usize + 1]);
    assert!(near(
        &setpoint(gate_tick(1)).position,
        GATES[1],
        PLANNER_GATE.value
    ));
    // A solve that ends one tick before the switch is published.
    assert!(rfr_planner_init());
    let _ = setpoint(announce);
    assert!(rfr_planner_gate(1, 2.05, -0.3, 1.05));
    let code = planner::run(|| {
        let _ = setpoint(switch - 1);
    });
    assert_eq!(code, planner::RUN_REPLANNED);
}

#[test]
fn a_refused_move_does_not_leak_into_a_later_replan() {
    let _g = fresh();
    // Refused as too late (gate 0 at 2 s, 1.85 s at the switch).
    assert!(rfr_planner_init());
    let _ = setpoint(T_START_TICKS + 1800);
    assert!(rfr_planner_gate(0, 1.0, 0.6, 1.0));
    assert_eq!(rfr_planner_run(), planner::RUN_TOO_LATE);
    // A later re-plan (gate 0 still ahead of its switch) keeps gate 0 where it was.
    let _ = setpoint(T_START_TICKS + 1810);
    assert!(rfr_planner_gate(2, 3.0, 0.5, 1.0));
    assert_eq!(rfr_planner_run(), planner::RUN_REPLANNED);
    let _ = setpoint(T_START_TICKS + 1810 + LATENCY_TICKS);
    assert!(near(
        &setpoint(gate_tick(0)).position,
        GATES[0],
        PLANNER_GATE.value
    ));
    assert!(near(
        &setpoint(gate_tick(2)).position,
        [3.0, 0.5, 1.0],
        PLANNER_GATE.value
    ));
    // Refused as a slow solve: the same.
    assert!(rfr_planner_init());
    let _ = setpoint(T_START_TICKS + 2500);
    assert!(rfr_planner_gate(1, 2.0, -0.2, 1.0));
    let code = planner::run(|| {
        let _ = setpoint(T_START_TICKS + 2500 + LATENCY_TICKS);
    });
    assert_eq!(code, planner::RUN_TOO_LATE);
    assert!(rfr_planner_gate(2, 3.0, 0.5, 1.0));
    assert_eq!(rfr_planner_run(), planner::RUN_REPLANNED);
    let _ = setpoint(T_START_TICKS + 2600 + LATENCY_TICKS);
    assert!(near(
        &setpoint(gate_tick(1)).position,
        GATES[1],
        PLANNER_GATE.value
    ));
    assert!(near(
        &setpoint(gate_tick(2)).position,
        [3.0, 0.5, 1.0],
        PLANNER_GATE.value
    ));
}
