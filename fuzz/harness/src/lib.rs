//! Inputs and oracles of rfr's fuzz targets (`fuzz/fuzz_targets/*.rs` call these).
//!
//! Each function takes arbitrary bytes and panics only when rfr breaks a promise: a
//! reader that panics on bad input, an accepted file that violates the reader's own
//! documented invariants, or flight code that writes a non-finite value to its outputs.
//! The same functions replay the committed corpus on stable (`tests/replay.rs`), so CI
//! checks every saved input without nightly or cargo-fuzz.
//!
//! Cannot: find slow inputs (no time limit here; libFuzzer's `-timeout` does that) or
//! memory blow-ups below libFuzzer's `-rss_limit_mb`.
#![deny(missing_docs)]

use firmware::abi::{RfrControl, RfrMeasurement, RfrSensorData, RfrSetpoint, RfrState};
use firmware::{app, ffi};
use std::mem::size_of;

/// uSD log reader: `Log::parse` (CRC checked) and `parse_with` (CRC not checked) must
/// return `Ok` or a typed error. An accepted log is self-consistent: every column of an
/// event has one value per timestamp, and the CRC-checked parse agrees with the
/// unchecked one.
pub fn flightlog_parse(data: &[u8]) {
    let checked = flightlog::Log::parse(data);
    let unchecked = flightlog::Log::parse_with(data, flightlog::ParseOptions { verify_crc: false });
    if let Ok(log) = &unchecked {
        for ev in &log.events {
            for (i, _) in ev.def.vars.iter().enumerate() {
                assert_eq!(
                    ev.columns[i].len(),
                    ev.timestamps.len(),
                    "column length differs from the record count"
                );
            }
            // Exercised for panics (time conversion of arbitrary u64 stamps).
            let _ = ev.times_s(0);
        }
    }
    if let Ok(a) = &checked {
        let b = unchecked
            .as_ref()
            .expect("CRC-checked parse accepted, unchecked refused");
        assert_eq!(a.events.len(), b.events.len());
    }
    // The partial reader: an intact file is the strict parse without damage; a damaged
    // one keeps self-consistent events and a damage offset inside the file.
    match (flightlog::Log::parse_partial(data), &checked) {
        (Ok(p), Ok(strict)) => {
            assert!(p.damage.is_none(), "intact file reported damaged");
            assert_eq!(&p.log, strict);
        }
        (Ok(p), Err(_)) => {
            let d = p.damage.as_ref().expect("refused file read without damage");
            assert!(d.offset <= data.len());
            for ev in &p.log.events {
                for c in &ev.columns {
                    assert_eq!(c.len(), ev.timestamps.len());
                }
            }
        }
        (Err(_), Ok(_)) => panic!("partial reader refused an intact file"),
        (Err(_), Err(_)) => {}
    }
}

/// Trajectory CSV reader (`planning::csv::from_csv_str`, the Crazyswarm/cflib format):
/// `Ok` or a typed error. An accepted trajectory has finite coefficients and positive
/// durations (the reader's documented checks), and evaluating it — inside, at and beyond
/// its ends, and at NaN — never panics.
pub fn trajectory_csv(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(traj) = planning::csv::from_csv_str::<f64, 64>(text) else {
        return;
    };
    for (i, p) in traj.pieces().iter().enumerate() {
        assert!(
            p.validate(i).is_ok(),
            "the reader accepted piece {i} that fails Piece::validate"
        );
    }
    let d = traj.duration();
    assert!(
        d > 0.0 || traj.is_empty(),
        "non-empty trajectory of duration {d}"
    );
    for t in [-1.0, 0.0, 0.5 * d, d, d + 1.0, f64::NAN, f64::INFINITY] {
        let _ = traj.eval(t);
    }
    // f32 as the firmware would hold it: the same text must parse or fail typed.
    let _ = planning::csv::from_csv_str::<f32, 64>(text);
}

/// Simulator parameter TOML (`sim::params::QuadrotorParams::from_toml_str`): `Ok` or a
/// typed error; an accepted set passes `validate` and round-trips through
/// `to_toml_string` to the same values.
pub fn params_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(p) = sim::params::QuadrotorParams::from_toml_str(text) else {
        return;
    };
    assert!(p.validate().is_ok(), "accepted parameters fail validate()");
    let s = p
        .to_toml_string()
        .expect("accepted parameters must serialise");
    let q = sim::params::QuadrotorParams::from_toml_str(&s)
        .expect("serialised parameters must parse again");
    assert_eq!(p, q, "TOML round trip changed the parameters");
}

/// `rfr plan` TOML (feature `cli`) (`rfr::plan::PlanFile` + `rfr::plan::plan`): a bad file is an error,
/// never a panic; an accepted plan is a trajectory whose samples are finite.
#[cfg(feature = "cli")]
pub fn plan_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(f) = toml::from_str::<rfr::plan::PlanFile>(text) else {
        return;
    };
    let Ok(traj) = rfr::plan::plan(&f) else {
        return;
    };
    let d = traj.duration();
    assert!(d.is_finite() && d > 0.0, "planned duration {d}");
    for k in 0..=8 {
        let s = traj.eval(d * f64::from(k) / 8.0);
        assert!(s.pos.is_finite(), "planned position not finite at {k}/8");
    }
}

/// Reads a `T` (plain old data: integers and floats only) from the front of `data`,
/// zero-padded when short; returns the rest.
fn take<T: Copy>(data: &[u8]) -> (T, &[u8]) {
    let n = size_of::<T>();
    let mut buf = [0u8; 256];
    let k = n.min(data.len());
    buf[..k].copy_from_slice(&data[..k]);
    assert!(n <= buf.len());
    // SAFETY: `buf` holds at least size_of::<T>() initialised bytes; the firmware's ABI
    // structs (the only `T`s used here) consist of u8/u32/u64/f32 fields, for which every
    // bit pattern is valid; read_unaligned has no alignment requirement.
    let v = unsafe { core::ptr::read_unaligned(buf.as_ptr().cast::<T>()) };
    (v, &data[k..])
}

/// The firmware's measurement path through its C ABI: the bytes are a program of
/// operations (first byte of each: opcode) — push a raw 48-byte `measurement_t` (any
/// type byte, any payload bits), push gyro/acc/flow/ToF/position from raw f32 bits, run
/// `rfr_estimator_step`, run `rfr_controller_step` with raw setpoint/sensor bytes and
/// the estimator's state. Oracle: every `state_t` and `control_t` written is finite,
/// and the motor forces in the `rfr` log are finite and within [0, THRUST_MAX].
pub fn firmware_measurements(data: &[u8]) {
    app::reset_all();
    ffi::rfr_estimator_init();
    ffi::rfr_controller_init();
    let mut state = RfrState::default();
    let mut control = RfrControl::default();
    let mut tick: u32 = 0;
    let mut rest = data;
    let mut ops = 0;
    while let Some((&op, tail)) = rest.split_first() {
        rest = tail;
        ops += 1;
        if ops > 2000 {
            break;
        }
        match op % 8 {
            0 => {
                let (m, r): (RfrMeasurement, _) = take(rest);
                rest = r;
                // SAFETY: a valid, aligned local.
                unsafe { ffi::rfr_estimator_push_measurement(&m) };
            }
            1 => {
                let (v, r): ([f32; 3], _) = take(rest);
                rest = r;
                ffi::rfr_estimator_push_gyro(v[0], v[1], v[2]);
            }
            2 => {
                let (v, r): ([f32; 3], _) = take(rest);
                rest = r;
                ffi::rfr_estimator_push_acc(v[0], v[1], v[2]);
            }
            3 => {
                let (v, r): ([f32; 4], _) = take(rest);
                rest = r;
                ffi::rfr_estimator_push_flow(v[0], v[1], v[2], v[3]);
            }
            4 => {
                let (v, r): ([f32; 2], _) = take(rest);
                rest = r;
                ffi::rfr_estimator_push_tof(v[0], v[1]);
            }
            5 => {
                let (v, r): ([f32; 4], _) = take(rest);
                rest = r;
                ffi::rfr_estimator_push_position(v[0], v[1], v[2], v[3]);
            }
            6 => {
                // A burst of level, still IMU samples (lets the prediction run).
                for _ in 0..10 {
                    ffi::rfr_estimator_push_gyro(0.0, 0.0, 0.0);
                    ffi::rfr_estimator_push_acc(0.0, 0.0, 1.0);
                }
                // SAFETY: a valid, aligned local.
                unsafe { ffi::rfr_estimator_step(&mut state, tick) };
                check_state(&state);
            }
            _ => {
                let (sp, r): (RfrSetpoint, _) = take(rest);
                let (se, r): (RfrSensorData, _) = take(r);
                rest = r;
                // SAFETY: valid, aligned locals.
                unsafe {
                    ffi::rfr_estimator_step(&mut state, tick);
                    check_state(&state);
                    ffi::rfr_controller_step(&mut control, &sp, &se, &state, tick);
                }
                check_control(&control);
                tick = tick.wrapping_add(1);
            }
        }
    }
}

fn check_state(s: &RfrState) {
    let q = &s.attitude_quaternion;
    let v = [
        s.attitude.roll,
        s.attitude.pitch,
        s.attitude.yaw,
        q.x,
        q.y,
        q.z,
        q.w,
        s.position.x,
        s.position.y,
        s.position.z,
        s.velocity.x,
        s.velocity.y,
        s.velocity.z,
        s.acc.x,
        s.acc.y,
        s.acc.z,
    ];
    assert!(v.iter().all(|x| x.is_finite()), "non-finite state_t {s:?}");
}

fn check_control(c: &RfrControl) {
    assert!(
        c.thrust_si.is_finite() && c.torque.iter().all(|t| t.is_finite()),
        "non-finite control_t {c:?}"
    );
    let l = app::log();
    let thrust_max = control::power::THRUST_MAX as f32;
    for m in [l.m1, l.m2, l.m3, l.m4] {
        assert!(
            m.is_finite() && (0.0..=thrust_max * 1.0001).contains(&m),
            "motor force {m} N outside [0, {thrust_max}]"
        );
    }
}
