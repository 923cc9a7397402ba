//! Open-loop validation harness: the flatness inputs of a trajectory fed into the `sim`
//! 3D model, compared with the reference. Shared by `tests/openloop.rs` and
//! `examples/openloop.rs` (which includes this file by path).
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use linalg::{Real, Vector3};
use planning::{flat_state, FlatState, Trajectory, Vehicle};
use sim::{
    Dynamics, Integrator, MotorInput, OdeState, Quadrotor, QuadrotorParams, QuadrotorState, Tangent,
};

/// The flatness vehicle with exactly the simulator's constants.
pub fn vehicle_for<T: Real>(p: &QuadrotorParams) -> Vehicle<T> {
    Vehicle::from_airframe(&p.airframe).expect("simulator parameters are valid")
}

/// The simulator state that the flat state describes (motors at the nominal speeds).
pub fn sim_state<T: Real>(quad: &Quadrotor<T>, fs: &FlatState<T>) -> QuadrotorState<T> {
    QuadrotorState {
        position: fs.output.pos,
        velocity: fs.output.vel,
        attitude: fs.attitude(),
        omega: fs.omega,
        motor_rpm: fs.motor_forces.map(|f| quad.force_to_rpm(f)),
    }
}

/// How the motor command is applied within a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hold {
    /// RK4 with the command re-evaluated at each stage time (t, t+h/2, t+h): the
    /// continuous-time input, so errors are the integrator's own.
    Stage,
    /// `sim::step` with the command of the step start held (what a 1 kHz loop does):
    /// the input lags by dt/2 on average, a first-order error.
    ZeroOrder,
    /// `sim::step` with the command of the step midpoint held: second-order.
    ZeroOrderMid,
}

/// One sample of the error curves.
#[derive(Clone, Copy, Debug, Default)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// ‖p − p_ref‖ (m).
    pub pos: f64,
    /// ‖v − v_ref‖ (m/s).
    pub vel: f64,
    /// Rotation angle between q and q_ref (rad).
    pub rot: f64,
    /// ‖ω − ω_ref‖ (rad/s).
    pub omega: f64,
}

/// The simulated state at one step (f64, for plots).
#[derive(Clone, Copy, Debug)]
pub struct Trace {
    /// Time (s).
    pub t: f64,
    /// Position (m), velocity (m/s), body rates (rad/s).
    pub pos: [f64; 3],
    pub vel: [f64; 3],
    pub omega: [f64; 3],
    /// Attitude (w, x, y, z).
    pub attitude: [f64; 4],
}

/// Result of one open-loop run.
#[derive(Clone, Debug)]
pub struct Run {
    /// Error samples, one per step (including t = 0).
    pub samples: Vec<Sample>,
    /// The simulated states, one per step.
    pub trace: Vec<Trace>,
    /// Number of steps whose reference needed a motor force outside [0, f_max]
    /// (the simulator clamps those, so the open loop cannot follow exactly).
    pub saturated_steps: usize,
    /// Largest nominal motor force (N) and smallest.
    pub force_range: (f64, f64),
}

/// Flies `traj` open loop from its exact initial state for `duration` s with step `dt`.
pub fn run<T: Real, const MAXP: usize>(
    traj: &Trajectory<T, MAXP>,
    params: &QuadrotorParams,
    dt: f64,
    duration: f64,
    hold: Hold,
) -> Run {
    let quad = Quadrotor::<T>::new(params).expect("valid parameters");
    let vehicle = vehicle_for::<T>(params);
    let reference = |t: f64| flat_state(&vehicle, &traj.eval(T::from_f64(t)));
    let cmd = |fs: &FlatState<T>| MotorInput::Force(fs.motor_forces);
    let mut x = sim_state(&quad, &reference(0.0));
    // Never sample past `duration` (the clamped end state is hover): largest k·dt ≤ it.
    let mut n = (duration / dt).floor() as usize + 1;
    while n > 0 && n as f64 * dt > duration {
        n -= 1;
    }
    let h = T::from_f64(dt);
    let mut samples = Vec::with_capacity(n + 1);
    let mut trace = Vec::with_capacity(n + 1);
    let mut saturated_steps = 0;
    let mut force_range = (f64::NEG_INFINITY, f64::INFINITY);
    for k in 0..=n {
        let t = k as f64 * dt;
        let r = reference(t);
        samples.push(error(t, &x, &r));
        let v3 = |v: &Vector3<T>| [v[0].to_f64(), v[1].to_f64(), v[2].to_f64()];
        let q = x.attitude;
        trace.push(Trace {
            t,
            pos: v3(&x.position),
            vel: v3(&x.velocity),
            omega: v3(&x.omega),
            attitude: [q.w.to_f64(), q.x.to_f64(), q.y.to_f64(), q.z.to_f64()],
        });
        for f in r.motor_forces {
            force_range.0 = force_range.0.max(f.to_f64());
            force_range.1 = force_range.1.min(f.to_f64());
        }
        if r.flags.motor_limit {
            saturated_steps += 1;
        }
        if k == n {
            break;
        }
        x = match hold {
            Hold::ZeroOrder => quad.step(&x, &cmd(&r), h, Integrator::Rk4).expect("finite"),
            Hold::ZeroOrderMid => {
                let um = cmd(&reference(t + 0.5 * dt));
                quad.step(&x, &um, h, Integrator::Rk4).expect("finite")
            }
            Hold::Stage => {
                let um = cmd(&reference(t + 0.5 * dt));
                let ue = cmd(&reference(t + dt));
                let half = h * T::HALF;
                let k1 = quad.derivative(&x, &cmd(&r));
                let k2 = quad.derivative(&x.add_scaled(&k1, half), &um);
                let k3 = quad.derivative(&x.add_scaled(&k2, half), &um);
                let k4 = quad.derivative(&x.add_scaled(&k3, h), &ue);
                let kk = k1
                    .add_scaled(&k2, T::TWO)
                    .add_scaled(&k3, T::TWO)
                    .add_scaled(&k4, T::ONE);
                let next = x.add_scaled(&kk, h / T::from_f64(6.0)).project();
                quad.after_step(next, &ue)
            }
        };
    }
    Run {
        samples,
        trace,
        saturated_steps,
        force_range,
    }
}

fn norm64<T: Real>(v: &Vector3<T>) -> f64 {
    v.norm().to_f64()
}

fn error<T: Real>(t: f64, x: &QuadrotorState<T>, r: &FlatState<T>) -> Sample {
    Sample {
        t,
        pos: norm64(&(x.position - r.output.pos)),
        vel: norm64(&(x.velocity - r.output.vel)),
        rot: rotation_angle(&x.attitude, &r.attitude()),
        omega: norm64(&(x.omega - r.omega)),
    }
}

/// Angle of `a⁻¹ b` (rad), as `2 atan2(|vec|, |w|)`: accurate for small angles, where
/// `2 acos(a·b)` resolves only ≈ √ε (3e-8 in f64, 5e-4 in f32).
pub fn rotation_angle<T: Real>(a: &linalg::Quaternion<T>, b: &linalg::Quaternion<T>) -> f64 {
    let e = a.conjugate() * *b;
    let (w, x, y, z) = (e.w.to_f64(), e.x.to_f64(), e.y.to_f64(), e.z.to_f64());
    2.0 * (x * x + y * y + z * z).sqrt().atan2(w.abs())
}

/// Jumps of the reference state (p, v, R, ω) where one piece ends and the next starts.
/// The simulated state is continuous, so each jump becomes a persistent initial error
/// of the open loop from that time on.
#[derive(Clone, Copy, Debug)]
pub struct Jump {
    /// Time of the boundary (s).
    pub t: f64,
    /// Position jump (m).
    pub pos: f64,
    /// Velocity jump (m/s).
    pub vel: f64,
    /// Rotation jump (rad).
    pub rot: f64,
    /// Body-rate jump (rad/s).
    pub omega: f64,
}

/// The reference jumps at every piece boundary of `traj`.
pub fn boundary_jumps<T: Real, const MAXP: usize>(
    traj: &Trajectory<T, MAXP>,
    vehicle: &Vehicle<T>,
) -> Vec<Jump> {
    let mut out = Vec::new();
    let mut t = 0.0;
    for w in traj.pieces().windows(2) {
        t += w[0].duration.to_f64();
        let a = flat_state(vehicle, &w[0].eval(w[0].duration));
        let b = flat_state(vehicle, &w[1].eval(T::ZERO));
        out.push(Jump {
            t,
            pos: norm64(&(a.output.pos - b.output.pos)),
            vel: norm64(&(a.output.vel - b.output.vel)),
            rot: rotation_angle(&a.attitude(), &b.attitude()),
            omega: norm64(&(a.omega - b.omega)),
        });
    }
    out
}

/// Open-loop position drift that the reference jumps explain at time `t`: with no
/// feedback the vehicle is a chain of integrators, so an error δp stays, δv grows as
/// δv·τ, an attitude error tilts the thrust (≈ g) and grows as g·δθ·τ²/2, a rate error
/// as g·δω·τ³/6 (τ = time since the jump). Linearised, so it ignores products of
/// errors; the test allows a factor for them.
pub fn drift_bound(jumps: &[Jump], t: f64, g: f64) -> f64 {
    jumps
        .iter()
        .filter(|j| j.t <= t)
        .map(|j| {
            let tau = t - j.t;
            j.pos + j.vel * tau + g * j.rot * tau * tau / 2.0 + g * j.omega * tau.powi(3) / 6.0
        })
        .sum()
}

/// The largest error of each kind over the samples with `t ≤ until`.
pub fn max_until(samples: &[Sample], until: f64) -> Sample {
    samples
        .iter()
        .filter(|s| s.t <= until + 1e-12)
        .fold(Sample::default(), |m, s| Sample {
            t: until,
            pos: m.pos.max(s.pos),
            vel: m.vel.max(s.vel),
            rot: m.rot.max(s.rot),
            omega: m.omega.max(s.omega),
        })
}
