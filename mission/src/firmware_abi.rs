//! The firmware's C ABI as flight code: [`AbiFlightCode`] calls the exported `extern "C"`
//! functions of `firmware/include/rfr.h` ([`firmware::ffi`]) on the host, exactly as the
//! Crazyflie's C glue and the on-target replay (`firmware/stm32f405`, case
//! `firmware::figure8_replay`) call them in each 1 kHz stabilizer tick: the tick's queue
//! entries in the firmware's units (`rfr_estimator_push_measurement`: gyro deg/s,
//! accelerometer G, flow in the deck's integer counts after the driver's axis flip, ToF m
//! with the deck driver's std), `rfr_estimator_set_flying`, `rfr_estimator_step`, then
//! `rfr_controller_step` on the written `state_t`, which runs the controller on even ticks
//! (the firmware's own 500 Hz decimation) and returns the force/torque command. The
//! Crazyflie mixer (`control::Mixer`, as in [`crate::flight_code::HostFlightCode`]) turns
//! the command into PWM, standing in for the firmware's power distribution.
//!
//! What differs from the host flight code, on purpose: the estimator is the firmware's
//! (its MEKF defaults, its ToF std model), the controller gets no snap, yaw rate or yaw
//! acceleration feed-forward (`setpoint_t` carries none), flow is quantised to whole
//! deck counts, and the estimator starts where the firmware's does (the origin, level)
//! and is told the launch pose by one `MeasurementTypePose` entry before the first tick
//! (1 cm, 0.01 rad: the host filter's 1 cm initial position std), as motion capture
//! would. Motion capture is not fused afterwards (the flow-deck configuration).
//!
//! The ABI keeps its state in process-wide statics: an [`AbiFlightCode`] holds a lock
//! for its lifetime, so ABI flights in parallel threads run one after the other, each
//! from freshly reset statics (deterministic). Cannot: the MEKF's covariance (no NEES:
//! the ABI does not export it), other estimators than the MEKF.
#![allow(unsafe_code)]

use crate::flight::{EstimatorKind, FlightConfig};
use crate::flight_code::{f64q, Actuation, FlightCode, FlightCodeStats, Readings};
use anyhow::{bail, Result};
use control::Mixer;
use firmware::abi::*;
use firmware::app::{RfrLog, RfrParams};
use firmware::ffi::{
    rfr_controller_init, rfr_controller_step, rfr_controller_test, rfr_estimator_init,
    rfr_estimator_push_measurement, rfr_estimator_set_flying, rfr_estimator_step,
    rfr_estimator_test, rfr_log_ptr, rfr_params_ptr, rfr_planner_gate, rfr_planner_init,
    rfr_planner_run, rfr_planner_setpoint,
};
use linalg::{Quaternion, Vector3};
use sim::QuadrotorState;
use std::sync::{Mutex, MutexGuard};

/// Serialises the users of the ABI's statics in this process.
static ABI: Mutex<()> = Mutex::new(());

/// Std of the launch pose told to the estimator: position \[m\], attitude \[rad\].
const LAUNCH_POSE_STD: (f32, f32) = (0.01, 0.01);

/// Largest number of queue entries one mission tick produces (gyro, acc, flow, ToF).
pub(crate) const QUEUE: usize = 4;

/// On-board planning in the lab set-up: the firmware plans the gates mission itself
/// (`rfr_planner_*`, feature `replan`) and takes its setpoints from that plan, the
/// estimator fuses motion-capture positions instead of flow, and gate positions
/// measured during the flight are announced to it after the ticks given here.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OnBoardPlanning {
    /// Announcements: the tick after which it is made, the gate (0 …), the measured
    /// centre \[m\]; in tick order.
    pub announcements: Vec<(u32, u32, [f32; 3])>,
}

impl OnBoardPlanning {
    /// The announcements made after tick `tick`.
    pub(crate) fn due(&self, tick: u32) -> impl Iterator<Item = &(u32, u32, [f32; 3])> {
        self.announcements.iter().filter(move |a| a.0 == tick)
    }
}

/// The on-board plan's position and velocity setpoints at ticks `0..ticks`, replayed
/// through the ABI's planner as a flight with `planning` runs it (the planner does not
/// depend on the flight's state). Waits for the ABI's lock like [`AbiFlightCode::new`].
///
/// # Errors
/// The planner failed or refused an announcement.
pub(crate) fn onboard_setpoints(
    planning: &OnBoardPlanning,
    ticks: u32,
) -> Result<Vec<[Vector3<f64>; 2]>> {
    let _lock = ABI
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    firmware::app::reset_all();
    if !rfr_planner_init() {
        bail!("the on-board planner could not plan the gates mission");
    }
    let mut out = Vec::with_capacity(ticks as usize);
    let mut sp = RfrSetpoint::default();
    let v = |v: &RfrVec3| Vector3::new(f64::from(v.x), f64::from(v.y), f64::from(v.z));
    for tick in 0..ticks {
        // SAFETY: a valid, aligned reference.
        unsafe { rfr_planner_setpoint(&mut sp, tick) };
        out.push([v(&sp.position), v(&sp.velocity)]);
        for &(_, gate, [x, y, z]) in planning.due(tick) {
            let status = if rfr_planner_gate(gate, x, y, z) {
                rfr_planner_run()
            } else {
                firmware::app::planner::RUN_NOT_READY
            };
            if status != firmware::app::planner::RUN_REPLANNED {
                bail!("{}", refused(tick, gate, &format!("status {status}")));
            }
        }
    }
    firmware::app::reset_all();
    Ok(out)
}

/// The error of a refused announcement.
pub(crate) fn refused(tick: u32, gate: u32, status: &str) -> String {
    format!(
        "the on-board planner refused the move of gate {gate} announced at tick {tick} ({status})"
    )
}

/// The firmware's C ABI as the flight code of a mission (module docs).
#[derive(Debug)]
pub struct AbiFlightCode {
    _lock: MutexGuard<'static, ()>,
    mixer: Mixer<f32>,
    state: RfrState,
    control: RfrControl,
    sensors: RfrSensorData,
    planning: Option<OnBoardPlanning>,
    failure: Option<String>,
}

fn params() -> RfrParams {
    // SAFETY: the exported parameter static; plain old data, and this process's only
    // user holds `ABI`.
    unsafe { rfr_params_ptr().read_volatile() }
}

fn set_params(p: &RfrParams) {
    // SAFETY: as in `params`.
    unsafe { rfr_params_ptr().write_volatile(*p) }
}

fn log() -> RfrLog {
    // SAFETY: as in `params`.
    unsafe { rfr_log_ptr().read_volatile() }
}

fn push(m: &RfrMeasurement) -> bool {
    // SAFETY: a valid, aligned reference.
    unsafe { rfr_estimator_push_measurement(m) }
}

pub(crate) fn axis(v: &Vector3<f64>, scale: f64) -> RfrAxis3 {
    RfrAxis3 {
        x: (v[0] * scale) as f32,
        y: (v[1] * scale) as f32,
        z: (v[2] * scale) as f32,
    }
}

fn vec3(v: &Vector3<f64>, timestamp: u32) -> RfrVec3 {
    RfrVec3 {
        timestamp,
        x: v[0] as f32,
        y: v[1] as f32,
        z: v[2] as f32,
    }
}

fn entry(kind: u8, f: impl FnOnce(&mut RfrMeasurementData)) -> RfrMeasurement {
    let mut m = RfrMeasurement::zeroed(kind);
    f(&mut m.data);
    m
}

/// The firmware's queue entries of one mission tick, in its enqueue order (the IMU
/// driver's gyro and accelerometer entries, then flow and ToF).
pub(crate) fn queue(r: &Readings, tick: u32) -> ([RfrMeasurement; QUEUE], usize) {
    let mut out = [RfrMeasurement::zeroed(0); QUEUE];
    let mut n = 0;
    let mut add = |m| {
        out[n] = m;
        n += 1;
    };
    let g = estimators::units::GRAVITY;
    if let Some((gyro, acc, _)) = r.imu {
        add(entry(MEAS_GYROSCOPE, |d| {
            d.gyroscope = axis(&gyro, 180.0 / core::f64::consts::PI)
        }));
        add(entry(MEAS_ACCELERATION, |d| {
            d.acceleration = axis(&acc, 1.0 / g)
        }));
    }
    if let Some((dpixel, dt, std)) = r.flow {
        // The deck's integer counts, then the driver's flip (accpx = −ΔY, accpy = −ΔX).
        let raw = sim::sensors::FlowReading { dpixel, dt }.to_deck_raw();
        let std = (std / estimators::units::FLOW_RESOLUTION) as f32;
        add(entry(MEAS_FLOW, |d| {
            d.flow = RfrFlow {
                timestamp: tick,
                dpixelx: -f32::from(raw[1]),
                dpixely: -f32::from(raw[0]),
                std_dev_x: std,
                std_dev_y: std,
                dt: dt as f32,
            }
        }));
    }
    if let Some((distance, _)) = r.tof {
        let distance = distance as f32;
        add(entry(MEAS_TOF, |d| {
            d.tof = RfrTof {
                timestamp: tick,
                distance,
                std_dev: firmware::convert::tof_std(distance),
            }
        }));
    }
    (out, n)
}

/// Std of the motion-capture positions told to the estimator in the lab set-up \[m\]
/// (the simulated system's 1 mm).
pub(crate) const MOCAP_STD: f32 = 1e-3;

/// The lab set-up's queue entries of one mission tick: the IMU's, the motion-capture
/// position (`MeasurementTypePosition`, as `rfr_estimator_push_position`) instead of
/// flow, then ToF.
pub(crate) fn lab_queue(r: &Readings, tick: u32) -> ([RfrMeasurement; QUEUE], usize) {
    let no_flow = Readings {
        flow: None,
        tof: None,
        ..*r
    };
    let (mut out, mut n) = queue(&no_flow, tick);
    if let Some((p, _)) = r.mocap {
        out[n] = entry(MEAS_POSITION, |d| {
            d.position = RfrPosition {
                x: p[0] as f32,
                y: p[1] as f32,
                z: p[2] as f32,
                std_dev: MOCAP_STD,
                source: 0,
            }
        });
        n += 1;
    }
    let (tof, m) = queue(
        &Readings {
            imu: None,
            flow: None,
            ..*r
        },
        tick,
    );
    for e in &tof[..m] {
        out[n] = *e;
        n += 1;
    }
    (out, n)
}

/// `setpoint_t` of the reference: absolute position (with velocity, acceleration and
/// jerk feed-forward) and absolute yaw \[deg\], as the commander writes a full-state
/// setpoint.
pub(crate) fn setpoint(f: &planning::FlatOutput<f64>, tick: u32) -> RfrSetpoint {
    RfrSetpoint {
        timestamp: tick,
        attitude: RfrAttitude {
            timestamp: tick,
            yaw: f.yaw.to_degrees() as f32,
            ..RfrAttitude::default()
        },
        position: vec3(&f.pos, tick),
        velocity: vec3(&f.vel, tick),
        acceleration: vec3(&f.acc, tick),
        jerk: vec3(&f.jerk, tick),
        mode: RfrSetpointMode::position_yaw(),
        ..RfrSetpoint::default()
    }
}

/// The queue entry that tells the estimator the launch pose `x0`.
pub(crate) fn launch_pose(x0: &QuadrotorState<f64>) -> RfrMeasurement {
    let q = x0.attitude;
    let (sp, sq) = LAUNCH_POSE_STD;
    entry(MEAS_POSE, |d| {
        d.pose = RfrPose {
            x: x0.position[0] as f32,
            y: x0.position[1] as f32,
            z: x0.position[2] as f32,
            quat: RfrQuaternion {
                x: q.x as f32,
                y: q.y as f32,
                z: q.z as f32,
                w: q.w as f32,
            },
            std_dev_pos: sp,
            std_dev_quat: sq,
        }
    })
}

/// The parameter block an [`AbiFlightCode`] for `config` writes after
/// `rfr_estimator_init` (checked by starting one on the host).
///
/// # Errors
/// As [`AbiFlightCode::new`].
pub(crate) fn flight_params(config: &FlightConfig, x0: &QuadrotorState<f64>) -> Result<RfrParams> {
    let code = AbiFlightCode::new(config, x0)?;
    let p = params();
    drop(code);
    Ok(p)
}

impl AbiFlightCode {
    /// The firmware's flight code for `config` (its gains and the vehicle's mass written
    /// to `rfr_params`, the estimator's noise left at the firmware's defaults) for a
    /// vehicle starting at rest at `x0`. Waits while another `AbiFlightCode` of this
    /// process is alive.
    ///
    /// # Errors
    /// `config` asks for another estimator than the MEKF, a parameter was refused, or
    /// an init hook failed.
    pub fn new(config: &FlightConfig, x0: &QuadrotorState<f64>) -> Result<Self> {
        if config.estimator != EstimatorKind::Mekf {
            bail!(
                "the firmware ABI runs the MEKF only, not {:?}",
                config.estimator
            );
        }
        let lock = ABI
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        firmware::app::reset_all();
        rfr_estimator_init();
        // The estimator's init wrote the firmware's defaults; the controller takes the
        // flight's gains and mass from them, as from the param task.
        set_params(&firmware::app::with_gains(
            &params(),
            &config.gains,
            config.params.airframe.mass as f32,
        ));
        rfr_controller_init();
        let ready = rfr_estimator_test() && rfr_controller_test();
        if !ready {
            bail!("the firmware's init or test hooks failed");
        }
        if log().param_rejects != 0 {
            bail!("the firmware refused the flight's gains or mass");
        }
        if !push(&launch_pose(x0)) {
            bail!("the firmware's estimator refused the launch pose");
        }
        Ok(Self {
            _lock: lock,
            mixer: Mixer::<f32>::crazyflie(),
            state: RfrState::default(),
            control: RfrControl::default(),
            sensors: RfrSensorData::default(),
            planning: None,
            failure: None,
        })
    }

    /// [`AbiFlightCode::new`] with on-board planning in the lab set-up (see
    /// [`OnBoardPlanning`]).
    ///
    /// # Errors
    /// As [`AbiFlightCode::new`], or the on-board planner failed to plan the mission.
    pub fn with_planning(
        config: &FlightConfig,
        x0: &QuadrotorState<f64>,
        planning: OnBoardPlanning,
    ) -> Result<Self> {
        let mut code = Self::new(config, x0)?;
        if !rfr_planner_init() {
            bail!("the on-board planner could not plan the gates mission");
        }
        code.planning = Some(planning);
        Ok(code)
    }
}

impl FlightCode for AbiFlightCode {
    fn step(&mut self, r: &Readings, reference: &planning::FlatOutput<f64>) -> Option<Actuation> {
        // The firmware's stabilizer tick counter wraps at 2³²; a mission is far shorter.
        let tick = r.tick as u32;
        if self.failure.is_some() {
            return None;
        }
        let (entries, n) = if self.planning.is_some() {
            lab_queue(r, tick)
        } else {
            queue(r, tick)
        };
        for m in &entries[..n] {
            push(m);
        }
        if let Some((gyro, acc, _)) = r.imu {
            self.sensors.gyro = axis(&gyro, 180.0 / core::f64::consts::PI);
            self.sensors.acc = axis(&acc, 1.0 / estimators::units::GRAVITY);
        }
        rfr_estimator_set_flying(true);
        let mut sp = setpoint(reference, tick);
        if self.planning.is_some() {
            // SAFETY: a valid, aligned reference.
            unsafe { rfr_planner_setpoint(&mut sp, tick) };
        }
        // SAFETY: valid, aligned references.
        unsafe {
            rfr_estimator_step(&mut self.state, tick);
            rfr_controller_step(&mut self.control, &sp, &self.sensors, &self.state, tick);
        }
        // The planner task, after the tick, as the SIL image runs it.
        if let Some(plan) = &self.planning {
            for &(_, gate, [x, y, z]) in plan.due(tick) {
                let status = if rfr_planner_gate(gate, x, y, z) {
                    rfr_planner_run()
                } else {
                    firmware::app::planner::RUN_NOT_READY
                };
                if status != firmware::app::planner::RUN_REPLANNED {
                    self.failure = Some(refused(tick, gate, &format!("status {status}")));
                }
            }
        }
        if tick % firmware::app::CONTROL_DIVIDER != 0 {
            return None;
        }
        let c = &self.control;
        let torque = Vector3::new(c.torque[0], c.torque[1], c.torque[2]);
        let cmd = self.mixer.distribute(c.thrust_si, &torque, None);
        Some(actuation(
            &self.state,
            c,
            cmd.pwm,
            cmd.saturated,
            cmd.forces.iter().all(|f| f.is_finite()),
        ))
    }

    fn stats(&self) -> FlightCodeStats {
        let l = log();
        FlightCodeStats {
            controller_faults: l.ctrl_faults,
            estimator_rejections: u64::from(l.est_gated) + u64::from(l.est_rejected),
        }
    }

    fn failure(&self) -> Option<String> {
        self.failure.clone()
    }
}

/// The loop's view of one controller tick of the ABI (host or SIL): the ABI's estimate and
/// control output in SI f64, with the mixer's result.
pub(crate) fn actuation(
    s: &RfrState,
    c: &RfrControl,
    pwm: [u16; 4],
    saturated: bool,
    finite: bool,
) -> Actuation {
    let p = |v: &RfrVec3| Vector3::new(f64::from(v.x), f64::from(v.y), f64::from(v.z));
    let q = &s.attitude_quaternion;
    Actuation {
        pwm,
        saturated,
        finite,
        p_est: p(&s.position),
        v_est: p(&s.velocity),
        q_est: f64q(&Quaternion::new(q.w, q.x, q.y, q.z)),
        thrust: f64::from(c.thrust_si),
        torque: Vector3::new(
            f64::from(c.torque[0]),
            f64::from(c.torque[1]),
            f64::from(c.torque[2]),
        ),
    }
}
