//! Analyses built on the same components the runs use.

pub mod equilibria;
pub mod phase_plane;
pub mod steady_state;
