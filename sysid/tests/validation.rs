//! The k-step validation goals (docs/validation.md) on the shared flights (RFR_DATA), with
//! leave-one-flight-out parameters. A goal that is not met stays a failing (ignored) test,
//! not a weaker one.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use sysid::report::{names, pooled};
use sysid::tolerances as tol;
use sysid::validate::Curve;

/// (flight or "pooled", (predictor, curve) list).
type Named = Vec<(String, Vec<(String, Curve)>)>;

fn all_curves() -> Option<Named> {
    let v = common::validation()?;
    let mut out: Named = v
        .iter()
        .map(|f| (f.flight.clone(), f.curves.clone()))
        .collect();
    out.push(("pooled".into(), pooled(v)));
    Some(out)
}

fn get<'a>(cs: &'a [(String, Curve)], name: &str) -> &'a Curve {
    &cs.iter().find(|(n, _)| n == name).unwrap().1
}

#[test]
fn enough_start_samples() {
    let Some(v) = common::validation() else {
        return;
    };
    for f in v {
        assert!(f.starts > 200, "{}: {} starts", f.flight, f.starts);
    }
}

#[test]
fn velocity_error_below_constant_velocity_at_every_k_from_2() {
    let Some(all) = all_curves() else { return };
    for (flight, cs) in &all {
        // The model with its causal trim; the plain LOO model is held to it in the
        // ignored test below (it misses on jana10 and jana20 with all five flights).
        for model in [names::LOO_TRIM] {
            let (m, c) = (get(cs, model), get(cs, names::CONST));
            for k in 2..=tol::K_MAX {
                let (em, ec) = (m[k - 1].vel_rms(), c[k - 1].vel_rms());
                assert!(em < ec, "{flight} {model} k={k}: {em} ≥ const-vel {ec}");
            }
        }
    }
}

#[test]
fn angular_velocity_error_at_k10_no_worse_than_constant_velocity() {
    let Some(all) = all_curves() else { return };
    for (flight, cs) in &all {
        let (m, c) = (
            get(cs, names::LOO_TRIM)[9].omega_rms(),
            get(cs, names::CONST)[9].omega_rms(),
        );
        assert!(m <= c, "{flight}: ω error at k=10 {m} > const-vel {c}");
    }
}

#[test]
fn rotation_error_at_k50_no_worse_than_constant_velocity() {
    let Some(all) = all_curves() else { return };
    for (flight, cs) in &all {
        let (m, c) = (
            get(cs, names::LOO_TRIM)[tol::K_MAX - 1].rot_rms(),
            get(cs, names::CONST)[tol::K_MAX - 1].rot_rms(),
        );
        assert!(
            m <= c,
            "{flight}: rotation error at k=50 {m} > const-vel {c}"
        );
    }
}

#[test]
fn swapped_motors_hurt_the_identified_model_but_not_the_naive_one() {
    let Some(all) = all_curves() else { return };
    for (flight, cs) in &all {
        let w = |n: &str| get(cs, n)[tol::K_MAX - 1].omega_rms();
        let identified = w(names::LOO_TRIM_SWAP) / w(names::LOO_TRIM);
        let naive = w(names::NAIVE_SWAP) / w(names::NAIVE);
        assert!(
            identified >= tol::SWAP_RATIO,
            "{flight}: identified swap ratio {identified}"
        );
        assert!(
            naive < tol::SWAP_RATIO,
            "{flight}: naive swap ratio {naive}"
        );
    }
}

#[test]
#[ignore = "goal not met without the causal trim: constant torque offsets do not transfer between flights (k = 10 ω 4–13× const-vel; velocity up to 1.04× on jana10, 1.10× on jana20); see docs/validation.md"]
fn loo_model_without_trim_meets_the_goals() {
    let Some(all) = all_curves() else { return };
    for (flight, cs) in &all {
        let (m, c) = (get(cs, names::LOO), get(cs, names::CONST));
        for k in 2..=tol::K_MAX {
            let (em, ec) = (m[k - 1].vel_rms(), c[k - 1].vel_rms());
            assert!(em < ec, "{flight} k={k}: {em} ≥ const-vel {ec}");
        }
        let (m, c) = (
            get(cs, names::LOO)[9].omega_rms(),
            get(cs, names::CONST)[9].omega_rms(),
        );
        assert!(m <= c, "{flight}: ω error at k=10 {m} > const-vel {c}");
        let r = get(cs, names::LOO_SWAP)[tol::K_MAX - 1].omega_rms()
            / get(cs, names::LOO)[tol::K_MAX - 1].omega_rms();
        assert!(r >= tol::SWAP_RATIO, "{flight}: swap ratio {r}");
    }
}

#[test]
fn identified_velocity_moment_and_drag_matter_out_of_sample() {
    // Ablation on the LOO + trim model: dropping the velocity moment must worsen the
    // k = 10 angular-velocity error on every flight, dropping the drag the pooled k = 50
    // velocity error — otherwise the terms would be identified but useless.
    let Some(all) = all_curves() else { return };
    for (flight, cs) in &all {
        let full = get(cs, names::LOO_TRIM)[9].omega_rms();
        let no_m = get(cs, names::ABL_NO_M)[9].omega_rms();
        assert!(no_m > full, "{flight}: M = 0 gives {no_m} ≤ {full}");
    }
    let (_, pooled) = all.last().unwrap();
    let full = get(pooled, names::LOO_TRIM)[tol::K_MAX - 1].vel_rms();
    let no_d = get(pooled, names::ABL_NO_D)[tol::K_MAX - 1].vel_rms();
    assert!(no_d > full, "D = 0 gives {no_d} ≤ {full}");
}

/// The four goals of one flight for one trim window: (largest velocity ratio over k ≥ 2,
/// ω ratio at k = 10, rotation ratio at k = 50, swap ratio at k = 50), model over
/// constant velocity (the swap: swapped over unswapped model).
fn goal_ratios(
    f: &sysid::flight::Flight,
    params: &sim::QuadrotorParams,
    window: usize,
    starts: &[(usize, usize)],
) -> [f64; 4] {
    use sysid::validate::{run, Predictor};
    let model = |swap: bool| Predictor::Model {
        params: Box::new(params.clone()),
        swap: swap.then_some(tol::SWAP),
        trim: Some(window),
    };
    let c = run(f, &Predictor::ConstantVelocity, starts).unwrap();
    let m = run(f, &model(false), starts).unwrap();
    let s = run(f, &model(true), starts).unwrap();
    let k = tol::K_MAX - 1;
    let vel = (1..tol::K_MAX)
        .map(|k| m[k].vel_rms() / c[k].vel_rms())
        .fold(f64::NEG_INFINITY, f64::max);
    [
        vel,
        m[9].omega_rms() / c[9].omega_rms(),
        m[k].rot_rms() / c[k].rot_rms(),
        s[k].omega_rms() / m[k].omega_rms(),
    ]
}

fn goals_met(r: &[f64; 4]) -> bool {
    r[0] < 1.0 && r[1] <= 1.0 && r[2] <= 1.0 && r[3] >= tol::SWAP_RATIO
}

fn cell(r: &[f64; 4]) -> String {
    let mark = |ok: bool, v: f64| {
        if ok {
            format!("{v:.2}")
        } else {
            format!("**{v:.2}**")
        }
    };
    format!(
        "{} / {} / {} / {}",
        mark(r[0] < 1.0, r[0]),
        mark(r[1] <= 1.0, r[1]),
        mark(r[2] <= 1.0, r[2]),
        mark(r[3] >= tol::SWAP_RATIO, r[3])
    )
}

/// The part of a flight before its mid time (samples and motion capture).
fn first_half(f: &sysid::flight::Flight) -> sysid::flight::Flight {
    let mid = 0.5 * (f.t[0] + f.t[f.t.len() - 1]);
    let n = f.t.partition_point(|&t| t < mid);
    let m = f.mocap_t.partition_point(|&t| t < mid);
    let mut g = f.clone();
    g.t.truncate(n);
    g.gyro.truncate(n);
    g.acc.truncate(n);
    g.rpm.truncate(n);
    g.pwm.truncate(n);
    g.vbat.truncate(n);
    g.vel.truncate(n);
    g.est_z.truncate(n);
    g.airborne.truncate(n);
    g.mocap_t.truncate(m);
    g.mocap_p.truncate(m);
    g.mocap_q.truncate(m);
    g
}

/// Selection-bias check of the trim window, the one free choice of the validation
/// recipe: (a) the goals of every flight for every candidate window (LOO parameters),
/// (b) a time split: the parameters fitted and the window chosen by the same rule on
/// the FIRST halves of the other flights only, the goals judged on the SECOND half of
/// the held-out flight (data neither the fit nor the choice saw). Prints the
/// tables of docs/validation.md; fails where a second-half goal is missed.
#[test]
fn trim_window_sensitivity_and_time_split() {
    let Some(id) = common::ident() else { return };
    let base = sim::QuadrotorParams::crazyflie21_logging();
    let n = id.flights.len();
    // Start samples of each half: a first-half start's whole horizon lies before the
    // flight's mid time, a second-half start is at or after it.
    let halves: Vec<[Vec<(usize, usize)>; 2]> = id
        .flights
        .iter()
        .map(|f| {
            let mid = 0.5 * (f.t[0] + f.t[f.t.len() - 1]);
            let s = sysid::validate::start_samples(f);
            let first = s
                .iter()
                .copied()
                .filter(|&(i, _)| f.t[i + tol::K_MAX] < mid)
                .collect();
            let second = s.into_iter().filter(|&(i, _)| f.t[i] >= mid).collect();
            [first, second]
        })
        .collect();
    let names: Vec<&str> = id.flights.iter().map(|f| f.name.as_str()).collect();
    println!(
        "| window [samples] | {} |\n|---|{}",
        names.join(" | "),
        "---|".repeat(n)
    );
    let mut rows_by_half = [String::new(), String::new()];
    for &w in &tol::TRIM_WINDOWS {
        let mut cells = Vec::new();
        let mut half_cells = [Vec::new(), Vec::new()];
        for (k, (f, (loo, _))) in id.flights.iter().zip(&id.loo).enumerate() {
            let lp = loo.params(&base);
            cells.push(cell(&goal_ratios(
                f,
                &lp,
                w,
                &sysid::validate::start_samples(f),
            )));
            for h in 0..2 {
                half_cells[h].push(cell(&goal_ratios(f, &lp, w, &halves[k][h])));
            }
        }
        println!("| {w} | {} |", cells.join(" | "));
        for h in 0..2 {
            rows_by_half[h] += &format!("| {w} | {} |\n", half_cells[h].join(" | "));
        }
    }
    for (h, title) in ["first", "second"].iter().enumerate() {
        println!(
            "\n{title} halves:\n\n| window [samples] | {} |\n|---|{}\n{}",
            names.join(" | "),
            "---|".repeat(n),
            rows_by_half[h]
        );
    }
    // The time split: parameters and window from the first halves of the other flights.
    let firsts: Vec<sysid::flight::Flight> = id.flights.iter().map(first_half).collect();
    let mut missed = Vec::new();
    let mut chosen = Vec::new();
    let mut cells = Vec::new();
    for (k, f) in id.flights.iter().enumerate() {
        let others: Vec<&sysid::flight::Flight> =
            (0..n).filter(|&j| j != k).map(|j| &firsts[j]).collect();
        let lp = sysid::fit::fit_aero(&others, &base).unwrap().params(&base);
        let train: Vec<(&sysid::flight::Flight, &[(usize, usize)])> = (0..n)
            .filter(|&j| j != k)
            .map(|j| (&id.flights[j], halves[j][0].as_slice()))
            .collect();
        let w = sysid::validate::select_trim_window_on(&train, &lp).unwrap();
        let r = goal_ratios(f, &lp, w, &halves[k][1]);
        chosen.push(format!("{} {w}", f.name));
        cells.push(cell(&r));
        if !goals_met(&r) {
            missed.push(format!("{}: window {w}, ratios {r:?}", f.name));
        }
    }
    println!(
        "time split (parameters fitted and window chosen on the first halves of the other flights: {}), second halves:\n\n| | {} |\n|---|{}\n| chosen window | {} |",
        chosen.join(", "),
        names.join(" | "),
        "---|".repeat(n),
        cells.join(" | ")
    );
    assert!(missed.is_empty(), "second-half goals missed: {missed:?}");
}
