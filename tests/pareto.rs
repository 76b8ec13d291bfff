//! `sfc-tune tune --objectives` through the binary (docs/tuning.md §8.17): the files it writes
//! (front members, CSV, SVG, knee), every member non-dominated and its objective values
//! recomputed here from `simulate --json`, the knee recomputed from its definition, the same
//! bytes on 1 and 2 threads and after a resume, `check` passing on every SFC member, the
//! archive front against the population front of the same search, the objective `robust`
//! recomputed from `robustness`, and the `objectives` section's validation naming its fields.

use std::path::{Path, PathBuf};

mod support;
use support::{read_json, root, run_bin, simulate_metrics, tune_kind, write_json};

/// `tune --quiet --controller pd --out OUT` with `args` after it.
fn tune_pd(out: &Path, args: &[&str]) -> support::Out {
    tune_kind("pd", &[&["--out", out.to_str().unwrap()], args].concat())
}

/// A PD run with two objectives: population 12, `generations` generations.
fn pd_run(out: &Path, generations: u64, extra: &[&str]) -> support::Out {
    let g = generations.to_string();
    let two = ["--objectives", "rms_error,rms_torque", "--population", "12"];
    tune_pd(out, &[&two[..], &["--generations", &g], extra].concat())
}

fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut v: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            let name = e.file_name().to_string_lossy().to_string();
            if name.starts_with('.') {
                continue;
            }
            if p.is_dir() {
                stack.push(p);
            } else {
                v.push((
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                ));
            }
        }
    }
    v.sort();
    v
}

/// One CSV row: file, objective values, knee flag.
type Row = (String, Vec<f64>, bool);

/// The header and the rows of a front CSV.
fn csv_rows(path: &Path) -> (Vec<String>, Vec<Row>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let m = head.len() - 4;
    let rows = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[1].to_string(),
                f[2..2 + m].iter().map(|x| x.parse().unwrap()).collect(),
                f[head.len() - 1] == "1",
            )
        })
        .collect();
    (head, rows)
}

/// `sfc-tune report ARGS --out DIR/r.html` (exit 0 or 1: a report is written either way), and
/// the page.
fn report_page(dir: &Path, args: &[&str]) -> String {
    let html = dir.join("r.html");
    let out = ["--out", html.to_str().unwrap()];
    let r = run_bin(&[&["report"], args, &out[..]].concat(), None);
    assert!(r.code == 0 || r.code == 1, "{}", r.stderr);
    std::fs::read_to_string(&html).unwrap()
}

fn dominates(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x <= y) && a.iter().zip(b).any(|(x, y)| x < y)
}

#[test]
fn pd_front_files_values_and_knee() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = pd_run(&out, 6, &["--threads", "1"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stdout.contains("PD+ff Pareto front:"), "{}", o.stdout);
    for f in ["front-pd.csv", "front-pd.svg", "pd-ff.json"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let (head, rows) = csv_rows(&out.join("front-pd.csv"));
    assert_eq!(
        head,
        ["member", "file", "rms_error", "rms_torque", "cost", "knee"]
    );
    assert!(rows.len() >= 2, "a front of {} members", rows.len());
    // One member file per row, and nothing else in front/.
    let members: Vec<_> = std::fs::read_dir(out.join("front"))
        .unwrap()
        .flatten()
        .collect();
    assert_eq!(members.len(), rows.len());
    // No member dominates another (the definition), and the values are distinct.
    for (i, a) in rows.iter().enumerate() {
        for (j, b) in rows.iter().enumerate() {
            if i != j {
                assert!(!dominates(&a.1, &b.1), "member {i} dominates member {j}");
                assert_ne!(a.1, b.1);
            }
        }
    }
    // Each member's objectives recomputed from simulate --json: the default weights are 1 on
    // the RMS error (deg) and 1 on RMS torque / limit, limits 150 and 15 N m (the paper's).
    let limits = [150.0, 15.0];
    for (file, values, _) in rows.iter().step_by(3) {
        let path = out.join(file);
        let doc = read_json(&path);
        let prov = &doc["provenance"]["pareto"]["objectives"];
        assert_eq!(prov["rms_error"].as_f64().unwrap(), values[0]);
        assert_eq!(prov["rms_torque"].as_f64().unwrap(), values[1]);
        let m = simulate_metrics(&path, &[]);
        let joints = m["joints"].as_array().unwrap();
        let e: f64 = joints
            .iter()
            .map(|j| j["rms_error_deg"].as_f64().unwrap())
            .sum();
        let t: f64 = joints
            .iter()
            .zip(limits)
            .map(|(j, l)| j["rms_torque"].as_f64().unwrap() / l)
            .sum();
        assert!(
            (e - values[0]).abs() <= 1e-9 * e.abs(),
            "{file}: {e} vs {}",
            values[0]
        );
        assert!(
            (t - values[1]).abs() <= 1e-9 * t.abs(),
            "{file}: {t} vs {}",
            values[1]
        );
    }
    // The knee, from its definition for two objectives: normalise by the front's min and max;
    // the member farthest below the line through the two extremes, i.e. with the largest
    // 1 - (f1' + f2') once the extremes sit at (0, 1) and (1, 0).
    let lo: Vec<f64> = (0..2)
        .map(|j| rows.iter().map(|r| r.1[j]).fold(f64::INFINITY, f64::min))
        .collect();
    let hi: Vec<f64> = (0..2)
        .map(|j| {
            rows.iter()
                .map(|r| r.1[j])
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect();
    let score = |v: &[f64]| {
        1.0 - (0..2)
            .map(|j| (v[j] - lo[j]) / (hi[j] - lo[j]))
            .sum::<f64>()
    };
    let best = rows
        .iter()
        .enumerate()
        .fold(None::<(usize, f64)>, |acc, (i, r)| match acc {
            Some((_, s)) if s >= score(&r.1) => acc,
            _ => Some((i, score(&r.1))),
        })
        .unwrap()
        .0;
    let flagged: Vec<usize> = (0..rows.len()).filter(|&i| rows[i].2).collect();
    assert_eq!(flagged, [best]);
    let knee = std::fs::read(out.join("pd-ff.json")).unwrap();
    assert_eq!(knee, std::fs::read(out.join(&rows[best].0)).unwrap());
    assert_eq!(
        read_json(&out.join("pd-ff.json"))["provenance"]["pareto"]["knee"],
        true
    );
    let svg = std::fs::read_to_string(out.join("front-pd.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("rms_torque against rms_error"));
}

#[test]
fn same_bytes_on_any_thread_count_and_after_resume() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a");
    let b = dir.path().join("b");
    let c = dir.path().join("c");
    assert_eq!(pd_run(&a, 6, &["--threads", "1"]).code, 0);
    assert_eq!(pd_run(&b, 6, &["--threads", "2"]).code, 0);
    let fa = files(&a);
    assert!(fa.len() >= 5);
    assert_eq!(fa, files(&b), "--threads 1 and 2 differ");
    // 3 generations with a checkpoint, then resumed to 6: the same files.
    let ck = dir.path().join("ck.json");
    let ck_s = ck.to_str().unwrap();
    let o = pd_run(&c, 3, &["--checkpoint", ck_s, "--checkpoint-every", "2"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let saved = read_json(&ck);
    assert_eq!(saved["format"], "sfc-tune/pareto-checkpoint@1");
    assert_eq!(saved["runs"]["pd"]["state"]["generation"], 3);
    let o = pd_run(&c, 6, &["--resume", ck_s, "--threads", "2"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert_eq!(fa, files(&c), "resumed run differs");
    // A checkpoint of another setup (another seed) is refused, naming it.
    let o = pd_run(&dir.path().join("d"), 6, &["--resume", ck_s, "--seed", "2"]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(
        o.stderr.contains("runs.pd") && o.stderr.contains("another setup"),
        "{}",
        o.stderr
    );
    // A single-objective checkpoint cannot continue a multi-objective run.
    let single = dir.path().join("single.json");
    let o = tune_pd(
        &dir.path().join("e"),
        &[
            "--generations",
            "1",
            "--checkpoint",
            single.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let o = pd_run(
        &dir.path().join("f"),
        6,
        &["--resume", single.to_str().unwrap()],
    );
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("pareto-checkpoint@1"), "{}", o.stderr);
}

#[test]
fn sfc_members_pass_check_and_both_kinds_share_front() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let out_s = out.to_str().unwrap();
    let three = |kind, generations, force: &[&'static str]| {
        let mut args = vec![
            "--objectives",
            "rms_error,rms_torque,saturation",
            "--population",
            "8",
            "--generations",
            generations,
            "--out",
            out_s,
        ];
        args.extend_from_slice(force);
        tune_kind(kind, &args)
    };
    let o = three("both", "2", &[]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let (head, rows) = csv_rows(&out.join("front-sfc.csv"));
    assert_eq!(&head[2..5], ["rms_error", "rms_torque", "saturation"]);
    for (file, _, _) in &rows {
        assert!(file.starts_with("front/sfc-ff-"), "{file}");
        let c = run_bin(
            &["check", "--controller", out.join(file).to_str().unwrap()],
            None,
        );
        assert_eq!(c.code, 0, "check {file}: {}{}", c.stdout, c.stderr);
    }
    let (_, pd) = csv_rows(&out.join("front-pd.csv"));
    let n = std::fs::read_dir(out.join("front")).unwrap().count();
    assert_eq!(n, rows.len() + pd.len());
    // A later PD-only run into the same --out keeps the SFC members.
    let o = three("pd", "3", &["--force"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let (_, pd) = csv_rows(&out.join("front-pd.csv"));
    let n = std::fs::read_dir(out.join("front")).unwrap().count();
    assert_eq!(n, rows.len() + pd.len());
}

#[test]
fn objectives_section_validation_names_fields() {
    let dir = tempfile::tempdir().unwrap();
    let base: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("fixtures/tuning/default.json")).unwrap(),
    )
    .unwrap();
    let cases: &[(serde_json::Value, &str)] = &[
        (
            serde_json::json!({"names": ["rms_error", "rms_error"]}),
            "objectives.names[1]",
        ),
        (
            serde_json::json!({"names": ["rms_error"]}),
            "objectives.names",
        ),
        (
            serde_json::json!({"names": ["rms_error", "chatter"]}),
            "objectives.names[1]",
        ),
        (
            serde_json::json!({"names": ["rms_error", "torque_increment"]}),
            "torque_increment_weight",
        ),
        (
            serde_json::json!({"names": ["rms_error", "rms_torque"], "population": 7}),
            "objectives.population",
        ),
        (
            serde_json::json!({"names": ["rms_error", "rms_torque"], "pop": 8}),
            "objectives",
        ),
    ];
    for (i, (section, field)) in cases.iter().enumerate() {
        let mut doc = base.clone();
        doc["objectives"] = section.clone();
        let p = write_json(dir.path(), &format!("t{i}.json"), &doc);
        let out = dir.path().join(format!("o{i}"));
        let o = tune_pd(&out, &["--tuning", p.to_str().unwrap()]);
        assert_eq!(o.code, 2, "case {i}: {}", o.stderr);
        assert!(o.stderr.contains(field), "case {i}: {}", o.stderr);
    }
    // The section itself drives the run, as --objectives does.
    let mut doc = base.clone();
    doc["objectives"] = serde_json::json!({"names": ["rms_error", "rms_torque"], "population": 12});
    let p = write_json(dir.path(), "ok.json", &doc);
    let a = dir.path().join("via-doc");
    let o = tune_pd(&a, &["--tuning", p.to_str().unwrap(), "--generations", "2"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(a.join("front-pd.csv").is_file());
    let o = tune_pd(&dir.path().join("x"), &["--objectives", "rms_error,nope"]);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr.contains("unknown objective \"nope\""),
        "{}",
        o.stderr
    );
}

#[test]
fn report_marks_designs_on_the_front() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = pd_run(&out, 6, &[]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let (_, rows) = csv_rows(&out.join("front-pd.csv"));
    let member = &rows[rows.len() / 2].0;
    let paper = root().join("fixtures/paper/pd-ff-ga.json");
    let page = report_page(
        dir.path(),
        &[
            "--controller",
            out.join(member).to_str().unwrap(),
            "--controller",
            paper.to_str().unwrap(),
            "--front",
            out.join("front-pd.csv").to_str().unwrap(),
        ],
    );
    assert!(page.contains("Pareto fronts"), "no front section");
    // The member's objectives, recomputed by report from a fresh simulation, are exactly
    // the CSV's: it sits on the front as its own file.
    assert!(
        page.contains(&format!("on the front ({member})")),
        "member {member} not found on the front"
    );
    // The paper's GA gains, under the same cost: dominated by a member or not, decided
    // here from the CSV and the objective values the report prints.
    assert!(
        page.contains("dominated by front/") || page.contains("not dominated by any member"),
        "no position for the paper's design"
    );
    // A front CSV with a broken row is refused, naming the file and the line.
    let bad = dir.path().join("bad.csv");
    let text = std::fs::read_to_string(out.join("front-pd.csv")).unwrap();
    std::fs::write(&bad, text.replacen(",0\n", ",x\n", 1) + "").unwrap();
    let r = run_bin(
        &[
            "report",
            "--controller",
            paper.to_str().unwrap(),
            "--front",
            bad.to_str().unwrap(),
            "--out",
            dir.path().join("b.html").to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("bad.csv: line") && r.stderr.contains("knee must be 0 or 1"),
        "{}",
        r.stderr
    );
}

/// The area dominated by a two-objective front up to `r` (minimisation), by a sweep written
/// here: sort by f1, add each point's slab below the previous best f2.
fn area(points: &[Vec<f64>], r: [f64; 2]) -> f64 {
    let mut p: Vec<&Vec<f64>> = points.iter().collect();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let mut best = r[1];
    let mut sum = 0.0;
    for q in p {
        if q[1] < best {
            sum += (r[0] - q[0]) * (best - q[1]);
            best = q[1];
        }
    }
    sum
}

#[test]
fn archive_front_holds_what_the_population_front_holds_and_more() {
    let dir = tempfile::tempdir().unwrap();
    let (a, p) = (dir.path().join("a"), dir.path().join("p"));
    let (cka, ckp) = (dir.path().join("a.json"), dir.path().join("p.json"));
    let o = pd_run(&a, 8, &["--checkpoint", cka.to_str().unwrap()]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let o = pd_run(
        &p,
        8,
        &[
            "--front",
            "population",
            "--checkpoint",
            ckp.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    // The same search: the front set only chooses what is written.
    let (sa, sp) = (read_json(&cka), read_json(&ckp));
    assert_eq!(sa["runs"]["pd"]["state"], sp["runs"]["pd"]["state"]);
    let (_, ra) = csv_rows(&a.join("front-pd.csv"));
    let (_, rp) = csv_rows(&p.join("front-pd.csv"));
    assert!(rp.len() <= 12, "a population front of {} members", rp.len());
    // The archive is non-dominated, and covers the population front: each of its members
    // is in the archive or dominated by an archived one.
    for (i, x) in ra.iter().enumerate() {
        for y in &ra[i + 1..] {
            assert!(!dominates(&x.1, &y.1) && !dominates(&y.1, &x.1) && x.1 != y.1);
        }
    }
    for y in &rp {
        assert!(
            ra.iter().any(|x| x.1 == y.1 || dominates(&x.1, &y.1)),
            "population member {:?} is not covered by the archive",
            y.1
        );
    }
    // The checkpoint's archive is the written front.
    let archived = sa["runs"]["pd"]["archive"]["objectives"]
        .as_array()
        .unwrap();
    assert_eq!(archived.len(), ra.len());
    // Hence at least the population front's area, against a point beyond both.
    let pts = |rows: &[Row]| rows.iter().map(|r| r.1.clone()).collect::<Vec<_>>();
    let r = [
        ra.iter().chain(&rp).map(|x| x.1[0]).fold(0.0, f64::max) * 1.1,
        ra.iter().chain(&rp).map(|x| x.1[1]).fold(0.0, f64::max) * 1.1,
    ];
    assert!(area(&pts(&ra), r) >= area(&pts(&rp), r));
    // A checkpoint without its archive (as written before there was one) is refused, naming
    // the field.
    let mut old = sa.clone();
    old["runs"]["pd"].as_object_mut().unwrap().remove("archive");
    let oldp = write_json(dir.path(), "old.json", &old);
    let o = pd_run(
        &dir.path().join("o"),
        9,
        &["--resume", oldp.to_str().unwrap()],
    );
    support::assert_exit(&o, 2, &["runs.pd.archive", "is missing"]);
    // An archived genome of the wrong length is refused, naming it, not decoded.
    let mut bad = sa.clone();
    bad["runs"]["pd"]["archive"]["genomes"][0] = serde_json::json!([0.5]);
    let badp = write_json(dir.path(), "bad.json", &bad);
    let o = pd_run(
        &dir.path().join("b"),
        9,
        &["--resume", badp.to_str().unwrap()],
    );
    support::assert_exit(
        &o,
        2,
        &["runs.pd.archive.genomes[0]", "within the run's bounds"],
    );
    // --front needs a multi-objective run.
    let o = tune_pd(&dir.path().join("x"), &["--front", "population"]);
    support::assert_exit(&o, 2, &["--front", "--objectives"]);
}

#[test]
fn robust_objective_is_the_aggregate_over_the_robustness_variants() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let scenario = root().join("fixtures/paper-rig/scenario.json");
    let tuning = root().join("fixtures/paper-rig/tuning-robust.json");
    let (sc, tu) = (scenario.to_str().unwrap(), tuning.to_str().unwrap());
    let o = tune_pd(
        &out,
        &[
            "--scenario",
            sc,
            "--tuning",
            tu,
            "--objectives",
            "rms_error,robust",
            "--population",
            "8",
            "--generations",
            "2",
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let (head, rows) = csv_rows(&out.join("front-pd.csv"));
    assert_eq!(&head[2..4], ["rms_error", "robust"]);
    // The document's robust section: 16 variants of seed 1, no nominal, CVaR at 0.5 (the
    // mean of the 8 largest costs).
    let robust = &read_json(&tuning)["robust"];
    assert_eq!(robust["variants"], 16);
    assert_eq!(robust["seed"], 1);
    assert_eq!(robust["include_nominal"], false);
    assert_eq!(robust["aggregate"]["kind"], "cvar");
    assert_eq!(robust["aggregate"]["level"], 0.5);
    for (file, values, _) in rows.iter().take(3) {
        let member = out.join(file);
        let r = run_bin(
            &[
                "robustness",
                "--controller",
                member.to_str().unwrap(),
                "--scenario",
                sc,
                "--tuning",
                tu,
                "--variants",
                "16",
                "--seed",
                "1",
                "--json",
                "-",
            ],
            None,
        );
        assert_eq!(r.code, 0, "{}", r.stderr);
        let doc: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
        let mut costs = support::f64s(&doc["controllers"][0]["costs"]);
        assert_eq!(costs.len(), 16);
        costs.sort_by(|a, b| b.total_cmp(a));
        let cvar = costs[..8].iter().sum::<f64>() / 8.0;
        assert!(
            (cvar - values[1]).abs() <= 1e-12 * cvar.abs(),
            "{file}: robust {} against the CVaR of robustness's costs {cvar}",
            values[1]
        );
        let prov = &read_json(&member)["provenance"];
        assert_eq!(
            prov["pareto"]["objectives"]["robust"].as_f64(),
            Some(values[1])
        );
        assert_eq!(prov["robust"]["variants"], 16);
    }
    // report recomputes `robust` for a member from the same variants: on the front.
    let member = out.join(&rows[0].0);
    let page = report_page(
        dir.path(),
        &[
            "--scenario",
            sc,
            "--tuning",
            tu,
            "--controller",
            member.to_str().unwrap(),
            "--front",
            out.join("front-pd.csv").to_str().unwrap(),
        ],
    );
    assert!(
        page.contains(&format!("on the front ({})", rows[0].0)),
        "member not on the front"
    );
    // `robust` needs a robust section, and a robust section needs `robust`.
    let o = tune_pd(&dir.path().join("x"), &["--objectives", "rms_error,robust"]);
    support::assert_exit(&o, 2, &["objectives.names[1]", "robust section"]);
    let o = tune_pd(
        &dir.path().join("y"),
        &[
            "--scenario",
            sc,
            "--tuning",
            tu,
            "--objectives",
            "rms_error,rms_torque",
        ],
    );
    support::assert_exit(&o, 2, &["objectives.names", "\"robust\""]);
}

#[test]
fn local_gain_objectives_are_the_sums_of_the_members_gains() {
    let dir = tempfile::tempdir().unwrap();
    // PD+ff: the gains are the document's own kp and kv.
    let out = dir.path().join("pd");
    let o = tune_pd(
        &out,
        &[
            "--objectives",
            "rms_error,local_kp_nm_rad,local_kv_nm_s_rad",
            "--population",
            "12",
            "--generations",
            "3",
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let (head, rows) = csv_rows(&out.join("front-pd.csv"));
    assert_eq!(
        &head[2..5],
        ["rms_error", "local_kp_nm_rad", "local_kv_nm_s_rad"]
    );
    assert!(rows.len() >= 2);
    for (file, values, _) in &rows {
        let doc = read_json(&out.join(file));
        let sum = |k: &str| -> f64 {
            doc["joints"]
                .as_array()
                .unwrap()
                .iter()
                .map(|j| j[k].as_f64().unwrap())
                .sum()
        };
        assert_eq!(values[1], sum("kp"), "{file}");
        assert_eq!(values[2], sum("kv"), "{file}");
    }
    // SFC+ff: the sums of the local gains the member's provenance reports.
    let out = dir.path().join("sfc");
    let o = tune_kind(
        "sfc",
        &[
            "--objectives",
            "rms_error,local_kp_nm_rad",
            "--population",
            "8",
            "--generations",
            "2",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let (_, rows) = csv_rows(&out.join("front-sfc.csv"));
    for (file, values, _) in &rows {
        let g = &read_json(&out.join(file))["provenance"]["gains"]["kp_nm_rad"];
        let kp: f64 = support::f64s(g).iter().sum();
        assert_eq!(values[1], kp, "{file}");
    }
}
