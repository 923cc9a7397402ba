//! `control`: one Lee controller step plus the power distribution, f32, as the
//! Crazyflie runs it (500 Hz, full feed-forward from jerk/snap through the controller's
//! own flatness map, yaw-priority mixing with battery compensation off and on).
//!
//! Inputs go through `black_box` and vary between iterations (a slowly moving
//! reference, a state with tracking errors), results go through `black_box`.
#![allow(missing_docs)] // criterion's macros generate undocumented items
#![allow(clippy::unwrap_used, clippy::expect_used)] // setup code: a panic is a bench bug

use bench_inputs::{lee_inputs as inputs, mixer_torque};
use control::{FeedForward, LeeGains, Mixer};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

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
        let mut ctrl = bench_inputs::lee_controller(LeeGains::firmware(), ff);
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
    let mut ctrl = bench_inputs::lee_controller(LeeGains::firmware(), FeedForward::Full);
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
            let tau = mixer_torque(i);
            black_box(mixer.distribute(black_box(0.34), black_box(&tau), None).pwm)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
