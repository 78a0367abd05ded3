//! Studies over scenarios, built on the same components the runs use: sweeps of variants,
//! test campaigns (scenarios judged by their verdicts, in shards), phase planes with their
//! equilibria, and the steady-state analysis of a single track.

pub mod campaign;
pub mod equilibria;
pub mod parallel;
pub mod phase_plane;
pub mod shard;
pub mod steady_state;
pub mod sweep;
