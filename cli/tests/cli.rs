//! The command line as a user meets it: exit codes, one-line errors, outputs.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is a failed test

use std::process::Command;

fn rfr(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rfr"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn bad_input_is_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.csv");
    let bad_params = dir.path().join("bad.toml");
    std::fs::write(&bad_params, "mass = -1\n").unwrap();
    let garbage_log = dir.path().join("garbage");
    std::fs::write(&garbage_log, b"\xbc\x02\x00garbage").unwrap();
    let cases: Vec<Vec<String>> = vec![
        vec![
            "fly".into(),
            "--scenario".into(),
            missing.display().to_string(),
        ],
        vec![
            "fly".into(),
            "--params".into(),
            bad_params.display().to_string(),
        ],
        vec!["fly".into(), "--time-scale".into(), "0".into()],
        vec!["fly".into(), "--mass-scale".into(), "NaN".into()],
        vec!["fly".into(), "--duration".into(), "-3".into()],
        vec!["log2csv".into(), garbage_log.display().to_string()],
        vec!["validate".into(), missing.display().to_string()],
        vec!["replay".into(), missing.display().to_string()],
        vec!["log2csv".into(), missing.display().to_string()],
        // on-board re-planning: the gates scenario only, gates 0–2, announced in time
        vec!["fly".into(), "--gate-shift".into(), "1:0,0.1,0".into()],
        vec![
            "fly".into(),
            "--scenario".into(),
            "gates".into(),
            "--gate-shift".into(),
            "3:0,0,0".into(),
        ],
        vec![
            "fly".into(),
            "--scenario".into(),
            "gates".into(),
            "--gate-shift".into(),
            "1:0,0.1".into(),
        ],
        vec![
            "fly".into(),
            "--scenario".into(),
            "gates".into(),
            "--gate-shift".into(),
            "1:0,0.1,0@4.9".into(),
            "--out".into(),
            dir.path().join("late").display().to_string(),
        ],
    ];
    for args in cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = rfr(&a);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{a:?}: {err}");
        assert_eq!(
            err.trim_end().lines().count(),
            1,
            "{a:?}: not one line: {err}"
        );
        assert!(err.starts_with("rfr: error: "), "{a:?}: {err}");
        // each cause once (an I/O error used to be printed twice)
        let parts: Vec<&str> = err.trim_end().split(": ").collect();
        assert!(
            parts.windows(2).all(|w| w[0] != w[1]),
            "{a:?}: a cause repeated: {err}"
        );
    }
}

#[test]
fn a_moved_gate_is_replanned_on_board_and_passed() {
    let dir = tempfile::tempdir().unwrap();
    let out = rfr(&[
        "fly",
        "--scenario",
        "gates",
        "--gate-shift",
        "1:0,0.1,0.05",
        "--out",
        &dir.path().display().to_string(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert!(
        text.contains("gate 1 moved by (+0.000, +0.100, +0.050) m, announced at t = 3.500 s"),
        "{text}"
    );
    let line = text
        .lines()
        .find(|l| l.starts_with("gate 1 passed"))
        .expect("gate 1 line");
    let mm: f64 = line
        .split(", ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(mm <= mission::tolerances::GATE_PASSAGE_M * 1e3, "{line}");
}

#[test]
fn a_crash_exits_1_and_a_good_flight_0() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("f");
    let o = out_dir.display().to_string();
    // Three times the mass: the motors cannot hold it up.
    let heavy = rfr(&[
        "fly",
        "--scenario",
        "hover",
        "--mass-scale",
        "3",
        "--out",
        &o,
    ]);
    assert_eq!(
        heavy.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&heavy.stderr)
    );
    assert!(String::from_utf8_lossy(&heavy.stdout).contains("hit the floor"));
    let ok = rfr(&[
        "fly",
        "--scenario",
        "hover",
        "--estimator",
        "mahony",
        "--out",
        &o,
    ]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let csv = std::fs::read_to_string(out_dir.join("flight.csv")).unwrap();
    // 5 s at 500 Hz plus the header.
    assert_eq!(csv.lines().count(), 2501);
    assert!(!csv.contains("NaN"));
}

fn field<'a>(header: &'a str, row: &'a [String], name: &str) -> &'a str {
    let i = header
        .split(',')
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    &row[i]
}

/// Splits a CSV line (quoted fields allowed, no escaped quotes inside).
fn csv_fields(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(String::new()),
            c => out.last_mut().unwrap().push(c),
        }
    }
    out
}

#[test]
fn sweep_is_deterministic_across_threads_and_every_run_replays_with_fly() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let base = [
        "sweep",
        "--scenario",
        "hover",
        "--duration",
        "2",
        "-n",
        "6",
        "--seed",
        "40",
        "--perturb",
        "all",
    ];
    let run = |out: &std::path::Path, jobs: &str| {
        let mut args = base.to_vec();
        let o = out.display().to_string();
        args.extend(["-j", jobs, "--out", &o]);
        let r = rfr(&args);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        (
            String::from_utf8_lossy(&r.stdout).into_owned(),
            std::fs::read_to_string(out.join("runs.csv")).unwrap(),
        )
    };
    let (stdout, csv_a) = run(&a, "2");
    let (_, csv_b) = run(&b, "1");
    assert_eq!(csv_a, csv_b, "results depend on the thread count");
    for key in [
        "NaN motor commands",
        "crashed",
        "within 50 mm",
        "controller alone",
        "MEKF NEES",
        "worst #1",
    ] {
        assert!(stdout.contains(key), "summary lacks {key}: {stdout}");
    }
    let lines: Vec<&str> = csv_a.lines().collect();
    assert_eq!(lines.len(), 7, "header + 6 runs");
    let seeds: Vec<String> = lines[1..]
        .iter()
        .map(|l| csv_fields(l)[0].clone())
        .collect();
    assert_eq!(seeds, ["40", "41", "42", "43", "44", "45"]);
    let html = std::fs::read_to_string(a.join("report.html")).unwrap();
    assert!(
        html.matches("<svg").count() >= 3,
        "sweep report lacks plots"
    );

    // The first run, replayed by `rfr fly` from its replay column, gives the same flight.
    let row = csv_fields(lines[1]);
    let header = lines[0];
    let flags = field(header, &row, "replay").to_string();
    assert!(flags.contains("--mass-scale") && flags.contains("--motor-fault"));
    let f = dir.path().join("f").display().to_string();
    let mut args = vec![
        "fly",
        "--scenario",
        "hover",
        "--duration",
        "2",
        "--estimator",
        "mekf",
        "--out",
        &f,
    ];
    args.extend(flags.split_whitespace());
    let fly = rfr(&args);
    let out = String::from_utf8_lossy(&fly.stdout);
    let mm = |name: &str| field(header, &row, name).parse::<f64>().unwrap() * 1e3;
    let expect = format!("{:.1} / {:.1} mm", mm("tracking_rms"), mm("tracking_max"));
    assert!(
        out.contains(&expect),
        "replay differs: want {expect}, got {out}"
    );
    let crashed = field(header, &row, "crashed") == "1";
    assert_eq!(
        fly.status.code(),
        Some(if crashed { 1 } else { 0 }),
        "{out}"
    );
}

#[test]
fn sweep_and_fault_flags_reject_bad_input_in_one_line() {
    for args in [
        vec!["sweep", "--perturb", "mass,wind"],
        vec!["sweep", "-n", "0"],
        vec!["sweep", "--tracking-bound-mm", "-1"],
        vec!["fly", "--motor-fault", "5:0.8"],
        vec!["fly", "--imu-bias", "1,2,3"],
        vec!["fly", "--init-tilt-deg", "120"],
        vec!["fly", "--tof-outliers", "2"],
        vec!["fly", "--motor-constant-scale", "NaN"],
    ] {
        let out = rfr(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("rfr: "), "{args:?}: {err}");
    }
}

/// Fraction of pixels that are not (near) white, and the image size.
fn png_ink(path: &std::path::Path) -> (f64, (u32, u32)) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let ch = info.color_type.samples();
    let px = &buf[..info.buffer_size()];
    let dark = px
        .chunks(ch)
        .filter(|p| p.iter().take(3).any(|&c| c < 200))
        .count();
    (
        dark as f64 / (px.len() / ch) as f64,
        (info.width, info.height),
    )
}

#[test]
fn png_export_writes_every_plot_with_text() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("gate.toml");
    std::fs::write(
        &plan,
        "[[waypoint]]\nposition = [0.0, 0.0, 1.0]\n[[waypoint]]\nposition = [1.0, 0.5, 1.0]\n\
         duration = 1.5\n[[waypoint]]\nposition = [2.0, 0.0, 1.0]\nduration = 1.5\n",
    )
    .unwrap();
    let out = dir.path().join("p");
    let o = out.display().to_string();
    let r = rfr(&["plan", &plan.display().to_string(), "--png", "--out", &o]);
    let err = String::from_utf8_lossy(&r.stderr);
    if err.contains("found none") && std::env::var_os("CI").is_none() {
        eprintln!("skipped: no TrueType font installed ({err})");
        return;
    }
    assert!(r.status.success(), "{err}");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let n_svg = html.matches("<svg").count();
    let pngs: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .collect();
    assert_eq!(pngs.len(), n_svg, "one PNG per plot");
    for p in &pngs {
        let (ink, size) = png_ink(p);
        assert_eq!(size, (1440, 520), "{}", p.display());
        // Axes, grid, three curves and the labels: a few % of the pixels; a blank or
        // text-less image would be far below.
        assert!(ink > 0.02 && ink < 0.5, "{}: ink {ink:.4}", p.display());
    }
    let w = 1440usize;
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(out.join("position.png")).unwrap(),
    ));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    reader.next_frame(&mut buf).unwrap();
    // The caption sits in the top 40 px (20 px at 1×): there must be dark pixels there.
    let title_ink = buf[..w * 3 * 40]
        .chunks(3)
        .filter(|p| p.iter().any(|&c| c < 128))
        .count();
    assert!(title_ink > 100, "no title text drawn ({title_ink} dark px)");
}

/// `RFR_DATA` under the policy of [`testkit::data`]: `None` (skip) if unset; a failure
/// when `CI` is set without it.
fn data_dir(test: &str) -> Option<std::path::PathBuf> {
    testkit::data_dir(test)
}

/// The value after `key` on the summary line that starts with `key`, as numbers.
fn numbers_on(stdout: &str, key: &str) -> Vec<f64> {
    let line = stdout
        .lines()
        .find(|l| l.starts_with(key))
        .unwrap_or_else(|| panic!("no line {key} in {stdout}"));
    line[key.len()..]
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .filter_map(|w| w.parse::<f64>().ok())
        .collect()
}

#[test]
fn replay_compares_with_onboard_and_mocap_on_the_real_logs() {
    let Some(data) = data_dir("replay_compares_with_onboard_and_mocap_on_the_real_logs") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let run = |log: &str, est: &str| {
        let out = dir.path().join(format!("{est}-{}", log.replace('/', "-")));
        let r = rfr(&[
            "replay",
            &data.join(log).display().to_string(),
            "--estimator",
            est,
            "--out",
            &out.display().to_string(),
        ]);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        let csv = std::fs::read_to_string(out.join("replay.csv")).unwrap();
        let html = std::fs::read_to_string(out.join("report.html")).unwrap();
        (String::from_utf8_lossy(&r.stdout).into_owned(), csv, html)
    };
    // MEKF on a motion-capture flight: both comparisons, position within centimetres
    // of the mocap (the filter fuses it), attitude within a few degrees.
    let (out, csv, html) = run("crazyflie/flights/jana00", "mekf");
    let mocap = numbers_on(&out, "RMS vs motion capture");
    // [poses, position mm, attitude deg]
    assert!(mocap[0] > 100.0, "{out}");
    assert!(mocap[1] < 20.0 && mocap[2] < 5.0, "{out}");
    assert!(csv.lines().count() > 1000, "replay.csv too short");
    assert!(
        html.matches("<svg").count() >= 8,
        "replay report lacks plots"
    );
    // MEKF on the flow-deck log (no mocap): compared with the on-board filter only.
    let (out, _, _) = run("crazyflie/mekf/fr00", "mekf");
    assert!(!out.contains("motion capture ("), "{out}");
    let onboard = numbers_on(&out, "RMS vs on-board");
    assert!(onboard[1] < 200.0, "position vs on-board {out}");
    // The attitude filters: tilt follows the on-board estimate within a few degrees.
    for est in ["mahony", "madgwick"] {
        let (out, csv, _) = run("crazyflie/flights/jana00", est);
        let tilt = numbers_on(&out, "tilt RMS");
        assert!(tilt[0] < 5.0 && tilt[1] < 5.0, "{est}: {out}");
        // No position or velocity is invented, and no all-NaN column is written: the
        // attitude filters' CSV has attitude columns (and the references) only.
        let head = csv.lines().next().unwrap();
        assert!(head.starts_with("t,roll,pitch,yaw,"), "{est}: {head}");
        assert!(!csv.contains("NaN"), "{est}: NaN in replay.csv");
    }
}

#[test]
fn replay_applies_an_accelerometer_calibration_and_says_so() {
    let Some(data) = data_dir("replay_applies_an_accelerometer_calibration_and_says_so") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let log = data.join("crazyflie/flights/jana00").display().to_string();
    let out = dir.path().display().to_string();
    // The bias `rfr sysid` fits on the other four flights (docs/sysid.md).
    let r = rfr(&[
        "replay",
        &log,
        "--acc-bias",
        "0.146,-0.079,-0.002",
        "--out",
        &out,
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let text = String::from_utf8_lossy(&r.stdout);
    assert!(
        text.contains("accelerometer bias [0.146, -0.079, -0.002] m/s², whole specific force used"),
        "{text}"
    );
    let calibrated = numbers_on(&text, "RMS vs motion capture")[1];
    let r = rfr(&["replay", &log, "--out", &out]);
    let plain = numbers_on(&String::from_utf8_lossy(&r.stdout), "RMS vs motion capture")[1];
    assert!(
        calibrated < plain,
        "position {calibrated} mm vs uncalibrated {plain} mm"
    );
    // A bias beyond any accelerometer's zero-g offset is refused in one line.
    let r = rfr(&["replay", &log, "--acc-bias", "2,0,0", "--out", &out]);
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("below 1 m/s²") && err.lines().count() == 1,
        "{err}"
    );
}

#[test]
fn replay_calibrates_from_the_first_seconds_and_compares_after_them() {
    let Some(data) = data_dir("replay_calibrates_from_the_first_seconds_and_compares_after_them")
    else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let log = data.join("crazyflie/flights/jana01").display().to_string();
    let out = dir.path().display().to_string();
    let run = |extra: &[&str]| {
        let mut a = vec!["replay", log.as_str(), "--mocap", "position", "--out", &out];
        a.extend_from_slice(extra);
        let r = rfr(&a);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        String::from_utf8_lossy(&r.stdout).into_owned()
    };
    let cal = run(&["--start-calibration"]);
    assert!(
        cal.contains("from the first 3 s (compared after them), whole specific force used"),
        "{cal}"
    );
    let plain = run(&[]);
    // The continuously yawing flight: without the gyro bias its yaw drifts by ≈ 10°.
    let yaw = |t: &str| numbers_on(t, "RMS vs motion capture")[2];
    assert!(yaw(&cal) < 0.5 * yaw(&plain), "{cal}\n{plain}");
    // Fewer poses are compared: those of the calibration window are left out.
    let poses = |t: &str| numbers_on(t, "RMS vs motion capture")[0];
    assert!(poses(&cal) < poses(&plain), "{cal}\n{plain}");
    let r = rfr(&["replay", &log, "--start-calibration", "--acc-bias", "0,0,0"]);
    assert_eq!(r.status.code(), Some(2));
}

#[test]
fn validate_takes_a_single_log() {
    let Some(data) = data_dir("validate_takes_a_single_log") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v");
    let r = rfr(&[
        "validate",
        &data.join("crazyflie/flights/jana00").display().to_string(),
        "--out",
        &out.display().to_string(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let md = std::fs::read_to_string(out.join("validation.md")).unwrap();
    // Everything the folder mode reports per flight: the four goals, and position,
    // velocity, rotation and angular velocity for the constant-velocity baseline, the
    // model, the model with its trim and the swap check.
    for g in [
        "velocity < const-vel",
        "ω at k = 10",
        "rotation at k = 50",
        "swap M2↔M3",
    ] {
        assert!(md.contains(g), "goal {g} missing: {md}");
    }
    // In each table the errors grow with the horizon: k = 50 worse than k = 1 for every
    // predictor.
    for title in [
        "position error",
        "velocity error",
        "rotation error",
        "angular-velocity error",
    ] {
        let table = md.split(&format!("## {title}")).nth(1).expect(title);
        let row = |k: &str| -> Vec<f64> {
            let l = table
                .lines()
                .find(|l| l.starts_with(&format!("| {k} |")))
                .unwrap();
            l.split('|')
                .skip(2)
                .filter_map(|c| c.trim().parse().ok())
                .collect()
        };
        let (k1, k50) = (row("1"), row("50"));
        assert_eq!(k1.len(), 4, "{title}: {md}");
        for (a, b) in k1.iter().zip(&k50) {
            assert!(a < b && *a > 0.0, "{title}: {md}");
        }
    }
    assert!(std::fs::read_to_string(out.join("report.html"))
        .unwrap()
        .contains("<svg"));
    // A log without motion capture cannot be validated: one line, exit 2.
    let r = rfr(&[
        "validate",
        &data.join("crazyflie/mekf/fr00").display().to_string(),
        "--out",
        &out.display().to_string(),
    ]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
}

#[test]
fn replay_and_validate_reject_bad_logs_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let garbage = dir.path().join("garbage");
    std::fs::write(&garbage, b"\xbc\x02\x00garbage").unwrap();
    let g = garbage.display().to_string();
    let missing = dir.path().join("missing").display().to_string();
    for args in [
        vec!["replay", g.as_str()],
        vec!["replay", missing.as_str()],
        vec!["replay", g.as_str(), "--estimator", "truth"],
        vec!["validate", g.as_str()],
        vec!["validate", missing.as_str()],
    ] {
        let out = rfr(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("rfr: error: "), "{args:?}: {err}");
    }
}

#[test]
fn every_subcommand_has_help() {
    for (sub, must) in [
        ("fly", "--meshcat"),
        ("plan", "--png"),
        ("replay", "--estimator"),
        ("validate", "--params"),
        ("sysid", "--out"),
        ("log2csv", "--out"),
        ("sweep", "--perturb"),
    ] {
        let r = rfr(&[sub, "--help"]);
        let out = String::from_utf8_lossy(&r.stdout);
        assert!(r.status.success(), "{sub} --help failed");
        assert!(out.contains(must), "{sub} --help lacks {must}: {out}");
    }
}

/// The `thrust_coefficient` of a params.toml written by `rfr sysid`.
fn toml_kf(path: &std::path::Path) -> f64 {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .find_map(|l| l.strip_prefix("thrust_coefficient = "))
        .unwrap_or_else(|| panic!("no thrust_coefficient in {text}"))
        .trim()
        .parse()
        .unwrap()
}

#[test]
fn sysid_takes_a_thrust_stand_csv_or_one_flight_log() {
    let Some(data) = data_dir("sysid_takes_a_thrust_stand_csv_or_one_flight_log") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (stand, flight) = (dir.path().join("stand"), dir.path().join("flight"));
    for (input, out) in [
        ("crazyflie/thrust-stand/cf2.1-stock-prop.csv", &stand),
        ("crazyflie/flights/jana00", &flight),
    ] {
        let r = rfr(&[
            "sysid",
            &data.join(input).display().to_string(),
            "--out",
            &out.display().to_string(),
        ]);
        assert!(
            r.status.success(),
            "{input}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
        // The file is a parameter set the simulator takes.
        let p = out.join("params.toml").display().to_string();
        let fly = rfr(&[
            "fly",
            "--params",
            &p,
            "--duration",
            "0.5",
            "--estimator",
            "truth",
            "--out",
            &out.join("fly").display().to_string(),
        ]);
        assert!(
            fly.status.success(),
            "{input}: {}",
            String::from_utf8_lossy(&fly.stderr)
        );
    }
    // Two independent measurements of one quantity: the stand's load cell and the hover
    // balance of a flight (m a_z = kf Σ rpm²) agree within 10 % (the pooled flights give
    // 6 % below the stand, docs/sysid.md).
    let (ks, kf) = (
        toml_kf(&stand.join("params.toml")),
        toml_kf(&flight.join("params.toml")),
    );
    assert!(
        (kf / ks - 1.0).abs() < 0.10,
        "stand {ks:e} vs flight {kf:e}"
    );
    // A CSV without the stand's columns: one line, exit 2.
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "a,b\n1,2\n").unwrap();
    let r = rfr(&[
        "sysid",
        &bad.display().to_string(),
        "--out",
        &dir.path().join("x").display().to_string(),
    ]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
}

#[test]
fn a_truncated_log_is_read_up_to_its_damage_by_sysid_and_validate_and_refused_strictly() {
    let Some(data) = data_dir("a_truncated_log_is_read_up_to_its_damage") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let flights = dir.path().join("crazyflie/flights");
    std::fs::create_dir_all(&flights).unwrap();
    let src = data.join("crazyflie/flights");
    let bytes = std::fs::read(src.join("jana10")).unwrap();
    // 99.9 % of the log: the last record is cut.
    std::fs::write(flights.join("jana10"), &bytes[..bytes.len() * 999 / 1000]).unwrap();
    std::fs::copy(src.join("jana00"), flights.join("jana00")).unwrap();
    std::fs::copy(src.join("config.txt"), flights.join("config.txt")).unwrap();
    let log = flights.join("jana10").display().to_string();
    let folder = dir.path().display().to_string();
    let out = dir.path().join("out").display().to_string();
    for sub in ["sysid", "validate"] {
        for input in [&log, &folder] {
            let r = rfr(&[sub, input, "--out", &out]);
            let err = String::from_utf8_lossy(&r.stderr);
            assert!(r.status.success(), "{sub} {input}: {err}");
            assert!(
                err.contains("jana10: damaged at byte"),
                "{sub} {input}: {err}"
            );
            let r = rfr(&[sub, input, "--strict", "--out", &out]);
            let err = String::from_utf8_lossy(&r.stderr);
            assert_eq!(r.status.code(), Some(2), "{sub} {input} --strict: {err}");
            assert!(
                err.trim_end().lines().count() == 1
                    && err.contains("jana10")
                    && err.contains("byte"),
                "{sub} {input} --strict: {err}"
            );
        }
    }
}

#[test]
fn replay_help_matches_what_replay_does() {
    // The MEKF fuses a motion-capture log's poses, and the attitude filters' CSV has no
    // position or velocity of their own: the help must not say otherwise.
    let r = rfr(&["replay", "--help"]);
    let out = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success());
    for wrong in [
        "(the flow deck), no motion capture",
        "IMU); position and velocity from motion capture",
    ] {
        assert!(!out.contains(wrong), "replay --help says {wrong:?}: {out}");
    }
    assert!(
        out.contains("a replay estimates the attitude only"),
        "{out}"
    );
}

/// Bad missions: an unreachable gate, contradictory constraints, non-finite numbers, an
/// infeasible corridor and more pieces than the Crazyflie holds are each one line on
/// stderr naming the problem, exit status 2, and no output folder.
#[test]
fn bad_missions_are_one_line_exit_2_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let ends = "[[waypoint]]\nposition = [0.0, 0.0, 1.0]\n";
    let last = "[[waypoint]]\nposition = [0.0, 1.0, 1.0]\nduration = 1.0\n";
    let many: String = (0..33)
        .map(|k| format!("[[waypoint]]\nposition = [{k}.0, 0.0, 1.0]\nduration = 1.0\n"))
        .collect();
    let corridor = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/corridor.toml"),
    )
    .unwrap()
    .replace(
        "velocity_max = [2.0, 2.0, 2.0]",
        "velocity_max = [1.5, 1.5, 1.5]",
    );
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "gate outside its box",
            format!(
                "{ends}[[waypoint]]\nposition = [0.0, 0.5, 2.0]\nduration = 1.0\n\
                 gate = {{ rpy_deg = [0.0, 0.0, 90.0], size = [0.2, 0.2] }}\n\
                 box = {{ lower = [-0.5, -0.5, 0.5], upper = [0.5, 1.5, 1.5] }}\n{last}"
            ),
            "gate at waypoint 1 cannot be reached",
        ),
        (
            "gate upside down",
            format!(
                "{ends}[[waypoint]]\nposition = [0.0, 0.5, 1.0]\nduration = 1.0\n\
                 gate = {{ rpy_deg = [120.0, 0.0, 90.0] }}\n{last}"
            ),
            "gate at waypoint 1 cannot be reached",
        ),
        (
            "gate tilt against a fixed acceleration",
            format!(
                "{ends}[[waypoint]]\nposition = [0.0, 0.5, 1.0]\nduration = 1.0\n\
                 acceleration = [0.0, 0.0, 0.0]\ngate = {{ rpy_deg = [60.0, 0.0, 90.0] }}\n{last}"
            ),
            "contradictory constraints: the gate thrust direction at waypoint 1",
        ),
        (
            "empty box",
            format!("{ends}{last}box = {{ lower = [0.0, 0.0, 1.0], upper = [-1.0, 1.0, 1.0] }}\n"),
            "contradictory constraints: the box of segment 0",
        ),
        (
            "NaN position",
            format!("{ends}[[waypoint]]\nposition = [nan, 1.0, 1.0]\nduration = 1.0\n"),
            "non-finite",
        ),
        (
            "infinite duration",
            format!("{ends}[[waypoint]]\nposition = [0.0, 1.0, 1.0]\nduration = inf\n"),
            "duration must be finite",
        ),
        (
            "infinite velocity bound",
            format!("velocity_max = [inf, 1.0, 1.0]\n{ends}{last}"),
            "velocity_max must be finite",
        ),
        (
            "32 pieces",
            many,
            "the mission has 32 pieces; the Crazyflie's trajectory memory holds at most 31",
        ),
        ("infeasible corridor", corridor, "infeasible: no trajectory"),
    ];
    for (i, (name, text, needle)) in cases.iter().enumerate() {
        let file = dir.path().join(format!("m{i}.toml"));
        std::fs::write(&file, text).unwrap();
        let out = dir.path().join(format!("out{i}"));
        let r = rfr(&[
            "plan",
            &file.display().to_string(),
            "--out",
            &out.display().to_string(),
        ]);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{name}: {err}");
        assert_eq!(err.lines().count(), 1, "{name}: {err}");
        assert!(err.starts_with("rfr: error: "), "{name}: {err}");
        assert!(err.contains(needle), "{name}: {err}");
        assert!(!out.exists(), "{name}: wrote {}", out.display());
    }
}

/// `rfr plan --feasible` on the corridor without its kinematic bounds (the vehicle alone
/// limits the timing) prints the scale and writes a plan that `rfr fly` follows without
/// saturating a motor.
#[test]
fn feasible_plan_flies_without_motor_saturation() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/corridor.toml"),
    )
    .unwrap()
    .replace("velocity_max = [2.0, 2.0, 2.0]", "")
    .replace("acceleration_max = [4.0, 4.0, 4.0]", "");
    let file = dir.path().join("free.toml");
    std::fs::write(&file, text).unwrap();
    let plan_dir = dir.path().join("plan");
    let r = rfr(&[
        "plan",
        &file.display().to_string(),
        "--feasible",
        "--margin",
        "0.2",
        "--out",
        &plan_dir.display().to_string(),
    ]);
    let out = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let scale_line = out
        .lines()
        .find(|l| l.starts_with("time scale"))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(scale_line.contains('×'), "{scale_line}");
    assert!(!out.contains("NOT flyable"), "{out}");
    let fly_dir = dir.path().join("fly");
    let f = rfr(&[
        "fly",
        "--scenario",
        &plan_dir.join("trajectory.csv").display().to_string(),
        "--estimator",
        "truth",
        "--out",
        &fly_dir.display().to_string(),
    ]);
    let fo = String::from_utf8_lossy(&f.stdout);
    assert!(f.status.success(), "{fo}");
    let sat = fo
        .lines()
        .find(|l| l.starts_with("motor saturation"))
        .unwrap_or_else(|| panic!("{fo}"));
    assert!(sat.ends_with(" 0.000 s"), "{sat}");
}

/// The course with its 60° gate as a thrust direction (examples/course_gate.toml): not
/// flyable with the default tilt limit (the controller's 60° clamp, with margin); with
/// `--max-tilt 75` `rfr plan --feasible` prints the scale, and `rfr fly` of the result
/// saturates no motor.
#[test]
fn course_gate_feasible_flies_without_motor_saturation() {
    let dir = tempfile::tempdir().unwrap();
    let example =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/course_gate.toml");
    let plan_dir = dir.path().join("plan");
    let r = rfr(&[
        "plan",
        &example.display().to_string(),
        "--feasible",
        "--out",
        &plan_dir.display().to_string(),
    ]);
    assert!(!r.status.success());
    let r = rfr(&[
        "plan",
        &example.display().to_string(),
        "--feasible",
        "--max-tilt",
        "75",
        "--out",
        &plan_dir.display().to_string(),
    ]);
    let out = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(
        out.lines()
            .any(|l| l.starts_with("time scale") && l.contains('×')),
        "{out}"
    );
    assert!(!out.contains("NOT flyable"), "{out}");
    let f = rfr(&[
        "fly",
        "--scenario",
        &plan_dir.join("trajectory.csv").display().to_string(),
        "--out",
        &dir.path().join("fly").display().to_string(),
    ]);
    let fo = String::from_utf8_lossy(&f.stdout);
    assert!(f.status.success(), "{fo}");
    let sat = fo
        .lines()
        .find(|l| l.starts_with("motor saturation"))
        .unwrap_or_else(|| panic!("{fo}"));
    assert!(sat.ends_with(" 0.000 s"), "{sat}");
}
