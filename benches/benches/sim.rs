//! `sim`: throughput of one 3D quadrotor step (f64, f32; four integrators) and of a
//! 10 s flight at 1 kHz with RK4, for two parameter sets: `full` has every term switched
//! on (first-order motors, drag, velocity moment, torque offset), `logging` is the
//! shipped 34.7 g parameter set (rigid body + instantaneous motors, no aerodynamic
//! terms, which takes the model's shortcuts). State, command and step size go through
//! `black_box`, so nothing is constant-folded.
#![allow(missing_docs)] // criterion's macros generate undocumented items
#![allow(clippy::unwrap_used, clippy::expect_used)] // setup code: a panic is a bench bug

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use linalg::Real;
use sim::{Integrator, MotorCommand, Quadrotor, QuadrotorState};
use std::hint::black_box;

fn model<T: Real>(full: bool) -> (Quadrotor<T>, QuadrotorState<T>, MotorCommand<T>) {
    bench_inputs::sim_model(full).expect("valid parameters")
}

fn step_bench<T: Real>(c: &mut Criterion, name: &str) {
    let mut g = c.benchmark_group(format!("sim_step_3d_{name}"));
    g.throughput(Throughput::Elements(1));
    for (set, full) in [("full", true), ("logging", false)] {
        let (quad, x, u) = model::<T>(full);
        for m in Integrator::ALL {
            g.bench_function(format!("{set}/{}", m.name()), |b| {
                b.iter(|| {
                    black_box(quad.step(
                        black_box(&x),
                        black_box(&u),
                        black_box(T::from_f64(1e-3)),
                        m,
                    ))
                })
            });
        }
    }
    g.finish();
}

fn flight_bench<T: Real>(c: &mut Criterion, name: &str) {
    let (quad, x0, u) = model::<T>(true);
    let mut g = c.benchmark_group(format!("sim_flight_10s_1khz_{name}"));
    g.throughput(Throughput::Elements(10_000));
    g.bench_function("full/rk4", |b| {
        b.iter(|| {
            let mut x = *black_box(&x0);
            let dt = black_box(T::from_f64(1e-3));
            for _ in 0..10_000 {
                x = quad.step(&x, black_box(&u), dt, Integrator::Rk4).unwrap();
            }
            black_box(x)
        })
    });
    g.finish();
}

fn benches(c: &mut Criterion) {
    step_bench::<f64>(c, "f64");
    step_bench::<f32>(c, "f32");
    flight_bench::<f64>(c, "f64");
    flight_bench::<f32>(c, "f32");
}

criterion_group!(sim_benches, benches);
criterion_main!(sim_benches);
