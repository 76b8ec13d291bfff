//! Integration tests of `sfc-tune tune` (determinism, resume, cost) through the real binary,
//! each in its own temporary directory, on reduced budgets.

use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

use sfc_tuning::{score_doc, LoadedTuning};

mod support;
use support::bin;

fn tune(dir: &Path, args: &[&str]) -> Output {
    bin()
        .current_dir(dir)
        .arg("tune")
        .args(args)
        .output()
        .expect("run sfc-tune")
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// File name -> bytes of every file in `dir`.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

fn assert_same_files(a: &Path, b: &Path) {
    let (fa, fb) = (files(a), files(b));
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&fa), names(&fb));
    for ((n, x), (_, y)) in fa.iter().zip(&fb) {
        assert!(
            x == y,
            "{n} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

const SMALL: &[&str] = &["--population", "10", "--quiet"];

/// `tune` on the [`SMALL`] budget with `args` after it, in `dir`.
fn tune_small(dir: &Path, args: &[&str]) -> Output {
    tune(dir, &[SMALL, args].concat())
}

/// `tune` of an SFC+ff in `dir` on the [`SMALL`] budget with rule-table search on (the
/// default tuning document with `search_rules` true, as `dir/t.json`), then `args`.
fn tune_with_rule_search(dir: &Path, args: &[&str]) -> Output {
    let text = sfc_tuning::default_tuning_text()
        .replace("\"search_rules\": false", "\"search_rules\": true");
    std::fs::write(dir.join("t.json"), text).unwrap();
    tune_small(
        dir,
        &[&["--tuning", "t.json", "--controller", "sfc"], args].concat(),
    )
}

/// `tune` of an SFC+ff in `dir` for one generation of population 4 into `out`, after the
/// arguments `seeding` (`--initial`, `--base`, `--joint`) that start it from a design.
fn one_seeded_generation(dir: &Path, seeding: &[&str], out: &str) -> Output {
    let after = [
        "--generations",
        "1",
        "--population",
        "4",
        "--quiet",
        "--out",
        out,
    ];
    tune(dir, &[&["--controller", "sfc"], seeding, &after].concat())
}

#[test]
fn output_is_byte_identical_with_every_simd_instruction_set() {
    // Population 20 gives 18 evaluations per generation: two full chunks of 8 and a padded
    // remainder of 2, so every path of the batched fitness runs.
    let tmp = tempfile::tempdir().unwrap();
    let mut stdouts = Vec::new();
    let sets = ["portable", "avx2", "avx512", "auto"];
    for set in sets {
        let o = tune(
            tmp.path(),
            &[
                "--population",
                "20",
                "--generations",
                "4",
                "--quiet",
                "--simd",
                set,
                "--out",
                set,
            ],
        );
        ok(&o);
        stdouts.push(o.stdout);
    }
    for (set, out) in sets.iter().zip(&stdouts).skip(1) {
        assert_same_files(&tmp.path().join("portable"), &tmp.path().join(set));
        assert_eq!(&stdouts[0], out, "stdout with --simd {set}");
    }
    // Not an instruction set: bad usage.
    let o = tune(tmp.path(), &["--simd", "sse9", "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn output_is_byte_identical_for_1_2_and_8_threads() {
    let tmp = tempfile::tempdir().unwrap();
    let mut stdouts = Vec::new();
    for t in ["1", "2", "8"] {
        let o = tune(
            tmp.path(),
            &[
                SMALL,
                &[
                    "--generations",
                    "3",
                    "--threads",
                    t,
                    "--out",
                    &format!("out{t}"),
                ],
            ]
            .concat(),
        );
        ok(&o);
        stdouts.push(o.stdout);
    }
    let p = |t: &str| tmp.path().join(format!("out{t}"));
    let names: Vec<String> = files(&p("1")).into_iter().map(|f| f.0).collect();
    assert_eq!(
        names,
        [
            "history-pd.csv",
            "history-pd.svg",
            "history-sfc.csv",
            "history-sfc.svg",
            "pd-ff.json",
            "sfc-ff.json"
        ]
    );
    assert_same_files(&p("1"), &p("2"));
    assert_same_files(&p("1"), &p("8"));
    assert_eq!(stdouts[0], stdouts[1]);
    assert_eq!(stdouts[0], stdouts[2]);
    // The history has one row per generation 0..=3 plus the header.
    let h = std::fs::read_to_string(p("1").join("history-sfc.csv")).unwrap();
    assert_eq!(h.lines().count(), 5);
    assert_eq!(
        h.lines().next().unwrap(),
        "generation,evaluations,best,mean,median"
    );
    // The tuned definitions parse as controller documents and carry their provenance.
    let doc = sfc_docs::load_controller(&p("1").join("sfc-ff.json")).unwrap();
    let prov = doc.provenance.unwrap();
    assert_eq!(prov["generations"], 3);
    // SHADE (the default) evaluates one trial per member each generation; 40 of its 3,840
    // evaluations are too few for L-SHADE to shrink the 10 members.
    assert_eq!(prov["evaluations"], 10 * (1 + 3));
    assert_eq!(prov["seed"], 1);
    assert_eq!(prov["inert_parameters"].as_array().unwrap().len(), 8);
    assert!(prov["scenario"]["digest"].as_str().unwrap().len() == 64);
}

#[test]
fn resume_after_a_shorter_run_matches_an_uninterrupted_run() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    ok(&tune_small(d, &["--generations", "6", "--out", "full"]));
    // First leg stops at generation 4 (checkpoint every 3 and at the end of each run).
    ok(&tune_small(
        d,
        &[
            "--generations",
            "4",
            "--out",
            "part",
            "--checkpoint",
            "ck.json",
            "--checkpoint-every",
            "3",
        ],
    ));
    assert!(d.join("ck.json").exists());
    ok(&tune_small(
        d,
        &[
            "--generations",
            "6",
            "--out",
            "resumed",
            "--resume",
            "ck.json",
            "--threads",
            "1",
        ],
    ));
    assert_same_files(&d.join("full"), &d.join("resumed"));
}

#[test]
fn resume_after_a_kill_matches_an_uninterrupted_run() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let args = [SMALL, &["--controller", "sfc", "--generations", "12"]].concat();
    ok(&tune(d, &[&args[..], &["--out", "full"]].concat()));
    let mut child = bin()
        .current_dir(d)
        .arg("tune")
        .args(&args)
        .args([
            "--out",
            "killed",
            "--checkpoint",
            "ck.json",
            "--checkpoint-every",
            "2",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill as soon as a first checkpoint exists (if the run has already finished, the
    // checkpoint holds its final state, which must resume to the same output too).
    let t0 = Instant::now();
    while !d.join("ck.json").exists() && t0.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(5));
    }
    let _ = child.kill();
    let _ = child.wait();
    assert!(d.join("ck.json").exists(), "no checkpoint was written");
    ok(&tune(
        d,
        &[&args[..], &["--out", "resumed", "--resume", "ck.json"]].concat(),
    ));
    assert_same_files(&d.join("full"), &d.join("resumed"));
}

#[test]
fn a_foreign_checkpoint_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let base = [SMALL, &["--controller", "pd", "--generations", "2"]].concat();
    ok(&tune(
        d,
        &[&base[..], &["--out", "a", "--checkpoint", "ck.json"]].concat(),
    ));
    // Another seed.
    let o = tune(
        d,
        &[
            &base[..],
            &["--out", "b", "--resume", "ck.json", "--seed", "7"],
        ]
        .concat(),
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("different setup"), "{err}");
    assert!(!d.join("b").join("pd-ff.json").exists());
    // Another tuning document (one weight changed).
    let text = sfc_tuning::default_tuning_text().replace(
        "\"rms_error_ss_weight\": [5.0, 5.0]",
        "\"rms_error_ss_weight\": [5.0, 6.0]",
    );
    assert_ne!(text, sfc_tuning::default_tuning_text());
    std::fs::write(d.join("t.json"), text).unwrap();
    let o = tune(
        d,
        &[
            &base[..],
            &["--out", "c", "--resume", "ck.json", "--tuning", "t.json"],
        ]
        .concat(),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("different setup"));
    // A checkpoint that holds no run of this invocation.
    let o = tune(
        d,
        &[
            SMALL,
            &[
                "--controller",
                "sfc",
                "--generations",
                "2",
                "--out",
                "e",
                "--resume",
                "ck.json",
            ],
        ]
        .concat(),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("holds no run"));
    // Not a checkpoint at all.
    std::fs::write(d.join("junk.json"), "{\"format\": \"x\"}").unwrap();
    let o = tune(
        d,
        &[&base[..], &["--out", "f", "--resume", "junk.json"]].concat(),
    );
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn bad_tuning_documents_are_reported_with_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let text = sfc_tuning::default_tuning_text()
        .replace("\"singleton_max_nm\": 360.0", "\"singleton_max_nm\": 100.0");
    std::fs::write(d.join("t.json"), text).unwrap();
    let o = tune(d, &["--tuning", "t.json", "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("sfc.joints[1].singleton_max_nm"), "{err}");
}

fn cost_of(path: PathBuf) -> f64 {
    let doc = sfc_docs::load_controller(&path).unwrap();
    doc.provenance.unwrap()["cost"].as_f64().unwrap()
}

#[test]
fn tuned_controllers_beat_the_papers_on_a_reduced_budget() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    ok(&tune(
        d,
        &[
            "--population",
            "16",
            "--generations",
            "8",
            "--quiet",
            "--out",
            "o",
        ],
    ));
    // The paper's controllers scored independently of the binary, with the same cost.
    let scenario = sfc_docs::load_scenario(None).unwrap();
    let cost = LoadedTuning::default_doc().doc.cost;
    let paper_sfc = score_doc(&scenario, &cost, &sfc_docs::fixtures::paper_sfc()).unwrap();
    let paper_pd = score_doc(&scenario, &cost, &sfc_docs::fixtures::paper_pd_ga()).unwrap();
    let sfc = cost_of(d.join("o").join("sfc-ff.json"));
    let pd = cost_of(d.join("o").join("pd-ff.json"));
    assert!(
        sfc <= paper_sfc.cost.total,
        "tuned SFC {sfc} > paper {}",
        paper_sfc.cost.total
    );
    assert!(
        pd <= paper_pd.cost.total,
        "tuned PD {pd} > paper {}",
        paper_pd.cost.total
    );
    // The cost in the provenance is the cost of the written controller.
    let tuned = sfc_docs::load_controller(&d.join("o").join("sfc-ff.json")).unwrap();
    let rescored = score_doc(&scenario, &cost, &tuned).unwrap();
    assert_eq!(rescored.cost.total, sfc);
}

#[test]
fn rule_table_search_writes_valid_controllers() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    ok(&tune_with_rule_search(
        d,
        &["--generations", "3", "--out", "o"],
    ));
    // load_controller re-checks every sectorial condition of every joint.
    let doc = sfc_docs::load_controller(&d.join("o").join("sfc-ff.json")).unwrap();
    assert_eq!(doc.joints(), 2);
}

#[test]
fn rule_table_search_output_passes_check() {
    // `tune` with rule-table search must only ship designs that `sfc-tune check` accepts
    // (exit 0: sectorial conditions and every property P1..P6).
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    for seed in ["1", "2", "3"] {
        let out = format!("o{seed}");
        ok(&tune_with_rule_search(
            d,
            &["--generations", "2", "--seed", seed, "--out", &out],
        ));
        let c = bin()
            .current_dir(d)
            .args(["check", &format!("{out}/sfc-ff.json")])
            .output()
            .expect("run sfc-tune check");
        ok(&c);
    }
}

#[test]
fn a_joint_by_joint_tune_is_never_worse_than_its_base() {
    // Population 4 for one generation: unseeded, the run ended at 39.87 against a base of
    // 28.39 (measured with the binary before the base seeded the population); seeded, with
    // elitism, it can only keep or improve the base.
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    ok(&tune(
        d,
        &[
            "--controller",
            "sfc",
            "--generations",
            "20",
            "--population",
            "10",
            "--quiet",
            "--out",
            "base",
        ],
    ));
    ok(&one_seeded_generation(
        d,
        &["--joint", "2", "--base", "base/sfc-ff.json"],
        "j2",
    ));
    let base = cost_of(d.join("base/sfc-ff.json"));
    let tuned = cost_of(d.join("j2/sfc-ff.json"));
    assert!(tuned <= base * (1.0 + 1e-12), "{tuned} > base {base}");
    let p = support::read_json(&d.join("j2/sfc-ff.json"))["provenance"].clone();
    assert_eq!(p["base_seeded"], true);
}

#[test]
fn an_initial_controller_seeds_its_run() {
    // Population 4 for one generation gave an SFC+ff of cost 42.00 unseeded, worse than the
    // paper's 37.00; seeded with the paper's design the run keeps or improves it.
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let paper = support::fixture("sfc-ff.json");
    ok(&one_seeded_generation(
        d,
        &["--initial", paper.to_str().unwrap()],
        "a",
    ));
    let tuned = cost_of(d.join("a/sfc-ff.json"));
    let scenario = sfc_docs::load_scenario(None).unwrap();
    let tuning = LoadedTuning::load(None).unwrap();
    let doc = sfc_docs::load_controller(&paper).unwrap();
    let theirs = score_doc(&scenario, &tuning.doc.cost, &doc)
        .unwrap()
        .cost
        .total;
    assert!(
        tuned <= theirs * (1.0 + 1e-12),
        "{tuned} > the paper's {theirs}"
    );
    // A PD+ff definition cannot seed an SFC+ff run.
    let pd = support::fixture("pd-ff-ga.json");
    let o = one_seeded_generation(d, &["--initial", pd.to_str().unwrap()], "b");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot seed the run"));
}
