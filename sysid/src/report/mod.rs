//! The `fit` and `validate` commands as library functions (the CLI's `rfr sysid` and
//! `rfr validate` call these), their markdown reports ([`identification_markdown`],
//! [`validation_markdown`]) and the k-step figure ([`validation_svg`]).

use crate::fit::{self, AeroFit, HeldOut, HoverCheck};
use crate::flight::{Flight, RpmRepair};
use crate::stand::{self, KfFit, PwmFit, PwmModel};
use crate::tolerances as tol;
use crate::validate::{self, Curve, Predictor};
use crate::{SysidError, STAND_CSV};
use sim::QuadrotorParams;
use std::fmt::Write as _;
use std::path::Path;

mod markdown;
pub mod selection;
mod svg;

pub use markdown::{identification_markdown, validation_markdown};
pub use svg::validation_svg;

/// Everything `fit` produces.
#[derive(Debug, Clone)]
pub struct Identification {
    /// Thrust-stand kf fit.
    pub stand_kf: Option<KfFit>,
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
    /// Accelerometer bias from motion capture (all flights).
    pub accel: fit::AccelBias,
    /// Accelerometer bias from motion capture per flight, fitted on the other flights
    /// (leave-one-flight-out; (flight, bias)).
    pub accel_loo: Vec<(String, fit::AccelBias)>,
    /// One line per log that was skipped or read only up to its damage.
    pub notes: Vec<String>,
}

pub use crate::discover::{
    discover_flights, discover_flights_with, load_flights, usd_logs, Discovered,
};

/// Runs the whole identification on the shared data folder (strict: a damaged log is an
/// error).
pub fn identify(data: &Path) -> Result<Identification, SysidError> {
    identify_with(data, true)
}

/// Runs the whole identification on every flight below `data` ([`discover_flights_with`];
/// without `strict`, a damaged log is used up to its first damage and noted).
pub fn identify_with(data: &Path, strict: bool) -> Result<Identification, SysidError> {
    // The thrust stand where the folder has it (the shared layout); any other folder is
    // identified from its flights alone, the naive model then taking the parameter set's kf.
    let stand_path = data.join(STAND_CSV);
    let (stand_kf, pwm) = if stand_path.is_file() {
        let rows = stand::read_stand(&stand_path)?;
        let pwm = PwmModel::ALL
            .iter()
            .map(|&m| stand::fit_pwm(&rows, m))
            .collect::<Result<Vec<_>, _>>()?;
        (Some(stand::fit_kf(&rows)?), pwm)
    } else {
        (None, Vec::new())
    };
    let found = discover_flights_with(data, strict)?;
    if found.flights.len() < 2 {
        return Err(SysidError::Data(format!(
            "{}: {} flight log(s) with rpm and motion capture found; leave-one-flight-out needs at least 2",
            data.display(),
            found.flights.len()
        )));
    }
    let notes: Vec<String> = (found.skipped.iter())
        .map(|(p, why)| format!("skipped {}: {why}", p.display()))
        .chain((found.warnings.iter()).map(|(p, w)| format!("{}: {w}", p.display())))
        .collect();
    let flights = found.flights;
    let base = QuadrotorParams::crazyflie21_logging();
    let hover = flights
        .iter()
        .map(|f| fit::hover_check(f, &base, kf_naive(&stand_kf, &base)))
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
                s += t / (base.airframe.mass * f.acc[i].z());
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
    let accel = fit::accel_bias(&refs)?;
    let mut accel_loo = Vec::new();
    if flights.len() > 1 {
        for (k, test) in flights.iter().enumerate() {
            let train: Vec<&Flight> = (flights.iter().enumerate())
                .filter(|&(j, _)| j != k)
                .map(|(_, f)| f)
                .collect();
            accel_loo.push((test.name.clone(), fit::accel_bias(&train)?));
        }
    }
    let params = all.params(&base);
    params
        .validate()
        .map_err(|e| SysidError::Params(e.to_string()))?;
    Ok(Identification {
        notes,
        gyro,
        accel,
        accel_loo,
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
    let _ = match &id.stand_kf {
        Some(k) => writeln!(s, "# thrust_coefficient: hover balance m a_z = kf Σrpm² on the flights (thrust stand: {:.4e}).", k.kf),
        None => writeln!(s, "# thrust_coefficient: hover balance m a_z = kf Σrpm² on the flights (no thrust stand in the folder)."),
    };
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
    /// Identified terms, fitted on the other flights.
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
    let mut naive = QuadrotorParams::crazyflie21_logging();
    naive.airframe.thrust_coefficient = kf_naive(&id.stand_kf, &naive);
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

/// The naive model's kf: the thrust stand's where the folder has one, else the parameter
/// set's (itself a stand value, `sim::params`).
fn kf_naive(stand: &Option<KfFit>, base: &QuadrotorParams) -> f64 {
    stand
        .as_ref()
        .map_or(base.airframe.thrust_coefficient, |k| k.kf)
}

/// The naive model's kf of an identification: the thrust stand's where the folder has
/// one, else the parameter set's.
pub fn naive_kf(id: &Identification) -> f64 {
    kf_naive(&id.stand_kf, &QuadrotorParams::crazyflie21_logging())
}
