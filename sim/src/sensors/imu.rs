//! IMU: specific force and angular rate in the Crazyflie's body axes (x forward, y left,
//! z up — the firmware rotates the BMI088 axes into these), SI units, with white noise
//! and a bias random walk. Conversion to G and deg/s happens at the firmware / log
//! boundary, not here.
//!
//! Discrete model at period Δt (continuous densities, e.g. Crassidis 2006, "Sigma-point
//! Kalman filtering for integrated GPS and inertial navigation", Eq. 40):
//! `y = truth + b + σ/√Δt · n`, `b ← b + σ_b √Δt · n'`, with `n, n'` standard normal.
//! Not modelled: scale factor, misalignment, saturation, quantisation, temperature.

use super::rng::Rng;
use super::Schedule;
use crate::params::ParamError;
use crate::vertical::{check_nonneg, check_pos};
use linalg::{Real, Vector3};

/// IMU noise parameters.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ImuParams {
    /// Sample rate \[Hz\]. Source: CRAZYFLIE.md (BMI088 at 1 kHz).
    pub rate_hz: f64,
    /// Gyro white-noise density \[rad/s/√Hz\]. Source: BMI088 datasheet (Bosch
    /// BST-BMI088-DS001), gyro noise density 0.014 °/s/√Hz.
    pub gyro_noise_density: f64,
    /// Accelerometer white-noise density \[m/s²/√Hz\]. Source: BMI088 datasheet,
    /// accelerometer noise density 175 µg/√Hz.
    pub accel_noise_density: f64,
    /// Gyro bias random walk \[rad/s²/√Hz\]. Assumed (no datasheet value).
    pub gyro_bias_random_walk: f64,
    /// Accelerometer bias random walk \[m/s³/√Hz\]. Assumed (no datasheet value).
    pub accel_bias_random_walk: f64,
    /// Initial gyro bias \[rad/s\]. Default 0.
    pub gyro_initial_bias: [f64; 3],
    /// Initial accelerometer bias \[m/s²\]. Default 0.
    pub accel_initial_bias: [f64; 3],
}

impl Default for ImuParams {
    fn default() -> Self {
        Self {
            rate_hz: 1000.0,
            gyro_noise_density: 0.014 * core::f64::consts::PI / 180.0,
            accel_noise_density: 175e-6 * 9.80665,
            gyro_bias_random_walk: 1e-4,
            accel_bias_random_walk: 1e-3,
            gyro_initial_bias: [0.0; 3],
            accel_initial_bias: [0.0; 3],
        }
    }
}

/// One IMU sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuSample<T> {
    /// Angular rate, body \[rad/s\].
    pub gyro: Vector3<T>,
    /// Specific force, body \[m/s²\] (+g on z in hover).
    pub accel: Vector3<T>,
}

/// The IMU model.
#[derive(Clone, Debug, PartialEq)]
pub struct Imu<T> {
    /// When samples are due.
    pub schedule: Schedule<T>,
    rng: Rng,
    gyro_sigma: T,
    accel_sigma: T,
    gyro_walk: T,
    accel_walk: T,
    gyro_bias: Vector3<T>,
    accel_bias: Vector3<T>,
}

fn v3<T: Real>(a: [f64; 3]) -> Vector3<T> {
    Vector3::new(T::from_f64(a[0]), T::from_f64(a[1]), T::from_f64(a[2]))
}

impl<T: Real> Imu<T> {
    /// Validated IMU with a seed; first sample due at t = 0.
    pub fn new(p: &ImuParams, seed: u64) -> Result<Self, ParamError> {
        check_pos("rate_hz", p.rate_hz)?;
        check_nonneg("gyro_noise_density", p.gyro_noise_density)?;
        check_nonneg("accel_noise_density", p.accel_noise_density)?;
        check_nonneg("gyro_bias_random_walk", p.gyro_bias_random_walk)?;
        check_nonneg("accel_bias_random_walk", p.accel_bias_random_walk)?;
        for v in p
            .gyro_initial_bias
            .iter()
            .chain(p.accel_initial_bias.iter())
        {
            if !v.is_finite() {
                return Err(ParamError::NonFinite {
                    field: "initial_bias",
                });
            }
        }
        let dt = 1.0 / p.rate_hz;
        let sq = Real::sqrt(p.rate_hz);
        let sdt = Real::sqrt(dt);
        Ok(Self {
            schedule: Schedule::new(T::from_f64(p.rate_hz), T::ZERO)
                .ok_or(ParamError::NotPositive { field: "rate_hz" })?,
            rng: Rng::new(seed),
            gyro_sigma: T::from_f64(p.gyro_noise_density * sq),
            accel_sigma: T::from_f64(p.accel_noise_density * sq),
            gyro_walk: T::from_f64(p.gyro_bias_random_walk * sdt),
            accel_walk: T::from_f64(p.accel_bias_random_walk * sdt),
            gyro_bias: v3(p.gyro_initial_bias),
            accel_bias: v3(p.accel_initial_bias),
        })
    }
    /// Per-sample white-noise std of the gyro \[rad/s\] (density·√rate).
    pub fn gyro_sigma(&self) -> T {
        self.gyro_sigma
    }
    /// Per-sample white-noise std of the accelerometer \[m/s²\].
    pub fn accel_sigma(&self) -> T {
        self.accel_sigma
    }
    /// Current gyro bias \[rad/s\].
    pub fn gyro_bias(&self) -> Vector3<T> {
        self.gyro_bias
    }
    /// Current accelerometer bias \[m/s²\].
    pub fn accel_bias(&self) -> Vector3<T> {
        self.accel_bias
    }
    // ANCHOR: imu_sample
    /// A sample from the true specific force and body rate (e.g.
    /// [`crate::Quadrotor::specific_force`] and `state.omega`); advances the biases by
    /// one period. Ignores the schedule.
    pub fn sample(&mut self, specific_force: &Vector3<T>, omega: &Vector3<T>) -> ImuSample<T> {
        let gyro = *omega + self.gyro_bias + self.rng.gaussian3(self.gyro_sigma);
        let accel = *specific_force + self.accel_bias + self.rng.gaussian3(self.accel_sigma);
        self.gyro_bias += self.rng.gaussian3(self.gyro_walk);
        self.accel_bias += self.rng.gaussian3(self.accel_walk);
        ImuSample { gyro, accel }
    }
    // ANCHOR_END: imu_sample
    /// [`Self::sample`] if one is due at time `t`, else `None`.
    pub fn poll(
        &mut self,
        t: T,
        specific_force: &Vector3<T>,
        omega: &Vector3<T>,
    ) -> Option<ImuSample<T>> {
        if self.schedule.due(t) {
            Some(self.sample(specific_force, omega))
        } else {
            None
        }
    }
}
