//! One run, end to end: a validated scenario ([`scenario`]) stepped by the master
//! ([`master`]) over its hosting ([`hosting`]), seen by the observers ([`observers`]),
//! its results in a folder of their own.
//!
//! * [`execution`] ties them into one run and says how it ended;
//! * [`run_dir`] is the run's folder, [`owner`] the process writing one;
//! * [`summary`] is what a run folder's `summary.json` holds.
//!
//! The kinds of component are plug-ins (`scenario::kinds`): the binary registers them.

/// The run's control handle (`execution::RunOptions::control`), from the master.
pub use master::control;

pub mod execution;
pub mod owner;
pub mod run_dir;
pub mod summary;
pub mod variant_process;
