//! Figures for `docs/estimation/`: the fr00 replay (flow + ToF) against the on-board
//! estimate, with the deck-axis mistake beside it.
//!
//! `RFR_DATA=../shared/data cargo run -p mission --example estimation_figures`
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../tests/common/mod.rs"]
mod common;

use common::replay::{replay_fr00, rms, FlowMapping, Row};
use plotters::prelude::*;
use std::path::Path;

fn xy_plot(path: &Path, rows: &[Row], swapped: &[Row]) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::new(path, (640, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut c = ChartBuilder::on(&root)
        .caption(
            "fr00: horizontal path, replayed MEKF vs on-board estimate",
            ("sans-serif", 16),
        )
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(-1.5f64..1.5, -1.2f64..1.2)?;
    c.configure_mesh().x_desc("x [m]").y_desc("y [m]").draw()?;
    c.draw_series(LineSeries::new(
        rows.iter().map(|r| (r.ref_p[0], r.ref_p[1])),
        BLACK.stroke_width(2),
    ))?
    .label("on-board Kalman")
    .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], BLACK));
    c.draw_series(LineSeries::new(
        rows.iter().map(|r| (r.p[0], r.p[1])),
        BLUE.stroke_width(2),
    ))?
    .label("rfr MEKF replay")
    .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], BLUE));
    c.draw_series(LineSeries::new(
        swapped.iter().map(|r| (r.p[0], r.p[1])),
        RED.mix(0.6),
    ))?
    .label("replay, deck axes not swapped (wrong)")
    .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], RED));
    c.configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

fn velocity_plot(path: &Path, rows: &[Row]) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::new(path, (760, 420)).into_drawing_area();
    root.fill(&WHITE)?;
    let t_end = rows.last().map_or(1.0, |r| r.t);
    let mut c = ChartBuilder::on(&root)
        .caption(
            "fr00: world velocity, replay (solid) vs on-board (dashed)",
            ("sans-serif", 16),
        )
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(0.0..t_end, -1.6f64..1.6)?;
    c.configure_mesh()
        .x_desc("t [s]")
        .y_desc("v [m/s]")
        .draw()?;
    for (k, col) in [(0usize, BLUE), (1, GREEN)] {
        c.draw_series(LineSeries::new(
            rows.iter().map(|r| (r.t, r.v[k])),
            col.stroke_width(2),
        ))?
        .label(if k == 0 { "vx" } else { "vy" })
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], col));
        c.draw_series(DashedLineSeries::new(
            rows.iter().map(|r| (r.t, r.ref_v[k])),
            4,
            3,
            col.into(),
        ))?;
    }
    c.configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Some(dir) = common::data_dir("estimation_figures") else {
        return Err("set RFR_DATA to the shared data folder".into());
    };
    let fr00 = dir.join("crazyflie/mekf/fr00");
    let rows = replay_fr00(&fr00, FlowMapping::Correct);
    let swapped = replay_fr00(&fr00, FlowMapping::AxesNotSwapped);
    let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/estimation");
    std::fs::create_dir_all(&out)?;
    xy_plot(&out.join("fr00_xy.svg"), &rows, &swapped)?;
    velocity_plot(&out.join("fr00_velocity.svg"), &rows)?;
    let (p, v, a) = rms(&rows);
    let (ps, vs, as_) = rms(&swapped);
    println!(
        "fr00 replay vs on-board: position {p:.3} m, velocity {v:.3} m/s, attitude {a:.2} deg"
    );
    println!(
        "axes not swapped:        position {ps:.3} m, velocity {vs:.3} m/s, attitude {as_:.2} deg"
    );
    Ok(())
}
