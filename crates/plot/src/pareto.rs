//! The figure of a Pareto front written by `sfc-tune tune --objectives`: a parallel-coordinate
//! plot of every member (each objective normalised to [0, 1] by the front's minimum and
//! maximum) and scatter plots of the first objective against each other one, with the knee
//! point and any extra designs (shipped controllers) marked.

use crate::chart::{render, Figure, Panel, Series, SeriesKind};
use crate::figures::PALETTE;

/// A design to mark on the front's figure, with its objective values.
#[derive(Clone, Debug, PartialEq)]
pub struct MarkedDesign {
    /// Legend text.
    pub name: String,
    /// Objective values, in the front's order.
    pub objectives: Vec<f64>,
}

fn points(name: &str, x: Vec<f64>, y: Vec<f64>, color: &str, width: f64) -> Series {
    let mut s = Series::line(name, x, y, color);
    s.kind = SeriesKind::Points;
    s.width = width;
    s
}

/// The SVG of a front: `names` of the m objectives (dimensionless cost terms), `rows` the
/// members' objective values (m each), `knee` the knee member's index, `marked` designs
/// drawn on the scatter plots; `title` on top.
pub fn pareto_svg(
    names: &[&str],
    rows: &[Vec<f64>],
    knee: Option<usize>,
    marked: &[MarkedDesign],
    title: &str,
) -> String {
    let m = names.len();
    let lo: Vec<f64> = (0..m)
        .map(|j| rows.iter().map(|r| r[j]).fold(f64::INFINITY, f64::min))
        .collect();
    let hi: Vec<f64> = (0..m)
        .map(|j| rows.iter().map(|r| r[j]).fold(f64::NEG_INFINITY, f64::max))
        .collect();
    let norm = |j: usize, v: f64| {
        if hi[j] > lo[j] {
            (v - lo[j]) / (hi[j] - lo[j])
        } else {
            0.5
        }
    };
    let xs: Vec<f64> = (0..m).map(|j| j as f64 + 1.0).collect();
    let mut par = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        if Some(i) == knee {
            continue;
        }
        let mut s = Series::line(
            if i == 0 { "members" } else { "" },
            xs.clone(),
            (0..m).map(|j| norm(j, r[j])).collect(),
            "#8fa8c8",
        );
        s.width = 1.0;
        par.push(s);
    }
    if let Some(k) = knee.filter(|&k| k < rows.len()) {
        let mut s = Series::line(
            "knee point",
            xs.clone(),
            (0..m).map(|j| norm(j, rows[k][j])).collect(),
            PALETTE[1],
        );
        s.width = 2.5;
        par.push(s);
    }
    let mut panels = vec![Panel {
        title: format!(
            "parallel coordinates ({}; each normalised to the front's range)",
            names
                .iter()
                .enumerate()
                .map(|(j, n)| format!("{} {n}", j + 1))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        x_label: "objective".into(),
        y_label: "normalised value".into(),
        series: par,
        x_range: Some((0.8, m as f64 + 0.2)),
        y_range: Some((-0.05, 1.05)),
        ..Panel::default()
    }];
    for j in 1..m {
        let mut series = vec![points(
            "front",
            rows.iter().map(|r| r[0]).collect(),
            rows.iter().map(|r| r[j]).collect(),
            PALETTE[0],
            1.5,
        )];
        if let Some(k) = knee.filter(|&k| k < rows.len()) {
            series.push(points(
                "knee point",
                vec![rows[k][0]],
                vec![rows[k][j]],
                PALETTE[1],
                2.5,
            ));
        }
        for (d, c) in marked.iter().zip(PALETTE.iter().skip(2).cycle()) {
            series.push(points(
                &d.name,
                vec![d.objectives[0]],
                vec![d.objectives[j]],
                c,
                2.5,
            ));
        }
        // Every point inside the frame: the data's range (marked designs too), padded 5 %.
        let range = |k: usize| {
            let v = rows
                .iter()
                .map(|r| r[k])
                .chain(marked.iter().map(|d| d.objectives[k]))
                .filter(|v| v.is_finite());
            let (a, b) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
            let pad = if b > a {
                0.05 * (b - a)
            } else {
                a.abs().max(1.0) * 0.1
            };
            (a.is_finite() && b.is_finite()).then_some((a - pad, b + pad))
        };
        panels.push(Panel {
            title: format!("{} against {}", names[j], names[0]),
            x_label: names[0].to_string(),
            y_label: names[j].to_string(),
            series,
            x_range: range(0),
            y_range: range(j),
            ..Panel::default()
        });
    }
    render(&Figure {
        title: title.to_string(),
        width: 860.0,
        panel_height: 240.0,
        panels,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn front_figure() {
        let rows = vec![
            vec![1.0, 3.0, 2.0],
            vec![2.0, 2.0, 2.0],
            vec![3.0, 1.0, 0.5],
        ];
        let marked = [MarkedDesign {
            name: "paper".into(),
            objectives: vec![2.5, 2.5, 1.0],
        }];
        let svg = pareto_svg(&["a", "b", "c"], &rows, Some(1), &marked, "front");
        // One parallel-coordinate panel (3 polylines) and two scatter panels, each with the
        // 3 members, the knee and the marked design: 2 x 5 circles.
        assert_eq!(svg.matches("<polyline").count(), 3, "{svg}");
        assert_eq!(svg.matches("<circle").count(), 10);
        assert!(svg.contains("b against a") && svg.contains("c against a"));
        assert!(svg.contains("paper"));
    }
}
