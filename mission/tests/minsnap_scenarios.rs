//! Minimum-snap scenarios flown in the simulator: the course example (60° tilt at the
//! gate), a slalom through three windows rolled ±25°, and the figure-8 re-planned through
//! its own knots. Each: flatness reference, open-loop propagation of the flatness inputs
//! (planning's open-loop test helper) and closed loop with the Lee controller
//! (`mission::closed_loop`).
//! Closed loop must pass each gate centre within 2 cm and its required attitude within 3°.
//!
//! `RFR_PLOTS=1 cargo test -p mission --test minsnap_scenarios` also writes the figures
//! docs/planning/minsnap_<scenario>.svg.
#![allow(clippy::unwrap_used, clippy::expect_used, dead_code)]

mod common;
#[path = "../../planning/tests/common/openloop.rs"]
mod openloop;

use control::Config;
use linalg::{Quaternion, Vector3};
use mission::closed_loop::{self as harness, fly_trajectory, nominal_plant, tuned_gains};
use mission::tolerances as tol;
use planning::minsnap::{KktOf, Problem};
use planning::{flat_state, CfTrajectory, Trajectory, Vehicle};
use qp_problems::{qp_course, qp_slalom};

/// Closed-loop gate requirements of the planner (docs/planning.md).
const GATE_POS_M: f64 = 0.02;
const GATE_ATT_DEG: f64 = 3.0;
const PRELUDE: f64 = 2.0;

struct Gate {
    t: f64,
    pos: Vector3<f64>,
    /// Required thrust direction (body z) at the gate.
    b3: Vector3<f64>,
    /// Required roll (deg), if the window prescribes one.
    roll_deg: Option<f64>,
}

fn body_z(q: &Quaternion<f64>) -> Vector3<f64> {
    q.rotate(&Vector3::new(0.0, 0.0, 1.0))
}

/// Gate checks of a closed-loop log; returns the worst (position m, attitude deg).
fn check_gates(name: &str, run: &harness::TrackRun, gates: &[Gate]) -> (f64, f64) {
    let mut worst = (0.0f64, 0.0f64);
    for g in gates {
        let s = run
            .log
            .iter()
            .min_by(|a, b| (a.t - g.t).abs().partial_cmp(&(b.t - g.t).abs()).unwrap())
            .unwrap();
        let dp = (s.x.position - g.pos).norm();
        let tilt = body_z(&s.x.attitude)
            .dot(&g.b3)
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees();
        let (roll, _, _) = s.x.attitude.to_euler();
        let droll = g
            .roll_deg
            .map(|r| (roll.to_degrees() - r).abs())
            .unwrap_or(0.0);
        println!(
            "{name}: gate t={:.2}s |Δp| = {:.1} mm, thrust-axis error {:.2}°, roll {:.2}° (want {:?})",
            g.t,
            dp * 1e3,
            tilt,
            roll.to_degrees(),
            g.roll_deg
        );
        worst.0 = worst.0.max(dp);
        worst.1 = worst.1.max(tilt.max(droll));
    }
    worst
}

fn openloop_report(name: &str, traj: &CfTrajectory<f64>, gates: &[Gate]) -> f64 {
    let run = openloop::run(
        traj,
        &nominal_plant(),
        1e-3,
        traj.duration(),
        openloop::Hold::ZeroOrderMid,
    );
    let mut worst = 0.0f64;
    for g in gates {
        let s = run
            .samples
            .iter()
            .min_by(|a, b| (a.t - g.t).abs().partial_cmp(&(b.t - g.t).abs()).unwrap())
            .unwrap();
        println!(
            "{name}: open loop at gate t={:.2}s |Δp| = {:.2e} m, rotation {:.2e} rad",
            g.t, s.pos, s.rot
        );
        worst = worst.max(s.pos);
    }
    println!(
        "{name}: open loop saturated steps {} of {}, nominal motor forces {:.3}…{:.3} N",
        run.saturated_steps,
        run.samples.len(),
        run.force_range.1,
        run.force_range.0
    );
    worst
}

fn thrust_dir(acc: Vector3<f64>) -> Vector3<f64> {
    (acc + Vector3::new(0.0, 0.0, 9.81)).normalize()
}

fn fly(name: &str, traj: &CfTrajectory<f64>, gates: &[Gate]) {
    let _ = openloop_report(name, traj, gates);
    let run = fly_trajectory::<f64>(
        traj,
        &nominal_plant(),
        tuned_gains(),
        Config::default(),
        PRELUDE,
        1.0,
    );
    println!(
        "{name}: closed loop RMS {:.2} mm, max {:.2} mm",
        run.rms * 1e3,
        run.max * 1e3
    );
    let (dp, datt) = check_gates(name, &run, gates);
    // for information: the model-mismatch plant of control's tests (+10 % mass, +20 %
    // inertia, 20 ms motors), not asserted
    let mis = fly_trajectory::<f64>(
        traj,
        &harness::mismatched_plant(),
        tuned_gains(),
        Config::default(),
        PRELUDE,
        1.0,
    );
    let (mdp, matt) = check_gates(&format!("{name} (mismatch)"), &mis, gates);
    println!(
        "{name} (mismatch): RMS {:.1} mm, worst gate {:.1} mm / {:.2}°",
        mis.rms * 1e3,
        mdp * 1e3,
        matt
    );
    if std::env::var_os("RFR_PLOTS").is_some() {
        plots::write(name, traj, &run);
    }
    assert!(dp <= GATE_POS_M, "{name}: gate position error {dp} m");
    assert!(datt <= GATE_ATT_DEG, "{name}: gate attitude error {datt}°");
}

/// What a trajectory asks of the vehicle, from flatness (Crazyflie 2.1, 34.7 g,
/// f_max = 0.12 N per motor: thrust-to-weight 4·0.12 / (0.0347·9.81) = 1.41).
#[derive(Debug)]
struct Demand {
    /// Largest collective thrust / weight.
    thrust_to_weight: f64,
    /// Largest single-motor force (N) through the mixer (thrust and torques).
    motor_max: f64,
    /// Smallest single-motor force (N).
    motor_min: f64,
    /// Largest ‖ω‖ (rad/s) and ‖ω̇‖ (rad/s²).
    omega: f64,
    omega_dot: f64,
    /// Fraction of the samples whose motor forces leave [0, f_max].
    saturated: f64,
}

fn demand(traj: &CfTrajectory<f64>) -> Demand {
    demand_of(traj, 0.0347)
}

/// [`demand`] for a Crazyflie 2.1 of mass `mass` (kg; same inertia and motors).
fn demand_of(traj: &CfTrajectory<f64>, mass: f64) -> Demand {
    let v = Vehicle::<f64>::crazyflie21(mass).unwrap();
    let weight = mass * 9.81;
    let n = (traj.duration() / 1e-3) as usize;
    let mut d = Demand {
        thrust_to_weight: 0.0,
        motor_max: f64::NEG_INFINITY,
        motor_min: f64::INFINITY,
        omega: 0.0,
        omega_dot: 0.0,
        saturated: 0.0,
    };
    let mut sat = 0usize;
    for k in 0..=n {
        let fs = flat_state(&v, &traj.eval(k as f64 * 1e-3));
        d.thrust_to_weight = d.thrust_to_weight.max(fs.thrust / weight);
        for f in fs.motor_forces {
            d.motor_max = d.motor_max.max(f);
            d.motor_min = d.motor_min.min(f);
        }
        d.omega = d.omega.max(fs.omega.norm());
        d.omega_dot = d.omega_dot.max(fs.omega_dot.norm());
        sat += usize::from(fs.flags.motor_limit);
    }
    d.saturated = sat as f64 / (n + 1) as f64;
    d
}

/// The course example with its three pieces stretched to `scale` s each (same gate
/// position and 60° acceleration, rest at the ends, continuity through snap), lifted to
/// 1 m (the model has no ground; the harness hovers at the start first).
fn course(scale: f64) -> CfTrajectory<f64> {
    let mut p = Problem::<f64, 24, 40>::new(&[scale; 3]).unwrap();
    p.add_continuity(4).unwrap();
    p.rest(0, Vector3::new(0.0, 0.0, 0.0), 4).unwrap();
    p.rest(3, Vector3::new(0.0, 1.0, 0.0), 4).unwrap();
    p.fix(1, 0, Vector3::new(0.0, 0.5, 0.0)).unwrap();
    p.fix(1, 2, Vector3::new(8.66025404, 0.0, -4.81)).unwrap();
    let s = p.kkt_solver().unwrap().solve(&p).unwrap();
    s.to_trajectory::<31>()
        .unwrap()
        .translated(&Vector3::new(0.0, 0.0, 1.0), 0.0)
        .unwrap()
}

fn course_gate(t: f64) -> Gate {
    Gate {
        t,
        pos: Vector3::new(0.0, 0.5, 1.0),
        b3: thrust_dir(Vector3::new(8.66025404, 0.0, -4.81)),
        roll_deg: None,
    }
}

/// Fraction of f_max the planner may use in the stretched course: the rest is headroom
/// for the feedback of the Lee controller.
const COURSE_MOTOR_MARGIN: f64 = 0.8;

#[test]
fn course_example_as_specified_exceeds_the_crazyflie_motors() {
    // The generated course (3 × 1 s) equals this builder's.
    let p = qp_course::build::<f64>().unwrap();
    let s = p.kkt_solver().unwrap().solve(&p).unwrap();
    let a = s.to_trajectory::<31>().unwrap();
    let b = course(1.0);
    for k in 0..=30 {
        let t = k as f64 * 0.1;
        let d = a.eval(t).pos + Vector3::new(0.0, 0.0, 1.0) - b.eval(t).pos;
        assert!(d.norm() < 1e-9);
    }
    let traj = course(1.0);
    let vehicle = Vehicle::<f64>::crazyflie21_logging();
    let fs = flat_state(&vehicle, &traj.eval(1.0));
    let tilt = body_z(&Quaternion::from_rotation_matrix(&fs.rotation))
        .dot(&Vector3::new(0.0, 0.0, 1.0))
        .acos();
    assert!(
        (tilt.to_degrees() - 60.0).abs() < 1e-3,
        "reference tilt {}",
        tilt.to_degrees()
    );
    let d = demand(&traj);
    println!("course 3×1 s: {d:?}");
    // the gate itself is flyable (‖a + g‖ = 10.0 m/s² → 1.02 × weight) …
    println!(
        "course 3×1 s at the gate: thrust/weight {:.2}, motors {:.3?} N",
        fs.thrust / (0.0347 * 9.81),
        fs.motor_forces
    );
    // … but the trajectory as a whole asks for more than the motors give
    assert!(d.motor_max > 0.12, "{d:?}");
    // also for the stock 27 g vehicle (no deck, thrust/weight 1.81), barely
    let stock = demand_of(&traj, 0.027);
    println!("course 3×1 s, stock 27 g Crazyflie: {stock:?}");
    assert!(stock.motor_max > 0.12, "{stock:?}");
    // open loop and closed loop of the specified course (reference plots; not asserted
    // beyond the gate, which is reached before the motors saturate)
    let _ = openloop_report("course", &traj, &[course_gate(1.0)]);
    let run = fly_trajectory::<f64>(
        &traj,
        &nominal_plant(),
        tuned_gains(),
        Config::default(),
        PRELUDE,
        1.0,
    );
    println!(
        "course 3×1 s closed loop: RMS {:.1} mm, max {:.1} mm",
        run.rms * 1e3,
        run.max * 1e3
    );
    let (dp, datt) = check_gates("course 3×1 s", &run, &[course_gate(1.0)]);
    println!("course 3×1 s gate: {:.1} mm, {:.2}°", dp * 1e3, datt);
    if std::env::var_os("RFR_PLOTS").is_some() {
        plots::write("course", &traj, &run);
    }
}

#[test]
fn course_example_is_not_flyable_at_any_piece_duration() {
    // Re-planning with longer pieces keeps the gate acceleration (the 60° tilt) and only
    // relaxes the position constraints: the acceleration after the gate converges to a
    // fixed multiple of the gate's (a_x swings from +8.66 to ≈ −9.6 m/s² while a_z rises
    // to ≈ +5.3 m/s²), so the thrust demand tends to ≈ 1.83 × weight, not to 1.
    for scale in [1.0, 1.5, 2.0, 3.0] {
        let d = demand(&course(scale));
        println!("course re-planned with pieces of {scale:.1} s: {d:?}");
        assert!(
            d.thrust_to_weight > 1.8 && d.motor_max > 0.15,
            "{scale}: {d:?}"
        );
    }
}

#[test]
fn course_example_time_scaled_until_flyable_passes_the_gate() {
    // Uniform time scaling t → s·t of the specified course divides every acceleration by
    // s², so the gate tilt drops below 60°; the smallest s on a 0.05 grid whose motor
    // forces stay within COURSE_MOTOR_MARGIN · f_max is flown.
    let base = course(1.0);
    let acc = Vector3::new(8.66025404, 0.0, -4.81);
    let tilt_of = |s: f64| {
        let a = acc * (1.0 / (s * s));
        a[0].atan2(a[2] + 9.81).to_degrees()
    };
    for s in [1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.25] {
        let d = demand(&base.time_scaled(s).unwrap());
        println!(
            "course ×{s:.2}: gate tilt {:.1}°, thrust/weight {:.2}, motors {:.3}…{:.3} N, |ω| ≤ {:.2} rad/s, |ω̇| ≤ {:.1} rad/s², saturated {:.1} %",
            tilt_of(s),
            d.thrust_to_weight,
            d.motor_min,
            d.motor_max,
            d.omega,
            d.omega_dot,
            100.0 * d.saturated
        );
    }
    let mut s = 1.0;
    let traj = loop {
        let traj = base.time_scaled(s).unwrap();
        let d = demand(&traj);
        if d.motor_max <= COURSE_MOTOR_MARGIN * 0.12 && d.motor_min >= 0.0 {
            println!("course ×{s:.2}: {d:?}");
            break traj;
        }
        s += 0.05;
        assert!(s < 3.0, "no flyable time scale found");
    };
    let a = acc * (1.0 / (s * s));
    let tilt = tilt_of(s);
    println!("course time-scaled ×{s:.2}: gate at t = {s:.2} s, tilt {tilt:.1}° (60° unscaled)");
    let gate = Gate {
        t: s,
        pos: Vector3::new(0.0, 0.5, 1.0),
        b3: thrust_dir(a),
        roll_deg: None,
    };
    fly("course_scaled", &traj, &[gate]);
    // The fastest scale on the 0.2 grid above with every motor force below f_max (no
    // headroom for feedback: 0.117 of 0.12 N): 31° at the gate.
    let s = 1.4;
    let a = acc * (1.0 / (s * s));
    let gate = Gate {
        t: s,
        pos: Vector3::new(0.0, 0.5, 1.0),
        b3: thrust_dir(a),
        roll_deg: None,
    };
    fly("course_x1.4", &base.time_scaled(s).unwrap(), &[gate]);
}

#[test]
fn slalom_through_rolled_windows() {
    let p = qp_slalom::build::<f64>().unwrap();
    let mut solver =
        qp_slalom::Solver::<f64>::new(qp_slalom::reduction(), qp_slalom::data()).unwrap();
    let s = solver.solve(&p).unwrap();
    let traj: CfTrajectory<f64> = s.to_trajectory().unwrap();
    let rolls = [25.0f64, -25.0, 25.0];
    let ys = [0.25, -0.25, 0.25];
    let gates: Vec<Gate> = (0..3)
        .map(|i| {
            let r = rolls[i].to_radians();
            Gate {
                t: 1.2 * (i + 1) as f64,
                pos: Vector3::new((i + 1) as f64, ys[i], 1.0),
                b3: Vector3::new(0.0, -r.sin(), r.cos()),
                roll_deg: Some(rolls[i]),
            }
        })
        .collect();
    fly("slalom", &traj, &gates);
}

#[test]
fn figure8_replanned_through_its_own_knots() {
    let Some(path) = common::rfr_data().map(|d| d.join("trajectories").join("figure8.csv")) else {
        return;
    };
    let orig: Trajectory<f64, 31> = planning::csv::read_csv_file(&path).unwrap();
    let orig = orig.translated(&Vector3::new(0.0, 0.0, 1.0), 0.0).unwrap();
    let n = orig.pieces().len();
    let durations: Vec<f64> = orig.pieces().iter().map(|p| p.duration).collect();
    let mut p = Problem::<f64, 96, 120>::new(&durations).unwrap();
    p.add_continuity(4).unwrap();
    let mut t = 0.0;
    let mut knots = vec![];
    for k in 0..=n {
        let pos = orig.eval(t).pos;
        knots.push((t, pos));
        if k == 0 || k == n {
            p.rest(k, pos, 4).unwrap();
        } else {
            p.fix(k, 0, pos).unwrap();
        }
        if k < n {
            t += durations[k];
        }
    }
    // The dense KKT of 12 pieces is ≈ 0.4 MB: factored in a boxed solver's own storage,
    // so it never passes through the test thread's stack.
    let mut kkt = Box::new(KktOf::<f64, 96, 120>::UNFACTORED);
    kkt.factor(&p).unwrap();
    let s = kkt.solve(&p).unwrap();
    let (traj, knots, cost) = (
        s.to_trajectory::<31>().unwrap(),
        knots,
        p.cost(&s.coef[0]) + p.cost(&s.coef[1]),
    );
    println!(
        "figure-8 re-planned: {} pieces, ∫‖snap‖² (x+y) = {cost:.1}",
        traj.pieces().len()
    );
    let gates: Vec<Gate> = knots
        .iter()
        .map(|(t, pos)| Gate {
            t: *t,
            pos: *pos,
            b3: thrust_dir(traj.eval(*t).acc),
            roll_deg: None,
        })
        .collect();
    for g in &gates {
        assert!((traj.eval(g.t).pos - g.pos).norm() < tol::EQ_RESIDUAL_F64 * 1e3);
    }
    fly("figure8", &traj, &gates);
}

mod plots {
    //! SVG figures: position, velocity, Euler angles, ω and ω̇ of reference (solid),
    //! open loop (dashed: the flatness motor forces fed to the model without feedback)
    //! and closed loop (thin, translucent: Lee controller, perfect state).
    use super::*;
    use plotters::prelude::*;

    type Series = Vec<(f64, [f64; 3])>;

    fn euler(q: &Quaternion<f64>) -> [f64; 3] {
        let (r, p, y) = q.to_euler();
        [r.to_degrees(), p.to_degrees(), y.to_degrees()]
    }

    /// ω̇ by central differences of (t, ω) samples.
    fn diff(w: &[(f64, [f64; 3])]) -> Series {
        w.windows(3)
            .map(|k| {
                let dt = k[2].0 - k[0].0;
                let d = [0, 1, 2].map(|i| (k[2].1[i] - k[0].1[i]) / dt);
                (k[1].0, d)
            })
            .collect()
    }

    pub fn write(name: &str, traj: &CfTrajectory<f64>, run: &harness::TrackRun) {
        let vehicle = Vehicle::<f64>::crazyflie21_logging();
        let ol = openloop::run(
            traj,
            &nominal_plant(),
            1e-3,
            traj.duration(),
            openloop::Hold::ZeroOrderMid,
        );
        let dur = traj.duration();
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/planning");
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join(format!("minsnap_{name}.svg"));
        let root = SVGBackend::new(&file, (1200, 1500)).into_drawing_area();
        root.fill(&WHITE).unwrap();
        let panels = root.split_evenly((5, 1));
        let ts: Vec<f64> = (0..=((dur / 0.005) as usize))
            .map(|k| k as f64 * 0.005)
            .collect();
        let refs: Vec<_> = ts
            .iter()
            .map(|&t| flat_state(&vehicle, &traj.eval(t)))
            .collect();
        let cl: Vec<&harness::Sample> = run
            .log
            .iter()
            .filter(|s| s.t >= 0.0 && s.t <= dur)
            .collect();
        // open loop every 5th step (5 ms) for the plot
        let olt: Vec<&openloop::Trace> = ol.trace.iter().step_by(5).collect();
        let olq = |s: &openloop::Trace| {
            let [w, x, y, z] = s.attitude;
            Quaternion::new(w, x, y, z)
        };
        let reference = |f: &dyn Fn(&planning::FlatState<f64>) -> [f64; 3]| -> Series {
            ts.iter().zip(&refs).map(|(t, r)| (*t, f(r))).collect()
        };
        let cl_w: Series = cl.iter().map(|s| (s.t, s.x.omega.to_array())).collect();
        let ol_w: Series = olt.iter().map(|s| (s.t, s.omega)).collect();
        let sets: Vec<(&str, Series, Series, Series)> = vec![
            (
                "position (m)",
                reference(&|r| r.output.pos.to_array()),
                olt.iter().map(|s| (s.t, s.pos)).collect(),
                cl.iter().map(|s| (s.t, s.x.position.to_array())).collect(),
            ),
            (
                "velocity (m/s)",
                reference(&|r| r.output.vel.to_array()),
                olt.iter().map(|s| (s.t, s.vel)).collect(),
                cl.iter().map(|s| (s.t, s.x.velocity.to_array())).collect(),
            ),
            (
                "roll / pitch / yaw (deg)",
                reference(&|r| euler(&Quaternion::from_rotation_matrix(&r.rotation))),
                olt.iter().map(|s| (s.t, euler(&olq(s)))).collect(),
                cl.iter().map(|s| (s.t, euler(&s.x.attitude))).collect(),
            ),
            (
                "ω body (rad/s)",
                reference(&|r| r.omega.to_array()),
                ol_w.clone(),
                cl_w.clone(),
            ),
            (
                "ω̇ body (rad/s², open/closed loop by central differences)",
                reference(&|r| r.omega_dot.to_array()),
                diff(&ol_w),
                diff(&cl_w),
            ),
        ];
        let ol_max = ol.samples.iter().fold(0.0f64, |m, s| m.max(s.pos));
        for (panel, (title, r, o, c)) in panels.iter().zip(sets.iter()) {
            // axis range from reference and closed loop; a diverging open loop is clipped
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for (_, v) in r.iter().chain(c.iter()) {
                for x in v {
                    lo = lo.min(*x);
                    hi = hi.max(*x);
                }
            }
            let pad = 0.1 * (hi - lo).max(1e-6);
            let (lo, hi) = (lo - pad, hi + pad);
            let caption = if title.starts_with("position") {
                format!(
                    "{name}: {title} — solid reference, dashed open loop (max |Δp| {ol_max:.1e} m), thin closed loop"
                )
            } else {
                format!("{name}: {title}")
            };
            let mut chart = ChartBuilder::on(panel)
                .caption(caption, ("sans-serif", 16))
                .margin(8)
                .x_label_area_size(25)
                .y_label_area_size(55)
                .build_cartesian_2d(0.0..dur, lo..hi)
                .unwrap();
            chart.configure_mesh().disable_mesh().draw().unwrap();
            let colors = [RED, GREEN, BLUE];
            let clip = |v: f64| v.clamp(lo, hi);
            for k in 0..3 {
                let col = colors[k];
                chart
                    .draw_series(LineSeries::new(
                        r.iter().map(|(t, v)| (*t, v[k])),
                        col.stroke_width(2),
                    ))
                    .unwrap();
                chart
                    .draw_series(DashedLineSeries::new(
                        o.iter().map(|(t, v)| (*t, clip(v[k]))),
                        6,
                        4,
                        col.mix(0.9).stroke_width(1),
                    ))
                    .unwrap();
                chart
                    .draw_series(LineSeries::new(
                        c.iter().step_by(2).map(|(t, v)| (*t, clip(v[k]))),
                        col.mix(0.45).stroke_width(1),
                    ))
                    .unwrap();
            }
        }
        root.present().unwrap();
        println!("wrote {}", file.display());
    }
}
