//! Thread CPU time per estimator call (f32), immune to the wall-clock inflation of a
//! loaded machine: `cargo run -p estimators --example cpu_time --release`.
//! Reads `/proc/thread-self/schedstat` (Linux); best of 5 rounds of 200 000 calls.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use estimators::{Madgwick, Mahony, Mekf, MekfConfig};
use linalg::{Quaternion, Vector3};
use std::hint::black_box;
use testkit::cpu_ns;

fn filter() -> Mekf<f32> {
    let mut f = Mekf::new(
        MekfConfig::default(),
        Vector3::new(0.1, -0.2, 1.0),
        Quaternion::from_euler(0.05, -0.03, 0.4),
    )
    .unwrap();
    for k in 0..200 {
        let _ = f.add_imu(
            &Vector3::new(0.01, -0.02, 0.03),
            &Vector3::new(0.0, 0.0, 9.81),
            0.001,
        );
        if k % 10 == 0 {
            let _ = f.update_flow(0.1, -0.1, 0.2, 0.01);
            let _ = f.update_tof(1.0, 0.0025);
        }
    }
    f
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
    let w = Vector3::new(0.01f32, -0.02, 0.03);
    let a = Vector3::new(0.0f32, 0.0, 9.81);
    let p = Vector3::new(0.1f32, -0.2, 1.0);
    let a2 = Vector3::new(0.1f32, -0.2, 9.81);
    println!("| call | CPU time |\n|---|---|");
    let mut f = filter();
    run("predict", || {
        let _ = black_box(f.predict(black_box(&w), black_box(&a), black_box(0.01)));
    });
    let mut f = filter();
    run("update_tof (1 scalar + reset)", || {
        black_box(f.update_tof(black_box(1.0), black_box(0.0025)));
    });
    let mut f = filter();
    run("update_flow (2 scalars + reset)", || {
        black_box(f.update_flow(
            black_box(0.1),
            black_box(-0.1),
            black_box(0.2),
            black_box(0.01),
        ));
    });
    let mut f = filter();
    run("update_position (3 scalars + reset)", || {
        black_box(f.update_position(black_box(&p), black_box(0.01)));
    });
    let mut f = filter();
    run("update_position_vector (Cholesky)", || {
        black_box(f.update_position_vector(black_box(&p), black_box(0.01)));
    });
    let mut f = filter();
    run("update_yaw (1 scalar + reset)", || {
        black_box(f.update_yaw(black_box(0.4), black_box(0.01)));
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
