//! Thread CPU time per estimator call (f32), immune to the wall-clock inflation of a
//! loaded machine: `cargo run -p benches --example estimators_cpu_time --release`.
//! Inputs: `bench_inputs`, as the criterion bench.
//! Reads `/proc/thread-self/schedstat` (Linux); best of 5 rounds of 200 000 calls.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use bench_inputs::{ACC, ACC_TILTED, GYRO, POSITION};
use estimators::{Madgwick, Mahony, Mekf};
use std::hint::black_box;
use testkit::cpu_ns;

fn filter() -> Mekf<f32> {
    bench_inputs::mekf_filter().expect("valid filter")
}

fn run(name: &str, mut op: impl FnMut()) {
    let n = 200_000;
    for _ in 0..10_000 {
        op();
    }
    let mut best = f64::MAX;
    for _ in 0..5 {
        let t0 = cpu_ns();
        for _ in 0..n {
            op();
        }
        best = best.min((cpu_ns() - t0) as f64 / n as f64);
    }
    println!("| `{name}` | {best:.0} ns |");
}

fn main() {
    let (w, a, p, a2) = (GYRO, ACC, POSITION, ACC_TILTED);
    println!("| call | CPU time |\n|---|---|");
    let mut f = filter();
    run("predict", || {
        let _ = black_box(f.predict(black_box(&w), black_box(&a), black_box(0.01)));
    });
    let mut f = filter();
    run("update_tof (1 scalar + reset)", || {
        black_box(f.update_tof(black_box(1.0), black_box(0.0025)));
        f.finalize();
    });
    let mut f = filter();
    run("update_flow (2 scalars + reset)", || {
        black_box(f.update_flow(
            black_box(0.1),
            black_box(-0.1),
            black_box(0.2),
            black_box(0.01),
        ));
        f.finalize();
    });
    let mut f = filter();
    run("update_position (3 scalars + reset)", || {
        black_box(f.update_position(black_box(&p), black_box(0.01)));
        f.finalize();
    });
    let mut f = filter();
    run("update_position_vector (Cholesky)", || {
        black_box(f.update_position_vector(black_box(&p), black_box(0.01)));
        f.finalize();
    });
    let mut f = filter();
    run("update_yaw (1 scalar + reset)", || {
        black_box(f.update_yaw(black_box(0.4), black_box(0.01)));
        f.finalize();
    });
    let mut m = Mahony::<f32>::default();
    run("Mahony", || {
        let _ = black_box(m.update(black_box(&w), black_box(&a2), black_box(0.001)));
    });
    let mut m = Madgwick::<f32>::default();
    run("Madgwick", || {
        let _ = black_box(m.update(black_box(&w), black_box(&a2), black_box(0.001)));
    });
}
