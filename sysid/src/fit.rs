//! Identification on the flight logs: hover consistency (`Σ kf rpm² ≈ m g`), the constant
//! torque offset and the velocity moment from the rotational residual
//! `J ω̇ + ω × Jω − τ_rpm = τ₀ + M [v_bx, v_by]ᵀ`, and linear drag from the force residual
//! `m a_imu − kf Σrpm² e_z = −D v_b + c` (least squares, per axis).
//!
//! The accelerometer is used for the force residual instead of differentiated velocity:
//! it measures the specific force directly (less noise). `c` (accelerometer bias and
//! unmodelled force) is fitted and reported but the simulator has no such term.
//! Inertia, arm and κ are not identified (taken from the parameter set). What the fit
//! cannot separate: a torque offset that differs between flights (battery placement)
//! is averaged over the training flights — see the leave-one-flight-out report.

use crate::flight::Flight;
use crate::lsq::{lstsq, residual_stats};
use crate::tolerances as tol;
use crate::SysidError;
use linalg::{Matrix3, Vector3};
use sim::QuadrotorParams;

/// Torque of motor speeds with a given `kf` (mixer of `sim::Quadrotor`).
pub fn rpm_torque(p: &QuadrotorParams, kf: f64, rpm: &[f64; 4]) -> Vector3<f64> {
    let f: [f64; 4] = core::array::from_fn(|i| kf * rpm[i] * rpm[i]);
    let l = p.lever();
    let k = p.airframe.torque_to_thrust;
    Vector3::new(
        l * (-f[0] - f[1] + f[2] + f[3]),
        l * (-f[0] + f[1] + f[2] - f[3]),
        k * (-f[0] + f[1] - f[2] + f[3]),
    )
}

fn inertia(p: &QuadrotorParams) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| p.airframe.inertia[i][j])
}

/// One sample of the rotational and translational residuals.
#[derive(Debug, Clone, Copy)]
pub struct Residual {
    /// Sample index.
    pub i: usize,
    /// `J ω̇ + ω × Jω − τ_rpm` \[N·m\].
    pub torque: Vector3<f64>,
    /// `m a_imu − kf Σrpm² e_z` \[N\], body frame.
    pub force: Vector3<f64>,
    /// Body-frame velocity \[m/s\] (mocap attitude, on-board velocity).
    pub vb: Vector3<f64>,
}

/// Residuals at every usable sample (airborne, ω̇ available, mocap attitude available).
pub fn residuals(f: &Flight, p: &QuadrotorParams, kf: f64) -> Vec<Residual> {
    let j = inertia(p);
    (0..f.len())
        .filter_map(|i| {
            let wd = f.omega_dot(i)?;
            let (_, q) = f.mocap_at(f.t[i])?;
            let w = f.gyro[i];
            let torque = j * wd + w.cross(&(j * w)) - rpm_torque(p, kf, &f.rpm[i]);
            let thrust: f64 = f.rpm[i].iter().map(|r| kf * r * r).sum();
            let force = f.acc[i] * p.airframe.mass - Vector3::new(0.0, 0.0, thrust);
            Some(Residual {
                i,
                torque,
                force,
                vb: q.inverse_rotate(&f.vel[i]),
            })
        })
        .collect()
}

/// Hover consistency of one flight.
#[derive(Debug, Clone, PartialEq)]
pub struct HoverCheck {
    /// Flight name.
    pub flight: String,
    /// `kf` from `m a_z = kf Σrpm²` (least squares through the origin) \[N/rpm²\].
    pub kf_flight: f64,
    /// Mean of `Σ kf_stand rpm² / (m g)` over the airborne samples.
    pub stand_thrust_ratio: f64,
    /// Airborne samples used.
    pub n: usize,
}

/// Hover consistency: how well `kf_stand` balances gravity on this flight.
pub fn hover_check(f: &Flight, p: &QuadrotorParams, kf_stand: f64) -> HoverCheck {
    let (mut sxy, mut sxx, mut ratio, mut n) = (0.0, 0.0, 0.0, 0usize);
    for i in (0..f.len()).filter(|&i| f.airborne[i]) {
        let s2: f64 = f.rpm[i].iter().map(|r| r * r).sum();
        let y = p.airframe.mass * f.acc[i].z();
        sxy += s2 * y;
        sxx += s2 * s2;
        ratio += kf_stand * s2 / (p.airframe.mass * p.airframe.gravity);
        n += 1;
    }
    HoverCheck {
        flight: f.name.clone(),
        kf_flight: if sxx > 0.0 { sxy / sxx } else { f64::NAN },
        stand_thrust_ratio: ratio / n.max(1) as f64,
        n,
    }
}

/// `kf` pooled over flights: `m a_z = kf Σrpm²` through the origin.
pub fn kf_from_flights(flights: &[&Flight], p: &QuadrotorParams) -> f64 {
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for f in flights {
        for i in (0..f.len()).filter(|&i| f.airborne[i]) {
            let s2: f64 = f.rpm[i].iter().map(|r| r * r).sum();
            sxy += s2 * p.airframe.mass * f.acc[i].z();
            sxx += s2 * s2;
        }
    }
    sxy / sxx
}

/// Identified aerodynamic terms and their fit statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct AeroFit {
    /// Names of the training flights.
    pub trained_on: Vec<String>,
    /// Thrust coefficient from the flights \[N/rpm²\].
    pub kf: f64,
    /// Constant torque offset τ₀ \[N·m\].
    pub torque_offset: [f64; 3],
    /// Velocity moment M (3×2) \[N·m/(m/s)\].
    pub velocity_moment: [[f64; 2]; 3],
    /// Linear drag as fitted (may be negative) \[N/(m/s)\].
    pub drag_raw: [f64; 3],
    /// Linear drag written to the simulator (negative values set to 0, which the
    /// simulator requires).
    pub linear_drag: [f64; 3],
    /// Force intercept c \[N\] (not in the simulator).
    pub force_bias: [f64; 3],
    /// In-sample torque residual RMS per axis [N·m]: without aero terms, with them.
    pub torque_rms: [(f64, f64); 3],
    /// In-sample force residual RMS per axis \[N\]: without, with.
    pub force_rms: [(f64, f64); 3],
    /// Samples used.
    pub n: usize,
}

impl AeroFit {
    /// The parameter set with these terms applied to `base`.
    pub fn params(&self, base: &QuadrotorParams) -> QuadrotorParams {
        QuadrotorParams {
            airframe: sim::Airframe {
                thrust_coefficient: self.kf,
                ..base.airframe
            },
            torque_offset: self.torque_offset,
            velocity_moment: self.velocity_moment,
            linear_drag: self.linear_drag,
            ..base.clone()
        }
    }
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    (s / n.max(1) as f64).sqrt()
}

/// Fits the aerodynamic terms on `flights`.
pub fn fit_aero(flights: &[&Flight], base: &QuadrotorParams) -> Result<AeroFit, SysidError> {
    let kf = kf_from_flights(flights, base);
    let res: Vec<Residual> = flights
        .iter()
        .flat_map(|f| residuals(f, base, kf))
        .collect();
    if res.len() < 100 {
        return Err(SysidError::Data(format!(
            "only {} usable samples",
            res.len()
        )));
    }
    let mut torque_offset = [0.0; 3];
    let mut velocity_moment = [[0.0; 2]; 3];
    let mut torque_rms = [(0.0, 0.0); 3];
    let rows: Vec<Vec<f64>> = res.iter().map(|r| vec![1.0, r.vb.x(), r.vb.y()]).collect();
    for ax in 0..3 {
        let y: Vec<f64> = res.iter().map(|r| r.torque[ax]).collect();
        let f = lstsq(&rows, &y)?;
        torque_offset[ax] = f.coef[0];
        velocity_moment[ax] = [f.coef[1], f.coef[2]];
        torque_rms[ax] = (rms(y.iter().copied()), f.rms);
    }
    let mut drag_raw = [0.0; 3];
    let mut force_bias = [0.0; 3];
    let mut force_rms = [(0.0, 0.0); 3];
    for ax in 0..3 {
        let rows: Vec<Vec<f64>> = res.iter().map(|r| vec![r.vb[ax], 1.0]).collect();
        let y: Vec<f64> = res.iter().map(|r| r.force[ax]).collect();
        let f = lstsq(&rows, &y)?;
        drag_raw[ax] = -f.coef[0];
        force_bias[ax] = f.coef[1];
        force_rms[ax] = (rms(y.iter().copied()), f.rms);
    }
    Ok(AeroFit {
        trained_on: flights.iter().map(|f| f.name.clone()).collect(),
        kf,
        torque_offset,
        velocity_moment,
        drag_raw,
        linear_drag: drag_raw.map(|d| d.max(0.0)),
        force_bias,
        torque_rms,
        force_rms,
        n: res.len(),
    })
}

/// Residual RMS of a fit on another flight.
#[derive(Debug, Clone, PartialEq)]
pub struct HeldOut {
    /// The held-out flight.
    pub flight: String,
    /// Torque residual RMS per axis [N·m]: no aero terms, LOO-fitted terms.
    pub torque_rms: [(f64, f64); 3],
    /// Force residual RMS per axis \[N\]: no aero terms, LOO-fitted terms (drag as written
    /// to the simulator, no intercept).
    pub force_rms: [(f64, f64); 3],
}

/// Evaluates a fit on a held-out flight.
pub fn held_out(f: &Flight, fit: &AeroFit, base: &QuadrotorParams) -> HeldOut {
    let res = residuals(f, base, fit.kf);
    let mut torque_rms = [(0.0, 0.0); 3];
    let mut force_rms = [(0.0, 0.0); 3];
    for ax in 0..3 {
        let rows: Vec<Vec<f64>> = res.iter().map(|r| vec![1.0, r.vb.x(), r.vb.y()]).collect();
        let y: Vec<f64> = res.iter().map(|r| r.torque[ax]).collect();
        let c = [
            fit.torque_offset[ax],
            fit.velocity_moment[ax][0],
            fit.velocity_moment[ax][1],
        ];
        torque_rms[ax] = (rms(y.iter().copied()), residual_stats(&rows, &y, &c).0);
        let rows: Vec<Vec<f64>> = res.iter().map(|r| vec![r.vb[ax]]).collect();
        let y: Vec<f64> = res.iter().map(|r| r.force[ax]).collect();
        force_rms[ax] = (
            rms(y.iter().copied()),
            residual_stats(&rows, &y, &[-fit.linear_drag[ax]]).0,
        );
    }
    HeldOut {
        flight: f.name.clone(),
        torque_rms,
        force_rms,
    }
}

/// Diagnostic: slope and R² of `J ω̇ + ω × Jω` regressed on `τ_rpm` (with intercept), per
/// axis. A slope of 1 means the rpm-derived torque explains the measured angular
/// acceleration at the parameter set's inertia; the slope says how much of the torque
/// variation the body actually shows.
pub fn torque_gain(f: &Flight, p: &QuadrotorParams, kf: f64) -> [(f64, f64); 3] {
    let res = residuals(f, p, kf);
    let mut out = [(f64::NAN, f64::NAN); 3];
    for (ax, o) in out.iter_mut().enumerate() {
        let tau: Vec<f64> = res
            .iter()
            .map(|r| rpm_torque(p, kf, &f.rpm[r.i])[ax])
            .collect();
        let rows: Vec<Vec<f64>> = tau.iter().map(|&t| vec![t, 1.0]).collect();
        let y: Vec<f64> = res
            .iter()
            .zip(&tau)
            .map(|(r, t)| r.torque[ax] + t)
            .collect();
        if let Ok(fit) = lstsq(&rows, &y) {
            *o = (fit.coef[0], fit.r2);
        }
    }
    out
}

/// Gyro calibration from motion capture: per axis, `Δθ_mocap = s ∫ω_gyro dt + b Δt` over
/// short windows between motion-capture records (least squares, all flights pooled).
#[derive(Debug, Clone, PartialEq)]
pub struct GyroCalibration {
    /// Scale `s` per body axis (multiply the gyro by it).
    pub scale: [f64; 3],
    /// Bias `b` per axis \[rad/s\] (in the form above: the rate the scaled gyro misses).
    pub bias: [f64; 3],
    /// Windows used.
    pub windows: usize,
    /// Total |rotation| seen per axis \[rad\]: the excitation behind each scale. An axis
    /// the flights barely turn about has a scale the data cannot pin down.
    pub excitation: [f64; 3],
    /// RMS window error per axis before → after the calibration \[rad\].
    pub rms: [(f64, f64); 3],
}

/// One window: body-frame rotation vector from motion capture, integrated gyro, length.
fn gyro_windows(f: &Flight) -> Vec<(Vector3<f64>, Vector3<f64>, f64)> {
    let mut out = Vec::new();
    let mut a = 0;
    while a + 1 < f.mocap_t.len() {
        let ta = f.mocap_t[a];
        let Some(b) =
            (a + 1..f.mocap_t.len()).find(|&b| f.mocap_t[b] - ta >= tol::GYRO_CAL_WINDOW_S.0)
        else {
            break;
        };
        let tb = f.mocap_t[b];
        if tb - ta <= tol::GYRO_CAL_WINDOW_S.1 {
            // Samples strictly inside (ta, tb) are i0..i1; the gyro is linear between
            // samples, so the trapezoid over the points ta, t[i0..i1], tb is exact for it.
            let i0 = f.t.partition_point(|&t| t <= ta);
            let i1 = f.t.partition_point(|&t| t < tb);
            if i0 > 0 && i1 < f.len() && i1 > i0 && f.clean_window(i0 - 1, i1) {
                let at = |t: f64, i: usize| {
                    let u = (t - f.t[i - 1]) / (f.t[i] - f.t[i - 1]);
                    f.gyro[i - 1] + (f.gyro[i] - f.gyro[i - 1]) * u
                };
                let pts = core::iter::once((ta, at(ta, i0)))
                    .chain((i0..i1).map(|i| (f.t[i], f.gyro[i])))
                    .chain(core::iter::once((tb, at(tb, i1))));
                let mut s = Vector3::zeros();
                let mut prev: Option<(f64, Vector3<f64>)> = None;
                for (t, w) in pts {
                    if let Some((tp, wp)) = prev {
                        s += (wp + w) * (0.5 * (t - tp));
                    }
                    prev = Some((t, w));
                }
                let rel = (f.mocap_q[a].conjugate() * f.mocap_q[b]).log();
                out.push((rel, s, tb - ta));
            }
        }
        a = b;
    }
    out
}

/// Fits the gyro calibration on the flights' motion capture ([`GyroCalibration`]).
pub fn gyro_calibration(flights: &[&Flight]) -> Result<GyroCalibration, SysidError> {
    let w: Vec<_> = flights.iter().flat_map(|f| gyro_windows(f)).collect();
    let mut scale = [1.0; 3];
    let mut bias = [0.0; 3];
    let mut excitation = [0.0; 3];
    let mut rms = [(0.0, 0.0); 3];
    for ax in 0..3 {
        let rows: Vec<Vec<f64>> = w.iter().map(|(_, g, dt)| vec![g[ax], *dt]).collect();
        let y: Vec<f64> = w.iter().map(|(r, _, _)| r[ax]).collect();
        let fit = lstsq(&rows, &y)?;
        scale[ax] = fit.coef[0];
        bias[ax] = fit.coef[1];
        excitation[ax] = w.iter().map(|(r, _, _)| r[ax].abs()).sum();
        let raw = (w
            .iter()
            .map(|(r, g, _)| (r[ax] - g[ax]).powi(2))
            .sum::<f64>()
            / w.len().max(1) as f64)
            .sqrt();
        rms[ax] = (raw, fit.rms);
    }
    Ok(GyroCalibration {
        scale,
        bias,
        windows: w.len(),
        excitation,
        rms,
    })
}

/// Accelerometer bias from motion capture: the mean of `f_imu − q_mocap⁻¹ (p̈_mocap + g e_z)`
/// per body axis over the airborne samples of all flights (`p̈` a central second
/// difference of the interpolated mocap positions over ± [`tol::ACC_BIAS_DIFF_S`]).
///
/// A MEMS accelerometer has a zero-g offset of tens of mg (the BMI088's datasheet: ± 20
/// mg typical) that the firmware does not calibrate (it measures the gyro bias and the
/// accelerometer's scale at rest, not the offset). A filter that uses the horizontal
/// specific force (the rotor drag it carries) needs it removed. What it cannot separate:
/// while the thrust is along the body z axis, which on a quadrotor it almost always is,
/// a horizontal offset looks the same as a tilt of the accelerometer against the marker
/// frame (1° ≈ 0.17 m/s²), so the bias holds for the marker frame it was fitted in.
#[derive(Debug, Clone, PartialEq)]
pub struct AccelBias {
    /// Bias per body axis \[m/s²\] (subtract it from the accelerometer).
    pub bias: [f64; 3],
    /// Samples used.
    pub n: usize,
    /// RMS of the difference per axis before → after removing the bias \[m/s²\].
    pub rms: [(f64, f64); 3],
}

/// Specific force implied by motion capture and measured by the accelerometer, body
/// frames, at every airborne sample with mocap on both sides of the difference.
fn specific_forces(f: &Flight) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    let h = tol::ACC_BIAS_DIFF_S;
    (0..f.len())
        .filter(|&i| f.airborne[i])
        .filter_map(|i| {
            let t = f.t[i];
            let (pm, _) = f.mocap_at(t - h)?;
            let (p0, q) = f.mocap_at(t)?;
            let (pp, _) = f.mocap_at(t + h)?;
            let acc = (pp - p0 * 2.0 + pm) * (1.0 / (h * h));
            let fm = q.inverse_rotate(&(acc + Vector3::new(0.0, 0.0, crate::flight::G_FW)));
            Some((fm, f.acc[i]))
        })
        .collect()
}

/// Fits the accelerometer bias on the flights' motion capture ([`AccelBias`]).
pub fn accel_bias(flights: &[&Flight]) -> Result<AccelBias, SysidError> {
    let s: Vec<_> = flights.iter().flat_map(|f| specific_forces(f)).collect();
    if s.is_empty() {
        return Err(SysidError::Data(
            "no airborne sample with motion capture for the accelerometer bias".into(),
        ));
    }
    let n = s.len() as f64;
    let mut bias = [0.0; 3];
    let mut rms = [(0.0, 0.0); 3];
    for ax in 0..3 {
        bias[ax] = s.iter().map(|(fm, fa)| fa[ax] - fm[ax]).sum::<f64>() / n;
        let sq = |b: f64| {
            s.iter()
                .map(|(fm, fa)| (fa[ax] - b - fm[ax]).powi(2))
                .sum::<f64>()
        };
        rms[ax] = ((sq(0.0) / n).sqrt(), (sq(bias[ax]) / n).sqrt());
    }
    Ok(AccelBias {
        bias,
        n: s.len(),
        rms,
    })
}
