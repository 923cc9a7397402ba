//! The generated code against independent computations: finite differences of the
//! generated measurement functions and of the hand-written mean prediction, dense matrix
//! products, and the Cholesky vector update.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use estimators::generated::{
    mekf_flow, mekf_position, mekf_predict, mekf_reset, mekf_tof, mekf_yaw,
};
use estimators::mekf::{propagate, RejectReason};
use estimators::tolerances as tol;
use estimators::{FilterError, Mekf, MekfConfig, UpdateOutcome};
use linalg::{Matrix3, Matrix9, Quaternion, Vector3, Vector9};
use sim::sensors::Rng;

fn random_case(rng: &mut Rng) -> (Vector9<f64>, Quaternion<f64>) {
    let mut x = Vector9::zeros();
    for i in 0..6 {
        x[i] = rng.gaussian(1.0);
    }
    x[2] = 0.5 + rng.uniform(); // height in (0.5, 1.5)
    let q = Quaternion::from_euler(rng.gaussian(0.3), rng.gaussian(0.3), rng.gaussian(2.0));
    (x, q)
}

type Model = Box<dyn Fn(&Vector9<f64>, &Matrix3<f64>, f64, &mut [f64; 9]) -> f64>;

fn models() -> Vec<(&'static str, Model)> {
    let w = Vector3::new(0.3, -0.2, 0.1);
    vec![
        ("tof", Box::new(|x, r, _z, j| mekf_tof::tof(x, r, j))),
        (
            "flow_x",
            Box::new(move |x, r, z, j| mekf_flow::flow_x(x, r, &w, z, 0.01, j)),
        ),
        (
            "flow_y",
            Box::new(move |x, r, z, j| mekf_flow::flow_y(x, r, &w, z, 0.01, j)),
        ),
        (
            "position_x",
            Box::new(|x, r, _z, j| mekf_position::position_x(x, r, j)),
        ),
        (
            "position_y",
            Box::new(|x, r, _z, j| mekf_position::position_y(x, r, j)),
        ),
        (
            "position_z",
            Box::new(|x, r, _z, j| mekf_position::position_z(x, r, j)),
        ),
        ("yaw", Box::new(|x, r, _z, j| mekf_yaw::yaw(x, r, j))),
    ]
}

#[test]
fn measurement_jacobians_match_finite_differences() {
    let mut rng = Rng::new(1);
    let eps = 1e-6;
    for case in 0..50 {
        let (x, q) = random_case(&mut rng);
        let r = q.to_rotation_matrix();
        for (name, h) in models() {
            let mut jac = [0.0; 9];
            let h0 = h(&x, &r, x[2], &mut jac);
            assert!(h0.is_finite());
            let mut scratch = [0.0; 9];
            for k in 0..9 {
                let eval = |s: f64, scratch: &mut [f64; 9]| {
                    let mut xp = x;
                    let mut rp = r;
                    if k < 6 {
                        xp[k] += s;
                    } else {
                        // δ is a body-frame rotation: R ← R exp([s e_k]×).
                        let mut d = Vector3::zeros();
                        d[k - 6] = s;
                        rp = (q * Quaternion::exp(&d)).to_rotation_matrix();
                    }
                    // The flow models take the (clamped) height separately.
                    h(&xp, &rp, xp[2], scratch)
                };
                let fd = (eval(eps, &mut scratch) - eval(-eps, &mut scratch)) / (2.0 * eps);
                assert!(
                    (fd - jac[k]).abs() < tol::JACOBIAN_FD * (1.0 + fd.abs()),
                    "{name} case {case} d/dx{k}: generated {} vs fd {fd}",
                    jac[k]
                );
            }
        }
    }
}

fn random_spd(rng: &mut Rng) -> Matrix9<f64> {
    let a = Matrix9::from_fn(|_, _| rng.gaussian(1.0));
    a * a.transpose() + Matrix9::identity() * 0.1
}

#[test]
fn covariance_prediction_equals_dense_product() {
    let mut rng = Rng::new(2);
    for _ in 0..50 {
        let (x, q) = random_case(&mut rng);
        let r = q.to_rotation_matrix();
        let v = x.fixed_rows::<3, 3>();
        let w = rng.gaussian3(1.0);
        let a = rng.gaussian3(5.0);
        let dt = 0.01 + rng.uniform() * 0.02;
        let qd: [f64; 9] = core::array::from_fn(|_| rng.uniform() * 1e-3);
        let p = random_spd(&mut rng);
        let mut f = Matrix9::zeros();
        mekf_predict::transition_jacobian(&r, &v, &w, &a, dt, &mut f);
        let dense = f * p * f.transpose() + Matrix9::from_diagonal_array(qd);
        let mut gen = p;
        mekf_predict::predict_covariance(&r, &v, &w, &a, dt, &qd, &mut gen);
        for i in 0..9 {
            for j in i..9 {
                assert!(
                    (gen[(i, j)] - dense[(i, j)]).abs()
                        < tol::COVARIANCE_PRODUCT * (1.0 + dense[(i, j)].abs()),
                    "({i},{j}) {} vs {}",
                    gen[(i, j)],
                    dense[(i, j)]
                );
            }
        }
    }
}

#[test]
fn transition_jacobian_matches_finite_differences_of_the_mean_prediction() {
    let mut rng = Rng::new(3);
    let eps = 1e-6;
    for _ in 0..30 {
        let (x, q) = random_case(&mut rng);
        let p = x.fixed_rows::<3, 0>();
        let v = x.fixed_rows::<3, 3>();
        let w = rng.gaussian3(1.0);
        let a = rng.gaussian3(5.0);
        let dt = 0.01;
        let mut f = Matrix9::zeros();
        mekf_predict::transition_jacobian(&q.to_rotation_matrix(), &v, &w, &a, dt, &mut f);
        let (p0, v0, q0) = propagate(&p, &v, &q, &w, &a, dt);
        let err = |s: f64, k: usize| -> Vector9<f64> {
            let (mut pp, mut vp, mut qp) = (p, v, q);
            if k < 3 {
                pp[k] += s;
            } else if k < 6 {
                vp[k - 3] += s;
            } else {
                let mut d = Vector3::zeros();
                d[k - 6] = s;
                qp = q * Quaternion::exp(&d);
            }
            let (p1, v1, q1) = propagate(&pp, &vp, &qp, &w, &a, dt);
            let mut e = Vector9::zeros();
            e.set_fixed_rows::<3, 0>(&(p1 - p0));
            e.set_fixed_rows::<3, 3>(&(v1 - v0));
            e.set_fixed_rows::<3, 6>(&(q0.conjugate() * q1).log());
            e
        };
        for k in 0..9 {
            let col = (err(eps, k) - err(-eps, k)) * (0.5 / eps);
            for i in 0..9 {
                assert!(
                    (col[i] - f[(i, k)]).abs() < tol::TRANSITION_FD,
                    "F({i},{k}) = {} vs fd {}",
                    f[(i, k)],
                    col[i]
                );
            }
        }
    }
}

#[test]
fn reset_correction_equals_dense_product() {
    let mut rng = Rng::new(4);
    for _ in 0..30 {
        let d = rng.gaussian3(0.05);
        let p = random_spd(&mut rng);
        let dh = d.hat();
        let g3 = Matrix3::identity() - dh * 0.5 + dh * dh * (1.0 / 6.0);
        let mut g = Matrix9::identity();
        g.set_fixed_view::<3, 3, 6, 6>(&g3);
        let dense = g * p * g.transpose();
        let mut gen = p;
        mekf_reset::reset_covariance(&d, &mut gen);
        for i in 0..9 {
            for j in i..9 {
                assert!(
                    (gen[(i, j)] - dense[(i, j)]).abs()
                        < tol::RESET_PRODUCT * (1.0 + dense[(i, j)].abs())
                );
            }
        }
    }
}

fn filter_with_correlations(seed: u64) -> Mekf<f64> {
    let mut rng = Rng::new(seed);
    let mut f = Mekf::new(
        MekfConfig {
            gate_sigma: f64::INFINITY,
            ..MekfConfig::default()
        },
        Vector3::new(0.1, -0.2, 1.0),
        Quaternion::from_euler(0.1, -0.05, 0.7),
    )
    .unwrap();
    let a = Matrix9::from_fn(|_, _| rng.gaussian(0.1));
    f.set_covariance(&(a * a.transpose() + Matrix9::identity() * 0.01));
    f
}

#[test]
fn sequential_scalar_updates_equal_the_vector_update() {
    for seed in 0..10 {
        let mut a = filter_with_correlations(seed);
        let mut b = a.clone();
        let z = Vector3::new(0.15, -0.1, 1.05);
        assert_eq!(a.update_position(&z, 0.05), [UpdateOutcome::Fused; 3]);
        assert_eq!(b.update_position_vector(&z, 0.05), UpdateOutcome::Fused);
        for i in 0..9 {
            assert!(
                (a.state()[i] - b.state()[i]).abs() < tol::SEQUENTIAL_VS_VECTOR,
                "x{i}"
            );
            for j in 0..9 {
                let (pa, pb) = (a.covariance()[(i, j)], b.covariance()[(i, j)]);
                assert!(
                    (pa - pb).abs() < tol::SEQUENTIAL_VS_VECTOR,
                    "P({i},{j}) {pa} vs {pb}"
                );
            }
        }
        let dq = (a.attitude().conjugate() * b.attitude()).log().norm();
        assert!(dq < tol::SEQUENTIAL_VS_VECTOR, "attitude differs by {dq}");
        // The update actually did something (the test can fail).
        assert!(a.position()[0] > 0.1);
    }
}

#[test]
fn bad_measurements_are_counted_and_never_fused() {
    let mut f = filter_with_correlations(7);
    let before = f.clone();
    let nan = f64::NAN;
    assert_eq!(
        f.update_tof(nan, 0.01),
        UpdateOutcome::Rejected(RejectReason::NonFinite)
    );
    assert_eq!(
        f.update_tof(1.0, 0.0),
        UpdateOutcome::Rejected(RejectReason::NonFinite)
    );
    assert_eq!(
        f.update_tof(12.0, 0.01),
        UpdateOutcome::Rejected(RejectReason::OutOfRange)
    );
    assert_eq!(
        f.update_tof(-0.5, 0.01),
        UpdateOutcome::Rejected(RejectReason::OutOfRange)
    );
    assert_eq!(
        f.update_flow(1.0, f64::INFINITY, 2.0, 0.01)[0],
        UpdateOutcome::Rejected(RejectReason::NonFinite)
    );
    assert_eq!(
        f.update_flow(500.0, 0.0, 2.0, 0.01)[1],
        UpdateOutcome::Rejected(RejectReason::OutOfRange)
    );
    assert_eq!(
        f.update_flow(1.0, 0.0, 2.0, -0.01)[0],
        UpdateOutcome::Rejected(RejectReason::OutOfRange)
    );
    assert_eq!(
        f.update_position(&Vector3::new(nan, 0.0, 0.0), 0.01)[0],
        UpdateOutcome::Rejected(RejectReason::NonFinite)
    );
    assert_eq!(
        f.update_position(&Vector3::new(1e6, 0.0, 0.0), 0.01)[2],
        UpdateOutcome::Rejected(RejectReason::OutOfRange)
    );
    assert_eq!(
        f.update_yaw(nan, 0.1),
        UpdateOutcome::Rejected(RejectReason::NonFinite)
    );
    assert_eq!(
        f.add_imu(&Vector3::new(nan, 0.0, 0.0), &Vector3::zeros(), 0.001),
        Err(FilterError::NonFinite)
    );
    assert_eq!(
        f.add_imu(&Vector3::zeros(), &Vector3::zeros(), 0.0),
        Err(FilterError::InvalidTimeStep)
    );
    assert_eq!(f.state(), before.state());
    assert_eq!(f.covariance(), before.covariance());
    let s = f.stats();
    assert_eq!(
        (s.fused, s.rejected_non_finite, s.rejected_out_of_range),
        (0, 6, 5)
    );
}

#[test]
fn outliers_are_gated() {
    let mut f = Mekf::new(
        MekfConfig::<f64>::default(),
        Vector3::new(0.0, 0.0, 1.0),
        Quaternion::identity(),
    )
    .unwrap();
    // Height std 1 m, ToF std 2.5 mm: a 3.9 m reading is 2.9 σ away and fused...
    assert_eq!(f.update_tof(3.9, 0.0025), UpdateOutcome::Fused);
    assert!((f.position()[2] - 3.9).abs() < tol::FUSED_PULL_M);
    // ...after which a 1.0 m reading is ~1000 σ away: gated, counted, state unchanged.
    let z = f.position()[2];
    assert_eq!(f.update_tof(1.0, 0.0025), UpdateOutcome::Gated);
    assert_eq!(f.position()[2], z);
    assert_eq!(f.stats().gated, 1);
}

#[test]
fn initial_quaternion_is_normalised_or_rejected() {
    let c = MekfConfig::<f64>::default();
    let f = Mekf::new(c, Vector3::zeros(), Quaternion::new(2.0, 0.0, 0.0, 0.0)).unwrap();
    assert!((f.attitude().norm() - 1.0).abs() < tol::UNIT_NORM);
    let e = Mekf::new(c, Vector3::zeros(), Quaternion::new(0.0, 0.0, 0.0, 0.0)).unwrap_err();
    assert_eq!(e, FilterError::InvalidQuaternion);
    let e = Mekf::new(
        c,
        Vector3::zeros(),
        Quaternion::new(f64::NAN, 0.0, 0.0, 0.0),
    )
    .unwrap_err();
    assert_eq!(e, FilterError::InvalidQuaternion);
    let bad = MekfConfig { cov_min: -1.0, ..c };
    assert_eq!(
        Mekf::new(bad, Vector3::zeros(), Quaternion::identity()).unwrap_err(),
        FilterError::InvalidConfig
    );
}

#[test]
fn covariance_bounds_hold() {
    let mut f = Mekf::new(
        MekfConfig::<f64>::default(),
        Vector3::zeros(),
        Quaternion::identity(),
    )
    .unwrap();
    // Many predictions without measurements: P grows but stays within [1e-6, 100].
    for _ in 0..20000 {
        f.add_imu(
            &Vector3::new(0.1, 0.0, 0.0),
            &Vector3::new(0.0, 0.0, 9.81),
            0.001,
        )
        .unwrap();
    }
    let p = f.covariance();
    for i in 0..9 {
        assert!(p[(i, i)] >= 1e-6 && p[(i, i)] <= 100.0);
        for j in 0..9 {
            assert!(p[(i, j)].abs() <= 100.0 && p[(i, j)] == p[(j, i)]);
        }
    }
    assert_eq!(f.stats().predictions, 2000);
}

#[test]
fn attitude_reversion_only_when_not_flying() {
    let c = MekfConfig::<f64> {
        init_std_yaw: 1.0,
        ..MekfConfig::default()
    };
    let mut f = Mekf::new(c, Vector3::new(0.0, 0.0, 1.0), Quaternion::identity()).unwrap();
    // Turn the estimate to yaw ≈ 0.5 rad with precise yaw measurements (prior std 1 rad).
    for _ in 0..20 {
        f.update_yaw(0.5, 1e-3);
        f.finalize();
    }
    let yaw0 = f.attitude().to_euler().2;
    assert!((yaw0 - 0.5).abs() < tol::YAW_CONVERGED_RAD, "{yaw0}");
    let g = Vector3::new(0.0, 0.0, 9.81);
    let mut flying = f.clone();
    f.set_flying(false);
    for _ in 0..1000 {
        f.predict(&Vector3::zeros(), &g, 0.01).unwrap();
        flying.predict(&Vector3::zeros(), &g, 0.01).unwrap();
    }
    // (1 − 0.001)^1000 ≈ 0.37 of the angle remains (to first order in the blend).
    let ratio = f.attitude().to_euler().2 / yaw0;
    assert!(
        (ratio - 0.999f64.powi(1000)).abs() < tol::REVERSION_RATIO,
        "ratio {ratio}"
    );
    assert!((flying.attitude().to_euler().2 - yaw0).abs() < tol::ROUNDING_F64);
}

#[test]
fn thrust_only_prediction_while_flying() {
    let mk = |flying: bool| {
        let mut f = Mekf::new(
            MekfConfig::<f64>::default(),
            Vector3::zeros(),
            Quaternion::identity(),
        )
        .unwrap();
        f.set_flying(flying);
        // Lateral specific force of 1 m/s² for 1 s at level attitude.
        for _ in 0..100 {
            f.predict(&Vector3::zeros(), &Vector3::new(1.0, 0.0, 9.81), 0.01)
                .unwrap();
        }
        f.velocity_body()[0]
    };
    assert!(
        mk(true).abs() < tol::ROUNDING_F64,
        "flying: body-x accelerometer must be ignored"
    );
    assert!(
        (mk(false) - 1.0).abs() < tol::ROUNDING_F64,
        "on the ground: full accelerometer"
    );
}
