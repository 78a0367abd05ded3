//! The fault suite of a HIL rig, with real processes, real iceoryx2 services and real
//! files: what happens when a component dies, hangs or lies, when the orchestrator is
//! killed or interrupted, when the disk fills, when another local process meddles, and
//! under load, and what `clean` may remove of it all. Each case checks the guarantee the
//! documents state for it (docs/FAULTS.md).
//!
//! The cases that need a private mount namespace (a full disk, a hostile `/dev/shm`) run
//! the orchestrator under `unshare -r -m`, so that they never touch the machine's own
//! mounts.

#[path = "../common/mod.rs"]
mod common;

mod support;

mod bad_input;
mod clean;
mod hangs;
mod integrity;
mod kills;
mod memory;
mod non_finite;
mod results;
mod shared_memory;
mod signals;
mod stress;
