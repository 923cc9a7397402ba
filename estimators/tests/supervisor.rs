//! The MEKF's state supervisor (issue #11; crazyflie-firmware #635, all-zero IMU
//! packets). A 2 s burst of all-zero IMU samples makes the filter integrate free fall
//! (−19.6 m/s); without a reset the motion-capture and ToF scalars are gated from then
//! on. With the supervisor (the firmware's `kalmanSupervisorIsStateWithinBounds`: |p| >
//! 100 m or |v| > 10 m/s) the filter re-initialises and re-converges. f32 (the firmware's
//! type), hovering at 1 m, exact measurements (the point is recovery, not noise).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use estimators::tolerances as tol;
use estimators::{FilterError, Mekf, MekfConfig};
use linalg::{Quaternion, Vector3};

const G: f32 = 9.81;
const BURST_MS: usize = 2000;
const AFTER_MS: usize = 10_000;

fn truth() -> Vector3<f32> {
    Vector3::new(0.0, 0.0, 1.0)
}

fn disabled() -> MekfConfig<f32> {
    MekfConfig {
        supervisor_max_position: 0.0,
        supervisor_max_velocity: f32::INFINITY,
        supervisor_gated_positions: 0,
        supervisor_tof_relosses: 0,
        ..MekfConfig::default()
    }
}

/// Which measurements follow the IMU.
#[derive(Clone, Copy)]
enum Aiding {
    /// 100 Hz mocap position (1 cm std) and ToF.
    MocapTof,
    /// 100 Hz optical flow (0.2 px std, zero flow: hover) and ToF.
    FlowTof,
}

struct Outcome {
    /// Seconds after the burst until the error stays below the bound to the end; `None`
    /// if it never does.
    settled_after_s: Option<f32>,
    final_error: f32,
    resets: u32,
    filter: Mekf<f32>,
}

/// The burst, then `AFTER_MS` of hover IMU; `error` picks the checked quantity (m or m/s)
/// and `bound` its limit.
fn run(cfg: MekfConfig<f32>, aiding: Aiding, error: fn(&Mekf<f32>) -> f32, bound: f32) -> Outcome {
    let mut f = Mekf::new(cfg, truth(), Quaternion::identity()).unwrap();
    let mut last_violation = None;
    for k in 0..(BURST_MS + AFTER_MS) {
        let acc = if k < BURST_MS {
            Vector3::zeros()
        } else {
            Vector3::new(0.0, 0.0, G)
        };
        f.add_imu(&Vector3::zeros(), &acc, 0.001).unwrap();
        if k % 10 == 0 {
            f.update_tof(1.0, 0.0025);
            match aiding {
                Aiding::MocapTof => {
                    f.update_position(&truth(), 0.01);
                }
                Aiding::FlowTof => {
                    f.update_flow(0.0, 0.0, 0.2, 0.01);
                }
            }
        }
        let e = error(&f);
        if k >= BURST_MS && (e.is_nan() || e >= bound) {
            last_violation = Some(k);
        }
    }
    let settled_after_s = match last_violation {
        None => Some(0.0),
        Some(k) if k + 1 < BURST_MS + AFTER_MS => Some((k + 1 - BURST_MS) as f32 * 1e-3),
        Some(_) => None,
    };
    Outcome {
        settled_after_s,
        final_error: error(&f),
        resets: f.stats().supervisor_resets,
        filter: f,
    }
}

fn position_error(f: &Mekf<f32>) -> f32 {
    (f.position() - truth()).norm()
}

fn velocity_and_height_error(f: &Mekf<f32>) -> f32 {
    f.velocity_body().norm().max((f.position()[2] - 1.0).abs())
}

fn report(what: &str, o: &Outcome) {
    println!(
        "{what}: settled after {:?} s, final error {:.3e}, supervisor resets {}, position {:?}, velocity {:?}, {:?}",
        o.settled_after_s,
        o.final_error,
        o.resets,
        o.filter.position(),
        o.filter.velocity_body(),
        o.filter.stats()
    );
}

/// Mocap + ToF: with the supervisor the position error falls below
/// `SUPERVISOR_RECONVERGED_M` within `SUPERVISOR_RECONVERGE_S` of the burst's end and
/// stays there; without it the filter is still far off after 10 s.
#[test]
fn zero_imu_burst_with_mocap_reconverges_after_a_reset() {
    let on = run(
        MekfConfig::default(),
        Aiding::MocapTof,
        position_error,
        tol::SUPERVISOR_RECONVERGED_M,
    );
    report("mocap+ToF, supervisor on", &on);
    assert!(on.resets >= 1, "the supervisor never fired");
    let t = on.settled_after_s.expect("never re-converged");
    assert!(
        t < tol::SUPERVISOR_RECONVERGE_S,
        "re-converged only after {t} s"
    );
    assert!(on.filter.velocity_body().norm() < tol::SUPERVISOR_RECONVERGED_M_S);

    let off = run(
        disabled(),
        Aiding::MocapTof,
        position_error,
        tol::SUPERVISOR_RECONVERGED_M,
    );
    report("mocap+ToF, supervisor off", &off);
    assert_eq!(off.resets, 0);
    assert!(
        off.final_error > tol::SUPERVISOR_RECONVERGED_M,
        "without the supervisor the filter recovered too ({} m): the test shows nothing",
        off.final_error
    );
}

/// Flow + ToF (horizontal position unobservable, so velocity and height are checked):
/// with the supervisor both are back under the bounds within the stated time; without
/// it the vertical velocity stays wrong.
#[test]
fn zero_imu_burst_with_flow_reconverges_after_a_reset() {
    let on = run(
        MekfConfig::default(),
        Aiding::FlowTof,
        velocity_and_height_error,
        tol::SUPERVISOR_RECONVERGED_M_S,
    );
    report("flow+ToF, supervisor on", &on);
    assert!(on.resets >= 1, "the supervisor never fired");
    let t = on.settled_after_s.expect("never re-converged");
    assert!(
        t < tol::SUPERVISOR_RECONVERGE_S,
        "re-converged only after {t} s"
    );

    let off = run(
        disabled(),
        Aiding::FlowTof,
        velocity_and_height_error,
        tol::SUPERVISOR_RECONVERGED_M_S,
    );
    report("flow+ToF, supervisor off", &off);
    assert_eq!(off.resets, 0);
    assert!(
        off.final_error > tol::SUPERVISOR_RECONVERGED_M_S,
        "without the supervisor the filter recovered too ({}): the test shows nothing",
        off.final_error
    );
}

/// A reset keeps the other counters and the flying flag, counts itself, keeps the
/// attitude, and puts a position beyond the bound back at the initial position.
#[test]
fn position_bound_resets_and_keeps_counters_and_attitude() {
    let q = Quaternion::new(0.9f32, 0.1, -0.2, 0.3).normalize();
    let mut f = Mekf::new(MekfConfig::default(), Vector3::new(0.0, 0.0, 1.0), q).unwrap();
    f.set_flying(false);
    // 9 m/s along x: within the velocity bound; the position crosses 100 m after ≈11 s.
    f.set_velocity_body(&Vector3::new(9.0, 0.0, 0.0)).unwrap();
    let mut first_reset_at = None;
    for k in 0..20_000 {
        // Exact specific force for constant body velocity at rest attitude: R^T g.
        let g_body = f.rotation().transpose() * Vector3::new(0.0, 0.0, G);
        f.add_imu(&Vector3::zeros(), &g_body, 0.001).unwrap();
        if first_reset_at.is_none() && f.stats().supervisor_resets == 1 {
            first_reset_at = Some(k);
            let p = f.position();
            assert_eq!(
                p,
                Vector3::new(0.0, 0.0, 1.0),
                "not back at the initial position"
            );
            assert_eq!(f.velocity_body(), Vector3::zeros());
            assert!((f.attitude().dot(&q)).abs() > 1.0 - tol::SUPERVISOR_ATTITUDE_KEPT);
            assert!(f.stats().predictions > 1000, "counters cleared");
        }
    }
    let k = first_reset_at.expect("no reset");
    // |p| grows at 9 m/s: no component reaches 100 m before 11.1 s.
    assert!(
        k > 11_000,
        "reset at {k} ms, before the bound can be reached"
    );
    assert_eq!(f.stats().supervisor_resets, 1, "reset once, then at rest");

    let mut off = Mekf::new(disabled(), Vector3::zeros(), q).unwrap();
    off.set_velocity_body(&Vector3::new(50.0, 0.0, 0.0))
        .unwrap();
    for _ in 0..3000 {
        let g_body = off.rotation().transpose() * Vector3::new(0.0, 0.0, G);
        off.add_imu(&Vector3::zeros(), &g_body, 0.001).unwrap();
    }
    assert_eq!(off.stats().supervisor_resets, 0);
    assert!(off.position().norm() > 100.0);
}

/// Negative or NaN bounds are refused.
#[test]
fn invalid_supervisor_bounds_are_refused() {
    for v in [-1.0f32, f32::NAN, f32::NEG_INFINITY] {
        for c in [
            MekfConfig {
                supervisor_max_position: v,
                ..MekfConfig::default()
            },
            MekfConfig {
                supervisor_max_velocity: v,
                ..MekfConfig::default()
            },
        ] {
            assert_eq!(
                Mekf::new(c, Vector3::zeros(), Quaternion::identity()).err(),
                Some(FilterError::InvalidConfig),
                "bound {v}"
            );
        }
    }
}

/// The firmware's bounds alone do not recover: one reset in the burst, then the
/// velocity stays just under 10 m/s (measured −8.5 m/s) and the measurements are gated.
/// Each lock-out trigger alone does: the mostly-gated mocap balance with mocap, the
/// repeated ToF re-losses with flow.
#[test]
fn each_lock_out_trigger_is_needed_and_sufficient_for_its_sensor_set() {
    let bounds_only = MekfConfig {
        supervisor_gated_positions: 0,
        supervisor_tof_relosses: 0,
        ..MekfConfig::default()
    };
    for (aiding, error, bound, name) in [
        (
            Aiding::MocapTof,
            position_error as fn(&Mekf<f32>) -> f32,
            tol::SUPERVISOR_RECONVERGED_M,
            "mocap",
        ),
        (
            Aiding::FlowTof,
            velocity_and_height_error,
            tol::SUPERVISOR_RECONVERGED_M_S,
            "flow",
        ),
    ] {
        let o = run(bounds_only, aiding, error, bound);
        report(&format!("{name}+ToF, bounds only"), &o);
        assert!(o.resets >= 1);
        assert!(
            o.settled_after_s.is_none(),
            "{name}: recovered with bounds only"
        );
    }
    let mocap_trigger = MekfConfig {
        supervisor_tof_relosses: 0,
        ..MekfConfig::default()
    };
    let o = run(
        mocap_trigger,
        Aiding::MocapTof,
        position_error,
        tol::SUPERVISOR_RECONVERGED_M,
    );
    report("mocap+ToF, bounds + gated-mocap trigger", &o);
    assert!(o
        .settled_after_s
        .is_some_and(|t| t < tol::SUPERVISOR_RECONVERGE_S));
    let tof_trigger = MekfConfig {
        supervisor_gated_positions: 0,
        ..MekfConfig::default()
    };
    let o = run(
        tof_trigger,
        Aiding::FlowTof,
        velocity_and_height_error,
        tol::SUPERVISOR_RECONVERGED_M_S,
    );
    report("flow+ToF, bounds + ToF re-loss trigger", &o);
    assert!(o
        .settled_after_s
        .is_some_and(|t| t < tol::SUPERVISOR_RECONVERGE_S));
}

/// A filter that keeps drifting (no position source, a tilted specific force the
/// thrust-only prediction turns into horizontal acceleration) resets each time it
/// reaches a bound, not on every prediction. Found by the CPU-time example: a position
/// clamped onto the bound crossed it again at the next prediction, so the filter reset
/// 100 times a second (and ran the reset's deeper stack each time).
#[test]
fn a_drifting_filter_resets_once_per_excursion() {
    let mut f = Mekf::new(
        MekfConfig::<f32>::default(),
        Vector3::new(0.1, -0.2, 1.0),
        Quaternion::from_euler(0.05, -0.03, 0.4),
    )
    .unwrap();
    // 0.05 rad of roll and the specific force of hover along body z: ≈0.5 m/s²
    // horizontally; from rest 10 m/s (and ≈100 m) are reached after ≈20 s.
    for _ in 0..300_000 {
        f.add_imu(&Vector3::zeros(), &Vector3::new(0.0, 0.0, G), 0.001)
            .unwrap();
    }
    let resets = f.stats().supervisor_resets;
    println!("300 s of drift: {resets} supervisor resets");
    assert!(
        resets >= 5,
        "the bounds were never reached ({resets} resets): test too weak"
    );
    assert!(
        resets <= 30,
        "{resets} resets in 300 s: resetting on every prediction"
    );
}
