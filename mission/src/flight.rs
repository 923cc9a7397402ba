//! One simulated mission, written the way the physics runs: vehicle, sensors,
//! estimator, controller, power distribution — at the Crazyflie's rates.
//!
//! The plant integrates in f64 (RK4, 1 kHz); the flight code (estimator, controller,
//! mixer) runs in f32 as on the STM32F405. The controller runs at 500 Hz on the 1 kHz
//! tick; the MEKF predicts at 100 Hz from the 1 kHz IMU and fuses flow (100 Hz) and ToF
//! (40 Hz) as they arrive.

use crate::flight_code::{FlightCode, HostFlightCode, Readings};
use crate::scenario::Mission;
use anyhow::{bail, Context, Result};
use control::{power::THRUST_MAX, LeeGains};
use linalg::{Quaternion, Vector3};
use sim::sensors::{
    FlowParams, FlowSensor, Imu, ImuParams, Mocap, MocapParams, TofParams, TofReading, TofSensor,
};
use sim::{Integrator, MotorInput, Quadrotor, QuadrotorParams, QuadrotorState};

/// Plant step \[s\] (1 kHz main loop).
pub const SIM_DT: f64 = 1e-3;
/// Controller period \[s\] (500 Hz).
pub const CTRL_DT: f64 = 2e-3;
/// Distance from the reference beyond which a flight counts as lost \[m\] (a 1 m step is
/// a legitimate 1 m error, so this is larger).
pub const CRASH_ERROR: f64 = 3.0;

/// Which estimator feeds the controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum EstimatorKind {
    /// Perfect state (no estimator).
    Truth,
    /// Mahony attitude (IMU); a simulated flight takes position and velocity from
    /// motion capture, a replay estimates the attitude only.
    Mahony,
    /// Madgwick attitude (IMU); a simulated flight takes position and velocity from
    /// motion capture, a replay estimates the attitude only.
    Madgwick,
    /// The MEKF: a simulated flight fuses IMU + optical flow + ToF (the flow deck), a
    /// replay whatever the log has (flow + ToF, or the motion-capture poses).
    Mekf,
}

/// Everything a mission run needs besides the reference.
#[derive(Clone, Debug)]
pub struct FlightConfig {
    /// The vehicle's parameters (the controller's model).
    pub params: QuadrotorParams,
    /// Plant mass scale (model mismatch), 1 = nominal.
    pub mass_scale: f64,
    /// Plant inertia scale (model mismatch), 1 = nominal.
    pub inertia_scale: f64,
    /// Plant motor time constant \[s\] (model mismatch); `None` keeps the parameter set's.
    pub motor_tau: Option<f64>,
    /// Multiplies every sensor noise level.
    pub noise_scale: f64,
    /// Estimator feeding the controller.
    pub estimator: EstimatorKind,
    /// Seed of every sensor's noise.
    pub seed: u64,
    /// Controller gains.
    pub gains: LeeGains<f32>,
    /// Injected faults and off-nominal conditions (all off by default).
    pub faults: Faults,
}

/// Length of one optical-flow dropout \[s\] (a Monte Carlo perturbation of
/// RELIABILITY.md).
pub const FLOW_DROPOUT_S: f64 = 0.5;

/// Faults and off-nominal conditions of one flight (the Monte Carlo perturbations of
/// RELIABILITY.md), all off by default.
/// Random parts (which ToF readings are outliers) draw from the flight's seed.
#[derive(Clone, Debug, PartialEq)]
pub struct Faults {
    /// Constant IMU bias: gyro x, y, z \[rad/s\], then accelerometer x, y, z \[m/s²\] (body).
    pub imu_bias: [f64; 6],
    /// Initial attitude: tilt \[deg\] about the horizontal axis at azimuth \[deg\] from x.
    /// The estimators start at the true attitude (as after a tracked throw): this tests
    /// the controller's recovery, not the filter's alignment.
    pub init_tilt_deg: [f64; 2],
    /// Start times \[s\] of optical-flow dropouts of [`FLOW_DROPOUT_S`] each.
    pub flow_dropouts: Vec<f64>,
    /// Probability that a ToF reading is replaced by an outlier, uniform in
    /// [0, max range].
    pub tof_outlier_rate: f64,
    /// Thrust each motor delivers per commanded thrust (motor-constant error, a weak
    /// motor: 0.8 = 80 % thrust).
    pub motor_scale: [f64; 4],
}

impl Default for Faults {
    fn default() -> Self {
        Self {
            imu_bias: [0.0; 6],
            init_tilt_deg: [0.0; 2],
            flow_dropouts: Vec::new(),
            tof_outlier_rate: 0.0,
            motor_scale: [1.0; 4],
        }
    }
}

impl Faults {
    /// Checks every value is finite and in range.
    ///
    /// # Errors
    /// A message naming the bad value.
    pub fn validate(&self) -> Result<()> {
        if !self.imu_bias.iter().all(|v| v.is_finite()) {
            bail!("IMU bias must be finite");
        }
        let [tilt, az] = self.init_tilt_deg;
        if !(tilt.is_finite() && (0.0..=89.0).contains(&tilt.abs()) && az.is_finite()) {
            bail!("initial tilt must be within ±89 deg, got {tilt}");
        }
        if !self
            .flow_dropouts
            .iter()
            .all(|t| t.is_finite() && *t >= 0.0)
        {
            bail!("flow dropout start times must be ≥ 0 s");
        }
        if !(0.0..=1.0).contains(&self.tof_outlier_rate) {
            bail!(
                "ToF outlier rate must be in [0, 1], got {}",
                self.tof_outlier_rate
            );
        }
        if !self
            .motor_scale
            .iter()
            .all(|k| k.is_finite() && (0.0..=2.0).contains(k))
        {
            bail!("motor thrust scales must be in [0, 2]");
        }
        Ok(())
    }

    fn flow_lost(&self, t: f64) -> bool {
        self.flow_dropouts
            .iter()
            .any(|&s| t >= s && t < s + FLOW_DROPOUT_S)
    }
}

/// One recorded controller tick (500 Hz), SI units.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    /// Mission time \[s\].
    pub t: f64,
    /// Reference position, velocity \[m, m/s\] and yaw \[rad\].
    pub p_ref: Vector3<f64>,
    /// Reference velocity \[m/s\].
    pub v_ref: Vector3<f64>,
    /// True state.
    pub x: QuadrotorState<f64>,
    /// Estimated position \[m\].
    pub p_est: Vector3<f64>,
    /// Estimated velocity, world \[m/s\].
    pub v_est: Vector3<f64>,
    /// Estimated attitude.
    pub q_est: Quaternion<f64>,
    /// Commanded thrust \[N\] and torque \[N·m\].
    pub thrust: f64,
    /// Commanded torque \[N·m\].
    pub torque: Vector3<f64>,
    /// PWM sent to the motors.
    pub pwm: [u16; 4],
    /// True when the mixer clamped, shifted or reduced yaw.
    pub saturated: bool,
}

/// The result of one mission.
#[derive(Clone, Debug)]
pub struct Flight {
    /// Samples at the controller rate.
    pub samples: Vec<Sample>,
    /// Summary statistics.
    pub summary: Summary,
}

/// Summary of a flight.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct Summary {
    /// Tracking error (truth − reference) RMS \[m\].
    pub tracking_rms: f64,
    /// Control error (estimate − reference) RMS \[m\]: what the controller sees and
    /// closes; the difference to `tracking_rms` is the estimator's.
    pub control_rms: f64,
    /// Tracking error maximum \[m\].
    pub tracking_max: f64,
    /// Position estimation error RMS \[m\].
    pub est_pos_rms: f64,
    /// Velocity estimation error RMS \[m/s\].
    pub est_vel_rms: f64,
    /// Attitude estimation error RMS \[deg\].
    pub est_att_rms_deg: f64,
    /// Time with the mixer saturated \[s\].
    pub saturation_time: f64,
    /// Controller fault count (non-finite input, bad dt).
    pub controller_faults: u32,
    /// Measurements the estimator rejected.
    pub estimator_rejections: u64,
    /// Non-finite values sent to the motors (must be 0).
    pub nan_motor_commands: u32,
    /// Controller ticks whose state estimate (position, velocity or attitude) was not
    /// finite (must be 0).
    pub nan_estimates: u32,
    /// Why the flight counts as crashed, if it does.
    pub crash: Option<String>,
    /// Time-averaged NEES of the MEKF's 9-dof error state (p, v_body, δ) against the
    /// truth, sampled at 100 Hz (consistent filter: ≈ 9); `None` for other estimators
    /// or when the covariance was not positive definite at a sample.
    pub nees_mean: Option<f64>,
    /// Estimator samples whose covariance was not positive definite (NEES undefined).
    pub nees_undefined: u32,
}

/// The plant: the vehicle's parameters with the model mismatch applied.
fn plant_params(c: &FlightConfig) -> Result<QuadrotorParams> {
    let mut p = c.params.clone();
    for (name, v) in [
        ("mass scale", c.mass_scale),
        ("inertia scale", c.inertia_scale),
    ] {
        if !(v.is_finite() && v > 0.0) {
            bail!("{name} must be a positive number, got {v}");
        }
    }
    p.airframe.mass *= c.mass_scale;
    for row in p.airframe.inertia.iter_mut() {
        for v in row.iter_mut() {
            *v *= c.inertia_scale;
        }
    }
    if let Some(tau) = c.motor_tau {
        if !(tau.is_finite() && tau >= 0.0) {
            bail!("motor time constant must be ≥ 0 s, got {tau}");
        }
        p.motor_time_constant = tau;
    }
    p.validate().context("invalid vehicle parameters")?;
    Ok(p)
}

/// Which build of the flight code a mission flies.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum FlightCodeKind {
    /// The flight stack built for the host, called in SI units ([`HostFlightCode`]).
    #[default]
    Host,
    /// The firmware's C ABI on the host: its queue, units, rates and parameters
    /// ([`crate::firmware_abi::AbiFlightCode`]; MEKF only).
    Abi,
    /// The same C ABI calls run by the STM32F405 image under QEMU, one tick per request
    /// ([`crate::sil::SilFlightCode`]; MEKF only).
    Sil,
}

/// Flies `mission` with `config` and the host flight code ([`HostFlightCode`]); never
/// panics on bad parameters (typed error instead).
pub fn fly(mission: &Mission, config: &FlightConfig) -> Result<Flight> {
    fly_on(mission, config, FlightCodeKind::Host)
}

/// [`fly`] with the flight code `kind`.
///
/// # Errors
/// As [`fly_with`]; [`FlightCodeKind::Abi`] also refuses estimators other than the MEKF.
pub fn fly_on(mission: &Mission, config: &FlightConfig, kind: FlightCodeKind) -> Result<Flight> {
    match kind {
        FlightCodeKind::Host => fly_with(mission, config, |x0| HostFlightCode::new(config, x0)),
        FlightCodeKind::Abi => fly_with(mission, config, |x0| {
            crate::firmware_abi::AbiFlightCode::new(config, x0)
        }),
        FlightCodeKind::Sil => fly_with(mission, config, |x0| {
            crate::sil::SilFlightCode::new(config, x0, &crate::sil::SilOptions::from_env())
        }),
    }
}

/// Flies `mission` with `config`'s plant, sensors and faults, and the flight code
/// `make` builds for the initial state. The loop, per 1 kHz tick: sensors sample the
/// true state, the flight code runs on what arrived, the plant integrates one step under
/// the motor forces the last PWM encodes (scaled by the motor faults), and the flight
/// ends early when the vehicle hits the floor, flips over or leaves the reference by
/// more than [`CRASH_ERROR`].
///
/// # Errors
/// Invalid parameters or faults, or flight code that cannot start.
pub fn fly_with<F: FlightCode>(
    mission: &Mission,
    config: &FlightConfig,
    make: impl FnOnce(&QuadrotorState<f64>) -> Result<F>,
) -> Result<Flight> {
    if !(config.noise_scale.is_finite() && config.noise_scale >= 0.0) {
        bail!("noise scale must be ≥ 0, got {}", config.noise_scale);
    }
    let plant = Quadrotor::<f64>::new(&plant_params(config)?).context("invalid plant")?;
    let nominal = Quadrotor::<f64>::new(&config.params).context("invalid vehicle parameters")?;
    let faults = &config.faults;
    faults.validate()?;
    let mut sensors = Sensors::new(config)?;

    // Start hovering at the reference's start point with the motors at hover speed.
    let r0 = mission.reference(0.0);
    let mut x = plant.hover_state(r0.pos);
    x.motor_rpm = [plant.force_to_rpm(nominal.hover_force().min(plant.max_motor_force())); 4];
    let [tilt, az] = faults.init_tilt_deg.map(f64::to_radians);
    if tilt != 0.0 {
        x.attitude =
            Quaternion::from_axis_angle(&Vector3::new(az.cos(), az.sin(), 0.0), tilt) * x.attitude;
    }
    let mut code = make(&x)?;
    let mut nees = (0.0f64, 0u32);

    let mut forces = [nominal.hover_force(); 4];
    let mut samples = Vec::with_capacity((mission.duration / CTRL_DT) as usize + 2);
    let mut summary = Summary::default();

    let ticks = (mission.duration / SIM_DT).round() as u64;
    for k in 0..ticks {
        let t = k as f64 * SIM_DT;

        let sf = plant.specific_force(&x, &MotorInput::Force(forces));
        let readings = sensors.read(k, t, &x, sf, plant.gravity());
        let rf = mission.reference(t);
        let act = code.step(&readings, &rf);
        if let Some(e) = code.failure() {
            bail!("{e}");
        }
        if k % 10 == 0 {
            match code.nees(&x) {
                Some(Some(v)) => {
                    nees.0 += v;
                    nees.1 += 1;
                }
                Some(None) => summary.nees_undefined += 1,
                None => {}
            }
        }
        if let Some(a) = act {
            if !a.finite {
                summary.nan_motor_commands += 1;
            }
            forces = core::array::from_fn(|i| {
                f64::from(a.pwm[i]) / 65535.0 * THRUST_MAX * faults.motor_scale[i]
            });
            if a.saturated {
                summary.saturation_time += CTRL_DT;
            }
            samples.push(Sample {
                t,
                p_ref: rf.pos,
                v_ref: rf.vel,
                x,
                p_est: a.p_est,
                v_est: a.v_est,
                q_est: a.q_est,
                thrust: a.thrust,
                torque: a.torque,
                pwm: a.pwm,
                saturated: a.saturated,
            });
        }

        // Vehicle.
        x = match plant.step(&x, &MotorInput::Force(forces), SIM_DT, Integrator::Rk4) {
            Ok(nx) => nx,
            Err(e) => {
                summary.crash = Some(format!("simulation failed at t = {t:.3} s: {e:?}"));
                break;
            }
        };
        let err = (x.position - mission.reference(t + SIM_DT).pos).norm();
        if x.position.z() < 0.0 {
            summary.crash = Some(format!("hit the floor at t = {:.3} s", t + SIM_DT));
            break;
        }
        if x.attitude.to_rotation_matrix().data[2][2] < 0.0 {
            summary.crash = Some(format!("flipped over at t = {:.3} s", t + SIM_DT));
            break;
        }
        if !err.is_finite() || err > CRASH_ERROR {
            summary.crash = Some(format!(
                "left the reference by more than {CRASH_ERROR} m at t = {:.3} s",
                t + SIM_DT
            ));
            break;
        }
    }
    let stats = code.stats();
    summary.controller_faults = stats.controller_faults;
    summary.estimator_rejections = stats.estimator_rejections;
    if nees.1 > 0 && summary.nees_undefined == 0 {
        summary.nees_mean = Some(nees.0 / f64::from(nees.1));
    }
    finish_summary(&mut summary, &samples);
    Ok(Flight { samples, summary })
}

/// The simulated sensors of a mission at their rates, with the injected sensor faults.
struct Sensors {
    imu: Imu<f64>,
    flow: FlowSensor<f64>,
    /// The std the filter assumes for flow (the firmware's 0.2 model px), whatever the
    /// simulated noise.
    flow_std: f64,
    prev_flow_t: f64,
    tof: TofSensor<f64>,
    tof_max_range: f64,
    outlier_rng: sim::sensors::Rng,
    mocap: Mocap<f64>,
    faults: Faults,
}

impl Sensors {
    /// Each sensor draws from its own stream of the flight's seed, so that what one
    /// reads (or whether it is read) does not change the others' noise.
    fn new(config: &FlightConfig) -> Result<Self> {
        let ns = config.noise_scale;
        let seed = config.seed;
        let faults = &config.faults;
        let mut imu_p = ImuParams::default();
        imu_p.gyro_noise_density *= ns;
        imu_p.accel_noise_density *= ns;
        imu_p.gyro_bias_random_walk *= ns;
        imu_p.accel_bias_random_walk *= ns;
        for i in 0..3 {
            imu_p.gyro_initial_bias[i] += faults.imu_bias[i];
            imu_p.accel_initial_bias[i] += faults.imu_bias[3 + i];
        }
        let imu = Imu::<f64>::new(&imu_p, seed.wrapping_mul(4).wrapping_add(1))?;
        let mut flow_p = FlowParams::default();
        flow_p.noise_std *= ns;
        let flow = FlowSensor::<f64>::new(&flow_p, seed.wrapping_mul(4).wrapping_add(2))?;
        let mut tof_p = TofParams::default();
        tof_p.std_a *= ns;
        let tof = TofSensor::<f64>::new(&tof_p, seed.wrapping_mul(4).wrapping_add(3))?;
        let mut mocap_p = MocapParams::default();
        mocap_p.position_std *= ns;
        mocap_p.attitude_std *= ns;
        let mocap = Mocap::<f64>::new(&mocap_p, seed.wrapping_mul(4).wrapping_add(4))?;
        Ok(Self {
            imu,
            flow,
            flow_std: FlowParams::default().noise_std,
            prev_flow_t: 0.0,
            tof,
            tof_max_range: tof_p.max_range,
            outlier_rng: sim::sensors::Rng::new(seed ^ 0x0075_7469_6C65_7273),
            mocap,
            faults: faults.clone(),
        })
    }

    /// What arrives in tick `k` at time `t` from the true state `x` and specific force.
    fn read(
        &mut self,
        k: u64,
        t: f64,
        x: &QuadrotorState<f64>,
        sf: Vector3<f64>,
        gravity: f64,
    ) -> Readings {
        let imu = self
            .imu
            .poll(t, &sf, &x.omega)
            .map(|s| (s.gyro, s.accel, self.imu.schedule.period()));
        let mut flow = None;
        if self.flow.schedule.due(t) {
            let dt = t - self.prev_flow_t;
            self.prev_flow_t = t;
            if dt > 0.0 {
                flow = self
                    .flow
                    .sample(x, dt)
                    .filter(|_| !self.faults.flow_lost(t))
                    .map(|r| (r.dpixel, r.dt, self.flow_std));
            }
        }
        let tof = match self.tof.poll(t, x) {
            Some(TofReading::Range { distance, std }) => {
                let rate = self.faults.tof_outlier_rate;
                let d = if rate > 0.0 && self.outlier_rng.uniform() < rate {
                    self.outlier_rng.uniform() * self.tof_max_range
                } else {
                    distance
                };
                Some((d, std))
            }
            _ => None,
        };
        let mocap = self
            .mocap
            .poll(t, x)
            .map(|m| (m.position, self.mocap.schedule.period()));
        Readings {
            tick: k,
            t,
            imu,
            flow,
            tof,
            mocap,
            truth: *x,
            specific_force: sf,
            gravity,
        }
    }
}

fn finish_summary(s: &mut Summary, samples: &[Sample]) {
    let n = samples.len().max(1) as f64;
    let mut acc = [0.0f64; 5];
    for x in samples {
        let q = &x.q_est;
        if !(x.p_est.is_finite()
            && x.v_est.is_finite()
            && [q.w, q.x, q.y, q.z].iter().all(|v| v.is_finite()))
        {
            s.nan_estimates += 1;
        }
        let e = (x.x.position - x.p_ref).norm();
        acc[0] += e * e;
        s.tracking_max = s.tracking_max.max(e);
        acc[1] += (x.x.position - x.p_est).norm_squared();
        acc[4] += (x.p_est - x.p_ref).norm_squared();
        acc[2] += (x.x.velocity - x.v_est).norm_squared();
        let a = x.x.attitude.angle_to(&x.q_est).to_degrees();
        acc[3] += a * a;
    }
    s.tracking_rms = (acc[0] / n).sqrt();
    s.control_rms = (acc[4] / n).sqrt();
    s.est_pos_rms = (acc[1] / n).sqrt();
    s.est_vel_rms = (acc[2] / n).sqrt();
    s.est_att_rms_deg = (acc[3] / n).sqrt();
}
