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

use std::fs::File;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, ExitStatus};
use std::sync::Arc;
use std::time::{Duration, Instant};

use nix::sys::signal::Signal;
use nix::unistd::Pid;
use transport::samples::{Op, Stage, StatusKind};
use transport::wiring::{ComponentWiring, InputWire, Wiring};
use transport::{
    Launch as LaunchFile, MasterExchange, ProducerInfo, RunPrefix, Spell, WaitStrategy,
};

use super::calls::Calls;
use super::late::{seconds, timeout_detail, ProcessLoad, ProcessState};
use super::local::Local;
use super::spawn;
use super::watchdog::{Watchdog, TICK};
use super::{Backend, EndRequest, Fault, FaultKind, Placement, StepRequest};
use crate::latency::LatencyRecorder;
use crate::phases::{timed, Phases};
use scenario::{params_file, run_folder};
use scenario::{Hosting, InputSource, Scenario};

/// How long components get to terminate cleanly before they are killed.
const TERMINATE_GRACE: Duration = Duration::from_secs(2);
/// After a first failure in a step, how long the master still collects the others'.
const FAILURE_GRACE: Duration = Duration::from_millis(20);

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
    /// Where the calls of `locals` are noted for the watchdog of calls.
    calls: Arc<Calls>,
    /// The requests to end the simulation of the step going on.
    ended: Vec<EndRequest>,
    wiring: Wiring,
    strategy: WaitStrategy,
    step_timeout: Duration,
    placement: Placement,
    compute: Vec<LatencyRecorder>,
    watchdog: Watchdog,
    /// The components were started under `SCHED_FIFO`.
    real_time: bool,
    /// Per component, a buffer as long as its outputs.
    scratch: Vec<Vec<f64>>,
    /// Per component, the names of its outputs (for messages).
    output_names: Vec<Vec<String>>,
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
    /// Where the calls of components hosted in the orchestrator are noted.
    pub calls: Arc<Calls>,
}

/// The dataflow of a scenario, as the transport wires it.
pub fn wiring_of(scenario: &Scenario) -> Wiring {
    let components = scenario
        .components
        .iter()
        .map(|c| ComponentWiring {
            name: c.name.clone(),
            timing: c.description.timing.into(),
            outputs: c.description.outputs().count(),
            inputs: c
                .inputs
                .iter()
                .map(|source| match *source {
                    InputSource::Connected { component, output } => InputWire::Connected {
                        from: scenario.components[component].name.clone(),
                        output,
                    },
                    InputSource::Fixed(value) => InputWire::Fixed { value },
                })
                .collect(),
            input_starts: c.input_starts.clone(),
            readers: Vec::new(),
            wakes: String::new(),
            wakes_at_last_instant: String::new(),
            after: String::new(),
        })
        .collect();
    let plan = &scenario.plan;
    let sequence: Vec<usize> = plan
        .discrete_levels
        .iter()
        .flatten()
        .chain(&plan.continuous)
        .copied()
        .collect();
    let in_master: Vec<bool> = (0..scenario.components.len())
        .map(|c| scenario.hosting_of(c) == Hosting::InProcess)
        .collect();
    Wiring::with_master_hosting(components, &sequence, &in_master)
}

impl Processes {
    /// Creates the run's services, spawns one process per component, and waits until
    /// every one has connected and announced itself.
    /// `phases` gets the time it took to create the services, spawn the processes and
    /// hear from each (also when the handshake fails).
    pub fn launch(
        scenario: &Scenario,
        launch: &Launch,
        phases: &mut Phases,
    ) -> Result<Self, Vec<Fault>> {
        let master_fault = |detail: String| {
            vec![Fault {
                component: "orchestrator".into(),
                kind: FaultKind::Transport,
                detail,
            }]
        };
        let wiring = wiring_of(scenario);
        let (flavor, events_chosen_by) = event_flavor(scenario);
        let strategy = scenario.run.wait;
        let exchange = timed(&mut phases.services_s, || {
            transport::create_master(launch.prefix, &wiring, flavor, strategy)
        })
        .map_err(|e| master_fault(e.to_string()))?;
        let spawn_started = Instant::now();
        let cpus = cpu_set(launch.cpus)
            .map_err(|e| master_fault(format!("cannot pin to CPUs {:?}: {e}", launch.cpus)))?;
        // A component waits for its next tick at most: the others' start-up, the step
        // timeout (twice: its producers' and its own), and, when paced slower than real
        // time, the step's wall time.
        let paced_step = scenario.run.pacing.map_or(Duration::ZERO, |p| {
            Duration::from_secs_f64((scenario.run.step_size / p.factor).min(86_400.0))
        });
        let idle_timeout = scenario.run.startup_timeout
            + scenario.run.step_timeout * 2
            + paced_step
            + Duration::from_secs(5);
        let dir = launch.run_dir.join(run_folder::COMPONENTS_FOLDER);
        // The components the master steps: set up first, before any process waits.
        let mut locals = Vec::new();
        let mut local_of = vec![None; scenario.components.len()];
        for (index, spec) in scenario.components.iter().enumerate() {
            if !wiring.in_master[index] {
                continue;
            }
            write_parameters(spec, &dir).map_err(|f| vec![f])?;
            local_of[index] = Some(locals.len());
            locals.push(Local::set_up(scenario, index, &launch.calls).map_err(|f| vec![f])?);
        }
        let mut processes = Vec::new();
        let mut process_of = vec![None; scenario.components.len()];
        for (index, spec) in scenario.components.iter().enumerate() {
            if wiring.in_master[index] {
                continue;
            }
            let told = Told {
                dir: &dir,
                index,
                flavor,
                strategy,
                idle_timeout,
                cpus,
            };
            match start_one(spec, &wiring, launch, &told) {
                Ok(process) => {
                    process_of[index] = Some(processes.len());
                    processes.push(process);
                }
                Err(fault) => {
                    // Those started already would wait for their first tick in vain.
                    kill_all(&mut processes);
                    return Err(vec![fault]);
                }
            }
        }
        let pids = processes.iter().map(|p| p.child.id()).collect();
        let watchdog = match Watchdog::start(launch.prefix, flavor, pids) {
            Ok(w) => w,
            Err(e) => {
                kill_all(&mut processes);
                return Err(master_fault(e.to_string()));
            }
        };
        let mut backend = Processes {
            exchange,
            scratch: wiring
                .components
                .iter()
                .map(|c| vec![0.0; c.outputs])
                .collect(),
            compute: vec![LatencyRecorder::new(); scenario.components.len()],
            output_names: scenario
                .components
                .iter()
                .map(|c| c.description.outputs().map(|v| v.name.clone()).collect())
                .collect(),
            processes,
            process_of,
            locals,
            local_of,
            calls: launch.calls.clone(),
            ended: Vec::new(),
            wiring,
            strategy,
            step_timeout: scenario.run.step_timeout,
            placement: Placement {
                events: flavor.as_str(),
                events_chosen_by,
                wait: strategy.as_str(),
                cpus: launch.cpus.to_vec(),
                cpus_chosen_by: launch.cpus_chosen_by,
            },
            watchdog,
            real_time: launch.realtime.priority.is_some(),
            _run_files: RunFiles(launch.prefix.clone()),
        };
        phases.spawn_s += crate::phases::seconds(spawn_started.elapsed());
        timed(&mut phases.handshake_s, || {
            backend.await_ready(scenario.run.startup_timeout)
        })?;
        // Every file of the run exists now: none of them is anyone else's business.
        transport::make_run_files_private(launch.prefix);
        Ok(backend)
    }

    /// Waits for the unasked `Ready` of every component, checking its fingerprint.
    fn await_ready(&mut self, timeout: Duration) -> Result<(), Vec<Fault>> {
        let mut waiting: Vec<usize> = self.processes.iter().map(|p| p.index).collect();
        let mut faults = Vec::new();
        let deadline = Instant::now() + timeout;
        let mut spell = Spell::new(self.strategy);
        self.watchdog.waiting();
        while !waiting.is_empty() {
            let mut i = 0;
            while i < waiting.len() {
                let c = waiting[i];
                match self.exchange.take_status(c) {
                    Ok(None) => i += 1,
                    Ok(Some(status)) => {
                        waiting.swap_remove(i);
                        if status.kind != StatusKind::Ready {
                            faults.push(self.fault(
                                c,
                                FaultKind::Transport,
                                format!(
                                    "said {:?} where Ready was expected: {}",
                                    status.kind, status.message
                                ),
                            ));
                        } else if status.fingerprint != self.process(c).fingerprint {
                            faults.push(self.fault(c, FaultKind::Transport, "its model description differs from the orchestrator's (built from other code?)".into()));
                        }
                    }
                    Err(e) => {
                        waiting.swap_remove(i);
                        faults.push(self.fault(c, FaultKind::Transport, e.to_string()));
                    }
                }
            }
            if waiting.is_empty() {
                break;
            }
            self.take_deaths(&mut waiting, &mut faults);
            if crate::signals::interrupted() {
                faults.push(interrupted_fault());
                break;
            }
            if Instant::now() >= deadline {
                for &c in &waiting {
                    let pid = self.process(c).child.id();
                    let detail = format!(
                        "did not connect within the start-up timeout of {} s (pid {pid} is {})",
                        seconds(timeout),
                        ProcessState::of(pid).describe()
                    );
                    faults.push(self.fault(c, FaultKind::TimedOut, detail));
                }
                break;
            }
            if let Err(e) = self.exchange.wait(&mut spell) {
                faults.push(self.master_fault(e.to_string()));
                break;
            }
        }
        self.watchdog.done();
        ordered(&self.wiring, faults)
    }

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

    /// Reaps the processes that ended (when the watchdog saw one end) and names those
    /// among `waiting` that did, whenever they ended.
    fn take_deaths(&mut self, waiting: &mut Vec<usize>, faults: &mut Vec<Fault>) {
        if self.watchdog.take_child_ended() {
            for p in &mut self.processes {
                if p.exit.is_none() {
                    if let Ok(Some(status)) = p.child.try_wait() {
                        p.exit = Some(status);
                    }
                }
            }
        }
        waiting.retain(|&c| match self.death(c) {
            Some(fault) => {
                faults.push(fault);
                false
            }
            None => true,
        });
    }

    /// A fault naming how component `c`'s process ended, if it has one and it did.
    fn death(&self, c: usize) -> Option<Fault> {
        let p = &self.processes[self.process_of[c]?];
        let status = p.exit?;
        Some(Fault {
            component: p.name.clone(),
            kind: FaultKind::Died,
            detail: format!(
                "its process (pid {}, {}) {}{}",
                p.child.id(),
                p.kind_label,
                describe_exit(status),
                stderr_tail(&p.stderr_path)
            ),
        })
    }

    /// Collects the sample each component in `expected` owes: `(component, stage,
    /// instant, into next)`. Returns every failure found.
    fn collect(
        &mut self,
        expected: &[(usize, Stage, u64, bool)],
        outputs: &mut [Vec<f64>],
        next: &mut [Vec<f64>],
        what: &str,
        wait_first: bool,
    ) -> Result<(), Vec<Fault>> {
        let started = Instant::now();
        // A late component is named at its timeout, whatever it was doing: a hung one
        // never gets more, and one the machine did not schedule is named as such.
        let deadline = started + self.step_timeout;
        let mut waiting: Vec<usize> = (0..expected.len()).collect();
        let mut faults: Vec<Fault> = Vec::new();
        let mut first_fault: Option<Instant> = None;
        // Per late component, its use of the machine when it was first late.
        let mut when_late: Vec<Option<(ProcessLoad, Instant)>> =
            vec![None; self.wiring.components.len()];
        let mut last_nudge = started;
        let mut spell = Spell::new(self.strategy);
        self.watchdog.waiting();
        if wait_first {
            // Nothing of the step can be here yet: the last of it wakes the master.
            if let Err(e) = self.exchange.wait(&mut spell) {
                self.watchdog.done();
                return Err(vec![self.master_fault(e.to_string())]);
            }
        }
        loop {
            let mut i = 0;
            while i < waiting.len() {
                let (c, stage, instant, into_next) = expected[waiting[i]];
                match self.exchange.take_output(c, &mut self.scratch[c]) {
                    Ok(None) => i += 1,
                    Ok(Some(sample)) if sample.stage == Stage::Failed => {
                        waiting.swap_remove(i);
                        faults.push(self.failure(c, sample.instant));
                    }
                    Ok(Some(sample))
                        if sample.instant == instant
                            && (sample.stage == stage
                                || (stage == Stage::Step && sample.stage == Stage::Ended)) =>
                    {
                        waiting.swap_remove(i);
                        if sample.stage == Stage::Ended {
                            let reason = self.end_reason(c);
                            self.ended.push(EndRequest {
                                component: c,
                                at: sample.time,
                                reason,
                            });
                        }
                        let target = if into_next {
                            &mut next[c]
                        } else {
                            &mut outputs[c]
                        };
                        target.copy_from_slice(&self.scratch[c]);
                        self.compute[c].record_ns(sample.compute_ns);
                        spell.reset();
                    }
                    Ok(Some(sample)) => {
                        waiting.swap_remove(i);
                        let detail = format!(
                            "sent {:?} for instant {} where {stage:?} for instant {instant} was due",
                            sample.stage, sample.instant
                        );
                        faults.push(self.fault(c, FaultKind::Transport, detail));
                    }
                    Err(e) => {
                        waiting.swap_remove(i);
                        let detail =
                            format!("{e} (its outputs: {})", self.output_names[c].join(", "));
                        faults.push(self.fault(c, FaultKind::Transport, detail));
                    }
                }
            }
            if waiting.is_empty() {
                break;
            }
            let mut waiting_components: Vec<usize> =
                waiting.iter().map(|&w| expected[w].0).collect();
            let before = waiting_components.len();
            self.take_deaths(&mut waiting_components, &mut faults);
            if waiting_components.len() != before {
                waiting.retain(|&w| waiting_components.contains(&expected[w].0));
            }
            if !faults.is_empty() {
                // The others of the step may fail too: a short grace to name them all.
                let since = *first_fault.get_or_insert_with(Instant::now);
                if waiting.is_empty() || since.elapsed() >= FAILURE_GRACE {
                    break;
                }
            }
            if crate::signals::interrupted() {
                faults.push(interrupted_fault());
                break;
            }
            let now = Instant::now();
            if now >= deadline {
                faults.extend(self.timed_out(&waiting_components, what, now - started, &when_late));
                break;
            }
            // Late: remember how the late ones use the machine, and nudge them in case a
            // wake-up went astray.
            if now - last_nudge >= TICK {
                last_nudge = now;
                for &c in &waiting_components {
                    let pid = self.process(c).child.id();
                    when_late[c].get_or_insert_with(|| (ProcessLoad::of(pid), Instant::now()));
                    let _ = self.exchange.wake(c);
                }
            }
            if let Err(e) = self.exchange.wait(&mut spell) {
                faults.push(self.master_fault(e.to_string()));
                break;
            }
        }
        self.watchdog.done();
        ordered(&self.wiring, faults)
    }

    /// The faults of the components still `late` at the step's timeout, `waited` after it
    /// began: each marked hung (shutdown kills it), with what its process did meanwhile;
    /// one that waits for another late one says so (and [`ordered`] names it after).
    fn timed_out(
        &mut self,
        late: &[usize],
        what: &str,
        waited: Duration,
        when_late: &[Option<(ProcessLoad, Instant)>],
    ) -> Vec<Fault> {
        let mut faults = Vec::new();
        for &c in late {
            let pid = self.process(c).child.id();
            self.process_mut(c).hung = true;
            let during = when_late[c]
                .map(|(load, since)| (ProcessLoad::of(pid).since(&load), since.elapsed()));
            let mut detail = timeout_detail(what, waited, pid, during);
            let holders: Vec<String> = holders_up(&self.wiring, c, late)
                .map(|b| format!("'{}'", self.wiring.components[b].name))
                .collect();
            if !holders.is_empty() {
                detail.push_str(&format!(
                    "; it waits for {}, late too",
                    holders.join(" and ")
                ));
            }
            faults.push(self.fault(c, FaultKind::TimedOut, detail));
        }
        faults
    }

    /// Why component `c` asks to end the simulation: its status report, published before
    /// its `Ended` sample, says so.
    fn end_reason(&mut self, c: usize) -> String {
        let mut reason = None;
        while let Ok(Some(status)) = self.exchange.take_status(c) {
            if status.kind == StatusKind::EndRequested {
                reason = Some(status.message);
            }
        }
        reason.unwrap_or_else(|| "it asked to end the simulation".to_string())
    }

    /// The fault of a component that published a failed step: its status report says why.
    fn failure(&mut self, c: usize, instant: u64) -> Fault {
        // The report is published before the failed sample, so it is here.
        let mut message = None;
        while let Ok(Some(status)) = self.exchange.take_status(c) {
            if status.kind == StatusKind::Failed {
                message = Some(status.message);
            }
        }
        let mut detail = message.unwrap_or_else(|| format!("failed at instant {instant}"));
        // A corrupt sample a component refused: say which signals it carried.
        let name = |p: usize| self.wiring.components[p].name.as_str();
        if let Some(producer) = (0..self.wiring.components.len())
            .find(|&p| detail.contains(&format!("'{}/out'", name(p))))
        {
            detail.push_str(&format!(
                " (the outputs of '{}': {})",
                name(producer),
                self.output_names[producer].join(", ")
            ));
        }
        self.fault(c, FaultKind::Failed, detail)
    }

    fn is_continuous(&self, c: usize) -> bool {
        self.wiring.components[c].timing == transport::wiring::Timing::Continuous
    }

    /// Steps `locals[l]` with its inputs of the instant from `outputs` and publishes its
    /// outputs for the processes that read them (a failure too, so that none waits).
    fn step_local(
        &mut self,
        l: usize,
        request: &StepRequest,
        outputs: &mut [Vec<f64>],
        next: &mut [Vec<f64>],
    ) -> Result<(), Vec<Fault>> {
        let c = self.locals[l].index;
        self.locals[l].gather(outputs);
        let (into, instant, time) = if self.is_continuous(c) {
            (next, request.step + 1, request.time + request.step_size)
        } else {
            (outputs, request.step, request.time)
        };
        match self.locals[l].step(request, &mut into[c], &self.calls) {
            Ok((took, end)) => {
                self.compute[c].record(took);
                let ns = took.as_nanos().min(u64::MAX as u128) as u64;
                let (stage, time) = match &end {
                    Some(end) => (Stage::Ended, end.at),
                    None => (Stage::Step, time),
                };
                self.ended.extend(end);
                self.publish(c, stage, instant, time, ns, into)
                    .map_err(|f| vec![f])
            }
            Err(fault) => {
                let _ = self
                    .exchange
                    .publish(c, Stage::Failed, instant, time, 0, &[]);
                Err(vec![fault])
            }
        }
    }

    /// Publishes the outputs in `from[c]` of component `c`, which the master steps.
    fn publish(
        &mut self,
        c: usize,
        stage: Stage,
        instant: u64,
        time: f64,
        compute_ns: u64,
        from: &[Vec<f64>],
    ) -> Result<(), Fault> {
        self.exchange
            .publish(c, stage, instant, time, compute_ns, &from[c])
            .map_err(|e| self.master_fault(e.to_string()))
    }

    /// Kills every component not yet reaped, then reaps them: all killed first, each
    /// back at normal scheduling (see [`crate::realtime::set_normal_of`]), so that no
    /// killed one waits for the CPU behind another. Then the master goes back to normal
    /// scheduling before it reaps: a wait for a process to end is none of the run's
    /// timeouts, and at `SCHED_FIFO` it could hold the CPU that process needs to end.
    /// (In that order: a master at normal priority could be kept by a component still
    /// at `SCHED_FIFO` from ever putting it back.)
    fn kill_and_reap(&mut self) {
        for process in &mut self.processes {
            if process.exit.is_none() {
                crate::realtime::set_normal_of(process.child.id());
                let _ = process.child.kill();
            }
        }
        crate::realtime::set_normal();
        for process in &mut self.processes {
            if process.exit.is_none() {
                process.exit = process.child.wait().ok();
            }
        }
    }

    /// The run is over: every component back at normal scheduling, so that a stuck one
    /// cannot keep the others from terminating.
    fn end_real_time(&self) {
        if self.real_time {
            for process in &self.processes {
                crate::realtime::set_normal_of(process.child.id());
            }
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
        // The master's own components meanwhile: none reads another's initial outputs.
        let mut faults = Vec::new();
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
        ordered(&self.wiring, faults)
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
        let order: Vec<usize> = self
            .wiring
            .sequence
            .iter()
            .copied()
            .filter(|&c| request.continuous || !self.is_continuous(c))
            .collect();
        // The processes of the step up to the next component the master steps: the last
        // of them wakes the master.
        let mut expected = Vec::new();
        for (i, &c) in order.iter().enumerate() {
            let Some(l) = self.local_of[c] else {
                let (instant, into_next) = if self.is_continuous(c) {
                    (k + 1, true)
                } else {
                    (k, false)
                };
                expected.push((c, Stage::Step, instant, into_next));
                continue;
            };
            if !expected.is_empty() {
                self.collect(&expected, outputs, next, "Step", true)?;
                expected.clear();
            }
            self.step_local(l, request, outputs, next)?;
            // The next of the sequence, if it has a process, has its turn now.
            if let Some(&n) = order.get(i + 1) {
                if self.local_of[n].is_none() && self.strategy.notifies() {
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
        // Every component, then the master, back at normal scheduling before anything is
        // waited for or reaped: the run's real time is over.
        self.end_real_time();
        crate::realtime::set_normal();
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

    fn placement(&self) -> Placement {
        self.placement.clone()
    }
}

impl Drop for Processes {
    fn drop(&mut self) {
        self.kill_and_reap();
        self.exchange.clean_up_dead_nodes();
    }
}

/// What a component process is told besides its own spec: where its files go, its place
/// in the scenario, how the run waits and on which CPUs.
struct Told<'a> {
    dir: &'a Path,
    index: usize,
    flavor: transport::EventFlavor,
    strategy: WaitStrategy,
    idle_timeout: Duration,
    cpus: Option<nix::sched::CpuSet>,
}

/// Writes one component's parameter and launch files and starts its process. A file
/// that cannot be written (a full disk) is the run's results lost, not the component's
/// death.
fn start_one(
    spec: &scenario::ComponentSpec,
    wiring: &Wiring,
    launch: &Launch,
    told: &Told,
) -> Result<ComponentProcess, Fault> {
    let fault = |kind: FaultKind, detail: String| Fault {
        component: spec.name.clone(),
        kind,
        detail,
    };
    let unwritable = |path: &Path, e: &dyn std::fmt::Display| {
        fault(
            FaultKind::Unwritable,
            format!("cannot write {}: {e}", path.display()),
        )
    };
    let params_path = write_parameters(spec, told.dir)?;
    let launch_path = told.dir.join(run_folder::launch_file_name(&spec.name));
    let stderr_path = told.dir.join(format!("{}.stderr.log", spec.name));
    let component_wiring = wiring.components[told.index].clone();
    let producers = component_wiring
        .upstream()
        .iter()
        .filter_map(|p| wiring.index(p))
        .map(|i| ProducerInfo {
            name: wiring.components[i].name.clone(),
            timing: wiring.components[i].timing,
            outputs: wiring.components[i].outputs,
        })
        .collect();
    let file = LaunchFile {
        protocol: transport::samples::PROTOCOL_VERSION,
        prefix: launch.prefix.as_str().to_string(),
        root: launch.prefix.root().to_path_buf(),
        events: told.flavor.as_str().to_string(),
        wait: told.strategy.as_str().to_string(),
        index: told.index,
        master_pid: std::process::id(),
        idle_timeout: told.idle_timeout.as_secs_f64(),
        parameters: params_path.clone(),
        wiring: component_wiring,
        producers,
    };
    file.write(&launch_path)
        .map_err(|e| fault(FaultKind::Unwritable, e.to_string()))?;
    let stderr = File::create(&stderr_path).map_err(|e| unwritable(&stderr_path, &e))?;
    let command = spawn::component_command(
        spec.kind.as_ref(),
        &spec.name,
        spec.description.role,
        launch.executable,
    );
    let child =
        spawn::spawn(command, &launch_path, stderr, told.cpus, launch.realtime).map_err(|e| {
            fault(
                FaultKind::Died,
                format!(
                    "cannot start its process ({}): {e}",
                    spawn::program_of(spec.kind.as_ref(), launch.executable)
                ),
            )
        })?;
    Ok(ComponentProcess {
        index: told.index,
        name: spec.name.clone(),
        kind_label: spec.kind.label(),
        child,
        exit: None,
        stderr_path,
        fingerprint: spec.kind.fingerprint(),
        hung: false,
        terminated: false,
    })
}

/// Writes a component's parameter file into `dir`; a file that cannot be written (a full
/// disk) is the run's results lost, not the component's failure.
fn write_parameters(spec: &scenario::ComponentSpec, dir: &Path) -> Result<PathBuf, Fault> {
    let path = dir.join(run_folder::params_file_name(&spec.name));
    std::fs::create_dir_all(dir)
        .and_then(|()| params_file::write(&path, &spec.parameters))
        .map_err(|e| Fault {
            component: spec.name.clone(),
            kind: FaultKind::Unwritable,
            detail: format!("cannot write {}: {e}", path.display()),
        })?;
    Ok(path)
}

/// Kills and reaps processes started before the run could begin, each at normal
/// scheduling, and the master too before it reaps (see [`Processes::kill_and_reap`]).
fn kill_all(processes: &mut [ComponentProcess]) {
    for p in processes.iter_mut() {
        crate::realtime::set_normal_of(p.child.id());
        let _ = p.child.kill();
    }
    crate::realtime::set_normal();
    for p in processes.iter_mut() {
        let _ = p.child.wait();
    }
}

/// What carries the run's notifications, and why: the config's choice, unless a component
/// is external — iceoryx2's bindings for other languages speak only its `ipc` service,
/// whose events are Unix datagrams.
fn event_flavor(scenario: &Scenario) -> (transport::EventFlavor, String) {
    let external = scenario.components.iter().find(|c| {
        matches!(
            c.kind.process(),
            scenario::kinds::ProcessEntry::Program { .. }
        )
    });
    match external {
        Some(c) => (
            transport::EventFlavor::Datagram,
            format!(
                "external component '{}': iceoryx2's bindings for other languages speak datagram events only",
                c.name
            ),
        ),
        None => (scenario.run.events, "the config".to_string()),
    }
}

fn interrupted_fault() -> Fault {
    Fault {
        component: "orchestrator".into(),
        kind: FaultKind::Interrupted,
        detail: "a signal asked to stop".into(),
    }
}

/// The components among `late` that hold `c` up within a step: those it reads or follows
/// that come before it in the step's sequence (a producer that comes after it delivered
/// what `c` reads before the step began).
fn holders_up<'a>(
    wiring: &'a Wiring,
    c: usize,
    late: &'a [usize],
) -> impl Iterator<Item = usize> + 'a {
    let position = wiring.sequence_position(c);
    wiring.components[c]
        .upstream()
        .into_iter()
        .filter_map(|name| wiring.index(name))
        .filter(move |b| late.contains(b) && wiring.sequence_position(*b) < position)
}

/// The faults of a wait in the order a reader wants them: the orchestrator's first, then
/// the components in the order of a step, except that a timed-out component that only
/// waited for another timed-out one comes after the one that held it up.
fn ordered(wiring: &Wiring, mut faults: Vec<Fault>) -> Result<(), Vec<Fault>> {
    let timed_out: Vec<usize> = faults
        .iter()
        .filter(|f| f.kind == FaultKind::TimedOut)
        .filter_map(|f| wiring.index(&f.component))
        .collect();
    let key = |f: &Fault| match wiring.index(&f.component) {
        None => (false, 0),
        Some(c) => {
            let held_up =
                f.kind == FaultKind::TimedOut && holders_up(wiring, c, &timed_out).next().is_some();
            (held_up, 1 + wiring.sequence_position(c))
        }
    };
    faults.sort_by_key(key);
    faults.dedup();
    if faults.is_empty() {
        Ok(())
    } else {
        Err(faults)
    }
}

pub fn describe_exit(status: ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(code), _) => format!("exited with code {code}"),
        (None, Some(sig)) => {
            let signal = Signal::try_from(sig).ok();
            let name = signal.map_or_else(|| format!("signal {sig}"), |s| s.as_str().to_string());
            // What a crash of the bench's own component most likely means.
            let why = match signal {
                Some(Signal::SIGSEGV | Signal::SIGBUS) => {
                    " (a crash: memory it read was not what it should be — the run's shared memory altered or removed by another process, or a bug in the component)"
                }
                _ => "",
            };
            format!("was killed by {name}{why}")
        }
        _ => "ended".to_string(),
    }
}

fn stderr_tail(path: &Path) -> String {
    let Ok(text) = std::fs::read_to_string(path) else {
        return String::new();
    };
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    if lines.is_empty() {
        return String::new();
    }
    let tail = &lines[lines.len().saturating_sub(3)..];
    format!("; its stderr ends: {}", tail.join(" | "))
}

/// The CPU set for `cpus` (none when empty).
pub fn cpu_set(cpus: &[usize]) -> nix::Result<Option<nix::sched::CpuSet>> {
    if cpus.is_empty() {
        return Ok(None);
    }
    let mut set = nix::sched::CpuSet::new();
    for &cpu in cpus {
        set.set(cpu)?;
    }
    Ok(Some(set))
}

/// Pins the calling thread (and the threads it starts later) to `cpus`.
pub fn pin_current_thread(cpus: &[usize]) -> nix::Result<()> {
    match cpu_set(cpus)? {
        Some(set) => nix::sched::sched_setaffinity(Pid::from_raw(0), &set),
        None => Ok(()),
    }
}
