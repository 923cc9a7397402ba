//! Estimator benchmarks (f32, host): MEKF prediction and each scalar update, Mahony,
//! Madgwick, and the `ahrs` crate's Madgwick/Mahony as peers.
//! Goals on the host: predict ≤ 300 ns, one scalar update ≤ 100 ns.
#![allow(clippy::expect_used, clippy::unwrap_used)] // benchmark setup, not flight code

use bench_inputs::{ACC, ACC_TILTED, GYRO, POSITION};
use criterion::{criterion_group, criterion_main, Criterion};
use estimators::{Madgwick, Mahony, Mekf};
use linalg::Vector3;
use std::hint::black_box;

fn filter() -> Mekf<f32> {
    bench_inputs::mekf_filter().expect("valid filter")
}

fn mekf(c: &mut Criterion) {
    let mut g = c.benchmark_group("estimators/mekf_f32");
    let (w, a) = (GYRO, ACC);
    let mut f = filter();
    g.bench_function("predict", |b| {
        b.iter(|| f.predict(black_box(&w), black_box(&a), black_box(0.01)))
    });
    let mut f = filter();
    g.bench_function("update_tof (1 scalar + reset)", |b| {
        b.iter(|| {
            let o = f.update_tof(black_box(1.0), black_box(0.0025));
            f.finalize();
            o
        })
    });
    let mut f = filter();
    g.bench_function("update_tof (1 scalar, reset left pending)", |b| {
        b.iter(|| f.update_tof(black_box(1.0), black_box(0.0025)))
    });
    let mut f = filter();
    g.bench_function("update_flow (2 scalars + reset)", |b| {
        b.iter(|| {
            let o = f.update_flow(
                black_box(0.1),
                black_box(-0.1),
                black_box(0.2),
                black_box(0.01),
            );
            f.finalize();
            o
        })
    });
    let mut f = filter();
    let p = POSITION;
    g.bench_function("update_position (3 scalars + reset)", |b| {
        b.iter(|| {
            let o = f.update_position(black_box(&p), black_box(0.01));
            f.finalize();
            o
        })
    });
    let mut f = filter();
    g.bench_function("update_position_vector (Cholesky, 3-vector)", |b| {
        b.iter(|| {
            let o = f.update_position_vector(black_box(&p), black_box(0.01));
            f.finalize();
            o
        })
    });
    let mut f = filter();
    g.bench_function("update_yaw (1 scalar + reset)", |b| {
        b.iter(|| {
            let o = f.update_yaw(black_box(0.4), black_box(0.01));
            f.finalize();
            o
        })
    });
    let mut f = filter();
    g.bench_function("add_imu (accumulate; predicts every 10th)", |b| {
        b.iter(|| f.add_imu(black_box(&w), black_box(&a), black_box(0.001)))
    });
    g.finish();
}

fn complementary(c: &mut Criterion) {
    let mut g = c.benchmark_group("estimators/complementary_f32");
    let (w, a) = (GYRO, ACC_TILTED);
    let mut m = Mahony::<f32>::default();
    g.bench_function("rfr Mahony", |b| {
        b.iter(|| m.update(black_box(&w), black_box(&a), black_box(0.001)))
    });
    let mut m = Madgwick::<f32>::default();
    g.bench_function("rfr Madgwick", |b| {
        b.iter(|| m.update(black_box(&w), black_box(&a), black_box(0.001)))
    });
    {
        use ahrs::Ahrs;
        let wn = ahrs_vec(&w);
        let an = ahrs_vec(&a);
        let mut m = ahrs::Madgwick::new(0.001f32, 0.01);
        g.bench_function("ahrs Madgwick (peer)", |b| {
            b.iter(|| {
                let _ = black_box(m.update_imu(black_box(&wn), black_box(&an)));
            })
        });
        let mut m = ahrs::Mahony::new(0.001f32, 0.4, 0.001);
        g.bench_function("ahrs Mahony (peer)", |b| {
            b.iter(|| {
                let _ = black_box(m.update_imu(black_box(&wn), black_box(&an)));
            })
        });
    }
    g.finish();
}

fn ahrs_vec(v: &Vector3<f32>) -> ahrs_na::Vector3<f32> {
    ahrs_na::Vector3::new(v[0], v[1], v[2])
}

criterion_group!(benches, mekf, complementary);
criterion_main!(benches);
