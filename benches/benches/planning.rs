//! `planning`: one trajectory evaluation (position … snap, yaw … ψ̈) and one flatness map
//! call (rotation, ω, ω̇, thrust, torques, motor forces), f32 and f64, on a 10-piece
//! degree-7 trajectory shaped like the figure-8 (synthetic coefficients: the shared CSV
//! is not part of the repository). Times sweep all pieces (the piece search is a linear
//! scan); every input goes through `black_box`.
#![allow(missing_docs)] // criterion's macros generate undocumented items
#![allow(clippy::unwrap_used, clippy::expect_used)] // setup code: a panic is a bench bug

use bench_inputs::{trajectory, trajectory_time};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use linalg::Real;
use planning::{flat_state, Vehicle};
use std::hint::black_box;

fn bench<T: Real>(c: &mut Criterion, name: &str) {
    let traj = trajectory::<T>();
    let vehicle = Vehicle::<T>::crazyflie21_logging();
    let times: Vec<T> = (0..64).map(|i| trajectory_time::<T>(i)).collect();
    let outs: Vec<_> = times.iter().map(|t| traj.eval(*t)).collect();
    let mut g = c.benchmark_group(format!("planning_{name}"));
    g.throughput(Throughput::Elements(1));
    let mut i = 0usize;
    g.bench_function("eval", |b| {
        b.iter(|| {
            i = (i + 1) & 63;
            black_box(&traj).eval(black_box(times[i]))
        })
    });
    g.bench_function("flatness", |b| {
        b.iter(|| {
            i = (i + 1) & 63;
            flat_state(black_box(&vehicle), black_box(&outs[i]))
        })
    });
    g.bench_function("eval_flatness", |b| {
        b.iter(|| {
            i = (i + 1) & 63;
            let out = black_box(&traj).eval(black_box(times[i]));
            flat_state(black_box(&vehicle), &out)
        })
    });
    g.finish();
}

fn planning_benches(c: &mut Criterion) {
    bench::<f32>(c, "f32");
    bench::<f64>(c, "f64");
}

criterion_group!(benches, planning_benches);
criterion_main!(benches);
