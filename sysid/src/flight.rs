//! One shared flight, prepared for identification and validation: SI units, the
//! documented defects handled (broken rpm channel reconstructed from PWM, repeated
//! estimator rows removed before interpolation, motion capture interpolated only
//! across short gaps, steps across logging gaps flagged).
//!
//! What it cannot do: correct clock offsets between the on-board log and motion
//! capture (the pose is time-stamped on arrival), or fill gaps.

use crate::lsq::lstsq;
use crate::tolerances as tol;
use crate::SysidError;
use flightlog::{Event, Log};
use linalg::{Quaternion, Vector3};
use std::path::Path;

/// Firmware gravity constant used to convert accelerometer G to m/s²
/// (crazyflie-firmware `GRAVITY_MAGNITUDE`).
pub const G_FW: f64 = 9.81;

/// Reconstruction of a broken rpm channel from its PWM.
#[derive(Debug, Clone, PartialEq)]
pub struct RpmRepair {
    /// Motor index 0..3 whose rpm was replaced.
    pub motor: usize,
    /// Samples in which the channel read 0 while the vehicle was airborne.
    pub zero_samples: usize,
    /// `rpm = c0 + c1 p̄ + c2 p̄₂`, where `p̄` and `p̄₂` are `p = pwm/65535` and `p²`
    /// passed through the first-order lag of [`RpmRepair::time_constant`]; fitted on the
    /// other motors.
    pub coef: [f64; 3],
    /// Time constant of the PWM → rpm lag \[s\], chosen on the other motors from
    /// [`tol::MOTOR_LAG_GRID_S`] (0 is the static map).
    pub time_constant: f64,
    /// RMS residual of that map on the other motors \[rpm\].
    pub rms: f64,
}

/// A prepared flight.
#[derive(Debug, Clone)]
pub struct Flight {
    /// Name (file name).
    pub name: String,
    /// Time of each fixed-frequency sample \[s\] since the first one.
    pub t: Vec<f64>,
    /// Gyro, body frame \[rad/s\].
    pub gyro: Vec<Vector3<f64>>,
    /// Accelerometer (specific force), body frame \[m/s²\].
    pub acc: Vec<Vector3<f64>>,
    /// Motor speeds M1..M4 \[rpm\] (a broken channel reconstructed, see `repair`).
    pub rpm: Vec<[f64; 4]>,
    /// Motor PWM 0..65535.
    pub pwm: Vec<[f64; 4]>,
    /// Battery voltage \[V\].
    pub vbat: Vec<f64>,
    /// On-board velocity estimate, world frame \[m/s\], with repeated rows removed and
    /// linearly interpolated to each sample time.
    pub vel: Vec<Vector3<f64>>,
    /// On-board height estimate \[m\].
    pub est_z: Vec<f64>,
    /// True where the vehicle is flying (all motors above the idle speed, height above
    /// the ground-effect band) — see [`tol::AIRBORNE_MIN_RPM`], [`tol::AIRBORNE_MIN_Z`].
    pub airborne: Vec<bool>,
    /// Motion-capture times \[s\] (same clock as `t`).
    pub mocap_t: Vec<f64>,
    /// Motion-capture positions \[m\].
    pub mocap_p: Vec<Vector3<f64>>,
    /// Motion-capture attitudes (body → world).
    pub mocap_q: Vec<Quaternion<f64>>,
    /// Broken rpm channel that was reconstructed, if any.
    pub repair: Option<RpmRepair>,
}

fn cols<'a>(ev: &'a Event, names: &[&str]) -> Result<Vec<&'a [f64]>, SysidError> {
    names
        .iter()
        .map(|n| ev.get(n).map_err(SysidError::from))
        .collect()
}

impl Flight {
    /// Loads and prepares a shared flight log.
    pub fn load(path: &Path) -> Result<Self, SysidError> {
        let log = Log::from_file(path)?;
        let name = path.file_name().map_or_else(
            || "flight".to_string(),
            |s| s.to_string_lossy().into_owned(),
        );
        Self::from_log(&name, &log)
    }

    /// Midpoint of the sample times \[s\].
    pub fn mid_time(&self) -> f64 {
        match (self.t.first(), self.t.last()) {
            (Some(a), Some(b)) => 0.5 * (a + b),
            _ => 0.0,
        }
    }

    /// The flight before its [`Self::mid_time`]: samples and motion capture (the rpm
    /// repair, if any, stays the whole flight's).
    pub fn first_half(&self) -> Self {
        let mid = self.mid_time();
        let n = self.t.partition_point(|&t| t < mid);
        let m = self.mocap_t.partition_point(|&t| t < mid);
        let mut g = self.clone();
        g.t.truncate(n);
        g.gyro.truncate(n);
        g.acc.truncate(n);
        g.rpm.truncate(n);
        g.pwm.truncate(n);
        g.vbat.truncate(n);
        g.vel.truncate(n);
        g.est_z.truncate(n);
        g.airborne.truncate(n);
        g.mocap_t.truncate(m);
        g.mocap_p.truncate(m);
        g.mocap_q.truncate(m);
        g
    }

    /// Prepares a parsed log.
    pub fn from_log(name: &str, log: &Log) -> Result<Self, SysidError> {
        let ff = log.get_event("fixedFrequency")?;
        let pose = log.get_event("estPose")?;
        let n = ff.len();
        if n < 100 || pose.len() < 10 {
            return Err(SysidError::Data(format!(
                "{name}: too few samples ({n} / {})",
                pose.len()
            )));
        }
        let t0 = ff.timestamps[0];
        let t = ff.times_s(t0);
        let g = cols(ff, &["gyro.x", "gyro.y", "gyro.z"])?;
        let a = cols(ff, &["acc.x", "acc.y", "acc.z"])?;
        let r = cols(ff, &["rpm.m1", "rpm.m2", "rpm.m3", "rpm.m4"])?;
        let p = cols(
            ff,
            &["pwm.m1_pwm", "pwm.m2_pwm", "pwm.m3_pwm", "pwm.m4_pwm"],
        )?;
        let v = cols(
            ff,
            &["stateEstimate.vx", "stateEstimate.vy", "stateEstimate.vz"],
        )?;
        let z = ff.get("stateEstimate.z")?;
        let vbat = ff.get("pm.vbatMV")?.iter().map(|v| v * 1e-3).collect();
        let d2r = std::f64::consts::PI / 180.0;
        let gyro = (0..n)
            .map(|i| Vector3::new(g[0][i], g[1][i], g[2][i]) * d2r)
            .collect();
        let acc = (0..n)
            .map(|i| Vector3::new(a[0][i], a[1][i], a[2][i]) * G_FW)
            .collect();
        let mut rpm: Vec<[f64; 4]> = (0..n)
            .map(|i| [r[0][i], r[1][i], r[2][i], r[3][i]])
            .collect();
        let pwm: Vec<[f64; 4]> = (0..n)
            .map(|i| [p[0][i], p[1][i], p[2][i], p[3][i]])
            .collect();
        let vel = dedup_interpolate(&t, &v);
        let est_z = z.to_vec();

        let repair = repair_rpm(&mut rpm, &pwm, &est_z, &t)?;
        let airborne = (0..n)
            .map(|i| {
                rpm[i].iter().all(|&w| w > tol::AIRBORNE_MIN_RPM) && est_z[i] > tol::AIRBORNE_MIN_Z
            })
            .collect();

        let pc = cols(pose, &["locSrv.x", "locSrv.y", "locSrv.z"])?;
        let qc = cols(pose, &["locSrv.qw", "locSrv.qx", "locSrv.qy", "locSrv.qz"])?;
        let mut mocap_t = Vec::new();
        let mut mocap_p: Vec<Vector3<f64>> = Vec::new();
        let mut mocap_q: Vec<Quaternion<f64>> = Vec::new();
        for (k, &ts) in pose.timestamps.iter().enumerate() {
            let tk = (ts as f64 - t0 as f64) * 1e-6;
            let q = Quaternion::new(qc[0][k], qc[1][k], qc[2][k], qc[3][k]);
            let Some(q) = q.try_normalize() else { continue };
            let pk = Vector3::new(pc[0][k], pc[1][k], pc[2][k]);
            // Records with the same timestamp (bursts): keep the last one.
            if mocap_t.last().is_some_and(|&l: &f64| tk <= l) {
                if let (Some(lp), Some(lq)) = (mocap_p.last_mut(), mocap_q.last_mut()) {
                    *lp = pk;
                    *lq = q;
                }
                continue;
            }
            mocap_t.push(tk);
            mocap_p.push(pk);
            mocap_q.push(q);
        }
        Ok(Self {
            name: name.to_string(),
            t,
            gyro,
            acc,
            rpm,
            pwm,
            vbat,
            vel,
            est_z,
            airborne,
            mocap_t,
            mocap_p,
            mocap_q,
            repair,
        })
    }

    /// Number of fixed-frequency samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Motion-capture pose at time `t`, interpolated (linear / slerp) between the two
    /// bracketing records when they are at most [`tol::MOCAP_MAX_GAP_S`] apart.
    pub fn mocap_at(&self, t: f64) -> Option<(Vector3<f64>, Quaternion<f64>)> {
        let k = self.mocap_t.partition_point(|&x| x <= t);
        if k == 0 || k >= self.mocap_t.len() {
            return None;
        }
        let (ta, tb) = (self.mocap_t[k - 1], self.mocap_t[k]);
        if tb - ta > tol::MOCAP_MAX_GAP_S {
            return None;
        }
        let s = (t - ta) / (tb - ta);
        let p = self.mocap_p[k - 1] + (self.mocap_p[k] - self.mocap_p[k - 1]) * s;
        let q = self.mocap_q[k - 1].slerp(&self.mocap_q[k], s);
        Some((p, q))
    }

    /// Index of the newest motion-capture record that arrived in `(t[i-1], t[i]]`.
    pub fn fresh_mocap(&self, i: usize) -> Option<usize> {
        let (lo, hi) = (*self.t.get(i.checked_sub(1)?)?, *self.t.get(i)?);
        let k = self.mocap_t.partition_point(|&x| x <= hi);
        let k = k.checked_sub(1)?;
        (self.mocap_t[k] > lo).then_some(k)
    }

    /// True when samples `i..=j` contain no step longer than [`tol::MAX_STEP_S`] and are
    /// all airborne.
    pub fn clean_window(&self, i: usize, j: usize) -> bool {
        j < self.len()
            && (i..=j).all(|k| self.airborne[k])
            && (i..j).all(|k| self.t[k + 1] - self.t[k] <= tol::MAX_STEP_S)
    }

    /// Angular acceleration at sample `i` [rad/s²]: slope of a local quadratic
    /// least-squares fit of the gyro over ±[`tol::DIFF_HALF_WINDOW`] samples on the
    /// actual time stamps (a Savitzky–Golay derivative for non-uniform sampling;
    /// Savitzky & Golay 1964). `None` near gaps or the ends.
    pub fn omega_dot(&self, i: usize) -> Option<Vector3<f64>> {
        let h = tol::DIFF_HALF_WINDOW;
        let (a, b) = (i.checked_sub(h)?, i + h);
        if !self.clean_window(a, b) {
            return None;
        }
        let rows: Vec<Vec<f64>> = (a..=b)
            .map(|k| {
                let d = self.t[k] - self.t[i];
                vec![1.0, d, d * d]
            })
            .collect();
        let mut out = Vector3::zeros();
        for ax in 0..3 {
            let y: Vec<f64> = (a..=b).map(|k| self.gyro[k][ax]).collect();
            out[ax] = lstsq(&rows, &y).ok()?.coef[1];
        }
        Some(out)
    }
}

/// Removes repeated rows (value equal to the previous row in all three components) and
/// interpolates the remaining fresh rows linearly to every sample time.
fn dedup_interpolate(t: &[f64], v: &[&[f64]]) -> Vec<Vector3<f64>> {
    let n = t.len();
    let mut fresh: Vec<usize> = Vec::new();
    for i in 0..n {
        let same = i > 0 && (0..3).all(|c| v[c][i] == v[c][i - 1]);
        if !same {
            fresh.push(i);
        }
    }
    let at = |i: usize| Vector3::new(v[0][i], v[1][i], v[2][i]);
    let mut out = Vec::with_capacity(n);
    let mut k = 0usize;
    for i in 0..n {
        while k + 1 < fresh.len() && fresh[k + 1] <= i {
            k += 1;
        }
        let a = fresh[k];
        match fresh.get(k + 1) {
            Some(&b) if a <= i => {
                let s = (t[i] - t[a]) / (t[b] - t[a]);
                out.push(at(a) + (at(b) - at(a)) * s);
            }
            _ => out.push(at(a)),
        }
    }
    out
}

/// First-order lag `y' = (x − y)/τ` of a sampled signal (exact for a step held over each
/// sample interval); `τ = 0` passes `x` through.
fn lag(x: &[f64], t: &[f64], tau: f64) -> Vec<f64> {
    let mut y = Vec::with_capacity(x.len());
    let mut prev = x.first().copied().unwrap_or(0.0);
    for (i, &xi) in x.iter().enumerate() {
        if tau > 0.0 && i > 0 {
            let a = 1.0 - (-(t[i] - t[i - 1]).max(0.0) / tau).exp();
            prev += a * (xi - prev);
        } else {
            prev = xi;
        }
        y.push(prev);
    }
    y
}

/// Detects an rpm channel that reads 0 while the vehicle flies (more than
/// [`tol::BROKEN_RPM_FRACTION`] of the airborne samples) and replaces it by a PWM → rpm
/// map fitted on the other motors of the same flight.
///
/// The map includes the motor's first-order response (rotor speed follows the PWM with
/// the time constant of the motor and propeller inertia; Förster 2015, "System
/// identification of the Crazyflie 2.0 nano quadrocopter", ETH Zürich, sec. 3.3): on the
/// healthy motors of the shared flights a lag of ≈ 50–80 ms halves the static map's
/// error on jana00/jana01 and lowers it on every flight, and without it the
/// reconstructed channel puts torque steps 60 ms too early, which the k-step angular
/// velocity cannot survive.
fn repair_rpm(
    rpm: &mut [[f64; 4]],
    pwm: &[[f64; 4]],
    z: &[f64],
    t: &[f64],
) -> Result<Option<RpmRepair>, SysidError> {
    let flying: Vec<usize> = (0..rpm.len())
        .filter(|&i| z[i] > tol::AIRBORNE_MIN_Z)
        .collect();
    let mut broken = None;
    for m in 0..4 {
        let zeros = flying.iter().filter(|&&i| rpm[i][m] == 0.0).count();
        if zeros as f64 > tol::BROKEN_RPM_FRACTION * flying.len() as f64 {
            if broken.is_some() {
                return Err(SysidError::Data("more than one broken rpm channel".into()));
            }
            broken = Some((m, zeros));
        }
    }
    let Some((m, zero_samples)) = broken else {
        return Ok(None);
    };
    // (RMS, coefficients, time constant, lagged p and p² of the broken motor)
    type Candidate = (f64, [f64; 3], f64, [Vec<f64>; 2]);
    let mut best: Option<Candidate> = None;
    for &tau in &tol::MOTOR_LAG_GRID_S {
        let p: Vec<[Vec<f64>; 2]> = (0..4)
            .map(|o| {
                let u: Vec<f64> = pwm.iter().map(|p| p[o] / 65535.0).collect();
                let u2: Vec<f64> = u.iter().map(|u| u * u).collect();
                [lag(&u, t, tau), lag(&u2, t, tau)]
            })
            .collect();
        let mut rows = Vec::new();
        let mut y = Vec::new();
        for &i in &flying {
            for o in (0..4).filter(|&o| o != m) {
                rows.push(vec![1.0, p[o][0][i], p[o][1][i]]);
                y.push(rpm[i][o]);
            }
        }
        let f = lstsq(&rows, &y)?;
        if best.as_ref().is_none_or(|b| f.rms < b.0) {
            let [a, b] = p.into_iter().nth(m).unwrap_or_default();
            best = Some((f.rms, [f.coef[0], f.coef[1], f.coef[2]], tau, [a, b]));
        }
    }
    let Some((rms, coef, time_constant, [u, u2])) = best else {
        return Ok(None);
    };
    for (i, r) in rpm.iter_mut().enumerate() {
        r[m] = coef[0] + coef[1] * u[i] + coef[2] * u2[i];
    }
    Ok(Some(RpmRepair {
        motor: m,
        zero_samples,
        coef,
        time_constant,
        rms,
    }))
}
