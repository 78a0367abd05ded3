//! Where a run's wall time went, phase by phase, for `summary.json`: a run that is slow to
//! start shows in which phase it waited (a busy disk under the services, a component slow
//! to connect), not just that it was slow.

use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

/// The wall time of each phase of one run [s], in the order they happen.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Phases {
    /// Reading and checking the config, its bases and every component's parameters (FMUs
    /// unpacked not included).
    pub validation_s: f64,
    /// Unpacking the config's FMUs.
    pub unpack_s: f64,
    /// Removing what killed runs left in shared memory.
    pub sweep_s: f64,
    /// Creating the run's iceoryx2 services.
    pub services_s: f64,
    /// Starting the components: their processes spawned, or, in-process, instantiated
    /// and given their parameters.
    pub spawn_s: f64,
    /// Until every component process had connected and announced itself.
    pub handshake_s: f64,
    /// Initialisation and every step.
    pub stepping_s: f64,
    /// Terminating the components and removing the run's shared memory.
    pub shutdown_s: f64,
    /// Closing the log (and writing its MDF 4 copy and the timing series).
    pub results_s: f64,
}

impl Phases {
    /// Everything but the stepping: the fixed cost of the run.
    pub fn fixed_cost_s(&self) -> f64 {
        self.validation_s
            + self.unpack_s
            + self.sweep_s
            + self.services_s
            + self.spawn_s
            + self.handshake_s
            + self.shutdown_s
            + self.results_s
    }
}

/// Runs `f`, adding its wall time to `phase`.
pub fn timed<T>(phase: &mut f64, f: impl FnOnce() -> T) -> T {
    let started = Instant::now();
    let value = f();
    *phase += seconds(started.elapsed());
    value
}

pub fn seconds(d: Duration) -> f64 {
    d.as_secs_f64()
}
