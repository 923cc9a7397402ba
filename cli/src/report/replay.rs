//! `rfr replay`: the replay's CSV and plots.

use super::plot::{lines, Plot, Series, EST, REF, TRUE};
use anyhow::{Context, Result};
use std::path::Path;

/// Writes `replay.csv`: the replayed estimate and the on-board one at each on-board row
/// (position m, world velocity m/s, attitude roll/pitch/yaw rad; NaN where the filter
/// has no such state).
pub fn write_replay_csv(path: &Path, r: &mission::replay::Outcome) -> Result<()> {
    let mut w = csv::Writer::from_path(path)
        .with_context(|| format!("cannot create {}", path.display()))?;
    // Rows against the on-board estimate; a log without one (flow + ToF judged by motion
    // capture) gives its rows against motion capture. The attitude filters have no
    // position or velocity: those columns are left out rather than filled with NaN.
    let (rows, suffix) = if r.vs_onboard.is_empty() {
        (&r.vs_mocap, "mocap")
    } else {
        (&r.vs_onboard, "onboard")
    };
    let pv = !r.attitude_only;
    let mut head = vec!["t".to_string()];
    if pv {
        head.extend(["x", "y", "z", "vx", "vy", "vz"].map(String::from));
    }
    head.extend(["roll", "pitch", "yaw"].map(String::from));
    for c in ["x", "y", "z", "vx", "vy", "vz", "roll", "pitch", "yaw"] {
        head.push(format!("{c}_{suffix}"));
    }
    w.write_record(&head)?;
    for row in rows {
        let (a, b, c) = row.q.to_euler();
        let (d, e, f) = row.ref_q.to_euler();
        let mut vals = Vec::with_capacity(19);
        if pv {
            vals.extend([row.p[0], row.p[1], row.p[2], row.v[0], row.v[1], row.v[2]]);
        }
        vals.extend([a, b, c]);
        vals.extend([
            row.ref_p[0],
            row.ref_p[1],
            row.ref_p[2],
            row.ref_v[0],
            row.ref_v[1],
            row.ref_v[2],
            d,
            e,
            f,
        ]);
        let mut v = vec![format!("{:.6}", row.t)];
        v.extend(vals.iter().map(|x| format!("{x:.6e}")));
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
