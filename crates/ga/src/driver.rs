//! The run loop as an ask/tell object: a [`Driver`] owns a [`Strategy`], the [`Termination`]
//! and the state, and hands out the genomes that need a cost until the run stops; whoever
//! holds it computes the costs (rayon in [`crate::Executor`], a Python process, Ray tasks, a
//! cluster scheduler) and tells them back.
//!
//! [`crate::Executor::run`] is this loop with parallel evaluation, observers and checkpoints
//! around it, so a run driven from outside with the same costs is the same run: the same
//! generations, the same state, byte for byte.

use std::time::{Duration, Instant};

use crate::step::GaState;
use crate::strategy::Strategy;
use crate::{GaError, GaOutcome, Termination, TerminationReason};

/// What the last [`Driver::tell`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Told {
    /// The initial population was scored: the state of generation 0 exists.
    Initial,
    /// One generation was advanced; `improved` when it strictly lowered the best cost.
    Generation {
        /// The best cost went down in this generation.
        improved: bool,
    },
}

/// An ask/tell run: [`Driver::ask`] gives the genomes to score (the initial population first,
/// then one generation at a time) or `None` once the termination says stop;
/// [`Driver::tell`] takes their costs, index-aligned.
pub struct Driver<S: Strategy> {
    step: S,
    termination: Termination,
    state: Option<GaState>,
    /// A batch was handed out and not yet answered.
    pending: bool,
    reason: Option<TerminationReason>,
    start: Instant,
}

impl<S: Strategy> Driver<S> {
    /// A new run of `step` under `termination`, or the continuation of `resume` (checked
    /// against the step: population, bounds, counters). The budget is checked against the
    /// step's largest batch, and `max_evaluations` against its initial population.
    pub fn new(
        mut step: S,
        termination: Termination,
        resume: Option<GaState>,
    ) -> Result<Driver<S>, GaError> {
        termination.check(step.max_batch_len())?;
        step.set_budget(termination.max_evaluations)?;
        let first = step.initial_len() as u64;
        if resume.is_none() && termination.max_evaluations.is_some_and(|m| m < first) {
            return Err(GaError::InvalidSettings {
                field: "max_evaluations".into(),
                message: format!(
                    "must be at least the initial population ({first}), which is always evaluated"
                ),
            });
        }
        if let Some(s) = &resume {
            step.check_state(s)
                .map_err(|(field, rule)| GaError::StateMismatch(format!("{field}: {rule}")))?;
        }
        Ok(Driver {
            step,
            termination,
            state: resume,
            pending: false,
            reason: None,
            start: Instant::now(),
        })
    }

    /// Puts known designs into the initial population (before the first ask of a new run).
    pub fn set_seeds(&mut self, seeds: Vec<Vec<f64>>) -> Result<(), GaError> {
        self.step.set_seeds(seeds)
    }

    /// The genomes that need a cost next, or `None` when the run has stopped (then
    /// [`Driver::reason`] says why). Asking again before telling hands out the same batch.
    pub fn ask(&mut self) -> Result<Option<&[Vec<f64>]>, GaError> {
        if self.reason.is_some() {
            return Ok(None);
        }
        let Some(state) = &self.state else {
            self.pending = true;
            return Ok(Some(self.step.ask_initial()));
        };
        if let Some(r) = self.should_stop(state) {
            self.reason = Some(r);
            self.pending = false;
            return Ok(None);
        }
        self.pending = true;
        Ok(Some(self.step.ask(state)?))
    }

    /// Takes the costs of the batch the last [`Driver::ask`] handed out (index-aligned;
    /// non-finite costs count as [`f64::MAX`]).
    pub fn tell(&mut self, costs: &[f64]) -> Result<Told, GaError> {
        if !self.pending {
            return Err(GaError::AskTell(
                "tell without a pending ask (ask first, then tell its costs once)".into(),
            ));
        }
        let told = match &mut self.state {
            None => {
                self.state = Some(self.step.tell_initial(costs)?);
                Told::Initial
            }
            Some(state) => {
                self.step.tell(state, costs)?;
                Told::Generation {
                    improved: state.stall == 0,
                }
            }
        };
        self.pending = false;
        Ok(told)
    }

    /// The state (`None` before the initial population has been told).
    pub fn state(&self) -> Option<&GaState> {
        self.state.as_ref()
    }

    /// Why the run stopped, once [`Driver::ask`] has returned `None`.
    pub fn reason(&self) -> Option<TerminationReason> {
        self.reason
    }

    /// The termination.
    pub fn termination(&self) -> &Termination {
        &self.termination
    }

    /// The strategy.
    pub fn step(&self) -> &S {
        &self.step
    }

    /// Time since the driver was made (what `wall_clock_s` counts).
    pub fn elapsed(&self) -> Duration {
        self.start.elapsed()
    }

    /// The outcome of a stopped run; an error while the run goes on.
    pub fn outcome(&self) -> Result<GaOutcome, GaError> {
        match (&self.state, self.reason) {
            (Some(state), Some(reason)) => Ok(GaOutcome {
                state: state.clone(),
                reason,
                elapsed: self.start.elapsed(),
            }),
            _ => Err(GaError::AskTell(
                "the run has not stopped: ask until it hands out no more genomes".into(),
            )),
        }
    }

    /// The termination test, before each generation, in the order target, generations,
    /// evaluations, stall, wall clock, and last a strategy with nothing left to try.
    fn should_stop(&self, s: &GaState) -> Option<TerminationReason> {
        let t = &self.termination;
        if t.target_cost.is_some_and(|c| s.best_cost <= c) {
            Some(TerminationReason::TargetReached)
        } else if s.generation >= t.max_generations {
            Some(TerminationReason::MaxGenerations)
        } else if t
            .max_evaluations
            .is_some_and(|m| s.evaluations.saturating_add(self.step.batch_len(s) as u64) > m)
        {
            Some(TerminationReason::MaxEvaluations)
        } else if t.stall_generations.is_some_and(|k| s.stall >= k) {
            Some(TerminationReason::Stalled)
        } else if t
            .wall_clock_s
            .is_some_and(|w| self.start.elapsed().as_secs_f64() >= w)
        {
            Some(TerminationReason::WallClock)
        } else if self.step.finished(s) {
            Some(TerminationReason::Converged)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Bounds, Executor, GaSettings, GaStep};

    fn sphere(g: &[f64]) -> f64 {
        g.iter().map(|x| (x - 0.3) * (x - 0.3)).sum()
    }

    fn step() -> GaStep {
        let b = Bounds::new(vec![-1.0; 4], vec![1.0; 4]).unwrap();
        GaStep::new(
            b,
            GaSettings {
                population: 12,
                ..GaSettings::default()
            },
        )
        .unwrap()
    }

    #[test]
    fn a_driven_run_is_the_executors_run() {
        let t = Termination::generations(15);
        let ex = Executor::from_step(&sphere, step(), t.clone())
            .run(None)
            .unwrap();
        let mut d = Driver::new(step(), t, None).unwrap();
        let mut told = 0;
        while let Some(g) = d.ask().unwrap() {
            let costs: Vec<f64> = g.iter().map(|x| sphere(x)).collect();
            d.tell(&costs).unwrap();
            told += 1;
        }
        assert_eq!(told, 16, "the initial population and 15 generations");
        let out = d.outcome().unwrap();
        assert_eq!(out.reason, TerminationReason::MaxGenerations);
        assert_eq!(out.state, ex.state);
        // Stopped: no more asks, and a tell is refused.
        assert!(d.ask().unwrap().is_none());
        assert!(matches!(d.tell(&[0.0]), Err(GaError::AskTell(_))));
    }

    #[test]
    fn tell_before_ask_and_outcome_before_the_end_are_refused() {
        let mut d = Driver::new(step(), Termination::generations(3), None).unwrap();
        assert!(matches!(d.tell(&[0.0; 12]), Err(GaError::AskTell(_))));
        assert!(d.outcome().is_err());
        let n = d.ask().unwrap().unwrap().len();
        assert_eq!(n, 12);
        // A tell of the wrong length is the step's error, and the batch stays pending.
        assert!(d.tell(&[0.0; 3]).is_err());
        assert_eq!(d.tell(&[1.0; 12]).unwrap(), Told::Initial);
    }
}
