//! Writes the seed corpus of every fuzz target into `fuzz/corpus/<target>/` — small,
//! synthetic inputs made by rfr's own writers (never the shared flight logs):
//!
//!     cd fuzz && cargo run -p rfr-fuzz-harness --example seeds
//!
//! Deterministic: re-running rewrites the same files.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use firmware::abi::*;
use flightlog::writer::LogWriter;
use flightlog::VarType;
use planning::Piece;
use std::fs;
use std::path::{Path, PathBuf};

fn dir(target: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../corpus")
        .join(target);
    fs::create_dir_all(&d).unwrap();
    d
}

fn put(target: &str, name: &str, bytes: &[u8]) {
    fs::write(dir(target).join(name), bytes).unwrap();
}

fn logs() {
    for version in [1u16, 2] {
        let mut w = LogWriter::new(
            version,
            vec![
                LogWriter::def(
                    0,
                    "fixedFrequency",
                    &[("acc.x", VarType::F32), ("gyro.z", VarType::F16)],
                ),
                LogWriter::def(
                    1,
                    "estPosition",
                    &[
                        ("x", VarType::I16),
                        ("n", VarType::U8),
                        ("t", VarType::U32),
                        ("s", VarType::I8),
                        ("u", VarType::U16),
                        ("i", VarType::I32),
                    ],
                ),
            ],
        );
        for k in 0..6u64 {
            let v = k as f64;
            w.record(0, 1000 * k, &[0.1 * v, -0.5 * v]).unwrap();
            w.record(
                1,
                1000 * k + 500,
                &[-3.0 * v, v, 7.0 * v, -v, 2.0 * v, -9.0 * v],
            )
            .unwrap();
        }
        let full = w.finish();
        put("flightlog_parse", &format!("v{version}_full.bin"), &full);
        // Cut inside the records, inside the header, and a flipped CRC.
        put(
            "flightlog_parse",
            &format!("v{version}_cut_records.bin"),
            &full[..full.len() - 9],
        );
        put(
            "flightlog_parse",
            &format!("v{version}_cut_header.bin"),
            &full[..12],
        );
        let mut bad = full.clone();
        let n = bad.len();
        bad[n - 1] ^= 0xff;
        put("flightlog_parse", &format!("v{version}_bad_crc.bin"), &bad);
        put(
            "flightlog_parse",
            &format!("v{version}_header_only.bin"),
            &w.header(),
        );
    }
}

fn csvs() {
    let mut p = [[0.0f64; 8]; 4];
    p[0] = [0.0, 0.1, -0.2, 0.03, 0.0, 0.0, 0.0, 1e-4];
    p[1] = [1.0, 0.0, 0.5, 0.0, -0.25, 0.0, 0.0, 0.0];
    p[2] = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    p[3] = [0.0, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let a = Piece::new(p, 1.5);
    let b = Piece::new([[0.5; 8]; 4], 0.25);
    let t = planning::Trajectory::<f64, 8>::from_pieces(&[a, b]).unwrap();
    let text = planning::csv::to_csv_string(&t);
    put("trajectory_csv", "two_pieces.csv", text.as_bytes());
    put(
        "trajectory_csv",
        "header_only.csv",
        (planning::csv::csv_header() + "\n").as_bytes(),
    );
    put(
        "trajectory_csv",
        "nan_field.csv",
        text.replacen("1.500000", "nan", 1).as_bytes(),
    );
    put(
        "trajectory_csv",
        "zero_duration.csv",
        text.replacen("1.500000", "0", 1).as_bytes(),
    );
    put(
        "trajectory_csv",
        "crlf.csv",
        text.replace('\n', "\r\n").as_bytes(),
    );
}

fn params() {
    let p = sim::params::QuadrotorParams::crazyflie21_stock();
    let s = p.to_toml_string().unwrap();
    put("params_toml", "stock.toml", s.as_bytes());
    let l = sim::params::QuadrotorParams::crazyflie21_logging()
        .to_toml_string()
        .unwrap();
    put("params_toml", "logging.toml", l.as_bytes());
    put(
        "params_toml",
        "negative_mass.toml",
        s.replacen("mass = ", "mass = -", 1).as_bytes(),
    );
}

fn plans() {
    put(
        "plan_toml",
        "gate.toml",
        b"[[waypoint]]\nposition = [0.0, 0.0, 1.0]\n\
          [[waypoint]]\nposition = [0.0, 0.5, 1.0]\nacceleration = [8.66025404, 0.0, -4.81]\nduration = 1.0\n\
          [[waypoint]]\nduration = 1.0\n\
          [[waypoint]]\nposition = [0.0, 1.0, 1.0]\nduration = 1.0\n",
    );
    put(
        "plan_toml",
        "total_time.toml",
        b"total_time = 3.0\ncontinuity = 4\n[[waypoint]]\nposition = [0.0, 0.0, 1.0]\n\
          [[waypoint]]\nposition = [1.0, 0.0, 1.0]\nvelocity = [0.5, 0.0, 0.0]\n\
          [[waypoint]]\nposition = [1.0, 1.0, 1.5]\n",
    );
    put(
        "plan_toml",
        "coincident.toml",
        b"total_time = 1.0\n[[waypoint]]\nposition = [0.0, 0.0, 1.0]\n[[waypoint]]\nposition = [0.0, 0.0, 1.0]\n",
    );
}

fn bytes_of<T: Copy>(v: &T) -> Vec<u8> {
    // SAFETY: reading the bytes of a plain-old-data value (ABI structs of f32/u32/u8);
    // padding bytes are copied as whatever they hold, which the harness accepts.
    let s = unsafe {
        std::slice::from_raw_parts((v as *const T).cast::<u8>(), std::mem::size_of::<T>())
    };
    s.to_vec()
}

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn firmware_programs() {
    // Hover: IMU bursts, ToF, flow, position, estimator+controller ticks.
    let mut sp = RfrSetpoint::default();
    sp.mode.x = MODE_ABS;
    sp.mode.y = MODE_ABS;
    sp.mode.z = MODE_ABS;
    sp.mode.yaw = MODE_ABS;
    sp.position.z = 0.5;
    let se = RfrSensorData::default();
    let mut prog = Vec::new();
    for k in 0..20 {
        prog.push(6u8);
        prog.push(4);
        prog.extend(f32s(&[0.5, 0.0025]));
        prog.push(3);
        prog.extend(f32s(&[1.0, -1.0, 2.0, 0.01]));
        prog.push(5);
        prog.extend(f32s(&[0.0, 0.0, 0.5, 0.01]));
        if k % 3 == 0 {
            let mut m = RfrMeasurement::zeroed(MEAS_TOF);
            m.data.tof = RfrTof {
                timestamp: k,
                distance: 0.5,
                std_dev: 0.0025,
            };
            prog.push(0);
            prog.extend(bytes_of(&m));
        }
        prog.push(7);
        prog.extend(bytes_of(&sp));
        prog.extend(bytes_of(&se));
    }
    put("firmware_measurements", "hover.bin", &prog);
    // NaN, inf, subnormal, huge in every push.
    let mut bad = Vec::new();
    for v in [f32::NAN, f32::INFINITY, -f32::INFINITY, 1e-40, 3e38, 0.0] {
        bad.push(1);
        bad.extend(f32s(&[v, v, v]));
        bad.push(2);
        bad.extend(f32s(&[v, v, v]));
        bad.push(3);
        bad.extend(f32s(&[v, v, v, v]));
        bad.push(4);
        bad.extend(f32s(&[v, v]));
        bad.push(5);
        bad.extend(f32s(&[v, v, v, v]));
        bad.push(6);
        let mut s = sp;
        s.position.x = v;
        bad.push(7);
        bad.extend(bytes_of(&s));
        bad.extend(bytes_of(&se));
    }
    put("firmware_measurements", "bad_values.bin", &bad);
    // Unknown and all measurement types with all-0xff payloads.
    let mut kinds = Vec::new();
    for kind in 0u8..16 {
        kinds.push(0);
        let mut b = vec![0xffu8; 48];
        b[0] = kind;
        kinds.extend(b);
    }
    kinds.push(6);
    put("firmware_measurements", "all_kinds.bin", &kinds);
}

fn main() {
    logs();
    csvs();
    params();
    plans();
    firmware_programs();
    println!("seed corpora written under {}", dir("").display());
}
