//! `sim`: throughput of one 3D quadrotor step (f64, f32; four integrators) and of a
//! 10 s flight at 1 kHz with RK4, for two parameter sets: `full` has every term switched
//! on (first-order motors, drag, velocity moment, torque offset), `logging` is the
//! shipped 34.7 g parameter set (rigid body + instantaneous motors, no aerodynamic
//! terms, which takes the model's shortcuts). State, command and step size go through
//! `black_box`, so nothing is constant-folded.
#![allow(missing_docs)] // criterion's macros generate undocumented items
#![allow(clippy::unwrap_used, clippy::expect_used)] // setup code: a panic is a bench bug

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use linalg::{Quaternion, Real, Vector3};
use sim::{Integrator, MotorInput, Quadrotor, QuadrotorParams, QuadrotorState};
use std::hint::black_box;

fn model<T: Real>(full: bool) -> (Quadrotor<T>, QuadrotorState<T>, MotorInput<T>) {
    let p = if full {
        QuadrotorParams {
            motor_time_constant: 0.03,
            linear_drag: [0.01, 0.012, 0.02],
            velocity_moment: [[0.0, -2e-4], [2e-4, 0.0], [1e-5, -1e-5]],
            torque_offset: [1e-6, -2e-6, 5e-7],
            ..QuadrotorParams::crazyflie21_logging()
        }
    } else {
        QuadrotorParams::crazyflie21_logging()
    };
    let quad = Quadrotor::<T>::new(&p).unwrap();
    let mut x = quad.hover_state(Vector3::new(T::ZERO, T::ZERO, T::ONE));
    x.velocity = Vector3::new(T::from_f64(0.3), T::from_f64(-0.2), T::from_f64(0.1));
    x.attitude = Quaternion::from_euler(T::from_f64(0.1), T::from_f64(-0.05), T::from_f64(0.5));
    x.omega = Vector3::new(T::from_f64(0.5), T::from_f64(-0.3), T::from_f64(1.0));
    let h = quad.hover_rpm();
    let u = MotorInput::Rpm([
        h * T::from_f64(1.001),
        h * T::from_f64(0.999),
        h * T::from_f64(1.0005),
        h * T::from_f64(0.9995),
    ]);
    (quad, x, u)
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
