//! `rfr fly` and `rfr plan`: the flight's CSV and plots, the reference's plots.

use super::plot::{lines, Plot, Series, Spec, EST, EXTRA, REF, TRUE};
use anyhow::{Context, Result};
use mission::flight::{Flight, Sample};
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
