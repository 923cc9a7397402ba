//! PMW3901 optical flow (flow deck v2), the pixel model of the Crazyflie's estimator
//! (CRAZYFLIE.md, after Mueller, Hehn & D'Andrea 2015): over an interval `dt` the
//! sensor counts
//!
//! * `nx = dt · Npix/θpix · (v_bx · R22 / z − ω_y)`
//! * `ny = dt · Npix/θpix · (v_by · R22 / z + ω_x)`
//!
//! with `v_b` the body-frame velocity, `R22` the (3,3) entry of the body→world rotation,
//! `z` the height above the floor (clamped to ≥ `min_height`), `ω` the body rate;
//! `Npix = 35`, `θpix = 0.71674 rad`, Gaussian noise 0.2 px.
//!
//! Units: these "model pixels" are the firmware's — the Kalman flow update compares the
//! prediction with the raw count times `FLOW_RESOLUTION` = 0.1, so one model pixel is
//! [`DECK_COUNTS_PER_PIXEL`] raw counts, and the firmware's fixed flow std of 2 raw
//! counts is 0.2 model pixels (the replay of the shared `fr00` log leaves a 0.19 px
//! residual, see estimators/tests/real_data.rs).
//!
//! Axes: [`FlowReading::dpixel`] is in the *model's* (body) axes — what the firmware
//! calls `dpixelx/dpixely` after its mounting flip. The deck's raw registers
//! (`motion.deltaX/deltaY` in logs) are swapped and negated:
//! `deltaX = −dpixel_y`, `deltaY = −dpixel_x` ([`FlowReading::to_deck_raw`]).
//! Not modelled: texture/lighting dependence (the `squal` quality value), the sensor's
//! integer accumulation over irregular intervals, a floor that is not flat z = 0.

use super::rng::Rng;
use super::Schedule;
use crate::params::ParamError;
use crate::quadrotor::QuadrotorState;
use crate::vertical::{check_nonneg, check_pos};
use linalg::Real;

/// Flow sensor parameters.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FlowParams {
    /// Sample rate \[Hz\]. Source: CRAZYFLIE.md (≈100 Hz).
    pub rate_hz: f64,
    /// Pixels across the field of view. Source: CRAZYFLIE.md (Npix = 35).
    pub npix: f64,
    /// Field of view \[rad\]. Source: CRAZYFLIE.md (θpix = 0.71674).
    pub theta_pix: f64,
    /// Noise std per axis \[model px\]. Source: the firmware's flow std of 2 raw counts
    /// × `FLOW_RESOLUTION` 0.1 (CRAZYFLIE.md gives "≈2 px" in raw counts).
    pub noise_std: f64,
    /// Heights below this are clamped \[m\]. Source: CRAZYFLIE.md (0.1 m).
    pub min_height: f64,
    /// No reading when `R22` ≤ this (camera not facing the floor). Assumed 0.1, as the
    /// firmware's ToF tilt cut-off.
    pub min_r22: f64,
}

impl Default for FlowParams {
    fn default() -> Self {
        Self {
            rate_hz: 100.0,
            npix: 35.0,
            theta_pix: 0.71674,
            noise_std: 0.2,
            min_height: 0.1,
            min_r22: 0.1,
        }
    }
}

/// One flow reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlowReading<T> {
    /// Accumulated pixels `[x, y]` in the model (body) axes.
    pub dpixel: [T; 2],
    /// Accumulation interval \[s\].
    pub dt: T,
}

/// Raw PMW3901 counts per model pixel (the inverse of the firmware's `FLOW_RESOLUTION`).
pub const DECK_COUNTS_PER_PIXEL: f64 = 10.0;

impl<T: Real> FlowReading<T> {
    /// The deck's raw `(deltaX, deltaY)`: swapped, negated and scaled to counts
    /// (`DECK_COUNTS_PER_PIXEL`), rounded, saturated to i16.
    pub fn to_deck_raw(&self) -> [i16; 2] {
        let k = T::from_f64(DECK_COUNTS_PER_PIXEL);
        let r = |v: T| -> i16 {
            let v = v.round().to_f64();
            if v.is_nan() {
                0
            } else {
                v.clamp(i16::MIN as f64, i16::MAX as f64) as i16
            }
        };
        [r(-self.dpixel[1] * k), r(-self.dpixel[0] * k)]
    }
    /// Inverse of [`Self::to_deck_raw`] (model axes from raw deck counts).
    pub fn from_deck_raw(raw: [i16; 2], dt: T) -> Self {
        let k = T::ONE / T::from_f64(DECK_COUNTS_PER_PIXEL);
        Self {
            dpixel: [
                -T::from_i32(raw[1] as i32) * k,
                -T::from_i32(raw[0] as i32) * k,
            ],
            dt,
        }
    }
}

/// The flow model.
#[derive(Clone, Debug, PartialEq)]
pub struct FlowSensor<T> {
    /// When readings are due.
    pub schedule: Schedule<T>,
    rng: Rng,
    gain: T,
    noise_std: T,
    min_height: T,
    min_r22: T,
}

impl<T: Real> FlowSensor<T> {
    /// Validated sensor with a seed; first reading due at t = 0.
    pub fn new(p: &FlowParams, seed: u64) -> Result<Self, ParamError> {
        check_pos("rate_hz", p.rate_hz)?;
        check_pos("npix", p.npix)?;
        check_pos("theta_pix", p.theta_pix)?;
        check_nonneg("noise_std", p.noise_std)?;
        check_pos("min_height", p.min_height)?;
        check_nonneg("min_r22", p.min_r22)?;
        Ok(Self {
            schedule: Schedule::new(T::from_f64(p.rate_hz), T::ZERO)
                .ok_or(ParamError::NotPositive { field: "rate_hz" })?,
            rng: Rng::new(seed),
            gain: T::from_f64(p.npix / p.theta_pix),
            noise_std: T::from_f64(p.noise_std),
            min_height: T::from_f64(p.min_height),
            min_r22: T::from_f64(p.min_r22),
        })
    }
    /// Noise-free pixel counts over `dt` (module docs); `None` when the camera does not
    /// face the floor.
    pub fn predict(&self, x: &QuadrotorState<T>, dt: T) -> Option<[T; 2]> {
        let r22 = x.attitude.to_rotation_matrix().data[2][2];
        if r22 <= self.min_r22 {
            return None;
        }
        let vb = x.attitude.inverse_rotate(&x.velocity);
        let z = x.position.z().max(self.min_height);
        let k = dt * self.gain;
        Some([
            k * (vb.x() * r22 / z - x.omega.y()),
            k * (vb.y() * r22 / z + x.omega.x()),
        ])
    }
    /// A noisy reading over the interval `dt`; ignores the schedule.
    pub fn sample(&mut self, x: &QuadrotorState<T>, dt: T) -> Option<FlowReading<T>> {
        let p = self.predict(x, dt)?;
        let nx = self.rng.gaussian(self.noise_std);
        let ny = self.rng.gaussian(self.noise_std);
        Some(FlowReading {
            dpixel: [p[0] + nx, p[1] + ny],
            dt,
        })
    }
    /// A reading over one schedule period if due at `t`.
    pub fn poll(&mut self, t: T, x: &QuadrotorState<T>) -> Option<FlowReading<T>> {
        if self.schedule.due(t) {
            let dt = self.schedule.period();
            self.sample(x, dt)
        } else {
            None
        }
    }
}
