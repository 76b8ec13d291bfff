//! Every citation of the repository's mathematical documentation (`docs/FILE.md §N` in code,
//! documents, fixtures and READMEs) names a file in `docs/` and a section heading that exists
//! in it, and no source cites a document that is not in the repository.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Files under `dir` (recursively) with one of the extensions, skipping build output.
fn files(dir: &Path, exts: &[&str], out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if p.is_dir() {
            if name != "target" && !name.starts_with('.') {
                files(&p, exts, out);
            }
        } else if exts.iter().any(|x| name.ends_with(x)) {
            out.push(p);
        }
    }
}

/// The section numbers of a docs file: "# 4 Title" gives "4", "## 4.3 Title" gives "4.3".
fn sections(text: &str) -> Vec<String> {
    text.lines()
        .filter(|l| l.starts_with('#'))
        .filter_map(|l| l.trim_start_matches('#').split_whitespace().next())
        .map(|n| n.to_string())
        .collect()
}

#[test]
fn every_docs_citation_names_an_existing_section() {
    let root = root();
    let mut all = Vec::new();
    for d in ["crates", "tests", "fixtures"] {
        files(&root.join(d), &[".rs", ".md", ".json", ".toml"], &mut all);
    }
    all.push(root.join("README.md"));
    let mut checked = 0;
    let mut bad = Vec::new();
    for p in &all {
        let text = std::fs::read_to_string(p).unwrap();
        for (i, _) in text.match_indices("docs/") {
            let rest = &text[i + 5..];
            let Some(end) = rest.find(".md") else {
                continue;
            };
            let file = &rest[..end];
            if file.is_empty() || !file.chars().all(|c| c.is_ascii_lowercase() || c == '-') {
                continue;
            }
            let doc = root.join("docs").join(format!("{file}.md"));
            let Ok(doc_text) = std::fs::read_to_string(&doc) else {
                bad.push(format!("{}: cites missing docs/{file}.md", p.display()));
                continue;
            };
            let after = &rest[end + 3..];
            if let Some(sec) = after.strip_prefix(" §") {
                let n: String = sec
                    .chars()
                    .take_while(|c| c.is_ascii_digit() || *c == '.')
                    .collect();
                let n = n.trim_end_matches('.');
                if !sections(&doc_text).iter().any(|s| s == n) {
                    bad.push(format!(
                        "{}: docs/{file}.md has no section {n}",
                        p.display()
                    ));
                }
            }
            checked += 1;
        }
        // Fixture documents keep their descriptions (they are inputs, and their SHA-256
        // digests are recorded in every tuned controller's provenance).
        let is_fixture_doc = p.extension().is_some_and(|e| e == "json");
        if text.contains("SPEC ") && !p.ends_with("doc_refs.rs") && !is_fixture_doc {
            bad.push(format!(
                "{}: cites SPEC, which is not in the repository",
                p.display()
            ));
        }
    }
    assert!(
        checked > 50,
        "only {checked} citations found: is the scan broken?"
    );
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn the_section_parser_reads_numbered_headings() {
    let s = sections("# 4 The SFC\ntext\n## 4.3 Sectorial conditions\n### 4.3.1 More\n");
    assert_eq!(s, ["4", "4.3", "4.3.1"]);
}
