//! Wall-clock timing of trajectory evaluation + flatness that resists a loaded machine:
//! the minimum over 3000 batches of 256 calls (a batch that was never descheduled).
//! The criterion benchmark (`cargo bench -p benches --bench planning`) is the reference;
//! this is the quick cross-check quoted in BENCHMARKS.md. Inputs:
//! `bench_inputs::trajectory` and `trajectory_time`, as the criterion bench.
//!
//! ```text
//! cargo run -p benches --release --example eval_flat_timing
//! ```

use bench_inputs::{trajectory, trajectory_time};
use linalg::Real;
use planning::{flat_state, Vehicle};
use std::hint::black_box;
use std::time::Instant;

fn min_ns<R>(mut f: impl FnMut(usize) -> R) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..3000 {
        let t0 = Instant::now();
        for i in 0..256 {
            black_box(f(i & 63));
        }
        best = best.min(t0.elapsed().as_secs_f64() / 256.0);
    }
    best * 1e9
}

fn run<T: Real>(name: &str) {
    let traj = trajectory::<T>();
    let v = Vehicle::<T>::crazyflie21_logging();
    let times: Vec<T> = (0..64).map(trajectory_time::<T>).collect();
    let outs: Vec<_> = times.iter().map(|t| traj.eval(*t)).collect();
    let e = min_ns(|i| black_box(&traj).eval(black_box(times[i])));
    let f = min_ns(|i| flat_state(black_box(&v), black_box(&outs[i])));
    let ef = min_ns(|i| {
        let o = black_box(&traj).eval(black_box(times[i]));
        flat_state(black_box(&v), &o)
    });
    println!("{name}: eval {e:.1} ns, flatness {f:.1} ns, eval+flatness {ef:.1} ns");
}

fn main() {
    run::<f32>("f32");
    run::<f64>("f64");
}
