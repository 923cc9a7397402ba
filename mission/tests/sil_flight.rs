//! Software-in-the-loop ([`mission::sil::SilFlightCode`]): the firmware ABI flown on the
//! STM32F405 image under QEMU gives, bit for bit, the motor commands, estimates and
//! trajectory of the same ABI flown on the host ([`FlightCodeKind::Abi`]); and a guest
//! that exits, hangs or sends a malformed frame ends the flight with an error naming the
//! tick (a stand-in emulator script plays the bad guest before the first tick, the real
//! image asked by a fault request mid-flight). The flights count instructions per tick
//! (QEMU's plugin) and check the counts against the on-target benchmark's tick.
//!
//! Needs `qemu-system-arm` and the image (`scripts/test.sh qemu` builds it and runs these
//! tests with `--ignored`). Without QEMU the tests say so and pass, unless `CI` is set.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mission::flight::{self, EstimatorKind, Faults, Flight, FlightCodeKind, FlightConfig};
use mission::scenario::{self, Scenario};
use mission::sil::{SilFault, SilFlightCode, SilOptions};
use std::path::Path;
use std::time::{Duration, Instant};

fn config() -> FlightConfig {
    FlightConfig {
        params: sim::QuadrotorParams::crazyflie21_stock(),
        mass_scale: 1.0,
        inertia_scale: 1.0,
        motor_tau: None,
        noise_scale: 1.0,
        estimator: EstimatorKind::Mekf,
        seed: 1,
        gains: mission::closed_loop::tuned_gains(),
        faults: Faults::default(),
    }
}

/// Whether the SIL prerequisites are there; `false` (skip) only outside CI.
fn ready(opts: &SilOptions) -> bool {
    let qemu = std::process::Command::new(&opts.qemu)
        .arg("--version")
        .output()
        .is_ok();
    let image = opts.image.is_file();
    if qemu && image {
        return true;
    }
    let why = if qemu {
        format!(
            "no SIL image at {} (build: {})",
            opts.image.display(),
            mission::sil::BUILD_HINT
        )
    } else {
        "qemu-system-arm is not installed".to_string()
    };
    assert!(std::env::var_os("CI").is_none(), "CI is set but {why}");
    eprintln!("skipped: {why}");
    false
}

fn bits(f: &Flight) -> Vec<u64> {
    f.samples
        .iter()
        .flat_map(|s| {
            let mut v: Vec<u64> = s.pwm.iter().map(|p| u64::from(*p)).collect();
            v.push(u64::from(s.saturated));
            v.push(s.t.to_bits());
            v.extend(s.x.position.to_array().map(f64::to_bits));
            v.extend(s.x.velocity.to_array().map(f64::to_bits));
            let q = s.x.attitude;
            v.extend([q.w, q.x, q.y, q.z].map(f64::to_bits));
            v.extend(s.p_est.to_array().map(f64::to_bits));
            v.extend(s.v_est.to_array().map(f64::to_bits));
            let q = s.q_est;
            v.extend([q.w, q.x, q.y, q.z].map(f64::to_bits));
            v.push(s.thrust.to_bits());
            v.extend(s.torque.to_array().map(f64::to_bits));
            v
        })
        .collect()
}

/// Flies `scenario` for 4 s on the ABI and on the SIL image; panics at the first
/// differing word.
fn sil_equals_abi(scenario: Scenario, opts: &SilOptions) {
    let m = scenario::build(&scenario, 1.0, Some(4.0)).unwrap();
    let cfg = config();
    let abi = flight::fly_on(&m, &cfg, FlightCodeKind::Abi).unwrap();
    let start = Instant::now();
    let mut code = None;
    let sil = flight::fly_with(&m, &cfg, |x0| {
        Ok(code.insert(SilFlightCode::new(&cfg, x0, opts)?))
    })
    .unwrap();
    let wall = start.elapsed();
    let report = code.as_mut().unwrap().finish().unwrap();
    drop(code);
    let stack = report.stack;
    println!(
        "SIL {scenario:?}, MEKF on flow + ToF, {} controller ticks over {:.1} s simulated: \
         {:.2} s wall, stack high-water {stack} B, bit-identical to the ABI flight",
        sil.samples.len(),
        m.duration,
        wall.as_secs_f64()
    );
    for (k, v) in report.rows() {
        println!("  {k}: {v}");
    }
    assert!(stack > 0, "the image measured no stack use");
    if opts.count {
        plausible_counts(&report, m.duration);
    }
    assert_eq!(sil.summary.crash, None);
    assert_eq!(sil.samples.len(), abi.samples.len());
    assert!(sil.samples.len() >= 1900, "{} samples", sil.samples.len());
    let (a, b) = (bits(&abi), bits(&sil));
    if let Some(i) = a.iter().zip(&b).position(|(x, y)| x != y) {
        let per = a.len() / abi.samples.len();
        panic!(
            "SIL {scenario:?} differs from the ABI flight first at controller sample {} \
             (t = {} s), word {}",
            i / per,
            abi.samples[i / per].t,
            i % per
        );
    }
    assert_eq!(a, b);
    assert_eq!(sil.summary.controller_faults, abi.summary.controller_faults);
    assert_eq!(
        sil.summary.estimator_rejections,
        abi.summary.estimator_rejections
    );
}

/// The mean and the heaviest tick of the on-target benchmark (`firmware/rfr/tick_1khz`,
/// recorded figure-8 inputs), from the committed BENCHMARKS.md.
fn bench_tick() -> (f64, f64) {
    let md =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../BENCHMARKS.md")).unwrap();
    let row = md
        .lines()
        .find(|l| l.contains("(`firmware/rfr/tick_1khz`)"))
        .expect("no tick_1khz row in BENCHMARKS.md");
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    // | name | calls | mean | min–max | ...
    let num = |s: &str| s.replace(',', "").parse::<f64>().unwrap();
    let max = cells[4].split('–').nth(1).unwrap();
    (num(cells[3]), num(max))
}

/// The instructions counted while flying: one per tick and per mixer call, and of the
/// same size as the benchmark's tick on recorded inputs.
fn plausible_counts(report: &mission::sil::SilReport, duration: f64) {
    let tick = report.tick.as_ref().expect("no tick counts");
    let mixer = report.mixer.as_ref().expect("no mixer counts");
    let ticks = (duration * 1000.0).round() as usize;
    assert!(
        tick.calls.len() + 2 >= ticks && tick.calls.len() <= ticks + 2,
        "{} counted ticks in {duration} s",
        tick.calls.len()
    );
    assert_eq!(mixer.calls.len(), tick.calls.len() / 2, "mixer at 500 Hz");
    let (mean, heaviest) = bench_tick();
    let band = mission::tolerances::SIL_VS_BENCH_TICK;
    let within = |x: f64, r: f64| x >= r / band && x <= r * band;
    let (at, max) = tick.heaviest();
    assert!(
        within(tick.mean(), mean),
        "mean tick {} vs the benchmark's {mean}",
        tick.mean()
    );
    assert!(
        within(max as f64, heaviest),
        "heaviest tick {max} (tick {at}) vs the benchmark's {heaviest}"
    );
    assert!(tick.lightest() > 0 && tick.quantile(0.99) <= max);
    assert!(mixer.lightest() > 0);
}

#[test]
#[ignore = "needs QEMU and the SIL image; run by scripts/test.sh qemu"]
fn sil_flight_equals_the_abi_flight_bit_for_bit() {
    let opts = SilOptions::from_env();
    if !ready(&opts) {
        return;
    }
    sil_equals_abi(Scenario::Figure8, &opts);
    sil_equals_abi(Scenario::Gates, &opts);
}

#[test]
#[ignore = "needs QEMU and the SIL image; run by scripts/test.sh qemu"]
fn the_real_image_failing_mid_flight_ends_it_with_one_line_naming_the_tick() {
    let base = SilOptions::from_env();
    if !ready(&base) {
        return;
    }
    let m = scenario::build(&Scenario::Hover, 1.0, Some(0.2)).unwrap();
    let cfg = config();
    let at = 57;
    for (fault, expect) in [
        (SilFault::Panic, "stopped at a tick (tick 57)"),
        (
            SilFault::Hang,
            "did not answer a tick (tick 57) within 3.0 s",
        ),
        (
            SilFault::Malformed,
            "malformed response to a tick (tick 57)",
        ),
    ] {
        let opts = SilOptions {
            fault: Some((at, fault)),
            tick_timeout: Duration::from_secs(3),
            ..base.clone()
        };
        let e = flight::fly_with(&m, &cfg, |x0| SilFlightCode::new(&cfg, x0, &opts))
            .map(|_| ())
            .expect_err("a failing guest flew");
        let e = format!("{e:#}");
        println!("{fault:?} at tick {at}: {e}");
        assert!(e.contains(expect), "{e}");
        assert_eq!(e.lines().count(), 1, "{e}");
        if fault == SilFault::Panic {
            assert!(e.contains("fault request at tick 57"), "{e}");
        }
    }
}

/// A stand-in for `qemu-system-arm` running `body` (a shell script) in the link's
/// directory; it answers `--version` like the real one.
fn fake_qemu(dir: &Path, name: &str, body: &str) -> std::path::PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let p = dir.join(name);
    let script = format!("#!/bin/sh\n[ \"$1\" = --version ] && {{ echo fake; exit 0; }}\n{body}\n");
    std::fs::write(&p, script).unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    p
}

#[test]
fn bad_guests_end_the_flight_with_an_error_naming_the_tick() {
    let dir = std::env::temp_dir().join(format!("rfr-sil-fakes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Any file does as the image: the stand-ins do not read it.
    let image = dir.join("image.elf");
    std::fs::write(&image, b"not an ELF").unwrap();
    let m = scenario::build(&Scenario::Hover, 1.0, Some(0.1)).unwrap();
    let cfg = config();
    let fly = |qemu: std::path::PathBuf, tick_timeout: f64| {
        let opts = SilOptions {
            image: image.clone(),
            tick_timeout: Duration::from_secs_f64(tick_timeout),
            run_timeout: Duration::from_secs(60),
            qemu,
            count: false,
            fault: None,
        };
        let start = Instant::now();
        let e = flight::fly_with(&m, &cfg, |x0| SilFlightCode::new(&cfg, x0, &opts))
            .map(|_| ())
            .expect_err("a bad guest flew");
        (format!("{e:#}"), start.elapsed())
    };

    let (e, _) = fly(
        fake_qemu(
            &dir,
            "panics",
            "echo \"panicked at 'boom', src/bin/sil.rs\"; exit 1",
        ),
        10.0,
    );
    println!("panic: {e}");
    assert!(
        e.contains("stopped at init (tick 0)") && e.contains("boom"),
        "{e}"
    );
    assert_eq!(e.lines().count(), 1);

    let (e, wall) = fly(fake_qemu(&dir, "hangs", "sleep 30"), 0.5);
    println!("hang: {e}");
    assert!(
        e.contains("did not answer init (tick 0) within 0.5 s"),
        "{e}"
    );
    assert!(wall < Duration::from_secs(10), "{wall:?}");

    let (e, _) = fly(
        fake_qemu(
            &dir,
            "garbage",
            &format!(
                "head -c {} /dev/zero | tr '\\0' 'x' > sil-resp; sleep 30",
                firmware::sil::RESP_WORDS * 4
            ),
        ),
        10.0,
    );
    println!("malformed: {e}");
    assert!(e.contains("malformed response to init (tick 0)"), "{e}");

    let (e, _) = fly(dir.join("no-such-qemu"), 10.0);
    println!("missing: {e}");
    assert!(
        e.contains("not found") && e.contains("apt-get install qemu-system-arm"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
