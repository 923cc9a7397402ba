//! Estimators in the loop of an analytic truth: no plant and no controller — smooth
//! trajectories with their attitude from differential flatness, the simulator's IMU,
//! flow, ToF and motion-capture models sampling them at the Crazyflie's rates, and the
//! estimators (f64) on those samples, scored against the truth (RMS errors, NEES).
//!
//! [`truth`] gives the trajectory; [`run_sim_with`] one seeded run of the MEKF, Mahony
//! and Madgwick on the same samples; [`nees`] and [`chi2_quantile`] the consistency
//! check. The closed loop with a plant is [`crate::flight`].

use anyhow::Result;
use estimators::Mekf;
use linalg::decomp::Cholesky;
use linalg::{Matrix3, Quaternion, Vector3, Vector9};

/// Gravity of the analytic truth \[m/s²\].
pub const G: f64 = 9.81;

/// Truth at one instant: position, world velocity, world acceleration, attitude
/// (thrust along body z: attitude from the acceleration, differential flatness with
/// yaw ψ(t)), body rate.
#[derive(Clone, Copy, Debug)]
pub struct Truth {
    /// Position \[m\].
    pub p: Vector3<f64>,
    /// Velocity, world \[m/s\].
    pub v: Vector3<f64>,
    /// Acceleration, world \[m/s²\].
    pub a: Vector3<f64>,
    /// Attitude, body → world.
    pub q: Quaternion<f64>,
    /// Body rate \[rad/s\].
    pub omega: Vector3<f64>,
}

impl Truth {
    /// Specific force in the body frame (what a thrust-only vehicle's IMU measures).
    pub fn specific_force(&self) -> Vector3<f64> {
        self.q.inverse_rotate(&(self.a + Vector3::new(0.0, 0.0, G)))
    }
    /// Velocity in the body frame \[m/s\].
    pub fn velocity_body(&self) -> Vector3<f64> {
        self.q.inverse_rotate(&self.v)
    }
    /// As the simulator's state (what its flow, ToF and mocap models read; motors at
    /// rest).
    pub fn sim_state(&self) -> sim::QuadrotorState<f64> {
        sim::QuadrotorState {
            position: self.p,
            velocity: self.v,
            attitude: self.q,
            omega: self.omega,
            motor_rpm: [0.0; 4],
        }
    }
}

/// Smooth analytic trajectories.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Trajectory {
    /// Hover at 1 m.
    Hover,
    /// Figure-8 (Lissajous 1:2) at 1 m, 2 m × 0.5 m, period 7 s, ±0.3 rad yaw swing,
    /// ±0.1 m height wave, starting from rest (smooth envelope, τ = 1.5 s): speeds up to
    /// ≈0.9 m/s, tilts up to ≈5°.
    Figure8,
}

fn pva(tr: Trajectory, t: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>, f64) {
    match tr {
        Trajectory::Hover => (
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::zeros(),
            Vector3::zeros(),
            0.0,
        ),
        Trajectory::Figure8 => {
            // Envelope A(t) = 1 − exp(−(t/τ)²) starts the motion from rest (A = A' = 0).
            let tau = 1.5;
            let e = (-(t / tau).powi(2)).exp();
            let (a0, a1, a2) = (
                1.0 - e,
                2.0 * t / (tau * tau) * e,
                (2.0 / (tau * tau) - 4.0 * t * t / tau.powi(4)) * e,
            );
            let w = 2.0 * std::f64::consts::PI / 7.0;
            // Base curves (value, 1st, 2nd derivative) and the product rule with A.
            let base = |amp: f64, k: f64| {
                let (s, c) = (k * w * t).sin_cos();
                (amp * s, amp * k * w * c, -amp * (k * w).powi(2) * s)
            };
            let env = |(f, f1, f2): (f64, f64, f64)| {
                (a0 * f, a1 * f + a0 * f1, a2 * f + 2.0 * a1 * f1 + a0 * f2)
            };
            let x = env(base(1.0, 1.0));
            let y = env(base(0.25, 2.0));
            let z = env(base(0.1, 1.0));
            let yaw = env(base(0.3, 1.0)).0;
            (
                Vector3::new(x.0, y.0, 1.0 + z.0),
                Vector3::new(x.1, y.1, z.1),
                Vector3::new(x.2, y.2, z.2),
                yaw,
            )
        }
    }
}

fn attitude(a: &Vector3<f64>, yaw: f64) -> Matrix3<f64> {
    let zb = (*a + Vector3::new(0.0, 0.0, G)).normalize();
    let xc = Vector3::new(yaw.cos(), yaw.sin(), 0.0);
    let yb = zb.cross(&xc).normalize();
    let xb = yb.cross(&zb);
    Matrix3::from_cols([xb.to_array(), yb.to_array(), zb.to_array()])
}

/// The truth of `tr` at time `t` \[s\] (ω by a central difference of the attitude).
pub fn truth(tr: Trajectory, t: f64) -> Truth {
    let (p, v, a, yaw) = pva(tr, t);
    let r = attitude(&a, yaw);
    // ω = vee(Rᵀ Ṙ) with a central difference (h = 1e-5: error ≈ 1e-10 rad/s).
    let h = 1e-5;
    let (_, _, a1, y1) = pva(tr, t + h);
    let (_, _, a0, y0) = pva(tr, t - h);
    let rd = (attitude(&a1, y1) - attitude(&a0, y0)) * (0.5 / h);
    let om = r.transpose() * rd;
    let omega = Vector3::new(
        0.5 * (om[(2, 1)] - om[(1, 2)]),
        0.5 * (om[(0, 2)] - om[(2, 0)]),
        0.5 * (om[(1, 0)] - om[(0, 1)]),
    );
    Truth {
        p,
        v,
        a,
        q: Quaternion::from_rotation_matrix(&r),
        omega,
    }
}

/// Error state (p, v_body, δ) of the filter relative to the truth, with
/// `q_true = q̂ ⊗ exp(δ)`.
pub fn error_state(f: &Mekf<f64>, t: &Truth) -> Vector9<f64> {
    let mut e = Vector9::zeros();
    e.set_fixed_rows::<3, 0>(&(t.p - f.position()));
    e.set_fixed_rows::<3, 3>(&(t.velocity_body() - f.velocity_body()));
    let dq = f.attitude().conjugate() * t.q;
    e.set_fixed_rows::<3, 6>(&dq.log());
    e
}

/// Normalised estimation error squared `eᵀ P⁻¹ e`; `None` when P is not positive
/// definite.
pub fn nees(f: &Mekf<f64>, t: &Truth) -> Option<f64> {
    let e = error_state(f, t);
    let c = Cholesky::new(f.covariance())?;
    Some(e.dot(&c.solve(&e)))
}

/// χ² quantile by the Wilson–Hilferty approximation (Wilson & Hilferty 1931; relative
/// error < 1e-3 for k ≥ 30). `z` is the standard normal quantile.
pub fn chi2_quantile(k: f64, z: f64) -> f64 {
    let a = 2.0 / (9.0 * k);
    k * (1.0 - a + z * a.sqrt()).powi(3)
}

/// Flow noise of the simulated PMW3901 in model pixels. The firmware's std is 2 *raw
/// counts* (`motion.std` in the logs), i.e. 0.2 model pixels after `FLOW_RESOLUTION`
/// (the simulator's default of 2 treats it as model pixels, 10× too noisy). On the real
/// flight `crazyflie/mekf/fr00` the residual between the logged flow and the flow
/// predicted from the on-board estimate is 0.19 px (x) and 0.18 px (y), consistent.
pub const FLOW_NOISE_PX: f64 = 0.2;

/// Motion-capture position noise given to the filter: the simulator's 1 mm.
pub const MOCAP_STD: f64 = 1e-3;

/// Result of one simulated run.
#[derive(Clone, Copy, Debug, Default)]
pub struct RunResult {
    /// MEKF position error RMS \[m\] (sampled at 100 Hz).
    pub pos_rms: f64,
    /// MEKF body-velocity error RMS \[m/s\].
    pub vel_rms: f64,
    /// MEKF attitude error RMS \[deg\].
    pub att_rms_deg: f64,
    /// Time-averaged NEES of the MEKF's 9-dof error state.
    pub nees_mean: f64,
    /// Mahony attitude error RMS \[deg\].
    pub mahony_att_rms_deg: f64,
    /// Madgwick attitude error RMS \[deg\].
    pub madgwick_att_rms_deg: f64,
    /// Scalar measurements the MEKF fused.
    pub fused: u32,
}

/// Initial error std of the simulated vehicle (position m, velocity m/s, attitude rad):
/// at rest after its on-ground alignment (see [`sim_config`]).
pub const SIM_INITIAL_ERROR_STD: (f64, f64, f64) = (0.01, 0.002, 0.003);

/// The filter configuration used against the simulator: the firmware's structure with
/// process noise matched to the simulated BMI088 (white noise plus bias drift:
/// σ_acc = 0.0017 m/s²/√Hz / √(10 ms) ≈ 0.017 → 0.02; gyro 2.4e-4 rad/s/√Hz / √(10 ms)
/// plus the bias walk → 0.005), and an initial covariance that matches the sampled
/// initial error of a vehicle that starts at rest after its on-ground alignment
/// (velocity 2 mm/s, attitude 0.003 rad, position 1 cm). Horizontal position and yaw are
/// unobservable with flow + ToF: the firmware's 100 m prior would make NEES meaningless,
/// and any initial velocity error integrates straight into the position error.
pub fn sim_config() -> estimators::MekfConfig<f64> {
    let (p, v, a) = SIM_INITIAL_ERROR_STD;
    estimators::MekfConfig {
        proc_noise_acc_xy: 0.02,
        proc_noise_acc_z: 0.02,
        meas_noise_gyro_roll_pitch: 0.005,
        meas_noise_gyro_yaw: 0.005,
        init_std_xy: p,
        init_std_z: p,
        init_std_vel: v,
        init_std_roll_pitch: a,
        init_std_yaw: a,
        ..Default::default()
    }
}

/// What the simulated world looks like beside the trajectory: sensor noise and the
/// initial error. [`Default`] is the Crazyflie: the BMI088 model of `sim`, 0.2 px flow,
/// an initial error drawn from the filter's initial covariance.
#[derive(Clone, Debug)]
pub struct SimSetup {
    /// The IMU model.
    pub imu: sim::sensors::ImuParams,
    /// Flow noise \[model px\], simulated and assumed by the filter.
    pub flow_noise_px: f64,
    /// Initial error std (position, velocity, attitude) instead of the filter's own
    /// initial std; `None`: drawn from the filter's initial covariance.
    pub init_error_std: Option<(f64, f64, f64)>,
}

impl Default for SimSetup {
    fn default() -> Self {
        Self {
            imu: sim::sensors::ImuParams::default(),
            flow_noise_px: FLOW_NOISE_PX,
            init_error_std: None,
        }
    }
}

/// [`run_sim_with`] in the default [`SimSetup`].
///
/// # Errors
/// As [`run_sim_with`].
pub fn run_sim(
    tr: Trajectory,
    seed: u64,
    config: estimators::MekfConfig<f64>,
    duration: f64,
    with_mocap: bool,
) -> Result<RunResult> {
    run_sim_with(tr, seed, config, duration, with_mocap, &SimSetup::default())
}

/// Flies the analytic trajectory for `duration` s with the simulator's IMU (1 kHz),
/// flow (100 Hz) and ToF (40 Hz) models; MEKF, Mahony and Madgwick on the same
/// samples. The initial filter error is drawn from the initial covariance (or
/// `setup.init_error_std`).
///
/// # Errors
/// A sensor model or an estimator refused its parameters or a sample.
pub fn run_sim_with(
    tr: Trajectory,
    seed: u64,
    config: estimators::MekfConfig<f64>,
    duration: f64,
    with_mocap: bool,
    setup: &SimSetup,
) -> Result<RunResult> {
    use sim::sensors::{
        FlowParams, FlowSensor, Imu, Mocap, MocapParams, Rng, TofParams, TofReading, TofSensor,
    };
    let mocap_params = MocapParams::default();
    let mut mocap = Mocap::<f64>::new(&mocap_params, 3 * seed + 4)?;
    let mut imu = Imu::<f64>::new(&setup.imu, 3 * seed + 1)?;
    let flow_params = FlowParams {
        noise_std: setup.flow_noise_px,
        ..FlowParams::default()
    };
    let mut flow = FlowSensor::<f64>::new(&flow_params, 3 * seed + 2)?;
    let mut tof = TofSensor::<f64>::new(&TofParams::default(), 3 * seed + 3)?;
    let mut rng = Rng::new(1000 + seed);
    let t0 = truth(tr, 0.0);
    let c = &config;
    let (sxy, sz, sv, srp, syaw) = match setup.init_error_std {
        Some((p, v, a)) => (p, p, v, a, a),
        None => (
            c.init_std_xy,
            c.init_std_z,
            c.init_std_vel,
            c.init_std_roll_pitch,
            c.init_std_yaw,
        ),
    };
    let ep = Vector3::new(rng.gaussian(sxy), rng.gaussian(sxy), rng.gaussian(sz));
    let ev = rng.gaussian3(sv);
    let ea = Vector3::new(rng.gaussian(srp), rng.gaussian(srp), rng.gaussian(syaw));
    let q0 = t0.q * Quaternion::exp(&(-ea));
    let mut f = Mekf::new(config, t0.p - ep, q0).map_err(refused("MEKF"))?;
    f.set_velocity_body(&(t0.velocity_body() - ev))
        .map_err(refused("MEKF velocity"))?;
    let mut mahony = estimators::Mahony::<f64>::default();
    mahony.set_attitude(q0).map_err(refused("Mahony"))?;
    let mut madgwick = estimators::Madgwick::<f64>::default();
    madgwick.set_attitude(q0).map_err(refused("Madgwick"))?;
    let dt = 0.001;
    let n = (duration / dt).round() as usize;
    let (mut pr, mut vr, mut ar, mut mr, mgr) = (
        Rms::default(),
        Rms::default(),
        Rms::default(),
        Rms::default(),
        &mut Rms::default(),
    );
    let (mut nees_sum, mut nees_n) = (0.0, 0usize);
    for k in 1..=n {
        let t = k as f64 * dt;
        let tr_k = truth(tr, t);
        let s = imu.sample(&tr_k.specific_force(), &tr_k.omega);
        f.add_imu(&s.gyro, &s.accel, dt)
            .map_err(refused("MEKF IMU sample"))?;
        mahony
            .update(&s.gyro, &s.accel, dt)
            .map_err(refused("Mahony IMU sample"))?;
        madgwick
            .update(&s.gyro, &s.accel, dt)
            .map_err(refused("Madgwick IMU sample"))?;
        let st = tr_k.sim_state();
        if let Some(r) = flow.poll(t, &st) {
            f.update_flow(r.dpixel[0], r.dpixel[1], setup.flow_noise_px, r.dt);
        }
        if let Some(TofReading::Range { distance, std }) = tof.poll(t, &st) {
            f.update_tof(distance, std);
        }
        if with_mocap {
            if let Some(m) = mocap.poll(t, &st) {
                f.update_position(&m.position, MOCAP_STD);
            }
        }
        // One attitude reset per 1 kHz tick, after its updates (as the firmware).
        f.finalize();
        if k % 10 == 0 {
            let e = error_state(&f, &tr_k);
            pr.add(e.fixed_rows::<3, 0>().norm_squared());
            vr.add(e.fixed_rows::<3, 3>().norm_squared());
            ar.add(e.fixed_rows::<3, 6>().norm_squared());
            mr.add(mahony.attitude().angle_to(&tr_k.q).powi(2));
            mgr.add(madgwick.attitude().angle_to(&tr_k.q).powi(2));
            nees_sum += nees(&f, &tr_k)
                .ok_or_else(|| anyhow::anyhow!("MEKF covariance not positive definite"))?;
            nees_n += 1;
        }
    }
    Ok(RunResult {
        pos_rms: pr.get(),
        vel_rms: vr.get(),
        att_rms_deg: ar.get().to_degrees(),
        nees_mean: nees_sum / nees_n as f64,
        mahony_att_rms_deg: mr.get().to_degrees(),
        madgwick_att_rms_deg: mgr.get().to_degrees(),
        fused: f.stats().fused,
    })
}

/// An estimator's refusal as an error.
fn refused<E: core::fmt::Debug>(what: &'static str) -> impl Fn(E) -> anyhow::Error {
    move |e| anyhow::anyhow!("{what} refused: {e:?}")
}

/// Root-mean-square accumulator.
#[derive(Default, Clone, Copy, Debug)]
struct Rms {
    sum: f64,
    n: usize,
}
impl Rms {
    fn add(&mut self, sq: f64) {
        self.sum += sq;
        self.n += 1;
    }
    fn get(&self) -> f64 {
        if self.n == 0 {
            f64::NAN
        } else {
            (self.sum / self.n as f64).sqrt()
        }
    }
}
