//! k-step prediction on the real flights, against two baselines on the same samples.
//!
//! Start samples: every fixed-frequency sample `i` at which a motion-capture record has
//! just arrived (in `(t[i-1], t[i]]`, so the pose is at most one log period old; it is
//! propagated over that age with the logged velocity and gyro), and whose next
//! [`tol::K_MAX`] steps are airborne with no logging gap ([`tol::MAX_STEP_S`]).
//! Start state: mocap position and attitude, on-board velocity (repeated rows removed,
//! interpolated), gyro for ω, logged rpm. Each step holds the logged rpm of its first
//! sample (zero-order hold) over the logged time step and uses RK4.
//!
//! Truth at `t[i+k]`: mocap pose interpolated across gaps ≤ [`tol::MOCAP_MAX_GAP_S`]
//! (pairs without it are left out of the position and rotation statistics), on-board
//! velocity (interpolated as above), gyro. The gyro and the velocity estimate are noisy
//! references: their noise is a floor that every predictor shares.

use crate::fit::residuals;
use crate::flight::Flight;
use crate::tolerances as tol;
use crate::SysidError;
use linalg::{Quaternion, Vector3};
use sim::{Integrator, MotorInput, Quadrotor, QuadrotorParams, QuadrotorState};

/// A predictor.
#[derive(Debug, Clone)]
pub enum Predictor {
    /// Position advances with the start velocity; velocity and ω stay; attitude is
    /// integrated with the constant start gyro.
    ConstantVelocity,
    /// The simulator's 3D model with the given parameters.
    Model {
        /// Parameters.
        params: Box<QuadrotorParams>,
        /// Exchange the rpm of these two motors (0-based) before applying them.
        swap: Option<(usize, usize)>,
        /// Replace the torque offset by the mean rotational residual of this many
        /// preceding samples (causal; data before the start only), or keep the fitted
        /// constant offset (`None`). See [`select_trim_window`].
        trim: Option<usize>,
    },
}

/// Error statistics at one horizon k.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct KErr {
    /// Sum of squared position errors \[m²\] and count.
    pub pos: (f64, usize),
    /// Sum of squared velocity errors \[(m/s)²\] and count.
    pub vel: (f64, usize),
    /// Sum of squared rotation angles \[rad²\] and count.
    pub rot: (f64, usize),
    /// Sum of squared angular-velocity errors \[(rad/s)²\] and count.
    pub omega: (f64, usize),
}

fn rmsc(s: (f64, usize)) -> f64 {
    if s.1 == 0 {
        f64::NAN
    } else {
        (s.0 / s.1 as f64).sqrt()
    }
}

impl KErr {
    /// RMS position error \[m\].
    pub fn pos_rms(&self) -> f64 {
        rmsc(self.pos)
    }
    /// RMS velocity error \[m/s\].
    pub fn vel_rms(&self) -> f64 {
        rmsc(self.vel)
    }
    /// RMS rotation error \[rad\].
    pub fn rot_rms(&self) -> f64 {
        rmsc(self.rot)
    }
    /// RMS angular-velocity error \[rad/s\].
    pub fn omega_rms(&self) -> f64 {
        rmsc(self.omega)
    }
    fn add(&mut self, o: &KErr) {
        for (a, b) in [
            (&mut self.pos, o.pos),
            (&mut self.vel, o.vel),
            (&mut self.rot, o.rot),
            (&mut self.omega, o.omega),
        ] {
            a.0 += b.0;
            a.1 += b.1;
        }
    }
}

/// Errors of one predictor, index k−1 for k = 1..=K_MAX.
pub type Curve = Vec<KErr>;

/// Merges curves (pooling over flights).
pub fn pool(curves: &[&Curve]) -> Curve {
    let mut out = vec![KErr::default(); tol::K_MAX];
    for c in curves {
        for (o, e) in out.iter_mut().zip(c.iter()) {
            o.add(e);
        }
    }
    out
}

/// Start samples of a flight.
pub fn start_samples(f: &Flight) -> Vec<(usize, usize)> {
    (1..f.len())
        .filter_map(|i| {
            let m = f.fresh_mocap(i)?;
            f.clean_window(
                i.saturating_sub(TRIM_WINDOW_MAX + tol::DIFF_HALF_WINDOW * 2),
                i + tol::K_MAX,
            )
            .then_some((i, m))
        })
        .collect()
}

/// The longest candidate trim window: every predictor uses the same start samples, so
/// each start has this much clean history.
const TRIM_WINDOW_MAX: usize = {
    let mut m = 0;
    let mut i = 0;
    while i < tol::TRIM_WINDOWS.len() {
        if tol::TRIM_WINDOWS[i] > m {
            m = tol::TRIM_WINDOWS[i];
        }
        i += 1;
    }
    m
};

/// Prefix sums of a flight's rotational residual (minus the velocity moment), from which
/// the causal trim of any window is read ([`Trim::offset`]).
struct Trim {
    /// Prefix sums of the rotational residual minus the velocity moment, and counts.
    sum: Vec<Vector3<f64>>,
    cnt: Vec<usize>,
}

impl Trim {
    fn new(f: &Flight, p: &QuadrotorParams) -> Self {
        let res = residuals(f, p, p.airframe.thrust_coefficient);
        let mut sum = vec![Vector3::zeros(); f.len() + 1];
        let mut cnt = vec![0usize; f.len() + 1];
        let mut by_i = vec![None; f.len()];
        for r in &res {
            let vm = p.velocity_moment;
            let m = Vector3::new(
                vm[0][0] * r.vb.x() + vm[0][1] * r.vb.y(),
                vm[1][0] * r.vb.x() + vm[1][1] * r.vb.y(),
                vm[2][0] * r.vb.x() + vm[2][1] * r.vb.y(),
            );
            by_i[r.i] = Some(r.torque - m);
        }
        for i in 0..f.len() {
            sum[i + 1] = sum[i] + by_i[i].unwrap_or_else(Vector3::zeros);
            cnt[i + 1] = cnt[i] + usize::from(by_i[i].is_some());
        }
        Self { sum, cnt }
    }
    /// Mean residual over the `window` samples whose ω̇ window ends before `i` (causal).
    fn offset(&self, i: usize, window: usize) -> Option<[f64; 3]> {
        let end = i.checked_sub(tol::DIFF_HALF_WINDOW)?;
        let start = end.saturating_sub(window);
        let n = self.cnt[end] - self.cnt[start];
        (n * 2 >= window).then(|| {
            let s = (self.sum[end] - self.sum[start]) * (1.0 / n as f64);
            [s.x(), s.y(), s.z()]
        })
    }
}

/// Runs a predictor from every `(sample, mocap record)` start of `starts` (from
/// [`start_samples`]); with the trim, starts without enough history are skipped.
pub fn run(f: &Flight, pred: &Predictor, starts: &[(usize, usize)]) -> Result<Curve, SysidError> {
    let trim = match pred {
        Predictor::Model {
            params,
            trim: Some(_),
            ..
        } => Some(Trim::new(f, params)),
        _ => None,
    };
    run_trimmed(f, pred, starts, trim.as_ref())
}

/// [`run`] with the flight's residual prefix sums `trim` already built (for the params
/// of `pred`; used when `pred` has a trim window).
fn run_trimmed(
    f: &Flight,
    pred: &Predictor,
    starts: &[(usize, usize)],
    trim: Option<&Trim>,
) -> Result<Curve, SysidError> {
    let mut curve = vec![KErr::default(); tol::K_MAX];
    let (model, trim, swap) = match pred {
        Predictor::ConstantVelocity => (None, None, None),
        Predictor::Model {
            params,
            swap,
            trim: w,
        } => (
            Some(Quadrotor::<f64>::new(params).map_err(|e| SysidError::Data(e.to_string()))?),
            w.and_then(|w| Some((trim?, w))),
            *swap,
        ),
    };
    for &(i, m) in starts {
        let age = f.t[i] - f.mocap_t[m];
        let p0 = f.mocap_p[m] + f.vel[i] * age;
        let q0 = f.mocap_q[m] * Quaternion::exp(&(f.gyro[i] * age));
        let x0 = QuadrotorState {
            position: p0,
            velocity: f.vel[i],
            attitude: q0,
            omega: f.gyro[i],
            motor_rpm: f.rpm[i],
        };
        let quad = match (&model, &trim, pred) {
            (Some(_), Some((tr, w)), Predictor::Model { params, .. }) => {
                let Some(off) = tr.offset(i, *w) else {
                    continue;
                };
                let p = QuadrotorParams {
                    torque_offset: off,
                    ..(**params).clone()
                };
                Some(Quadrotor::<f64>::new(&p).map_err(|e| SysidError::Data(e.to_string()))?)
            }
            (Some(q), _, _) => Some(*q),
            _ => None,
        };
        let mut x = x0;
        for k in 1..=tol::K_MAX {
            let j = i + k;
            let pred_state = if let Some(q) = &quad {
                let mut rpm = f.rpm[j - 1];
                if let Some((a, b)) = swap {
                    rpm.swap(a, b);
                }
                x = q
                    .step(
                        &x,
                        &MotorInput::Rpm(rpm),
                        f.t[j] - f.t[j - 1],
                        Integrator::Rk4,
                    )
                    .map_err(|e| {
                        SysidError::Data(format!("{}: step failed at {j}: {e:?}", f.name))
                    })?;
                x
            } else {
                let dt = f.t[j] - f.t[i];
                QuadrotorState {
                    position: x0.position + x0.velocity * dt,
                    attitude: x0.attitude * Quaternion::exp(&(x0.omega * dt)),
                    ..x0
                }
            };
            let e = &mut curve[k - 1];
            if let Some((p, q)) = f.mocap_at(f.t[j]) {
                e.pos.0 += (pred_state.position - p).norm_squared();
                e.pos.1 += 1;
                let ang = pred_state.attitude.angle_to(&q);
                e.rot.0 += ang * ang;
                e.rot.1 += 1;
            }
            e.vel.0 += (pred_state.velocity - f.vel[j]).norm_squared();
            e.vel.1 += 1;
            e.omega.0 += (pred_state.omega - f.gyro[j]).norm_squared();
            e.omega.1 += 1;
        }
    }
    Ok(curve)
}

/// The largest ratio, model over constant velocity, of the validation goals on one
/// flight: angular velocity at k = 10, rotation at k = [`tol::K_MAX`], velocity at every
/// k ≥ 2 (below 1 meets them all). NaN where any of these curves has no samples (a
/// goal that cannot be judged is not met).
pub fn goal_ratio(model: &Curve, constant_velocity: &Curve) -> f64 {
    let (m, c) = (model, constant_velocity);
    let k = tol::K_MAX - 1;
    let mut ratios = vec![
        m[9].omega_rms() / c[9].omega_rms(),
        m[k].rot_rms() / c[k].rot_rms(),
    ];
    ratios.extend((1..tol::K_MAX).map(|k| m[k].vel_rms() / c[k].vel_rms()));
    // `f64::max` would drop a NaN component
    ratios
        .into_iter()
        .try_fold(f64::NEG_INFINITY, |r, x| (!x.is_nan()).then(|| r.max(x)))
        .unwrap_or(f64::NAN)
}

/// Chooses the causal trim window on training flights only: the candidate of
/// [`tol::TRIM_WINDOWS`] with the smallest [`goal_ratio`] on its worst training flight
/// (the largest margin to the goals where one meets them; below 1 is not guaranteed),
/// with `params`. A training flight without trim start samples is left out; one whose
/// ratio cannot be judged (NaN) counts as failing. The flight being validated is never
/// among `train`. Each flight counts once,
/// whatever its length: pooling the samples instead lets the longest flight (the
/// continuously yawing one, half of all samples) choose for the others.
///
/// Why a short running window works: the torque the model misses (the offset of the
/// centre of mass from the thrust centre, and the part of the rotor-drag moment that the
/// linear velocity moment does not capture) changes with thrust and manoeuvre within a
/// fraction of a second, so a residual averaged over the last ≈ 0.1 s predicts the next
/// 20 ms better than one averaged over a second. It is a disturbance estimate in the
/// sense of a disturbance observer (Chen et al. 2016, "Disturbance-observer-based control
/// and related methods — an overview", IEEE TIE 63(2)), computed from data before the start.
pub fn select_trim_window(
    train: &[&Flight],
    params: &QuadrotorParams,
) -> Result<usize, SysidError> {
    let starts: Vec<Vec<(usize, usize)>> = train.iter().map(|f| start_samples(f)).collect();
    let train: Vec<(&Flight, &[(usize, usize)])> = (train.iter().copied())
        .zip(starts.iter().map(Vec::as_slice))
        .collect();
    select_trim_window_on(&train, params)
}

/// [`select_trim_window`] judged on the given start samples of each training flight
/// (e.g. those of its first half only) instead of all of them.
///
/// # Errors
/// No candidate can be judged on any training flight, or a prediction fails.
pub fn select_trim_window_on(
    train: &[(&Flight, &[(usize, usize)])],
    params: &QuadrotorParams,
) -> Result<usize, SysidError> {
    // The residuals and constant-velocity curves do not depend on the window: one of
    // each per flight.
    let mut prepared = Vec::with_capacity(train.len());
    for &(f, starts) in train {
        let cv = run(f, &Predictor::ConstantVelocity, starts)?;
        prepared.push((Trim::new(f, params), starts, cv));
    }
    let mut best: Option<(f64, usize)> = None;
    for &w in &tol::TRIM_WINDOWS {
        let pred = Predictor::Model {
            params: Box::new(params.clone()),
            swap: None,
            trim: Some(w),
        };
        let mut worst = f64::NEG_INFINITY;
        for (&(f, _), (trim, starts, cv)) in train.iter().zip(&prepared) {
            if starts.is_empty() {
                continue;
            }
            let r = goal_ratio(&run_trimmed(f, &pred, starts, Some(trim))?, cv);
            worst = worst.max(if r.is_nan() { f64::INFINITY } else { r });
        }
        if worst.is_finite() && best.is_none_or(|(b, _)| worst < b) {
            best = Some((worst, w));
        }
    }
    best.map(|(_, w)| w).ok_or_else(|| {
        SysidError::Data("no trim window can be judged on the training flights".into())
    })
}
