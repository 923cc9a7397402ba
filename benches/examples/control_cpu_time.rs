//! CPU time (not wall-clock) of one controller step + power distribution, f32, and of
//! its parts: on a shared, loaded machine criterion's wall-clock numbers mostly measure
//! the other processes. Reads the thread's on-CPU nanoseconds from
//! `/proc/thread-self/schedstat` (Linux only); prints the best of 5 runs.
//!
//! Inputs: `bench_inputs::lee_inputs`, as the criterion bench and the target benchmark.
//!
//! `cargo run -p benches --example control_cpu_time --release`
#![allow(clippy::unwrap_used, clippy::expect_used)]
use control::*;
use std::hint::black_box;
use testkit::cpu_ns;
fn main() {
    let inputs: Vec<(VehicleState<f32>, Setpoint<f32>)> =
        (0..64).map(bench_inputs::lee_inputs).collect();
    {
        // linalg's Real versions (libm), as the controller calls them
        let n = 20_000_000u64;
        let mut acc = 0.0f32;
        let t0 = cpu_ns();
        for i in 0..n {
            acc += linalg::Real::sqrt(black_box(1.0f32 + i as f32 * 1e-7));
        }
        println!(
            "Real::sqrt: {:.2} ns ({acc})",
            (cpu_ns() - t0) as f64 / n as f64
        );
        let t0 = cpu_ns();
        for i in 0..n {
            let (a, b) = linalg::Real::sin_cos(black_box(0.1f32 + i as f32 * 1e-7));
            acc += a + b;
        }
        println!(
            "Real::sin_cos: {:.2} ns ({acc})",
            (cpu_ns() - t0) as f64 / n as f64
        );
        let (x, sp) = &inputs[3];
        let Setpoint::Position(r) = sp else {
            unreachable!()
        };
        let t0 = cpu_ns();
        for _ in 0..n / 10 {
            black_box(control::flat::flat_attitude(
                black_box(&r.acceleration),
                &r.jerk,
                r.snap.as_ref(),
                r.yaw,
                r.yaw_rate,
                r.yaw_acceleration,
                9.81f32,
            ));
        }
        println!("flat: {:.2} ns", (cpu_ns() - t0) as f64 / (n / 10) as f64);
        let mixer = Mixer::<f32>::crazyflie();
        let t0 = cpu_ns();
        for i in 0..n / 10 {
            black_box(mixer.distribute(
                black_box(0.34),
                &bench_inputs::mixer_torque(i as usize),
                None,
            ));
        }
        println!("mixer: {:.2} ns", (cpu_ns() - t0) as f64 / (n / 10) as f64);
        let t0 = cpu_ns();
        for _ in 0..n / 10 {
            black_box(
                black_box(x.attitude)
                    .try_normalize()
                    .unwrap()
                    .to_rotation_matrix(),
            );
        }
        println!("q->R: {:.2} ns", (cpu_ns() - t0) as f64 / (n / 10) as f64);
    }
    for (name, ff, bat) in [
        ("full", FeedForward::Full, None),
        ("compat", FeedForward::FirmwareCompat, None),
        ("full+bat", FeedForward::Full, Some(3.8f32)),
    ] {
        let mut ctrl = bench_inputs::lee_controller(LeeGains::firmware(), ff);
        let mixer = Mixer::<f32>::crazyflie();
        let n = 2_000_000u64;
        let mut best = f64::MAX;
        for _ in 0..5 {
            let t0 = cpu_ns();
            for i in 0..n as usize {
                let (x, sp) = &inputs[i & 63];
                let out = ctrl.step(black_box(x), black_box(sp), black_box(0.002));
                black_box(
                    mixer
                        .distribute(out.command.thrust, &out.command.torque, black_box(bat))
                        .pwm,
                );
            }
            best = best.min((cpu_ns() - t0) as f64 / n as f64);
        }
        println!("{name}: {best:.1} ns CPU per step+power");
    }
}
