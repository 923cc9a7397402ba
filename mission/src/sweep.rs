//! `rfr sweep`: Monte Carlo over seeds and parameter perturbations (RELIABILITY.md,
//! "Monte Carlo campaign").
//!
//! Run `i` of a sweep has seed `first_seed + i`. Every perturbation of a run is drawn
//! from a generator seeded by that seed alone, in a fixed order whatever set is
//! enabled, so a run is reproduced by `rfr fly` with the flags in its `replay` column
//! (printed with Rust's shortest round-trip float format: bit-exact).
//!
//! What it cannot do: perturb the controller's model (the controller always assumes the
//! nominal parameter set), or draw correlated faults (each is independent).

use crate::flight::{self, Faults, FlightConfig, Summary};
use crate::scenario::Mission;
use anyhow::{bail, Result};
use rayon::prelude::*;
use sim::sensors::Rng;

/// Ranges of the perturbations (RELIABILITY.md, "Monte Carlo campaign").
pub mod ranges {
    /// Plant mass scale: ±10 %.
    pub const MASS: (f64, f64) = (0.9, 1.1);
    /// Plant inertia scale: ±20 %.
    pub const INERTIA: (f64, f64) = (0.8, 1.2);
    /// Motor constant (delivered thrust per command), all motors: ±10 %.
    pub const MOTOR_CONSTANT: (f64, f64) = (0.9, 1.1);
    /// Sensor noise scale: ×0.5 to ×3 (log-uniform, so ×1 is the median).
    pub const NOISE: (f64, f64) = (0.5, 3.0);
    /// Gyro bias per axis [rad/s]: ±2 °/s, twice the BMI088's zero-rate offset
    /// (Bosch BMI088 datasheet, 2018, table 2: ±1 °/s).
    pub const GYRO_BIAS: f64 = 2.0 * core::f64::consts::PI / 180.0;
    /// Accelerometer bias per axis [m/s²]: ±20 mg, the BMI088's zero-g offset (ibid.).
    pub const ACCEL_BIAS: f64 = 0.020 * 9.81;
    /// Initial tilt \[deg\]: 0 to 60°, about a uniformly random horizontal axis.
    pub const TILT_DEG: f64 = 60.0;
    /// Probability that a ToF reading is an outlier.
    pub const TOF_OUTLIER_RATE: f64 = 0.05;
    /// Thrust of the weak motor (one motor, chosen uniformly).
    pub const WEAK_MOTOR: f64 = 0.8;
}

/// Which perturbations a sweep draws.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Perturbations {
    /// Plant mass.
    pub mass: bool,
    /// Plant inertia.
    pub inertia: bool,
    /// Motor constant.
    pub motor_constant: bool,
    /// Sensor noise scale.
    pub noise: bool,
    /// Constant IMU bias.
    pub imu_bias: bool,
    /// Initial tilt.
    pub init_tilt: bool,
    /// One 0.5 s optical-flow dropout.
    pub flow_dropout: bool,
    /// ToF outliers.
    pub tof_outliers: bool,
    /// One motor at 80 % thrust.
    pub motor_fault: bool,
}

/// The names `--perturb` accepts, in the order of [`Perturbations`].
pub const NAMES: [&str; 9] = [
    "mass",
    "inertia",
    "motor-constant",
    "noise",
    "imu-bias",
    "init-tilt",
    "flow-dropout",
    "tof-outliers",
    "motor-fault",
];

impl Perturbations {
    /// Every perturbation.
    pub fn all() -> Self {
        Self::parse("all").unwrap_or_default()
    }

    fn flags_mut(&mut self) -> [&mut bool; 9] {
        [
            &mut self.mass,
            &mut self.inertia,
            &mut self.motor_constant,
            &mut self.noise,
            &mut self.imu_bias,
            &mut self.init_tilt,
            &mut self.flow_dropout,
            &mut self.tof_outliers,
            &mut self.motor_fault,
        ]
    }

    /// Parses a comma-separated list of [`NAMES`], `all` or `none`.
    ///
    /// # Errors
    /// An unknown name.
    pub fn parse(s: &str) -> Result<Self, String> {
        let mut p = Self::default();
        for name in s.split(',').map(str::trim).filter(|n| !n.is_empty()) {
            match name {
                "none" => {}
                "all" => p.flags_mut().into_iter().for_each(|f| *f = true),
                n => match NAMES.iter().position(|&k| k == n) {
                    Some(i) => *p.flags_mut()[i] = true,
                    None => {
                        return Err(format!(
                            "unknown perturbation `{n}` (expected all, none or {})",
                            NAMES.join(", ")
                        ))
                    }
                },
            }
        }
        Ok(p)
    }

    /// The enabled names, comma-separated (`none` if empty).
    pub fn describe(&self) -> String {
        let mut c = *self;
        let on: Vec<&str> = c
            .flags_mut()
            .into_iter()
            .zip(NAMES)
            .filter(|(f, _)| **f)
            .map(|(_, n)| n)
            .collect();
        if on.is_empty() {
            "none".into()
        } else {
            on.join(",")
        }
    }
}

/// The drawn perturbations of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct Draw {
    /// The run's seed (sensor noise and every draw).
    pub seed: u64,
    /// Plant mass scale.
    pub mass_scale: f64,
    /// Plant inertia scale.
    pub inertia_scale: f64,
    /// Sensor noise scale.
    pub noise_scale: f64,
    /// Motor constant scale (all motors).
    pub motor_constant: f64,
    /// Weak motor (1-based) and its thrust scale.
    pub motor_fault: Option<(usize, f64)>,
    /// The fault set passed to the mission.
    pub faults: Faults,
}

fn uniform(r: &mut Rng, (lo, hi): (f64, f64)) -> f64 {
    lo + (hi - lo) * r.uniform()
}

/// Draws the perturbations of the run with `seed` for a mission of `duration` seconds.
/// All values are drawn in a fixed order; disabled ones are then left nominal.
pub fn draw(seed: u64, p: &Perturbations, duration: f64) -> Draw {
    let mut r = Rng::new(seed ^ 0x5357_4545_5052_4e47);
    let mass = uniform(&mut r, ranges::MASS);
    let inertia = uniform(&mut r, ranges::INERTIA);
    let kf = uniform(&mut r, ranges::MOTOR_CONSTANT);
    let (nl, nh) = ranges::NOISE;
    let noise = (nl.ln() + (nh.ln() - nl.ln()) * r.uniform()).exp();
    let mut bias = [0.0; 6];
    for (i, b) in bias.iter_mut().enumerate() {
        let a = if i < 3 {
            ranges::GYRO_BIAS
        } else {
            ranges::ACCEL_BIAS
        };
        *b = uniform(&mut r, (-a, a));
    }
    let tilt = ranges::TILT_DEG * r.uniform();
    let azimuth = 360.0 * r.uniform();
    // The dropout starts after the first second and ends before the mission does.
    let dropout = uniform(
        &mut r,
        (1.0, (duration - 1.0 - flight::FLOW_DROPOUT_S).max(1.0)),
    );
    let weak = ((r.uniform() * 4.0) as usize).min(3) + 1;

    let mut motor_scale = [if p.motor_constant { kf } else { 1.0 }; 4];
    let motor_fault = p.motor_fault.then_some((weak, ranges::WEAK_MOTOR));
    if let Some((m, k)) = motor_fault {
        motor_scale[m - 1] *= k;
    }
    Draw {
        seed,
        mass_scale: if p.mass { mass } else { 1.0 },
        inertia_scale: if p.inertia { inertia } else { 1.0 },
        noise_scale: if p.noise { noise } else { 1.0 },
        motor_constant: if p.motor_constant { kf } else { 1.0 },
        motor_fault,
        faults: Faults {
            imu_bias: if p.imu_bias { bias } else { [0.0; 6] },
            init_tilt_deg: if p.init_tilt {
                [tilt, azimuth]
            } else {
                [0.0; 2]
            },
            flow_dropouts: if p.flow_dropout {
                vec![dropout]
            } else {
                Vec::new()
            },
            tof_outlier_rate: if p.tof_outliers {
                ranges::TOF_OUTLIER_RATE
            } else {
                0.0
            },
            motor_scale,
        },
    }
}

impl Draw {
    /// Applies the draw to a base configuration.
    pub fn apply(&self, base: &FlightConfig) -> FlightConfig {
        FlightConfig {
            mass_scale: base.mass_scale * self.mass_scale,
            inertia_scale: base.inertia_scale * self.inertia_scale,
            noise_scale: base.noise_scale * self.noise_scale,
            seed: self.seed,
            faults: self.faults.clone(),
            ..base.clone()
        }
    }

    /// The `rfr fly` flags that reproduce this run (on top of the sweep's own
    /// scenario, estimator and base options).
    pub fn fly_flags(&self) -> String {
        let mut s = format!("--seed {}", self.seed);
        let f = &self.faults;
        if self.mass_scale != 1.0 {
            s += &format!(" --mass-scale {}", self.mass_scale);
        }
        if self.inertia_scale != 1.0 {
            s += &format!(" --inertia-scale {}", self.inertia_scale);
        }
        if self.noise_scale != 1.0 {
            s += &format!(" --noise-scale {}", self.noise_scale);
        }
        if self.motor_constant != 1.0 {
            s += &format!(" --motor-constant-scale {}", self.motor_constant);
        }
        if let Some((m, k)) = self.motor_fault {
            s += &format!(" --motor-fault {m}:{k}");
        }
        if f.imu_bias != [0.0; 6] {
            let b: Vec<String> = f.imu_bias.iter().map(|v| v.to_string()).collect();
            s += &format!(" --imu-bias={}", b.join(","));
        }
        if f.init_tilt_deg[0] != 0.0 {
            s += &format!(
                " --init-tilt-deg {} --init-tilt-azimuth-deg {}",
                f.init_tilt_deg[0], f.init_tilt_deg[1]
            );
        }
        for t in &f.flow_dropouts {
            s += &format!(" --flow-dropout {t}");
        }
        if f.tof_outlier_rate != 0.0 {
            s += &format!(" --tof-outliers {}", f.tof_outlier_rate);
        }
        s
    }
}

/// One run of a sweep.
#[derive(Clone, Debug)]
pub struct Run {
    /// What was drawn.
    pub draw: Draw,
    /// The flight's summary; `Err` holds the message of a flight that could not start.
    pub summary: Result<Summary, String>,
}

/// Flies `n` runs with seeds `first_seed..first_seed + n` in parallel (rayon's global
/// pool), calling `tick` after each run (from worker threads). Only the summaries are
/// kept. Results are in seed order, independent of the thread count.
pub fn run(
    mission: &Mission,
    base: &FlightConfig,
    p: &Perturbations,
    first_seed: u64,
    n: u64,
    tick: &(dyn Fn() + Sync),
) -> Vec<Run> {
    (0..n)
        .into_par_iter()
        .map(|i| {
            let d = draw(first_seed.wrapping_add(i), p, mission.duration);
            let summary = flight::fly(mission, &d.apply(base))
                .map(|f| f.summary)
                .map_err(|e| format!("{e:#}"));
            tick();
            Run { draw: d, summary }
        })
        .collect()
}

/// Statistics of a sweep.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    /// Runs flown.
    pub runs: usize,
    /// Runs that could not start (invalid drawn configuration).
    pub failed_to_start: usize,
    /// Non-finite motor commands over all runs (goal 0).
    pub nan_commands: u64,
    /// Controller ticks with a non-finite state estimate over all runs (goal 0).
    pub nan_estimates: u64,
    /// Runs that crashed.
    pub crashes: usize,
    /// Runs without crash whose tracking RMS is within the bound.
    pub within_bound: usize,
    /// Runs without crash whose control error (estimate − reference) RMS is within the
    /// bound: the controller's share, without the estimator's drift.
    pub control_within_bound: usize,
    /// The tracking bound used \[m\] (RMS).
    pub bound: f64,
    /// Tracking RMS over the runs that did not crash: median and 95th percentile \[m\].
    pub tracking_rms_p50_p95: (f64, f64),
    /// Per-run mean NEES (MEKF): number, mean, median, 95th percentile.
    pub nees: Option<(usize, f64, f64, f64)>,
    /// Runs whose NEES was undefined at some sample (covariance not positive definite).
    pub nees_undefined_runs: usize,
}

/// `q`-quantile (0..=1) of sorted values by linear interpolation; NaN if empty.
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let x = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    let j = (i + 1).min(sorted.len() - 1);
    sorted[i] * (1.0 - f) + sorted[j] * f
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v
}

/// Statistics of `runs` with the tracking bound `bound` [m RMS].
pub fn stats(runs: &[Run], bound: f64) -> Stats {
    let mut s = Stats {
        runs: runs.len(),
        bound,
        ..Stats::default()
    };
    let mut rms = Vec::new();
    let mut nees = Vec::new();
    for r in runs {
        let Ok(m) = &r.summary else {
            s.failed_to_start += 1;
            continue;
        };
        s.nan_commands += u64::from(m.nan_motor_commands);
        s.nan_estimates += u64::from(m.nan_estimates);
        if m.nees_undefined > 0 {
            s.nees_undefined_runs += 1;
        }
        if let Some(v) = m.nees_mean {
            nees.push(v);
        }
        if m.crash.is_some() {
            s.crashes += 1;
            continue;
        }
        rms.push(m.tracking_rms);
        if m.tracking_rms <= bound {
            s.within_bound += 1;
        }
        if m.control_rms <= bound {
            s.control_within_bound += 1;
        }
    }
    let rms = sorted(rms);
    s.tracking_rms_p50_p95 = (quantile(&rms, 0.5), quantile(&rms, 0.95));
    if !nees.is_empty() {
        let mean = nees.iter().sum::<f64>() / nees.len() as f64;
        let n = sorted(nees);
        s.nees = Some((n.len(), mean, quantile(&n, 0.5), quantile(&n, 0.95)));
    }
    s
}

/// The `k` worst runs: crashes and start failures first (in seed order), then by
/// tracking RMS, largest first.
pub fn worst(runs: &[Run], k: usize) -> Vec<&Run> {
    let score = |r: &Run| match &r.summary {
        Err(_) => f64::INFINITY,
        Ok(m) if m.crash.is_some() => f64::MAX,
        Ok(m) => m.tracking_rms,
    };
    let mut v: Vec<&Run> = runs.iter().collect();
    v.sort_by(|a, b| {
        score(b)
            .total_cmp(&score(a))
            .then(a.draw.seed.cmp(&b.draw.seed))
    });
    v.truncate(k);
    v
}

/// Checks the sweep's size.
///
/// # Errors
/// Zero runs or more than a million.
pub fn check_runs(n: u64) -> Result<()> {
    if n == 0 || n > 1_000_000 {
        bail!("runs must be in 1..=1000000, got {n}");
    }
    Ok(())
}

/// Writes the CSV of every run: seed, drawn values, outcome, and the replay flags.
///
/// # Errors
/// I/O errors.
pub fn write_csv(path: &std::path::Path, runs: &[Run]) -> Result<()> {
    use anyhow::Context as _;
    let mut w = csv::Writer::from_path(path)
        .with_context(|| format!("cannot create {}", path.display()))?;
    w.write_record([
        "seed",
        "mass_scale",
        "inertia_scale",
        "noise_scale",
        "motor_constant_scale",
        "weak_motor",
        "gyro_bias_x",
        "gyro_bias_y",
        "gyro_bias_z",
        "accel_bias_x",
        "accel_bias_y",
        "accel_bias_z",
        "init_tilt_deg",
        "init_tilt_azimuth_deg",
        "flow_dropout_start",
        "tof_outlier_rate",
        "crashed",
        "tracking_rms",
        "tracking_max",
        "control_rms",
        "est_pos_rms",
        "est_att_rms_deg",
        "nees_mean",
        "nan_motor_commands",
        "nan_estimates",
        "saturation_time",
        "outcome",
        "replay",
    ])?;
    for r in runs {
        let d = &r.draw;
        let f = &d.faults;
        let mut row = vec![
            d.seed.to_string(),
            d.mass_scale.to_string(),
            d.inertia_scale.to_string(),
            d.noise_scale.to_string(),
            d.motor_constant.to_string(),
            d.motor_fault.map_or(String::new(), |(m, _)| m.to_string()),
        ];
        row.extend(f.imu_bias.iter().map(|v| v.to_string()));
        row.push(f.init_tilt_deg[0].to_string());
        row.push(f.init_tilt_deg[1].to_string());
        row.push(
            f.flow_dropouts
                .first()
                .map_or(String::new(), |t| t.to_string()),
        );
        row.push(f.tof_outlier_rate.to_string());
        match &r.summary {
            Ok(m) => {
                row.push(u8::from(m.crash.is_some()).to_string());
                row.push(format!("{:.6e}", m.tracking_rms));
                row.push(format!("{:.6e}", m.tracking_max));
                row.push(format!("{:.6e}", m.control_rms));
                row.push(format!("{:.6e}", m.est_pos_rms));
                row.push(format!("{:.4}", m.est_att_rms_deg));
                row.push(m.nees_mean.map_or(String::new(), |v| format!("{v:.4}")));
                row.push(m.nan_motor_commands.to_string());
                row.push(m.nan_estimates.to_string());
                row.push(format!("{:.3}", m.saturation_time));
                row.push(m.crash.clone().unwrap_or_else(|| "ok".into()));
            }
            Err(e) => {
                row.extend(["1", "", "", "", "", "", "", "", "", ""].map(String::from));
                row.push(format!("failed to start: {e}"));
            }
        }
        row.push(d.fly_flags());
        w.write_record(&row)?;
    }
    w.flush()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_seeded_in_range_and_independent_of_the_enabled_set() {
        let all = Perturbations::all();
        for seed in 0..200 {
            let d = draw(seed, &all, 10.0);
            assert_eq!(d, draw(seed, &all, 10.0));
            assert!((0.9..=1.1).contains(&d.mass_scale));
            assert!((0.8..=1.2).contains(&d.inertia_scale));
            assert!((0.5..=3.0).contains(&d.noise_scale));
            assert!((0.0..=60.0).contains(&d.faults.init_tilt_deg[0]));
            let t = d.faults.flow_dropouts[0];
            assert!((1.0..=8.5).contains(&t), "{t}");
            let (m, k) = d.motor_fault.unwrap();
            assert!((1..=4).contains(&m) && k == 0.8);
            assert!(d.faults.validate().is_ok());
            // Enabling only the mass draws the same mass.
            let only = Perturbations::parse("mass").unwrap();
            let o = draw(seed, &only, 10.0);
            assert_eq!(o.mass_scale, d.mass_scale);
            assert_eq!(o.faults, Faults::default());
        }
        assert_ne!(draw(1, &all, 10.0), draw(2, &all, 10.0));
        // Every motor gets picked.
        let picked: std::collections::BTreeSet<usize> = (0..200)
            .filter_map(|s| draw(s, &all, 10.0).motor_fault.map(|m| m.0))
            .collect();
        assert_eq!(picked.len(), 4);
    }

    #[test]
    fn perturbation_lists_parse() {
        assert_eq!(
            Perturbations::parse("none").unwrap(),
            Perturbations::default()
        );
        assert_eq!(Perturbations::all().describe(), NAMES.join(","));
        let p = Perturbations::parse("mass, motor-fault").unwrap();
        assert!(p.mass && p.motor_fault && !p.noise);
        assert!(Perturbations::parse("mass,wind").is_err());
    }

    #[test]
    fn quantiles() {
        assert_eq!(quantile(&[1.0, 2.0, 3.0], 0.5), 2.0);
        assert_eq!(quantile(&[1.0, 3.0], 0.5), 2.0);
        assert!(quantile(&[], 0.5).is_nan());
    }
}
