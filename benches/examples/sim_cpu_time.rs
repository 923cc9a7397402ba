//! CPU time per 3D step, immune to other load on the machine: the thread's on-CPU time
//! from `/proc/thread-self/schedstat` (Linux; first field, ns) over 2 M steps, best of 5,
//! for each integrator, f64 and f32, two parameter sets (`full`: every model term on;
//! `logging`: the shipped 34.7 g set). Companion of `benches/benches/sim.rs`.
//!
//! Inputs: `bench_inputs::sim_model`, as the criterion bench.
//!
//! Run: `cargo run -p benches --release --example sim_cpu_time`
#![allow(clippy::unwrap_used, clippy::expect_used)] // a panic is a bug in this tool

use linalg::Real;
use sim::{Integrator, MotorCommand, Quadrotor, QuadrotorState};
use std::hint::black_box;
use testkit::cpu_ns;

fn setup<T: Real>(full: bool) -> (Quadrotor<T>, QuadrotorState<T>, MotorCommand<T>) {
    bench_inputs::sim_model(full).expect("valid parameters")
}

fn measure<T: Real>(full: bool, m: Integrator) -> f64 {
    let (quad, x0, u) = setup::<T>(full);
    let n = 2_000_000u64;
    let dt = T::from_f64(1e-4);
    let mut best = f64::MAX;
    for _ in 0..5 {
        let mut x = x0;
        let t0 = cpu_ns();
        for _ in 0..n {
            x = quad.step(black_box(&x), &u, dt, m).unwrap();
        }
        let t1 = cpu_ns();
        black_box(x);
        best = best.min((t1 - t0) as f64 / n as f64);
    }
    best
}

fn main() {
    println!(
        "| parameters | integrator | f64 ns/step | f32 ns/step | f64 M steps/s | f32 M steps/s |"
    );
    println!("|---|---|---:|---:|---:|---:|");
    for (name, full) in [("full", true), ("logging", false)] {
        for m in Integrator::ALL {
            let a = measure::<f64>(full, m);
            let b = measure::<f32>(full, m);
            println!(
                "| {name} | {} | {a:.0} | {b:.0} | {:.1} | {:.1} |",
                m.name(),
                1e3 / a,
                1e3 / b
            );
        }
    }
}
