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

/// Selection-bias check of the trim window, the one free choice of the validation
/// recipe (`sysid::report::selection::trim_selection`): prints the tables of
/// docs/validation.md and fails where a goal is missed on a second half judged with the
/// parameters and window chosen on the first halves of the other flights.
#[test]
fn trim_window_sensitivity_and_time_split() {
    use sysid::report::selection as sel;
    let Some(id) = common::ident() else { return };
    let s = sel::trim_selection(id).unwrap();
    println!("{}", sel::trim_selection_markdown(&s));
    let missed: Vec<String> = (s.flights.iter().zip(&s.split))
        .filter(|(_, (_, r))| !sel::goals_met(r))
        .map(|(n, (w, r))| format!("{n}: window {w}, ratios {r:?}"))
        .collect();
    assert!(missed.is_empty(), "second-half goals missed: {missed:?}");
}
