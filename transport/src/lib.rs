//! The iceoryx2 transport of the bench: components exchange their samples directly.
//!
//! Each component publishes its outputs once per step as one fixed-layout sample on a
//! service of its own, `<name>/out` (a header and a `[f64]` slice exactly as long as its
//! outputs); each reader subscribes to the services of the outputs it is connected to. The
//! orchestrator owns the clock: it ticks `master/clock` to release a step and learns that
//! the step is complete from the output samples, to which it subscribes for the log.
//! `<name>/status` carries a component's hand-shake and failures; `<name>/wake` and
//! `master/wake` are the events that wake a waiting process ([`wiring`] says who wakes
//! whom). `docs/PROTOCOL.md` is the same, byte by byte, for other languages.
//!
//! * [`samples`]: the layouts; [`integrity`]: their end-to-end check (CRC, alive counter);
//! * [`wiring`]: the dataflow; [`launch`]: what a component process is told;
//! * [`master`] and [`component`]: the two ends; [`wait`]: how they wait;
//! * [`prefix`]: per-run isolation (a prefix and a private root folder) and the sweep of
//!   what killed runs left;
//! * [`probe`]: the far side of one component, for the conformance check;
//! * `shield`: iceoryx2's panics on shared memory another process altered, as errors;
//! * [`semaphore_ipc`] and [`datagram_ipc`]: the two service types, by what carries their
//!   events.

pub mod component;
pub mod datagram_ipc;
mod error;
pub mod integrity;
pub mod launch;
pub mod master;
mod ports;
pub mod prefix;
pub mod probe;
pub mod samples;
pub mod semaphore_ipc;
mod shield;
pub mod wait;
pub mod wiring;

pub use component::{serve, ServeEnd, ServeOptions};
pub use error::TransportError;
pub use launch::{Launch, ProducerInfo, LAUNCH_ENV};
pub use master::{create_master, MasterExchange, MasterWaker};
pub use ports::{OutputSample, Status, Woken};
pub use prefix::{
    files_of_run, leftover_prefixes, make_run_files_private, quiet_iceoryx_logging,
    remove_run_files, sweep_dead_runs, RunPrefix, PREFIX_START, ROOT_START, SHM_DIR,
};
pub use shield::shared_memory_corrupted;
pub use wait::{EventFlavor, Spell, WaitStrategy, SPIN_BUDGET};
