//! Run control: a handle through which other threads (a web page's server, a test)
//! pause, resume, single-step, run to a time, stop, and override signals of a running
//! run, and read its status. The master loop looks at the commands only at step
//! boundaries; a paused loop sleeps on a condition variable.
//!
//! The handle is cheap to clone and shared between threads.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use scenario::overrides::{Override, OverrideError, OverrideTable};

/// Where a run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RunState {
    /// Not at its first step yet (components starting).
    Starting,
    Running,
    /// Waiting at a step boundary for a command.
    Paused,
    /// Its loop is over ([`RunStatus::ended`] says why; `results` once written).
    Ended,
}

/// An override applied, as `overrides.csv` records it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OverrideRecord {
    pub step: u64,
    pub time: f64,
    pub signal: String,
    /// `None`: released.
    pub value: Option<f64>,
    pub who: String,
}

/// A snapshot of a run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RunStatus {
    pub state: RunState,
    /// The last step logged, if any.
    pub step: Option<u64>,
    /// Its simulated time [s] (the start time before the first step).
    pub time: f64,
    pub steps_planned: u64,
    pub stop_time: f64,
    /// Simulated seconds per wall-clock second while running (pauses left out).
    pub real_time_factor: f64,
    /// Steps of a paced run that finished after their deadline.
    pub deadline_misses: u64,
    /// Per component: its name and state (`starting`, `stepping`, `idle`, `ended`).
    pub components: Vec<(String, String)>,
    /// Per verdict: its name and state (`pending` until the run's results are written).
    pub verdicts: Vec<(String, String)>,
    /// Every override applied so far, in order.
    pub overrides: Vec<OverrideRecord>,
    /// Why the run ended, once it has.
    pub ended: Option<String>,
    /// The run folder, once its results (summary, verdicts) are written.
    pub results: Option<String>,
}

/// Why a command was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    #[error("the run has not started yet: overrides are checked against its components")]
    NotStarted,
    #[error("the run has ended")]
    Ended,
    #[error(transparent)]
    Override(#[from] OverrideError),
}

/// What a control handle asks of the loop.
#[derive(Debug, Clone, PartialEq)]
enum Command {
    Pause,
    Resume,
    Step,
    RunTo(f64),
    Stop(String),
    /// An override checked against the run (its step is set at the boundary).
    Set(Override),
}

/// The pause logic, apart from threads: whether the loop may take the step at `t`.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Gate {
    paused: bool,
    /// Steps it may take while paused (single steps asked for).
    budget: u64,
    /// Run while the step's time is at most this, then pause.
    run_to: Option<f64>,
}

impl Gate {
    fn command(&mut self, command: &Command) {
        match command {
            Command::Pause => {
                *self = Gate {
                    paused: true,
                    ..Gate::default()
                }
            }
            Command::Resume => *self = Gate::default(),
            Command::Step => {
                if self.paused {
                    self.budget += 1;
                } else {
                    // Running: one more step, then pause.
                    *self = Gate {
                        paused: true,
                        budget: 1,
                        run_to: None,
                    };
                }
            }
            Command::RunTo(t) => {
                *self = Gate {
                    paused: false,
                    budget: 0,
                    run_to: Some(*t),
                }
            }
            Command::Stop(_) | Command::Set(_) => {}
        }
    }

    /// Whether the step at `t` may run now (taking one of the single steps if paused);
    /// reaching a `run_to` time pauses.
    fn admit(&mut self, t: f64, step_size: f64) -> bool {
        if let Some(limit) = self.run_to {
            // The step whose row is at `limit` (to round-off) still runs.
            if t > limit + 1e-9 * step_size.max(limit.abs()) {
                *self = Gate {
                    paused: true,
                    ..Gate::default()
                };
            }
        }
        if !self.paused {
            return true;
        }
        if self.budget > 0 {
            self.budget -= 1;
            return true;
        }
        false
    }
}

struct Inner {
    commands: VecDeque<Command>,
    gate: Gate,
    status: RunStatus,
    table: Option<Arc<OverrideTable>>,
    /// Threads in [`RunControl::wait_for`]: the loop notifies only when there are some.
    waiters: usize,
}

struct Shared {
    inner: Mutex<Inner>,
    changed: Condvar,
    /// A command is queued: the loop locks only then.
    pending: AtomicBool,
    /// The gate is not open (paused, single steps, a time to run to): the loop locks.
    gated: AtomicBool,
}

/// The handle of a run: clone it, give one to the run ([`crate::run_with`], or
/// `engine::execution::RunOptions::control`) and keep the others. Every method may be
/// called from any thread at any time; commands take effect at the next step boundary.
#[derive(Clone)]
pub struct RunControl {
    shared: Arc<Shared>,
}

impl std::fmt::Debug for RunControl {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunControl")
            .field("status", &self.status())
            .finish()
    }
}

impl Default for RunControl {
    fn default() -> Self {
        RunControl::new()
    }
}

/// What the loop is told at a step boundary.
#[derive(Debug, Default, PartialEq)]
pub(crate) struct Boundary {
    /// Stop here: who asked.
    pub stop: Option<String>,
    /// The overrides the handle asked for, to apply before the step.
    pub overrides: Vec<Override>,
}

impl RunControl {
    pub fn new() -> RunControl {
        RunControl {
            shared: Arc::new(Shared {
                inner: Mutex::new(Inner {
                    commands: VecDeque::new(),
                    gate: Gate::default(),
                    status: RunStatus {
                        state: RunState::Starting,
                        step: None,
                        time: 0.0,
                        steps_planned: 0,
                        stop_time: 0.0,
                        real_time_factor: 0.0,
                        deadline_misses: 0,
                        components: Vec::new(),
                        verdicts: Vec::new(),
                        overrides: Vec::new(),
                        ended: None,
                        results: None,
                    },
                    table: None,
                    waiters: 0,
                }),
                changed: Condvar::new(),
                pending: AtomicBool::new(false),
                gated: AtomicBool::new(false),
            }),
        }
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        // A panic of a holder leaves plain data behind, still consistent enough to read.
        self.shared
            .inner
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    fn send(&self, command: Command) {
        let mut inner = self.lock();
        if inner.status.state == RunState::Ended {
            return;
        }
        inner.commands.push_back(command);
        self.shared.pending.store(true, Ordering::Release);
        drop(inner);
        self.shared.changed.notify_all();
    }

    /// Pauses before the next step.
    pub fn pause(&self) {
        self.send(Command::Pause);
    }

    pub fn resume(&self) {
        self.send(Command::Resume);
    }

    /// Paused: one more step, then paused again. Running: pauses after one more step.
    pub fn step(&self) {
        self.send(Command::Step);
    }

    /// Runs up to and including the step whose time is `t` (the last at or before it),
    /// then pauses.
    pub fn run_to(&self, t: f64) {
        self.send(Command::RunTo(t));
    }

    /// Ends the run at the next boundary as "stopped by `who`"; the log is kept.
    pub fn stop(&self, who: &str) {
        self.send(Command::Stop(who.to_string()));
    }

    /// Holds `signal` (`component.input` or `component.output`) at `value`, or sets a
    /// tunable `component.parameter`, from the next step boundary on, recorded with
    /// `who`. The name and value are checked now.
    pub fn set_override(&self, signal: &str, value: f64, who: &str) -> Result<(), ControlError> {
        self.queue_override(signal, Some(value), who)
    }

    /// Releases an override of `signal` from the next step boundary on.
    pub fn release_override(&self, signal: &str, who: &str) -> Result<(), ControlError> {
        self.queue_override(signal, None, who)
    }

    fn queue_override(
        &self,
        signal: &str,
        value: Option<f64>,
        who: &str,
    ) -> Result<(), ControlError> {
        let inner = self.lock();
        if inner.status.state == RunState::Ended {
            return Err(ControlError::Ended);
        }
        let table = inner.table.clone().ok_or(ControlError::NotStarted)?;
        drop(inner);
        let o = table.make(0, signal, value, who)?;
        self.send(Command::Set(o));
        Ok(())
    }

    /// The signals an override can hold (empty until the run has started).
    pub fn overridable(&self) -> Vec<String> {
        self.lock()
            .table
            .as_ref()
            .map(|t| t.names())
            .unwrap_or_default()
    }

    /// A snapshot of the run.
    pub fn status(&self) -> RunStatus {
        self.lock().status.clone()
    }

    /// Waits until `until` holds of the status, at most `timeout`; the status then, or
    /// none at the timeout. Sleeps between changes (no spinning).
    pub fn wait_for(
        &self,
        timeout: Duration,
        until: impl Fn(&RunStatus) -> bool,
    ) -> Option<RunStatus> {
        let deadline = Instant::now() + timeout;
        let mut inner = self.lock();
        inner.waiters += 1;
        let found = loop {
            if until(&inner.status) {
                break Some(inner.status.clone());
            }
            let now = Instant::now();
            if now >= deadline {
                break None;
            }
            inner = self
                .shared
                .changed
                .wait_timeout(inner, deadline - now)
                .unwrap_or_else(|p| p.into_inner())
                .0;
        };
        inner.waiters -= 1;
        found
    }

    /// Tells the handle the run that starts: what it may override, its plan, its
    /// components and verdicts (by the run's thread, before the first step).
    pub fn begin(
        &self,
        table: OverrideTable,
        steps_planned: u64,
        start_time: f64,
        stop_time: f64,
        components: Vec<String>,
        verdicts: Vec<String>,
    ) {
        self.update(|s| {
            s.steps_planned = steps_planned;
            s.time = start_time;
            s.stop_time = stop_time;
            s.components = components
                .into_iter()
                .map(|c| (c, "starting".to_string()))
                .collect();
            s.verdicts = verdicts
                .into_iter()
                .map(|v| (v, "pending".to_string()))
                .collect();
        });
        self.lock().table = Some(Arc::new(table));
    }

    /// Changes the status (by the run's thread) and wakes those waiting on it.
    pub fn update(&self, change: impl FnOnce(&mut RunStatus)) {
        let mut inner = self.lock();
        change(&mut inner.status);
        let waiting = inner.waiters > 0;
        drop(inner);
        if waiting {
            self.shared.changed.notify_all();
        }
    }

    /// The run's results are written: the verdicts' results and the folder.
    pub fn finish(&self, verdicts: Vec<(String, String)>, results: String) {
        self.update(|s| {
            s.state = RunState::Ended;
            s.verdicts = verdicts;
            s.results = Some(results);
            for c in &mut s.components {
                c.1 = "ended".into();
            }
        });
        // Commands queued too late are dropped.
        self.lock().commands.clear();
    }

    /// At the boundary before the step at `t` (the loop's thread): takes the commands,
    /// and while paused waits for more, waking every `poll` to ask `interrupted`.
    /// Returns what to do before the step, or a stop.
    pub(crate) fn boundary(
        &self,
        t: f64,
        step_size: f64,
        interrupted: &dyn Fn() -> bool,
        on_pause: &mut dyn FnMut(bool),
    ) -> Boundary {
        const POLL: Duration = Duration::from_millis(50);
        let mut out = Boundary::default();
        // The common case, nothing asked and nothing to wait for: two atomic loads.
        if !self.shared.pending.load(Ordering::Acquire)
            && !self.shared.gated.load(Ordering::Acquire)
        {
            return out;
        }
        let mut inner = self.lock();
        let mut paused_since: Option<Instant> = None;
        loop {
            self.shared.pending.store(false, Ordering::Release);
            while let Some(command) = inner.commands.pop_front() {
                inner.gate.command(&command);
                match command {
                    Command::Stop(who) => out.stop = Some(who),
                    Command::Set(o) => out.overrides.push(o),
                    _ => {}
                }
            }
            if out.stop.is_some() || inner.gate.admit(t, step_size) {
                break;
            }
            if paused_since.is_none() {
                paused_since = Some(Instant::now());
                inner.status.state = RunState::Paused;
                for c in &mut inner.status.components {
                    c.1 = "idle".into();
                }
                on_pause(true);
                drop(inner);
                self.shared.changed.notify_all();
                inner = self.lock();
            }
            if interrupted() {
                break;
            }
            inner = self
                .shared
                .changed
                .wait_timeout(inner, POLL)
                .unwrap_or_else(|p| p.into_inner())
                .0;
        }
        if paused_since.is_some() {
            inner.status.state = RunState::Running;
            for c in &mut inner.status.components {
                c.1 = "stepping".into();
            }
            on_pause(false);
        }
        let gated = inner.gate != Gate::default();
        self.shared.gated.store(gated, Ordering::Release);
        drop(inner);
        self.shared.changed.notify_all();
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_running_gate_admits_every_step() {
        let mut g = Gate::default();
        assert!((0..5).all(|k| g.admit(k as f64 * 0.1, 0.1)));
    }

    #[test]
    fn a_paused_gate_admits_exactly_the_single_steps_asked_for() {
        let mut g = Gate::default();
        g.command(&Command::Pause);
        assert!(!g.admit(0.0, 0.1));
        g.command(&Command::Step);
        g.command(&Command::Step);
        assert!(g.admit(0.0, 0.1));
        assert!(g.admit(0.1, 0.1));
        assert!(!g.admit(0.2, 0.1));
        g.command(&Command::Resume);
        assert!(g.admit(0.2, 0.1));
    }

    #[test]
    fn a_step_while_running_pauses_after_one_more() {
        let mut g = Gate::default();
        g.command(&Command::Step);
        assert!(g.admit(0.0, 0.1));
        assert!(!g.admit(0.1, 0.1));
    }

    #[test]
    fn run_to_runs_the_step_at_its_time_and_pauses_after() {
        let mut g = Gate::default();
        g.command(&Command::Pause);
        g.command(&Command::RunTo(0.3));
        let admitted: Vec<bool> = (0..6).map(|k| g.admit(k as f64 * 0.1, 0.1)).collect();
        // 0.1 * 3 is 0.30000000000000004: still the step at 0.3.
        assert_eq!(admitted, [true, true, true, true, false, false]);
        assert!(g.paused);
    }

    #[test]
    fn the_boundary_drains_commands_and_stops() {
        let control = RunControl::new();
        control.stop("test");
        let b = control.boundary(0.0, 0.1, &|| false, &mut |_| {});
        assert_eq!(b.stop.as_deref(), Some("test"));
    }

    #[test]
    fn a_paused_boundary_waits_for_a_command_from_another_thread() {
        let control = RunControl::new();
        control.update(|s| s.state = RunState::Running);
        control.pause();
        let other = control.clone();
        let stepper = std::thread::spawn(move || {
            let paused = other.wait_for(Duration::from_secs(30), |s| s.state == RunState::Paused);
            assert!(paused.is_some(), "the loop never paused");
            other.step();
        });
        let mut pauses = Vec::new();
        let b = control.boundary(0.0, 0.1, &|| false, &mut |p| pauses.push(p));
        stepper.join().unwrap();
        assert_eq!(b, Boundary::default());
        assert_eq!(pauses, [true, false]);
        // The single step is taken: the next boundary waits again (until interrupted).
        let b = control.boundary(0.1, 0.1, &|| true, &mut |_| {});
        assert_eq!(b, Boundary::default());
        assert_eq!(control.status().state, RunState::Running);
    }

    #[test]
    fn overrides_are_refused_before_the_start_and_after_the_end() {
        let control = RunControl::new();
        assert_eq!(
            control.set_override("road.mu", 0.4, "web"),
            Err(ControlError::NotStarted)
        );
        control.finish(Vec::new(), "runs/x".into());
        assert_eq!(
            control.set_override("road.mu", 0.4, "web"),
            Err(ControlError::Ended)
        );
    }
}
