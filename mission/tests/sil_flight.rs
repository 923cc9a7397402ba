//! Software-in-the-loop ([`mission::sil::SilFlightCode`]): the firmware ABI flown on the
//! STM32F405 image under QEMU gives, bit for bit, the motor commands, estimates and
//! trajectory of the same ABI flown on the host ([`FlightCodeKind::Abi`]); and a guest
//! that exits, hangs or sends a malformed frame ends the flight with an error naming the
//! tick (a stand-in emulator script plays the bad guest).
//!
//! Needs `qemu-system-arm` and the image (`scripts/test.sh qemu` builds it and runs these
//! tests with `--ignored`). Without QEMU the tests say so and pass, unless `CI` is set.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mission::flight::{self, EstimatorKind, Faults, Flight, FlightCodeKind, FlightConfig};
use mission::scenario::{self, Scenario};
use mission::sil::{SilFlightCode, SilOptions};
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
    let stack = code.as_ref().unwrap().stack_high_water();
    drop(code);
    println!(
        "SIL {scenario:?}, MEKF on flow + ToF, {} controller ticks over {:.1} s simulated: \
         {:.2} s wall, stack high-water {stack} B, bit-identical to the ABI flight",
        sil.samples.len(),
        m.duration,
        wall.as_secs_f64()
    );
    assert!(stack > 0, "the image measured no stack use");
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
