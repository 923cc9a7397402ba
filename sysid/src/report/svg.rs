//! The k-step validation figure (plain SVG).

use super::*;

/// SVG figure of the pooled velocity and angular-velocity error against k (log scale),
/// for the four main predictors. Plain SVG, no fonts beyond the viewer's default.
pub fn validation_svg(v: &[FlightValidation]) -> String {
    let all = pooled(v);
    let series = [
        (names::CONST, "#555555"),
        (names::NAIVE, "#d62728"),
        (names::LOO, "#ff7f0e"),
        (names::LOO_TRIM, "#1f77b4"),
    ];
    let (w, h, m) = (420.0f64, 300.0f64, 55.0f64);
    let mut s = String::new();
    let _ = writeln!(s, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" font-family=\"sans-serif\" font-size=\"11\">", 2.0 * w, h + 40.0);
    let _ = writeln!(s, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>");
    type Getter = fn(&validate::KErr) -> f64;
    let panels: [(&str, Getter); 2] = [
        ("velocity error [m/s]", |e| e.vel_rms()),
        ("angular-velocity error [rad/s]", |e| e.omega_rms()),
    ];
    for (pi, (title, get)) in panels.iter().enumerate() {
        let x0 = pi as f64 * w;
        let vals: Vec<f64> = series
            .iter()
            .filter_map(|(n, _)| all.iter().find(|(m, _)| m == n))
            .flat_map(|(_, c)| c.iter().map(get))
            .filter(|x| x.is_finite() && *x > 0.0)
            .collect();
        let lo = vals
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            .log10()
            .floor();
        let hi = vals
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
            .log10()
            .ceil();
        let px = |k: f64| x0 + m + (k - 1.0) / (tol::K_MAX as f64 - 1.0) * (w - 1.5 * m);
        let py = |y: f64| h - m + 20.0 - (y.log10() - lo) / (hi - lo).max(1e-9) * (h - 1.5 * m);
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"16\" font-size=\"13\">{title} (pooled, LOO)</text>",
            x0 + m
        );
        let _ = writeln!(
            s,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"black\"/>",
            px(1.0),
            py(10f64.powf(hi)),
            px(tol::K_MAX as f64) - px(1.0),
            py(10f64.powf(lo)) - py(10f64.powf(hi))
        );
        let mut e = lo;
        while e <= hi {
            let y = py(10f64.powf(e));
            let _ = writeln!(
                s,
                "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">1e{}</text>",
                px(1.0) - 4.0,
                y + 4.0,
                e as i32
            );
            e += 1.0;
        }
        for k in [1usize, 10, 20, 30, 40, 50] {
            let _ = writeln!(
                s,
                "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{k}</text>",
                px(k as f64),
                py(10f64.powf(lo)) + 14.0
            );
        }
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">k (steps of ≈2 ms)</text>",
            px(25.0),
            py(10f64.powf(lo)) + 28.0
        );
        for (li, (n, col)) in series.iter().enumerate() {
            let Some((_, c)) = all.iter().find(|(m, _)| m == n) else {
                continue;
            };
            let pts: Vec<String> = c
                .iter()
                .enumerate()
                .filter(|(_, e)| get(e).is_finite() && get(e) > 0.0)
                .map(|(k, e)| format!("{:.1},{:.1}", px(k as f64 + 1.0), py(get(e))))
                .collect();
            let _ = writeln!(
                s,
                "<polyline fill=\"none\" stroke=\"{col}\" stroke-width=\"1.6\" points=\"{}\"/>",
                pts.join(" ")
            );
            // Legend in the lower right, where the curves never are (errors grow with k).
            let ly = py(10f64.powf(lo)) - 12.0 - 13.0 * (series.len() - 1 - li) as f64;
            let _ = writeln!(s, "<line x1=\"{}\" y1=\"{ly}\" x2=\"{}\" y2=\"{ly}\" stroke=\"{col}\" stroke-width=\"2\"/><text x=\"{}\" y=\"{}\">{n}</text>", px(26.0), px(29.0), px(30.0), ly + 4.0);
        }
    }
    let _ = writeln!(s, "</svg>");
    s
}
