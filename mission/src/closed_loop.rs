//! Closed loop of `control` with the `sim` quadrotor (perfect state): sim at 1 kHz,
//! controller at 500 Hz (every 2nd tick, zero-order hold), power distribution to PWM,
//! PWM back to motor forces (what the motors are asked for), RK4.
//! The controller's scalar is a parameter (f32 as flown, f64 to separate the
//! controller's rounding from its design); the closed-loop tests and figures fly it.
//! It panics on an invalid plant or a failed step: it is test support, where a
//! panic is the failure.
#![allow(clippy::expect_used)]

use control::flat::flat_attitude;
use control::{
    Config, LeeController, LeeGains, Mixer, Output, Params, Reference, Setpoint, VehicleState,
};
use linalg::{Matrix3, Quaternion, Real, Vector3};
use planning::{FlatOutput, Trajectory};
use sim::{Integrator, MotorInput, Quadrotor, QuadrotorParams, QuadrotorState};

/// Simulation step (s): the Crazyflie's 1 kHz main loop.
pub const SIM_DT: f64 = 1e-3;
/// Controller period (s): 500 Hz.
pub const CTRL_DT: f64 = 2e-3;

/// The gains rfr uses in closed loop: [`LeeGains::tuned`] (reasons in docs/control.md).
///
/// Position: kp 16 / kd 8 (ωn 4 rad/s, ζ 1) so that the model-mismatch case (10 % mass
/// error, a feed-forward error of ≈10 % of the reference acceleration) stays within
/// 5 cm; ki 10 removes the steady altitude error of the mass mismatch; its clamp
/// 0.15 m·s allows 1.5 m/s² of integral action (a 15 % mass error), and it only
/// integrates while ‖eₓ‖ ≤ 0.1 m and ‖eᵥ‖ ≤ 0.1 m/s (no charging during steps).
/// Attitude: the firmware's roll/pitch loop has a slow pole at ≈6.8 rad/s (k_R/J = 422,
/// k_Ω/J = 69), too close to the position loop; k_R 0.024 / k_Ω 0.0011 give
/// ωn ≈ 38 rad/s, ζ ≈ 0.87, still below the 50 rad/s pole of the mismatch case's 20 ms
/// motors.
pub fn tuned_gains<T: Real>() -> LeeGains<T> {
    LeeGains::tuned()
}

/// Nominal plant: the configuration of the shared flights (34.7 g).
pub fn nominal_plant() -> QuadrotorParams {
    QuadrotorParams::crazyflie21_logging()
}

/// Model mismatch of the robustness requirement: mass +10 %, inertia +20 %, 20 ms motor
/// time constant.
pub fn mismatched_plant() -> QuadrotorParams {
    let mut p = nominal_plant();
    p.airframe.mass *= 1.1;
    for row in p.airframe.inertia.iter_mut() {
        for v in row.iter_mut() {
            *v *= 1.2;
        }
    }
    p.motor_time_constant = 0.02;
    p
}

/// The controller's model: always the nominal plant.
pub fn controller_params<T: Real>() -> Params<T> {
    Params::from_airframe(&nominal_plant().airframe)
}

/// One logged control step (controller rate).
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// True state.
    pub x: QuadrotorState<f64>,
    /// Reference position (world).
    pub p_ref: Vector3<f64>,
    /// Reference velocity (world).
    pub v_ref: Vector3<f64>,
    /// Reference attitude (from flatness); for position setpoints only.
    pub r_ref: Matrix3<f64>,
    /// Reference body rates (from flatness); for position setpoints only.
    pub w_ref: Vector3<f64>,
    /// Controller output.
    pub out: Output<f64>,
    /// PWM sent.
    pub pwm: [u16; 4],
    /// Yaw scale of the mixer.
    pub yaw_scale: f64,
}

/// The closed loop. `C` is the controller's scalar (f32 or f64); the plant is f64.
#[derive(Debug)]
pub struct ClosedLoop<C: Real> {
    /// The plant.
    pub quad: Quadrotor<f64>,
    /// The controller.
    pub ctrl: LeeController<C>,
    /// The power distribution.
    pub mixer: Mixer<C>,
    /// True state.
    pub x: QuadrotorState<f64>,
    /// Time (s).
    pub t: f64,
    /// 1 kHz ticks so far.
    pub tick: u64,
    forces: [f64; 4],
    /// Log at the controller rate.
    pub log: Vec<Sample>,
    /// When set, the vehicle is pinned to this state (an obstruction holding it).
    pub pinned: Option<QuadrotorState<f64>>,
}

fn to_c<C: Real>(v: &Vector3<f64>) -> Vector3<C> {
    Vector3::new(C::from_f64(v[0]), C::from_f64(v[1]), C::from_f64(v[2]))
}
fn from_c<C: Real>(v: &Vector3<C>) -> Vector3<f64> {
    Vector3::new(v[0].to_f64(), v[1].to_f64(), v[2].to_f64())
}

/// The controller's view of the true state.
pub fn perfect_state<C: Real>(x: &QuadrotorState<f64>) -> VehicleState<C> {
    let q = x.attitude;
    VehicleState {
        position: to_c(&x.position),
        velocity: to_c(&x.velocity),
        attitude: Quaternion::new(
            C::from_f64(q.w),
            C::from_f64(q.x),
            C::from_f64(q.y),
            C::from_f64(q.z),
        ),
        angular_velocity: to_c(&x.omega),
    }
}

/// A reference from a trajectory sample (ω, ω̇ left to the controller's flatness).
pub fn reference<C: Real>(f: &FlatOutput<f64>) -> Reference<C> {
    Reference {
        position: to_c(&f.pos),
        velocity: to_c(&f.vel),
        acceleration: to_c(&f.acc),
        jerk: to_c(&f.jerk),
        snap: Some(to_c(&f.snap)),
        yaw: C::from_f64(f.yaw),
        yaw_rate: C::from_f64(f.yaw_rate),
        yaw_acceleration: C::from_f64(f.yaw_acc),
        angular_velocity: None,
        angular_acceleration: None,
    }
}

impl<C: Real> ClosedLoop<C> {
    /// Starts at `x0` with the given plant, gains and options.
    pub fn new(
        plant: &QuadrotorParams,
        gains: LeeGains<C>,
        config: Config,
        x0: QuadrotorState<f64>,
    ) -> Self {
        let quad = Quadrotor::new(plant).expect("valid plant");
        let hover = quad.hover_force();
        Self {
            quad,
            ctrl: LeeController::new(gains, controller_params(), config),
            mixer: Mixer::crazyflie(),
            x: x0,
            t: 0.0,
            tick: 0,
            forces: [hover; 4],
            log: Vec::new(),
            pinned: None,
        }
    }

    /// Hover state at `p` with the motors already at hover speed.
    pub fn hover_at(plant: &QuadrotorParams, p: Vector3<f64>) -> QuadrotorState<f64> {
        Quadrotor::<f64>::new(plant)
            .expect("valid plant")
            .hover_state(p)
    }

    /// One 1 kHz tick; the controller runs on even ticks with `setpoint(t)`.
    pub fn tick(
        &mut self,
        setpoint: &mut impl FnMut(f64) -> (Setpoint<C>, Option<FlatOutput<f64>>),
    ) {
        if self.tick % 2 == 0 {
            let (sp, flat) = setpoint(self.t);
            let s = perfect_state::<C>(&self.x);
            let out = self.ctrl.step(&s, &sp, C::from_f64(CTRL_DT));
            let cmd = self
                .mixer
                .distribute(out.command.thrust, &out.command.torque, None);
            // The motors are asked for the force the integer PWM encodes (nominal voltage).
            self.forces = cmd
                .pwm
                .map(|p| p as f64 / 65535.0 * control::power::THRUST_MAX);
            let (p_ref, v_ref, r_ref, w_ref) = match (&sp, flat) {
                (Setpoint::Position(_), Some(f)) => {
                    let fa = flat_attitude(
                        &f.acc,
                        &f.jerk,
                        Some(&f.snap),
                        f.yaw,
                        f.yaw_rate,
                        f.yaw_acc,
                        9.81,
                    );
                    let (r, w) = fa
                        .map(|a| (a.rotation, a.angular_velocity))
                        .unwrap_or((Matrix3::identity(), Vector3::zeros()));
                    (f.pos, f.vel, r, w)
                }
                _ => (
                    Vector3::zeros(),
                    Vector3::zeros(),
                    Matrix3::identity(),
                    Vector3::zeros(),
                ),
            };
            let out64 = Output {
                command: control::Command {
                    thrust: out.command.thrust.to_f64(),
                    torque: from_c(&out.command.torque),
                },
                fault: out.fault,
            };
            self.log.push(Sample {
                t: self.t,
                x: self.x,
                p_ref,
                v_ref,
                r_ref,
                w_ref,
                out: out64,
                pwm: cmd.pwm,
                yaw_scale: cmd.yaw_scale.to_f64(),
            });
        }
        self.x = self
            .quad
            .step(
                &self.x,
                &MotorInput::Force(self.forces),
                SIM_DT,
                Integrator::Rk4,
            )
            .expect("sim step");
        if let Some(p) = self.pinned {
            self.x = p;
        }
        self.t = (self.tick + 1) as f64 * SIM_DT;
        self.tick += 1;
    }

    /// Runs for `duration` seconds.
    pub fn run(
        &mut self,
        duration: f64,
        setpoint: &mut impl FnMut(f64) -> (Setpoint<C>, Option<FlatOutput<f64>>),
    ) {
        let n = (duration / SIM_DT).round() as u64;
        for _ in 0..n {
            self.tick(setpoint);
        }
    }
}

/// Result of a figure-8 run.
#[derive(Clone, Debug)]
pub struct TrackRun {
    /// Position RMS over the trajectory (m).
    pub rms: f64,
    /// Largest position error over the trajectory (m).
    pub max: f64,
    /// Log of the whole run (hover prelude included, t = 0 at trajectory start).
    pub log: Vec<Sample>,
}

/// Flies the trajectory after `prelude` seconds of hover at its start (integrators
/// settle there: a real flight takes off first), then `tail` seconds of hover at the
/// end; the RMS is over the trajectory's duration only.
pub fn fly_trajectory<C: Real>(
    traj: &Trajectory<f64, 31>,
    plant: &QuadrotorParams,
    gains: LeeGains<C>,
    config: Config,
    prelude: f64,
    tail: f64,
) -> TrackRun {
    let (p0, _) = traj.start();
    let mut cl = ClosedLoop::<C>::new(plant, gains, config, ClosedLoop::<C>::hover_at(plant, p0));
    let mut sp = |t: f64| {
        let f = traj.eval(t - prelude);
        (Setpoint::Position(reference::<C>(&f)), Some(f))
    };
    let dur = traj.duration();
    cl.run(prelude + dur + tail, &mut sp);
    let mut se = 0.0;
    let mut n = 0usize;
    let mut max = 0.0f64;
    for s in cl.log.iter_mut() {
        s.t -= prelude;
        if s.t >= 0.0 && s.t <= dur {
            let e = (s.x.position - s.p_ref).norm();
            se += e * e;
            n += 1;
            max = max.max(e);
        }
    }
    TrackRun {
        rms: (se / n.max(1) as f64).sqrt(),
        max,
        log: cl.log,
    }
}
