//! The on-board planner of the gates mission (feature `replan`): planning the mission,
//! re-planning after a gate announcement (the solve of the planner task), and the
//! per-tick setpoint evaluation (which runs in the stabilizer tick).

use crate::Bench;
use core::hint::black_box;
use firmware::abi::RfrSetpoint;
use firmware::app::planner::{self, RUN_REPLANNED, T_START_TICKS};

/// Announcements (tick, gate, offset in y) spread over the flight: each a moved gate
/// still ahead of the switch tick.
const CASES: [(u32, u32, f32); 8] = [
    (T_START_TICKS + 100, 0, 0.05),
    (T_START_TICKS + 900, 0, -0.08),
    (T_START_TICKS + 1500, 1, 0.1),
    (T_START_TICKS + 2500, 1, -0.05),
    (T_START_TICKS + 3300, 1, 0.02),
    (T_START_TICKS + 4200, 2, 0.1),
    (T_START_TICKS + 5000, 2, -0.1),
    (T_START_TICKS + 5500, 2, 0.03),
];

/// The three components; false if a plan failed.
pub fn replan() -> bool {
    let mut ok = true;
    let mut b = Bench::new("planning/rfr/replan_init");
    for _ in 0..2 {
        b.call(&mut || ok &= black_box(planner::planner_init()));
    }
    b.finish(format_args!(""));

    let mut sp = RfrSetpoint::default();
    let mut b = Bench::new("planning/rfr/replan_gate");
    for (tick, gate, dy) in CASES {
        ok &= planner::planner_init();
        ok &= planner::planner_setpoint(&mut sp, tick);
        let g = planner::GATES[gate as usize];
        b.call(&mut || {
            ok &= planner::planner_gate(gate, g[0], g[1] + dy, g[2]);
            ok &= black_box(planner::planner_run()) == RUN_REPLANNED;
        });
    }
    b.finish(format_args!(""));

    ok &= planner::planner_init();
    let mut b = Bench::new("planning/rfr/replan_setpoint");
    for i in 0..16u32 {
        let tick = T_START_TICKS + 37 + 523 * i;
        b.call(&mut || ok &= planner::planner_setpoint(black_box(&mut sp), black_box(tick)));
    }
    b.finish(format_args!(""));
    ok
}
