//! Figure-8 tracking report: flies `$RFR_DATA/trajectories/figure8.csv` at 1.0× and
//! 0.6× with the nominal and the mismatched plant (closed loop of
//! `mission::closed_loop`), writes four-panel SVG plots of the tracking errors
//! (position, attitude, velocity, angular velocity) to `docs/control/` and prints a
//! Markdown table of RMS / max errors.
//!
//! `RFR_DATA=../shared/data cargo run -p mission --example figure8_report --release`

#![allow(clippy::expect_used, clippy::unwrap_used)]

#[path = "../tests/common/mod.rs"]
mod common;

use common::{figure8, rfr_data};
use linalg::{so3, Vector3};
use mission::closed_loop::*;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

struct Series {
    t: Vec<f64>,
    /// position, attitude, velocity, angular velocity errors
    e: [Vec<Vector3<f64>>; 4],
}

fn errors(run: &TrackRun, dur: f64) -> Series {
    let mut s = Series {
        t: Vec::new(),
        e: Default::default(),
    };
    // every 5th controller sample: 100 Hz keeps the SVGs small (≈100 KB) and still
    // resolves the errors' content (below ≈10 Hz, the attitude loop's bandwidth)
    for x in run
        .log
        .iter()
        .step_by(5)
        .filter(|x| x.t >= -0.5 && x.t <= dur + 1.0)
    {
        let r = x.x.attitude.to_rotation_matrix();
        let rtr = r.transpose_mul(&x.r_ref);
        s.t.push(x.t);
        s.e[0].push(x.x.position - x.p_ref);
        s.e[1].push(so3::log(&x.r_ref.transpose_mul(&r)));
        s.e[2].push(x.x.velocity - x.v_ref);
        s.e[3].push(x.x.omega - rtr * x.w_ref);
    }
    s
}

/// RMS and max of the error norm over the trajectory (from the 100 Hz samples; the
/// tests' 500 Hz RMS differs in the third digit at most).
fn stats(s: &Series, dur: f64, k: usize) -> (f64, f64) {
    let mut se = 0.0;
    let mut n = 0;
    let mut mx = 0.0f64;
    for (t, e) in s.t.iter().zip(&s.e[k]) {
        if *t >= 0.0 && *t <= dur {
            let v = e.norm();
            se += v * v;
            n += 1;
            mx = mx.max(v);
        }
    }
    ((se / n as f64).sqrt(), mx)
}

fn plot(path: &Path, title: &str, s: &Series) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::new(path, (900, 1000)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 20))?;
    let panels = root.split_evenly((4, 1));
    let names = [
        ("position error", "mm", 1e3),
        (
            "attitude error log(R_refᵀR)",
            "deg",
            180.0 / std::f64::consts::PI,
        ),
        ("velocity error", "mm/s", 1e3),
        (
            "angular velocity error",
            "deg/s",
            180.0 / std::f64::consts::PI,
        ),
    ];
    let colors = [RED, RGBColor(0, 150, 0), BLUE];
    let t0 = *s.t.first().unwrap_or(&0.0);
    let t1 = *s.t.last().unwrap_or(&1.0);
    for (k, panel) in panels.iter().enumerate() {
        let (name, unit, scale) = names[k];
        let amax = s.e[k]
            .iter()
            .map(|v| v.amax() * scale)
            .fold(0.0f64, f64::max)
            .max(1e-6)
            * 1.1;
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("{name} [{unit}]"), ("sans-serif", 15))
            .margin(8)
            .x_label_area_size(28)
            .y_label_area_size(60)
            .build_cartesian_2d(t0..t1, -amax..amax)?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .light_line_style(WHITE)
            .draw()?;
        for (axis, label) in ["x", "y", "z"].iter().enumerate() {
            let c = colors[axis];
            chart
                .draw_series(LineSeries::new(
                    s.t.iter().zip(&s.e[k]).map(|(t, e)| (*t, e[axis] * scale)),
                    c.stroke_width(1),
                ))?
                .label(*label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
    }
    root.present()?;
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Some(data) = rfr_data() else {
        eprintln!("error: set RFR_DATA (e.g. RFR_DATA=../shared/data)");
        std::process::exit(2);
    };
    let out: PathBuf = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/control");
    std::fs::create_dir_all(&out)?;
    println!("| time scale | plant | position RMS / max [mm] | attitude RMS / max [deg] | velocity RMS / max [mm/s] | angular velocity RMS / max [deg/s] |");
    println!("|---|---|---|---|---|---|");
    for scale in [1.0, 0.6] {
        let traj = figure8(&data, scale);
        let dur = traj.duration();
        for (pname, plant) in [
            ("nominal", nominal_plant()),
            ("mismatch", mismatched_plant()),
        ] {
            let run = fly_trajectory::<f64>(
                &traj,
                &plant,
                tuned_gains(),
                control::Config::default(),
                3.0,
                1.0,
            );
            let s = errors(&run, dur);
            let st: Vec<(f64, f64)> = (0..4).map(|k| stats(&s, dur, k)).collect();
            let deg = 180.0 / std::f64::consts::PI;
            println!(
                "| {scale:.1}× | {pname} | {:.3} / {:.3} | {:.3} / {:.3} | {:.2} / {:.2} | {:.2} / {:.2} |",
                st[0].0 * 1e3,
                st[0].1 * 1e3,
                st[1].0 * deg,
                st[1].1 * deg,
                st[2].0 * 1e3,
                st[2].1 * 1e3,
                st[3].0 * deg,
                st[3].1 * deg
            );
            let file = out.join(format!("figure8_{pname}_x{scale:.1}.svg"));
            let title = format!(
                "figure-8 ×{scale:.1}, {pname} plant — tracking errors (RMS position {:.2} mm)",
                st[0].0 * 1e3
            );
            plot(&file, &title, &s)?;
        }
    }
    println!("\nplots written to docs/control/");
    Ok(())
}
