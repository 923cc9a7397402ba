//! A flow + ToF log with motion capture but no on-board estimate (`fixedFrequency`), made
//! by rfr's own log writer from a simulated figure-8: what the filter consumed (IMU at
//! 1 kHz, flow, ToF) and the true pose as the mocap stream. `rfr replay` must find the
//! layout, run the flow-only MEKF on it and report its drift against the mocap poses,
//! which it never fuses; that drift must be the size the in-flight filter's own error
//! was (same sensors, same estimator), and a log written with the deck's flow axes
//! mixed up must give a clearly worse one.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use flightlog::{writer::LogWriter, Log, VarType};
use mission::flight::{self, EstimatorKind, Faults, FlightConfig};
use mission::flight_code::{Actuation, FlightCode, FlightCodeStats, HostFlightCode, Readings};
use mission::replay::{detect, flow_tof_config, replay_flow_tof_vs_mocap, rms, ReplayKind};
use mission::scenario::{self, Scenario};
use mission::tolerances as tol;
use std::cell::RefCell;
use std::rc::Rc;

const GYRO: u16 = 1;
const ACC: u16 = 2;
const FLOW: u16 = 3;
const TOF: u16 = 4;
const POSE: u16 = 5;

fn writer() -> LogWriter {
    use VarType::{F32 as Float, I16 as Int16, U16 as Uint16};
    LogWriter::new(
        2,
        vec![
            LogWriter::def(
                GYRO,
                "estGyroscope",
                &[("gyro.x", Float), ("gyro.y", Float), ("gyro.z", Float)],
            ),
            LogWriter::def(
                ACC,
                "estAcceleration",
                &[("acc.x", Float), ("acc.y", Float), ("acc.z", Float)],
            ),
            // No motion.std: the replay must fall back to the firmware's default.
            LogWriter::def(
                FLOW,
                "estFlow",
                &[("motion.deltaX", Int16), ("motion.deltaY", Int16)],
            ),
            LogWriter::def(TOF, "estTOF", &[("range.zrange", Uint16)]),
            LogWriter::def(
                POSE,
                "estPose",
                &[
                    ("locSrv.x", Float),
                    ("locSrv.y", Float),
                    ("locSrv.z", Float),
                    ("locSrv.qx", Float),
                    ("locSrv.qy", Float),
                    ("locSrv.qz", Float),
                    ("locSrv.qw", Float),
                ],
            ),
        ],
    )
}

/// The host flight code, recording what it consumed in the deck's units (the inverse of
/// the replay's boundary conversions).
struct Recorder {
    inner: HostFlightCode,
    log: Rc<RefCell<LogWriter>>,
    swap_flow_axes: bool,
}

impl FlightCode for Recorder {
    fn step(&mut self, r: &Readings, reference: &planning::FlatOutput<f64>) -> Option<Actuation> {
        let us = r.tick * 1000;
        let mut w = self.log.borrow_mut();
        if let Some((g, a, _)) = r.imu {
            let d = 180.0 / std::f64::consts::PI;
            let k = 1.0 / estimators::units::GRAVITY;
            w.record(GYRO, us, &[g[0] * d, g[1] * d, g[2] * d]).unwrap();
            w.record(ACC, us, &[a[0] * k, a[1] * k, a[2] * k]).unwrap();
        }
        if let Some(([px, py], _, _)) = r.flow {
            // Model pixels (x, y) = (−deltaY, −deltaX) · FLOW_RESOLUTION.
            let k = estimators::units::FLOW_RESOLUTION;
            let (dx, dy) = ((-py / k).round(), (-px / k).round());
            let (dx, dy) = if self.swap_flow_axes {
                (dy, dx)
            } else {
                (dx, dy)
            };
            w.record(FLOW, us, &[dx, dy]).unwrap();
        }
        if let Some((d, _)) = r.tof {
            w.record(TOF, us, &[(d * 1e3).round()]).unwrap();
        }
        if r.tick % tol::SIM_MOCAP_PERIOD_TICKS == 0 {
            let (p, q) = (r.truth.position, r.truth.attitude);
            w.record(POSE, us, &[p[0], p[1], p[2], q.x, q.y, q.z, q.w])
                .unwrap();
        }
        drop(w);
        self.inner.step(r, reference)
    }
    fn stats(&self) -> FlightCodeStats {
        self.inner.stats()
    }
}

fn simulated(swap_flow_axes: bool) -> (Vec<u8>, f64) {
    let m = scenario::build(&Scenario::Figure8, 1.0, None).unwrap();
    let cfg = FlightConfig {
        params: sim::QuadrotorParams::crazyflie21_stock(),
        mass_scale: 1.0,
        inertia_scale: 1.0,
        motor_tau: None,
        noise_scale: 1.0,
        estimator: EstimatorKind::Mekf,
        seed: 7,
        gains: mission::closed_loop::tuned_gains(),
        faults: Faults::default(),
    };
    let log = Rc::new(RefCell::new(writer()));
    let l2 = Rc::clone(&log);
    let f = flight::fly_with(&m, &cfg, |x0| {
        Ok(Recorder {
            inner: HostFlightCode::new(&cfg, x0)?,
            log: l2,
            swap_flow_axes,
        })
    })
    .unwrap();
    // The in-flight filter's own position error (same flight, f32 on the simulated board).
    let n = f.samples.len().max(1) as f64;
    let own = (f
        .samples
        .iter()
        .map(|s| (s.p_est - s.x.position).norm_squared())
        .sum::<f64>()
        / n)
        .sqrt();
    let bytes = log.borrow().finish();
    (bytes, own)
}

#[test]
fn simulated_flow_log_with_mocap_is_replayed_and_its_drift_reported() {
    let (bytes, own) = simulated(false);
    let log = Log::parse(&bytes).unwrap();
    assert_eq!(detect(&log), Some(ReplayKind::FlowTofMocap));
    let r = replay_flow_tof_vs_mocap(&log, &flow_tof_config()).unwrap();
    assert!(r.vs_onboard.is_empty());
    assert!(r.vs_mocap.len() > 500, "{} poses", r.vs_mocap.len());
    let e = rms(&r.vs_mocap).unwrap();
    println!(
        "replay vs mocap: position {:.1} mm, attitude {:.2} deg; in-flight filter {:.1} mm",
        e.position_m * 1e3,
        e.attitude_deg,
        own * 1e3
    );
    // Never fused: the error is the flow-only drift, not the mocap noise floor.
    assert!(e.position_m > tol::FLOW_VS_MOCAP_MIN_DRIFT_M, "{e:?}");
    let (lo, hi) = tol::FLOW_REPLAY_VS_INFLIGHT;
    assert!(
        e.position_m > lo * own && e.position_m < hi * own,
        "replay {} m vs in-flight {own} m",
        e.position_m
    );
    assert!(e.attitude_deg < tol::FLOW_REPLAY_ATTITUDE_DEG, "{e:?}");

    // The deck's axes swapped in the log: the replay's drift grows well beyond.
    let (bad, _) = simulated(true);
    let rb = replay_flow_tof_vs_mocap(&Log::parse(&bad).unwrap(), &flow_tof_config()).unwrap();
    let eb = rms(&rb.vs_mocap).unwrap();
    assert!(
        eb.position_m > tol::FLOW_WRONG_AXES_FACTOR * e.position_m,
        "swapped axes {} m vs {} m",
        eb.position_m,
        e.position_m
    );
}
