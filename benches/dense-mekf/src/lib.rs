//! A dense reference of the Crazyflie's MEKF covariance arithmetic, written the textbook
//! way with nalgebra's statically sized 9×9 matrices — the peer that rfr's generated,
//! structure-exploiting MEKF ([`estimators::Mekf`]) is benchmarked against on the target.
//!
//! It computes what the Crazyflie firmware's kalman core computes with `arm_mat_mult_f32`
//! (Mueller, Hehn, D'Andrea 2015, ICRA; the firmware's `kalman_core.c`):
//!
//! * prediction `P ← F P Fᵀ + diag(q)` with two dense 9×9 products, then
//!   symmetrisation and the covariance bounds;
//! * a scalar update: `PHᵀ = P Hᵀ` (dense), `s = H P Hᵀ + r`, `k = PHᵀ / s`,
//!   `P ← (k H − I) P (k H − I)ᵀ + k r kᵀ` (two dense 9×9 products), bounds;
//! * the attitude reset `P ← G P Gᵀ` with the dense 9×9 `G`, once per estimator cycle
//!   (called by the user after the cycle's updates, and first thing in a prediction).
//!
//! The models (the transition Jacobian `F`, the measurement rows `H`, the mean
//! propagation) are rfr's generated ones from `estimators`, so the two filters differ
//! only in how the covariance arithmetic is done; the host tests check that both give the
//! same covariance. Cannot: gate outliers, reject bad input, or run the accumulate-and-
//! predict scheme — it is a benchmark peer, not a filter to fly.
#![no_std]
#![deny(missing_docs)]

use estimators::generated::{mekf_flow, mekf_position, mekf_predict, mekf_tof};
use estimators::mekf::propagate;
use estimators::MekfConfig;
use linalg::{Matrix3, Matrix9, Quaternion, Vector3, Vector9};
use nalgebra::{SMatrix, SVector};

pub mod tolerances;

/// 9×9 f32 matrix (nalgebra, column-major storage).
pub type M9 = SMatrix<f32, 9, 9>;
/// 9-vector (nalgebra).
pub type V9 = SVector<f32, 9>;

/// Converts a `linalg` 9×9 matrix (row-major) to nalgebra.
pub fn to_nalgebra(m: &Matrix9<f32>) -> M9 {
    M9::from_fn(|i, j| m.data[i][j])
}

/// Converts a nalgebra 9×9 matrix to `linalg`.
pub fn from_nalgebra(m: &M9) -> Matrix9<f32> {
    Matrix9::from_fn(|i, j| m[(i, j)])
}

/// The dense filter: the same state as [`estimators::Mekf`] (position world, velocity
/// body, attitude error body, nominal quaternion), covariance in a nalgebra matrix.
#[derive(Clone, Debug)]
pub struct DenseMekf {
    /// Error state and nominal position/velocity (p, v, δ).
    pub x: Vector9<f32>,
    /// Covariance.
    pub p: M9,
    /// Nominal attitude.
    pub q: Quaternion<f32>,
    /// Its rotation matrix (body → world).
    pub r: Matrix3<f32>,
    /// Noise parameters and bounds (the firmware's defaults).
    pub config: MekfConfig<f32>,
}

impl DenseMekf {
    /// A filter at `position` with attitude `q`, zero velocity and covariance `p`.
    pub fn new(position: Vector3<f32>, q: Quaternion<f32>, p: &Matrix9<f32>) -> Self {
        let mut x = Vector9::zeros();
        x.set_fixed_rows::<3, 0>(&position);
        Self {
            x,
            p: to_nalgebra(p),
            q,
            r: q.to_rotation_matrix(),
            config: MekfConfig::default(),
        }
    }

    /// The process noise of the firmware for a step `dt` (the same as rfr's MEKF).
    fn process_noise(&self, dt: f32) -> [f32; 9] {
        let c = &self.config;
        let dt2 = dt * dt;
        let sq = |s: f32| s * s;
        [
            sq(c.proc_noise_acc_xy * dt2 + c.proc_noise_vel * dt + c.proc_noise_pos),
            sq(c.proc_noise_acc_xy * dt2 + c.proc_noise_vel * dt + c.proc_noise_pos),
            sq(c.proc_noise_acc_z * dt2 + c.proc_noise_vel * dt + c.proc_noise_pos),
            sq(c.proc_noise_acc_xy * dt + c.proc_noise_vel),
            sq(c.proc_noise_acc_xy * dt + c.proc_noise_vel),
            sq(c.proc_noise_acc_z * dt + c.proc_noise_vel),
            sq(c.meas_noise_gyro_roll_pitch * dt + c.proc_noise_att),
            sq(c.meas_noise_gyro_roll_pitch * dt + c.proc_noise_att),
            sq(c.meas_noise_gyro_yaw * dt + c.proc_noise_att),
        ]
    }

    /// Prediction over `dt` with mean rate `omega` (rad/s) and specific force `acc`
    /// (m/s², body): dense `F P Fᵀ + Q`, then the mean.
    pub fn predict(&mut self, omega: &Vector3<f32>, acc: &Vector3<f32>, dt: f32) {
        // F is derived at δ = 0: a pending reset goes first (as in rfr's filter).
        self.reset_attitude();
        let v = self.x.fixed_rows::<3, 3>();
        let mut f = Matrix9::zeros();
        mekf_predict::transition_jacobian(&self.r, &v, omega, acc, dt, &mut f);
        let f = to_nalgebra(&f);
        let q = self.process_noise(dt);
        // The firmware: tmpNN1 = A P; P = tmpNN1 Aᵀ (two arm_mat_mult_f32 calls).
        let fp = f * self.p;
        self.p = fp * f.transpose();
        for i in 0..9 {
            self.p[(i, i)] += q[i];
        }
        self.symmetrise_and_bound();
        let (p, vn, qn) = propagate(&self.x.fixed_rows::<3, 0>(), &v, &self.q, omega, acc, dt);
        self.x.set_fixed_rows::<3, 0>(&p);
        self.x.set_fixed_rows::<3, 3>(&vn);
        self.q = qn;
        self.r = qn.to_rotation_matrix();
    }

    /// The firmware's dense scalar update with measurement row `h`, innovation `y` and
    /// variance `r` (no gate). Returns false when `H P Hᵀ + r` is not positive.
    pub fn scalar_update(&mut self, h: &[f32; 9], y: f32, r: f32) -> bool {
        let hv = V9::from_column_slice(h);
        let ph = self.p * hv;
        let s = hv.dot(&ph) + r;
        if s.is_nan() || s <= 0.0 {
            return false;
        }
        let k = ph / s;
        for i in 0..9 {
            self.x[i] += k[i] * y;
        }
        let a = k * hv.transpose() - M9::identity();
        let ap = a * self.p;
        self.p = ap * a.transpose();
        for i in 0..9 {
            for j in 0..9 {
                self.p[(i, j)] += k[i] * r * k[j];
            }
        }
        self.symmetrise_and_bound();
        true
    }

    /// The attitude reset with the dense `G` (the same G as rfr's generated reset); once
    /// per estimator cycle after its updates, as rfr's `Mekf::finalize`.
    pub fn reset_attitude(&mut self) {
        let d = self.x.fixed_rows::<3, 6>();
        if d[0] == 0.0 && d[1] == 0.0 && d[2] == 0.0 {
            return;
        }
        self.q = (self.q * Quaternion::exp(&d)).normalize();
        self.r = self.q.to_rotation_matrix();
        let (x, y, z) = (d[0], d[1], d[2]);
        // G = I − ½[δ]× + ⅙[δ]×² on the attitude block.
        let hat = SMatrix::<f32, 3, 3>::new(0.0, -z, y, z, 0.0, -x, -y, x, 0.0);
        let g3 = SMatrix::<f32, 3, 3>::identity() - hat * 0.5 + hat * hat * (1.0 / 6.0);
        let mut g = M9::identity();
        g.fixed_view_mut::<3, 3>(6, 6).copy_from(&g3);
        let gp = g * self.p;
        self.p = gp * g.transpose();
        self.symmetrise_and_bound();
        self.x.set_fixed_rows::<3, 6>(&Vector3::zeros());
    }

    /// ToF range (m) along body z: one scalar update (the reset is the caller's).
    pub fn update_tof(&mut self, range: f32, std: f32) -> bool {
        let mut h = [0.0; 9];
        let pred = mekf_tof::tof(&self.x, &self.r, &mut h);
        self.scalar_update(&h, range - pred, std * std)
    }

    /// Optical flow (model pixels over `dt`, latest gyro `w`): two scalar updates (the
    /// reset is the caller's).
    pub fn update_flow(&mut self, dpx: f32, dpy: f32, std: f32, dt: f32, w: &Vector3<f32>) -> bool {
        let mut ok = true;
        for (i, meas) in [dpx, dpy].into_iter().enumerate() {
            let mut h = [0.0; 9];
            let z = self.x[2].max(self.config.flow_min_height);
            let pred = if i == 0 {
                mekf_flow::flow_x(&self.x, &self.r, w, z, dt, &mut h)
            } else {
                mekf_flow::flow_y(&self.x, &self.r, w, z, dt, &mut h)
            };
            ok &= self.scalar_update(&h, meas - pred, std * std);
        }
        ok
    }

    /// Position (world, m): three scalar updates (the reset is the caller's).
    pub fn update_position(&mut self, pos: &Vector3<f32>, std: f32) -> bool {
        type Model = fn(&Vector9<f32>, &Matrix3<f32>, &mut [f32; 9]) -> f32;
        let fns: [Model; 3] = [
            mekf_position::position_x,
            mekf_position::position_y,
            mekf_position::position_z,
        ];
        let mut ok = true;
        for (i, f) in fns.iter().enumerate() {
            let mut h = [0.0; 9];
            let pred = f(&self.x, &self.r, &mut h);
            ok &= self.scalar_update(&h, pos[i] - pred, std * std);
        }
        ok
    }

    /// The firmware's symmetrisation `(P + Pᵀ)/2` and bounds (diagonal in
    /// `[cov_min, cov_max]`, off-diagonal within `±cov_max`).
    fn symmetrise_and_bound(&mut self) {
        let (lo, hi) = (self.config.cov_min, self.config.cov_max);
        for i in 0..9 {
            for j in i..9 {
                let v = 0.5 * (self.p[(i, j)] + self.p[(j, i)]);
                let b = if i == j {
                    if v.is_nan() || v > hi {
                        hi
                    } else if v < lo {
                        lo
                    } else {
                        v
                    }
                } else if v.is_nan() || v > hi {
                    hi
                } else if v < -hi {
                    -hi
                } else {
                    v
                };
                self.p[(i, j)] = b;
                self.p[(j, i)] = b;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use estimators::Mekf;

    /// A covariance with cross-correlations: rfr's filter after a few steps.
    fn warmed() -> Mekf<f32> {
        let mut f = Mekf::new(
            MekfConfig::default(),
            Vector3::new(0.1, -0.2, 0.5),
            Quaternion::from_euler(0.05, -0.03, 0.4),
        )
        .unwrap();
        for k in 0..30 {
            f.predict(
                &Vector3::new(0.3, -0.2, 0.1),
                &Vector3::new(0.2, -0.1, 9.9),
                0.01,
            )
            .unwrap();
            if k % 3 == 0 {
                let _ = f.update_tof(0.5, 0.01);
                let _ = f.update_position(&Vector3::new(0.1, -0.2, 0.5), 0.05);
            }
        }
        f
    }

    fn dense_of(f: &Mekf<f32>) -> DenseMekf {
        let mut d = DenseMekf::new(f.position(), f.attitude(), f.covariance());
        d.x = *f.state();
        d
    }

    /// Largest |a − b| relative to the largest |a| entry.
    fn rel_diff(a: &Matrix9<f32>, b: &M9) -> f32 {
        let mut m = 0.0f32;
        let mut d = 0.0f32;
        for i in 0..9 {
            for j in 0..9 {
                m = m.max(a.data[i][j].abs());
                d = d.max((a.data[i][j] - b[(i, j)]).abs());
            }
        }
        d / m
    }

    #[test]
    fn prediction_matches_rfr_mekf() {
        let mut f = warmed();
        let mut d = dense_of(&f);
        let w = Vector3::new(0.4, -0.3, 0.2);
        let a = Vector3::new(0.3, 0.1, 9.7);
        f.set_flying(false);
        // rfr's MEKF uses only body-z thrust while flying; it is not flying here.
        f.predict(&w, &a, 0.01).unwrap();
        d.predict(&w, &a, 0.01);
        let e = rel_diff(f.covariance(), &d.p);
        assert!(
            e < tolerances::PREDICT_REL,
            "relative covariance difference {e}"
        );
        assert!((f.position() - d.x.fixed_rows::<3, 0>()).norm() < 1e-6);
    }

    #[test]
    fn tof_update_matches_rfr_mekf() {
        let mut f = warmed();
        let mut d = dense_of(&f);
        // A small innovation: no gate and no clamp involved.
        assert_eq!(f.update_tof(0.52, 0.01), estimators::UpdateOutcome::Fused);
        assert!(d.update_tof(0.52, 0.01));
        f.finalize();
        d.reset_attitude();
        let e = rel_diff(f.covariance(), &d.p);
        assert!(
            e < tolerances::UPDATE_REL,
            "relative covariance difference {e}"
        );
    }

    #[test]
    fn position_update_matches_rfr_mekf() {
        let mut f = warmed();
        let mut d = dense_of(&f);
        let p = Vector3::new(0.11, -0.19, 0.49);
        let out = f.update_position(&p, 0.05);
        assert!(out.iter().all(|o| *o == estimators::UpdateOutcome::Fused));
        assert!(d.update_position(&p, 0.05));
        f.finalize();
        d.reset_attitude();
        let e = rel_diff(f.covariance(), &d.p);
        assert!(
            e < tolerances::UPDATE_REL,
            "relative covariance difference {e}"
        );
    }

    #[test]
    fn flow_update_matches_rfr_mekf() {
        let mut f = warmed();
        let mut d = dense_of(&f);
        let before = *f.covariance();
        // rfr's filter uses its latest gyro sample, zero here (no add_imu).
        let out = f.update_flow(0.3, -0.2, 0.2, 0.01);
        assert!(out.iter().all(|o| *o == estimators::UpdateOutcome::Fused));
        assert_ne!(before, *f.covariance());
        assert!(d.update_flow(0.3, -0.2, 0.2, 0.01, &Vector3::zeros()));
        f.finalize();
        d.reset_attitude();
        let e = rel_diff(f.covariance(), &d.p);
        assert!(
            e < tolerances::UPDATE_REL,
            "relative covariance difference {e}"
        );
    }

    #[test]
    fn non_positive_innovation_variance_is_refused() {
        let f = warmed();
        let mut d = dense_of(&f);
        let before = d.p;
        assert!(!d.scalar_update(&[0.0; 9], 1.0, -1.0));
        assert_eq!(before, d.p);
    }
}
