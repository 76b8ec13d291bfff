//! The progress bars of `sfc-tune tune` (generation, best cost or archive size,
//! evaluations/s, ETA), shown on a terminal only: a GA observer, or the multi-objective
//! run's progress callback, so the run itself never depends on them.

use std::time::Instant;

use ga::{GaState, Observer, Termination, TerminationReason};
use indicatif::{ProgressBar, ProgressStyle};

/// Progress bar (generation, best cost, evaluations/s, ETA) on a terminal.
pub(super) struct Progress {
    bar: ProgressBar,
    label: &'static str,
    start: Instant,
    evals0: u64,
    /// Counts evaluations, not generations (the budget is `max_evaluations`).
    by_evaluations: bool,
}

impl Progress {
    pub(super) fn new(label: &'static str) -> Progress {
        Progress {
            bar: ProgressBar::hidden(),
            label,
            start: Instant::now(),
            evals0: 0,
            by_evaluations: false,
        }
    }

    fn position(&self, s: &GaState) -> u64 {
        if self.by_evaluations {
            s.evaluations
        } else {
            s.generation
        }
    }

    fn message(&self, s: &GaState) -> String {
        let dt = self.start.elapsed().as_secs_f64().max(1e-9);
        format!(
            "best {:.4}, {:.0} evals/s",
            s.best_cost,
            (s.evaluations - self.evals0) as f64 / dt
        )
    }
}

impl Observer for Progress {
    fn observe_init(&mut self, s: &GaState, t: &Termination) {
        self.start = Instant::now();
        self.evals0 = s.evaluations;
        self.by_evaluations = t.max_evaluations.is_some();
        let (len, unit) = match t.max_evaluations {
            Some(m) => (m, "evals"),
            None => (t.max_generations, "gen"),
        };
        self.bar = ProgressBar::new(len);
        self.bar.set_style(
            ProgressStyle::with_template(&format!(
                "{{prefix}} [{{bar:25}}] {unit} {{pos}}/{{len}}, {{msg}}, ETA {{eta}}"
            ))
            .expect("valid template")
            .progress_chars("=> "),
        );
        self.bar.set_prefix(self.label);
        self.bar.set_position(self.position(s));
        self.bar.set_message(self.message(s));
    }

    fn observe_iter(&mut self, s: &GaState) {
        self.bar.set_position(self.position(s));
        self.bar.set_message(self.message(s));
    }

    fn observe_final(&mut self, _s: &GaState, _r: TerminationReason) {
        self.bar.finish_and_clear();
    }
}

/// Progress bar of a multi-objective run (generation, archive size, evaluations/s, ETA) on a
/// terminal; hidden otherwise.
pub(super) struct FrontProgress {
    bar: ProgressBar,
    start: Instant,
    evals0: Option<u64>,
    generations: u64,
}

impl FrontProgress {
    /// A bar labelled `label` over `generations` generations, shown when `show`.
    pub(super) fn new(label: &str, generations: u64, show: bool) -> FrontProgress {
        let bar = if show {
            ProgressBar::new(generations)
        } else {
            ProgressBar::hidden()
        };
        bar.set_style(
            ProgressStyle::with_template("{prefix} [{bar:25}] gen {pos}/{len}, {msg}, ETA {eta}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        bar.set_prefix(label.to_string());
        FrontProgress {
            bar,
            start: Instant::now(),
            evals0: None,
            generations,
        }
    }

    /// After a generation: its state and the archive's size.
    pub(super) fn update(&mut self, s: &ga::Nsga2State, archived: usize) {
        let evals0 = *self.evals0.get_or_insert(s.evaluations);
        let dt = self.start.elapsed().as_secs_f64().max(1e-9);
        self.bar.set_position(s.generation);
        let then = if s.generation >= self.generations {
            ", now checking every member"
        } else {
            ""
        };
        self.bar.set_message(format!(
            "{archived} designs on the front, {:.0} evals/s{then}",
            (s.evaluations - evals0) as f64 / dt
        ));
    }

    /// Clears the bar.
    pub(super) fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// The timing line of a finished run on standard error (`evals0` evaluations were done
/// before this call).
pub(super) fn print_timing(label: &str, res: &sfc_tuning::TuneResult, evals0: u64, threads: usize) {
    let s = &res.outcome.state;
    let secs = res.outcome.elapsed.as_secs_f64();
    crate::common::errln!(
        "{label}: {} generations (stopped: {}), {} evaluations, {:.2} s in this call, {:.0} evaluations/s on {threads} thread(s), cost {:.6}",
        s.generation,
        serde_json::to_value(res.outcome.reason)
            .ok()
            .and_then(|v| v.as_str().map(|w| w.replace('_', " ")))
            .unwrap_or_default(),
        s.evaluations,
        secs,
        (s.evaluations - evals0) as f64 / secs.max(1e-9),
        res.score.cost.total
    );
}
