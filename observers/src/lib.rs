//! Observers read what the master produces and never change it: the signal log (CSV,
//! and its MDF 4 copy) and the verdicts a scenario declares, judged as the run goes.

pub mod csv_log;
pub mod mdf4;
pub mod verdicts;
