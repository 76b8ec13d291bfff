//! A minimal, deterministic SVG chart engine: vertically stacked panels with linear or
//! logarithmic axes, "nice" tick labels, line / stem series, horizontal reference lines,
//! legends, and heat maps with a colour bar.

use sfc::numfmt::trim_zeros;
use std::fmt::Write;

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SeriesKind {
    /// A polyline through the points (min/max-decimated when much denser than the pixels).
    Line,
    /// A vertical stem from y = 0 to each point, with a dot on top.
    Stems,
    /// A dot at each point (radius 3.5 px, 5 px from a width of 2.5 up), no line: a scatter.
    Points,
}

/// One data series.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend text; empty for no legend entry.
    pub name: String,
    /// Abscissae (increasing for [`SeriesKind::Line`] decimation to be faithful).
    pub x: Vec<f64>,
    /// Ordinates (non-finite values break the line).
    pub y: Vec<f64>,
    /// CSS colour.
    pub color: String,
    /// Stroke dash pattern, e.g. `"6 4"`.
    pub dash: Option<String>,
    /// Stroke width, px.
    pub width: f64,
    /// Line or stems.
    pub kind: SeriesKind,
}

impl Series {
    /// A solid line series of width 1.5.
    pub fn line(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>, color: &str) -> Series {
        Series {
            name: name.into(),
            x,
            y,
            color: color.to_string(),
            dash: None,
            width: 1.5,
            kind: SeriesKind::Line,
        }
    }

    /// The same series dashed.
    pub fn dashed(mut self, pattern: &str) -> Series {
        self.dash = Some(pattern.to_string());
        self
    }
}

/// A horizontal reference line (e.g. an actuator limit).
#[derive(Clone, Debug, PartialEq)]
pub struct HLine {
    /// Ordinate.
    pub y: f64,
    /// Label drawn at the right end ("" for none).
    pub label: String,
    /// CSS colour.
    pub color: String,
}

/// A heat map on a regular grid, drawn under the series, with a colour bar at the right.
#[derive(Clone, Debug, PartialEq)]
pub struct Heat {
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// x extent of the grid.
    pub x_range: (f64, f64),
    /// y extent of the grid.
    pub y_range: (f64, f64),
    /// `values[iy * nx + ix]`, iy = 0 at the bottom (y_range.0).
    pub values: Vec<f64>,
    /// Value mapped to the bottom of the colour bar.
    pub vmin: f64,
    /// Value mapped to the top of the colour bar.
    pub vmax: f64,
    /// Colour bar title (quantity and unit).
    pub label: String,
}

/// One panel (a set of axes).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Panel {
    /// Title above the panel.
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Data.
    pub series: Vec<Series>,
    /// Reference lines.
    pub hlines: Vec<HLine>,
    /// Vertical guide lines (thin, dotted), e.g. the breakpoints of an SFC input.
    pub vlines: Vec<f64>,
    /// Fixed x range (else from the data).
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range (else from the data, padded).
    pub y_range: Option<(f64, f64)>,
    /// Logarithmic y axis (non-positive values are dropped).
    pub log_y: bool,
    /// Optional heat map.
    pub heat: Option<Heat>,
}

/// A figure: panels stacked vertically, sharing the width.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// Title at the top ("" for none).
    pub title: String,
    /// Width, px.
    pub width: f64,
    /// Height of each panel's plotting area, px.
    pub panel_height: f64,
    /// The panels.
    pub panels: Vec<Panel>,
}

const LEFT: f64 = 78.0;
const RIGHT_PLAIN: f64 = 24.0;
const RIGHT_HEAT: f64 = 100.0;
const TOP_TITLE: f64 = 34.0;
const PANEL_TOP: f64 = 26.0;
const PANEL_BOTTOM: f64 = 50.0;
const FONT: &str = "DejaVu Sans, Helvetica, Arial, sans-serif";

/// Formats a pixel coordinate.
fn px(x: f64) -> String {
    let s = format!("{x:.2}");
    let s = trim_zeros(&s).to_string();
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Escapes text for SVG/XML.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// "Nice" ticks covering [lo, hi]: about `n` of them at 1, 2, 2.5 or 5 times a power of 10.
pub fn nice_ticks(lo: f64, hi: f64, n: usize) -> (Vec<f64>, f64) {
    let span = (hi - lo).abs().max(f64::MIN_POSITIVE);
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    let ticks = (first..=last).map(|k| k as f64 * step).collect();
    (ticks, step)
}

/// Tick label: no more decimals than the step needs; exponent form for extreme magnitudes.
pub fn tick_label(v: f64, step: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-4..1e6).contains(&a) {
        let s = format!("{v:.1e}");
        return s.replace(".0e", "e");
    }
    let dec = if step >= 1.0 {
        0
    } else {
        (-step.log10()).ceil().max(0.0) as usize + 1
    };
    let s = format!("{v:.dec$}");
    let s = trim_zeros(&s).to_string();
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Diverging blue-white-red colour for u in [0, 1].
pub fn diverging(u: f64) -> (u8, u8, u8) {
    let u = u.clamp(0.0, 1.0);
    // Anchors: dark blue, light blue, white, light red, dark red.
    let anchors = [
        (33.0, 72.0, 160.0),
        (120.0, 170.0, 215.0),
        (247.0, 247.0, 247.0),
        (230.0, 140.0, 110.0),
        (165.0, 20.0, 40.0),
    ];
    let s = u * 4.0;
    let i = (s.floor() as usize).min(3);
    let f = s - i as f64;
    let (a, b) = (anchors[i], anchors[i + 1]);
    let mix = |x: f64, y: f64| (x + (y - x) * f).round() as u8;
    (mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

struct Axes {
    x0: f64,
    y0: f64,
    w: f64,
    h: f64,
    xr: (f64, f64),
    yr: (f64, f64),
    log_y: bool,
}

impl Axes {
    fn sx(&self, x: f64) -> f64 {
        self.x0 + (x - self.xr.0) / (self.xr.1 - self.xr.0) * self.w
    }
    fn sy(&self, y: f64) -> f64 {
        let (v, lo, hi) = if self.log_y {
            (y.log10(), self.yr.0.log10(), self.yr.1.log10())
        } else {
            (y, self.yr.0, self.yr.1)
        };
        self.y0 + self.h - (v - lo) / (hi - lo) * self.h
    }
}

fn data_range(vals: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let mut r: Option<(f64, f64)> = None;
    for v in vals.filter(|v| v.is_finite()) {
        r = Some(match r {
            None => (v, v),
            Some((a, b)) => (a.min(v), b.max(v)),
        });
    }
    r
}

/// Keeps, per pixel column, the first, min, max and last point (in x order), so a dense
/// series keeps its envelope at a fraction of the size.
fn decimate(x: &[f64], y: &[f64], x_of: impl Fn(f64) -> f64, columns: f64) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    if (n as f64) <= 4.0 * columns {
        return (0..n).map(|i| (x[i], y[i])).collect();
    }
    let mut out = Vec::new();
    let mut i = 0;
    while i < n {
        let col = x_of(x[i]).floor();
        let mut j = i;
        let (mut imin, mut imax) = (i, i);
        while j < n && x_of(x[j]).floor() == col {
            if y[j] < y[imin] {
                imin = j;
            }
            if y[j] > y[imax] {
                imax = j;
            }
            j += 1;
        }
        let mut idx = vec![i, imin, imax, j - 1];
        idx.sort_unstable();
        idx.dedup();
        out.extend(idx.into_iter().map(|k| (x[k], y[k])));
        i = j;
    }
    out
}

/// Renders the figure as a standalone SVG document.
pub fn render(fig: &Figure) -> String {
    let has_heat = fig.panels.iter().any(|p| p.heat.is_some());
    let right = if has_heat { RIGHT_HEAT } else { RIGHT_PLAIN };
    let top0 = if fig.title.is_empty() { 8.0 } else { TOP_TITLE };
    let block = PANEL_TOP + fig.panel_height + PANEL_BOTTOM;
    let plot_w = fig.width - LEFT - right;
    // Decide each legend's place first (overlap counting does not depend on the panel's
    // vertical offset): a free inside corner, else rows below the panel.
    let places: Vec<LegendPlace> = fig
        .panels
        .iter()
        .map(|p| choose_legend(p, &panel_axes(p, LEFT, 0.0, plot_w, fig.panel_height)))
        .collect();
    let extra = |pl: &LegendPlace| match pl {
        LegendPlace::Below { rows } => 18.0 * *rows as f64 + 4.0,
        _ => 0.0,
    };
    let height = top0 + places.iter().map(|pl| block + extra(pl)).sum::<f64>() + 6.0;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"{FONT}\" font-size=\"12\">",
        w = px(fig.width),
        h = px(height)
    );
    let _ = writeln!(s, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>");
    if !fig.title.is_empty() {
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"22\" text-anchor=\"middle\" font-size=\"15\" font-weight=\"bold\">{}</text>",
            px(fig.width / 2.0),
            esc(&fig.title)
        );
    }
    let mut y = top0;
    for (k, (p, place)) in fig.panels.iter().zip(&places).enumerate() {
        let axes = panel_axes(p, LEFT, y + PANEL_TOP, plot_w, fig.panel_height);
        render_panel(&mut s, p, &axes, k, place);
        y += block + extra(place);
    }
    s.push_str("</svg>\n");
    // Clip-path ids must be unique within an HTML page holding several figures: derive them
    // from the figure's own bytes (FNV-1a), so they stay deterministic.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in s.bytes() {
        h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
    }
    s.replace("@ID@", &format!("{:08x}", h >> 32))
}

fn panel_axes(p: &Panel, x0: f64, y0: f64, w: f64, h: f64) -> Axes {
    let xs = p.series.iter().flat_map(|s| s.x.iter().copied());
    let xr = p
        .x_range
        .or_else(|| p.heat.as_ref().map(|h| h.x_range))
        .or_else(|| data_range(xs))
        .unwrap_or((0.0, 1.0));
    let xr = if xr.1 > xr.0 {
        xr
    } else {
        (xr.0 - 1.0, xr.0 + 1.0)
    };
    let yr = if let Some(r) = p.y_range.or_else(|| p.heat.as_ref().map(|h| h.y_range)) {
        r
    } else {
        let ys = p
            .series
            .iter()
            .flat_map(|s| {
                s.x.iter()
                    .zip(&s.y)
                    .filter(|(x, _)| **x >= xr.0 && **x <= xr.1)
                    .map(|(_, y)| *y)
            })
            .chain(
                p.series
                    .iter()
                    .filter(|s| s.kind == SeriesKind::Stems)
                    .map(|_| 0.0),
            )
            .chain(p.hlines.iter().map(|h| h.y))
            .filter(|y| !p.log_y || *y > 0.0);
        match data_range(ys) {
            Some((a, b)) if p.log_y => {
                let (la, lb) = (a.log10().floor(), b.log10().ceil());
                let lb = if lb <= la { la + 1.0 } else { lb };
                (10f64.powf(la), 10f64.powf(lb))
            }
            Some((a, b)) => {
                let pad = if b > a {
                    0.06 * (b - a)
                } else {
                    a.abs().max(1.0) * 0.1
                };
                (a - pad, b + pad)
            }
            None => (if p.log_y { 1.0 } else { 0.0 }, 10.0),
        }
    };
    Axes {
        x0,
        y0,
        w,
        h,
        xr,
        yr,
        log_y: p.log_y,
    }
}

fn render_panel(s: &mut String, p: &Panel, a: &Axes, k: usize, place: &LegendPlace) {
    let clip = format!("clip@ID@-{k}");
    let _ = writeln!(s, "<g class=\"panel\">");
    if !p.title.is_empty() {
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"13\">{}</text>",
            px(a.x0 + a.w / 2.0),
            px(a.y0 - 8.0),
            esc(&p.title)
        );
    }
    let _ = writeln!(s, "<defs><clipPath id=\"{clip}\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath></defs>", px(a.x0), px(a.y0), px(a.w), px(a.h));
    // Heat map first, under the grid.
    if let Some(h) = &p.heat {
        render_heat(s, h, a, &clip);
    }
    // Grid and ticks.
    let (xt, xstep) = nice_ticks(a.xr.0, a.xr.1, 8);
    let _ = writeln!(s, "<g stroke=\"#dddddd\" stroke-width=\"1\">");
    for &x in &xt {
        let _ = writeln!(
            s,
            "<line x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\"/>",
            px(a.sx(x)),
            px(a.y0),
            px(a.y0 + a.h)
        );
    }
    let yt: Vec<(f64, String)> = if a.log_y {
        let (lo, hi) = (a.yr.0.log10().floor() as i32, a.yr.1.log10().ceil() as i32);
        let mut v = Vec::new();
        for e in lo..=hi {
            let mults: &[f64] = if hi - lo <= 2 {
                &[1.0, 2.0, 5.0]
            } else {
                &[1.0]
            };
            for &m in mults {
                let y = m * 10f64.powi(e);
                if y >= a.yr.0 * (1.0 - 1e-12) && y <= a.yr.1 * (1.0 + 1e-12) {
                    let label = if (-3..=4).contains(&e) {
                        tick_label(y, 10f64.powi(e.min(0)))
                    } else {
                        format!("{}e{}", m, e)
                    };
                    v.push((y, label));
                }
            }
        }
        v
    } else {
        let (t, step) = nice_ticks(a.yr.0, a.yr.1, 6);
        t.into_iter().map(|y| (y, tick_label(y, step))).collect()
    };
    for (y, _) in &yt {
        let _ = writeln!(
            s,
            "<line x1=\"{1}\" y1=\"{0}\" x2=\"{2}\" y2=\"{0}\"/>",
            px(a.sy(*y)),
            px(a.x0),
            px(a.x0 + a.w)
        );
    }
    let _ = writeln!(s, "</g>");
    // Zero line.
    if !a.log_y && a.yr.0 < 0.0 && a.yr.1 > 0.0 && p.heat.is_none() {
        let _ = writeln!(s, "<line x1=\"{1}\" y1=\"{0}\" x2=\"{2}\" y2=\"{0}\" stroke=\"#999999\" stroke-width=\"1\"/>", px(a.sy(0.0)), px(a.x0), px(a.x0 + a.w));
    }
    // Guides: vertical at `vlines`, and horizontal at the hlines without a label.
    for &x in p.vlines.iter().filter(|x| **x > a.xr.0 && **x < a.xr.1) {
        let _ = writeln!(s, "<line class=\"guide\" x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" stroke=\"#444444\" stroke-opacity=\"0.55\" stroke-width=\"0.8\" stroke-dasharray=\"2 3\"/>", px(a.sx(x)), px(a.y0), px(a.y0 + a.h));
    }
    // Reference lines.
    for h in &p.hlines {
        if h.y < a.yr.0 || h.y > a.yr.1 {
            continue;
        }
        let y = px(a.sy(h.y));
        if h.label.is_empty() {
            let _ = writeln!(s, "<line class=\"guide\" x1=\"{}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"{}\" stroke-opacity=\"0.55\" stroke-width=\"0.8\" stroke-dasharray=\"2 3\"/>", px(a.x0), px(a.x0 + a.w), h.color);
            continue;
        }
        let _ = writeln!(s, "<line x1=\"{}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"{}\" stroke-width=\"1.2\" stroke-dasharray=\"8 4\"/>", px(a.x0), px(a.x0 + a.w), h.color);
        if !h.label.is_empty() {
            let _ = writeln!(s, "<text x=\"{}\" y=\"{}\" text-anchor=\"end\" font-size=\"11\" fill=\"{}\">{}</text>", px(a.x0 + a.w - 4.0), px(a.sy(h.y) - 4.0), h.color, esc(&h.label));
        }
    }
    // Series.
    let _ = writeln!(s, "<g clip-path=\"url(#{clip})\" fill=\"none\">");
    for ser in &p.series {
        let dash = ser
            .dash
            .as_ref()
            .map(|d| format!(" stroke-dasharray=\"{d}\""))
            .unwrap_or_default();
        match ser.kind {
            SeriesKind::Line => {
                let pts = decimate(&ser.x, &ser.y, |x| a.sx(x), a.w);
                let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
                for (x, y) in pts {
                    let ok = x.is_finite() && y.is_finite() && (!a.log_y || y > 0.0);
                    if ok {
                        runs.last_mut().unwrap().push((x, y));
                    } else if !runs.last().unwrap().is_empty() {
                        runs.push(Vec::new());
                    }
                }
                for run in runs.iter().filter(|r| !r.is_empty()) {
                    let mut d = String::new();
                    for (x, y) in run {
                        let _ = write!(d, "{},{} ", px(a.sx(*x)), px(a.sy(y.clamp(-1e300, 1e300))));
                    }
                    let _ = writeln!(s, "<polyline class=\"series\" points=\"{}\" stroke=\"{}\" stroke-width=\"{}\"{dash}/>", d.trim_end(), ser.color, px(ser.width));
                }
            }
            SeriesKind::Points => {
                let r = if ser.width >= 2.5 { "5" } else { "3.5" };
                for (x, y) in ser.x.iter().zip(&ser.y) {
                    if !(x.is_finite() && y.is_finite() && (!a.log_y || *y > 0.0)) {
                        continue;
                    }
                    let _ = writeln!(
                        s,
                        "<circle cx=\"{}\" cy=\"{}\" r=\"{r}\" fill=\"{}\"/>",
                        px(a.sx(*x)),
                        px(a.sy(*y)),
                        ser.color
                    );
                }
            }
            SeriesKind::Stems => {
                for (x, y) in ser.x.iter().zip(&ser.y) {
                    let (cx, cy, c0) = (px(a.sx(*x)), px(a.sy(*y)), px(a.sy(0.0)));
                    let _ = writeln!(s, "<line x1=\"{cx}\" y1=\"{c0}\" x2=\"{cx}\" y2=\"{cy}\" stroke=\"{}\" stroke-width=\"{}\"{dash}/>", ser.color, px(ser.width));
                    let _ = writeln!(
                        s,
                        "<circle cx=\"{cx}\" cy=\"{cy}\" r=\"3.5\" fill=\"{}\"/>",
                        ser.color
                    );
                }
            }
        }
    }
    let _ = writeln!(s, "</g>");
    // Frame, tick labels, axis labels.
    let _ = writeln!(s, "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#333333\" stroke-width=\"1\"/>", px(a.x0), px(a.y0), px(a.w), px(a.h));
    for &x in &xt {
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"11\">{}</text>",
            px(a.sx(x)),
            px(a.y0 + a.h + 15.0),
            esc(&tick_label(x, xstep))
        );
    }
    for (y, label) in &yt {
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"end\" font-size=\"11\">{}</text>",
            px(a.x0 - 5.0),
            px(a.sy(*y) + 4.0),
            esc(label)
        );
    }
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
        px(a.x0 + a.w / 2.0),
        px(a.y0 + a.h + 36.0),
        esc(&p.x_label)
    );
    let (lx, ly) = (px(18.0), px(a.y0 + a.h / 2.0));
    let _ = writeln!(s, "<text x=\"{lx}\" y=\"{ly}\" text-anchor=\"middle\" transform=\"rotate(-90 {lx} {ly})\">{}</text>", esc(&p.y_label));
    render_legend(s, p, a, place);
    let _ = writeln!(s, "</g>");
}

/// Where a panel's legend goes.
#[derive(Clone, Copy, Debug, PartialEq)]
enum LegendPlace {
    /// No named series.
    None,
    /// A vertical box inside the axes, top-left corner at (dx, dy) from the axes' origin.
    Inside { dx: f64, dy: f64 },
    /// Horizontal rows under the x-axis label.
    Below { rows: usize },
}

fn named(p: &Panel) -> Vec<&Series> {
    p.series.iter().filter(|s| !s.name.is_empty()).collect()
}

/// Text width estimate at 12 px: 6.6 px per character.
fn text_w(t: &str) -> f64 {
    t.chars().count() as f64 * 6.6
}

fn legend_box(p: &Panel) -> (f64, f64) {
    let n = named(p);
    let w = n.iter().map(|s| text_w(&s.name)).fold(0.0, f64::max) + 44.0;
    (w, 8.0 + 17.0 * n.len() as f64)
}

/// Items per row of a legend laid out below a panel of width `w`.
fn below_rows(p: &Panel, w: f64) -> Vec<Vec<&Series>> {
    let mut rows: Vec<Vec<&Series>> = vec![Vec::new()];
    let mut used = 0.0;
    for s in named(p) {
        let iw = 36.0 + text_w(&s.name) + 18.0;
        if used + iw > w && !rows.last().unwrap().is_empty() {
            rows.push(Vec::new());
            used = 0.0;
        }
        rows.last_mut().unwrap().push(s);
        used += iw;
    }
    rows
}

/// Pixel points sampled every few pixels along every drawn curve and reference line.
fn ink(p: &Panel, a: &Axes) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut seg = |(x0, y0): (f64, f64), (x1, y1): (f64, f64)| {
        let n = (((x1 - x0).hypot(y1 - y0)) / 3.0).ceil().clamp(1.0, 2000.0) as usize;
        for i in 0..=n {
            let t = i as f64 / n as f64;
            out.push((x0 + (x1 - x0) * t, y0 + (y1 - y0) * t));
        }
    };
    for ser in &p.series {
        let pts: Vec<(f64, f64)> = decimate(&ser.x, &ser.y, |x| a.sx(x), a.w)
            .into_iter()
            .filter(|(x, y)| x.is_finite() && y.is_finite() && (!a.log_y || *y > 0.0))
            .map(|(x, y)| (a.sx(x), a.sy(y)))
            .collect();
        match ser.kind {
            SeriesKind::Line => {
                for w in pts.windows(2) {
                    seg(w[0], w[1]);
                }
                if pts.len() == 1 {
                    seg(pts[0], pts[0]);
                }
            }
            SeriesKind::Stems => {
                for &(x, y) in &pts {
                    seg((x, a.sy(0.0)), (x, y));
                }
            }
            SeriesKind::Points => {
                for &p in &pts {
                    seg(p, p);
                }
            }
        }
    }
    for h in &p.hlines {
        if h.y >= a.yr.0 && h.y <= a.yr.1 {
            seg((a.x0, a.sy(h.y)), (a.x0 + a.w, a.sy(h.y)));
        }
    }
    out
}

fn choose_legend(p: &Panel, a: &Axes) -> LegendPlace {
    if named(p).is_empty() {
        return LegendPlace::None;
    }
    let (w, h) = legend_box(p);
    if w + 16.0 <= a.w && h + 16.0 <= a.h {
        let pts = ink(p, a);
        let corners = [
            (a.w - w - 8.0, 8.0),
            (a.w - w - 8.0, a.h - h - 8.0),
            (8.0, 8.0),
            (8.0, a.h - h - 8.0),
        ];
        for (dx, dy) in corners {
            let (x0, y0) = (a.x0 + dx - 3.0, a.y0 + dy - 3.0);
            let hit = pts
                .iter()
                .any(|&(x, y)| x >= x0 && x <= x0 + w + 6.0 && y >= y0 && y <= y0 + h + 6.0);
            if !hit {
                return LegendPlace::Inside { dx, dy };
            }
        }
    }
    LegendPlace::Below {
        rows: below_rows(p, a.w).len(),
    }
}

fn legend_entry(s: &mut String, ser: &Series, x: f64, y: f64) {
    let dash = ser
        .dash
        .as_ref()
        .map(|d| format!(" stroke-dasharray=\"{d}\""))
        .unwrap_or_default();
    let _ = writeln!(
        s,
        "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" stroke-width=\"2\"{dash}/>",
        px(x),
        px(y - 4.0),
        px(x + 24.0),
        px(y - 4.0),
        ser.color
    );
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"{}\">{}</text>",
        px(x + 30.0),
        px(y),
        esc(&ser.name)
    );
}

fn render_legend(s: &mut String, p: &Panel, a: &Axes, place: &LegendPlace) {
    match *place {
        LegendPlace::None => {}
        LegendPlace::Inside { dx, dy } => {
            let (w, h) = legend_box(p);
            let (x, y) = (a.x0 + dx, a.y0 + dy);
            let _ = writeln!(s, "<g class=\"legend\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"white\" fill-opacity=\"0.9\" stroke=\"#999999\"/>", px(x), px(y), px(w), px(h));
            for (i, ser) in named(p).iter().enumerate() {
                legend_entry(s, ser, x + 6.0, y + 14.0 + 17.0 * i as f64);
            }
            let _ = writeln!(s, "</g>");
        }
        LegendPlace::Below { .. } => {
            let _ = writeln!(s, "<g class=\"legend\">");
            for (r, row) in below_rows(p, a.w).iter().enumerate() {
                let mut x = a.x0;
                let y = a.y0 + a.h + PANEL_BOTTOM + 10.0 + 18.0 * r as f64;
                for ser in row {
                    legend_entry(s, ser, x, y);
                    x += 36.0 + text_w(&ser.name) + 18.0;
                }
            }
            let _ = writeln!(s, "</g>");
        }
    }
}

fn render_heat(s: &mut String, h: &Heat, a: &Axes, clip: &str) {
    let levels = 64.0;
    let span = if h.vmax > h.vmin {
        h.vmax - h.vmin
    } else {
        1.0
    };
    let level = |v: f64| (((v - h.vmin) / span).clamp(0.0, 1.0) * (levels - 1.0)).round();
    let colour = |l: f64| {
        let (r, g, b) = diverging(l / (levels - 1.0));
        format!("#{r:02x}{g:02x}{b:02x}")
    };
    let (dx, dy) = (
        (h.x_range.1 - h.x_range.0) / h.nx as f64,
        (h.y_range.1 - h.y_range.0) / h.ny as f64,
    );
    let _ = writeln!(
        s,
        "<g class=\"heat\" clip-path=\"url(#{clip})\" shape-rendering=\"crispEdges\">"
    );
    for iy in 0..h.ny {
        let y_lo = h.y_range.0 + dy * iy as f64;
        let (top, bottom) = (a.sy(y_lo + dy), a.sy(y_lo));
        let mut ix = 0;
        while ix < h.nx {
            let l = level(h.values[iy * h.nx + ix]);
            let mut jx = ix + 1;
            while jx < h.nx && level(h.values[iy * h.nx + jx]) == l {
                jx += 1;
            }
            let (left, right) = (
                a.sx(h.x_range.0 + dx * ix as f64),
                a.sx(h.x_range.0 + dx * jx as f64),
            );
            // Overlap by half a pixel so anti-aliasing leaves no seams.
            let _ = writeln!(
                s,
                "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"/>",
                px(left),
                px(top),
                px(right - left + 0.5),
                px(bottom - top + 0.5),
                colour(l)
            );
            ix = jx;
        }
    }
    let _ = writeln!(s, "</g>");
    // Colour bar.
    let (bx, bw) = (a.x0 + a.w + 14.0, 16.0);
    let n = 64;
    let _ = writeln!(s, "<g class=\"colorbar\" shape-rendering=\"crispEdges\">");
    for i in 0..n {
        let y_top = a.y0 + a.h * (1.0 - (i + 1) as f64 / n as f64);
        let _ = writeln!(
            s,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"/>",
            px(bx),
            px(y_top),
            px(bw),
            px(a.h / n as f64 + 0.5),
            colour(i as f64 * (levels - 1.0) / (n - 1) as f64)
        );
    }
    let _ = writeln!(s, "</g>");
    let _ = writeln!(
        s,
        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#333333\"/>",
        px(bx),
        px(a.y0),
        px(bw),
        px(a.h)
    );
    let (ticks, step) = nice_ticks(h.vmin, h.vmax, 6);
    for t in ticks {
        let y = a.y0 + a.h * (1.0 - (t - h.vmin) / span);
        let _ = writeln!(
            s,
            "<line x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\" stroke=\"#333333\"/>",
            px(bx + bw),
            px(y),
            px(bx + bw + 4.0)
        );
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{}\" font-size=\"11\">{}</text>",
            px(bx + bw + 6.0),
            px(y + 4.0),
            esc(&tick_label(t, step))
        );
    }
    let (lx, ly) = (px(bx + bw + 62.0), px(a.y0 + a.h / 2.0));
    let _ = writeln!(s, "<text x=\"{lx}\" y=\"{ly}\" text-anchor=\"middle\" transform=\"rotate(-90 {lx} {ly})\">{}</text>", esc(&h.label));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_nice() {
        let (t, step) = nice_ticks(0.0, 10.0, 10);
        assert_eq!(step, 1.0);
        assert_eq!(t.first(), Some(&0.0));
        assert_eq!(t.last(), Some(&10.0));
        let (t, step) = nice_ticks(-204.5, 204.5, 6);
        assert_eq!(step, 100.0);
        assert_eq!(t, [-200.0, -100.0, 0.0, 100.0, 200.0]);
        assert_eq!(tick_label(0.25, 0.05), "0.25");
        assert_eq!(tick_label(-0.0, 1.0), "0");
        assert_eq!(tick_label(1e-7, 1e-7), "1e-7");
    }

    #[test]
    fn decimation_keeps_the_envelope() {
        let x: Vec<f64> = (0..10000).map(|i| i as f64).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|v| {
                if *v as i64 % 97 == 0 {
                    5.0
                } else {
                    (v * 0.01).sin()
                }
            })
            .collect();
        let d = decimate(&x, &y, |v| v / 10000.0 * 100.0, 100.0);
        assert!(d.len() <= 400, "{}", d.len());
        let max = d.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        assert_eq!(max, 5.0);
    }

    #[test]
    fn render_is_deterministic_and_escapes() {
        let fig = Figure {
            title: "a < b & c".into(),
            width: 600.0,
            panel_height: 200.0,
            panels: vec![Panel {
                series: vec![Series::line(
                    "q~",
                    vec![0.0, 1.0, 2.0],
                    vec![0.0, 1.0, f64::NAN],
                    "#000",
                )],
                ..Panel::default()
            }],
        };
        let a = render(&fig);
        assert_eq!(a, render(&fig));
        assert!(a.contains("a &lt; b &amp; c"));
        assert!(a.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\""));
        assert_eq!(a.matches("<polyline").count(), 1);
    }

    #[test]
    fn colours_span_blue_white_red() {
        assert_eq!(diverging(0.5), (247, 247, 247));
        assert!(diverging(0.0).2 > diverging(0.0).0);
        assert!(diverging(1.0).0 > diverging(1.0).2);
    }
}
