//! One simulated mission, written the way the physics runs: vehicle, sensors,
//! estimator, controller, power distribution — at the Crazyflie's rates.
//!
//! The plant integrates in f64 (RK4, 1 kHz); the flight code (estimator, controller,
//! mixer) runs in f32 as on the STM32F405. The controller runs at 500 Hz on the 1 kHz
//! tick; the MEKF predicts at 100 Hz from the 1 kHz IMU and fuses flow (100 Hz) and ToF
//! (40 Hz) as they arrive.

use crate::scenario::Mission;
use anyhow::{bail, Context, Result};
use control::{power::THRUST_MAX, Config, LeeController, LeeGains, Mixer, Params, Reference};
use estimators::{Madgwick, Mahony, Mekf, MekfConfig};
use linalg::{Quaternion, Vector3};
use sim::sensors::{
    FlowParams, FlowSensor, Imu, ImuParams, Mocap, MocapParams, TofParams, TofReading, TofSensor,
};
use sim::{Integrator, MotorCommand, Quadrotor, QuadrotorParams, QuadrotorState};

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
    /// Mahony attitude (IMU); position and velocity from motion capture.
    Mahony,
    /// Madgwick attitude (IMU); position and velocity from motion capture.
    Madgwick,
    /// The MEKF on IMU + optical flow + ToF (the flow deck), no motion capture.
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

enum Estimator {
    Truth,
    Mahony(Mahony<f32>),
    Madgwick(Madgwick<f32>),
    Mekf(Box<Mekf<f32>>),
}

fn f32v(v: &Vector3<f64>) -> Vector3<f32> {
    Vector3::new(v[0] as f32, v[1] as f32, v[2] as f32)
}
fn f64v(v: &Vector3<f32>) -> Vector3<f64> {
    Vector3::new(v[0] as f64, v[1] as f64, v[2] as f64)
}
fn f32q(q: &Quaternion<f64>) -> Quaternion<f32> {
    Quaternion::new(q.w as f32, q.x as f32, q.y as f32, q.z as f32)
}
fn f64q(q: &Quaternion<f32>) -> Quaternion<f64> {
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
    p.mass *= c.mass_scale;
    for row in p.inertia.iter_mut() {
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

/// The controller's model of the vehicle (nominal parameters, f32).
fn controller_params(p: &QuadrotorParams) -> Params<f32> {
    let mut c = Params::crazyflie(p.mass as f32);
    c.inertia = Vector3::new(
        p.inertia[0][0] as f32,
        p.inertia[1][1] as f32,
        p.inertia[2][2] as f32,
    );
    c.gravity = p.gravity as f32;
    c.max_thrust = (4.0 * p.motor_max_thrust) as f32;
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

/// Flies `mission` with `config`; never panics on bad parameters (typed error instead).
pub fn fly(mission: &Mission, config: &FlightConfig) -> Result<Flight> {
    if !(config.noise_scale.is_finite() && config.noise_scale >= 0.0) {
        bail!("noise scale must be ≥ 0, got {}", config.noise_scale);
    }
    let plant = Quadrotor::<f64>::new(&plant_params(config)?).context("invalid plant")?;
    let nominal = Quadrotor::<f64>::new(&config.params).context("invalid vehicle parameters")?;
    let ns = config.noise_scale;
    let seed = config.seed;
    let faults = &config.faults;
    faults.validate()?;

    // Sensors.
    let mut imu_p = ImuParams::default();
    imu_p.gyro_noise_density *= ns;
    imu_p.accel_noise_density *= ns;
    imu_p.gyro_bias_random_walk *= ns;
    imu_p.accel_bias_random_walk *= ns;
    for i in 0..3 {
        imu_p.gyro_initial_bias[i] += faults.imu_bias[i];
        imu_p.accel_initial_bias[i] += faults.imu_bias[3 + i];
    }
    let mut imu = Imu::<f64>::new(&imu_p, seed.wrapping_mul(4).wrapping_add(1))?;
    let mut flow_p = FlowParams::default();
    flow_p.noise_std *= ns;
    let mut flow = FlowSensor::<f64>::new(&flow_p, seed.wrapping_mul(4).wrapping_add(2))?;
    // The filter assumes the firmware's flow std (0.2 model px), whatever the sim's noise.
    let flow_std = FlowParams::default().noise_std;
    let mut tof_p = TofParams::default();
    tof_p.std_a *= ns;
    let mut tof = TofSensor::<f64>::new(&tof_p, seed.wrapping_mul(4).wrapping_add(3))?;
    // A separate stream, so that enabling outliers does not change the other noise.
    let mut outlier_rng = sim::sensors::Rng::new(seed ^ 0x0075_7469_6C65_7273);
    let mut mocap_p = MocapParams::default();
    mocap_p.position_std *= ns;
    mocap_p.attitude_std *= ns;
    let mut mocap = Mocap::<f64>::new(&mocap_p, seed.wrapping_mul(4).wrapping_add(4))?;

    // Start hovering at the reference's start point with the motors at hover speed.
    let r0 = mission.reference(0.0);
    let mut x = plant.hover_state(r0.pos);
    x.motor_rpm = [plant.force_to_rpm(nominal.hover_force().min(plant.max_motor_force())); 4];
    let [tilt, az] = faults.init_tilt_deg.map(f64::to_radians);
    if tilt != 0.0 {
        x.attitude =
            Quaternion::from_axis_angle(&Vector3::new(az.cos(), az.sin(), 0.0), tilt) * x.attitude;
    }
    let q0 = f32q(&x.attitude);

    let mut est = match config.estimator {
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
            Mekf::new(mekf_config(), f32v(&r0.pos), q0)
                .map_err(|e| anyhow::anyhow!("cannot start the MEKF: {e:?}"))?,
        )),
    };
    let mut nees = (0.0f64, 0u32);

    let mut ctrl = LeeController::new(
        config.gains,
        controller_params(&config.params),
        Config::default(),
    );
    let mixer = Mixer::<f32>::crazyflie();
    let mut forces = [nominal.hover_force(); 4];
    let mut gyro_meas = Vector3::<f32>::zeros();
    let mut pose = (x.position, x.velocity);
    let mut samples = Vec::with_capacity((mission.duration / CTRL_DT) as usize + 2);
    let mut summary = Summary::default();
    let mut prev_flow_t = 0.0;

    let ticks = (mission.duration / SIM_DT).round() as u64;
    for k in 0..ticks {
        let t = k as f64 * SIM_DT;

        // Sensors.
        let u = MotorCommand::Force(forces);
        let sf = plant.specific_force(&x, &u);
        if let Some(s) = imu.poll(t, &sf, &x.omega) {
            gyro_meas = f32v(&s.gyro);
            let (g, a) = (f32v(&s.gyro), f32v(&s.accel));
            let dt = imu.schedule.period() as f32;
            match &mut est {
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
        if let Estimator::Mekf(m) = &mut est {
            if flow.schedule.due(t) {
                let dt = t - prev_flow_t;
                prev_flow_t = t;
                if dt > 0.0 {
                    let reading = flow.sample(&x, dt);
                    if let Some(r) = reading.filter(|_| !faults.flow_lost(t)) {
                        let _ = m.update_flow(
                            r.dpixel[0] as f32,
                            r.dpixel[1] as f32,
                            flow_std as f32,
                            r.dt as f32,
                        );
                    }
                }
            }
            if let Some(TofReading::Range { distance, std }) = tof.poll(t, &x) {
                let d = if faults.tof_outlier_rate > 0.0
                    && outlier_rng.uniform() < faults.tof_outlier_rate
                {
                    outlier_rng.uniform() * tof_p.max_range
                } else {
                    distance
                };
                let _ = m.update_tof(d as f32, (std as f32).max(1e-3));
            }
            if k % 10 == 0 {
                match mekf_nees(m, &x) {
                    Some(v) => {
                        nees.0 += v;
                        nees.1 += 1;
                    }
                    None => summary.nees_undefined += 1,
                }
            }
        } else if !matches!(est, Estimator::Truth) {
            // Attitude-only filters: position and velocity from a second-order
            // complementary filter — IMU acceleration rotated by the estimated attitude
            // predicts, motion capture corrects (gains for a 10 rad/s crossover, ζ = 1).
            let q = match &est {
                Estimator::Mahony(m) => f64q(&m.attitude()),
                Estimator::Madgwick(m) => f64q(&m.attitude()),
                _ => x.attitude,
            };
            let acc_w = q.rotate(&sf) - Vector3::new(0.0, 0.0, plant.gravity());
            pose.1 += acc_w * SIM_DT;
            pose.0 += pose.1 * SIM_DT;
            if let Some(m) = mocap.poll(t, &x) {
                let e = m.position - pose.0;
                let dt = mocap.schedule.period();
                pose.0 += e * (20.0 * dt);
                pose.1 += e * (100.0 * dt);
            }
        }

        // Controller at 500 Hz.
        if k % 2 == 0 {
            let (p_est, v_est, q_est) = match &est {
                Estimator::Truth => (f32v(&x.position), f32v(&x.velocity), f32q(&x.attitude)),
                Estimator::Mahony(m) => (f32v(&pose.0), f32v(&pose.1), m.attitude()),
                Estimator::Madgwick(m) => (f32v(&pose.0), f32v(&pose.1), m.attitude()),
                Estimator::Mekf(m) => (m.position(), m.velocity_world(), m.attitude()),
            };
            let omega = match est {
                Estimator::Truth => f32v(&x.omega),
                _ => gyro_meas,
            };
            let state = control::State {
                position: p_est,
                velocity: v_est,
                attitude: q_est,
                angular_velocity: omega,
            };
            let rf = mission.reference(t);
            let out = ctrl.step(
                &state,
                &control::Setpoint::Position(reference(&rf)),
                CTRL_DT as f32,
            );
            let cmd = mixer.distribute(out.command.thrust, &out.command.torque, None);
            if !cmd.forces.iter().all(|f| f.is_finite()) {
                summary.nan_motor_commands += 1;
            }
            forces = core::array::from_fn(|i| {
                f64::from(cmd.pwm[i]) / 65535.0 * THRUST_MAX * faults.motor_scale[i]
            });
            let last_cmd = (
                out.command.thrust as f64,
                f64v(&out.command.torque),
                cmd.pwm,
                cmd.saturated,
            );
            if cmd.saturated {
                summary.saturation_time += CTRL_DT;
            }
            samples.push(Sample {
                t,
                p_ref: rf.pos,
                v_ref: rf.vel,
                x,
                p_est: f64v(&p_est),
                v_est: f64v(&v_est),
                q_est: f64q(&q_est),
                thrust: last_cmd.0,
                torque: last_cmd.1,
                pwm: last_cmd.2,
                saturated: last_cmd.3,
            });
        }

        // Vehicle.
        x = match plant.step(&x, &MotorCommand::Force(forces), SIM_DT, Integrator::Rk4) {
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
    summary.controller_faults = ctrl.fault_count();
    if let Estimator::Mekf(m) = &est {
        let s = m.stats();
        summary.estimator_rejections = u64::from(s.gated)
            + u64::from(s.rejected_non_finite)
            + u64::from(s.rejected_out_of_range)
            + u64::from(s.rejected_numeric);
        if nees.1 > 0 && summary.nees_undefined == 0 {
            summary.nees_mean = Some(nees.0 / f64::from(nees.1));
        }
    }
    finish_summary(&mut summary, &samples);
    Ok(Flight { samples, summary })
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
