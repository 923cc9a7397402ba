//! The plot engine of the reports: line plots and 3D paths, rendered to SVG (inline in
//! the HTML) or PNG (`crate::raster`).

use anyhow::Result;
use plotters::prelude::*;
use std::path::Path;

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

pub(crate) fn lines(stem: &str, title: &str, y_label: &'static str, series: Vec<Series>) -> Plot {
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

pub(crate) const REF: RGBColor = RGBColor(30, 100, 200);
pub(crate) const TRUE: RGBColor = RGBColor(220, 60, 40);
pub(crate) const EST: RGBColor = RGBColor(40, 160, 70);
pub(crate) const EXTRA: RGBColor = RGBColor(150, 80, 180);
pub(crate) const BLACK_RGB: RGBColor = RGBColor(0, 0, 0);
