//! Verdicts: the criteria a scenario declares on its signals (`[verdicts.<name>]`), and
//! whether a run meets them.
//!
//! * a verdict resolved against the scenario is `scenario::verdict::spec`, and the
//!   checks it makes are `scenario::verdict::checks`, one type each behind a trait: its
//!   keys, how its table is read, what it computes from its samples and what it says;
//! * [`evaluate`] is the observer that evaluates them as the run goes, in bounded memory,
//!   from what the master observes (not from the log: a verdict's signal need not be
//!   logged); given a [`live::Board`], it puts there each verdict's result as soon as
//!   it can no longer change (a live view reads it);
//! * [`outcome`] is what they give: pass, fail, not evaluated (the run stopped before the
//!   data a verdict needs) or measured (no bounds), with the value and a message, as
//!   `summary.json` holds them.

pub mod evaluate;
pub mod live;
pub mod outcome;

pub use evaluate::{RunEnd, VerdictObserver};
pub use live::{Board, EarlyFailure, Known};
pub use outcome::{any_failed, Expect, Outcome, Status};
pub use scenario::verdict::VerdictSpec;
