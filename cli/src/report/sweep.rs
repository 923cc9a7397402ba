//! `rfr sweep`: the plots of a Monte Carlo sweep.

use super::plot::{Plot, Series, Spec, BLACK_RGB, EST, REF, TRUE};
use anyhow::Result;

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
