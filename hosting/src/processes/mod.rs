//! Every component in a process of its own; the components exchange their samples directly
//! over iceoryx2 and the master ticks the clock and reads every output.
//!
//! The orchestrator re-executes its own binary as each component process (`orchestrator
//! component …`, shown as `plant`, `controller` or `source`), so the components always run
//! the very code that was validated, and `cargo run --bin orchestrator` is all a user
//! needs to build. Each child:
//! * is told everything in its launch file (`components/<name>.launch.toml`);
//! * is in a process group of its own, so a Ctrl-C at the terminal reaches only the
//!   orchestrator, which then stops the run in order;
//! * is killed by the kernel when the orchestrator dies (`PR_SET_PDEATHSIG`), and also
//!   gives up by itself when its master is silent for too long;
//! * writes its stderr to `components/<name>.stderr.log` in the run folder, whose tail
//!   is quoted when it dies.
//!
//! A component with `hosting = "in-process"` has no process: the master steps it itself in
//! its place of the step's sequence and publishes its outputs on its service, so that the
//! processes read it as any other (two hand-offs fewer per step for each; see
//! [`transport::wiring`]).
//!
//! Every wait is bounded: the watchdog wakes the master within a tick of a process ending,
//! a signal, or a step running late; a step is given up at the step timeout, whatever the
//! late component was doing, and the error says what that was (busy, waiting, stopped, or
//! not given a CPU by a loaded machine) and how loaded the machine was.

mod collect;
mod in_master;
mod launch;
mod os;
mod wiring;

use std::path::{Path, PathBuf};
use std::process::{Child, ExitStatus};
use std::sync::Arc;
use std::time::{Duration, Instant};

use transport::samples::{Op, Stage, StatusKind};
use transport::wiring::Wiring;
use transport::{MasterExchange, RunPrefix, Spell, WaitStrategy};

use super::calls::Calls;
use super::late::ProcessState;
use super::local::Local;
use super::spawn;
use super::watchdog::Watchdog;
use super::{Backend, EndRequest, Fault, FaultKind, Placement, StepRequest};
use crate::latency::LatencyRecorder;

pub use os::{cpu_set, describe_exit, pin_current_thread, raise};
pub use wiring::wiring_of;

/// How long components get to terminate cleanly before they are killed.
const TERMINATE_GRACE: Duration = Duration::from_secs(2);

struct ComponentProcess {
    /// Its index among the scenario's components.
    index: usize,
    name: String,
    kind_label: String,
    child: Child,
    exit: Option<ExitStatus>,
    stderr_path: PathBuf,
    fingerprint: u64,
    /// It stopped answering: shutdown kills it at once instead of asking.
    hung: bool,
    terminated: bool,
}

pub struct Processes {
    exchange: Box<dyn MasterExchange>,
    processes: Vec<ComponentProcess>,
    /// Per component, its place in `processes`, if it has a process.
    process_of: Vec<Option<usize>>,
    /// The components the master steps itself.
    locals: Vec<Local>,
    /// Per component, its place in `locals`, if the master steps it.
    local_of: Vec<Option<usize>>,
    /// The components on other hosts, which the master steps over the network.
    remotes: Option<crate::remote::Remotes>,
    /// Per component, its place in `remotes`, if it is on another host.
    remote_of: Vec<Option<usize>>,
    /// Where the calls of `locals` are noted for the watchdog of calls.
    calls: Arc<Calls>,
    /// The requests to end the simulation of the step going on.
    ended: Vec<EndRequest>,
    wiring: Wiring,
    /// The components of a step in the order they step: `[0]` a step without the
    /// continuous ones, `[1]` a step with them (made once, at launch).
    step_order: [Vec<usize>; 2],
    strategy: WaitStrategy,
    step_timeout: Duration,
    placement: Placement,
    compute: Vec<LatencyRecorder>,
    watchdog: Watchdog,
    /// Per component, a buffer as long as its outputs.
    scratch: Vec<Vec<f64>>,
    /// Per component, the names of its outputs (for messages).
    output_names: Vec<Vec<String>>,
    /// The live file of overrides, in a run that can have them.
    live: Option<crate::overrides::LiveWriter>,
    // Declared last: dropped after the exchange and the watchdog, when nothing of the run
    // uses its files any more.
    _run_files: RunFiles,
}

/// Removes the files of a run in the shared-memory folder when dropped.
struct RunFiles(RunPrefix);

impl Drop for RunFiles {
    fn drop(&mut self) {
        transport::remove_run_files(&self.0);
    }
}

/// Everything the launch needs besides the scenario.
pub struct Launch<'a> {
    pub run_dir: &'a Path,
    pub prefix: &'a RunPrefix,
    pub executable: &'a Path,
    /// CPUs every process of the run is pinned to (empty: the OS decides), and why.
    pub cpus: &'a [usize],
    pub cpus_chosen_by: &'static str,
    /// How the component processes of a paced run are scheduled.
    pub realtime: spawn::Realtime,
    /// The run is controlled (it may pause): its components wait for ticks without an
    /// idle timeout, and it may get overrides at any step.
    pub controlled: bool,
    /// Where the calls of components hosted in the orchestrator are noted.
    pub calls: Arc<Calls>,
}

/// The orders of a step (see [`Processes::step_order`]): the sequence without the
/// continuous components, and the whole sequence.
fn step_orders(wiring: &Wiring) -> [Vec<usize>; 2] {
    let without_continuous = wiring
        .sequence
        .iter()
        .copied()
        .filter(|&c| wiring.components[c].timing != transport::wiring::Timing::Continuous)
        .collect();
    [without_continuous, wiring.sequence.clone()]
}

impl Processes {
    fn fault(&self, c: usize, kind: FaultKind, detail: String) -> Fault {
        Fault {
            component: self.wiring.components[c].name.clone(),
            kind,
            detail,
        }
    }

    /// The process of component `c`, which has one.
    fn process(&self, c: usize) -> &ComponentProcess {
        &self.processes[self.process_of[c].expect("a component with a process")]
    }

    fn process_mut(&mut self, c: usize) -> &mut ComponentProcess {
        &mut self.processes[self.process_of[c].expect("a component with a process")]
    }

    fn master_fault(&self, detail: String) -> Fault {
        Fault {
            component: "orchestrator".into(),
            kind: FaultKind::Transport,
            detail,
        }
    }

    fn is_continuous(&self, c: usize) -> bool {
        self.wiring.components[c].timing == transport::wiring::Timing::Continuous
    }

    /// Kills every component not yet reaped, then reaps them: all killed first, each
    /// freed from the run's scheduling and CPUs (see [`os::release`]), so that no killed
    /// one waits for a CPU behind another or behind a real-time task of another program.
    /// Then the master is freed before it reaps: a wait for a process to end is none of
    /// the run's timeouts, and at `SCHED_FIFO` it could hold the CPU that process needs
    /// to end. (In that order: a master at normal priority could be kept by a component
    /// still at `SCHED_FIFO` from ever putting it back.)
    fn kill_and_reap(&mut self) {
        for process in &mut self.processes {
            if process.exit.is_none() {
                os::release(process.child.id());
                let _ = process.child.kill();
            }
        }
        os::release(0);
        for process in &mut self.processes {
            if process.exit.is_none() {
                process.exit = process.child.wait().ok();
            }
        }
    }

    /// The run is over: every component freed from the run's scheduling and CPUs, so that
    /// a stuck one, or a real-time task of another program on their CPU, cannot keep
    /// them from terminating.
    fn release_components(&self) {
        for process in &self.processes {
            os::release(process.child.id());
        }
    }
}

impl Backend for Processes {
    fn initialize(
        &mut self,
        t0: f64,
        step_size: f64,
        outputs: &mut [Vec<f64>],
    ) -> Result<(), Vec<Fault>> {
        self.exchange
            .release(Op::Initialize, 0, t0, step_size, true)
            .map_err(|e| vec![self.master_fault(e.to_string())])?;
        // Those on other hosts start at once, the master's own ones meanwhile: none reads
        // another's initial outputs.
        let mut faults = Vec::new();
        let mut remote_started = Vec::new();
        if let Some(remotes) = &mut self.remotes {
            for r in 0..remotes.len() {
                match remotes.send(r, Op::Initialize, 0, t0, step_size, true) {
                    Ok(()) => remote_started.push(r),
                    Err(fault) => faults.push(fault),
                }
            }
        }
        for l in 0..self.locals.len() {
            let c = self.locals[l].index;
            let initialized = self.locals[l].initialize(t0, &mut outputs[c], &self.calls);
            if let Err(fault) =
                initialized.and_then(|()| self.publish(c, Stage::Init, 0, t0, 0, outputs))
            {
                faults.push(fault);
            }
        }
        let expected: Vec<_> = self
            .processes
            .iter()
            .map(|p| (p.index, Stage::Init, 0, false))
            .collect();
        let mut unused: Vec<Vec<f64>> = Vec::new();
        let collected = self.collect(&expected, outputs, &mut unused, "Initialize", false);
        faults.extend(collected.err().into_iter().flatten());
        for r in remote_started {
            if let Err(fault) = self.initialize_remote(r, t0, outputs) {
                faults.push(fault);
            }
        }
        self.in_order(faults)
    }

    fn step(
        &mut self,
        request: &StepRequest,
        outputs: &mut [Vec<f64>],
        next: &mut [Vec<f64>],
    ) -> Result<Vec<EndRequest>, Vec<Fault>> {
        let k = request.step;
        self.ended.clear();
        self.exchange
            .release(
                Op::Step,
                k,
                request.time,
                request.step_size,
                request.continuous,
            )
            .map_err(|e| vec![self.master_fault(e.to_string())])?;
        let order = usize::from(request.continuous);
        // The processes of the step up to the next component the master steps: the last
        // of them wakes the master.
        let mut expected = Vec::new();
        for i in 0..self.step_order[order].len() {
            let c = self.step_order[order][i];
            if !self.wiring.in_master[c] {
                let (instant, into_next) = if self.is_continuous(c) {
                    (k + 1, true)
                } else {
                    (k, false)
                };
                expected.push((c, Stage::Step, instant, into_next));
                continue;
            }
            if !expected.is_empty() {
                self.collect(&expected, outputs, next, "Step", true)?;
                expected.clear();
            }
            match (self.local_of[c], self.remote_of[c]) {
                (Some(l), _) => self.step_local(l, request, outputs, next)?,
                (None, Some(r)) => self.step_remote(r, request, outputs, next)?,
                (None, None) => unreachable!("a component the master steps is local or remote"),
            }
            // The next of the sequence, if it has a process, has its turn now.
            if let Some(&n) = self.step_order[order].get(i + 1) {
                if !self.wiring.in_master[n] && self.strategy.notifies() {
                    self.exchange
                        .wake(n)
                        .map_err(|e| vec![self.master_fault(e.to_string())])?;
                }
            }
        }
        if !expected.is_empty() {
            self.collect(&expected, outputs, next, "Step", true)?;
        }
        Ok(std::mem::take(&mut self.ended))
    }

    fn shutdown(&mut self) -> Vec<Fault> {
        let mut faults: Vec<Fault> = self
            .locals
            .iter_mut()
            .filter_map(|local| local.terminate(&self.calls).err())
            .collect();
        if let Some(remotes) = &mut self.remotes {
            faults.extend(remotes.terminate());
        }
        // Every component, then the master, freed before anything is waited for or
        // reaped: the run's real time is over.
        self.release_components();
        os::release(0);
        // Components known to be hung are killed, not asked; so are stopped ones (a
        // stopped process cannot answer until someone continues it).
        for p in &mut self.processes {
            let stopped = ProcessState::of(p.child.id()) == ProcessState::Stopped;
            if (p.hung || stopped) && p.exit.is_none() {
                let _ = p.child.kill();
                p.exit = p.child.wait().ok();
            }
        }
        if let Err(e) = self.exchange.release(Op::Terminate, 0, 0.0, 0.0, false) {
            faults.push(self.master_fault(e.to_string()));
        }
        let deadline = Instant::now() + TERMINATE_GRACE;
        let mut spell = Spell::new(self.strategy);
        self.watchdog.waiting();
        loop {
            for p in 0..self.processes.len() {
                let c = self.processes[p].index;
                while let Ok(Some(status)) = self.exchange.take_status(c) {
                    match status.kind {
                        StatusKind::Terminated => {
                            self.processes[p].terminated = true;
                            if !status.message.is_empty() {
                                faults.push(self.fault(
                                    c,
                                    FaultKind::Failed,
                                    format!("terminate: {}", status.message),
                                ));
                            }
                        }
                        StatusKind::Failed | StatusKind::Ready | StatusKind::EndRequested => {}
                    }
                }
                let process = &mut self.processes[p];
                if process.exit.is_none() {
                    if let Ok(Some(status)) = process.child.try_wait() {
                        process.exit = Some(status);
                    }
                }
            }
            let all_ended = self.processes.iter().all(|p| p.exit.is_some());
            if all_ended || Instant::now() >= deadline {
                break;
            }
            if self
                .processes
                .iter()
                .all(|p| p.terminated || p.exit.is_some())
            {
                // Every one said it terminated: its exit is a moment away.
                std::thread::sleep(Duration::from_millis(1));
                continue;
            }
            if self.exchange.wait(&mut spell).is_err() {
                break;
            }
        }
        self.watchdog.done();
        self.kill_and_reap();
        self.exchange.clean_up_dead_nodes();
        faults
    }

    fn pids(&self) -> Vec<Option<u32>> {
        self.process_of
            .iter()
            .map(|p| p.map(|p| self.processes[p].child.id()))
            .collect()
    }

    fn compute_times(&self) -> &[LatencyRecorder] {
        &self.compute
    }

    fn set_override(&mut self, o: &scenario::overrides::Override) -> Result<(), Fault> {
        let c = o.target.component;
        if let Some(l) = self.local_of[c] {
            return self.locals[l].set_override(o.target.port, o.value);
        }
        if let (Some(r), Some(remotes)) = (self.remote_of[c], &mut self.remotes) {
            return remotes.set_override(r, o.target.port, o.value);
        }
        match &mut self.live {
            Some(live) => live.write(o).map_err(|e| self.master_fault(e.to_string())),
            None => Err(self.master_fault(
                "this run was started without overrides: it has no live file".into(),
            )),
        }
    }

    fn placement(&self) -> Placement {
        self.placement.clone()
    }

    fn network(&self) -> Vec<crate::remote::NetworkFigures> {
        self.remotes
            .as_ref()
            .map(|r| r.network())
            .unwrap_or_default()
    }
}

impl Drop for Processes {
    fn drop(&mut self) {
        self.kill_and_reap();
        self.exchange.clean_up_dead_nodes();
    }
}
