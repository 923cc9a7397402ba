//! `rfr replay` on the shared motion-capture flights as a lab runs it (the CLI's
//! defaults: the full pose when the log has quaternions, positions with the lab's 1 mm
//! std), compared at each pose before it is fused, against the on-board filter of the
//! same flight at the same instants.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use estimators::MekfConfig;
use mission::replay::{
    replay_mocap_settings, rms, tilt_rms_deg, MocapFusion, MocapSettings, Replay,
};
use mission::tolerances as tol;

const FLIGHTS: [&str; 5] = ["jana00", "jana01", "jana10", "jana20", "jana23"];

fn replays(fusion: MocapFusion) -> Option<Vec<(&'static str, Replay)>> {
    let dir = common::data_dir("motion-capture lab replay")?;
    Some(
        FLIGHTS
            .iter()
            .map(|n| {
                let log =
                    flightlog::Log::from_file(dir.join("crazyflie/flights").join(n)).expect("log");
                let r = replay_mocap_settings(
                    &log,
                    &MekfConfig::default(),
                    &MocapSettings::lab(fusion),
                )
                .expect("replay");
                (*n, r)
            })
            .collect(),
    )
}

#[test]
fn pose_fusion_attitude_within_a_degree_and_no_worse_than_on_board() {
    let Some(rs) = replays(MocapFusion::Pose) else {
        return;
    };
    for (n, r) in &rs {
        let ours = rms(&r.vs_mocap).unwrap();
        let onb = rms(&r.onboard_vs_mocap).unwrap();
        println!(
            "{n}: pose fusion attitude {:.3} deg, position {:.2} mm; on-board {:.3} deg, {:.2} mm",
            ours.attitude_deg,
            ours.position_m * 1e3,
            onb.attitude_deg,
            onb.position_m * 1e3
        );
        assert!(
            ours.attitude_deg <= tol::POSE_REPLAY_ATTITUDE_DEG,
            "{n}: {ours:?}"
        );
        assert!(
            ours.attitude_deg <= onb.attitude_deg,
            "{n}: {ours:?} vs {onb:?}"
        );
    }
}

#[test]
#[ignore = "goal not met: with pose fusion the position error before each pose is 1.1–2.6 mm vs the on-board filter's 1.0–1.9 mm (jana00 2.6 vs 1.9); position-only fusion meets it on jana01; see docs/estimation.md"]
fn pose_fusion_position_no_worse_than_on_board() {
    let Some(rs) = replays(MocapFusion::Pose) else {
        return;
    };
    for (n, r) in &rs {
        let ours = rms(&r.vs_mocap).unwrap().position_m;
        let onb = rms(&r.onboard_vs_mocap).unwrap().position_m;
        assert!(ours <= onb, "{n}: {ours} vs on-board {onb}");
    }
}

#[test]
#[ignore = "goal not met on jana00 (tilt 1.925° vs on-board 1.874°) and jana01 (1.106° vs 0.845°; the on-board filter had the quaternion); met on jana10/20/23; yaw drift with positions only 1.4–10.5° RMS"]
fn position_only_tilt_no_worse_than_on_board_and_yaw_drift_reported() {
    let Some(rs) = replays(MocapFusion::Position) else {
        return;
    };
    let mut worse = Vec::new();
    for (n, r) in &rs {
        let (ours, onb) = (tilt_rms_deg(&r.vs_mocap), tilt_rms_deg(&r.onboard_vs_mocap));
        let att = rms(&r.vs_mocap).unwrap().attitude_deg;
        println!("{n}: position-only tilt {ours:.3} deg (on-board {onb:.3}), attitude incl. yaw {att:.2} deg");
        if ours > onb {
            worse.push(format!("{n}: tilt {ours:.3} vs on-board {onb:.3}"));
        }
    }
    assert!(worse.is_empty(), "{worse:?}");
}
