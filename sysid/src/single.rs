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
        p.thrust_coefficient = kf.kf;
        let header = format!(
            "# Crazyflie 2.1 stock parameters with the thrust coefficient fitted by\n\
             #   rfr sysid {}\n\
             # (thrust stand; everything else from sim::params::crazyflie21_stock()).\n\
             # PWM -> thrust maps (not used by the simulator, which takes rpm):\n{maps}",
            path.display()
        );
        (p, header)
    } else {
        let f = crate::flight::Flight::load(path)
            .with_context(|| format!("cannot load flight log {}", path.display()))?;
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
    })
}

/// The predictors of a one-log validation, by name: constant velocity, the model with
/// the given parameters, the model with the causal torque trim.
pub const LOG_PREDICTORS: [&str; 3] = ["const-vel", "model", "model + trim"];

/// k-step prediction of one flight log.
#[derive(Clone, Debug)]
pub struct LogValidation {
    /// Start samples used.
    pub starts: usize,
    /// One k-step curve per [`LOG_PREDICTORS`] entry.
    pub curves: Vec<(&'static str, Curve)>,
    /// The markdown report (table of [`crate::tolerances::REPORT_K`] rows).
    pub markdown: String,
    /// The same rows as (label, value) pairs after the flight's own rows.
    pub table: Vec<(String, String)>,
}

/// k-step prediction of the flight at `path` by the [`LOG_PREDICTORS`] with the
/// parameters `params` gives once the log has loaded (`params_label` names them in the
/// report).
///
/// # Errors
/// An unusable log, parameters that cannot be had, no start samples, or a failed
/// prediction.
pub fn validate_log(
    path: &Path,
    params: impl FnOnce() -> Result<QuadrotorParams>,
    params_label: &str,
) -> Result<LogValidation> {
    let f = crate::flight::Flight::load(path)
        .with_context(|| format!("cannot use {} as a flight log", path.display()))?;
    let params = params()?;
    let starts = v::start_samples(&f);
    if starts.is_empty() {
        anyhow::bail!(
            "{}: no start samples (needs motion capture and {} clean airborne steps)",
            path.display(),
            crate::tolerances::K_MAX
        );
    }
    let model = |trim| Predictor::Model {
        params: Box::new(params.clone()),
        swap: None,
        trim,
    };
    let preds = [
        (LOG_PREDICTORS[0], Predictor::ConstantVelocity),
        (LOG_PREDICTORS[1], model(false)),
        (LOG_PREDICTORS[2], model(true)),
    ];
    let mut curves = Vec::new();
    for (n, p) in &preds {
        curves.push((*n, v::run(&f, p, &starts)?));
    }
    let mut table = vec![
        ("flight".to_string(), path.display().to_string()),
        ("start samples".to_string(), starts.len().to_string()),
        ("parameters".to_string(), params_label.to_string()),
    ];
    let mut md = format!(
        "# k-step prediction: {}\n\n{} start samples; RMS position [mm] / rotation [deg].\n\n| k |",
        path.display(),
        starts.len()
    );
    for (n, _) in &curves {
        md += &format!(" {n} |");
    }
    md += &format!("\n|---|{}\n", "---|".repeat(curves.len()));
    for &k in &crate::tolerances::REPORT_K {
        let cells: Vec<String> = curves
            .iter()
            .map(|(_, c)| {
                c.get(k - 1).map_or("–".into(), |e| {
                    format!("{:.2} / {:.3}", e.pos_rms() * 1e3, e.rot_rms().to_degrees())
                })
            })
            .collect();
        md += &format!("| {k} | {} |\n", cells.join(" | "));
        table.push((
            format!("k = {k}: pos [mm] / rot [deg]"),
            curves
                .iter()
                .zip(&cells)
                .map(|((n, _), c)| format!("{n} {c}"))
                .collect::<Vec<_>>()
                .join("; "),
        ));
    }
    Ok(LogValidation {
        starts: starts.len(),
        curves,
        markdown: md,
        table,
    })
}
