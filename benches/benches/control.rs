//! `control`: one Lee controller step plus the power distribution, f32, as the
//! Crazyflie runs it (500 Hz, full feed-forward from jerk/snap through the controller's
//! own flatness map, yaw-priority mixing with battery compensation off and on).
//!
//! Inputs go through `black_box` and vary between iterations (a slowly moving
//! reference, a state with tracking errors), results go through `black_box`.
#![allow(missing_docs)] // criterion's macros generate undocumented items
#![allow(clippy::unwrap_used, clippy::expect_used)] // setup code: a panic is a bench bug

use control::{
    Config, FeedForward, LeeController, LeeGains, Mixer, Params, Reference, Setpoint, VehicleState,
};
use criterion::{criterion_group, criterion_main, Criterion};
use linalg::{Quaternion, Vector3};
use std::hint::black_box;

/// An aggressive reference and a state 1–2 cm / a few degrees off it, at phase `k`.
fn inputs(k: u32) -> (VehicleState<f32>, Setpoint<f32>) {
    let t = k as f32 * 0.002;
    let (s, c) = (1.7 * t).sin_cos();
    let r = Reference {
        position: Vector3::new(0.8 * s, 0.5 * c, 1.0),
        velocity: Vector3::new(1.36 * c, -0.85 * s, 0.0),
        acceleration: Vector3::new(-2.3 * s, -1.4 * c, 0.1),
        jerk: Vector3::new(-3.9 * c, 2.4 * s, 0.0),
        snap: Some(Vector3::new(6.7 * s, 4.1 * c, 0.0)),
        yaw: 0.3 * s,
        yaw_rate: 0.5 * c,
        yaw_acceleration: -0.85 * s,
        angular_velocity: None,
        angular_acceleration: None,
    };
    let x = VehicleState {
        position: r.position + Vector3::new(0.01, -0.02, 0.015),
        velocity: r.velocity + Vector3::new(-0.05, 0.02, 0.0),
        attitude: Quaternion::from_euler(0.1 * s - 0.05, 0.2 * c, 0.3 * s + 0.02),
        angular_velocity: Vector3::new(0.4 * c, -0.3 * s, 0.2),
    };
    (x, Setpoint::Position(r))
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("control");
    let inputs: Vec<_> = (0..64).map(inputs).collect();
    for (name, ff) in [
        ("lee_step+power/full", FeedForward::Full),
        (
            "lee_step+power/firmware_compat",
            FeedForward::FirmwareCompat,
        ),
    ] {
        let mut ctrl = LeeController::<f32>::new(
            LeeGains::firmware(),
            Params::crazyflie(0.0347),
            Config {
                feed_forward: ff,
                ..Config::default()
            },
        );
        let mixer = Mixer::<f32>::crazyflie();
        let mut i = 0usize;
        g.bench_function(name, |b| {
            b.iter(|| {
                let (x, sp) = &inputs[i & 63];
                i = i.wrapping_add(1);
                let out = ctrl.step(black_box(x), black_box(sp), black_box(0.002));
                let m = mixer.distribute(out.command.thrust, &out.command.torque, None);
                black_box(m.pwm)
            })
        });
    }
    let mut ctrl = LeeController::<f32>::new(
        LeeGains::firmware(),
        Params::crazyflie(0.0347),
        Config::default(),
    );
    let mixer = Mixer::<f32>::crazyflie();
    let mut i = 0usize;
    g.bench_function("lee_step+power/full+battery", |b| {
        b.iter(|| {
            let (x, sp) = &inputs[i & 63];
            i = i.wrapping_add(1);
            let out = ctrl.step(black_box(x), black_box(sp), black_box(0.002));
            let m = mixer.distribute(
                out.command.thrust,
                &out.command.torque,
                Some(black_box(3.8)),
            );
            black_box(m.pwm)
        })
    });
    let mut i = 0usize;
    g.bench_function("power_only", |b| {
        b.iter(|| {
            i = i.wrapping_add(1);
            let tau = Vector3::new(1e-3, -5e-4, (i & 7) as f32 * 1e-4);
            black_box(mixer.distribute(black_box(0.34), black_box(&tau), None).pwm)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
