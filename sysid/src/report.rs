//! The `fit` and `validate` commands as library functions (the CLI's `rfr sysid` and
//! `rfr validate` call these), and their markdown reports.

use crate::fit::{self, AeroFit, HeldOut, HoverCheck};
use crate::flight::{Flight, RpmRepair};
use crate::stand::{self, KfFit, PwmFit, PwmModel};
use crate::tolerances as tol;
use crate::validate::{self, Curve, Predictor};
use crate::{SysidError, STAND_CSV};
use sim::QuadrotorParams;
use std::fmt::Write as _;
use std::path::Path;

/// Everything `fit` produces.
#[derive(Debug, Clone)]
pub struct Identification {
    /// Thrust-stand kf fit.
    pub stand_kf: KfFit,
    /// Thrust-stand PWM maps.
    pub pwm: Vec<PwmFit>,
    /// Hover consistency per flight.
    pub hover: Vec<HoverCheck>,
    /// PWM maps checked on the flights with a working battery reading:
    /// (flight, model, mean of Σ f(pwm, vbat) / (m a_z)).
    pub pwm_on_flights: Vec<(String, PwmModel, f64)>,
    /// Per flight: slope and R² of `J ω̇ + ω×Jω` on `τ_rpm` per axis ([`fit::torque_gain`]).
    pub torque_gain: Vec<(String, [(f64, f64); 3])>,
    /// Repaired rpm channels (flight, repair).
    pub repairs: Vec<(String, RpmRepair)>,
    /// Fit on all flights.
    pub all: AeroFit,
    /// Leave-one-flight-out: fit on the others, evaluated on this one.
    pub loo: Vec<(AeroFit, HeldOut)>,
    /// The parameter set written to the file (fit on all flights).
    pub params: QuadrotorParams,
    /// The prepared flights.
    pub flights: Vec<Flight>,
    /// Gyro scale and bias from motion capture (all flights).
    pub gyro: fit::GyroCalibration,
}

pub use crate::discover::{
    discover_flights, discover_flights_with, load_flights, usd_logs, Discovered,
};

/// Runs the whole identification on the shared data folder.
pub fn identify(data: &Path) -> Result<Identification, SysidError> {
    let rows = stand::read_stand(&data.join(STAND_CSV))?;
    let stand_kf = stand::fit_kf(&rows)?;
    let pwm = PwmModel::ALL
        .iter()
        .map(|&m| stand::fit_pwm(&rows, m))
        .collect::<Result<Vec<_>, _>>()?;
    let flights = load_flights(data)?;
    let base = QuadrotorParams::crazyflie21_logging();
    let hover = flights
        .iter()
        .map(|f| fit::hover_check(f, &base, stand_kf.kf))
        .collect();
    let repairs = flights
        .iter()
        .filter_map(|f| f.repair.clone().map(|r| (f.name.clone(), r)))
        .collect();
    let mut pwm_on_flights = Vec::new();
    for f in &flights {
        if f.vbat.windows(2).all(|w| w[0] == w[1]) {
            continue; // stuck battery reading (jana20)
        }
        for p in &pwm {
            let (mut s, mut n) = (0.0, 0usize);
            for i in (0..f.len()).filter(|&i| f.airborne[i]) {
                let t: f64 = f.pwm[i].iter().map(|&u| p.thrust(u, f.vbat[i])).sum();
                s += t / (base.mass * f.acc[i].z());
                n += 1;
            }
            pwm_on_flights.push((f.name.clone(), p.model, s / n.max(1) as f64));
        }
    }
    let refs: Vec<&Flight> = flights.iter().collect();
    let all = fit::fit_aero(&refs, &base)?;
    let mut loo = Vec::new();
    for (k, test) in flights.iter().enumerate() {
        let train: Vec<&Flight> = flights
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != k)
            .map(|(_, f)| f)
            .collect();
        let f = fit::fit_aero(&train, &base)?;
        let h = fit::held_out(test, &f, &base);
        loo.push((f, h));
    }
    let torque_gain = flights
        .iter()
        .map(|f| (f.name.clone(), fit::torque_gain(f, &base, all.kf)))
        .collect();
    let gyro = fit::gyro_calibration(&refs)?;
    let params = all.params(&base);
    params
        .validate()
        .map_err(|e| SysidError::Params(e.to_string()))?;
    Ok(Identification {
        gyro,
        stand_kf,
        pwm,
        hover,
        pwm_on_flights,
        torque_gain,
        repairs,
        all,
        loo,
        params,
        flights,
    })
}

/// The parameter file text: a comment header, then `sim`'s TOML format.
pub fn params_toml(id: &Identification) -> Result<String, SysidError> {
    let body = id
        .params
        .to_toml_string()
        .map_err(|e| SysidError::Params(e.to_string()))?;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Crazyflie 2.1, 34.7 g logging configuration, identified by"
    );
    let _ = writeln!(s, "#   cargo run -p sysid --release -- fit $RFR_DATA");
    let _ = writeln!(
        s,
        "# from the shared flights {} (do not edit by hand).",
        id.all.trained_on.join(", ")
    );
    let _ = writeln!(s, "# thrust_coefficient: hover balance m a_z = kf Σrpm² on the flights (thrust stand: {:.4e}).", id.stand_kf.kf);
    let _ = writeln!(
        s,
        "# torque_offset, velocity_moment: least squares on J ω̇ + ω×Jω − τ_rpm."
    );
    let _ = writeln!(
        s,
        "# linear_drag: least squares on the force residual (negative fits set to 0)."
    );
    let _ = writeln!(
        s,
        "# Mass, inertia, arm, κ, limits, gravity: crazyflie21_logging() (sources in sim::params)."
    );
    let _ = writeln!(
        s,
        "# The PWM -> thrust maps are reported in docs/sysid.md (the simulator takes rpm)."
    );
    s.push_str(&body);
    Ok(s)
}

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
    let _ = writeln!(s, "Produced by `cargo run -p sysid --release -- fit $RFR_DATA` (writes this file and `sysid/params/cf21-logging-identified.toml`).\n");
    let _ = writeln!(s, "## Thrust stand\n");
    let k = &id.stand_kf;
    let _ = writeln!(s, "`T − tare = kf Σ rpm_i²` on {} rows (all motors > {} rpm): **kf = {:.4e} N/rpm²**, tare (mean reading with motors stopped) {:.4} N, RMS residual {:.4} N (of up to 0.49 N), R² {:.5}.\n", k.n, stand::MIN_RPM, k.kf, k.tare, k.rms, k.r2);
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
    let _ = writeln!(s, "\nThe z scale comes almost entirely from the continuously yawing flight (jana01, ≈ 110°/s for most of the flight): its gyro z integrates to less yaw than motion capture sees. x and y turn only back and forth by a few degrees, so their sums of |rotation| are mostly small swings and their scales are weakly determined. `rfr replay` applies `s` as a calibration.");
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
    let _ = writeln!(s, "RMS of the torque residual `J ω̇ + ω×Jω − τ_rpm` [µN·m] and of the force residual [mN], before → after subtracting the identified terms. LOO rows: fitted on the other two flights.\n");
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

/// Validation results of one flight.
#[derive(Debug, Clone)]
pub struct FlightValidation {
    /// Flight name.
    pub flight: String,
    /// Number of start samples.
    pub starts: usize,
    /// (predictor name, error curve).
    pub curves: Vec<(String, Curve)>,
    /// Causal trim window used for this flight \[samples\], chosen on the other flights.
    pub trim_window: usize,
}

impl FlightValidation {
    /// The curve of a predictor by name.
    pub fn curve(&self, name: &str) -> Option<&Curve> {
        self.curves.iter().find(|(n, _)| n == name).map(|(_, c)| c)
    }
}

/// Predictor names used in the reports.
pub mod names {
    /// Constant velocity.
    pub const CONST: &str = "const-vel";
    /// Naive rigid body (thrust-stand kf, no aero terms).
    pub const NAIVE: &str = "naive";
    /// Identified terms, fitted on the other two flights.
    pub const LOO: &str = "identified (LOO)";
    /// LOO terms with the causal torque trim.
    pub const LOO_TRIM: &str = "identified (LOO) + trim";
    /// Naive with swapped motors.
    pub const NAIVE_SWAP: &str = "naive, swapped";
    /// LOO with swapped motors.
    pub const LOO_SWAP: &str = "identified (LOO), swapped";
    /// LOO + trim with swapped motors.
    pub const LOO_TRIM_SWAP: &str = "identified (LOO) + trim, swapped";
    /// Ablation: LOO + trim without the velocity moment.
    pub const ABL_NO_M: &str = "ablation: LOO + trim, M = 0";
    /// Ablation: LOO + trim without linear drag.
    pub const ABL_NO_D: &str = "ablation: LOO + trim, D = 0";
}

/// Runs the k-step validation on every flight with the LOO parameters of `id`.
pub fn validate(id: &Identification) -> Result<Vec<FlightValidation>, SysidError> {
    let naive = QuadrotorParams {
        thrust_coefficient: id.stand_kf.kf,
        ..QuadrotorParams::crazyflie21_logging()
    };
    let base = QuadrotorParams::crazyflie21_logging();
    let mut out = Vec::new();
    for (k, (f, (loo, _))) in id.flights.iter().zip(&id.loo).enumerate() {
        let lp = loo.params(&base);
        let train: Vec<&Flight> = (id.flights.iter().enumerate())
            .filter(|&(j, _)| j != k)
            .map(|(_, g)| g)
            .collect();
        let window = validate::select_trim_window(&train, &lp)?;
        let model = |params: &QuadrotorParams, swap: bool, trim: bool| Predictor::Model {
            params: Box::new(params.clone()),
            swap: swap.then_some(tol::SWAP),
            trim: trim.then_some(window),
        };
        let preds: Vec<(&str, Predictor)> = vec![
            (names::CONST, Predictor::ConstantVelocity),
            (names::NAIVE, model(&naive, false, false)),
            (names::LOO, model(&lp, false, false)),
            (names::LOO_TRIM, model(&lp, false, true)),
            (names::NAIVE_SWAP, model(&naive, true, false)),
            (names::LOO_SWAP, model(&lp, true, false)),
            (names::LOO_TRIM_SWAP, model(&lp, true, true)),
            (
                names::ABL_NO_M,
                model(
                    &QuadrotorParams {
                        velocity_moment: [[0.0; 2]; 3],
                        ..lp.clone()
                    },
                    false,
                    true,
                ),
            ),
            (
                names::ABL_NO_D,
                model(
                    &QuadrotorParams {
                        linear_drag: [0.0; 3],
                        ..lp.clone()
                    },
                    false,
                    true,
                ),
            ),
        ];
        let starts = validate::start_samples(f);
        let mut curves = Vec::new();
        for (n, p) in preds {
            curves.push((n.to_string(), validate::run(f, &p, &starts)?));
        }
        out.push(FlightValidation {
            flight: f.name.clone(),
            starts: starts.len(),
            curves,
            trim_window: window,
        });
    }
    Ok(out)
}

/// Pools the flights into one curve per predictor.
pub fn pooled(v: &[FlightValidation]) -> Vec<(String, Curve)> {
    let Some(first) = v.first() else {
        return Vec::new();
    };
    first
        .curves
        .iter()
        .map(|(n, _)| {
            let cs: Vec<&Curve> = v.iter().filter_map(|f| f.curve(n)).collect();
            (n.clone(), validate::pool(&cs))
        })
        .collect()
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
    let _ = writeln!(s, "Predictors: **const-vel** (position advances with the start velocity, attitude with the constant gyro); **naive** (`sim` 3D model, thrust-stand kf = {:.3e}, no aero terms, no offset); **identified (LOO)** (kf, τ₀, M, D fitted on the other two flights); **+ trim** (τ₀ replaced by the mean rotational residual of the preceding N samples of the same flight — causal, data before the start only; N chosen from {:?} on the other flights, per flight: {}); **swapped** = motors M{} and M{} exchanged.\n", id.stand_kf.kf, tol::TRIM_WINDOWS, v.iter().map(|f| format!("{} {}", f.flight, f.trim_window)).collect::<Vec<_>>().join(", "), tol::SWAP.0 + 1, tol::SWAP.1 + 1);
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

/// Writes text to a file, creating parent folders.
pub fn write_file(path: &Path, text: &str) -> Result<(), SysidError> {
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(|source| SysidError::Io {
            path: d.to_path_buf(),
            source,
        })?;
    }
    std::fs::write(path, text).map_err(|source| SysidError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// SVG figure of the pooled velocity and angular-velocity error against k (log scale),
/// for the four main predictors. Plain SVG, no fonts beyond the viewer's default.
pub fn validation_svg(v: &[FlightValidation]) -> String {
    let all = pooled(v);
    let series = [
        (names::CONST, "#555555"),
        (names::NAIVE, "#d62728"),
        (names::LOO, "#ff7f0e"),
        (names::LOO_TRIM, "#1f77b4"),
    ];
    let (w, h, m) = (420.0f64, 300.0f64, 55.0f64);
    let mut s = String::new();
    let _ = writeln!(s, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" font-family=\"sans-serif\" font-size=\"11\">", 2.0 * w, h + 40.0);
    let _ = writeln!(s, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>");
    type Getter = fn(&validate::KErr) -> f64;
    let panels: [(&str, Getter); 2] = [
        ("velocity error [m/s]", |e| e.vel_rms()),
        ("angular-velocity error [rad/s]", |e| e.omega_rms()),
    ];
    for (pi, (title, get)) in panels.iter().enumerate() {
        let x0 = pi as f64 * w;
        let vals: Vec<f64> = series
            .iter()
            .filter_map(|(n, _)| all.iter().find(|(m, _)| m == n))
            .flat_map(|(_, c)| c.iter().map(get))
            .filter(|x| x.is_finite() && *x > 0.0)
            .collect();
        let lo = vals
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            .log10()
            .floor();
        let hi = vals
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
            .log10()
            .ceil();
        let px = |k: f64| x0 + m + (k - 1.0) / (tol::K_MAX as f64 - 1.0) * (w - 1.5 * m);
        let py = |y: f64| h - m + 20.0 - (y.log10() - lo) / (hi - lo).max(1e-9) * (h - 1.5 * m);
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"16\" font-size=\"13\">{title} (pooled, LOO)</text>",
            x0 + m
        );
        let _ = writeln!(
            s,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"black\"/>",
            px(1.0),
            py(10f64.powf(hi)),
            px(tol::K_MAX as f64) - px(1.0),
            py(10f64.powf(lo)) - py(10f64.powf(hi))
        );
        let mut e = lo;
        while e <= hi {
            let y = py(10f64.powf(e));
            let _ = writeln!(
                s,
                "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">1e{}</text>",
                px(1.0) - 4.0,
                y + 4.0,
                e as i32
            );
            e += 1.0;
        }
        for k in [1usize, 10, 20, 30, 40, 50] {
            let _ = writeln!(
                s,
                "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{k}</text>",
                px(k as f64),
                py(10f64.powf(lo)) + 14.0
            );
        }
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">k (steps of ≈2 ms)</text>",
            px(25.0),
            py(10f64.powf(lo)) + 28.0
        );
        for (li, (n, col)) in series.iter().enumerate() {
            let Some((_, c)) = all.iter().find(|(m, _)| m == n) else {
                continue;
            };
            let pts: Vec<String> = c
                .iter()
                .enumerate()
                .filter(|(_, e)| get(e).is_finite() && get(e) > 0.0)
                .map(|(k, e)| format!("{:.1},{:.1}", px(k as f64 + 1.0), py(get(e))))
                .collect();
            let _ = writeln!(
                s,
                "<polyline fill=\"none\" stroke=\"{col}\" stroke-width=\"1.6\" points=\"{}\"/>",
                pts.join(" ")
            );
            // Legend in the lower right, where the curves never are (errors grow with k).
            let ly = py(10f64.powf(lo)) - 12.0 - 13.0 * (series.len() - 1 - li) as f64;
            let _ = writeln!(s, "<line x1=\"{}\" y1=\"{ly}\" x2=\"{}\" y2=\"{ly}\" stroke=\"{col}\" stroke-width=\"2\"/><text x=\"{}\" y=\"{}\">{n}</text>", px(26.0), px(29.0), px(30.0), ly + 4.0);
        }
    }
    let _ = writeln!(s, "</svg>");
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
    let _ = writeln!(s, "What each term is, physically:\n\n- **velocity moment M** (`J ω̇ + ω×Jω − τ_rpm = τ₀ + M v_b`): the rotor-drag / blade-flapping moment. A rotor moving edgewise through the air flaps its disc back against the motion and tilts its thrust, a moment proportional to the in-plane body velocity (Mahony, Kumar, Corke 2012, \"Multirotor aerial vehicles\", IEEE RAM 19(3), sec. \"Blade flapping\"; Faessler et al. 2018, IEEE RA-L 3(2), eq. 4). Dropping it makes the k = 10 ω error worse on every flight (ablation row).\n- **causal trim**: what the model still misses — the offset of the centre of mass from the thrust centre (a battery placed differently each flight turns the total thrust into a torque) and the non-linear part of the rotor-drag moment — changes with thrust and manoeuvre within a fraction of a second. It is estimated as a disturbance observer would (Chen et al. 2016, IEEE TIE 63(2)): the mean rotational residual over a short window before each start, from data before the start only. One window per flight is chosen on the other flights (the sets above); a fixed 1 s window, as before, met the k = 10 ω goal on none of the flights.\n- **motor lag in the rpm reconstruction**: where an rpm channel is broken (jana20, jana23: rpm.m1), it is rebuilt from its PWM through a first-order lag (motor and propeller inertia; Förster 2015, ETH Zürich, sec. 3.3), fitted on the other motors of the same flight; the static map put every torque step tens of milliseconds early and failed the k = 10 ω goal on both.\n");
}
