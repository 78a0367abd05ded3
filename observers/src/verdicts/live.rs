//! What is known of the verdicts while the run goes, for a live view: a board of one slot
//! per verdict, each written once by the master's thread (when the verdict's result can
//! no longer change) and read by any other thread without a lock.
//!
//! A verdict is known before the run's end when
//! * every sample it needs has been seen: its check's events have all happened (`at_event`,
//!   `sequence`), or the run is past the last time it needs (the end of its window
//!   `until`, the time of an `at` or a `ratio_to_peak`): then its result, pass or fail;
//! * or it has failed in a way no later sample can undo ([`EarlyFailure`]): a statistic that
//!   only grows is above its `max`, one that only shrinks is below its `min`, or the
//!   signal left a `within` band.
//!
//! Every other verdict is judged at the run's end only (`final`, `settling_time`,
//! `overshoot`, a `min` check against its `max`, …).

use std::sync::{Arc, OnceLock};

use super::outcome::Outcome;
use scenario::verdict::VerdictSpec;

/// How a verdict can fail before its window ends, by its check.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EarlyFailure {
    /// The statistic only grows as samples come (`max`, `abs_max`, `count`, `rate`):
    /// above its `max`, it stays above.
    AboveMax,
    /// The statistic only shrinks (`min`, `time_gap`, `time_to_collision`): below its
    /// `min`, it stays below.
    BelowMin,
    /// `within`: a sample outside the band fails it for good.
    LeavesBand,
}

impl EarlyFailure {
    /// The way `spec` can fail early, if it can (its check and the bound it has).
    pub fn of(spec: &VerdictSpec) -> Option<EarlyFailure> {
        match spec.check.name() {
            "max" | "abs_max" | "count" | "rate" if spec.max.is_some() => {
                Some(EarlyFailure::AboveMax)
            }
            "min" | "time_gap" | "time_to_collision" if spec.min.is_some() => {
                Some(EarlyFailure::BelowMin)
            }
            "within" => Some(EarlyFailure::LeavesBand),
            _ => None,
        }
    }
}

/// A verdict's result, known at a step before the run's end.
#[derive(Debug, Clone)]
pub struct Known {
    pub outcome: Outcome,
    /// The step at which the observer knew it, and its time [s].
    pub step: u64,
    pub time: f64,
}

/// One slot per verdict, in the order of the scenario's verdicts.
#[derive(Debug)]
pub struct Board {
    slots: Vec<OnceLock<Known>>,
}

impl Board {
    pub fn new(specs: &[VerdictSpec]) -> Arc<Board> {
        Arc::new(Board {
            slots: specs.iter().map(|_| OnceLock::new()).collect(),
        })
    }

    pub fn len(&self) -> usize {
        self.slots.len()
    }

    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// Verdict `index`'s result, once known (never blocks).
    pub fn known(&self, index: usize) -> Option<&Known> {
        self.slots.get(index).and_then(OnceLock::get)
    }

    /// Written by the observer only (one writer: `set` never waits for another).
    pub(super) fn settle(&self, index: usize, known: Known) {
        if let Some(slot) = self.slots.get(index) {
            let _ = slot.set(known);
        }
    }
}
