//! Replays of the shared real Crazyflie logs (`RFR_DATA`): the MEKF against the on-board
//! estimate and motion capture; golden CSVs of the replays.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::replay::*;
use common::*;
use mission::tolerances as tol;

#[test]
fn fr00_flow_tof_replay_matches_onboard_estimate() {
    let Some(dir) = data_dir("fr00 replay") else {
        return;
    };
    let path = dir.join("crazyflie/mekf/fr00");
    assert!(
        path.exists(),
        "RFR_DATA is set but {} is missing",
        path.display()
    );
    let rows = replay_fr00(&path, FlowMapping::Correct);
    let (p, v, a) = rms(&rows);
    println!("fr00 vs on-board: {} rows, RMS position {p:.4} m, velocity {v:.4} m/s, attitude {a:.3} deg", rows.len());
    for m in [FlowMapping::AxesNotSwapped, FlowMapping::SignFlipped] {
        let (pm, vm, am) = rms(&replay_fr00(&path, m));
        println!(
            "fr00 with {m:?}: RMS position {pm:.4} m, velocity {vm:.4} m/s, attitude {am:.3} deg"
        );
        assert!(
            pm > tol::FR00_POSITION_M || vm > tol::FR00_VELOCITY_M_S,
            "{m:?} was not detected: {pm} m, {vm} m/s"
        );
    }
    assert!(p < tol::FR00_POSITION_M, "position RMS {p}");
    assert!(v < tol::FR00_VELOCITY_M_S, "velocity RMS {v}");
    assert!(a < tol::FR00_ATTITUDE_DEG, "attitude RMS {a}");
    golden("fr00.csv", &rows, 10, tol::GOLDEN_RELATIVE);
}

#[test]
fn flights_imu_mocap_replay() {
    let Some(dir) = data_dir("flights replay") else {
        return;
    };
    for name in ["jana00", "jana10", "jana20"] {
        let path = dir.join("crazyflie/flights").join(name);
        assert!(
            path.exists(),
            "RFR_DATA is set but {} is missing",
            path.display()
        );
        let (vs_mocap, vs_onboard) = replay_flight(&path);
        let (pm, _, am) = rms(&vs_mocap);
        let (po, vo, ao) = rms(&vs_onboard);
        println!(
            "{name}: vs mocap ({} poses, before fusing each): position {pm:.4} m, attitude {am:.3} deg; \
             vs on-board ({} rows): position {po:.4} m, velocity {vo:.4} m/s, attitude {ao:.3} deg",
            vs_mocap.len(),
            vs_onboard.len()
        );
        assert!(
            pm < tol::FLIGHT_VS_MOCAP_POSITION_M,
            "{name} position vs mocap {pm}"
        );
        assert!(
            am < tol::FLIGHT_VS_MOCAP_ATTITUDE_DEG,
            "{name} attitude vs mocap {am}"
        );
        assert!(
            po < tol::FLIGHT_VS_ONBOARD_POSITION_M,
            "{name} position vs on-board {po}"
        );
        assert!(
            vo < tol::FLIGHT_VS_ONBOARD_VELOCITY_M_S,
            "{name} velocity vs on-board {vo}"
        );
        assert!(
            ao < tol::FLIGHT_VS_ONBOARD_ATTITUDE_DEG,
            "{name} attitude vs on-board {ao}"
        );
        golden(
            &format!("{name}.csv"),
            &vs_onboard,
            50,
            tol::GOLDEN_RELATIVE,
        );
    }
}

/// Motion capture as labs send it: with the full pose (position + quaternion, the
/// firmware's extpose standard deviations) fused, the MEKF's attitude at each pose
/// (before fusing it) must be within [`tol::POSE_REPLAY_ATTITUDE_DEG`] of motion capture
/// and no worse than the on-board Kalman filter's of the same flight, on every shared
/// flight — including `jana01`, which turns continuously (position-only fusion lets its
/// yaw drift: 13° RMS, printed beside).
///
/// Not asserted, because it does not hold: position at least as good as the on-board
/// filter's. Measured 4–12 mm with the pose against the on-board filter's 1–2 mm (and
/// 2–7 mm with positions only). The on-board attitude itself is 2–8° from the mocap
/// quaternion, so the mocap body frame and the IMU frame are likely not aligned: holding
/// the filter on the mocap attitude then mis-subtracts gravity. The frame offset is
/// not calibrated yet.
#[test]
fn pose_replay_attitude_matches_mocap_on_every_flight() {
    use mission::replay::{replay_mocap_with, rms as rms_of, MocapFusion};
    let Some(dir) = data_dir("pose replay") else {
        return;
    };
    for name in ["jana00", "jana01", "jana10", "jana20", "jana23"] {
        let path = dir.join("crazyflie/flights").join(name);
        assert!(
            path.exists(),
            "RFR_DATA is set but {} is missing",
            path.display()
        );
        let log = flightlog::Log::from_file(&path).expect("log");
        let cfg = estimators::MekfConfig::default();
        let pose = replay_mocap_with(&log, &cfg, MocapFusion::Pose).expect("pose replay");
        let posn = replay_mocap_with(&log, &cfg, MocapFusion::Position).expect("position replay");
        let ours = rms_of(&pose.vs_mocap).expect("rows");
        let onb = rms_of(&pose.onboard_vs_mocap).expect("rows");
        let pos_only = rms_of(&posn.vs_mocap).expect("rows");
        println!(
            "{name}: pose fusion: attitude {:.3} deg, position {:.4} m; on-board: attitude {:.3} deg, \
             position {:.4} m; position-only fusion: attitude {:.3} deg, position {:.4} m ({} poses)",
            ours.attitude_deg,
            ours.position_m,
            onb.attitude_deg,
            onb.position_m,
            pos_only.attitude_deg,
            pos_only.position_m,
            pose.vs_mocap.len()
        );
        assert_eq!(
            pose.stats.rejected_non_finite + pose.stats.rejected_out_of_range,
            0
        );
        assert!(
            ours.attitude_deg <= tol::POSE_REPLAY_ATTITUDE_DEG,
            "{name}: attitude {} deg vs mocap",
            ours.attitude_deg
        );
        assert!(
            ours.attitude_deg <= onb.attitude_deg,
            "{name}: attitude {} deg, on-board {} deg",
            ours.attitude_deg,
            onb.attitude_deg
        );
    }
}
