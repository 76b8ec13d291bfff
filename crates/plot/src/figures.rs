//! The figures of sfc-tune: closed-loop tracking (the paper's Figures 13-24), one joint's SFC
//! (membership functions, singletons, control surface) and the GA convergence history.

use crate::chart::{render, Figure, HLine, Heat, Panel, Series, SeriesKind};
use sfc::{Input, Sfc};
use sim::SimLog;

/// Curve colours, one per controller in order (colour-blind-friendly, Tableau 10 order).
pub const PALETTE: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
];

const DEG: f64 = 180.0 / std::f64::consts::PI;
const WIDTH: f64 = 860.0;

/// An input of the plot functions that cannot be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{what}: {message}")]
pub struct PlotError {
    /// Which input (e.g. `history CSV line 3`, `column best`).
    pub what: String,
    /// What is wrong.
    pub message: String,
}

fn colour(i: usize) -> &'static str {
    PALETTE[i % PALETTE.len()]
}

/// Colour of the desired trajectory in the tracking figures: black, outside [`PALETTE`].
pub const DESIRED_COLOUR: &str = "#000000";

/// Tracking figures of one or more closed-loop runs on the same scenario, per joint j = 1..N:
/// - `jointJ-position.svg`: actual q of every run, then desired qd on top (black, dashed),
///   deg vs s;
/// - `jointJ-error.svg`: the position error q~ = qd - q (deg) over the whole run, and a second
///   panel zoomed on the steady state t >= `steady_state_start` (s);
/// - `jointJ-torque.svg`: the applied (saturated) torque (N m) with the actuator limits
///   +-`torque_limits[j-1]` as dashed red lines (a limit that is infinite is not drawn).
///
/// `runs` are (legend name, log) pairs; the desired trajectory is taken from the first run.
/// Returns (file name, SVG text) pairs in a fixed order; empty for no runs.
pub fn tracking_figures<const N: usize>(
    runs: &[(&str, &SimLog<N>)],
    torque_limits: &[f64],
    steady_state_start: f64,
) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let Some((_, first)) = runs.first() else {
        return out;
    };
    for j in 0..N {
        let jn = j + 1;
        // Position: the desired curve is drawn last, so it stays visible (dashed, black)
        // where an actual curve tracks it closely.
        let mut series = run_curves(runs, "actual q", |log| {
            log.q.iter().map(|v| v[j] * DEG).collect()
        });
        let mut desired = Series::line(
            "desired qd",
            first.t.clone(),
            first.qd.iter().map(|v| v[j] * DEG).collect(),
            DESIRED_COLOUR,
        )
        .dashed("7 4");
        desired.width = 1.6;
        series.push(desired);
        let pos = time_figure(
            format!("Joint {jn}: trajectory tracking"),
            time_panel(format!("position q{jn} [deg]"), series),
        );
        out.push((format!("joint{jn}-position.svg"), render(&pos)));
        // Error, full and steady state.
        let err = run_curves(runs, "error q~", |log| {
            log.qd
                .iter()
                .zip(&log.q)
                .map(|(d, q)| (d[j] - q[j]) * DEG)
                .collect()
        });
        let t_end = first.t.last().copied().unwrap_or(1.0);
        let mut zoom = Panel {
            title: format!("steady state, t >= {steady_state_start} s"),
            x_range: Some((steady_state_start, t_end.max(steady_state_start + 1e-9))),
            ..time_panel(format!("error q~{jn} [deg]"), err.clone())
        };
        if zoom_is_flat(&zoom) {
            zoom.y_range = Some((-1e-3, 1e-3));
        }
        let error = Figure {
            title: format!("Joint {jn}: position error"),
            width: WIDTH,
            panel_height: 230.0,
            panels: vec![
                Panel {
                    title: "whole run".into(),
                    ..time_panel(format!("error q~{jn} [deg]"), err)
                },
                zoom,
            ],
        };
        out.push((format!("joint{jn}-error.svg"), render(&error)));
        // Torque.
        let lim = torque_limits.get(j).copied().unwrap_or(f64::INFINITY);
        let hlines = if lim.is_finite() {
            vec![
                HLine {
                    y: lim,
                    label: format!("limit +{lim} N m"),
                    color: "#c00000".into(),
                },
                HLine {
                    y: -lim,
                    label: format!("limit -{lim} N m"),
                    color: "#c00000".into(),
                },
            ]
        } else {
            Vec::new()
        };
        let series = run_curves(runs, "applied tau", |log| {
            log.tau.iter().map(|v| v[j]).collect()
        });
        let torque = time_figure(
            format!("Joint {jn}: applied torque"),
            Panel {
                hlines,
                ..time_panel(format!("torque tau{jn} [N m]"), series)
            },
        );
        out.push((format!("joint{jn}-torque.svg"), render(&torque)));
    }
    out
}

/// One curve per run of `values` (of the run's log) against time, in the run's colour; the
/// legend names the run, or says `what` when there is a single run.
fn run_curves<const N: usize>(
    runs: &[(&str, &SimLog<N>)],
    what: &str,
    values: impl Fn(&SimLog<N>) -> Vec<f64>,
) -> Vec<Series> {
    let single = runs.len() == 1;
    runs.iter()
        .enumerate()
        .map(|(i, (name, log))| {
            let name = if single { what } else { name };
            Series::line(name.to_string(), log.t.clone(), values(log), colour(i))
        })
        .collect()
}

/// A panel of `series` against the time t (s).
fn time_panel(y_label: String, series: Vec<Series>) -> Panel {
    Panel {
        x_label: "time t [s]".into(),
        y_label,
        series,
        ..Panel::default()
    }
}

/// A tracking figure of one panel over time, 300 px high.
fn time_figure(title: String, panel: Panel) -> Figure {
    Figure {
        title,
        width: WIDTH,
        panel_height: 300.0,
        panels: vec![panel],
    }
}

/// True when every visible value of the panel is (numerically) zero, so autoscaling would
/// magnify rounding noise.
fn zoom_is_flat(p: &Panel) -> bool {
    let (lo, hi) = p.x_range.unwrap_or((f64::MIN, f64::MAX));
    p.series.iter().all(|s| {
        s.x.iter()
            .zip(&s.y)
            .filter(|(x, _)| **x >= lo && **x <= hi)
            .all(|(_, y)| y.abs() < 1e-12)
    })
}

/// Membership curves of every set of `input` on [-range, range]: exact, since the sets are
/// piecewise linear between the breakpoints.
/// The membership functions of one input over [-range, range] (deg or deg/s).
fn membership_panel(sfc: &Sfc, input: Input, title: String, label: String, range: f64) -> Panel {
    let bs = sfc.breakpoints(input);
    let mut xs = vec![-range, 0.0, range];
    for &b in bs.iter().filter(|b| **b <= range) {
        xs.extend([b, -b]);
    }
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    let m = sfc.half_sets(input);
    let names = sfc::set_labels(m);
    let series = (0..2 * m + 1)
        .map(|k| {
            let l = k as i32 - m as i32;
            let y = xs.iter().map(|&x| sfc.membership(input, l, x)).collect();
            let mut s = Series::line(names[k].clone(), xs.clone(), y, colour(k));
            s.width = 2.0;
            s
        })
        .collect();
    Panel {
        title,
        x_label: label,
        y_label: "membership mu".into(),
        series,
        y_range: Some((-0.05, 1.12)),
        x_range: Some((-range, range)),
        vlines: bs
            .iter()
            .filter(|b| **b <= range)
            .flat_map(|b| [-b, *b])
            .collect(),
        ..Panel::default()
    }
}

/// The first breakpoint of an input below this fraction of its outermost one makes the
/// sets near the origin too narrow to see at full range: the figure adds a zoomed panel.
pub const ZOOM_BELOW: f64 = 0.05;

/// The panels of one input: the full range (1.25 x the outermost breakpoint), and, when
/// the innermost breakpoint P1 is narrower than [`ZOOM_BELOW`] of it, a panel over
/// +-3 P1 so that the sets around zero can be read.
fn membership_panels(sfc: &Sfc, input: Input, title: &str, label: &str) -> Vec<Panel> {
    let bs = sfc.breakpoints(input);
    let top = bs.last().copied().unwrap_or(1.0);
    let first = bs.first().copied().unwrap_or(top);
    let mut panels = vec![membership_panel(
        sfc,
        input,
        title.to_string(),
        label.to_string(),
        1.25 * top,
    )];
    if first > 0.0 && first < ZOOM_BELOW * top {
        panels.push(membership_panel(
            sfc,
            input,
            format!(
                "{title}, zoomed near 0 (P1 = {})",
                sfc::numfmt::significant(first, 4)
            ),
            label.to_string(),
            3.0 * first,
        ));
    }
    panels
}

/// The control surface phi(x1, x2) on [-r1, r1] x [-r2, r2] as a heat map (N m).
fn surface(sfc: &Sfc, jn: usize, r1: f64, r2: f64, what: &str) -> String {
    let n = 150;
    let mut values = Vec::with_capacity(n * n);
    for iy in 0..n {
        let x2 = -r2 + 2.0 * r2 * (iy as f64 + 0.5) / n as f64;
        for ix in 0..n {
            let x1 = -r1 + 2.0 * r1 * (ix as f64 + 0.5) / n as f64;
            values.push(sfc.phi(x1, x2));
        }
    }
    let d = sfc.delta();
    let fig = Figure {
        title: format!("Joint {jn}: control surface phi(q~, q~'){what}, dotted: breakpoints"),
        width: 720.0,
        panel_height: 520.0,
        panels: vec![Panel {
            x_label: "position error q~ [deg]".into(),
            y_label: "velocity error q~' [deg/s]".into(),
            heat: Some(Heat {
                nx: n,
                ny: n,
                x_range: (-r1, r1),
                y_range: (-r2, r2),
                values,
                vmin: -d,
                vmax: d,
                label: "phi [N m]".into(),
            }),
            // The breakpoints of both inputs, where phi changes its bilinear piece.
            vlines: sfc
                .breakpoints(Input::X1)
                .iter()
                .flat_map(|b| [-b, *b])
                .collect(),
            hlines: sfc
                .breakpoints(Input::X2)
                .iter()
                .flat_map(|b| [-b, *b])
                .map(|y| HLine {
                    y,
                    label: String::new(),
                    color: "#444444".into(),
                })
                .collect(),
            ..Panel::default()
        }],
    };
    render(&fig)
}

/// Figures of joint `joint` (1-based, only for titles and file names) of an SFC:
/// - `jointJ-membership.svg`: the sets of q~ (deg) and of q~' (deg/s), and the output
///   singletons (N m) as stems;
/// - `jointJ-surface.svg`: phi(q~, q~') as a heat map over 1.25 x the outer supports;
/// - `jointJ-surface-core.svg`: the same zoomed on 2 x the first supports (the region where
///   the paper's rule table makes phi vary; beyond it phi only depends on mu_Z).
pub fn sfc_figures(sfc: &Sfc, joint: usize) -> Vec<(String, String)> {
    let spec = sfc.spec();
    let mp = spec.singletons.len();
    let names = sfc::set_labels(mp);
    let mut ys: Vec<f64> = spec.singletons.iter().rev().map(|y| -y).collect();
    ys.push(0.0);
    ys.extend(spec.singletons.iter().copied());
    let ymax = spec.singletons.last().copied().unwrap_or(1.0);
    let stems: Vec<Series> = ys
        .iter()
        .enumerate()
        .map(|(k, &y)| Series {
            name: format!("{} = {} N m", names[k], sfc::numfmt::significant(y, 4)),
            x: vec![y],
            y: vec![1.0],
            color: colour(k).to_string(),
            dash: None,
            width: 2.5,
            kind: SeriesKind::Stems,
        })
        .collect();
    let mf = Figure {
        title: format!(
            "Joint {joint}: fuzzy sets ({} family, {} inference)",
            spec.family.words(),
            match spec.inference {
                sfc::Inference::Product => "product",
                sfc::Inference::Minimum => "minimum",
            }
        ),
        width: WIDTH,
        panel_height: 200.0,
        panels: [
            membership_panels(sfc, Input::X1, "input 1: position error q~", "q~ [deg]"),
            membership_panels(sfc, Input::X2, "input 2: velocity error q~'", "q~' [deg/s]"),
        ]
        .concat()
        .into_iter()
        .chain([Panel {
            title: "output singletons".into(),
            x_label: "phi [N m]".into(),
            y_label: "membership mu".into(),
            series: stems,
            x_range: Some((-1.15 * ymax, 1.15 * ymax)),
            y_range: Some((0.0, 1.15)),
            ..Panel::default()
        }])
        .collect(),
    };
    let b1 = sfc.breakpoints(Input::X1);
    let b2 = sfc.breakpoints(Input::X2);
    let (t1, t2) = (
        b1.last().copied().unwrap_or(1.0),
        b2.last().copied().unwrap_or(1.0),
    );
    let (f1, f2) = (
        b1.first().copied().unwrap_or(1.0),
        b2.first().copied().unwrap_or(1.0),
    );
    vec![
        (format!("joint{joint}-membership.svg"), render(&mf)),
        (
            format!("joint{joint}-surface.svg"),
            surface(sfc, joint, 1.25 * t1, 1.25 * t2, ""),
        ),
        (
            format!("joint{joint}-surface-core.svg"),
            surface(sfc, joint, 2.0 * f1, 2.0 * f2, " near the origin"),
        ),
    ]
}

/// One generation of a GA history.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConvergencePoint {
    /// Generation number (0 = initial population).
    pub generation: u64,
    /// Lowest cost of the generation.
    pub best: f64,
    /// Mean cost.
    pub mean: f64,
    /// Median cost.
    pub median: f64,
}

/// Parses a history CSV with a header naming (at least) the columns `generation`, `best`,
/// `mean` and `median`, in any order; other columns are ignored.
pub fn parse_history_csv(text: &str) -> Result<Vec<ConvergencePoint>, PlotError> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or_else(|| PlotError {
        what: "history CSV".into(),
        message: "empty".into(),
    })?;
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let find = |name: &str| {
        cols.iter()
            .position(|c| *c == name)
            .ok_or_else(|| PlotError {
                what: "history CSV header".into(),
                message: format!("no column {name:?} in {header:?}"),
            })
    };
    let (ig, ib, im, imed) = (
        find("generation")?,
        find("best")?,
        find("mean")?,
        find("median")?,
    );
    let mut out = Vec::new();
    for (n, line) in lines {
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let bad = |col: &str| PlotError {
            what: format!("history CSV line {}", n + 1),
            message: format!("column {col}: not a number in {line:?}"),
        };
        let get = |i: usize, col: &str| {
            f.get(i)
                .and_then(|s| s.parse::<f64>().ok())
                .ok_or_else(|| bad(col))
        };
        out.push(ConvergencePoint {
            generation: f
                .get(ig)
                .and_then(|s| s.parse::<u64>().ok())
                .ok_or_else(|| bad("generation"))?,
            best: get(ib, "best")?,
            mean: get(im, "mean")?,
            median: get(imed, "median")?,
        });
    }
    Ok(out)
}

/// The convergence plot of a GA run: generation vs best, median and mean cost; logarithmic
/// cost axis when every finite cost is positive, linear otherwise.
pub fn convergence_svg(history: &[ConvergencePoint], title: &str) -> String {
    let g: Vec<f64> = history.iter().map(|p| p.generation as f64).collect();
    let log_y = history
        .iter()
        .flat_map(|p| [p.best, p.mean, p.median])
        .filter(|v| v.is_finite())
        .all(|v| v > 0.0)
        && !history.is_empty();
    let mut best = Series::line(
        "best",
        g.clone(),
        history.iter().map(|p| p.best).collect(),
        PALETTE[0],
    );
    best.width = 2.2;
    let fig = Figure {
        title: if title.is_empty() {
            "GA convergence".into()
        } else {
            title.to_string()
        },
        width: WIDTH,
        panel_height: 250.0,
        panels: vec![Panel {
            x_label: "generation".into(),
            y_label: if log_y {
                "cost (log scale)".into()
            } else {
                "cost".into()
            },
            series: vec![
                best,
                Series::line(
                    "median",
                    g.clone(),
                    history.iter().map(|p| p.median).collect(),
                    PALETTE[2],
                )
                .dashed("6 3"),
                Series::line(
                    "mean",
                    g,
                    history.iter().map(|p| p.mean).collect(),
                    PALETTE[3],
                )
                .dashed("2 3"),
            ],
            log_y,
            ..Panel::default()
        }]
        .into_iter()
        .chain(best_panel(history))
        .collect(),
    };
    render(&fig)
}

/// The lower panel of the convergence figure: the best cost alone on a linear axis fitted
/// to its range (5 % margin), so that an improvement of a few percent is visible when the
/// population's mean spans decades. `None` without two finite values.
fn best_panel(history: &[ConvergencePoint]) -> Option<Panel> {
    let finite: Vec<(f64, f64)> = history
        .iter()
        .filter(|p| p.best.is_finite())
        .map(|p| (p.generation as f64, p.best))
        .collect();
    let lo = finite.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let hi = finite.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    if finite.len() < 2 {
        return None;
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.05 * lo.abs().max(1e-9)
    };
    let mut best = Series::line(
        "best",
        finite.iter().map(|p| p.0).collect(),
        finite.iter().map(|p| p.1).collect(),
        PALETTE[0],
    );
    best.width = 2.2;
    Some(Panel {
        title: format!(
            "best cost, axis fitted to it: {} to {}",
            sfc::numfmt::significant(hi, 5),
            sfc::numfmt::significant(lo, 5)
        ),
        x_label: "generation".into(),
        y_label: "best cost".into(),
        series: vec![best],
        y_range: Some((lo - pad, hi + pad)),
        ..Panel::default()
    })
}

/// Histograms of one quantity for several controllers on common bins (docs/rig.md §9.6):
/// each controller's counts drawn as a step outline, `bins` equal bins between the smallest
/// and largest finite value of all sets.
pub fn histogram_svg(sets: &[(&str, &[f64])], bins: usize, x_label: &str, title: &str) -> String {
    let finite = || {
        sets.iter()
            .flat_map(|(_, v)| v.iter().copied())
            .filter(|v| v.is_finite())
    };
    let lo = finite().fold(f64::INFINITY, f64::min);
    let hi = finite().fold(f64::NEG_INFINITY, f64::max);
    let bins = bins.max(1);
    let (lo, hi) = if lo.is_finite() && hi > lo {
        (lo, hi)
    } else if lo.is_finite() {
        (lo - 0.5, lo + 0.5)
    } else {
        (0.0, 1.0)
    };
    let w = (hi - lo) / bins as f64;
    let series = sets
        .iter()
        .enumerate()
        .map(|(i, (name, v))| {
            let mut counts = vec![0.0; bins];
            for x in v.iter().filter(|x| x.is_finite()) {
                let b = (((x - lo) / w) as usize).min(bins - 1);
                counts[b] += 1.0;
            }
            let (mut xs, mut ys) = (vec![lo], vec![0.0]);
            for (b, c) in counts.iter().enumerate() {
                let x0 = lo + b as f64 * w;
                xs.extend([x0, x0 + w]);
                ys.extend([*c, *c]);
            }
            xs.push(hi);
            ys.push(0.0);
            let mut s = Series::line(*name, xs, ys, colour(i));
            s.width = 2.0;
            s
        })
        .collect();
    render(&Figure {
        title: title.to_string(),
        width: WIDTH,
        panel_height: 300.0,
        panels: vec![Panel {
            x_label: x_label.to_string(),
            y_label: "variants".into(),
            series,
            x_range: Some((lo, hi)),
            ..Panel::default()
        }],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use robot::Vector;

    /// Joint 1's SFC of the paper's SFC+ff (docs/paper-values.md §6).
    fn paper_sfc() -> Sfc {
        sim::testing::paper_sfc().sfcs()[0].clone()
    }

    #[test]
    fn sfc_figures_have_every_set_and_singleton() {
        let figs = sfc_figures(&paper_sfc(), 1);
        let names: Vec<&str> = figs.iter().map(|f| f.0.as_str()).collect();
        assert_eq!(
            names,
            [
                "joint1-membership.svg",
                "joint1-surface.svg",
                "joint1-surface-core.svg"
            ]
        );
        let mf = &figs[0].1;
        assert_eq!(mf.matches("<polyline").count(), 10, "5 sets x 2 inputs");
        assert_eq!(mf.matches("<circle").count(), 5, "5 singletons");
        assert!(mf.contains("PB = 204.5 N m"));
        // The surface is saturated at +-delta = 204.5 in the corners: both ends of the scale.
        let s = &figs[1].1;
        let (r, g, b) = crate::chart::diverging(1.0);
        assert!(s.contains(&format!("#{r:02x}{g:02x}{b:02x}")));
        let (r, g, b) = crate::chart::diverging(0.0);
        assert!(s.contains(&format!("#{r:02x}{g:02x}{b:02x}")));
        assert!(s.contains("phi [N m]"));
        assert_eq!(figs, sfc_figures(&paper_sfc(), 1), "deterministic");
    }

    #[test]
    fn tracking_figures_per_joint() {
        let t: Vec<f64> = (0..=400).map(|k| k as f64 * 0.025).collect();
        let qd: Vec<Vector<2>> = t
            .iter()
            .map(|t| Vector::<2>::new(t.sin(), t.cos()))
            .collect();
        let q: Vec<Vector<2>> = t
            .iter()
            .map(|t| Vector::<2>::new(t.sin() * 0.9, t.cos() * 0.9))
            .collect();
        let tau: Vec<Vector<2>> = t
            .iter()
            .map(|t| Vector::<2>::new(200.0 * t.sin(), 3.0))
            .collect();
        let log = SimLog { t, qd, q, tau };
        let figs = tracking_figures(&[("A", &log), ("B", &log)], &[150.0, 15.0], 5.0);
        assert_eq!(figs.len(), 6);
        assert_eq!(figs[2].0, "joint1-torque.svg");
        assert!(figs[2].1.contains("limit +150 N m") && figs[2].1.contains("limit -150 N m"));
        // Position: desired + 2 runs; error: 2 panels x 2 runs.
        assert_eq!(figs[0].1.matches("<polyline").count(), 3);
        assert_eq!(figs[1].1.matches("<polyline").count(), 4);
        assert!(figs[1].1.contains("steady state, t &gt;= 5 s"));
        assert!(tracking_figures::<2>(&[], &[1.0, 1.0], 5.0).is_empty());
    }

    #[test]
    fn history_csv_and_convergence() {
        let csv = "generation,best,mean,median,evaluations\n0,10,30,20,50\n1,5,20,12,100\n2,2.5,9,6,150\n";
        let h = parse_history_csv(csv).unwrap();
        assert_eq!(
            h[2],
            ConvergencePoint {
                generation: 2,
                best: 2.5,
                mean: 9.0,
                median: 6.0
            }
        );
        let svg = convergence_svg(&h, "");
        assert!(svg.contains("cost (log scale)"));
        // best, median and mean, then best again in the panel fitted to it.
        assert_eq!(svg.matches("<polyline").count(), 4);
        assert!(svg.contains("best cost, axis fitted to it"));
        let e = parse_history_csv("generation,best,mean\n").unwrap_err();
        assert!(e.to_string().contains("median"), "{e}");
        let e = parse_history_csv("generation,best,mean,median\n0,x,1,1\n").unwrap_err();
        assert!(
            e.to_string().contains("line 2") && e.to_string().contains("best"),
            "{e}"
        );
    }
}
