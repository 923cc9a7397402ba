//! Path-based wrappers of the library replay (`mission::replay`)
//! and the golden-CSV check of the real-data tests.

use estimators::MekfConfig;
use flightlog::Log;
use mission::replay::{flow_tof_config, replay_flow_tof, replay_mocap};
pub use mission::replay::{FlowMapping, Row};
use std::path::Path;

/// RMS differences of position (m), world velocity (m/s) and attitude (deg).
pub fn rms(rows: &[Row]) -> (f64, f64, f64) {
    let r = mission::replay::rms(rows).expect("replay produced no rows");
    (r.position_m, r.velocity_m_s, r.attitude_deg)
}

fn load(path: &Path) -> Log {
    Log::from_file(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// `crazyflie/mekf/fr00`: flow + ToF replay against the on-board estimate.
pub fn replay_fr00(path: &Path, mapping: FlowMapping) -> Vec<Row> {
    let r = replay_flow_tof(&load(path), &flow_tof_config(), mapping)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(r.skipped, 0, "{}: samples refused", path.display());
    r.vs_onboard
}

/// `crazyflie/flights/*`: (vs motion capture, vs on-board estimate).
pub fn replay_flight(path: &Path) -> (Vec<Row>, Vec<Row>) {
    let r = replay_mocap(&load(path), &MekfConfig::default())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (r.vs_mocap, r.vs_onboard)
}

/// Golden CSV: every `step`-th row, 9 significant digits. With `RFR_BLESS=1` the file is
/// rewritten; otherwise it must exist and match within `rel`.
pub fn golden(name: &str, rows: &[Row], step: usize, rel: f64) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("golden")
        .join(name);
    let mut text = String::from("t,px,py,pz,vx,vy,vz,qw,qx,qy,qz\n");
    for r in rows.iter().step_by(step) {
        let vals = [
            r.t, r.p[0], r.p[1], r.p[2], r.v[0], r.v[1], r.v[2], r.q.w, r.q.x, r.q.y, r.q.z,
        ];
        let line: Vec<String> = vals.iter().map(|v| format!("{v:.8e}")).collect();
        text.push_str(&line.join(","));
        text.push('\n');
    }
    if std::env::var("RFR_BLESS").is_ok_and(|v| v == "1") {
        std::fs::write(&path, &text).unwrap();
        eprintln!("blessed {}", path.display());
        return;
    }
    let old = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (run with RFR_BLESS=1 to create it)",
            path.display()
        )
    });
    let parse = |s: &str| -> Vec<Vec<f64>> {
        s.lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
            .collect()
    };
    let (a, b) = (parse(&old), parse(&text));
    assert_eq!(a.len(), b.len(), "{name}: row count changed");
    for (k, (ra, rb)) in a.iter().zip(&b).enumerate() {
        for (j, (x, y)) in ra.iter().zip(rb).enumerate() {
            assert!(
                (x - y).abs() <= rel * (1.0 + x.abs()),
                "{name}: row {k} column {j}: golden {x} vs now {y} (RFR_BLESS=1 rewrites after review)"
            );
        }
    }
}
