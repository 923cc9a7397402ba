//! The motion-capture replays: what of each pose is fused, the gyro and accelerometer
//! calibrations, and the replay itself ([`replay_mocap_settings`]).

use super::*;

/// Standard deviation of a motion-capture position used by [`replay_mocap_with`], m (the
/// firmware's default for external positions, `extPosStdDev`).
pub const MOCAP_STD_M: f64 = 0.01;

/// Standard deviation of a motion-capture attitude used by [`replay_mocap_with`] with
/// [`MocapFusion::Pose`], rad per axis of the attitude error (the firmware's default for
/// an external pose's quaternion, `extQuatStdDev` in `crtp_localization_service.c`).
pub const MOCAP_QUAT_STD_RAD: f64 = 4.5e-3;

/// What a motion-capture replay fuses of each `estPose` pose.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MocapFusion {
    /// Position and quaternion (what a lab sending "full pose", cflib's extpose, gives
    /// the on-board filter): the position with [`MOCAP_STD_M`], the quaternion as an
    /// attitude-error measurement with [`MOCAP_QUAT_STD_RAD`] ([`Mekf::update_attitude`]).
    Pose,
    /// Position only (extpos); the yaw is then observed only through the accelerations.
    Position,
}

/// How a motion-capture replay fuses the lab's poses and calibrates the gyro
/// ([`replay_mocap_settings`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MocapSettings {
    /// What of each pose is fused.
    pub fusion: MocapFusion,
    /// Standard deviation of a mocap position \[m\] (the lab's `locSrv.extPosStdDev`).
    pub position_std_m: f64,
    /// Standard deviation of a mocap attitude \[rad\] (`locSrv.extQuatStdDev`).
    pub quat_std_rad: f64,
    /// Per-axis gyro scale applied to the logged gyro before it is fed (a calibration,
    /// e.g. the one `rfr sysid` identifies from motion capture; 1 = none).
    pub gyro_scale: [f64; 3],
    /// Gyro bias per body axis \[rad/s\], subtracted after the scale (0 = none).
    pub gyro_bias: [f64; 3],
    /// Accelerometer calibration: the bias per body axis \[m/s²\] (the zero-g offset
    /// `rfr sysid` identifies from motion capture), subtracted from the logged
    /// accelerometer. With it the filter uses the whole calibrated specific force while
    /// flying (its horizontal part is the rotor drag); without it (`None`) only the body
    /// z part, as the firmware does ([`MekfConfig::thrust_only_when_flying`]).
    pub acc_bias: Option<[f64; 3]>,
    /// Start calibration: the accelerometer and gyro biases are instead estimated from
    /// the first this-many seconds of the log's poses and IMU (the calibration a lab makes
    /// before take-off; [`ACC_BIAS_START_S`]) and frozen; the filter runs with them from
    /// the first pose, but is compared with motion capture only after the window, so no
    /// pose it is judged on entered the calibration.
    pub start_calibration_s: Option<f64>,
}

impl MocapSettings {
    /// The firmware's defaults (`extPosStdDev` 0.01 m, `extQuatStdDev` 4.5e-3 rad), no
    /// gyro calibration: what [`replay_mocap_with`] uses.
    pub fn firmware(fusion: MocapFusion) -> Self {
        Self {
            fusion,
            position_std_m: MOCAP_STD_M,
            quat_std_rad: MOCAP_QUAT_STD_RAD,
            gyro_scale: [1.0; 3],
            gyro_bias: [0.0; 3],
            acc_bias: None,
            start_calibration_s: None,
        }
    }

    /// A motion-capture lab's setting: positions with [`LAB_MOCAP_STD_M`], the
    /// firmware's quaternion std, no gyro calibration.
    pub fn lab(fusion: MocapFusion) -> Self {
        Self {
            position_std_m: LAB_MOCAP_STD_M,
            ..Self::firmware(fusion)
        }
    }
}

/// Standard deviation of a motion-capture position for a lab replay \[m\]: the shared
/// logs quantise positions to 1 mm and the on-board filter of those flights tracked
/// motion capture to 1–2 mm RMS, which the firmware's default of 10 mm cannot give (with
/// it the replay's position error before each pose is 4–12 mm): the lab set a tighter
/// `locSrv.extPosStdDev`. 1 mm is the quantisation step; 0.5 mm changes the error by
/// < 0.1 mm on the shared flights.
pub const LAB_MOCAP_STD_M: f64 = 1e-3;

/// Length of the start calibration window \[s\] ([`MocapSettings::start_calibration_s`]):
/// on the shared flights the accelerometer bias from the first 3 s is within 0.02 m/s²
/// of the one from the whole flight (from the first 1 s: up to 0.09 m/s²), and the
/// shortest flight lasts 9 s.
pub const ACC_BIAS_START_S: f64 = 3.0;

/// The log's motion-capture records (µs timestamps, position and xyzw quaternion columns).
struct MocapWindow<'a> {
    t: &'a [u64],
    pos: [&'a [f64]; 3],
    quat: [&'a [f64]; 4],
}

impl MocapWindow<'_> {
    /// Pose at `t`, interpolated between the two bracketing records when they are at
    /// most [`MOCAP_MAX_GAP_US`] apart and the later one is before `end` (so no record
    /// from the end of a calibration window on, the first judged pose included, enters it).
    fn at(&self, t: u64, end: u64) -> Option<(Vector3<f64>, Quaternion<f64>)> {
        let k = self.t.partition_point(|&x| x <= t);
        if k == 0 || k >= self.t.len() {
            return None;
        }
        let (ta, tb) = (self.t[k - 1], self.t[k]);
        if tb - ta > MOCAP_MAX_GAP_US || tb >= end {
            return None;
        }
        let s = (t - ta) as f64 / (tb - ta) as f64;
        let p = |j: usize| Vector3::new(self.pos[0][j], self.pos[1][j], self.pos[2][j]);
        let q = |j: usize| {
            let c = &self.quat;
            quat_from_xyzw([c[0][j], c[1][j], c[2][j], c[3][j]])
        };
        Some((p(k - 1) + (p(k) - p(k - 1)) * s, q(k - 1).slerp(&q(k), s)))
    }
}

/// Longest motion-capture gap [`start_calibration`] interpolates across \[µs\] (records
/// come every 10–20 ms; `sysid`'s limit).
const MOCAP_MAX_GAP_US: u64 = 40_000;
/// Half-width of the central second difference of the mocap position \[µs\] (`sysid`'s
/// accelerometer-bias step: short against the manoeuvres, long against the 1 mm
/// quantisation).
const ACC_BIAS_DIFF_US: u64 = 50_000;

/// IMU biases from the records in `(from, to)` µs, as (accelerometer \[m/s²\], gyro
/// \[rad/s\]): the mean of the accelerometer minus the specific force motion capture
/// implies, `q⁻¹ (p̈ + g e_z)`, and of the gyro (times `scale`) minus the body rate of
/// the mocap attitude, `log(q(t−h)⁻¹ q(t+h)) / 2h`, both central differences that use
/// no record at or after `to` (the first judged pose). At rest this is the calibration a
/// lab makes before take-off; hovering, the accelerometer's part also holds the rotor drag of the (small) body
/// velocity. `None` without any usable sample.
fn start_calibration(
    imu_t: &[u64],
    (g, a, scale): (&[&[f64]; 3], &[&[f64]; 3], [f64; 3]),
    mocap: &MocapWindow<'_>,
    (from, to): (u64, u64),
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let h = ACC_BIAS_DIFF_US;
    let hs = h as f64 * 1e-6;
    let zero = Vector3::new(0.0, 0.0, 0.0);
    let (mut acc_sum, mut gyro_sum, mut n) = (zero, zero, 0usize);
    for (i, &t) in imu_t.iter().enumerate() {
        if t < from.saturating_add(h) || t.saturating_add(h) > to {
            continue;
        }
        let (Some((pm, qm)), Some((p0, q)), Some((pp, qp))) =
            (mocap.at(t - h, to), mocap.at(t, to), mocap.at(t + h, to))
        else {
            continue;
        };
        let acc = (pp - p0 * 2.0 + pm) * (1.0 / (hs * hs));
        let fm = q.inverse_rotate(&(acc + Vector3::new(0.0, 0.0, GRAVITY)));
        acc_sum += acc_from_g([a[0][i], a[1][i], a[2][i]]) - fm;
        let wm = (qm.conjugate() * qp).to_rotation_vector() * (1.0 / (2.0 * hs));
        let w = gyro_from_deg_s([g[0][i] * scale[0], g[1][i] * scale[1], g[2][i] * scale[2]]);
        gyro_sum += w - wm;
        n += 1;
    }
    let k = 1.0 / n as f64;
    (n > 0).then(|| (acc_sum * k, gyro_sum * k))
}

/// [`replay_mocap_with`] fusing positions only ([`MocapFusion::Position`]).
///
/// # Errors
/// As [`replay_mocap_with`].
pub fn replay_mocap(log: &Log, config: &MekfConfig<f64>) -> Result<Replay, ReplayError> {
    replay_mocap_with(log, config, MocapFusion::Position)
}

/// IMU + motion-capture replay: the `fixedFrequency` IMU and the `estPose` poses (as
/// `fusion` says) through an MEKF with `config`, started at the first pose with the
/// on-board velocity of the closest earlier row. [`Replay::vs_mocap`] compares with each
/// new pose before fusing it (its velocity reference is the on-board estimate's),
/// [`Replay::vs_onboard`] with the on-board estimate at each row from the first pose on.
///
/// # Errors
/// A missing event or column, no pose, or a first pose the filter refuses.
pub fn replay_mocap_with(
    log: &Log,
    config: &MekfConfig<f64>,
    fusion: MocapFusion,
) -> Result<Replay, ReplayError> {
    replay_mocap_settings(log, config, &MocapSettings::firmware(fusion))
}

/// [`replay_mocap_with`] with the fusion, the mocap standard deviations and the gyro
/// calibration of `settings`.
///
/// # Errors
/// As [`replay_mocap_with`].
pub fn replay_mocap_settings(
    log: &Log,
    config: &MekfConfig<f64>,
    settings: &MocapSettings,
) -> Result<Replay, ReplayError> {
    let fusion = settings.fusion;
    let ff = log.get_event("fixedFrequency")?;
    let pose = log.get_event("estPose")?;
    let onboard = Onboard::new(ff)?;
    let pos = cols3(pose, ["locSrv.x", "locSrv.y", "locSrv.z"])?;
    let quat = [
        pose.get("locSrv.qx")?,
        pose.get("locSrv.qy")?,
        pose.get("locSrv.qz")?,
        pose.get("locSrv.qw")?,
    ];
    let g = cols3(ff, ["gyro.x", "gyro.y", "gyro.z"])?;
    let a = cols3(ff, ["acc.x", "acc.y", "acc.z"])?;
    let mocap = |i: usize| {
        (
            Vector3::new(pos[0][i], pos[1][i], pos[2][i]),
            quat_from_xyzw([quat[0][i], quat[1][i], quat[2][i], quat[3][i]]),
        )
    };
    let Some(&t0) = pose.timestamps.first() else {
        return Err(ReplayError::Inconsistent("no estPose rows"));
    };
    if ff.is_empty() {
        return Err(ReplayError::Inconsistent("no fixedFrequency rows"));
    }
    let mut items: Vec<(u64, u8, usize)> = Vec::with_capacity(ff.len() + pose.len());
    items.extend(ff.timestamps.iter().enumerate().map(|(i, &t)| (t, 1, i)));
    items.extend(pose.timestamps.iter().enumerate().map(|(i, &t)| (t, 0, i)));
    items.sort_unstable();
    // The last row at or before `t` (the first row if none).
    let before = |t: u64| ff.timestamps.partition_point(|&s| s <= t).saturating_sub(1);
    let (t_judge, bias, gyro_bias) = match settings.start_calibration_s {
        Some(w) => {
            let t_end = t0.saturating_add((w.max(0.0) * 1e6) as u64);
            let k = pose.timestamps.partition_point(|&t| t < t_end);
            let Some(&tj) = pose.timestamps.get(k) else {
                return Err(ReplayError::Inconsistent(
                    "no pose after the calibration window",
                ));
            };
            let window = MocapWindow {
                t: &pose.timestamps,
                pos,
                quat,
            };
            let (b, gb) = start_calibration(
                &ff.timestamps,
                (&g, &a, settings.gyro_scale),
                &window,
                (t0, t_end),
            )
            .ok_or(ReplayError::Inconsistent(
                "no motion capture in the calibration window",
            ))?;
            (tj, Some(b), [gb[0], gb[1], gb[2]])
        }
        None => (
            t0,
            settings.acc_bias.map(|b| Vector3::new(b[0], b[1], b[2])),
            settings.gyro_bias,
        ),
    };
    let (p0, q0) = mocap(0);
    let (_, v0, _) = onboard.at(before(t0));
    let config = MekfConfig {
        thrust_only_when_flying: config.thrust_only_when_flying && bias.is_none(),
        ..*config
    };
    let mut f = Mekf::new(config, p0, q0)?;
    f.set_velocity_body(&q0.inverse_rotate(&v0))?;
    let mut out = Replay {
        acc_bias: bias.map(|b| [b[0], b[1], b[2]]),
        gyro_bias,
        judged_from_s: micros(t_judge, t0),
        ..Replay::default()
    };
    let (mut last_imu, mut last_pose_t) = (None::<u64>, 0u64);
    for (t, kind, i) in items {
        if t < t0 {
            continue;
        }
        if kind == 0 {
            let (p, q) = mocap(i);
            if i > 0 && t != last_pose_t && t >= t_judge {
                let ob = onboard.at(before(t));
                out.vs_mocap.push(row(&mut f, micros(t, t0), (p, ob.1, q)));
                out.onboard_vs_mocap.push(Row {
                    t: micros(t, t0),
                    p: ob.0,
                    v: ob.1,
                    q: ob.2,
                    ref_p: p,
                    ref_v: ob.1,
                    ref_q: q,
                });
            }
            last_pose_t = t;
            f.update_position(&p, settings.position_std_m);
            if fusion == MocapFusion::Pose {
                f.update_attitude(&q, settings.quat_std_rad);
            }
        } else {
            feed_imu_scaled(
                &mut f,
                &mut out,
                &mut last_imu,
                t,
                (&g, &a, i),
                (settings.gyro_scale, gyro_bias, bias),
            );
            out.vs_onboard
                .push(row(&mut f, micros(t, t0), onboard.at(i)));
        }
    }
    out.stats = *f.stats();
    Ok(out)
}
