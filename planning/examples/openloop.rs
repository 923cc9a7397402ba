//! Open-loop validation figures: the figure-8's flatness inputs flown in the `sim` 3D
//! model without feedback, errors against the reference.
//!
//! ```text
//! RFR_DATA=/path/to/shared/data cargo run -p planning --features std --example openloop
//! ```
//!
//! Writes `docs/planning/openloop_x1.0.svg`, `docs/planning/openloop_x0.6.svg` and prints
//! the Markdown table of `docs/planning/openloop.md`. The harness is the one the tests
//! use (`tests/common/openloop.rs`).

#[path = "../tests/common/openloop.rs"]
mod openloop;

use linalg::Vector3;
use openloop::{boundary_jumps, drift_bound, max_until, run, vehicle_for, Hold, Run, Sample};
use planning::csv::read_csv_file;
use planning::CfTrajectory;
use plotters::prelude::*;
use sim::QuadrotorParams;
use std::path::{Path, PathBuf};

fn rfr_data() -> Option<PathBuf> {
    testkit::data_dir("openloop example")
}

struct Curve {
    label: &'static str,
    color: RGBColor,
    samples: Vec<Sample>,
}

const FLOOR: f64 = 1e-16;

fn field(s: &Sample, k: usize) -> f64 {
    [s.pos, s.vel, s.rot, s.omega][k]
}

fn plot(
    path: &Path,
    title: &str,
    curves: &[Curve],
    bound: &[(f64, f64)],
) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::new(path, (900, 1100)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 18))?;
    let panels = root.split_evenly((4, 1));
    let names = [
        "position error ‖p − p_ref‖ [m]",
        "velocity error ‖v − v_ref‖ [m/s]",
        "rotation error ∠(R_refᵀR) [rad]",
        "angular velocity error ‖ω − ω_ref‖ [rad/s]",
    ];
    let t1 = curves
        .iter()
        .filter_map(|c| c.samples.last().map(|s| s.t))
        .fold(0.0, f64::max);
    for (k, panel) in panels.iter().enumerate() {
        let mut chart = ChartBuilder::on(panel)
            .caption(names[k], ("sans-serif", 14))
            .margin(8)
            .x_label_area_size(28)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..t1, -16.0..1.0)?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_label_formatter(&|v| format!("1e{v:.0}"))
            .light_line_style(WHITE)
            .draw()?;
        let lg = |v: f64| v.max(FLOOR).log10();
        if k == 0 {
            // Drawn first and wide, so the simulated curves show on top of it.
            let style = RGBColor(150, 150, 150).stroke_width(4);
            chart
                .draw_series(LineSeries::new(
                    bound.iter().map(|(t, b)| (*t, lg(*b))),
                    style,
                ))?
                .label("explained by the reference's jumps (drift_bound)")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], style));
        }
        for c in curves {
            let color = c.color;
            chart
                .draw_series(LineSeries::new(
                    c.samples.iter().step_by(5).map(|s| (s.t, lg(field(s, k)))),
                    color.stroke_width(1),
                ))?
                .label(c.label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 11))
            .draw()?;
    }
    root.present()?;
    Ok(())
}

fn row(name: &str, s: f64, first: f64, r: &Run) -> String {
    let a = max_until(&r.samples, first);
    let b = max_until(&r.samples, f64::INFINITY);
    format!(
        "| ×{s} | {name} | {:.1e} / {:.1e} | {:.1e} / {:.1e} | {:.1e} / {:.1e} | {:.1e} / {:.1e} |",
        a.pos, b.pos, a.vel, b.vel, a.rot, b.rot, a.omega, b.omega
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Some(data) = rfr_data() else {
        eprintln!("error: set RFR_DATA (e.g. RFR_DATA=../shared/data)");
        std::process::exit(2);
    };
    let csv = data.join("trajectories/figure8.csv");
    let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/planning");
    std::fs::create_dir_all(&out)?;
    let params = QuadrotorParams::crazyflie21_logging();
    let vehicle = vehicle_for::<f64>(&params);
    let lift = Vector3::new(0.0, 0.0, 0.7);
    let f64_traj: CfTrajectory<f64> = read_csv_file(&csv)?.translated(&lift, 0.0)?;
    let f32_traj: CfTrajectory<f32> =
        read_csv_file::<f32, 31>(&csv)?.translated(&Vector3::new(0.0, 0.0, 0.7), 0.0)?;
    let dt = 1e-3;
    println!("Max error before the first piece boundary / over the whole trajectory:\n");
    println!(
        "| time scale | run (1 kHz) | position [m] | velocity [m/s] | rotation [rad] | ω [rad/s] |"
    );
    println!("|---|---|---|---|---|---|");
    for s in [1.0, 0.6] {
        let traj = f64_traj.time_scaled(s)?;
        let t32 = f32_traj.time_scaled(s as f32)?;
        let dur = traj.duration();
        let first = traj.pieces()[0].duration;
        let stage = run(&traj, &params, dt, dur, Hold::Stage);
        let stage32 = run(&t32, &params, dt, dur, Hold::Stage);
        let zoh = run(&traj, &params, dt, dur, Hold::ZeroOrder);
        let mid = run(&traj, &params, dt, dur, Hold::ZeroOrderMid);
        for (name, r) in [
            ("RK4, stage-time input, f64", &stage),
            ("RK4, stage-time input, f32", &stage32),
            ("RK4, zero-order hold (step start), f64", &zoh),
            ("RK4, zero-order hold (step midpoint), f64", &mid),
        ] {
            println!("{}", row(name, s, first, r));
        }
        eprintln!(
            "×{s}: nominal motor forces {:.4}..{:.4} N, {} saturated steps",
            stage.force_range.1, stage.force_range.0, stage.saturated_steps
        );
        let jumps = boundary_jumps(&traj, &vehicle);
        let bound: Vec<(f64, f64)> = stage
            .samples
            .iter()
            .step_by(5)
            .map(|x| (x.t, drift_bound(&jumps, x.t, params.airframe.gravity)))
            .collect();
        let curves = [
            Curve {
                label: "RK4, stage-time input, f64",
                color: BLUE,
                samples: stage.samples,
            },
            Curve {
                label: "RK4, stage-time input, f32",
                color: RGBColor(0, 150, 0),
                samples: stage32.samples,
            },
            Curve {
                label: "zero-order hold, step start",
                color: RED,
                samples: zoh.samples,
            },
            Curve {
                label: "zero-order hold, step midpoint",
                color: RGBColor(230, 140, 0),
                samples: mid.samples,
            },
        ];
        let path = out.join(format!("openloop_x{s:.1}.svg"));
        plot(
            &path,
            &format!("figure-8 ×{s} open loop in sim (1 kHz, ideal motors, no aero)"),
            &curves,
            &bound,
        )?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
