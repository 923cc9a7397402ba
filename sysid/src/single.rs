//! Identification and k-step validation from one file (`rfr sysid FILE`,
//! `rfr validate LOG`): a thrust-stand CSV or one flight log, where the folder commands
//! ([`crate::report`]) use every flight with held-out checks.
//!
//! One flight gives no held-out check: its parameters fit that flight only.

use crate::validate::{self as v, Curve, Predictor};
use anyhow::{Context, Result};
use sim::QuadrotorParams;
use std::path::Path;

/// Parameters identified from one file, the comment header of their parameter file,
/// and the fit's lines for the terminal.
#[derive(Clone, Debug)]
pub struct FileFit {
    /// The identified parameter set (validated).
    pub params: QuadrotorParams,
    /// TOML comment lines saying where the parameters come from.
    pub header: String,
    /// Fit statistics, one line each.
    pub lines: Vec<String>,
    /// Where a damaged flight log was cut (read up to its first damage), if it was.
    pub warning: Option<String>,
}

impl FileFit {
    /// The parameter file: header, then the parameters as TOML.
    ///
    /// # Errors
    /// The parameters cannot be written as TOML.
    pub fn toml(&self) -> Result<String> {
        let body = self
            .params
            .to_toml_string()
            .map_err(|e| anyhow::anyhow!("cannot write parameters: {e}"))?;
        Ok(format!("{}{body}", self.header))
    }
}

/// Identification from one file: a `.csv` is a thrust-stand table (thrust coefficient
/// and PWM maps onto the stock parameters), anything else a uSD flight log with motion
/// capture (thrust coefficient, torque offset, velocity moment and drag onto the 34.7 g
/// logging configuration).
///
/// # Errors
/// An unreadable file, a failed fit, or identified parameters that are not valid.
pub fn identify_file(path: &Path) -> Result<FileFit> {
    identify_file_with(path, true)
}

/// [`identify_file`], where a damaged flight log is read up to its first damage with a
/// warning ([`FileFit::warning`]) unless `strict`, which refuses it.
///
/// # Errors
/// As [`identify_file`].
pub fn identify_file_with(path: &Path, strict: bool) -> Result<FileFit> {
    let mut warning = None;
    let is_csv = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    let mut lines = Vec::new();
    let (params, header) = if is_csv {
        let rows = crate::stand::read_stand(path)
            .with_context(|| format!("cannot read thrust-stand CSV {}", path.display()))?;
        let kf = crate::stand::fit_kf(&rows)
            .with_context(|| format!("thrust-coefficient fit on {} failed", path.display()))?;
        lines.push(format!(
            "thrust coefficient   {:.4e} N/rpm² (R² {:.4}, {} rows)",
            kf.kf, kf.r2, kf.n
        ));
        let mut maps = String::new();
        for m in crate::stand::PwmModel::ALL {
            let f = crate::stand::fit_pwm(&rows, m)
                .with_context(|| format!("PWM map fit on {} failed", path.display()))?;
            lines.push(format!(
                "PWM map {:<40} rms {:.4} N, cross-validated {:.4} N",
                m.formula(),
                f.rms,
                f.cv_rms
            ));
            maps.push_str(&format!(
                "#   {} : coefficients {:?} (rms {:.4} N)\n",
                m.formula(),
                f.coef,
                f.rms
            ));
        }
        let mut p = QuadrotorParams::crazyflie21_stock();
        p.airframe.thrust_coefficient = kf.kf;
        let header = format!(
            "# Crazyflie 2.1 stock parameters with the thrust coefficient fitted by\n\
             #   rfr sysid {}\n\
             # (thrust stand; everything else from sim::params::crazyflie21_stock()).\n\
             # PWM -> thrust maps (not used by the simulator, which takes rpm):\n{maps}",
            path.display()
        );
        (p, header)
    } else {
        let cant = || format!("cannot load flight log {}", path.display());
        let log = if strict {
            flightlog::Log::from_file(path).with_context(cant)?
        } else {
            let p = flightlog::Log::from_file_partial(path).with_context(cant)?;
            warning = p.damage.map(|d| format!("{}: {d}", path.display()));
            p.log
        };
        let name = path.file_name().map_or_else(
            || "flight".to_string(),
            |s| s.to_string_lossy().into_owned(),
        );
        let f = crate::flight::Flight::from_log(&name, &log).with_context(cant)?;
        let base = QuadrotorParams::crazyflie21_logging();
        let fit = crate::fit::fit_aero(&[&f], &base)
            .with_context(|| format!("identification on {} failed", path.display()))?;
        let p = fit.params(&base);
        let header = format!(
            "# Crazyflie 2.1 logging configuration identified from one flight by\n\
             #   rfr sysid {}\n\
             # (thrust coefficient, torque offset, velocity moment, linear drag; the rest\n\
             # from sim::params::crazyflie21_logging()). One flight: no held-out check —\n\
             # `rfr sysid DATA` on a folder fits all flights with leave-one-out residuals.\n",
            path.display()
        );
        (p, header)
    };
    params
        .validate()
        .map_err(|e| anyhow::anyhow!("identified parameters are not valid: {e}"))?;
    Ok(FileFit {
        params,
        header,
        lines,
        warning,
    })
}

/// The predictors of a one-log validation, by name: constant velocity, the model with
/// the given parameters, the model with the causal torque trim, and that model with motors
/// M2 and M3 exchanged (the swap check).
pub const LOG_PREDICTORS: [&str; 4] = [
    "const-vel",
    "model",
    "model + trim",
    "model + trim, swapped",
];

/// k-step prediction of one flight log.
#[derive(Clone, Debug)]
pub struct LogValidation {
    /// Start samples used.
    pub starts: usize,
    /// One k-step curve per [`LOG_PREDICTORS`] entry.
    pub curves: Vec<(&'static str, Curve)>,
    /// The markdown report (tables of [`crate::tolerances::REPORT_K`] rows).
    pub markdown: String,
    /// The goals and the rows as (label, value) pairs after the flight's own rows.
    pub table: Vec<(String, String)>,
    /// Where a damaged log was cut (read up to its first damage), if it was.
    pub warning: Option<String>,
}

/// k-step prediction of the flight at `path` by the [`LOG_PREDICTORS`] with the
/// parameters `params` gives once the log has loaded (`params_label` names them in the
/// report): position, velocity, rotation and angular velocity against the
/// constant-velocity baseline, and the swap check — what the folder mode reports per
/// flight. The trim window is [`crate::tolerances::TRIM_WINDOW_ONE_LOG`] (one log has no
/// other flights to choose it on). A damaged log is read up to its first damage with a
/// warning, or refused with `strict`.
///
/// # Errors
/// An unusable log, parameters that cannot be had, no start samples, or a failed
/// prediction.
pub fn validate_log(
    path: &Path,
    params: impl FnOnce() -> Result<QuadrotorParams>,
    params_label: &str,
    strict: bool,
) -> Result<LogValidation> {
    let cant = || format!("cannot use {} as a flight log", path.display());
    let (log, warning) = if strict {
        (flightlog::Log::from_file(path).with_context(cant)?, None)
    } else {
        let p = flightlog::Log::from_file_partial(path).with_context(cant)?;
        let w = p.damage.map(|d| format!("{}: {d}", path.display()));
        (p.log, w)
    };
    let name = path.file_name().map_or_else(
        || "flight".to_string(),
        |s| s.to_string_lossy().into_owned(),
    );
    let f = crate::flight::Flight::from_log(&name, &log).with_context(cant)?;
    let params = params()?;
    let starts = v::start_samples(&f);
    if starts.is_empty() {
        anyhow::bail!(
            "{}: no start samples (needs motion capture and {} clean airborne steps)",
            path.display(),
            crate::tolerances::K_MAX
        );
    }
    let model = |trim: bool, swap: bool| Predictor::Model {
        params: Box::new(params.clone()),
        swap: swap.then_some(crate::tolerances::SWAP),
        trim: trim.then_some(crate::tolerances::TRIM_WINDOW_ONE_LOG),
    };
    let preds = [
        (LOG_PREDICTORS[0], Predictor::ConstantVelocity),
        (LOG_PREDICTORS[1], model(false, false)),
        (LOG_PREDICTORS[2], model(true, false)),
        (LOG_PREDICTORS[3], model(true, true)),
    ];
    let mut curves = Vec::new();
    for (n, p) in &preds {
        curves.push((*n, v::run(&f, p, &starts)?));
    }
    let at = |i: usize, k: usize| curves[i].1.get(k - 1).copied().unwrap_or_default();
    let k_max = crate::tolerances::K_MAX;
    let vel_worst = (2..=k_max)
        .map(|k| at(2, k).vel_rms() / at(0, k).vel_rms())
        .fold(0.0, f64::max);
    let w10 = at(2, 10).omega_rms() / at(0, 10).omega_rms();
    let r50 = at(2, k_max).rot_rms() / at(0, k_max).rot_rms();
    let swap = at(3, k_max).omega_rms() / at(2, k_max).omega_rms();
    let mark = |ok: bool| if ok { "met" } else { "not met" };
    let goals = [
        (
            "velocity < const-vel, every k ≥ 2 (model + trim)",
            format!("{} (max ratio {vel_worst:.2})", mark(vel_worst < 1.0)),
        ),
        (
            "ω at k = 10 ≤ const-vel (model + trim)",
            format!("{} (ratio {w10:.3})", mark(w10 <= 1.0)),
        ),
        (
            "rotation at k = 50 ≤ const-vel (model + trim)",
            format!("{} (ratio {r50:.3})", mark(r50 <= 1.0)),
        ),
        (
            "swap M2↔M3: k = 50 ω error ≥ 1.5×",
            format!(
                "{} (ratio {swap:.2})",
                mark(swap >= crate::tolerances::SWAP_RATIO)
            ),
        ),
    ];
    let mut table = vec![
        ("flight".to_string(), path.display().to_string()),
        ("start samples".to_string(), starts.len().to_string()),
        ("parameters".to_string(), params_label.to_string()),
    ];
    if let Some(w) = &warning {
        table.push(("warning".to_string(), w.clone()));
    }
    let mut md = format!(
        "# k-step prediction: {}\n\n{} start samples; parameters: {params_label}; trim window {} samples.\n\n## Goals\n\n| goal | result |\n|---|---|\n",
        path.display(),
        starts.len(),
        crate::tolerances::TRIM_WINDOW_ONE_LOG
    );
    for (g, r) in &goals {
        md += &format!("| {g} | {r} |\n");
        table.push((g.to_string(), r.clone()));
    }
    type Metric = fn(&crate::validate::KErr) -> f64;
    let metrics: [(&str, &str, Metric); 4] = [
        ("position error", "mm", |e| e.pos_rms() * 1e3),
        ("velocity error", "mm/s", |e| e.vel_rms() * 1e3),
        ("rotation error", "deg", |e| e.rot_rms().to_degrees()),
        ("angular-velocity error", "rad/s", |e| e.omega_rms()),
    ];
    for (title, unit, f) in metrics {
        md += &format!("\n## {title} [{unit}]\n\n| k |");
        for (n, _) in &curves {
            md += &format!(" {n} |");
        }
        md += &format!("\n|---|{}\n", "---|".repeat(curves.len()));
        for &k in &crate::tolerances::REPORT_K {
            let cells: Vec<String> = curves
                .iter()
                .map(|(_, c)| c.get(k - 1).map_or("–".into(), |e| format!("{:.3}", f(e))))
                .collect();
            md += &format!("| {k} | {} |\n", cells.join(" | "));
            if k == 10 || k == k_max {
                table.push((
                    format!("k = {k}: {title} [{unit}]"),
                    curves
                        .iter()
                        .zip(&cells)
                        .map(|((n, _), c)| format!("{n} {c}"))
                        .collect::<Vec<_>>()
                        .join("; "),
                ));
            }
        }
    }
    Ok(LogValidation {
        starts: starts.len(),
        curves,
        markdown: md,
        table,
        warning,
    })
}
