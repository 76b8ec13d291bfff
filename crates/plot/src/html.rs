//! A small builder for self-contained HTML documents (inline CSS and SVG, no scripts, no
//! network): sections, tables, figures. Used by `sfc-tune report`.

use crate::chart::esc;
use std::fmt::Write;

/// One table cell.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    /// Text (escaped on output).
    pub text: String,
    /// CSS class (`num`, `best`, `bad`, `good`, `group`, ...), "" for none.
    pub class: &'static str,
    /// Columns spanned.
    pub colspan: usize,
}

impl Cell {
    /// A plain text cell.
    pub fn text(t: impl Into<String>) -> Cell {
        Cell {
            text: t.into(),
            class: "",
            colspan: 1,
        }
    }
    /// A right-aligned numeric cell.
    pub fn num(t: impl Into<String>) -> Cell {
        Cell {
            text: t.into(),
            class: "num",
            colspan: 1,
        }
    }
    /// The same cell with a CSS class.
    pub fn class(mut self, c: &'static str) -> Cell {
        self.class = c;
        self
    }
    /// The same cell spanning `n` columns.
    pub fn span(mut self, n: usize) -> Cell {
        self.colspan = n;
        self
    }
}

/// A table: a header row and body rows.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Table {
    /// Caption ("" for none).
    pub caption: String,
    /// CSS class of the table element.
    pub class: &'static str,
    /// Header cells.
    pub header: Vec<String>,
    /// Body rows.
    pub rows: Vec<Vec<Cell>>,
}

impl Table {
    /// The HTML of the table.
    pub fn html(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "<table class=\"{}\">",
            if self.class.is_empty() {
                "data"
            } else {
                self.class
            }
        );
        if !self.caption.is_empty() {
            let _ = writeln!(s, "<caption>{}</caption>", esc(&self.caption));
        }
        s.push_str("<thead><tr>");
        for h in &self.header {
            let _ = write!(s, "<th>{}</th>", esc(h));
        }
        s.push_str("</tr></thead>\n<tbody>\n");
        for row in &self.rows {
            s.push_str("<tr>");
            for c in row {
                let class = if c.class.is_empty() {
                    String::new()
                } else {
                    format!(" class=\"{}\"", c.class)
                };
                let span = if c.colspan > 1 {
                    format!(" colspan=\"{}\"", c.colspan)
                } else {
                    String::new()
                };
                let _ = write!(s, "<td{class}{span}>{}</td>", esc(&c.text));
            }
            s.push_str("</tr>\n");
        }
        s.push_str("</tbody></table>\n");
        s
    }
}

/// A self-contained HTML page built from sections.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Page {
    /// Title (head and h1).
    pub title: String,
    /// Body HTML, appended by the methods below.
    body: String,
    /// Table of contents: (anchor, heading).
    toc: Vec<(String, String)>,
}

const CSS: &str = "body{font-family:'DejaVu Sans',Helvetica,Arial,sans-serif;margin:24px auto;max-width:1180px;color:#222;line-height:1.4;padding:0 16px}\
h1{font-size:24px;border-bottom:2px solid #1f77b4;padding-bottom:6px}\
h2{font-size:19px;margin-top:34px;border-bottom:1px solid #ccc;padding-bottom:3px}\
h3{font-size:15px;margin-top:22px}\
table{border-collapse:collapse;margin:10px 0 18px 0;font-size:13px}\
caption{text-align:left;font-weight:bold;padding:4px 0}\
th,td{border:1px solid #c8c8c8;padding:3px 8px;vertical-align:top}\
th{background:#eef2f7;text-align:left}\
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}\
td.best{text-align:right;font-weight:bold;background:#eaf5ea;white-space:nowrap}\
td.group{background:#f6f6f6;font-weight:bold}\
td.good{color:#1a7f1a;font-weight:bold}td.bad{color:#b00020;font-weight:bold}\
figure.plot{margin:12px 0 22px 0;display:inline-block;vertical-align:top}\
figure.plot svg{max-width:100%;height:auto;border:1px solid #e2e2e2}\
figcaption{font-size:12px;color:#555;margin-top:3px}\
nav ul{columns:2;font-size:13px}p.note{font-size:12px;color:#555}\
code{background:#f3f3f3;padding:0 3px}\
p.verdict{font-size:15px;font-weight:bold;padding:8px 12px;border:2px solid;border-radius:4px}\
p.verdict.good{color:#1a5f1a;border-color:#1a7f1a;background:#eaf5ea}\
p.verdict.bad{color:#8b0018;border-color:#b00020;background:#fdecee}";

impl Page {
    /// An empty page.
    pub fn new(title: impl Into<String>) -> Page {
        Page {
            title: title.into(),
            ..Page::default()
        }
    }

    /// Starts a section with an `h2` heading and an anchor `id`.
    pub fn section(&mut self, id: &str, heading: &str) {
        self.toc.push((id.to_string(), heading.to_string()));
        let _ = writeln!(self.body, "<h2 id=\"{}\">{}</h2>", esc(id), esc(heading));
    }

    /// An `h3` subheading.
    pub fn subheading(&mut self, text: &str) {
        let _ = writeln!(self.body, "<h3>{}</h3>", esc(text));
    }

    /// A paragraph of plain text.
    pub fn paragraph(&mut self, text: &str) {
        let _ = writeln!(self.body, "<p>{}</p>", esc(text));
    }

    /// A small note.
    pub fn note(&mut self, text: &str) {
        let _ = writeln!(self.body, "<p class=\"note\">{}</p>", esc(text));
    }

    /// A verdict in a framed box, green when `good`, red otherwise, so a reader cannot miss it.
    pub fn verdict(&mut self, text: &str, good: bool) {
        let _ = writeln!(
            self.body,
            "<p class=\"verdict {}\">{}</p>",
            if good { "good" } else { "bad" },
            esc(text)
        );
    }

    /// A table.
    pub fn table(&mut self, t: &Table) {
        self.body.push_str(&t.html());
    }

    /// An inline SVG figure with a caption. The SVG's XML prolog, if any, is dropped.
    pub fn figure(&mut self, svg: &str, caption: &str) {
        let svg = svg.trim_start_matches(|c: char| c != '<');
        let svg = if svg.starts_with("<?xml") {
            svg.split_once("?>").map_or(svg, |(_, r)| r)
        } else {
            svg
        };
        let _ = writeln!(
            self.body,
            "<figure class=\"plot\">\n{}<figcaption>{}</figcaption></figure>",
            svg.trim(),
            esc(caption)
        );
    }

    /// The complete document.
    pub fn html(&self) -> String {
        let mut s = String::new();
        s.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
        s.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
        let _ = writeln!(s, "<title>{}</title>", esc(&self.title));
        let _ = writeln!(s, "<style>{CSS}</style>\n</head>\n<body>");
        let _ = writeln!(s, "<h1>{}</h1>", esc(&self.title));
        if !self.toc.is_empty() {
            s.push_str("<nav><ul>\n");
            for (id, h) in &self.toc {
                let _ = writeln!(s, "<li><a href=\"#{}\">{}</a></li>", esc(id), esc(h));
            }
            s.push_str("</ul></nav>\n");
        }
        s.push_str(&self.body);
        s.push_str("</body>\n</html>\n");
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn page_is_self_contained_and_escaped() {
        let mut p = Page::new("R <1>");
        p.section("a", "Scenario & more");
        p.table(&Table {
            caption: "t".into(),
            header: vec!["x".into()],
            rows: vec![vec![Cell::num("1.5").class("best")]],
            ..Table::default()
        });
        p.figure(
            "<?xml version=\"1.0\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\"></svg>",
            "cap",
        );
        let h = p.html();
        assert!(h.contains("<title>R &lt;1&gt;</title>"));
        assert!(h.contains("<td class=\"best\">1.5</td>"));
        assert!(h.contains("<figure class=\"plot\">\n<svg"));
        assert!(!h.contains("<?xml"));
        assert!(
            !h.contains("http://")
                || h.matches("http://").count()
                    == h.matches("xmlns=\"http://www.w3.org/2000/svg\"").count()
        );
        assert!(!h.contains("<script"));
    }
}
