//! The flight code of a simulated mission behind one interface, [`FlightCode`]: what
//! the vehicle runs between its sensors and its motors (estimator, controller, mixer).
//!
//! [`HostFlightCode`] is the flight stack compiled for the host (f32, as on the
//! STM32F405). Another implementation can run the same code through the firmware's C
//! ABI or as the Cortex-M4 binary under an emulator; the mission loop
//! ([`crate::flight::fly_with`]) does not change.

use crate::flight::{EstimatorKind, FlightConfig, CTRL_DT, SIM_DT};
use anyhow::Result;
use control::{Config, LeeController, Mixer, Params, Reference};
use estimators::{Madgwick, Mahony, Mekf, MekfConfig};
use linalg::{Quaternion, Vector3};
use sim::{QuadrotorParams, QuadrotorState};

/// What reaches the flight code in one 1 kHz tick of the mission loop, SI units.
///
/// The measurements are those that arrived in this tick (after injected faults). The
/// truth is there for what a simulation has and a vehicle has not: the perfect-state
/// estimator, and the true specific force the attitude-only filters' position predictor
/// uses (a simplification of the host mission, see [`HostFlightCode`]).
#[derive(Clone, Copy, Debug)]
pub struct Readings {
    /// Tick number (1 kHz, from 0).
    pub tick: u64,
    /// Mission time \[s\].
    pub t: f64,
    /// IMU sample: gyro \[rad/s\], accelerometer \[m/s²\] (body), sample period \[s\].
    pub imu: Option<(Vector3<f64>, Vector3<f64>, f64)>,
    /// Optical flow: accumulated pixels x, y (model axes), interval \[s\], and the std the
    /// filter assumes \[px\].
    pub flow: Option<([f64; 2], f64, f64)>,
    /// Time-of-flight range \[m\] and its std \[m\].
    pub tof: Option<(f64, f64)>,
    /// Motion-capture position \[m\] and its sample period \[s\].
    pub mocap: Option<(Vector3<f64>, f64)>,
    /// True state (perfect-state estimator only).
    pub truth: QuadrotorState<f64>,
    /// True specific force, body \[m/s²\].
    pub specific_force: Vector3<f64>,
    /// World gravity \[m/s²\].
    pub gravity: f64,
}

/// One controller output: the motor command and what the flight code estimated and
/// commanded (for the flight's log), SI units.
#[derive(Clone, Copy, Debug)]
pub struct Actuation {
    /// PWM sent to the motors.
    pub pwm: [u16; 4],
    /// True when the mixer clamped, shifted or reduced yaw.
    pub saturated: bool,
    /// False when the mixer's forces were not all finite.
    pub finite: bool,
    /// Estimated position \[m\].
    pub p_est: Vector3<f64>,
    /// Estimated velocity, world \[m/s\].
    pub v_est: Vector3<f64>,
    /// Estimated attitude.
    pub q_est: Quaternion<f64>,
    /// Commanded thrust \[N\].
    pub thrust: f64,
    /// Commanded torque \[N·m\].
    pub torque: Vector3<f64>,
}

/// Counters of the flight code at the end of a flight.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FlightCodeStats {
    /// Controller fault count (non-finite input, bad dt).
    pub controller_faults: u32,
    /// Measurements the estimator gated or rejected.
    pub estimator_rejections: u64,
}

/// The flight code of a vehicle: sensors in, motor command out, one 1 kHz tick at a time.
pub trait FlightCode {
    /// Runs one tick on `readings`, with `reference` the setpoint at this tick's time.
    /// Returns the new motor command on the ticks the controller runs; `None` holds the
    /// previous one.
    fn step(
        &mut self,
        readings: &Readings,
        reference: &planning::FlatOutput<f64>,
    ) -> Option<Actuation>;

    /// The normalised estimation error squared of the state estimate against `truth`:
    /// `None` when the estimator has no covariance, `Some(None)` when it is undefined
    /// (covariance not positive definite).
    fn nees(&self, truth: &QuadrotorState<f64>) -> Option<Option<f64>> {
        let _ = truth;
        None
    }

    /// The counters at the end of a flight.
    fn stats(&self) -> FlightCodeStats;

    /// Why the flight code cannot go on (it then ends the flight with this error); `None`
    /// while it runs.
    fn failure(&self) -> Option<String> {
        None
    }
}

/// A borrowed flight code flies as the flight code itself (its owner reads it afterwards).
impl<T: FlightCode + ?Sized> FlightCode for &mut T {
    fn step(
        &mut self,
        readings: &Readings,
        reference: &planning::FlatOutput<f64>,
    ) -> Option<Actuation> {
        (**self).step(readings, reference)
    }

    fn nees(&self, truth: &QuadrotorState<f64>) -> Option<Option<f64>> {
        (**self).nees(truth)
    }

    fn stats(&self) -> FlightCodeStats {
        (**self).stats()
    }

    fn failure(&self) -> Option<String> {
        (**self).failure()
    }
}

enum Estimator {
    Truth,
    Mahony(Mahony<f32>),
    Madgwick(Madgwick<f32>),
    Mekf(Box<Mekf<f32>>),
}

pub(crate) fn f32v(v: &Vector3<f64>) -> Vector3<f32> {
    Vector3::new(v[0] as f32, v[1] as f32, v[2] as f32)
}
pub(crate) fn f64v(v: &Vector3<f32>) -> Vector3<f64> {
    Vector3::new(v[0] as f64, v[1] as f64, v[2] as f64)
}
pub(crate) fn f32q(q: &Quaternion<f64>) -> Quaternion<f32> {
    Quaternion::new(q.w as f32, q.x as f32, q.y as f32, q.z as f32)
}
pub(crate) fn f64q(q: &Quaternion<f32>) -> Quaternion<f64> {
    Quaternion::new(q.w as f64, q.x as f64, q.y as f64, q.z as f64)
}

/// The MEKF's settings: the firmware's defaults, except the initial horizontal
/// position std — the firmware's 100 m says "unknown"; a simulated mission starts on a
/// known spot, so 1 cm (flow never observes absolute x, y: the error after that is the
/// integral of the velocity error).
fn mekf_config() -> MekfConfig<f32> {
    MekfConfig {
        init_std_xy: 0.01,
        ..MekfConfig::default()
    }
}

/// The controller's model of the vehicle (nominal parameters, f32).
fn controller_params(p: &QuadrotorParams) -> Params<f32> {
    let mut c = Params::crazyflie(p.airframe.mass as f32);
    c.inertia = Vector3::new(
        p.airframe.inertia[0][0] as f32,
        p.airframe.inertia[1][1] as f32,
        p.airframe.inertia[2][2] as f32,
    );
    c.gravity = p.airframe.gravity as f32;
    c.max_thrust = (4.0 * p.airframe.motor_max_thrust) as f32;
    c
}

fn reference(f: &planning::FlatOutput<f64>) -> Reference<f32> {
    Reference {
        position: f32v(&f.pos),
        velocity: f32v(&f.vel),
        acceleration: f32v(&f.acc),
        jerk: f32v(&f.jerk),
        snap: Some(f32v(&f.snap)),
        yaw: f.yaw as f32,
        yaw_rate: f.yaw_rate as f32,
        yaw_acceleration: f.yaw_acc as f32,
        angular_velocity: None,
        angular_acceleration: None,
    }
}

/// The flight stack built for the host in f32: the chosen estimator at the IMU rate
/// (the MEKF also fuses flow and ToF as they arrive), the Lee controller at 500 Hz on
/// every second tick, the Crazyflie mixer.
///
/// The attitude-only filters (Mahony, Madgwick) give no position: a second-order
/// complementary filter predicts it from the true specific force rotated by the
/// estimated attitude and corrects it with motion capture (gains for a 10 rad/s
/// crossover, ζ = 1) — a stand-in, not the firmware's code.
#[derive(Debug)]
pub struct HostFlightCode {
    est: Estimator,
    ctrl: LeeController<f32>,
    mixer: Mixer<f32>,
    gyro_meas: Vector3<f32>,
    pose: (Vector3<f64>, Vector3<f64>),
}

impl core::fmt::Debug for Estimator {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Estimator::Truth => "Truth",
            Estimator::Mahony(_) => "Mahony",
            Estimator::Madgwick(_) => "Madgwick",
            Estimator::Mekf(_) => "Mekf",
        })
    }
}

impl HostFlightCode {
    /// The flight code of `config` for a vehicle starting at rest at `x0` (the
    /// estimators start at the true pose).
    ///
    /// # Errors
    /// An estimator refused its initial state.
    pub fn new(config: &FlightConfig, x0: &QuadrotorState<f64>) -> Result<Self> {
        let q0 = f32q(&x0.attitude);
        let est = match config.estimator {
            EstimatorKind::Truth => Estimator::Truth,
            EstimatorKind::Mahony => {
                let mut m = Mahony::new(0.8, 0.002);
                m.set_attitude(q0)
                    .map_err(|e| anyhow::anyhow!("cannot start Mahony: {e:?}"))?;
                Estimator::Mahony(m)
            }
            EstimatorKind::Madgwick => {
                let mut m = Madgwick::new(0.01);
                m.set_attitude(q0)
                    .map_err(|e| anyhow::anyhow!("cannot start Madgwick: {e:?}"))?;
                Estimator::Madgwick(m)
            }
            EstimatorKind::Mekf => Estimator::Mekf(Box::new(
                Mekf::new(mekf_config(), f32v(&x0.position), q0)
                    .map_err(|e| anyhow::anyhow!("cannot start the MEKF: {e:?}"))?,
            )),
        };
        Ok(Self {
            est,
            ctrl: LeeController::new(
                config.gains,
                controller_params(&config.params),
                Config::default(),
            ),
            mixer: Mixer::<f32>::crazyflie(),
            gyro_meas: Vector3::zeros(),
            pose: (x0.position, x0.velocity),
        })
    }

    fn estimate(&mut self, r: &Readings) {
        if let Some((g, a, dt)) = r.imu {
            self.gyro_meas = f32v(&g);
            let (g, a) = (f32v(&g), f32v(&a));
            let dt = dt as f32;
            match &mut self.est {
                Estimator::Truth => {}
                Estimator::Mahony(m) => {
                    let _ = m.update(&g, &a, dt);
                }
                Estimator::Madgwick(m) => {
                    let _ = m.update(&g, &a, dt);
                }
                Estimator::Mekf(m) => {
                    let _ = m.add_imu(&g, &a, dt);
                }
            }
        }
        let q = match &mut self.est {
            Estimator::Truth => return,
            Estimator::Mekf(m) => {
                if let Some((px, dt, std)) = r.flow {
                    let _ = m.update_flow(px[0] as f32, px[1] as f32, std as f32, dt as f32);
                }
                if let Some((d, std)) = r.tof {
                    let _ = m.update_tof(d as f32, (std as f32).max(1e-3));
                }
                // One attitude reset per tick, after its updates (as the firmware).
                m.finalize();
                return;
            }
            Estimator::Mahony(m) => f64q(&m.attitude()),
            Estimator::Madgwick(m) => f64q(&m.attitude()),
        };
        let acc_w = q.rotate(&r.specific_force) - Vector3::new(0.0, 0.0, r.gravity);
        let pose = &mut self.pose;
        pose.1 += acc_w * SIM_DT;
        pose.0 += pose.1 * SIM_DT;
        if let Some((p, dt)) = r.mocap {
            let e = p - pose.0;
            pose.0 += e * (20.0 * dt);
            pose.1 += e * (100.0 * dt);
        }
    }
}

impl FlightCode for HostFlightCode {
    fn step(
        &mut self,
        r: &Readings,
        reference_now: &planning::FlatOutput<f64>,
    ) -> Option<Actuation> {
        self.estimate(r);
        if r.tick % 2 != 0 {
            return None;
        }
        let x = &r.truth;
        let pose = &self.pose;
        let (p_est, v_est, q_est) = match &self.est {
            Estimator::Truth => (f32v(&x.position), f32v(&x.velocity), f32q(&x.attitude)),
            Estimator::Mahony(m) => (f32v(&pose.0), f32v(&pose.1), m.attitude()),
            Estimator::Madgwick(m) => (f32v(&pose.0), f32v(&pose.1), m.attitude()),
            Estimator::Mekf(m) => (m.position(), m.velocity_world(), m.attitude()),
        };
        let omega = match self.est {
            Estimator::Truth => f32v(&x.omega),
            _ => self.gyro_meas,
        };
        let state = control::VehicleState {
            position: p_est,
            velocity: v_est,
            attitude: q_est,
            angular_velocity: omega,
        };
        let out = self.ctrl.step(
            &state,
            &control::Setpoint::Position(reference(reference_now)),
            CTRL_DT as f32,
        );
        let cmd = self
            .mixer
            .distribute(out.command.thrust, &out.command.torque, None);
        Some(Actuation {
            pwm: cmd.pwm,
            saturated: cmd.saturated,
            finite: cmd.forces.iter().all(|f| f.is_finite()),
            p_est: f64v(&p_est),
            v_est: f64v(&v_est),
            q_est: f64q(&q_est),
            thrust: out.command.thrust as f64,
            torque: f64v(&out.command.torque),
        })
    }

    fn nees(&self, truth: &QuadrotorState<f64>) -> Option<Option<f64>> {
        match &self.est {
            Estimator::Mekf(m) => Some(mekf_nees(m, truth)),
            _ => None,
        }
    }

    fn stats(&self) -> FlightCodeStats {
        let estimator_rejections = match &self.est {
            Estimator::Mekf(m) => {
                let s = m.stats();
                u64::from(s.gated)
                    + u64::from(s.rejected_non_finite)
                    + u64::from(s.rejected_out_of_range)
                    + u64::from(s.rejected_numeric)
            }
            _ => 0,
        };
        FlightCodeStats {
            controller_faults: self.ctrl.fault_count(),
            estimator_rejections,
        }
    }
}

/// NEES `eᵀ P⁻¹ e` of the MEKF's error state (p, v_body, δ) with `q_true = q̂ ⊗ exp(δ)`,
/// in f64 from the filter's f32 state; `None` if P is not positive definite.
fn mekf_nees(m: &Mekf<f32>, x: &QuadrotorState<f64>) -> Option<f64> {
    let q = f64q(&m.attitude());
    let mut e = linalg::Vector9::<f64>::zeros();
    let p_err = x.position - f64v(&m.position());
    let v_err = x.attitude.conjugate().rotate(&x.velocity) - f64v(&m.velocity_body());
    let d = (q.conjugate() * x.attitude).log();
    for i in 0..3 {
        e[i] = p_err[i];
        e[3 + i] = v_err[i];
        e[6 + i] = d[i];
    }
    let c = m.covariance();
    let p = linalg::Matrix9::<f64>::from_fn(|i, j| f64::from(c[(i, j)]));
    let ch = linalg::decomp::Cholesky::new(&p)?;
    let v = e.dot(&ch.solve(&e));
    v.is_finite().then_some(v)
}
