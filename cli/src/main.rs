//! `rfr`: fly a simulated Crazyflie mission, convert uSD logs, and more.
//!
//! Errors are printed as one line (`rfr: error: …`) with exit status 2; a crashed
//! simulated flight exits with status 1.

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use rfr::mission::{self, EstimatorKind, FlightConfig};
use rfr::{report, scenario};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "rfr",
    version,
    about = "Rusty Flying Robots: a Crazyflie 2.1 flight stack in Rust"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Fly a simulated mission (Lee controller, chosen estimator, simulated sensors) and
    /// write flight.csv and report.html.
    Fly(FlyArgs),
    /// Plan a minimum-snap trajectory through waypoints/gates from a TOML file and
    /// write it as a poly4d CSV (Crazyswarm/cflib upload format) plus a report.
    Plan(PlanArgs),
    /// Convert a Crazyflie uSD binary log into one CSV per event.
    Log2csv(Log2CsvArgs),
    /// System identification from the thrust-stand CSV and the flight logs of a data
    /// folder (the public layout, see README) → a parameter file `rfr fly --params` loads.
    Sysid(SysidArgs),
    /// k-step prediction errors of the simulator on the real flights of a data folder,
    /// against a constant-velocity predictor and the naive rigid-body model.
    Validate(ValidateArgs),
}

#[derive(Args)]
struct PlanArgs {
    /// The plan file (TOML; format in `rfr plan --help` and cli/src/plan.rs).
    file: PathBuf,
    /// Output folder (trajectory.csv, report.html).
    #[arg(long, short, default_value = "out/plan")]
    out: PathBuf,
}

#[derive(Args)]
struct SysidArgs {
    /// Data folder holding crazyflie/thrust-stand/ and crazyflie/flights/.
    data: PathBuf,
    /// Output folder (params.toml, sysid.md).
    #[arg(long, short, default_value = "out/sysid")]
    out: PathBuf,
}

#[derive(Args)]
struct ValidateArgs {
    /// Data folder holding crazyflie/thrust-stand/ and crazyflie/flights/.
    data: PathBuf,
    /// Output folder (validation.md, validation-kstep.svg).
    #[arg(long, short, default_value = "out/validate")]
    out: PathBuf,
}

#[derive(Args)]
struct FlyArgs {
    /// hover, step, figure8, gates (slalom through three gates), or a poly4d CSV file
    /// (Crazyswarm/cflib format).
    #[arg(long, default_value = "figure8")]
    scenario: scenario::Scenario,
    /// Estimator feeding the controller.
    #[arg(long, value_enum, default_value_t = EstimatorKind::Mekf)]
    estimator: EstimatorKind,
    /// Vehicle parameter file (TOML, as written by `rfr sysid`); default: Crazyflie 2.1 stock.
    #[arg(long)]
    params: Option<PathBuf>,
    /// Trajectory time scale (>1 slower, <1 faster).
    #[arg(long, default_value_t = 1.0)]
    time_scale: f64,
    /// Model mismatch: plant mass / nominal mass.
    #[arg(long, default_value_t = 1.0)]
    mass_scale: f64,
    /// Model mismatch: plant inertia / nominal inertia.
    #[arg(long, default_value_t = 1.0)]
    inertia_scale: f64,
    /// Model mismatch: plant motor time constant [s].
    #[arg(long)]
    motor_tau: Option<f64>,
    /// Multiplies every sensor noise level.
    #[arg(long, default_value_t = 1.0)]
    noise_scale: f64,
    /// Controller gains: rfr's tuned set (docs/control.md) or the firmware's ctrlLee defaults.
    #[arg(long, value_enum, default_value_t = Gains::Tuned)]
    gains: Gains,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Mission length [s] (default: the scenario's).
    #[arg(long)]
    duration: Option<f64>,
    /// Output folder.
    #[arg(long, short, default_value = "out/fly")]
    out: PathBuf,
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum Gains {
    /// `control::LeeGains::tuned()`.
    Tuned,
    /// `control::LeeGains::firmware()` (ctrlLee defaults).
    Firmware,
}

#[derive(Args)]
struct Log2CsvArgs {
    /// The uSD log file.
    log: PathBuf,
    /// Output folder (one CSV per event).
    #[arg(long, short, default_value = "out/log2csv")]
    out: PathBuf,
}

fn fly(a: &FlyArgs) -> Result<bool> {
    let params = match &a.params {
        Some(p) => sim::QuadrotorParams::load(p)
            .with_context(|| format!("cannot load parameters from {}", p.display()))?,
        None => sim::QuadrotorParams::crazyflie21_stock(),
    };
    let m = scenario::build(&a.scenario, a.time_scale, a.duration)?;
    let cfg = FlightConfig {
        params,
        mass_scale: a.mass_scale,
        inertia_scale: a.inertia_scale,
        motor_tau: a.motor_tau,
        noise_scale: a.noise_scale,
        estimator: a.estimator,
        seed: a.seed,
        gains: match a.gains {
            Gains::Tuned => control::LeeGains::tuned(),
            Gains::Firmware => control::LeeGains::firmware(),
        },
    };
    let flight = mission::fly(&m, &cfg)?;
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    report::write_csv(&a.out.join("flight.csv"), &flight)?;
    let s = &flight.summary;
    let table = vec![
        ("scenario".to_string(), format!("{:?}", a.scenario)),
        ("estimator".to_string(), format!("{:?}", a.estimator)),
        (
            "tracking RMS / max".to_string(),
            format!(
                "{:.1} / {:.1} mm",
                s.tracking_rms * 1e3,
                s.tracking_max * 1e3
            ),
        ),
        (
            "estimation RMS: position".to_string(),
            format!("{:.1} mm", s.est_pos_rms * 1e3),
        ),
        (
            "estimation RMS: velocity".to_string(),
            format!("{:.1} mm/s", s.est_vel_rms * 1e3),
        ),
        (
            "estimation RMS: attitude".to_string(),
            format!("{:.2} deg", s.est_att_rms_deg),
        ),
        (
            "motor saturation".to_string(),
            format!("{:.3} s", s.saturation_time),
        ),
        (
            "controller faults".to_string(),
            s.controller_faults.to_string(),
        ),
        (
            "estimator rejections".to_string(),
            s.estimator_rejections.to_string(),
        ),
        (
            "NaN motor commands".to_string(),
            s.nan_motor_commands.to_string(),
        ),
        (
            "crashed".to_string(),
            s.crash.clone().unwrap_or_else(|| "no".into()),
        ),
    ];
    let plots = report::flight_plots(&flight)?;
    report::write_html(&a.out.join("report.html"), "rfr fly", &table, &plots)?;
    for (k, v) in &table {
        println!("{k:<28} {v}");
    }
    println!("wrote {}/flight.csv and report.html", a.out.display());
    Ok(s.crash.is_none())
}

fn log2csv(a: &Log2CsvArgs) -> Result<()> {
    let log = flightlog::Log::from_file(&a.log)
        .with_context(|| format!("cannot read {}", a.log.display()))?;
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let stem = a
        .log
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "log".into());
    let files = log
        .write_csv_dir(&a.out, &stem)
        .with_context(|| format!("cannot write CSVs into {}", a.out.display()))?;
    for f in files {
        println!("wrote {}", f.display());
    }
    Ok(())
}

fn plan(a: &PlanArgs) -> Result<()> {
    let traj = rfr::plan::plan_file(&a.file)?;
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let csv = a.out.join("trajectory.csv");
    std::fs::write(&csv, planning::csv::to_csv_string(&traj))
        .with_context(|| format!("cannot write {}", csv.display()))?;
    let mission = scenario::Mission {
        trajectory: traj,
        t_start: 0.0,
        duration: traj.duration(),
    };
    let plots = report::reference_plots(&mission)?;
    let table = vec![
        ("pieces".to_string(), traj.len().to_string()),
        ("duration".to_string(), format!("{:.3} s", traj.duration())),
    ];
    report::write_html(&a.out.join("report.html"), "rfr plan", &table, &plots)?;
    println!("{} pieces, {:.3} s", traj.len(), traj.duration());
    println!("wrote {} and report.html", csv.display());
    Ok(())
}

fn sysid(a: &SysidArgs) -> Result<()> {
    let id = sysid::report::identify(&a.data)
        .with_context(|| format!("identification on {} failed", a.data.display()))?;
    let params = a.out.join("params.toml");
    sysid::report::write_file(&params, &sysid::report::params_toml(&id)?)?;
    sysid::report::write_file(
        &a.out.join("sysid.md"),
        &sysid::report::identification_markdown(&id),
    )?;
    let p = &id.params;
    println!("thrust coefficient   {:.4e} N/rpm²", p.thrust_coefficient);
    println!("torque offset        {:?} N·m", p.torque_offset);
    println!("linear drag          {:?} N/(m/s)", p.linear_drag);
    println!("wrote {} and sysid.md", params.display());
    Ok(())
}

fn validate(a: &ValidateArgs) -> Result<()> {
    let id = sysid::report::identify(&a.data)
        .with_context(|| format!("identification on {} failed", a.data.display()))?;
    let v = sysid::report::validate(&id)?;
    let md = sysid::report::validation_markdown(&id, &v);
    sysid::report::write_file(&a.out.join("validation.md"), &md)?;
    sysid::report::write_file(
        &a.out.join("validation-kstep.svg"),
        &sysid::report::validation_svg(&v),
    )?;
    println!("{md}");
    println!(
        "wrote {}/validation.md and validation-kstep.svg",
        a.out.display()
    );
    Ok(())
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind::{
                DisplayHelp, DisplayHelpOnMissingArgumentOrSubcommand, DisplayVersion,
            };
            if matches!(
                e.kind(),
                DisplayHelp | DisplayVersion | DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                e.exit();
            }
            // Usage errors, too, are one line (clap's own text, first line only).
            let text = e.to_string();
            let first = text.lines().next().unwrap_or("invalid arguments");
            eprintln!("rfr: {} (see `rfr --help`)", first.trim());
            return ExitCode::from(2);
        }
    };
    let r = match &cli.command {
        Command::Fly(a) => fly(a).map(|ok| {
            if ok {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            }
        }),
        Command::Log2csv(a) => log2csv(a).map(|()| ExitCode::SUCCESS),
        Command::Plan(a) => plan(a).map(|()| ExitCode::SUCCESS),
        Command::Sysid(a) => sysid(a).map(|()| ExitCode::SUCCESS),
        Command::Validate(a) => validate(a).map(|()| ExitCode::SUCCESS),
    };
    match r {
        Ok(c) => c,
        Err(e) => {
            // One line: the chain of causes joined.
            eprintln!("rfr: error: {}", format!("{e:#}").replace('\n', " "));
            ExitCode::from(2)
        }
    }
}
