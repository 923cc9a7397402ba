//! Unit tests of the filter.

use super::*;

/// Everything observable of a filter, for bit-exact comparison.
fn snapshot(f: &Mekf<f32>) -> ([f32; 9], [[f32; 9]; 9], [f32; 4], MekfStats) {
    let q = f.attitude();
    let mut x = [0.0; 9];
    for i in 0..9 {
        x[i] = f.state()[i];
    }
    (x, f.covariance().data, [q.w, q.x, q.y, q.z], *f.stats())
}

fn run(f: &mut Mekf<f32>, steps: usize) {
    let g = Vector3::new(0.01, -0.02, 0.005);
    let a = Vector3::new(0.1, -0.05, 9.9);
    for k in 0..steps {
        f.add_imu(&g, &a, 0.002).unwrap();
        if k % 10 == 0 {
            f.update_tof(1.0, 0.01);
            f.update_flow(0.3, -0.2, 0.25, 0.01);
        }
        if k % 25 == 0 {
            f.update_position(&Vector3::new(0.05, 0.1, 1.0), 0.01);
        }
    }
}

#[test]
fn reinit_equals_new() {
    let cfg = MekfConfig::<f32> {
        proc_noise_acc_xy: 1.5,
        init_std_xy: 0.02,
        ..MekfConfig::default()
    };
    let (p0, q0) = (
        Vector3::new(0.5, -0.3, 1.0),
        Quaternion::from_axis_angle(&Vector3::new(0.0, 0.0, 1.0), 0.4),
    );
    // A used filter with another configuration, an accumulator half full, counters
    // non-zero and the flying flag cleared.
    let mut used = Mekf::new(
        MekfConfig::default(),
        Vector3::zeros(),
        Quaternion::identity(),
    )
    .unwrap();
    run(&mut used, 333);
    used.set_flying(false);
    used.update_tof(f32::NAN, 0.01);
    used.add_imu(&Vector3::zeros(), &Vector3::new(0.0, 0.0, 9.81), 0.002)
        .unwrap();
    used.reinit(&cfg, p0, q0).unwrap();
    let mut fresh = Mekf::new(cfg, p0, q0).unwrap();
    assert_eq!(snapshot(&used), snapshot(&fresh));
    assert_eq!(used.config(), fresh.config());
    // Same future: accumulator, flying flag and initial attitude were reset too.
    run(&mut used, 500);
    run(&mut fresh, 500);
    assert_eq!(snapshot(&used), snapshot(&fresh));
    used.set_flying(false);
    fresh.set_flying(false);
    run(&mut used, 100);
    run(&mut fresh, 100);
    assert_eq!(snapshot(&used), snapshot(&fresh));
}

#[test]
fn reinit_with_bad_arguments_leaves_filter_unchanged() {
    let mut f = Mekf::new(
        MekfConfig::<f32>::default(),
        Vector3::zeros(),
        Quaternion::identity(),
    )
    .unwrap();
    run(&mut f, 120);
    let before = snapshot(&f);
    let bad_cfg = MekfConfig {
        cov_min: -1.0,
        ..MekfConfig::default()
    };
    let q = Quaternion::identity();
    assert_eq!(
        f.reinit(&bad_cfg, Vector3::zeros(), q),
        Err(FilterError::InvalidConfig)
    );
    assert_eq!(
        f.reinit(
            &MekfConfig::default(),
            Vector3::zeros(),
            Quaternion::new(0.0, 0.0, 0.0, 0.0)
        ),
        Err(FilterError::InvalidQuaternion)
    );
    assert_eq!(
        f.reinit(&MekfConfig::default(), Vector3::new(f32::NAN, 0.0, 0.0), q),
        Err(FilterError::NonFinite)
    );
    assert_eq!(snapshot(&f), before);
}

/// A symmetric positive definite 9×9 with correlations (deterministic).
fn correlated_covariance() -> Matrix9<f64> {
    let a = Matrix9::from_fn(|i, j| (((i * 7 + j * 3) % 11) as f64 - 5.0) * 0.02);
    a * a.transpose() + Matrix9::identity() * 0.01
}

#[test]
fn scalar_update_is_the_joseph_form_and_exactly_symmetric() {
    let mut f = Mekf::new(
        MekfConfig::<f64>::default(),
        Vector3::zeros(),
        Quaternion::identity(),
    )
    .unwrap();
    let p0 = correlated_covariance();
    f.set_covariance(&p0);
    let h = [0.0, 0.3, 1.2, 0.0, 0.0, 0.0, -0.4, 0.0, 0.0];
    let (y, r) = (0.05, 0.01);
    assert_eq!(f.fuse(&h, y, r), UpdateOutcome::Fused);
    // Dense reference: k = P h / s, (I − k hᵀ) P (I − k hᵀ)ᵀ + r k kᵀ.
    let hv = Vector9::from_fn(|i, _| h[i]);
    let ph = p0 * hv;
    let s = hv.dot(&ph) + r;
    let k = ph * (1.0 / s);
    let a = Matrix9::from_fn(|i, j| f64::from(u8::from(i == j)) - k[i] * h[j]);
    let reference = a.sandwich(&p0) + (k * k.transpose()) * r;
    let p = f.covariance();
    for i in 0..9 {
        assert!(
            (f.state()[i] - k[i] * y).abs() < crate::tolerances::JOSEPH_VS_DENSE,
            "x{i}"
        );
        for j in 0..9 {
            assert!(
                (p[(i, j)] - reference[(i, j)]).abs() < crate::tolerances::JOSEPH_VS_DENSE,
                "P({i},{j}) {} vs {}",
                p[(i, j)],
                reference[(i, j)]
            );
            assert_eq!(p.data[i][j].to_bits(), p.data[j][i].to_bits());
        }
    }
}

/// The host and the Cortex-M4 run different loops of the same Joseph update; they
/// must give the same bits (the on-target golden cases pin the M4's results to the
/// host's).
#[test]
fn joseph_paths_are_bit_identical() {
    let base = correlated_covariance();
    let mut seed = 0x2545_f491_u32;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 17;
        seed ^= seed << 5;
        f64::from(seed) / f64::from(u32::MAX) - 0.5
    };
    for case in 0..200 {
        let mut k = [0.0; 9];
        let mut ph = [0.0; 9];
        for i in 0..9 {
            k[i] = next() * 2.0;
            ph[i] = next() * 3.0;
        }
        let s = 0.1 + next().abs();
        let bounds = (1e-6, 100.0);
        let (mut a, mut b) = (base, base);
        if case % 7 == 0 {
            a.data[2][5] = 1e3; // out of range: both must report it
            a.data[5][2] = 1e3;
            b = a;
        }
        if case % 7 == 3 {
            // In range one by one, but their sum is not: the entry-by-entry check decides.
            for (i, j) in [(0, 1), (3, 7)] {
                a.data[i][j] = 60.0;
                a.data[j][i] = 60.0;
            }
            b = a;
        }
        if case % 7 == 5 {
            a.data[1][8] = f64::NAN;
            a.data[8][1] = f64::NAN;
            b = a;
        }
        if case % 7 == 6 {
            // Diagonal entries below −hi, NaN and above hi: the inline floor and the
            // cold pass of the unrolled kernel must bound them as `bound_diag` does.
            a.data[4][4] = -1e3;
            a.data[7][7] = f64::NAN;
            a.data[2][2] = 1e3;
            b = a;
        }
        let w: [f64; 9] = core::array::from_fn(|i| ph[i] - s * 0.5 * k[i]);
        let ra = joseph_full_rows(&mut a, &k, &w, bounds);
        let rb = joseph_upper_mirror(&mut b, &k, &w, bounds);
        assert_eq!(ra, rb, "case {case}: in-bounds flags differ");
        for i in 0..9 {
            for j in 0..9 {
                assert_eq!(
                    a.data[i][j].to_bits(),
                    b.data[i][j].to_bits(),
                    "case {case} ({i},{j})"
                );
            }
        }
    }
}

#[test]
fn bound_fast_path_equals_the_full_pass() {
    let mut f = Mekf::new(
        MekfConfig::<f64>::default(),
        Vector3::zeros(),
        Quaternion::identity(),
    )
    .unwrap();
    let base = correlated_covariance();
    let cases: [fn(&mut Matrix9<f64>); 12] = [
        |_| {},
        |p| p.data[0][3] = 1e-40, // flushed
        |p| p.data[2][6] = 0.9 * (p.data[2][2] * p.data[6][6]).sqrt(), // correlation < 1
        |p| p.data[0][1] = -1e-40, // the first entry flushed
        |p| p.data[7][8] = 1e-40, // the last one
        |p| p.data[3][5] = -0.0,  // flushed to +0
        |p| p.data[1][2] = 0.0,
        |p| {
            p.data[0][8] = 1e-40;
            p.data[5][6] = -1e-300;
        },
        |p| p.data[2][6] = 1.5 * (p.data[2][2] * p.data[6][6]).sqrt(), // clamped
        |p| p.data[4][5] = f64::NAN,
        |p| p.data[1][1] = 1e3,  // a variance above cov_max scales its row
        |p| p.data[7][7] = 1e-9, // below cov_min
    ];
    for (n, c) in cases.iter().enumerate() {
        // Upper triangle as the generated prediction writes it; the lower one stale.
        let mut p = base;
        c(&mut p);
        for i in 0..9 {
            for j in 0..i {
                p.data[i][j] = -7.0;
            }
        }
        f.p = p;
        f.bound_covariance_full();
        let full = f.p;
        f.p = p;
        f.bound_covariance();
        for i in 0..9 {
            for j in 0..9 {
                assert_eq!(
                    full.data[i][j].to_bits(),
                    f.p.data[i][j].to_bits(),
                    "case {n} ({i},{j})"
                );
            }
        }
        f.p = p;
        assert_eq!(
            f.bound_covariance_in_range(),
            n < 8,
            "case {n}: fast path taken"
        );
    }
}

#[test]
fn scalar_update_falls_back_to_the_full_bound_pass() {
    let mut f = Mekf::new(
        MekfConfig::<f64>::default(),
        Vector3::zeros(),
        Quaternion::identity(),
    )
    .unwrap();
    f.set_covariance(&correlated_covariance());
    // A corrupted P (as after a bit flip): NaN and an out-of-range off-diagonal in
    // entries that a ToF-like row (h = e_z) leaves alone.
    f.p.data[3][4] = f64::NAN;
    f.p.data[4][3] = f64::NAN;
    f.p.data[0][1] = -1e3;
    f.p.data[1][0] = -1e3;
    f.p.data[5][5] = 1e-9;
    let mut h = [0.0; 9];
    h[2] = 1.0;
    assert_eq!(f.fuse(&h, 0.01, 1e-4), UpdateOutcome::Fused);
    let (lo, hi) = (f.config.cov_min, f.config.cov_max);
    let p = f.covariance();
    // NaN becomes +cov_max, −1e3 is clamped to −cov_max; both are then held to a
    // correlation of at most 1.
    let limit = |i: usize, j: usize| (p.data[i][i] * p.data[j][j]).sqrt().min(hi);
    assert_eq!(p.data[3][4], limit(3, 4), "NaN becomes the positive bound");
    assert_eq!(p.data[0][1], -limit(0, 1), "clamped to the negative bound");
    assert_eq!(p.data[5][5], lo, "diagonal floor");
    for i in 0..9 {
        for j in 0..9 {
            assert_eq!(p.data[i][j].to_bits(), p.data[j][i].to_bits());
        }
    }
}

/// Found by fuzzing: a std of 2.7e-21 px with a subnormal flow interval gives a
/// positive, finite but subnormal innovation variance whose inverse overflows; the
/// gain was ∞ and the state became NaN. Now refused as numeric, state unchanged.
#[test]
fn subnormal_innovation_variance_is_refused() {
    let mut f = Mekf::new(
        MekfConfig::<f32>::default(),
        Vector3::new(0.0, 0.0, 1.0),
        Quaternion::identity(),
    )
    .unwrap();
    let x0 = *f.state();
    let out = f.update_flow(0.0, 2.2e-9, 2.7e-21, 1e-40);
    // x: refused; y: its innovation is far outside the gate of that tiny variance.
    assert_eq!(
        out,
        [
            UpdateOutcome::Rejected(RejectReason::Numeric),
            UpdateOutcome::Gated
        ]
    );
    assert_eq!(*f.state(), x0);
    assert_eq!(f.stats().rejected_numeric, 1);
    assert!(f.covariance().is_finite());
}

/// Yaw of a quaternion (rad).
fn yaw_of(q: &Quaternion<f64>) -> f64 {
    q.to_euler().2
}

#[test]
fn attitude_measurement_pulls_the_attitude() {
    let mut f = Mekf::<f64>::new(
        MekfConfig::default(),
        Vector3::zeros(),
        Quaternion::identity(),
    )
    .unwrap();
    // Widen the attitude prior so that the measurement dominates.
    let mut p = *f.covariance();
    for i in 6..9 {
        p.data[i][i] = 0.1;
    }
    f.set_covariance(&p);
    // 0.3 rad about z and 0.1 rad about x: not a small angle, no gating.
    let qm = Quaternion::from_euler(0.1, 0.0, 0.3);
    for _ in 0..20 {
        let out = f.update_attitude(&qm, 0.01);
        assert_eq!(out, [UpdateOutcome::Fused; 3]);
        f.finalize();
    }
    let e = f.attitude().conjugate() * qm;
    let err = 2.0 * linalg::Real::acos(e.w.abs().min(1.0));
    assert!(err < 1e-3, "attitude error after 20 updates: {err} rad");
    assert!((yaw_of(&f.attitude()) - 0.3).abs() < 1e-3);
    // The attitude variance shrank towards the measurement's.
    assert!(f.covariance().data[8][8] < 1e-3);
    // q and −q are the same attitude: no jump.
    let before = f.attitude();
    f.update_attitude(&(-qm), 0.01);
    f.finalize();
    assert!(f.attitude().dot(&before).abs() > 1.0 - 1e-9);
}

#[test]
fn height_measurement_pulls_z() {
    let mut f = Mekf::<f64>::new(
        MekfConfig::default(),
        Vector3::zeros(),
        Quaternion::identity(),
    )
    .unwrap();
    assert_eq!(f.update_height(0.8, 0.05), UpdateOutcome::Fused);
    assert!((f.position()[2] - 0.8).abs() < 0.01, "{}", f.position()[2]);
    assert_eq!(f.position()[0], 0.0);
}

#[test]
fn bad_attitude_and_height_are_refused_and_counted() {
    let mut f = Mekf::<f32>::new(
        MekfConfig::default(),
        Vector3::zeros(),
        Quaternion::identity(),
    )
    .unwrap();
    let snap = snapshot(&f);
    let nf = RejectReason::NonFinite;
    let oor = RejectReason::OutOfRange;
    let q = Quaternion::<f32>::identity();
    let cases: [(Quaternion<f32>, f32, RejectReason); 6] = [
        (Quaternion::new(0.0, 0.0, 0.0, 0.0), 0.01, oor),
        (Quaternion::new(2.0, 0.0, 0.0, 0.0), 0.01, oor),
        (Quaternion::new(f32::NAN, 0.0, 0.0, 0.0), 0.01, nf),
        (Quaternion::new(1.0, f32::INFINITY, 0.0, 0.0), 0.01, nf),
        (q, -0.01, nf),
        (q, 0.0, nf),
    ];
    for (qm, std, why) in cases {
        assert_eq!(
            f.update_attitude(&qm, std),
            [UpdateOutcome::Rejected(why); 3]
        );
    }
    for (z, std, why) in [
        (f32::NAN, 0.1, nf),
        (1.0, -0.1, nf),
        (1.0, f32::NAN, nf),
        (1e6, 0.1, oor),
    ] {
        assert_eq!(f.update_height(z, std), UpdateOutcome::Rejected(why));
    }
    let st = f.stats();
    assert_eq!(st.rejected_non_finite, 4 + 3);
    assert_eq!(st.rejected_out_of_range, 2 + 1);
    assert_eq!(st.fused, 0);
    // Nothing but the counters changed.
    let after = snapshot(&f);
    assert_eq!((after.0, after.1, after.2), (snap.0, snap.1, snap.2));
}

#[test]
fn far_attitude_is_reacquired_not_locked_out() {
    let mut f = Mekf::<f64>::new(
        MekfConfig::default(),
        Vector3::zeros(),
        Quaternion::identity(),
    )
    .unwrap();
    // 1.5 rad of yaw against the 0.01 rad prior: gated.
    let qm = Quaternion::from_euler(0.0, 0.0, 1.5);
    for k in 1..ATTITUDE_REACQUIRE_AFTER {
        let out = f.update_attitude(&qm, 0.01);
        assert!(out.contains(&UpdateOutcome::Gated), "update {k}: {out:?}");
        assert_eq!(f.stats().attitude_reacquired, 0);
    }
    f.update_attitude(&qm, 0.01);
    assert_eq!(f.stats().attitude_reacquired, 1);
    assert!((yaw_of(&f.attitude()) - 1.5).abs() < 1e-9);
    // From now on it is tracked: the next measurement fuses.
    assert_eq!(f.update_attitude(&qm, 0.01), [UpdateOutcome::Fused; 3]);
}

/// The bound pass's fast check as it was, with its own `|P_ij| ≤ cov_max` test.
fn in_range_with_abs_test<T: Real>(p: &Matrix9<T>, lo: T, hi: T) -> bool {
    let mut ok = true;
    for i in 0..9 {
        ok &= p.data[i][i] >= lo && p.data[i][i] <= hi;
    }
    for i in 0..9 {
        for j in (i + 1)..9 {
            let a = p.data[i][j].abs();
            ok &= (a <= hi) & (a * a <= p.data[i][i] * p.data[j][j]);
        }
    }
    ok
}

#[test]
fn fast_bound_check_needs_no_abs_test() {
    // Variances at cov_max and entries one float step either side of it, for many
    // bounds (normal squares), in both precisions; NaN and ±∞ entries too.
    let mut rng = testkit::XorShift::new(0x9e37_79b9_7f4a_7c15);
    for n in 0..4000 {
        let e = 60.0 * rng.uniform() - 30.0;
        let hi64 = 10f64.powf(e);
        let hi32 = hi64 as f32;
        let lo64 = hi64 * 1e-8;
        let lo32 = hi32 * 1e-8;
        let k = n % 9;
        let (i, j) = (k.min(8 - k), 8 - k.min(8 - k));
        let (i, j) = if i == j { (0, 8) } else { (i, j) };
        let entries64 = [
            hi64,
            f64::from_bits(hi64.to_bits() + 1),
            f64::from_bits(hi64.to_bits() - 1),
            -f64::from_bits(hi64.to_bits() + 1),
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for (m, v) in entries64.iter().enumerate() {
            let mut f = Mekf::new(
                MekfConfig::<f64> {
                    cov_min: lo64,
                    cov_max: hi64,
                    ..MekfConfig::default()
                },
                Vector3::zeros(),
                Quaternion::identity(),
            )
            .unwrap();
            let mut p = Matrix9::<f64>::identity() * hi64;
            if m % 2 == 0 {
                p.data[j][j] = hi64 * 0.5 + hi64 * 0.5 * rng.uniform();
            }
            p.data[i][j] = *v;
            let want = in_range_with_abs_test(&p, lo64, hi64);
            f.p = p;
            assert_eq!(
                f.bound_covariance_in_range(),
                want,
                "f64 hi {hi64:e} v {v:e}"
            );
        }
        let entries32 = [
            hi32,
            f32::from_bits(hi32.to_bits() + 1),
            f32::from_bits(hi32.to_bits() - 1),
            -f32::from_bits(hi32.to_bits() + 1),
        ];
        for v in entries32 {
            let cfg = MekfConfig::<f32> {
                cov_min: lo32,
                cov_max: hi32,
                ..MekfConfig::default()
            };
            let Ok(mut f) = Mekf::new(cfg, Vector3::zeros(), Quaternion::identity()) else {
                continue;
            };
            let mut p = Matrix9::<f32>::identity() * hi32;
            p.data[i][j] = v;
            let want = (hi32 * hi32).is_normal() && in_range_with_abs_test(&p, lo32, hi32);
            f.p = p;
            assert_eq!(
                f.bound_covariance_in_range(),
                want,
                "f32 hi {hi32:e} v {v:e}"
            );
        }
    }
}
