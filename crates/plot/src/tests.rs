//! Hand-derived checks of the SVG axes, the HTML escaping and the report sections.

use crate::chart::{nice_ticks, render, tick_label, Figure, Panel, Series};
use crate::html::{Cell, Page, Table};
use crate::report::{checks_section, scenario_section, tuning_section, MapAnalysis, ReportEntry};
use crate::ConvergencePoint;

/// The texts of the tick labels of a rendered figure: (x ticks, y ticks). X labels are
/// centred under the axis, y labels right-aligned left of it; both 11 px, no fill.
fn tick_labels(svg: &str) -> (Vec<String>, Vec<String>) {
    let grab = |anchor: &str| {
        let key = format!("text-anchor=\"{anchor}\" font-size=\"11\">");
        svg.lines()
            .filter_map(|l| l.split_once(key.as_str()))
            .filter_map(|(_, rest)| rest.strip_suffix("</text>"))
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    (grab("middle"), grab("end"))
}

fn one_panel(
    x: Vec<f64>,
    y: Vec<f64>,
    x_range: Option<(f64, f64)>,
    y_range: Option<(f64, f64)>,
) -> Figure {
    Figure {
        title: String::new(),
        width: 600.0,
        panel_height: 200.0,
        panels: vec![Panel {
            series: vec![Series::line("", x, y, "#000")],
            x_range,
            y_range,
            ..Panel::default()
        }],
    }
}

#[test]
fn nice_ticks_by_hand() {
    // span 10 over 5: raw step 2, a "nice" 2.
    assert_eq!(
        nice_ticks(0.0, 10.0, 5),
        (vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0], 2.0)
    );
    // span 95 over 5: raw 19 -> 20; the last tick is the last multiple inside.
    assert_eq!(
        nice_ticks(0.0, 95.0, 5),
        (vec![0.0, 20.0, 40.0, 60.0, 80.0], 20.0)
    );
    // span 14 over 4: raw 3.5 -> 5 (2.5 is too small).
    assert_eq!(nice_ticks(-7.0, 7.0, 4), (vec![-5.0, 0.0, 5.0], 5.0));
    // span 4 over 4: raw 1 -> 1.
    assert_eq!(nice_ticks(-1.0, 3.0, 4).0, [-1.0, 0.0, 1.0, 2.0, 3.0]);
}

#[test]
fn tick_labels_by_hand() {
    // step 0.5 needs 1 decimal: 2 are printed, the trailing zero dropped.
    assert_eq!(tick_label(2.5, 0.5), "2.5");
    assert_eq!(tick_label(-1.0, 0.5), "-1");
    assert_eq!(tick_label(3.0, 1.0), "3");
    assert_eq!(tick_label(0.0, 0.001), "0");
    assert_eq!(tick_label(1.5e-5, 1e-5), "1.5e-5");
    assert_eq!(tick_label(2e6, 1e6), "2e6");
}

#[test]
fn a_rendered_panel_has_the_hand_derived_axes() {
    // 600 px wide, no title: the axes start at x = 78 (left margin) and y = 8 + 26 = 34 and
    // are 600 - 78 - 24 = 498 by 200 px. x in [0, 10] over ~8 ticks: step 2 (raw 1.25);
    // y in [-1, 1] over ~6 ticks: step 0.5 (raw 0.33).
    let svg = render(&one_panel(
        vec![0.0, 10.0],
        vec![-1.0, 1.0],
        Some((0.0, 10.0)),
        Some((-1.0, 1.0)),
    ));
    let (xs, ys) = tick_labels(&svg);
    assert_eq!(xs, ["0", "2", "4", "6", "8", "10"]);
    assert_eq!(ys, ["-1", "-0.5", "0", "0.5", "1"]);
    // x = 2 sits at 78 + 2/10 * 498 = 177.6; labels 15 px under the axes (y = 249).
    assert!(
        svg.contains("<line x1=\"177.6\" y1=\"34\" x2=\"177.6\" y2=\"234\"/>"),
        "{svg}"
    );
    assert!(svg
        .contains("<text x=\"177.6\" y=\"249\" text-anchor=\"middle\" font-size=\"11\">2</text>"));
    // y = -0.5 sits at 34 + 200 - 0.25 * 200 = 184; its label 4 px lower, 5 px left.
    assert!(svg.contains("<line x1=\"78\" y1=\"184\" x2=\"576\" y2=\"184\"/>"));
    assert!(
        svg.contains("<text x=\"73\" y=\"188\" text-anchor=\"end\" font-size=\"11\">-0.5</text>")
    );
    // The zero line at y = 134, inside a range that straddles 0.
    assert!(svg.contains("<line x1=\"78\" y1=\"134\" x2=\"576\" y2=\"134\" stroke=\"#999999\""));
    // The frame.
    assert!(svg.contains("<rect x=\"78\" y=\"34\" width=\"498\" height=\"200\" fill=\"none\""));
}

#[test]
fn a_data_range_is_padded_by_six_percent() {
    // y data in [0, 100] is padded to [-6, 106]: step 20 (raw 18.7), ticks 0..100; the x
    // range is the data's, [0, 1]: step 0.2 (raw 0.125 -> 0.2), labels with 1 decimal.
    let svg = render(&one_panel(vec![0.0, 1.0], vec![0.0, 100.0], None, None));
    let (xs, ys) = tick_labels(&svg);
    assert_eq!(xs, ["0", "0.2", "0.4", "0.6", "0.8", "1"]);
    assert_eq!(ys, ["0", "20", "40", "60", "80", "100"]);
    // y = 0 at 234 - 6/112 * 200 = 223.2857..: written with 2 decimals.
    assert!(svg.contains("y1=\"223.29\""), "{svg}");
    // The padded range straddles 0, so the zero line is drawn there too.
    assert!(svg.contains("y1=\"223.29\" x2=\"576\" y2=\"223.29\" stroke=\"#999999\""));
}

#[test]
fn html_escapes_text_everywhere() {
    let t = Table {
        caption: "a < b".into(),
        class: "",
        header: vec!["\"q\" & p".into()],
        rows: vec![vec![
            Cell::text("<script>").class("bad"),
            Cell::num("1 > 0").span(2),
        ]],
    };
    assert_eq!(
        t.html(),
        "<table class=\"data\">\n<caption>a &lt; b</caption>\n<thead><tr><th>&quot;q&quot; &amp; p</th></tr></thead>\n<tbody>\n<tr><td class=\"bad\">&lt;script&gt;</td><td class=\"num\" colspan=\"2\">1 &gt; 0</td></tr>\n</tbody></table>\n"
    );
    let mut p = Page::new("T & <U>");
    p.section("s&1", "A \"B\"");
    p.paragraph("x < y");
    let h = p.html();
    assert!(h.contains("<title>T &amp; &lt;U&gt;</title>"));
    assert!(h.contains("<li><a href=\"#s&amp;1\">A &quot;B&quot;</a></li>"));
    assert!(h.contains("<h2 id=\"s&amp;1\">A &quot;B&quot;</h2>"));
    assert!(h.contains("<p>x &lt; y</p>"));
    assert!(!h.contains("<U>") && !h.contains("x < y"));
}

#[test]
fn the_scenario_section_lists_the_paper_arm() {
    let sc = sfc_docs::load_scenario(None).unwrap();
    let mut page = Page::new("t");
    scenario_section(&mut page, &sc);
    let h = page.html();
    // Numbers with 4 decimals at most, trailing zeros dropped.
    assert!(h.contains("<td>l1, l2 [m]</td><td>0.45, 0.45</td>"), "{h}");
    assert!(h.contains("<td>duration T, step h [s]</td><td>10, 0.0025</td>"));
    assert!(h.contains("<td>integrator</td>"));
}

#[test]
fn the_checks_section_passes_the_paper_sfc_and_flags_an_invalid_one() {
    let doc = sfc_docs::fixtures::paper_sfc();
    let maps = MapAnalysis::of_doc(&doc, &[]);
    assert_eq!(maps.iter().map(|m| m.joint).collect::<Vec<_>>(), [1, 2]);
    let valid = ReportEntry::<2> {
        name: "paper".into(),
        source: "sfc.json".into(),
        doc: doc.clone(),
        problems: Vec::new(),
        run: Some(Err("not simulated here".into())),
        maps,
        certificate: None,
        tuning: None,
    };
    let mut page = Page::new("t");
    // The failed run alone makes the report not ok.
    assert!(!checks_section(&mut page, std::slice::from_ref(&valid)));
    let h = page.html();
    assert!(h.contains("<td class=\"good\">valid</td>"));
    assert!(h.contains("failed: not simulated here"));
    assert!(h.contains("<h3>paper, joint 2: analysis of the map</h3>"));
    assert!(!h.contains("VIOLATED"), "the paper SFC has every property");
    let problems = vec!["joint 1: bad".to_string()];
    let invalid = ReportEntry::<2> {
        maps: MapAnalysis::of_doc(&doc, &problems),
        problems,
        run: None,
        ..valid
    };
    assert!(invalid.maps.is_empty());
    let mut page = Page::new("t");
    assert!(!checks_section(&mut page, &[invalid]));
    assert!(page
        .html()
        .contains("<td class=\"bad\">invalid</td><td>joint 1: bad</td><td>not run (invalid)</td>"));
}

#[test]
fn the_tuning_section_names_the_history_file() {
    let points: Vec<ConvergencePoint> = (0..3)
        .map(|g| ConvergencePoint {
            generation: g,
            best: 10.0 / (g + 1) as f64,
            mean: 20.0,
            median: 15.0,
        })
        .collect();
    let mut page = Page::new("t");
    tuning_section(&mut page, &[]);
    assert!(
        !page.html().contains("Tuning convergence"),
        "no history, no section"
    );
    tuning_section(&mut page, &[("runs/a/history.csv".into(), points)]);
    let h = page.html();
    assert!(h.contains("GA convergence: history.csv"));
    assert!(
        h.contains("runs/a/history.csv: best, median and mean cost per generation (3 generations)")
    );
}
