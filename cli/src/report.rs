//! Flight outputs: `flight.csv` (SI units, one row per controller tick) and a
//! self-contained `report.html` (inline SVG plots, no scripts, no network).

use anyhow::{Context, Result};
use mission::flight::{Flight, Sample};
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// Writes `flight.csv`.
pub fn write_csv(path: &Path, flight: &Flight) -> Result<()> {
    let mut w = csv::Writer::from_path(path)
        .with_context(|| format!("cannot create {}", path.display()))?;
    w.write_record([
        "t",
        "x_ref",
        "y_ref",
        "z_ref",
        "x",
        "y",
        "z",
        "x_est",
        "y_est",
        "z_est",
        "vx",
        "vy",
        "vz",
        "vx_est",
        "vy_est",
        "vz_est",
        "roll",
        "pitch",
        "yaw",
        "roll_est",
        "pitch_est",
        "yaw_est",
        "wx",
        "wy",
        "wz",
        "thrust",
        "tau_x",
        "tau_y",
        "tau_z",
        "pwm1",
        "pwm2",
        "pwm3",
        "pwm4",
        "saturated",
    ])?;
    for s in &flight.samples {
        let (r, p, y) = s.x.attitude.to_euler();
        let (re, pe, ye) = s.q_est.to_euler();
        let mut row: Vec<String> = vec![format!("{:.4}", s.t)];
        let vals = [
            s.p_ref[0],
            s.p_ref[1],
            s.p_ref[2],
            s.x.position[0],
            s.x.position[1],
            s.x.position[2],
            s.p_est[0],
            s.p_est[1],
            s.p_est[2],
            s.x.velocity[0],
            s.x.velocity[1],
            s.x.velocity[2],
            s.v_est[0],
            s.v_est[1],
            s.v_est[2],
            r,
            p,
            y,
            re,
            pe,
            ye,
            s.x.omega[0],
            s.x.omega[1],
            s.x.omega[2],
            s.thrust,
            s.torque[0],
            s.torque[1],
            s.torque[2],
        ];
        row.extend(vals.iter().map(|v| format!("{v:.6e}")));
        row.extend(s.pwm.iter().map(|v| v.to_string()));
        row.push(u8::from(s.saturated).to_string());
        w.write_record(&row)?;
    }
    w.flush()?;
    Ok(())
}

/// One line series of a plot.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: &'static str,
    /// Colour.
    pub color: RGBColor,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
}

/// What a plot shows; rendered to SVG (report) or PNG (`--png`) by the same code.
#[derive(Debug, Clone)]
pub enum Spec {
    /// Line (or, with `dots`, point) series over a common x axis.
    Lines {
        /// x-axis label.
        x_label: &'static str,
        /// y-axis label.
        y_label: &'static str,
        /// The series.
        series: Vec<Series>,
        /// Draw points instead of lines.
        dots: bool,
    },
    /// 3D path: reference and actual positions.
    Path3d {
        /// Reference positions.
        reference: Vec<[f64; 3]>,
        /// Actual positions.
        actual: Vec<[f64; 3]>,
    },
}

/// A plot: file stem (for PNG export), title, content.
#[derive(Debug, Clone)]
pub struct Plot {
    /// File stem.
    pub stem: String,
    /// Title.
    pub title: String,
    /// Content.
    pub spec: Spec,
}

/// Pixel size of a plot.
fn size(spec: &Spec) -> (u32, u32) {
    match spec {
        Spec::Lines { .. } => (720, 260),
        Spec::Path3d { .. } => (720, 480),
    }
}

fn perr<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow::anyhow!("plot: {e:?}")
}

/// Draws `plot` on any plotters backend.
fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    plot: &Plot,
) -> Result<()> {
    root.fill(&WHITE).map_err(perr)?;
    match &plot.spec {
        Spec::Lines {
            x_label,
            y_label,
            series,
            dots,
        } => draw_lines(&root, &plot.title, x_label, y_label, series, *dots)?,
        Spec::Path3d { reference, actual } => draw_path3d(&root, reference, actual)?,
    }
    root.present().map_err(perr)?;
    Ok(())
}

fn draw_lines<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    dots: bool,
) -> Result<()> {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for s in series {
        for &(x, y) in &s.points {
            if x.is_finite() && y.is_finite() {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    if x0 >= x1 {
        (x0, x1) = (x0.min(0.0) - 1.0, x1.max(0.0) + 1.0);
    }
    if y0 >= y1 {
        (y0, y1) = (y0.min(0.0) - 1.0, y1.max(0.0) + 1.0);
    }
    let pad = 0.05 * (y1 - y0);
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
        .map_err(perr)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(perr)?;
    for s in series {
        let c = s.color;
        let finite = s
            .points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite());
        // In a dot plot, a two-point series is a reference line (a bound), drawn as one.
        let anno = if dots && s.points.len() != 2 {
            chart
                .draw_series(finite.map(|p| Circle::new(p, 2, c.filled())))
                .map_err(perr)?
        } else {
            chart
                .draw_series(LineSeries::new(finite, c.stroke_width(2)))
                .map_err(perr)?
        };
        anno.label(s.label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(perr)?;
    Ok(())
}

fn draw_path3d<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    reference: &[[f64; 3]],
    actual: &[[f64; 3]],
) -> Result<()> {
    let bounds = |i: usize| {
        let (mut lo, mut hi) = (f64::MAX, f64::MIN);
        for p in reference.iter().chain(actual) {
            if p[i].is_finite() {
                lo = lo.min(p[i]);
                hi = hi.max(p[i]);
            }
        }
        if lo >= hi {
            (lo.min(0.0) - 0.5, hi.max(0.0) + 0.5)
        } else {
            (lo - 0.1, hi + 0.1)
        }
    };
    let ((xl, xh), (yl, yh), (zl, zh)) = (bounds(0), bounds(1), bounds(2));
    let mut chart = ChartBuilder::on(root)
        .caption("3D path", ("sans-serif", 16))
        .margin(10)
        .build_cartesian_3d(xl..xh, zl.min(0.0)..zh, yl..yh)
        .map_err(perr)?;
    chart.with_projection(|mut p| {
        p.pitch = 0.5;
        p.yaw = 0.6;
        p.scale = 0.85;
        p.into_matrix()
    });
    chart.configure_axes().draw().map_err(perr)?;
    for (label, color, pts) in [("reference", REF, reference), ("actual", TRUE, actual)] {
        chart
            .draw_series(LineSeries::new(
                pts.iter().map(|p| (p[0], p[2], p[1])),
                color.stroke_width(2),
            ))
            .map_err(perr)?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .draw()
        .map_err(perr)?;
    Ok(())
}

/// Renders a plot as an SVG string.
pub fn to_svg(plot: &Plot) -> Result<String> {
    let mut svg = String::new();
    draw(
        SVGBackend::with_string(&mut svg, size(&plot.spec)).into_drawing_area(),
        plot,
    )?;
    Ok(svg)
}

/// Renders a plot as a PNG file at 2× the SVG's pixel size (`crate::raster`).
pub fn to_png(plot: &Plot, font: &ab_glyph::FontVec, path: &Path) -> Result<()> {
    let (w, h) = size(&plot.spec);
    let s = crate::raster::SCALE as u32;
    let mut buf = vec![255u8; (w * s * h * s * 3) as usize];
    draw(
        crate::raster::Scaled::new(&mut buf, (w, h), font).into_drawing_area(),
        plot,
    )?;
    crate::raster::write_png(path, &buf, (w * s, h * s))
}

/// Writes `<stem>.png` for every plot into `dir`.
pub fn write_pngs(dir: &Path, plots: &[Plot]) -> Result<Vec<std::path::PathBuf>> {
    let font = crate::raster::load_font()?;
    let mut out = Vec::new();
    for p in plots {
        let f = dir.join(format!("{}.png", p.stem));
        to_png(p, &font, &f)?;
        out.push(f);
    }
    Ok(out)
}

fn lines(stem: &str, title: &str, y_label: &'static str, series: Vec<Series>) -> Plot {
    Plot {
        stem: stem.into(),
        title: title.into(),
        spec: Spec::Lines {
            x_label: "t [s]",
            y_label,
            series,
            dots: false,
        },
    }
}

const REF: RGBColor = RGBColor(30, 100, 200);
const TRUE: RGBColor = RGBColor(220, 60, 40);
const EST: RGBColor = RGBColor(40, 160, 70);
const EXTRA: RGBColor = RGBColor(150, 80, 180);
const BLACK_RGB: RGBColor = RGBColor(0, 0, 0);

fn pts(samples: &[Sample], f: impl Fn(&Sample) -> f64) -> Vec<(f64, f64)> {
    samples.iter().map(|s| (s.t, f(s))).collect()
}

/// All plots of a flight.
pub fn flight_plots(flight: &Flight) -> Result<Vec<Plot>> {
    let s = &flight.samples;
    let mut out = Vec::new();
    let axes = ["x", "y", "z"];
    let trio = |r: Vec<(f64, f64)>, a: Vec<(f64, f64)>, e: Vec<(f64, f64)>| {
        vec![
            Series {
                label: "reference",
                color: REF,
                points: r,
            },
            Series {
                label: "actual",
                color: TRUE,
                points: a,
            },
            Series {
                label: "estimate",
                color: EST,
                points: e,
            },
        ]
    };
    for (i, a) in axes.iter().enumerate() {
        out.push(lines(
            &format!("position_{a}"),
            &format!("Position {a}"),
            "m",
            trio(
                pts(s, |x| x.p_ref[i]),
                pts(s, |x| x.x.position[i]),
                pts(s, |x| x.p_est[i]),
            ),
        ));
    }
    for (i, a) in axes.iter().enumerate() {
        out.push(lines(
            &format!("velocity_{a}"),
            &format!("Velocity {a}"),
            "m/s",
            trio(
                pts(s, |x| x.v_ref[i]),
                pts(s, |x| x.x.velocity[i]),
                pts(s, |x| x.v_est[i]),
            ),
        ));
    }
    let euler = |q: &linalg::Quaternion<f64>, i: usize| {
        let (r, p, y) = q.to_euler();
        [r, p, y][i].to_degrees()
    };
    for (i, a) in ["roll", "pitch", "yaw"].iter().enumerate() {
        out.push(lines(
            &format!("attitude_{a}"),
            &format!("Attitude {a}"),
            "deg",
            vec![
                Series {
                    label: "actual",
                    color: TRUE,
                    points: pts(s, |x| euler(&x.x.attitude, i)),
                },
                Series {
                    label: "estimate",
                    color: EST,
                    points: pts(s, |x| euler(&x.q_est, i)),
                },
            ],
        ));
    }
    let colors = [REF, TRUE, EST, EXTRA];
    out.push(lines(
        "angular_velocity",
        "Angular velocity (body)",
        "rad/s",
        (0..3)
            .map(|i| Series {
                label: ["ωx", "ωy", "ωz"][i],
                color: colors[i],
                points: pts(s, |x| x.x.omega[i]),
            })
            .collect(),
    ));
    out.push(lines(
        "errors",
        "Errors",
        "m",
        vec![
            Series {
                label: "tracking |p − p_ref|",
                color: TRUE,
                points: pts(s, |x| (x.x.position - x.p_ref).norm()),
            },
            Series {
                label: "estimation |p̂ − p|",
                color: EST,
                points: pts(s, |x| (x.p_est - x.x.position).norm()),
            },
        ],
    ));
    out.push(lines(
        "motors",
        "Motor commands",
        "PWM",
        (0..4)
            .map(|m| Series {
                label: ["M1", "M2", "M3", "M4"][m],
                color: colors[m],
                points: pts(s, |x| f64::from(x.pwm[m])),
            })
            .collect(),
    ));
    let v3 = |v: &linalg::Vector3<f64>| [v[0], v[1], v[2]];
    out.push(Plot {
        stem: "path3d".into(),
        title: "3D path".into(),
        spec: Spec::Path3d {
            reference: s.iter().map(|x| v3(&x.p_ref)).collect(),
            actual: s.iter().map(|x| v3(&x.x.position)).collect(),
        },
    });
    Ok(out)
}

/// Plots of a reference trajectory: position, velocity, acceleration per axis, and the
/// tilt the flatness map implies (angle between thrust and vertical).
pub fn reference_plots(m: &mission::scenario::Mission) -> Result<Vec<Plot>> {
    let n = 600;
    let ts: Vec<f64> = (0..=n).map(|i| m.duration * i as f64 / n as f64).collect();
    let refs: Vec<_> = ts.iter().map(|&t| (t, m.reference(t))).collect();
    let mut out = Vec::new();
    let colors = [REF, TRUE, EST];
    for (stem, title, unit, get) in [
        ("position", "Position", "m", 0usize),
        ("velocity", "Velocity", "m/s", 1),
        ("acceleration", "Acceleration", "m/s²", 2),
    ] {
        let series: Vec<Series> = (0..3)
            .map(|i| Series {
                label: ["x", "y", "z"][i],
                color: colors[i],
                points: refs
                    .iter()
                    .map(|(t, r)| (*t, [r.pos, r.vel, r.acc][get][i]))
                    .collect(),
            })
            .collect();
        out.push(lines(stem, title, unit, series));
    }
    let tilt: Vec<(f64, f64)> = refs
        .iter()
        .map(|(t, r)| {
            let f = r.acc + linalg::Vector3::new(0.0, 0.0, 9.81);
            (
                *t,
                f.z()
                    .atan2((f.x() * f.x() + f.y() * f.y()).sqrt())
                    .to_degrees(),
            )
        })
        .map(|(t, elev)| (t, 90.0 - elev))
        .collect();
    out.push(lines(
        "tilt",
        "Tilt from flatness",
        "deg",
        vec![Series {
            label: "tilt",
            color: TRUE,
            points: tilt,
        }],
    ));
    Ok(out)
}

/// Plots of a sweep: tracking RMS per seed (crashes at the top edge), its empirical CDF
/// against the bound, and the CDF of the MEKF's per-run mean NEES.
pub fn sweep_plots(runs: &[mission::sweep::Run], bound: f64) -> Result<Vec<Plot>> {
    let ok: Vec<(f64, f64, Option<f64>)> = runs
        .iter()
        .filter_map(|r| r.summary.as_ref().ok().map(|s| (r.draw.seed as f64, s)))
        .filter(|(_, s)| s.crash.is_none())
        .map(|(seed, s)| (seed, s.tracking_rms * 1e3, s.nees_mean))
        .collect();
    let crashed: Vec<f64> = runs
        .iter()
        .filter(|r| r.summary.as_ref().map_or(true, |s| s.crash.is_some()))
        .map(|r| r.draw.seed as f64)
        .collect();
    let top = ok.iter().map(|x| x.1).fold(bound * 1e3, f64::max) * 1.05;
    let seeds: Vec<f64> = runs.iter().map(|r| r.draw.seed as f64).collect();
    let (s0, s1) = seeds
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &s| (a.min(s), b.max(s)));
    let mut out = vec![Plot {
        stem: "tracking_per_seed".into(),
        title: "Tracking RMS per run".into(),
        spec: Spec::Lines {
            x_label: "seed",
            y_label: "mm",
            series: vec![
                Series {
                    label: "flown",
                    color: REF,
                    points: ok.iter().map(|x| (x.0, x.1)).collect(),
                },
                Series {
                    label: "crashed",
                    color: TRUE,
                    points: crashed.iter().map(|&s| (s, top)).collect(),
                },
                Series {
                    label: "bound",
                    color: BLACK_RGB,
                    points: vec![(s0, bound * 1e3), (s1, bound * 1e3)],
                },
            ],
            dots: true,
        },
    }];
    let cdf = |mut v: Vec<f64>| -> Vec<(f64, f64)> {
        v.sort_by(f64::total_cmp);
        let n = runs.len().max(1) as f64;
        v.iter()
            .enumerate()
            .map(|(i, &x)| (x, (i + 1) as f64 / n))
            .collect()
    };
    out.push(Plot {
        stem: "tracking_cdf".into(),
        title: "Share of all runs with tracking RMS below x (crashes never are)".into(),
        spec: Spec::Lines {
            x_label: "tracking RMS [mm]",
            y_label: "share of runs",
            series: vec![
                Series {
                    label: "runs",
                    color: REF,
                    points: cdf(ok.iter().map(|x| x.1).collect()),
                },
                Series {
                    label: "bound",
                    color: TRUE,
                    points: vec![(bound * 1e3, 0.0), (bound * 1e3, 1.0)],
                },
            ],
            dots: false,
        },
    });
    let nees: Vec<f64> = runs
        .iter()
        .filter_map(|r| r.summary.as_ref().ok().and_then(|s| s.nees_mean))
        .collect();
    if !nees.is_empty() {
        out.push(Plot {
            stem: "nees_cdf".into(),
            title: "MEKF per-run mean NEES (9 dof; consistent ≈ 9), log scale".into(),
            spec: Spec::Lines {
                x_label: "log10 of the mean NEES",
                y_label: "share of runs",
                series: vec![
                    Series {
                        label: "runs",
                        color: EST,
                        points: cdf(nees.iter().map(|v| v.max(1e-6).log10()).collect()),
                    },
                    Series {
                        label: "9 (dof)",
                        color: TRUE,
                        points: vec![(9f64.log10(), 0.0), (9f64.log10(), 1.0)],
                    },
                ],
                dots: false,
            },
        });
    }
    Ok(out)
}

/// Writes `replay.csv`: the replayed estimate and the on-board one at each on-board row
/// (position m, world velocity m/s, attitude roll/pitch/yaw rad; NaN where the filter
/// has no such state).
pub fn write_replay_csv(path: &Path, r: &mission::replay::Outcome) -> Result<()> {
    let mut w = csv::Writer::from_path(path)
        .with_context(|| format!("cannot create {}", path.display()))?;
    w.write_record([
        "t",
        "x",
        "y",
        "z",
        "vx",
        "vy",
        "vz",
        "roll",
        "pitch",
        "yaw",
        "x_onboard",
        "y_onboard",
        "z_onboard",
        "vx_onboard",
        "vy_onboard",
        "vz_onboard",
        "roll_onboard",
        "pitch_onboard",
        "yaw_onboard",
    ])?;
    for row in &r.vs_onboard {
        let (a, b, c) = row.q.to_euler();
        let (d, e, f) = row.ref_q.to_euler();
        let mut v = vec![format!("{:.6}", row.t)];
        for x in [
            row.p[0],
            row.p[1],
            row.p[2],
            row.v[0],
            row.v[1],
            row.v[2],
            a,
            b,
            c,
            row.ref_p[0],
            row.ref_p[1],
            row.ref_p[2],
            row.ref_v[0],
            row.ref_v[1],
            row.ref_v[2],
            d,
            e,
            f,
        ] {
            v.push(format!("{x:.6e}"));
        }
        w.write_record(&v)?;
    }
    w.flush()?;
    Ok(())
}

/// Plots of a replay: position (unless attitude-only) and attitude against the on-board
/// estimate and motion capture, and the errors over time.
pub fn replay_plots(r: &mission::replay::Outcome) -> Result<Vec<Plot>> {
    use mission::replay::Row;
    let mocap = !r.vs_mocap.is_empty();
    let at = |rows: &[Row], f: &dyn Fn(&Row) -> f64| -> Vec<(f64, f64)> {
        rows.iter().map(|x| (x.t, f(x))).collect()
    };
    let mut out = Vec::new();
    if !r.attitude_only {
        for (i, a) in ["x", "y", "z"].iter().enumerate() {
            let mut series = vec![
                Series {
                    label: "replay",
                    color: EST,
                    points: at(&r.vs_onboard, &|x| x.p[i]),
                },
                Series {
                    label: "on-board",
                    color: REF,
                    points: at(&r.vs_onboard, &|x| x.ref_p[i]),
                },
            ];
            if mocap {
                series.push(Series {
                    label: "motion capture",
                    color: TRUE,
                    points: at(&r.vs_mocap, &|x| x.ref_p[i]),
                });
            }
            out.push(lines(
                &format!("position_{a}"),
                &format!("Position {a}"),
                "m",
                series,
            ));
        }
    }
    let euler = |q: &linalg::Quaternion<f64>, i: usize| {
        let (a, b, c) = q.to_euler();
        [a, b, c][i].to_degrees()
    };
    for (i, a) in ["roll", "pitch", "yaw"].iter().enumerate() {
        let mut series = vec![
            Series {
                label: "replay",
                color: EST,
                points: at(&r.vs_onboard, &|x| euler(&x.q, i)),
            },
            Series {
                label: "on-board",
                color: REF,
                points: at(&r.vs_onboard, &|x| euler(&x.ref_q, i)),
            },
        ];
        if mocap {
            series.push(Series {
                label: "motion capture",
                color: TRUE,
                points: at(&r.vs_mocap, &|x| euler(&x.ref_q, i)),
            });
        }
        out.push(lines(
            &format!("attitude_{a}"),
            &format!("Attitude {a}"),
            "deg",
            series,
        ));
    }
    let angle = |x: &Row| (x.q.conjugate() * x.ref_q).log().norm().to_degrees();
    let mut series = vec![Series {
        label: "vs on-board",
        color: REF,
        points: at(&r.vs_onboard, &angle),
    }];
    if mocap {
        series.push(Series {
            label: "vs motion capture",
            color: TRUE,
            points: at(&r.vs_mocap, &angle),
        });
    }
    out.push(lines(
        "attitude_error",
        "Attitude difference",
        "deg",
        series,
    ));
    if !r.attitude_only {
        let d = |x: &Row| (x.p - x.ref_p).norm();
        let mut series = vec![Series {
            label: "vs on-board",
            color: REF,
            points: at(&r.vs_onboard, &d),
        }];
        if mocap {
            series.push(Series {
                label: "vs motion capture",
                color: TRUE,
                points: at(&r.vs_mocap, &d),
            });
        }
        out.push(lines("position_error", "Position difference", "m", series));
    }
    Ok(out)
}

/// Escapes text for HTML.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Writes a self-contained HTML report: a title, a table of (name, value) rows, and
/// the plots inline.
pub fn write_html(
    path: &Path,
    title: &str,
    table: &[(String, String)],
    plots: &[Plot],
) -> Result<()> {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>{t}</title><style>body{{font-family:sans-serif;max-width:760px;margin:2em auto}}\
         table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:4px 10px}}\
         figure{{margin:1em 0}}</style></head><body>\n<h1>{t}</h1>\n<table>\n",
        t = esc(title)
    );
    for (k, v) in table {
        let _ = writeln!(h, "<tr><th>{}</th><td>{}</td></tr>", esc(k), esc(v));
    }
    h.push_str("</table>\n");
    for p in plots {
        let _ = write!(
            h,
            "<figure id=\"{}\"><figcaption>{}</figcaption>\n{}\n</figure>\n",
            esc(&p.stem),
            esc(&p.title),
            to_svg(p)?
        );
    }
    h.push_str("</body></html>\n");
    std::fs::write(path, h).with_context(|| format!("cannot write {}", path.display()))
}
