//! The library replay (`mission::replay`) on small synthetic logs: detection, a clean
//! hover replay, typed errors for logs that lack what the replay needs, refused samples
//! counted instead of panicking.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use estimators::MekfConfig;
use flightlog::writer::LogWriter;
use flightlog::{Log, LogError, VarType};
use mission::replay::{
    detect, replay_flow_tof, replay_mocap, rms, FlowMapping, ReplayError, ReplayKind,
};

const ONBOARD: [&str; 10] = [
    "stateEstimate.x",
    "stateEstimate.y",
    "stateEstimate.z",
    "stateEstimate.vx",
    "stateEstimate.vy",
    "stateEstimate.vz",
    "stateEstimate.qx",
    "stateEstimate.qy",
    "stateEstimate.qz",
    "stateEstimate.qw",
];
const IMU: [&str; 6] = ["gyro.x", "gyro.y", "gyro.z", "acc.x", "acc.y", "acc.z"];
const POSE: [&str; 7] = [
    "locSrv.x",
    "locSrv.y",
    "locSrv.z",
    "locSrv.qx",
    "locSrv.qy",
    "locSrv.qz",
    "locSrv.qw",
];

/// A 2 s hover at (0.1, −0.2, 1) m: 500 Hz fixed-frequency rows (IMU in deg/s and g, the
/// on-board estimate), 100 Hz poses unless `with_pose` is false. `glitch` puts a
/// repeated timestamp and a NaN gyro sample into the IMU rows.
fn hover_log(with_pose: bool, glitch: bool) -> Log {
    let vars = |names: &[&str]| -> Vec<(String, VarType)> {
        names
            .iter()
            .map(|n| ((*n).to_string(), VarType::F32))
            .collect()
    };
    let ff: Vec<(String, VarType)> = vars(&ONBOARD).into_iter().chain(vars(&IMU)).collect();
    let ff_ref: Vec<(&str, VarType)> = ff.iter().map(|(n, t)| (n.as_str(), *t)).collect();
    let pose = vars(&POSE);
    let pose_ref: Vec<(&str, VarType)> = pose.iter().map(|(n, t)| (n.as_str(), *t)).collect();
    let mut defs = vec![LogWriter::def(LogWriter::FIXED, "fixedFrequency", &ff_ref)];
    if with_pose {
        defs.push(LogWriter::def(1, "estPose", &pose_ref));
    }
    let mut w = LogWriter::new(2, defs);
    let (x, y, z) = (0.1, -0.2, 1.0);
    for k in 0..1000u64 {
        let t = if glitch && k == 500 {
            2000 * 499
        } else {
            2000 * k
        };
        let gx = if glitch && k == 700 { f64::NAN } else { 0.0 };
        let row = [
            x, y, z, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, gx, 0.0, 0.0, 0.0, 0.0, 1.0,
        ];
        w.record(LogWriter::FIXED, t, &row).unwrap();
        if with_pose && k % 5 == 0 {
            w.record(1, t + 1, &[x, y, z, 0.0, 0.0, 0.0, 1.0]).unwrap();
        }
    }
    Log::parse(&w.finish()).unwrap()
}

#[test]
fn mocap_hover_replay_stays_on_the_spot() {
    let log = hover_log(true, false);
    assert_eq!(detect(&log), Some(ReplayKind::Mocap));
    let r = replay_mocap(&log, &MekfConfig::default()).unwrap();
    // Rows from the first pose (t = 1 µs) on: all but the first.
    assert_eq!(r.vs_onboard.len(), 999);
    assert_eq!(r.vs_mocap.len(), 199);
    assert_eq!(r.skipped, 0);
    let e = rms(&r.vs_mocap).unwrap();
    // 1 g measured at rest with g = 9.81 m/s² on both sides: any drift is a bug in
    // the replay's unit conversion or sample order.
    assert!(e.position_m < 1e-3, "{e:?}");
    assert!(e.attitude_deg < 0.01, "{e:?}");
    assert!(r.stats.fused >= 3 * 199, "{:?}", r.stats);
}

#[test]
fn refused_samples_are_counted_not_fatal() {
    let r = replay_mocap(&hover_log(true, true), &MekfConfig::default()).unwrap();
    // One zero time step, one NaN gyro sample.
    assert_eq!(r.skipped, 2);
    assert_eq!(r.stats.rejected_non_finite, 1);
    assert!(rms(&r.vs_mocap).unwrap().position_m < 1e-3);
}

#[test]
fn logs_without_the_needed_events_are_typed_errors() {
    let log = hover_log(false, false);
    assert_eq!(detect(&log), None);
    let e = replay_mocap(&log, &MekfConfig::default()).unwrap_err();
    assert!(
        matches!(e, ReplayError::Log(LogError::MissingEvent { ref name, .. }) if name == "estPose"),
        "{e:?}"
    );
    let e = replay_flow_tof(&log, &MekfConfig::default(), FlowMapping::Correct).unwrap_err();
    assert!(
        matches!(e, ReplayError::Log(LogError::MissingEvent { .. })),
        "{e}"
    );
    assert!(rms(&[]).is_none());
}
