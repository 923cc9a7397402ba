//! Integrator trade-off: runtime vs step size vs accuracy for the four integrators on
//! the 3D model. Writes `docs/integrators.md` (table) and `docs/integrators.svg`
//! (error vs step and error vs runtime).
//!
//! Run: `cargo run -p sim --release --example integrator_table --features std [-- <folder>]`
//! (default folder: `docs/`).
//!
//! Scenario: the logging Crazyflie with every term on (first-order motors τ = 30 ms,
//! drag, velocity moment, torque offset), tilted, translating and spinning (|ω| ≈ 2.3
//! rad/s at start), a constant near-hover command with small differential torques,
//! 2 s. Reference: RK4 at 10 µs. Runtimes are wall-clock on the machine that ran the
//! command (noisy on a shared host); the error columns are deterministic.
#![allow(clippy::unwrap_used, clippy::expect_used)] // a panic is a bug in this tool

use linalg::{Quaternion, Real, Vector3};
use sim::{Integrator, MotorInput, Quadrotor, QuadrotorParams, QuadrotorState};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

const T_END: f64 = 2.0;
const STEPS: [f64; 8] = [0.02, 0.01, 0.005, 0.002, 0.001, 0.0005, 0.0002, 0.0001];

fn setup<T: Real>() -> (Quadrotor<T>, QuadrotorState<T>, MotorInput<T>) {
    let p = QuadrotorParams {
        motor_time_constant: 0.03,
        linear_drag: [0.01, 0.012, 0.02],
        velocity_moment: [[0.0, -2e-4], [2e-4, 0.0], [1e-5, -1e-5]],
        torque_offset: [1e-6, -2e-6, 5e-7],
        ..QuadrotorParams::crazyflie21_logging()
    };
    let quad = Quadrotor::<T>::new(&p).unwrap();
    let h = quad.hover_rpm();
    let f = T::from_f64;
    let x = QuadrotorState {
        position: Vector3::new(f(0.1), f(-0.2), T::ONE),
        velocity: Vector3::new(f(0.5), f(-0.3), f(0.2)),
        attitude: Quaternion::from_euler(f(0.2), f(-0.1), f(0.7)),
        omega: Vector3::new(f(1.0), f(-0.5), f(2.0)),
        motor_rpm: [h * f(0.95), h * f(1.02), h * f(1.01), h * f(0.99)],
    };
    let u = MotorInput::Rpm([h * f(1.01), h * f(0.995), h * f(1.003), h * f(0.999)]);
    (quad, x, u)
}

fn run(
    quad: &Quadrotor<f64>,
    x0: &QuadrotorState<f64>,
    u: &MotorInput<f64>,
    h: f64,
    m: Integrator,
) -> QuadrotorState<f64> {
    let n = (T_END / h).round() as usize;
    sim::simulate(quad, x0, u, T_END / n as f64, n, m).unwrap()
}

struct Row {
    m: Integrator,
    h: f64,
    pos: f64,
    att: f64,
    omega: f64,
    ns_per_step: f64,
    ms_per_sim_s: f64,
}

fn main() {
    let (quad, x0, u) = setup::<f64>();
    let reference = run(&quad, &x0, &u, 1e-5, Integrator::Rk4);
    let check = run(&quad, &x0, &u, 1e-5, Integrator::ExpRk4);
    let ref_err = (reference.position - check.position).norm();
    let mut rows = Vec::new();
    for m in Integrator::ALL {
        for &h in &STEPS {
            let x = run(&quad, &x0, &u, h, m);
            // Time it: repeat until ≥ 100 ms of work.
            let n = (T_END / h).round() as usize;
            let mut reps = 0usize;
            let start = Instant::now();
            while start.elapsed().as_secs_f64() < 0.1 {
                std::hint::black_box(run(&quad, std::hint::black_box(&x0), &u, h, m));
                reps += 1;
            }
            let secs = start.elapsed().as_secs_f64();
            let ns_per_step = secs * 1e9 / (reps * n) as f64;
            rows.push(Row {
                m,
                h,
                pos: (x.position - reference.position).norm(),
                att: (reference.attitude.conjugate() * x.attitude).log().norm(),
                omega: (x.omega - reference.omega).norm(),
                ns_per_step,
                ms_per_sim_s: ns_per_step * (1.0 / h) * 1e-6,
            });
        }
    }
    // An optional folder argument writes elsewhere (the course book's build figures).
    let docs = std::env::args_os()
        .nth(1)
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("..")
                .join("docs")
        });
    std::fs::create_dir_all(&docs).unwrap();
    std::fs::write(docs.join("integrators.md"), markdown(&rows, ref_err)).unwrap();
    std::fs::write(docs.join("integrators.svg"), svg(&rows)).unwrap();
    print!("{}", markdown(&rows, ref_err));
}

fn markdown(rows: &[Row], ref_err: f64) -> String {
    let mut s = String::new();
    s.push_str("# Integrator trade-off (3D model)\n\n");
    s.push_str(
        "Produced by `cargo run -p sim --release --example integrator_table --features std`\n",
    );
    s.push_str("(writes this file and `integrators.svg`). Do not edit by hand.\n\n");
    s.push_str(
        "Scenario: the 34.7 g logging Crazyflie with every model term on (first-order motors\n\
         τ = 30 ms, linear drag, velocity moment, torque offset), tilted, translating and\n\
         spinning (|ω₀| ≈ 2.3 rad/s), constant near-hover command with small differential\n\
         torques, simulated for 2 s. Errors are at t = 2 s against RK4 at 10 µs",
    );
    let _ = writeln!(s, " (which agrees\nwith RKMK4 at 10 µs to {ref_err:.1e} m). Runtimes are wall-clock, f64, one core of the");
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|l| l.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "unknown".to_string());
    let _ = writeln!(
        s,
        "machine that ran the command, whose 1-minute load average was {load} when the table\n\
         was written (on a shared host the times are inflated and only their ratios are\n\
         meaningful; see BENCHMARKS.md for criterion numbers). The error columns are\n\
         deterministic.\n"
    );
    s.push_str("| integrator | step [ms] | position error [m] | attitude error [rad] | ω error [rad/s] | ns / step | ms per simulated s |\n");
    s.push_str("|---|---:|---:|---:|---:|---:|---:|\n");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {:.2e} | {:.2e} | {:.2e} | {:.0} | {:.3} |",
            r.m.name(),
            r.h * 1e3,
            r.pos,
            r.att,
            r.omega,
            r.ns_per_step,
            r.ms_per_sim_s
        );
    }
    s.push_str("\nCheapest setting in the table that reaches a position error at 2 s of\n\n");
    s.push_str("| integrator | ≤ 1 mm | ≤ 1 µm |\n|---|---|---|\n");
    for m in Integrator::ALL {
        let best = |tol: f64| {
            rows.iter()
                .filter(|r| r.m == m && r.pos <= tol)
                .min_by(|a, b| a.ms_per_sim_s.total_cmp(&b.ms_per_sim_s))
                .map(|r| {
                    format!(
                        "{} ms step, {:.3} ms per simulated s",
                        r.h * 1e3,
                        r.ms_per_sim_s
                    )
                })
                .unwrap_or_else(|| "not reached".to_string())
        };
        let _ = writeln!(s, "| {} | {} | {} |", m.name(), best(1e-3), best(1e-6));
    }
    s.push_str(
        "\nThe exp-map variants cost a `sin_cos` and a normalisation per stage and keep\n\
         |q| = 1 without projection; all four re-normalise the quaternion once per step\n\
         (see `sim::dynamics`). The error floor near 1e-11 m is rounding in the\n\
         reference and the runs (2e5 and up to 2e4 steps).\n\n\
         ![error vs step and runtime](integrators.svg)\n",
    );
    s
}

fn lo(v: f64) -> f64 {
    v.max(1e-16).log10()
}

fn svg(rows: &[Row]) -> String {
    // Two log–log panels: position error vs step, position error vs runtime per sim-s.
    let (w, h) = (900.0, 380.0);
    let colors = ["#d62728", "#1f77b4", "#ff7f0e", "#2ca02c"];
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let emin = rows
        .iter()
        .map(|r| lo(r.pos))
        .fold(f64::MAX, f64::min)
        .floor();
    let emax = rows
        .iter()
        .map(|r| lo(r.pos))
        .fold(f64::MIN, f64::max)
        .ceil();
    type Axis = fn(&Row) -> f64;
    let panels: [(&str, Axis); 2] = [
        ("step size [s]", |r: &Row| lo(r.h)),
        ("runtime per simulated second [ms]", |r: &Row| {
            lo(r.ms_per_sim_s)
        }),
    ];
    for (pi, (label, fx)) in panels.iter().enumerate() {
        let x0 = 70.0 + pi as f64 * 440.0;
        let (pw, ph, y0) = (360.0, 280.0, 30.0);
        let xs: Vec<f64> = rows.iter().map(*fx).collect();
        let xmin = xs.iter().cloned().fold(f64::MAX, f64::min).floor();
        let xmax = xs.iter().cloned().fold(f64::MIN, f64::max).ceil();
        let px = |v: f64| x0 + (v - xmin) / (xmax - xmin) * pw;
        let py = |v: f64| y0 + ph - (v - emin) / (emax - emin) * ph;
        let _ = writeln!(
            s,
            r#"<rect x="{x0}" y="{y0}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
        );
        let mut d = xmin;
        while d <= xmax + 1e-9 {
            let _ = writeln!(
                s,
                r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">1e{d}</text>"#,
                px(d),
                y0 + ph + 16.0
            );
            d += 1.0;
        }
        let mut e = emin;
        while e <= emax + 1e-9 {
            let _ = writeln!(
                s,
                r##"<line x1="{x0}" x2="{:.1}" y1="{:.1}" y2="{:.1}" stroke="#ddd"/>"##,
                x0 + pw,
                py(e),
                py(e)
            );
            let _ = writeln!(
                s,
                r#"<text x="{:.1}" y="{:.1}" text-anchor="end">1e{e}</text>"#,
                x0 - 4.0,
                py(e) + 4.0
            );
            e += 2.0;
        }
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{label}</text>"#,
            x0 + pw / 2.0,
            y0 + ph + 34.0
        );
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="18" text-anchor="middle">position error at 2 s [m]</text>"#,
            x0 + pw / 2.0
        );
        for (k, m) in Integrator::ALL.iter().enumerate() {
            let pts: Vec<String> = rows
                .iter()
                .filter(|r| r.m == *m)
                .map(|r| format!("{:.1},{:.1}", px(fx(r)), py(lo(r.pos))))
                .collect();
            let dash = if k >= 2 {
                r#" stroke-dasharray="6,3""#
            } else {
                ""
            };
            let _ = writeln!(
                s,
                r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="2"{dash}/>"#,
                pts.join(" "),
                colors[k]
            );
            if pi == 0 {
                let _ = writeln!(
                    s,
                    r#"<text x="{:.1}" y="{:.1}" fill="{}">{}</text>"#,
                    x0 + pw - 90.0,
                    y0 + ph - 70.0 + 15.0 * k as f64,
                    colors[k],
                    m.name()
                );
            }
        }
    }
    s.push_str("</svg>\n");
    s
}
