//! Bounded work: every fit (and every diagnosis, which is many fits) stops after a number
//! of model evaluations or a wall-clock time, whichever comes first, and says so.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use thiserror::Error;

use crate::model::params::Short;

/// The wall-clock budget of a fit or a diagnosis unless told otherwise (s).
pub const DEFAULT_MAX_SECONDS: f64 = 60.0;
/// The model evaluations one fit may spend: far above what a fit that converges
/// needs (hundreds for Levenberg–Marquardt, a few thousand with simplex restarts).
pub const DEFAULT_MAX_EVALUATIONS: usize = 100_000;
/// The longest budget that can be asked for (s): one day.
pub const MAX_SECONDS_LIMIT: f64 = 86_400.0;

/// How much work a fit or a diagnosis may do.
#[derive(Clone, PartialEq)]
pub struct Budget {
    /// Wall-clock time, s (a diagnosis: for the baseline and every candidate together).
    pub max_seconds: f64,
    /// Model evaluations of one fit.
    pub max_evaluations: usize,
    /// Stops the work from outside before the limits are reached (a caller's Ctrl-C).
    pub cancel: Cancel,
}

impl Default for Budget {
    fn default() -> Self {
        Self {
            max_seconds: DEFAULT_MAX_SECONDS,
            max_evaluations: DEFAULT_MAX_EVALUATIONS,
            cancel: Cancel::default(),
        }
    }
}

/// The limits only: a batch's settings digest is taken over this text, and a request
/// cancelled or not is the same request.
impl std::fmt::Debug for Budget {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Budget")
            .field("max_seconds", &self.max_seconds)
            .field("max_evaluations", &self.max_evaluations)
            .finish()
    }
}

/// A switch that ends a fit or a diagnosis from another thread (the Python package
/// flips it on Ctrl-C): clones share it, and once it is flipped every meter of the
/// budget counts as exhausted at its next model evaluation, so the work stops within
/// one simulation.
#[derive(Debug, Clone, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    /// Ask the work to stop.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// Switches are equal when they are the same switch.
impl PartialEq for Cancel {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

impl Budget {
    /// A budget of `max_seconds`, refused outside (0, [`MAX_SECONDS_LIMIT`]].
    pub fn with_seconds(max_seconds: f64) -> Result<Self, BudgetOutOfRange> {
        if !(max_seconds > 0.0 && max_seconds <= MAX_SECONDS_LIMIT) {
            return Err(BudgetOutOfRange { max_seconds });
        }
        Ok(Self {
            max_seconds,
            ..Self::default()
        })
    }
}

/// A wall-clock budget that cannot be asked for.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[error(
    "{} s is not a budget: allowed more than 0 and at most {MAX_SECONDS_LIMIT} s",
    Short(*max_seconds)
)]
pub struct BudgetOutOfRange {
    pub max_seconds: f64,
}

/// The budget ran out.
#[derive(Debug, Clone, PartialEq, Error)]
#[error(
    "budget exhausted after {evaluations} model evaluations and {seconds:.2} s (limits: \
     {max_evaluations} evaluations, {max_seconds} s; raise the time with --max-seconds): \
     no result"
)]
pub struct BudgetExhausted {
    pub evaluations: usize,
    pub seconds: f64,
    pub max_evaluations: usize,
    pub max_seconds: f64,
}

/// The running count against a budget; clones share the count. A paused meter (a
/// report's few evaluations after the optimum is found) charges nothing and is never
/// exhausted, but keeps its deadline for the fits that follow from it (the candidates
/// and steps of a diagnosis, the effects of `fit --add`, the swings of a trial).
#[derive(Debug, Clone)]
pub(crate) struct Meter {
    budget: Budget,
    started: Instant,
    deadline: Instant,
    evaluations: Arc<AtomicUsize>,
    charging: bool,
}

impl Meter {
    pub fn start(budget: Budget) -> Self {
        let started = Instant::now();
        Self {
            deadline: started + Duration::from_secs_f64(budget.max_seconds),
            budget,
            started,
            evaluations: Arc::default(),
            charging: true,
        }
    }

    /// The same deadline, a fresh count of evaluations (the next fit of a diagnosis).
    pub fn next_fit(&self) -> Self {
        Self {
            evaluations: Arc::default(),
            charging: true,
            ..self.clone()
        }
    }

    /// The same deadline and count, charging nothing until the next fit.
    pub fn paused(&self) -> Self {
        Self {
            charging: false,
            ..self.clone()
        }
    }

    /// The instant a simulation run for this fit must stop at (None: paused).
    pub fn deadline(&self) -> Option<Instant> {
        self.charging.then_some(self.deadline)
    }

    /// Count one evaluation; an error once the budget is spent.
    pub fn charge(&self) -> Result<(), BudgetExhausted> {
        if !self.charging {
            return Ok(());
        }
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        match self.exhausted() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// What was spent, if that is more than the budget.
    pub fn exhausted(&self) -> Option<BudgetExhausted> {
        if !self.charging {
            return None;
        }
        let evaluations = self.evaluations.load(Ordering::Relaxed);
        let now = Instant::now();
        let spent = evaluations > self.budget.max_evaluations || now >= self.deadline;
        (spent || self.budget.cancel.is_cancelled()).then(|| BudgetExhausted {
            evaluations,
            seconds: (now - self.started).as_secs_f64(),
            max_evaluations: self.budget.max_evaluations,
            max_seconds: self.budget.max_seconds,
        })
    }
}
