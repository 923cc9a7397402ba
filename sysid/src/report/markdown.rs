//! The markdown reports of the identification and the validation.

use super::*;

fn e3(v: [f64; 3]) -> String {
    format!("{:.3e}, {:.3e}, {:.3e}", v[0], v[1], v[2])
}

/// Markdown report of the identification.
pub fn identification_markdown(id: &Identification) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# System identification (Crazyflie 2.1, 34.7 g logging configuration)\n"
    );
    let _ = writeln!(s, "Produced by `rfr sysid DATA` (writes this file and `params.toml`) or `cargo run -p sysid --release -- fit $RFR_DATA` (this file and `sysid/params/cf21-logging-identified.toml`).\n");
    let _ = writeln!(s, "## Thrust stand\n");
    match &id.stand_kf {
        Some(k) => {
            let _ = writeln!(s, "`T − tare = kf Σ rpm_i²` on {} rows (all motors > {} rpm): **kf = {:.4e} N/rpm²**, tare (mean reading with motors stopped) {:.4} N, RMS residual {:.4} N (of up to 0.49 N), R² {:.5}.\n", k.n, stand::MIN_RPM, k.kf, k.tare, k.rms, k.r2);
        }
        None => {
            let _ = writeln!(s, "No thrust-stand CSV in this folder (`{}`): the naive model and the hover check use the parameter set's kf = {:.4e} N/rpm².\n", crate::STAND_CSV, naive_kf(id));
        }
    }
    if !id.pwm.is_empty() {
        let _ = writeln!(
            s,
            "PWM → thrust per motor (rows with pwm ≥ {}; CV = leave-one-PWM-level-out):\n",
            stand::MIN_PWM
        );
        let _ = writeln!(
            s,
            "| model | coefficients | RMS [mN] | CV RMS [mN] |\n|---|---|---|---|"
        );
        for p in &id.pwm {
            let c: Vec<String> = p.coef.iter().map(|c| format!("{c:.5e}")).collect();
            let _ = writeln!(
                s,
                "| {} | {} | {:.2} | {:.2} |",
                p.model.formula(),
                c.join(", "),
                p.rms * 1e3,
                p.cv_rms * 1e3
            );
        }
        let best = id.pwm.iter().min_by(|a, b| a.cv_rms.total_cmp(&b.cv_rms));
        if let (Some(b), Some(q)) = (best, id.pwm.first()) {
            let _ = writeln!(s, "\nBest by cross-validation on the stand: `{}` ({:.1} % lower CV RMS than PWM alone).\n", b.model.formula(), 100.0 * (1.0 - b.cv_rms / q.cv_rms));
        }
        let _ = writeln!(s, "The stand's battery sags with PWM (3.9 V → 3.0 V), so PWM and voltage are strongly correlated there. Checked on the flights (hover at ≈ 3.3–3.6 V, well above the stand's voltage at the same PWM), mean of Σ f(pwm_i, vbat) / (m a_z) over the airborne samples:\n");
        let _ = writeln!(
            s,
            "| flight | model | predicted / actual thrust |\n|---|---|---|"
        );
        for (f, m, r) in &id.pwm_on_flights {
            let _ = writeln!(s, "| {f} | {} | {r:.3} |", m.formula());
        }
        let _ = writeln!(s, "\nOnly the motor-voltage cubic (the firmware's form) gives the same ratio at both battery levels: the voltage dependence is real and it is the map to use; its ≈ +10 % bias is the stand-vs-vehicle difference (propellers, battery). The bilinear map wins on the stand but extrapolates badly to flight voltages.");
    }
    let _ = writeln!(s, "\n## Hover consistency on the flights\n");
    let _ = writeln!(s, "| flight | airborne samples | kf from `m a_z = kf Σrpm²` | Σ kf_stand rpm² / (m g) |\n|---|---|---|---|");
    for h in &id.hover {
        let _ = writeln!(
            s,
            "| {} | {} | {:.4e} | {:.4} |",
            h.flight, h.n, h.kf_flight, h.stand_thrust_ratio
        );
    }
    for (f, r) in &id.repairs {
        let _ = writeln!(s, "\n{f}: rpm.m{} read 0 in {} airborne samples; replaced by `rpm = {:.1} + {:.1} p̄ + {:.1} p̄₂` (p = pwm/65535; p̄, p̄₂ = p, p² through a first-order motor lag of {:.0} ms) fitted on the other motors, RMS {:.0} rpm. Its hover ratio uses the reconstructed channel.", r.motor + 1, r.zero_samples, r.coef[0], r.coef[1], r.coef[2], r.time_constant * 1e3, r.rms);
    }
    let g = &id.gyro;
    let _ = writeln!(
        s,
        "\n## Gyro calibration from motion capture (all flights)\n"
    );
    let _ = writeln!(s, "`Δθ_mocap = s ∫ω_gyro dt + b Δt` per body axis over {} windows of {:.2}–{:.2} s between motion-capture records (body-frame rotation vector of q_a⁻¹ q_b; least squares). An axis the flights hardly turn about cannot pin its scale down: the total rotation behind each fit is given.\n", g.windows, tol::GYRO_CAL_WINDOW_S.0, tol::GYRO_CAL_WINDOW_S.1);
    let _ = writeln!(s, "| axis | scale s | bias b [deg/s] | sum of |rotation| over the windows [deg] | window RMS raw → calibrated [deg] |\n|---|---|---|---|---|");
    for (ax, name) in ["x", "y", "z"].iter().enumerate() {
        let _ = writeln!(
            s,
            "| {name} | {:.4} | {:.3} | {:.0} | {:.3} → {:.3} |",
            g.scale[ax],
            g.bias[ax].to_degrees(),
            g.excitation[ax].to_degrees(),
            g.rms[ax].0.to_degrees(),
            g.rms[ax].1.to_degrees()
        );
    }
    let _ = writeln!(s, "\nThe z scale comes almost entirely from the continuously yawing flight (jana01, ≈ 110°/s for most of the flight): its gyro z integrates to less yaw than motion capture sees. x and y turn only back and forth by a few degrees, so their sums of |rotation| are mostly small swings and their scales are weakly determined. `rfr replay --gyro-scale x,y,z` applies `s` as a calibration.");
    let a = &id.accel;
    let _ = writeln!(s, "\n## Accelerometer bias from motion capture\n");
    let _ = writeln!(s, "`b = mean(f_imu − q_mocap⁻¹ (p̈_mocap + g e_z))` per body axis over {} airborne samples (p̈ a central second difference of the mocap positions over ± {:.0} ms). A horizontal zero-g offset and a tilt of the accelerometer against the marker frame look the same while the thrust is along body z (1° ≈ 0.17 m/s²); the firmware calibrates neither. `rfr replay --acc-bias` subtracts it and then lets the MEKF use the whole specific force (its horizontal part is the rotor drag) instead of the body-z part only.\n", a.n, tol::ACC_BIAS_DIFF_S * 1e3);
    let _ = writeln!(s, "| fitted on | b_x [m/s²] | b_y [m/s²] | b_z [m/s²] | RMS x, y raw → calibrated [m/s²] |\n|---|---|---|---|---|");
    let line = |s: &mut String, name: &str, a: &crate::fit::AccelBias| {
        let _ = writeln!(
            s,
            "| {name} | {:.3} | {:.3} | {:.3} | {:.3}, {:.3} → {:.3}, {:.3} |",
            a.bias[0], a.bias[1], a.bias[2], a.rms[0].0, a.rms[1].0, a.rms[0].1, a.rms[1].1
        );
    };
    line(&mut s, "all flights", a);
    for (f, b) in &id.accel_loo {
        line(&mut s, &format!("all but {f}"), b);
    }
    for f in &id.flights {
        if let Ok(b) = crate::fit::accel_bias(&[f]) {
            line(&mut s, &format!("{} alone", f.name), &b);
        }
    }
    let _ = writeln!(s, "\n## Aerodynamic terms (all flights)\n");
    let a = &id.all;
    let _ = writeln!(
        s,
        "Samples: {} (airborne, ω̇ from a ±{}-sample local quadratic fit, no gaps).\n",
        a.n,
        tol::DIFF_HALF_WINDOW
    );
    let _ = writeln!(s, "- kf (flights) = {:.4e} N/rpm²", a.kf);
    let _ = writeln!(s, "- torque offset τ₀ = ({}) N·m", e3(a.torque_offset));
    let vm = a.velocity_moment;
    let _ = writeln!(
        s,
        "- velocity moment M = [[{:.3e}, {:.3e}], [{:.3e}, {:.3e}], [{:.3e}, {:.3e}]] N·m/(m/s)",
        vm[0][0], vm[0][1], vm[1][0], vm[1][1], vm[2][0], vm[2][1]
    );
    let _ = writeln!(
        s,
        "- linear drag as fitted ({}) N/(m/s); written ({}); force intercept ({}) N",
        e3(a.drag_raw),
        e3(a.linear_drag),
        e3(a.force_bias)
    );
    let _ = writeln!(s, "\n## Residuals, in-sample and leave-one-flight-out\n");
    let _ = writeln!(s, "RMS of the torque residual `J ω̇ + ω×Jω − τ_rpm` [µN·m] and of the force residual [mN], before → after subtracting the identified terms. LOO rows: fitted on the other flights.\n");
    let _ = writeln!(
        s,
        "| fit | evaluated on | τx | τy | τz | Fx | Fy | Fz |\n|---|---|---|---|---|---|---|---|"
    );
    let cell = |p: (f64, f64), sc: f64| format!("{:.1} → {:.1}", p.0 * sc, p.1 * sc);
    let _ = writeln!(
        s,
        "| all | all (in-sample) | {} | {} | {} | {} | {} | {} |",
        cell(a.torque_rms[0], 1e6),
        cell(a.torque_rms[1], 1e6),
        cell(a.torque_rms[2], 1e6),
        cell(a.force_rms[0], 1e3),
        cell(a.force_rms[1], 1e3),
        cell(a.force_rms[2], 1e3)
    );
    for (f, h) in &id.loo {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            f.trained_on.join("+"),
            h.flight,
            cell(h.torque_rms[0], 1e6),
            cell(h.torque_rms[1], 1e6),
            cell(h.torque_rms[2], 1e6),
            cell(h.force_rms[0], 1e3),
            cell(h.force_rms[1], 1e3),
            cell(h.force_rms[2], 1e3)
        );
    }
    let _ = writeln!(s, "\nLOO torque offsets per training pair (N·m):\n");
    for (f, _) in &id.loo {
        let _ = writeln!(
            s,
            "- {}: τ₀ = ({})",
            f.trained_on.join("+"),
            e3(f.torque_offset)
        );
    }
    let _ = writeln!(
        s,
        "\n## How much of the rpm torque shows up as angular acceleration\n"
    );
    let _ = writeln!(s, "Slope (R²) of `J ω̇ + ω×Jω` regressed on the rpm-derived torque `τ_rpm` with Förster's inertia. 1 would mean the logged rpm explain the measured rotation; on these flights only a small fraction of the rpm torque variation appears in the measured rotation (R² ≤ 0.1), consistent with the k-step result that no rpm-driven variant beats holding ω constant at k = 10. (Causes not separated here: rpm-deck noise, thrust dynamics not captured by rpm², the gyro filter; inertia is not refitted.)\n");
    let _ = writeln!(s, "| flight | x | y | z |\n|---|---|---|---|");
    for (f, g) in &id.torque_gain {
        let _ = writeln!(
            s,
            "| {f} | {:.3} ({:.2}) | {:.3} ({:.2}) | {:.3} ({:.2}) |",
            g[0].0, g[0].1, g[1].0, g[1].1, g[2].0, g[2].1
        );
    }
    s
}

fn table(
    s: &mut String,
    curves: &[(String, Curve)],
    title: &str,
    unit: &str,
    get: &dyn Fn(&validate::KErr) -> f64,
) {
    let _ = writeln!(s, "\n**{title}** [{unit}]\n");
    let _ = write!(s, "| k |");
    for (n, _) in curves {
        let _ = write!(s, " {n} |");
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "|---|{}", "---|".repeat(curves.len()));
    for &k in &tol::REPORT_K {
        let _ = write!(s, "| {k} |");
        for (_, c) in curves {
            let _ = write!(s, " {:.3} |", c.get(k - 1).map_or(f64::NAN, get));
        }
        let _ = writeln!(s);
    }
}

/// Markdown report of the validation.
pub fn validation_markdown(id: &Identification, v: &[FlightValidation]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# k-step prediction on the real flights\n");
    let _ = writeln!(s, "Produced by `cargo run -p sysid --release -- validate $RFR_DATA` (library: `sysid::report::validate`).\n");
    let _ = writeln!(s, "Start samples: fresh motion capture (arrived within the last log period), airborne, no log gap in the next {} steps. Start state: mocap pose, on-board velocity (repeated rows removed, interpolated), gyro ω, logged rpm; logged rpm applied with zero-order hold over the logged steps (≈ 1.97 ms), RK4. Truth: mocap pose interpolated across gaps ≤ {} ms, on-board velocity, gyro. RMS over all start samples.\n", tol::K_MAX, tol::MOCAP_MAX_GAP_S * 1e3);
    let _ = writeln!(s, "Predictors: **const-vel** (position advances with the start velocity, attitude with the constant gyro); **naive** (`sim` 3D model, stand kf = {:.3e}, no aero terms, no offset); **identified (LOO)** (kf, τ₀, M, D fitted on the other flights); **+ trim** (τ₀ replaced by the mean rotational residual of the preceding N samples of the same flight — causal, data before the start only; N chosen from {:?} on the other flights, per flight: {}); **swapped** = motors M{} and M{} exchanged.\n", naive_kf(id), tol::TRIM_WINDOWS, v.iter().map(|f| format!("{} {}", f.flight, f.trim_window)).collect::<Vec<_>>().join(", "), tol::SWAP.0 + 1, tol::SWAP.1 + 1);
    let all = pooled(v);
    goals_markdown(&mut s, v, &all);
    let _ = writeln!(s, "![k-step errors](validation-kstep.svg)\n");
    let _ = writeln!(
        s,
        "## All flights pooled ({} start samples)",
        v.iter().map(|f| f.starts).sum::<usize>()
    );
    let main: Vec<(String, Curve)> = all
        .iter()
        .filter(|(n, _)| !n.contains("swapped") && !n.starts_with("ablation"))
        .cloned()
        .collect();
    table(&mut s, &main, "position error", "mm", &|e| {
        e.pos_rms() * 1e3
    });
    table(&mut s, &main, "velocity error", "mm/s", &|e| {
        e.vel_rms() * 1e3
    });
    table(&mut s, &main, "rotation error", "deg", &|e| {
        e.rot_rms().to_degrees()
    });
    table(&mut s, &main, "angular-velocity error", "rad/s", &|e| {
        e.omega_rms()
    });
    let _ = writeln!(
        s,
        "\n## Motor swap (k = 50 angular-velocity error, rad/s)\n"
    );
    let _ = writeln!(s, "| flight | naive | naive, swapped | ratio | identified (LOO) | swapped | ratio | identified + trim | swapped | ratio |\n|---|---|---|---|---|---|---|---|---|---|");
    let mut rows: Vec<(String, Vec<(String, Curve)>)> = v
        .iter()
        .map(|f| (f.flight.clone(), f.curves.clone()))
        .collect();
    rows.push(("pooled".into(), all.clone()));
    for (name, cs) in &rows {
        let w = |n: &str| {
            cs.iter()
                .find(|(m, _)| m == n)
                .and_then(|(_, c)| c.get(tol::K_MAX - 1))
                .map_or(f64::NAN, |e| e.omega_rms())
        };
        let (a, b) = (w(names::NAIVE), w(names::NAIVE_SWAP));
        let (c, d) = (w(names::LOO), w(names::LOO_SWAP));
        let (e, f) = (w(names::LOO_TRIM), w(names::LOO_TRIM_SWAP));
        let _ = writeln!(s, "| {name} | {a:.3} | {b:.3} | {:.2} | {c:.3} | {d:.3} | {:.2} | {e:.3} | {f:.3} | {:.2} |", b / a, d / c, f / e);
    }
    let _ = writeln!(
        s,
        "\n## Ablation: which identified term matters (LOO + trim)\n"
    );
    let _ = writeln!(s, "| flight | predictor | ω k=10 [rad/s] | ω k=50 [rad/s] | v k=10 [mm/s] | v k=50 [mm/s] |\n|---|---|---|---|---|---|");
    for (name, cs) in &rows {
        for n in [
            names::CONST,
            names::LOO_TRIM,
            names::ABL_NO_M,
            names::ABL_NO_D,
        ] {
            if let Some((_, c)) = cs.iter().find(|(m, _)| m == n) {
                let _ = writeln!(
                    s,
                    "| {name} | {n} | {:.3} | {:.3} | {:.1} | {:.1} |",
                    c[9].omega_rms(),
                    c[tol::K_MAX - 1].omega_rms(),
                    c[9].vel_rms() * 1e3,
                    c[tol::K_MAX - 1].vel_rms() * 1e3
                );
            }
        }
    }
    for f in v {
        let _ = writeln!(s, "\n## {} ({} start samples)", f.flight, f.starts);
        let main: Vec<(String, Curve)> = f
            .curves
            .iter()
            .filter(|(n, _)| !n.contains("swapped") && !n.starts_with("ablation"))
            .cloned()
            .collect();
        table(&mut s, &main, "velocity error", "mm/s", &|e| {
            e.vel_rms() * 1e3
        });
        table(&mut s, &main, "angular-velocity error", "rad/s", &|e| {
            e.omega_rms()
        });
        table(&mut s, &main, "position error", "mm", &|e| {
            e.pos_rms() * 1e3
        });
        table(&mut s, &main, "rotation error", "deg", &|e| {
            e.rot_rms().to_degrees()
        });
    }
    s
}

/// The validation goals (docs/validation.md), evaluated on the numbers (met / not met per
/// flight and pooled).
fn goals_markdown(s: &mut String, v: &[FlightValidation], all: &[(String, Curve)]) {
    let mut rows: Vec<(String, &[(String, Curve)])> = v
        .iter()
        .map(|f| (f.flight.clone(), f.curves.as_slice()))
        .collect();
    rows.push(("pooled".into(), all));
    let c = |cs: &[(String, Curve)], n: &str| {
        cs.iter()
            .find(|(m, _)| m == n)
            .map(|(_, c)| c.clone())
            .unwrap_or_default()
    };
    let at = |cv: &Curve, k: usize| cv.get(k - 1).copied().unwrap_or_default();
    let mark = |ok: bool| if ok { "met" } else { "**not met**" };
    let _ = writeln!(
        s,
        "## Goals (evaluated by the same code as `sysid/tests/validation.rs`)\n"
    );
    let _ = writeln!(
        s,
        "| goal | model | {} |\n|---|---|{}",
        rows.iter()
            .map(|r| r.0.as_str())
            .collect::<Vec<_>>()
            .join(" | "),
        "---|".repeat(rows.len())
    );
    for model in [names::LOO, names::LOO_TRIM] {
        let cells: Vec<String> = rows
            .iter()
            .map(|(_, cs)| {
                let (m, k) = (c(cs, model), c(cs, names::CONST));
                let worst = (2..=tol::K_MAX)
                    .map(|j| at(&m, j).vel_rms() / at(&k, j).vel_rms())
                    .fold(0.0, f64::max);
                format!("{} (max ratio {worst:.2})", mark(worst < 1.0))
            })
            .collect();
        let _ = writeln!(
            s,
            "| velocity error < const-vel, every k ≥ 2 | {model} | {} |",
            cells.join(" | ")
        );
    }
    for model in [names::LOO, names::LOO_TRIM] {
        let cells: Vec<String> = rows
            .iter()
            .map(|(_, cs)| {
                let r =
                    at(&c(cs, model), 10).omega_rms() / at(&c(cs, names::CONST), 10).omega_rms();
                format!("{} (ratio {r:.3})", mark(r <= 1.0))
            })
            .collect();
        let _ = writeln!(
            s,
            "| ω error at k = 10 ≤ const-vel | {model} | {} |",
            cells.join(" | ")
        );
    }
    for model in [names::LOO, names::LOO_TRIM] {
        let cells: Vec<String> = rows
            .iter()
            .map(|(_, cs)| {
                let r = at(&c(cs, model), tol::K_MAX).rot_rms()
                    / at(&c(cs, names::CONST), tol::K_MAX).rot_rms();
                format!("{} (ratio {r:.3})", mark(r <= 1.0))
            })
            .collect();
        let _ = writeln!(
            s,
            "| rotation error at k = 50 ≤ const-vel | {model} | {} |",
            cells.join(" | ")
        );
    }
    for (model, swapped, want_big) in [
        (names::LOO, names::LOO_SWAP, true),
        (names::LOO_TRIM, names::LOO_TRIM_SWAP, true),
        (names::NAIVE, names::NAIVE_SWAP, false),
    ] {
        let cells: Vec<String> = rows
            .iter()
            .map(|(_, cs)| {
                let r = at(&c(cs, swapped), tol::K_MAX).omega_rms()
                    / at(&c(cs, model), tol::K_MAX).omega_rms();
                let ok = if want_big {
                    r >= tol::SWAP_RATIO
                } else {
                    r < tol::SWAP_RATIO
                };
                format!("{} (ratio {r:.2})", mark(ok))
            })
            .collect();
        let what = if want_big {
            "swap M2↔M3: k = 50 ω error ≥ 1.5×"
        } else {
            "swap M2↔M3: k = 50 ω error < 1.5× (naive)"
        };
        let _ = writeln!(s, "| {what} | {model} | {} |", cells.join(" | "));
    }
    let _ = writeln!(s, "\nAll model parameters here are leave-one-flight-out: each flight is predicted with terms fitted on the other flights, and the trim window is chosen on those flights too. The constant torque offset does not transfer between flights (its pitch component changes sign between training sets, see docs/sysid.md), which is why the plain LOO model fails the angular goals.\n");
    let _ = writeln!(s, "What each term is, physically:\n\n- **velocity moment M** (`J ω̇ + ω×Jω − τ_rpm = τ₀ + M v_b`): the rotor-drag / blade-flapping moment. A rotor moving edgewise through the air flaps its disc back against the motion and tilts its thrust, a moment proportional to the in-plane body velocity (Mahony, Kumar, Corke 2012, \"Multirotor aerial vehicles\", IEEE RAM 19(3), sec. \"Blade flapping\"; Faessler et al. 2018, IEEE RA-L 3(2), eq. 4). Dropping it makes the k = 10 ω error worse on every flight (ablation row).\n- **causal trim**: what the model still misses — the offset of the centre of mass from the thrust centre (a battery placed differently each flight turns the total thrust into a torque) and the non-linear part of the rotor-drag moment — changes with thrust and manoeuvre within a fraction of a second. It is estimated as a disturbance observer would (Chen et al. 2016, IEEE TIE 63(2)): the mean rotational residual over a short window before each start, from data before the start only. One window per flight is chosen on the other flights (the sets above): the candidate that meets the goals on every training flight with the largest margin (the smallest worst-flight ratio against constant velocity over ω at k = 10, rotation at k = 50 and velocity at every k ≥ 2), each flight counted once. Choosing it by the pooled k = 10 ω error instead let the continuously yawing jana01, half of all samples, pick 25 samples for the four other flights, which missed rotation at k = 50 on jana20 and jana23 by 1–2 %. A fixed 1 s window, as before, met the k = 10 ω goal on none of the flights.\n- **motor lag in the rpm reconstruction**: where an rpm channel is broken (jana20, jana23: rpm.m1), it is rebuilt from its PWM through a first-order lag (motor and propeller inertia; Förster 2015, ETH Zürich, sec. 3.3), fitted on the other motors of the same flight; the static map put every torque step tens of milliseconds early and failed the k = 10 ω goal on both.\n");
    let _ = writeln!(s, "Tried for the rotation goal and not kept: a battery-voltage PWM map for the rebuilt channel (pm.vbatMV is stuck at 3.700 V on jana23 as well as jana20, so the motor voltage is unknown there); an angular-rate damping moment `−K ω` fitted with the velocity moment (its sign differs from flight to flight: no consistent term); scaling the rebuilt channel (+5 % met rotation on jana20 but broke its velocity goal, and would be a per-flight fit).\n");
}
