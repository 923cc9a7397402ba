//! The command line of `rfr`: the subcommands and their arguments (clap), with the
//! parsers of the compound values. What each subcommand does is in `main.rs`.

use clap::{Args, Parser, Subcommand};
use mission::flight::{self, EstimatorKind, FlightCodeKind};
use mission::scenario;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "rfr",
    version,
    about = "Rusty Flying Robots: a Crazyflie 2.1 flight stack in Rust"
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Subcommand)]
pub(crate) enum Command {
    /// Fly a simulated mission (Lee controller, chosen estimator, simulated sensors) and
    /// write flight.csv and report.html.
    Fly(FlyArgs),
    /// Plan a minimum-snap trajectory through waypoints/gates from a TOML file and
    /// write it as a poly4d CSV (Crazyswarm/cflib upload format) plus a report.
    Plan(PlanArgs),
    /// Run an estimator on a real uSD log and compare it with the on-board estimate and,
    /// where logged, motion capture; writes replay.csv and report.html.
    Replay(ReplayArgs),
    /// Convert a Crazyflie uSD binary log into one CSV per event.
    Log2csv(Log2CsvArgs),
    /// System identification from the thrust-stand CSV and the flight logs of a data
    /// folder (the public layout, see README) → a parameter file `rfr fly --params` loads.
    Sysid(SysidArgs),
    /// k-step prediction errors of the simulator on the real flights of a data folder,
    /// against a constant-velocity predictor and the naive rigid-body model.
    Validate(ValidateArgs),
    /// Monte Carlo: many simulated flights over seeds and perturbations (mass, inertia,
    /// motor constant, noise, IMU bias, initial tilt, flow dropout, ToF outliers, a weak
    /// motor) in parallel; statistics, worst cases with their replay flags, runs.csv.
    Sweep(SweepArgs),
}

#[derive(Args)]
pub(crate) struct PlanArgs {
    /// The plan file (TOML; format in `rfr plan --help` and mission/src/plan.rs).
    pub(crate) file: PathBuf,
    /// Also write each plot as PNG.
    #[arg(long)]
    pub(crate) png: bool,
    /// Output folder (trajectory.csv, report.html).
    #[arg(long, short, default_value = "out/plan")]
    pub(crate) out: PathBuf,
    /// Find the shortest uniform time scaling (re-planned) the Crazyflie can fly with
    /// `--margin` on every motor, the body rate and the tilt, and write that plan.
    #[arg(long)]
    pub(crate) feasible: bool,
    /// Margin the feasibility check requires (fraction of each motor's range, of the
    /// rate and of the tilt limit).
    #[arg(long, default_value_t = 0.05)]
    pub(crate) margin: f64,
    /// Body-rate limit ‖ω‖ [rad/s].
    #[arg(long, default_value_t = 20.0)]
    pub(crate) max_rate: f64,
    /// Tilt limit [deg] [default: the controller's tilt clamp, 60°].
    #[arg(long)]
    pub(crate) max_tilt: Option<f64>,
}

#[derive(Args)]
pub(crate) struct SysidArgs {
    /// A data folder — every uSD log below it (recursively, with its config.txt) that has
    /// rpm and motion capture, fitted together with leave-one-flight-out residuals (others
    /// are skipped with a note), and the thrust-stand CSV at crazyflie/thrust-stand/ — or
    /// one file: a thrust-stand CSV (thrust coefficient and PWM maps onto the stock
    /// parameters) or a uSD flight log with motion capture (thrust coefficient, torque
    /// offset, velocity moment and drag from that flight alone).
    pub(crate) data: PathBuf,
    /// Refuse a damaged log instead of reading it up to its first damage.
    #[arg(long)]
    pub(crate) strict: bool,
    /// Output folder (params.toml, sysid.md).
    #[arg(long, short, default_value = "out/sysid")]
    pub(crate) out: PathBuf,
}

#[derive(Args)]
pub(crate) struct ValidateArgs {
    /// A uSD flight log with motion capture (`estPose`), or a data folder: every uSD log
    /// below it (recursively, with its config.txt) that has rpm and motion capture is
    /// identified and validated leave-one-flight-out (others are skipped with a note); the
    /// thrust-stand CSV is read from crazyflie/thrust-stand/ in that folder.
    pub(crate) data: PathBuf,
    /// Refuse a damaged log instead of reading it up to its first damage.
    #[arg(long)]
    pub(crate) strict: bool,
    /// Vehicle parameters for a single log (TOML, e.g. from `rfr sysid`); default: the
    /// 34.7 g logging configuration of the public flights.
    #[arg(long)]
    pub(crate) params: Option<PathBuf>,
    /// Output folder (folder: validation.md, validation-kstep.svg; log: validation.md,
    /// report.html).
    #[arg(long, short, default_value = "out/validate")]
    pub(crate) out: PathBuf,
}

#[derive(Args)]
pub(crate) struct FlyArgs {
    /// hover, step, figure8, gates (slalom through three gates), or a poly4d CSV file
    /// (Crazyswarm/cflib format).
    #[arg(long, default_value = "figure8")]
    pub(crate) scenario: scenario::Scenario,
    /// Estimator feeding the controller.
    #[arg(long, value_enum, default_value_t = EstimatorKind::Mekf)]
    pub(crate) estimator: EstimatorKind,
    /// Flight code: the stack built for the host (SI calls), the firmware's C ABI run
    /// on the host (its queue, units and rates; MEKF only), or the same ABI calls run by
    /// the STM32F405 image under QEMU (sil; image: RFR_SIL_IMAGE or the release build).
    #[arg(long, value_enum, default_value_t = FlightCodeKind::Host)]
    pub(crate) flight_code: FlightCodeKind,
    /// Software-in-the-loop: the same as `--flight-code sil`.
    #[arg(long, conflicts_with = "flight_code")]
    pub(crate) sil: bool,
    /// Gates scenario, on-board planning: gate K's measured centre is off by dx,dy,dz m,
    /// announced to the firmware at mission time t s (default 1.5 s before the gate),
    /// which re-plans the rest on board. Repeatable; the firmware's ABI then flies (on
    /// the host, or the SIL image with --sil) with motion-capture positions fused.
    #[arg(long, value_name = "K:dx,dy,dz[@t]")]
    pub(crate) gate_shift: Vec<mission::replan::GateShift>,
    /// Vehicle parameter file (TOML, as written by `rfr sysid`); default: Crazyflie 2.1 stock.
    #[arg(long)]
    pub(crate) params: Option<PathBuf>,
    /// Trajectory time scale (>1 slower, <1 faster).
    #[arg(long, default_value_t = 1.0)]
    pub(crate) time_scale: f64,
    /// Model mismatch: plant mass / nominal mass.
    #[arg(long, default_value_t = 1.0)]
    pub(crate) mass_scale: f64,
    /// Model mismatch: plant inertia / nominal inertia.
    #[arg(long, default_value_t = 1.0)]
    pub(crate) inertia_scale: f64,
    /// Model mismatch: plant motor time constant [s].
    #[arg(long)]
    pub(crate) motor_tau: Option<f64>,
    /// Multiplies every sensor noise level.
    #[arg(long, default_value_t = 1.0)]
    pub(crate) noise_scale: f64,
    /// Controller gains: rfr's tuned set (docs/control.md) or the firmware's ctrlLee defaults.
    #[arg(long, value_enum, default_value_t = Gains::Tuned)]
    pub(crate) gains: Gains,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Mission length [s] (default: the scenario's).
    #[arg(long)]
    pub(crate) duration: Option<f64>,
    #[command(flatten)]
    pub(crate) faults: FaultArgs,
    /// Also write each plot as PNG (2× pixel size, for papers).
    #[arg(long)]
    pub(crate) png: bool,
    /// Stream the flight to a MeshCat viewer: the ZeroMQ URL of `meshcat-server`
    /// (PyPI `meshcat`; default tcp://127.0.0.1:6000). Vehicle, paths, gates and a
    /// recorded animation; open the web URL it prints.
    #[arg(long, num_args = 0..=1, default_missing_value = rfr::meshcat::DEFAULT_URL, value_name = "URL")]
    pub(crate) meshcat: Option<String>,
    /// Size of the vehicle in the viewer relative to the real Crazyflie (92 mm).
    #[arg(long, default_value_t = 1.0)]
    pub(crate) meshcat_scale: f64,
    /// Output folder.
    #[arg(long, short, default_value = "out/fly")]
    pub(crate) out: PathBuf,
}

/// Faults and off-nominal conditions of one flight (the `rfr sweep` perturbations).
#[derive(Args, Clone)]
pub(crate) struct FaultArgs {
    /// Constant IMU bias `gx,gy,gz,ax,ay,az` (gyro rad/s, accelerometer m/s², body axes).
    #[arg(long, value_parser = parse_bias, allow_hyphen_values = true)]
    pub(crate) imu_bias: Option<[f64; 6]>,
    /// Initial tilt [deg] (the estimators start at the true attitude).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub(crate) init_tilt_deg: f64,
    /// Horizontal axis of the initial tilt, azimuth from x [deg].
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub(crate) init_tilt_azimuth_deg: f64,
    /// Start [s] of a 0.5 s optical-flow dropout (repeat or comma-separate for more;
    /// flow and ToF feed only the MEKF).
    #[arg(long, value_delimiter = ',')]
    pub(crate) flow_dropout: Vec<f64>,
    /// Probability that a ToF reading is an outlier (uniform in 0..max range; MEKF only).
    #[arg(long, default_value_t = 0.0)]
    pub(crate) tof_outliers: f64,
    /// Motor constant error: thrust delivered / commanded, all motors.
    #[arg(long, default_value_t = 1.0)]
    pub(crate) motor_constant_scale: f64,
    /// A weak motor `M:S`: motor M (1–4) delivers S × its thrust (e.g. 3:0.8).
    #[arg(long, value_parser = parse_motor_fault)]
    pub(crate) motor_fault: Option<(usize, f64)>,
}

pub(crate) fn parse_bias(s: &str) -> Result<[f64; 6], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("`{s}`: {e}"))?;
    v.try_into()
        .map_err(|v: Vec<f64>| format!("expected 6 comma-separated numbers, got {}", v.len()))
}

pub(crate) fn parse_motor_fault(s: &str) -> Result<(usize, f64), String> {
    let (m, k) = s
        .split_once(':')
        .ok_or_else(|| format!("`{s}`: expected MOTOR:SCALE, e.g. 3:0.8"))?;
    let m: usize = m.trim().parse().map_err(|e| format!("`{s}`: {e}"))?;
    let k: f64 = k.trim().parse().map_err(|e| format!("`{s}`: {e}"))?;
    if !(1..=4).contains(&m) {
        return Err(format!("`{s}`: motor must be 1–4"));
    }
    Ok((m, k))
}

impl FaultArgs {
    pub(crate) fn faults(&self) -> flight::Faults {
        let mut motor_scale = [self.motor_constant_scale; 4];
        if let Some((m, k)) = self.motor_fault {
            motor_scale[m - 1] *= k;
        }
        flight::Faults {
            imu_bias: self.imu_bias.unwrap_or([0.0; 6]),
            init_tilt_deg: [self.init_tilt_deg, self.init_tilt_azimuth_deg],
            flow_dropouts: self.flow_dropout.clone(),
            tof_outlier_rate: self.tof_outliers,
            motor_scale,
        }
    }
}

#[derive(Args)]
pub(crate) struct SweepArgs {
    /// hover, step, figure8, gates, or a poly4d CSV file.
    #[arg(long, default_value = "figure8")]
    pub(crate) scenario: scenario::Scenario,
    /// Estimator feeding the controller.
    #[arg(long, value_enum, default_value_t = EstimatorKind::Mekf)]
    pub(crate) estimator: EstimatorKind,
    /// Vehicle parameter file (TOML); default: Crazyflie 2.1 stock.
    #[arg(long)]
    pub(crate) params: Option<PathBuf>,
    /// Controller gains.
    #[arg(long, value_enum, default_value_t = Gains::Tuned)]
    pub(crate) gains: Gains,
    /// Trajectory time scale (>1 slower, <1 faster).
    #[arg(long, default_value_t = 1.0)]
    pub(crate) time_scale: f64,
    /// Mission length [s] (default: the scenario's).
    #[arg(long)]
    pub(crate) duration: Option<f64>,
    /// Number of flights.
    #[arg(long, short = 'n', default_value_t = 100)]
    pub(crate) runs: u64,
    /// Seed of the first run (run i has seed SEED + i).
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Perturbations drawn per run: all, none, or a comma-separated list of mass,
    /// inertia, motor-constant, noise, imu-bias, init-tilt, flow-dropout, tof-outliers,
    /// motor-fault (flow-dropout and tof-outliers act on the MEKF only). Ranges:
    /// mission/src/sweep.rs, `ranges`.
    #[arg(long, default_value = "all", value_parser = mission::sweep::Perturbations::parse)]
    pub(crate) perturb: mission::sweep::Perturbations,
    /// Tracking bound [mm RMS]; default 50 mm, the controller's limit for the figure-8
    /// with model mismatch (docs/control.md).
    #[arg(long, default_value_t = 50.0)]
    pub(crate) tracking_bound_mm: f64,
    /// Worker threads (default: all cores).
    #[arg(long, short = 'j')]
    pub(crate) jobs: Option<usize>,
    /// Also write each plot as PNG.
    #[arg(long)]
    pub(crate) png: bool,
    /// Output folder (runs.csv, report.html).
    #[arg(long, short, default_value = "out/sweep")]
    pub(crate) out: PathBuf,
}

/// `--mocap`: what of the motion capture the MEKF fuses.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub(crate) enum MocapArg {
    /// Position and quaternion.
    Pose,
    /// Position only.
    Position,
}

pub(crate) fn parse_scale3(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>().map_err(|e| format!("{x:?}: {e}")))
        .collect::<Result<_, _>>()?;
    match v[..] {
        [a, b, c] if v.iter().all(|x| x.is_finite() && *x > 0.5 && *x < 2.0) => Ok([a, b, c]),
        [_, _, _] => Err("each scale must be finite and within (0.5, 2)".into()),
        _ => Err(format!(
            "expected three comma-separated scales, got {}",
            v.len()
        )),
    }
}

/// Parses a calibration window [s] (finite, within (0, 60]).
pub(crate) fn parse_window_s(s: &str) -> Result<f64, String> {
    let w: f64 = s.trim().parse().map_err(|e| format!("{s:?}: {e}"))?;
    if w.is_finite() && w > 0.0 && w <= 60.0 {
        Ok(w)
    } else {
        Err(format!("the window must be within (0, 60] s, got {w}"))
    }
}

/// Parses "x,y,z" accelerometer biases [m/s²] (finite, each below 1 m/s² ≈ 0.1 g: a
/// larger zero-g offset is a broken sensor or a wrong unit, not a calibration).
pub(crate) fn parse_bias3(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>().map_err(|e| format!("{x:?}: {e}")))
        .collect::<Result<_, _>>()?;
    match v[..] {
        [a, b, c] if v.iter().all(|x| x.is_finite() && x.abs() < 1.0) => Ok([a, b, c]),
        [_, _, _] => Err("each bias must be finite and below 1 m/s² in magnitude".into()),
        _ => Err(format!(
            "expected three comma-separated biases, got {}",
            v.len()
        )),
    }
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub(crate) enum Gains {
    /// `control::LeeGains::tuned()`.
    Tuned,
    /// `control::LeeGains::firmware()` (ctrlLee defaults).
    Firmware,
}

#[derive(Args)]
pub(crate) struct ReplayArgs {
    /// The uSD log: a flow-deck log (estGyroscope, estAcceleration, estFlow, estTOF; with
    /// fixedFrequency it is compared with the on-board estimate, with estPose alone with
    /// motion capture, which is then never fused) or a motion-capture flight
    /// (fixedFrequency, estPose).
    pub(crate) log: PathBuf,
    /// Estimator to run (truth is not available on a real log). mekf: the full filter
    /// (on a motion-capture flight it fuses the lab's poses, see --mocap); mahony,
    /// madgwick: attitude only (the CSV then has no position or velocity columns).
    #[arg(long, value_enum, default_value_t = EstimatorKind::Mekf)]
    pub(crate) estimator: EstimatorKind,
    /// What the MEKF fuses of each motion-capture pose: pose (position + quaternion as an
    /// attitude-error measurement, as the on-board filter had) or position. Default: pose
    /// when the log's estPose carries quaternions, else position.
    #[arg(long, value_enum)]
    pub(crate) mocap: Option<MocapArg>,
    /// Standard deviation of a motion-capture position [mm] (the lab's
    /// locSrv.extPosStdDev; the firmware's default is 10).
    #[arg(long, default_value_t = mission::replay::LAB_MOCAP_STD_M * 1e3)]
    pub(crate) mocap_std_mm: f64,
    /// Standard deviation of a motion-capture attitude [rad] per axis of the attitude
    /// error (the lab's locSrv.extQuatStdDev; the firmware's default).
    #[arg(long, default_value_t = mission::replay::mekf::MOCAP_QUAT_STD_RAD)]
    pub(crate) mocap_quat_std: f64,
    /// Gyro calibration: per-axis scale "x,y,z" applied to the logged gyro (from `rfr
    /// sysid`'s gyro calibration; default none).
    #[arg(long, value_parser = parse_scale3)]
    pub(crate) gyro_scale: Option<[f64; 3]>,
    /// Accelerometer calibration: per-axis bias "x,y,z" [m/s²] subtracted from the logged
    /// accelerometer (from `rfr sysid`'s accelerometer bias). With it the MEKF uses the
    /// whole calibrated specific force while flying (its horizontal part is the rotor
    /// drag); without it only the body-z part, as the firmware does.
    #[arg(long, value_parser = parse_bias3, allow_hyphen_values = true)]
    pub(crate) acc_bias: Option<[f64; 3]>,
    /// Start calibration [s] (3 when given without a value): estimate the accelerometer
    /// and gyro biases from the flight's first seconds of motion capture (the IMU
    /// calibration a lab makes before take-off), freeze them, use the whole calibrated
    /// specific force, and compare with motion capture only after that window. With it
    /// the replay meets the motion-capture goals on the shared flights
    /// (docs/estimation.md). Not the default: it leaves the first seconds out of the
    /// comparison, and the default replays the firmware's filter (thrust only, no
    /// calibration). Neither is --acc-bias from `rfr sysid`: fitted on other flights, it
    /// over-corrects a flight whose offset differs.
    #[arg(long, value_name = "SECONDS", value_parser = parse_window_s, num_args = 0..=1,
          default_missing_value = "3", conflicts_with = "acc_bias")]
    pub(crate) start_calibration: Option<f64>,
    /// Refuse a damaged log instead of replaying it up to its first damage.
    #[arg(long)]
    pub(crate) strict: bool,
    /// Also write each plot as PNG.
    #[arg(long)]
    pub(crate) png: bool,
    /// Output folder (replay.csv, report.html).
    #[arg(long, short, default_value = "out/replay")]
    pub(crate) out: PathBuf,
}

#[derive(Args)]
pub(crate) struct Log2CsvArgs {
    /// The uSD log file.
    pub(crate) log: PathBuf,
    /// Output folder (one CSV per event).
    #[arg(long, short, default_value = "out/log2csv")]
    pub(crate) out: PathBuf,
}
