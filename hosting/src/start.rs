//! Which hosting a run gets, and its start: the one place that knows the hostings.
//!
//! Every component inside the orchestrator: [`InProcess`]. Otherwise [`Processes`], whose
//! master steps the components hosted in-process itself, and those on other hosts over
//! the network (see [`crate::remote`]).

use std::path::Path;
use std::sync::{Arc, OnceLock};

use transport::{RunPrefix, TransportError};

use super::calls::Calls;
use super::in_process::InProcess;
use super::phases::{timed, Phases};
use super::processes::{Launch, Processes};
use super::{signals, spawn, Backend, Fault, FaultKind};
use scenario::Scenario;

/// What a hosting is given besides the scenario.
pub struct StartWith<'a> {
    pub run_dir: &'a Path,
    /// CPUs every process of the run is pinned to (empty: the OS decides), and why.
    pub cpus: &'a [usize],
    pub cpus_chosen_by: &'static str,
    /// How the component processes of a paced run are scheduled.
    pub realtime: spawn::Realtime,
    /// The run has a control handle (it may pause, and get overrides at any step).
    pub controlled: bool,
    /// Where each call of a component inside the orchestrator is noted, for the watchdog
    /// of calls.
    pub calls: Arc<Calls>,
    /// Set to the run's iceoryx2 prefix once it has one: the watchdog of calls, which
    /// ends the process when a call never returns, removes the run's files with it.
    pub prefix: &'a OnceLock<RunPrefix>,
}

/// Starts the components of `scenario` where it hosts them; `phases` gets the time each
/// part of the start took.
pub fn start_components(
    scenario: &Scenario,
    with: &StartWith,
    phases: &mut Phases,
) -> Result<Box<dyn Backend>, Vec<Fault>> {
    if scenario.all_in_process() {
        return timed(&mut phases.spawn_s, || {
            InProcess::new(scenario, with.calls.clone()).map_err(|f| vec![f])
        })
        .map(|b| Box::new(b) as Box<dyn Backend>);
    }
    timed(&mut phases.sweep_s, || {
        transport::sweep_dead_runs(process_exists, &signals::interrupted);
        for kind in scenario::kinds::providers() {
            kind.sweep_dead_runs(&process_exists);
        }
    });
    let orchestrator = |e: TransportError| {
        vec![Fault {
            component: "orchestrator".into(),
            kind: FaultKind::Transport,
            detail: e.to_string(),
        }]
    };
    let executable = std::env::current_exe()
        .map_err(|e| TransportError::Setup {
            detail: format!("cannot find the orchestrator executable: {e}"),
        })
        .map_err(orchestrator)?;
    let prefix = RunPrefix::create(std::process::id()).map_err(orchestrator)?;
    let _ = with.prefix.set(prefix.clone());
    let launch = Launch {
        run_dir: with.run_dir,
        prefix: &prefix,
        executable: &executable,
        cpus: with.cpus,
        cpus_chosen_by: with.cpus_chosen_by,
        realtime: with.realtime,
        controlled: with.controlled,
        calls: with.calls.clone(),
    };
    match Processes::launch(scenario, &launch, phases) {
        Ok(backend) => Ok(Box::new(backend)),
        Err(faults) => {
            // Every process it started is reaped: nothing of the run uses its files.
            timed(&mut phases.shutdown_s, || {
                transport::remove_run_files(&prefix)
            });
            Err(faults)
        }
    }
}

fn process_exists(pid: u32) -> bool {
    Path::new(&format!("/proc/{pid}")).exists()
}
