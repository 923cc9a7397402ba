//! Selection-bias check of the validation recipe's free choice, the trim window, which
//! was made on the same flights it is judged on ([`trim_selection`]).

use super::*;

/// The four goals of one flight with one trim window, model over constant velocity
/// (the swap: swapped over unswapped model): the largest velocity ratio over k ≥ 2, the
/// ω ratio at k = 10, the rotation ratio at k = [`tol::K_MAX`], the swap ratio at
/// k = [`tol::K_MAX`]. Met where [`goals_met`].
pub type GoalRatios = [f64; 4];

/// Whether `r` meets the goals: velocity < 1, ω ≤ 1, rotation ≤ 1, swap ≥
/// [`tol::SWAP_RATIO`].
pub fn goals_met(r: &GoalRatios) -> bool {
    r[0] < 1.0 && r[1] <= 1.0 && r[2] <= 1.0 && r[3] >= tol::SWAP_RATIO
}

/// [`GoalRatios`] of flight `f` predicted with `params` and trim window `window` from
/// the start samples `starts`.
///
/// # Errors
/// A failed prediction.
pub fn goal_ratios(
    f: &Flight,
    params: &QuadrotorParams,
    window: usize,
    starts: &[(usize, usize)],
) -> Result<GoalRatios, SysidError> {
    let model = |swap: bool| Predictor::Model {
        params: Box::new(params.clone()),
        swap: swap.then_some(tol::SWAP),
        trim: Some(window),
    };
    let c = validate::run(f, &Predictor::ConstantVelocity, starts)?;
    let m = validate::run(f, &model(false), starts)?;
    let s = validate::run(f, &model(true), starts)?;
    let k = tol::K_MAX - 1;
    let vel = (1..tol::K_MAX)
        .map(|k| m[k].vel_rms() / c[k].vel_rms())
        .fold(f64::NEG_INFINITY, f64::max);
    Ok([
        vel,
        m[9].omega_rms() / c[9].omega_rms(),
        m[k].rot_rms() / c[k].rot_rms(),
        s[k].omega_rms() / m[k].omega_rms(),
    ])
}

/// The trim-window check ([`trim_selection`]).
#[derive(Clone, Debug)]
pub struct TrimSelection {
    /// Flight names.
    pub flights: Vec<String>,
    /// Per candidate of [`tol::TRIM_WINDOWS`]: the ratios per flight with the LOO
    /// parameters, over the whole flight, its first half and its second half.
    pub by_window: Vec<(usize, [Vec<GoalRatios>; 3])>,
    /// Time split, per flight: the window chosen on the first halves of the other
    /// flights with parameters fitted on those first halves, and the ratios on the
    /// flight's second half.
    pub split: Vec<(usize, GoalRatios)>,
}

/// Start samples of each half of `f`: a first-half start's whole horizon lies before the
/// flight's mid time ([`Flight::first_half`]), a second-half start is at or after it.
pub fn half_starts(f: &Flight) -> [Vec<(usize, usize)>; 2] {
    let mid = f.mid_time();
    let s = validate::start_samples(f);
    let first = (s.iter().copied())
        .filter(|&(i, _)| f.t[i + tol::K_MAX] < mid)
        .collect();
    let second = s.into_iter().filter(|&(i, _)| f.t[i] >= mid).collect();
    [first, second]
}

/// Selection-bias check of the trim window: (a) the goals of every flight for every
/// candidate window (LOO parameters), whole flight and each half; (b) a time split: the
/// parameters fitted and the window chosen by the rule of
/// [`validate::select_trim_window`] on the first halves of the other flights only, the
/// goals judged on the second half of the held-out flight — data neither the fit nor
/// the choice saw. (The rpm repair of a broken channel is fitted on the whole flight.)
///
/// # Errors
/// A failed fit or prediction.
pub fn trim_selection(id: &Identification) -> Result<TrimSelection, SysidError> {
    let base = QuadrotorParams::crazyflie21_logging();
    let fl = &id.flights;
    let halves: Vec<[Vec<(usize, usize)>; 2]> = fl.iter().map(half_starts).collect();
    let mut by_window = Vec::new();
    for &w in &tol::TRIM_WINDOWS {
        let mut r: [Vec<GoalRatios>; 3] = Default::default();
        for (k, (f, (loo, _))) in fl.iter().zip(&id.loo).enumerate() {
            let lp = loo.params(&base);
            r[0].push(goal_ratios(f, &lp, w, &validate::start_samples(f))?);
            r[1].push(goal_ratios(f, &lp, w, &halves[k][0])?);
            r[2].push(goal_ratios(f, &lp, w, &halves[k][1])?);
        }
        by_window.push((w, r));
    }
    let firsts: Vec<Flight> = fl.iter().map(Flight::first_half).collect();
    let mut split = Vec::new();
    for (k, f) in fl.iter().enumerate() {
        let others: Vec<&Flight> = (0..fl.len())
            .filter(|&j| j != k)
            .map(|j| &firsts[j])
            .collect();
        let lp = fit::fit_aero(&others, &base)?.params(&base);
        let train: Vec<(&Flight, &[(usize, usize)])> = (0..fl.len())
            .filter(|&j| j != k)
            .map(|j| (&fl[j], halves[j][0].as_slice()))
            .collect();
        let w = validate::select_trim_window_on(&train, &lp)?;
        split.push((w, goal_ratios(f, &lp, w, &halves[k][1])?));
    }
    Ok(TrimSelection {
        flights: fl.iter().map(|f| f.name.clone()).collect(),
        by_window,
        split,
    })
}

fn cell(r: &GoalRatios) -> String {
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

/// Markdown section of a [`TrimSelection`].
pub fn trim_selection_markdown(s: &TrimSelection) -> String {
    let mut o = String::new();
    let head = format!(
        "| trim window [samples] | {} |\n|---|{}",
        s.flights.join(" | "),
        "---|".repeat(s.flights.len())
    );
    let _ = writeln!(o, "## Selection-bias check: the trim window\n");
    let _ = writeln!(o, "The trim window is the validation recipe's free choice, and it was made on the same five flights it is judged on. Each cell: velocity ratio (largest over k ≥ 2, goal < 1) / ω ratio at k = 10 (≤ 1) / rotation ratio at k = {} (≤ 1) / swap ratio at k = {} (≥ {}), model + trim over constant velocity, LOO parameters; bold = goal missed. Produced by `cargo test -p sysid --release --test validation trim_window -- --nocapture` (`sysid::report::trim_selection`), and written here by `cargo run -p sysid --release -- validate $RFR_DATA`.\n", tol::K_MAX, tol::K_MAX, tol::SWAP_RATIO);
    for (h, title) in [
        "Whole flights",
        "First halves (starts whose horizon ends before the flight's mid time)",
        "Second halves (starts from the mid time on)",
    ]
    .iter()
    .enumerate()
    {
        let _ = writeln!(o, "**{title}**\n\n{head}");
        for (w, r) in &s.by_window {
            let c: Vec<String> = r[h].iter().map(cell).collect();
            let _ = writeln!(o, "| {w} | {} |", c.join(" | "));
        }
        let _ = writeln!(o);
    }
    let _ = writeln!(o, "**Time split**: parameters fitted and the window chosen by the same rule on the first halves of the other flights only; goals judged on each flight's second half (data neither the fit nor the choice saw; the rpm repair of a broken channel is still fitted on the whole flight).\n\n| | {} |\n|---|{}", s.flights.join(" | "), "---|".repeat(s.flights.len()));
    let w: Vec<String> = s.split.iter().map(|(w, _)| w.to_string()).collect();
    let c: Vec<String> = s.split.iter().map(|(_, r)| cell(r)).collect();
    let _ = writeln!(
        o,
        "| chosen window | {} |\n| second half | {} |\n",
        w.join(" | "),
        c.join(" | ")
    );
    for (h, what) in ["whole flight", "first half", "second half"]
        .iter()
        .enumerate()
    {
        let ok: Vec<String> = (s.by_window.iter())
            .filter(|(_, r)| r[h].iter().all(goals_met))
            .map(|(w, _)| w.to_string())
            .collect();
        let _ = writeln!(
            o,
            "- Windows that meet every goal on every {what}: {}.",
            if ok.is_empty() {
                "none".to_string()
            } else {
                ok.join(", ")
            }
        );
    }
    for (h, what) in ["first half", "second half"].iter().enumerate() {
        let never: Vec<&str> = (s.flights.iter().enumerate())
            .filter(|&(k, _)| !s.by_window.iter().any(|(_, r)| goals_met(&r[h + 1][k])))
            .map(|(_, n)| n.as_str())
            .collect();
        if !never.is_empty() {
            let _ = writeln!(
                o,
                "- No window meets every goal on the {what} of {}: there the goals hold on the whole flight only through the other half.",
                never.join(", ")
            );
        }
    }
    let missed: Vec<&str> = (s.flights.iter().zip(&s.split))
        .filter(|(_, (_, r))| !goals_met(r))
        .map(|(n, _)| n.as_str())
        .collect();
    let _ = writeln!(
        o,
        "- Time split: {}.",
        if missed.is_empty() {
            "every goal met on every second half".to_string()
        } else {
            format!("goals missed on the second half of {}", missed.join(", "))
        }
    );
    o
}
