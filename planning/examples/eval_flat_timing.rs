//! Wall-clock timing of trajectory evaluation + flatness that resists a loaded machine:
//! the minimum over 3000 batches of 256 calls (a batch that was never descheduled).
//! The criterion benchmark (`cargo bench -p benches --bench planning`) is the reference;
//! this is the quick cross-check quoted in BENCHMARKS.md.
//!
//! ```text
//! cargo run -p planning --release --example eval_flat_timing
//! ```

use linalg::Real;
use planning::{flat_state, Piece, Trajectory, Vehicle};
use std::hint::black_box;
use std::time::Instant;

/// The benchmark's synthetic 10-piece trajectory (same generator).
fn trajectory<T: Real>() -> Option<Trajectory<T, 31>> {
    let mut rng = testkit::XorShift::new(0x9e37_79b9);
    let mut rnd = move || rng.symmetric();
    let mut t = Trajectory::new();
    for _ in 0..10 {
        let mut p = Piece::<T>::default();
        for a in 0..4 {
            for i in 0..8 {
                let scale = [1.0, 1.0, 0.2, 0.5][a] / (1 + i) as f64;
                p.p[a][i] = T::from_f64(rnd() * scale);
            }
        }
        p.p[2][0] = T::from_f64(0.7);
        p.duration = T::from_f64(0.7);
        t.push(p).ok()?;
    }
    Some(t)
}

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
    let Some(traj) = trajectory::<T>() else {
        eprintln!("bad synthetic trajectory");
        return;
    };
    let v = Vehicle::<T>::crazyflie21_logging();
    let times: Vec<T> = (0..64).map(|i| T::from_f64(i as f64 * 0.1093)).collect();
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
