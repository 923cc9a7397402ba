//! `rfr`: fly a simulated Crazyflie mission, convert uSD logs, and more.
//!
//! Errors are printed as one line (`rfr: error: …`) with exit status 2; a crashed
//! simulated flight exits with status 1.

use anyhow::{Context, Result};
use clap::Parser;
use mission::flight::{self, FlightConfig};
use mission::{scenario, summary};
use rfr::report;
use std::path::PathBuf;
use std::process::ExitCode;

mod args;
use args::*;

fn fly(a: &FlyArgs) -> Result<bool> {
    let params = load_params(&a.params)?;
    let m = scenario::build(&a.scenario, a.time_scale, a.duration)?;
    let cfg = FlightConfig {
        params,
        mass_scale: a.mass_scale,
        inertia_scale: a.inertia_scale,
        motor_tau: a.motor_tau,
        noise_scale: a.noise_scale,
        estimator: a.estimator,
        seed: a.seed,
        gains: gains(a.gains),
        faults: a.faults.faults(),
    };
    let kind = if a.sil {
        flight::FlightCodeKind::Sil
    } else {
        a.flight_code
    };
    let mut sil = None;
    let flight = if !a.gate_shift.is_empty() {
        return fly_replanned(a, &m, &cfg, kind);
    } else if kind == flight::FlightCodeKind::Sil {
        let opts = mission::sil::SilOptions::from_env();
        flight::fly_with(&m, &cfg, |x0| {
            Ok(sil.insert(mission::sil::SilFlightCode::new(&cfg, x0, &opts)?))
        })?
    } else {
        flight::fly_on(&m, &cfg, kind)?
    };
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let sil_rows = match sil.as_mut() {
        Some(code) => {
            let r = code.finish()?;
            println!("SIL: STM32F405 image under QEMU");
            if let Some(csv) = r.csv() {
                let p = a.out.join("sil_ticks.csv");
                std::fs::write(&p, csv).with_context(|| format!("cannot write {}", p.display()))?;
                println!("wrote {} (instructions of every tick)", p.display());
            }
            r.rows()
        }
        None => Vec::new(),
    };
    drop(sil);
    report::write_csv(&a.out.join("flight.csv"), &flight)?;
    let s = &flight.summary;
    let mut table = summary::flight_table(&format!("{:?}", a.scenario), a.estimator, s);
    table.extend(sil_rows);
    let plots = report::flight_plots(&flight)?;
    if let Some(n) = publish(&a.out, "rfr fly", &table, &plots, a.png)? {
        println!("wrote {n} PNG plots");
    }
    for (k, v) in &table {
        println!("{k:<28} {v}");
    }
    println!("wrote {}/flight.csv and report.html", a.out.display());
    if let Some(url) = &a.meshcat {
        if !(a.meshcat_scale.is_finite() && a.meshcat_scale > 0.0) {
            anyhow::bail!("--meshcat-scale must be positive, got {}", a.meshcat_scale);
        }
        let web = rfr::meshcat::stream(
            url,
            &flight.samples,
            scenario::gates_of(&a.scenario),
            a.meshcat_scale,
        )?;
        println!("streamed to MeshCat: open {web}");
    }
    Ok(s.crash.is_none())
}

/// `rfr fly --gate-shift`: the gates scenario planned and re-planned on board.
fn fly_replanned(
    a: &FlyArgs,
    m: &scenario::Mission,
    cfg: &FlightConfig,
    kind: flight::FlightCodeKind,
) -> Result<bool> {
    use mission::replan;
    if a.scenario != scenario::Scenario::Gates || a.time_scale != 1.0 {
        anyhow::bail!("--gate-shift needs --scenario gates at time scale 1");
    }
    let sil = kind == flight::FlightCodeKind::Sil;
    let (flight, stack) = replan::fly_replanned(m, cfg, sil, &a.gate_shift)?;
    if sil {
        println!("SIL: STM32F405 image under QEMU, stack high-water {stack} B");
    }
    let latency = replan::LATENCY_TICKS;
    for s in &a.gate_shift {
        let [dx, dy, dz] = s.delta;
        println!(
            "gate {} moved by ({dx:+.3}, {dy:+.3}, {dz:+.3}) m, announced at t = {:.3} s, \
             re-planned on board, flown from t = {:.3} s ({latency} ticks later)",
            s.gate,
            s.time(),
            s.time() + f64::from(latency) * flight::SIM_DT
        );
    }
    let gates = replan::moved_gates(&a.gate_shift);
    for (k, p) in replan::gate_passages(&flight, &gates).iter().enumerate() {
        match p {
            Some(p) => println!(
                "gate {k} passed at t = {:.3} s, {:.1} mm from its centre, {:.2}° off its normal",
                p.t,
                p.offset * 1e3,
                p.angle_deg
            ),
            None => println!("gate {k} not passed"),
        }
    }
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    report::write_csv(&a.out.join("flight.csv"), &flight)?;
    let s = &flight.summary;
    let table = summary::flight_table(&format!("{:?}", a.scenario), a.estimator, s);
    let plots = report::flight_plots(&flight)?;
    if let Some(n) = publish(&a.out, "rfr fly", &table, &plots, a.png)? {
        println!("wrote {n} PNG plots");
    }
    for (k, v) in &table {
        println!("{k:<28} {v}");
    }
    println!("wrote {}/flight.csv and report.html", a.out.display());
    Ok(s.crash.is_none())
}

/// Writes `out/report.html` (and, with `png`, each plot as PNG: their number).
fn publish(
    out: &std::path::Path,
    title: &str,
    table: &summary::Table,
    plots: &[report::Plot],
    png: bool,
) -> Result<Option<usize>> {
    report::write_html(&out.join("report.html"), title, table, plots)?;
    Ok(if png {
        Some(report::write_pngs(out, plots)?.len())
    } else {
        None
    })
}

fn gains(g: Gains) -> control::LeeGains<f32> {
    match g {
        Gains::Tuned => control::LeeGains::tuned(),
        Gains::Firmware => control::LeeGains::firmware(),
    }
}

fn load_params(p: &Option<PathBuf>) -> Result<sim::QuadrotorParams> {
    Ok(match p {
        Some(p) => sim::QuadrotorParams::load(p)
            .with_context(|| format!("cannot load parameters from {}", p.display()))?,
        None => sim::QuadrotorParams::crazyflie21_stock(),
    })
}

fn sweep(a: &SweepArgs) -> Result<()> {
    use mission::sweep;
    use std::io::IsTerminal as _;
    sweep::check_runs(a.runs)?;
    if !(a.tracking_bound_mm.is_finite() && a.tracking_bound_mm > 0.0) {
        anyhow::bail!(
            "tracking bound must be positive, got {}",
            a.tracking_bound_mm
        );
    }
    let m = scenario::build(&a.scenario, a.time_scale, a.duration)?;
    let base = FlightConfig {
        params: load_params(&a.params)?,
        mass_scale: 1.0,
        inertia_scale: 1.0,
        motor_tau: None,
        noise_scale: 1.0,
        estimator: a.estimator,
        seed: a.seed,
        gains: gains(a.gains),
        faults: flight::Faults::default(),
    };
    // Fail early on a configuration no run could fly.
    sweep::draw(a.seed, &a.perturb, m.duration)
        .faults
        .validate()?;
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.jobs.unwrap_or(0))
        .build()
        .context("cannot start the worker threads")?;
    let pb = indicatif::ProgressBar::new(a.runs);
    if std::io::stderr().is_terminal() {
        pb.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} flights, {elapsed} elapsed, ETA {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
    } else {
        pb.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let started = std::time::Instant::now();
    let runs = pool.install(|| sweep::run(&m, &base, &a.perturb, a.seed, a.runs, &|| pb.inc(1)));
    pb.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    let st = sweep::stats(&runs, a.tracking_bound_mm * 1e-3);
    sweep::write_csv(&a.out.join("runs.csv"), &runs)?;

    let table = summary::sweep_table(
        &summary::SweepInfo {
            scenario: format!("{:?}", a.scenario),
            scenario_arg: a.scenario.arg(),
            estimator: a.estimator,
            perturb: &a.perturb,
            seed: a.seed,
            runs: a.runs,
            duration: a.duration,
            tracking_bound_mm: a.tracking_bound_mm,
            wall_s: wall,
            threads: pool.current_num_threads(),
        },
        &st,
        &runs,
    );
    let plots = report::sweep_plots(&runs, st.bound)?;
    publish(&a.out, "rfr sweep", &table, &plots, a.png)?;
    for (k, v) in &table {
        println!("{k:<42} {v}");
    }
    println!("wrote {}/runs.csv and report.html", a.out.display());
    Ok(())
}

fn replay(a: &ReplayArgs) -> Result<()> {
    if !(a.mocap_std_mm.is_finite() && a.mocap_std_mm > 0.0) {
        anyhow::bail!(
            "--mocap-std-mm must be a positive number, got {}",
            a.mocap_std_mm
        );
    }
    if !(a.mocap_quat_std.is_finite() && a.mocap_quat_std > 0.0) {
        anyhow::bail!(
            "--mocap-quat-std must be a positive number, got {}",
            a.mocap_quat_std
        );
    }
    let opts = mission::replay::ReplayOptions {
        mocap: a.mocap.map(|m| match m {
            MocapArg::Pose => mission::replay::MocapFusion::Pose,
            MocapArg::Position => mission::replay::MocapFusion::Position,
        }),
        position_std_m: a.mocap_std_mm * 1e-3,
        quat_std_rad: a.mocap_quat_std,
        gyro_scale: a.gyro_scale.unwrap_or([1.0; 3]),
        acc_bias: a.acc_bias,
        start_calibration_s: a.start_calibration,
        strict: a.strict,
    };
    let r = mission::replay::run_with(&a.log, a.estimator, &opts)?;
    if let Some(w) = &r.warning {
        eprintln!("warning: {w}");
    }
    if r.vs_onboard.is_empty() && r.vs_mocap.is_empty() {
        anyhow::bail!(
            "{}: nothing to compare (no on-board estimate rows, no motion capture)",
            a.log.display()
        );
    }
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    report::write_replay_csv(&a.out.join("replay.csv"), &r)?;
    let table = summary::replay_table(&a.log.display().to_string(), a.estimator, &r);
    let plots = report::replay_plots(&r)?;
    publish(&a.out, "rfr replay", &table, &plots, a.png)?;
    for (k, v) in &table {
        println!("{k:<36} {v}");
    }
    println!("wrote {}/replay.csv and report.html", a.out.display());
    Ok(())
}

fn log2csv(a: &Log2CsvArgs) -> Result<()> {
    let log = mission::replay::read_log(&a.log)?;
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
    use mission::feasibility::{check, default_vehicle, feasible_scale, Limits};
    let limits = Limits {
        max_rate: a.max_rate,
        max_tilt_deg: a.max_tilt.unwrap_or(Limits::default().max_tilt_deg),
        margin: a.margin,
    };
    if !(a.margin.is_finite() && (0.0..0.5).contains(&a.margin)) {
        anyhow::bail!("--margin must lie in [0, 0.5), got {}", a.margin);
    }
    if !(a.max_rate.is_finite()
        && a.max_rate > 0.0
        && limits.max_tilt_deg.is_finite()
        && limits.max_tilt_deg > 0.0)
    {
        anyhow::bail!("--max-rate and --max-tilt must be finite and positive");
    }
    let file = mission::plan::read_file(&a.file)?;
    let vehicle = default_vehicle();
    let (scale, planned, feas) = if a.feasible {
        mission::plan::validate(&file)?;
        let d = mission::plan::durations_of(&file)?;
        feasible_scale(&file, &d, &vehicle, &limits)?
    } else {
        let p = mission::plan::plan_mission(&file)?;
        let c = check(&p.trajectory, &vehicle, &limits);
        (1.0, p, c)
    };
    let traj = *planned.trajectory;
    let sol = &planned.solution;
    let worst = sol.worst.map(|g| format!(" ({g})")).unwrap_or_default();
    let mut rows = vec![
        ("pieces".to_string(), traj.len().to_string()),
        ("duration".to_string(), format!("{:.3} s", traj.duration())),
        ("solver".to_string(), planned.solver.to_string()),
        (
            "constraints".to_string(),
            format!(
                "{} rows ({} equalities)",
                planned.problem.rows().len(),
                planned
                    .problem
                    .rows()
                    .iter()
                    .filter(|r| r.is_equality())
                    .count()
            ),
        ),
        ("cost ∫‖snap‖² dt".to_string(), format!("{:.6e}", sol.cost)),
        ("iterations".to_string(), sol.iterations.to_string()),
        (
            "max constraint violation".to_string(),
            format!("{:.1e}{worst}", sol.max_violation),
        ),
        (
            "worst margin".to_string(),
            format!(
                "{:.3} ({} at t = {:.3} s, segment {}){}",
                feas.worst,
                feas.limiter,
                feas.t,
                feas.piece,
                if feas.flyable(a.margin) {
                    ""
                } else {
                    " — NOT flyable"
                }
            ),
        ),
        (
            "motor force min / max".to_string(),
            format!(
                "{:.4} / {:.4} N (limit {:.3} N)",
                feas.min_motor_force,
                feas.max_motor_force,
                vehicle.motor_max_force()
            ),
        ),
        (
            "max body rate / tilt".to_string(),
            format!("{:.2} rad/s / {:.1}°", feas.max_rate, feas.max_tilt_deg),
        ),
    ];
    if a.feasible {
        rows.push((
            "time scale".to_string(),
            format!("×{scale:.4} (shortest flyable with margin {})", a.margin),
        ));
    }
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
    report::write_html(&a.out.join("report.html"), "rfr plan", &rows, &plots)?;
    if a.png {
        report::write_pngs(&a.out, &plots)?;
    }
    for (k, v) in &rows {
        println!("{k:<26} {v}");
    }
    println!("wrote {} and report.html", csv.display());
    Ok(())
}

fn sysid(a: &SysidArgs) -> Result<()> {
    if a.data.is_file() {
        return sysid_file(a);
    }
    let id = sysid::report::identify_with(&a.data, a.strict)
        .with_context(|| format!("identification on {} failed", a.data.display()))?;
    for n in &id.notes {
        eprintln!("note: {n}");
    }
    let params = a.out.join("params.toml");
    sysid::report::write_file(&params, &sysid::report::params_toml(&id)?)?;
    sysid::report::write_file(
        &a.out.join("sysid.md"),
        &sysid::report::identification_markdown(&id),
    )?;
    print_identified(&id.params);
    // The IMU calibrations from motion capture, in the form `rfr replay` takes.
    let (g, b) = (id.gyro.scale, id.accel.bias);
    println!(
        "gyro scale           {:.4},{:.4},{:.4} (rfr replay --gyro-scale)",
        g[0], g[1], g[2]
    );
    println!(
        "accelerometer bias   {:.3},{:.3},{:.3} m/s² (rfr replay --acc-bias)",
        b[0], b[1], b[2]
    );
    println!("wrote {} and sysid.md", params.display());
    Ok(())
}

/// The identified quantities of a parameter set, one per line.
fn print_identified(p: &sim::QuadrotorParams) {
    println!(
        "thrust coefficient   {:.4e} N/rpm²",
        p.airframe.thrust_coefficient
    );
    println!("torque offset        {:?} N·m", p.torque_offset);
    println!("linear drag          {:?} N/(m/s)", p.linear_drag);
}

/// `rfr sysid FILE`: identification from one thrust-stand CSV or one flight log.
fn sysid_file(a: &SysidArgs) -> Result<()> {
    let fit = sysid::single::identify_file_with(&a.data, a.strict)?;
    if let Some(w) = &fit.warning {
        eprintln!("warning: {w}");
    }
    for l in &fit.lines {
        println!("{l}");
    }
    let out = a.out.join("params.toml");
    sysid::report::write_file(&out, &fit.toml()?)?;
    print_identified(&fit.params);
    println!("wrote {}", out.display());
    Ok(())
}

/// `rfr validate LOG`: k-step prediction of one flight by the constant-velocity
/// baseline, the model with the given parameters, and the model with the causal torque
/// trim (`sysid::validate`).
fn validate_log(a: &ValidateArgs) -> Result<()> {
    use sysid::validate as v;
    let params = || {
        Ok(match &a.params {
            Some(p) => sim::QuadrotorParams::load(p)
                .with_context(|| format!("cannot load parameters from {}", p.display()))?,
            None => sim::QuadrotorParams::crazyflie21_logging(),
        })
    };
    let label = a
        .params
        .as_ref()
        .map_or("34.7 g logging configuration".into(), |p| {
            p.display().to_string()
        });
    let r = sysid::single::validate_log(&a.data, params, &label, a.strict)?;
    if let Some(w) = &r.warning {
        eprintln!("warning: {w}");
    }
    let (curves, md, table) = (&r.curves, &r.markdown, &r.table);
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    sysid::report::write_file(&a.out.join("validation.md"), md)?;
    let colors = [
        plotters::style::RGBColor(85, 85, 85),
        plotters::style::RGBColor(214, 39, 40),
        plotters::style::RGBColor(31, 119, 180),
        plotters::style::RGBColor(255, 127, 14),
    ];
    let labels = sysid::single::LOG_PREDICTORS;
    let plot =
        |stem: &str, title: &str, unit: &'static str, get: &dyn Fn(&v::KErr) -> f64| report::Plot {
            stem: stem.into(),
            title: title.into(),
            spec: report::Spec::Lines {
                x_label: "k (log steps of ≈ 2 ms)",
                y_label: unit,
                series: curves
                    .iter()
                    .enumerate()
                    .map(|(i, (_, c))| report::Series {
                        label: labels[i],
                        color: colors[i],
                        points: c
                            .iter()
                            .enumerate()
                            .map(|(k, e)| ((k + 1) as f64, get(e)))
                            .collect(),
                    })
                    .collect(),
                dots: false,
            },
        };
    let plots = vec![
        plot(
            "kstep_position",
            "k-step position error (RMS)",
            "mm",
            &|e| e.pos_rms() * 1e3,
        ),
        plot(
            "kstep_velocity",
            "k-step velocity error (RMS)",
            "mm/s",
            &|e| e.vel_rms() * 1e3,
        ),
        plot(
            "kstep_rotation",
            "k-step rotation error (RMS)",
            "deg",
            &|e| e.rot_rms().to_degrees(),
        ),
        plot(
            "kstep_omega",
            "k-step angular-velocity error (RMS)",
            "rad/s",
            &|e| e.omega_rms(),
        ),
    ];
    report::write_html(&a.out.join("report.html"), "rfr validate", table, &plots)?;
    print!("{md}");
    println!("wrote {}/validation.md and report.html", a.out.display());
    Ok(())
}

fn validate(a: &ValidateArgs) -> Result<()> {
    if a.data.is_file() {
        return validate_log(a);
    }
    if a.params.is_some() {
        anyhow::bail!("--params applies to a single log; a data folder is identified from its own thrust-stand and flights");
    }
    let id = sysid::report::identify_with(&a.data, a.strict)
        .with_context(|| format!("identification on {} failed", a.data.display()))?;
    for n in &id.notes {
        eprintln!("note: {n}");
    }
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

/// The chain of causes joined into one line, each cause once: a library error whose
/// message already ends with its source's text (an I/O error it wraps) would otherwise
/// print that text twice.
fn one_line(e: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for cause in e.chain() {
        let text = cause.to_string().replace('\n', " ");
        if parts.last().is_some_and(|last| last.ends_with(&text)) {
            continue;
        }
        parts.push(text);
    }
    parts.join(": ")
}

/// A reader that stops early (`rfr replay … | head`) closes the pipe; Rust then fails the
/// next print with a panic. Exit quietly instead, with the status a C tool killed by
/// SIGPIPE has (128 + 13).
fn quiet_broken_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let p = info.payload();
        let msg = p
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| p.downcast_ref::<&str>().copied())
            .unwrap_or("");
        if msg.contains("failed printing to stdout") && msg.contains("Broken pipe") {
            std::process::exit(141);
        }
        default(info);
    }));
}

fn main() -> ExitCode {
    quiet_broken_pipe();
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
        Command::Replay(a) => replay(a).map(|()| ExitCode::SUCCESS),
        Command::Plan(a) => plan(a).map(|()| ExitCode::SUCCESS),
        Command::Sysid(a) => sysid(a).map(|()| ExitCode::SUCCESS),
        Command::Validate(a) => validate(a).map(|()| ExitCode::SUCCESS),
        Command::Sweep(a) => sweep(a).map(|()| ExitCode::SUCCESS),
    };
    match r {
        Ok(c) => c,
        Err(e) => {
            eprintln!("rfr: error: {}", one_line(&e));
            ExitCode::from(2)
        }
    }
}
