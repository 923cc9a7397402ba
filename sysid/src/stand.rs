//! Static thrust-stand fits: thrust coefficient `kf` (`T = kf Σ rpm_i² + c`, `c` the
//! load-cell tare) and the PWM → thrust map with and without battery voltage.
//!
//! Data: the shared Bitcraze 2021 thrust-stand CSV (stock 2.1 propellers), columns
//! `weight[g]` (total of four motors), `pwm`, `vbat[V]`, `rpm1..rpm4`. What it cannot do:
//! dynamic (non-static) thrust, per-motor thrust (the stand measures the sum).

use crate::lsq::{lstsq, residual_stats, LsqError};
use crate::SysidError;
use std::path::Path;

/// Standard gravity used to convert grams-force \[m/s²\].
pub const G0: f64 = 9.80665;

/// One row of the stand data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StandRow {
    /// Total thrust of the four motors \[N\].
    pub thrust: f64,
    /// PWM command 0..65535 (same for all motors).
    pub pwm: f64,
    /// Battery voltage \[V\].
    pub vbat: f64,
    /// Motor speeds \[rpm\].
    pub rpm: [f64; 4],
}

/// Reads the stand CSV.
pub fn read_stand(path: &Path) -> Result<Vec<StandRow>, SysidError> {
    let mut rd = csv::Reader::from_path(path).map_err(|e| SysidError::Csv {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let headers = rd
        .headers()
        .map_err(|e| SysidError::Csv {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?
        .clone();
    let col = |name: &str| {
        headers
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| SysidError::Csv {
                path: path.to_path_buf(),
                message: format!("missing column {name}"),
            })
    };
    let idx = [
        col("weight[g]")?,
        col("pwm")?,
        col("vbat[V]")?,
        col("rpm1")?,
        col("rpm2")?,
        col("rpm3")?,
        col("rpm4")?,
    ];
    let mut out = Vec::new();
    for (line, rec) in rd.records().enumerate() {
        let rec = rec.map_err(|e| SysidError::Csv {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let mut v = [0.0f64; 7];
        for (k, &i) in idx.iter().enumerate() {
            v[k] = rec
                .get(i)
                .and_then(|s| s.trim().parse::<f64>().ok())
                .filter(|x| x.is_finite())
                .ok_or_else(|| SysidError::Csv {
                    path: path.to_path_buf(),
                    message: format!("data line {}: column {} is not a number", line + 2, i + 1),
                })?;
        }
        out.push(StandRow {
            thrust: v[0] * 1e-3 * G0,
            pwm: v[1],
            vbat: v[2],
            rpm: [v[3], v[4], v[5], v[6]],
        });
    }
    Ok(out)
}

/// Thrust-coefficient fit.
#[derive(Debug, Clone, PartialEq)]
pub struct KfFit {
    /// `kf` \[N/rpm²\].
    pub kf: f64,
    /// Tare (load-cell reading with the motors stopped) \[N\].
    pub tare: f64,
    /// RMS residual of the total thrust \[N\].
    pub rms: f64,
    /// R² of the fit.
    pub r2: f64,
    /// Rows used (all four motors spinning above [`MIN_RPM`]).
    pub n: usize,
}

/// Rows with any motor below this speed are not used (the rpm sensor reads 0 there).
pub const MIN_RPM: f64 = 1000.0;

/// Fits `T − tare = kf Σ rpm_i²`, the tare measured as the mean reading of the rows with
/// every motor stopped (a free intercept would absorb the curvature of the real
/// thrust curve and bias kf upwards).
pub fn fit_kf(rows: &[StandRow]) -> Result<KfFit, LsqError> {
    let stopped: Vec<f64> = rows
        .iter()
        .filter(|r| r.rpm.iter().all(|&w| w == 0.0) && r.pwm == 0.0)
        .map(|r| r.thrust)
        .collect();
    let tare = if stopped.is_empty() {
        0.0
    } else {
        stopped.iter().sum::<f64>() / stopped.len() as f64
    };
    let used: Vec<&StandRow> = rows
        .iter()
        .filter(|r| r.rpm.iter().all(|&w| w > MIN_RPM))
        .collect();
    let a: Vec<Vec<f64>> = used
        .iter()
        .map(|r| vec![r.rpm.iter().map(|w| w * w).sum()])
        .collect();
    let y: Vec<f64> = used.iter().map(|r| r.thrust - tare).collect();
    let f = lstsq(&a, &y)?;
    Ok(KfFit {
        kf: f.coef[0],
        tare,
        rms: f.rms,
        r2: f.r2,
        n: f.n,
    })
}

/// A model of per-motor thrust from PWM (and battery voltage).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PwmModel {
    /// `f = a0 + a1 p + a2 p²`, `p = pwm/65535`.
    PwmQuadratic,
    /// `f = a0 + a1 u + a2 u² + a3 u³`, `u = p · vbat` the mean motor voltage \[V\]
    /// (the form of the firmware's battery compensation, CRAZYFLIE.md).
    MotorVoltageCubic,
    /// `f = a0 + a1 p + a2 p² + a3 p·vbat + a4 p²·vbat`.
    PwmVbatBilinear,
}

impl PwmModel {
    /// All models, in report order.
    pub const ALL: [PwmModel; 3] = [
        PwmModel::PwmQuadratic,
        PwmModel::MotorVoltageCubic,
        PwmModel::PwmVbatBilinear,
    ];
    /// Regressors of one operating point.
    pub fn features(self, pwm: f64, vbat: f64) -> Vec<f64> {
        let p = pwm / 65535.0;
        match self {
            PwmModel::PwmQuadratic => vec![1.0, p, p * p],
            PwmModel::MotorVoltageCubic => {
                let u = p * vbat;
                vec![1.0, u, u * u, u * u * u]
            }
            PwmModel::PwmVbatBilinear => vec![1.0, p, p * p, p * vbat, p * p * vbat],
        }
    }
    /// Formula for reports.
    pub fn formula(self) -> &'static str {
        match self {
            PwmModel::PwmQuadratic => "f = a0 + a1 p + a2 p², p = pwm/65535",
            PwmModel::MotorVoltageCubic => "f = a0 + a1 u + a2 u² + a3 u³, u = p·vbat [V]",
            PwmModel::PwmVbatBilinear => "f = a0 + a1 p + a2 p² + a3 p·vbat + a4 p²·vbat",
        }
    }
}

/// A fitted PWM → thrust map (per motor: total / 4).
#[derive(Debug, Clone, PartialEq)]
pub struct PwmFit {
    /// The model.
    pub model: PwmModel,
    /// Coefficients (per-motor thrust in N).
    pub coef: Vec<f64>,
    /// In-sample RMS residual per motor \[N\].
    pub rms: f64,
    /// Cross-validated RMS residual per motor \[N\]: leave-one-PWM-level-out.
    pub cv_rms: f64,
    /// Rows used.
    pub n: usize,
}

impl PwmFit {
    /// Per-motor thrust predicted at `pwm`, `vbat` \[N\].
    pub fn thrust(&self, pwm: f64, vbat: f64) -> f64 {
        self.model
            .features(pwm, vbat)
            .iter()
            .zip(&self.coef)
            .map(|(a, b)| a * b)
            .sum()
    }
}

/// Rows below this PWM are not used (the motors do not spin up reliably there).
pub const MIN_PWM: f64 = 5000.0;

/// Fits one PWM model, with leave-one-PWM-level-out cross-validation.
pub fn fit_pwm(rows: &[StandRow], model: PwmModel) -> Result<PwmFit, LsqError> {
    let used: Vec<&StandRow> = rows.iter().filter(|r| r.pwm >= MIN_PWM).collect();
    let a: Vec<Vec<f64>> = used.iter().map(|r| model.features(r.pwm, r.vbat)).collect();
    let y: Vec<f64> = used.iter().map(|r| r.thrust / 4.0).collect();
    let f = lstsq(&a, &y)?;
    let mut levels: Vec<f64> = used.iter().map(|r| r.pwm).collect();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    let mut sse = 0.0;
    let mut count = 0usize;
    for lv in levels {
        let (tr, te): (Vec<usize>, Vec<usize>) = (0..used.len()).partition(|&i| used[i].pwm != lv);
        let at: Vec<Vec<f64>> = tr.iter().map(|&i| a[i].clone()).collect();
        let yt: Vec<f64> = tr.iter().map(|&i| y[i]).collect();
        let ft = lstsq(&at, &yt)?;
        let ae: Vec<Vec<f64>> = te.iter().map(|&i| a[i].clone()).collect();
        let ye: Vec<f64> = te.iter().map(|&i| y[i]).collect();
        let (rms, _) = residual_stats(&ae, &ye, &ft.coef);
        sse += rms * rms * ye.len() as f64;
        count += ye.len();
    }
    Ok(PwmFit {
        model,
        coef: f.coef,
        rms: f.rms,
        cv_rms: (sse / count.max(1) as f64).sqrt(),
        n: f.n,
    })
}
