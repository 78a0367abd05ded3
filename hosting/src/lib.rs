//! Hosting: where the components live and how the master reaches them. Every backend
//! implements [`Backend`], so the master algorithm is the same for all; [`start`] picks
//! and starts the one a scenario needs.

pub mod calls;
pub mod component_process;
pub mod in_process;
mod late;
pub mod latency;
mod local;
pub mod overrides;
pub mod phases;
pub mod processes;
pub mod realtime;
pub mod remote;
pub mod rt_tasks;
pub mod signals;
pub mod spawn;
pub mod start;
mod watchdog;

use crate::latency::LatencyRecorder;

/// One step of the master's clock: the discrete stage at `t_k`, then, unless this is the
/// last instant, the continuous stage from `t_k` to `t_{k+1}`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepRequest {
    pub step: u64,
    pub time: f64,
    pub step_size: f64,
    /// Whether the continuous components step (not at the last instant `t_N`).
    pub continuous: bool,
}

/// How the master drives components, wherever they live.
pub trait Backend {
    /// Initialises every component at `t_0` with its inputs' start values; their outputs
    /// at `t_0` go to `outputs`.
    fn initialize(
        &mut self,
        t0: f64,
        step_size: f64,
        outputs: &mut [Vec<f64>],
    ) -> Result<(), Vec<Fault>>;

    /// Runs one step. The discrete components' outputs at `t_k` go to `outputs`, the
    /// continuous components' outputs at `t_{k+1}` to `next`; every failure of the step
    /// is returned together. Returns the components that ask to end the simulation after
    /// the step (none, almost always), in the order of the step.
    fn step(
        &mut self,
        request: &StepRequest,
        outputs: &mut [Vec<f64>],
        next: &mut [Vec<f64>],
    ) -> Result<Vec<EndRequest>, Vec<Fault>>;

    /// Holds a component's input or output at a value (or releases it) from step
    /// `o.step` on: called at the step boundary before that step.
    fn set_override(&mut self, o: &scenario::overrides::Override) -> Result<(), Fault>;

    /// Terminates every component still alive; returns what went wrong doing so.
    fn shutdown(&mut self) -> Vec<Fault>;

    /// Process ids of the component processes (empty in-process).
    fn pids(&self) -> Vec<Option<u32>> {
        Vec::new()
    }

    /// Per component, the time its lifecycle calls took, step by step.
    fn compute_times(&self) -> &[LatencyRecorder];

    /// What the hosting chose that a user should know (events, wait, CPUs), for the summary.
    fn placement(&self) -> Placement {
        Placement::default()
    }

    /// Per host of components on other machines, the network part of their hand-offs.
    fn network(&self) -> Vec<remote::NetworkFigures> {
        Vec::new()
    }
}

/// A component's request, in a step, to end the simulation (an FMU's
/// `terminateSimulation`): its outputs of the step are valid, at `at`.
#[derive(Debug, Clone, PartialEq)]
pub struct EndRequest {
    /// Its index among the scenario's components.
    pub component: usize,
    /// Where its outputs are valid: the instant they belong to, or earlier when it
    /// stopped within the step.
    pub at: f64,
    pub reason: String,
}

/// Where the processes of a run ran and how they waited.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Placement {
    /// `semaphore` or `datagram` (empty in-process).
    pub events: &'static str,
    /// Why those events: `the config`, or the external component that needs datagrams.
    pub events_chosen_by: String,
    /// `blocking`, `yield` or `spin` (empty in-process).
    pub wait: &'static str,
    /// CPUs every process of the run was pinned to (empty: not pinned).
    pub cpus: Vec<usize>,
    /// Why those CPUs.
    pub cpus_chosen_by: &'static str,
}

/// What went wrong with one component.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Fault {
    pub component: String,
    pub kind: FaultKind,
    pub detail: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultKind {
    /// The component reported an error from its own code.
    Failed,
    /// Its process ended (exited or was killed).
    Died,
    /// It did not answer within the timeout.
    TimedOut,
    /// The transport failed or the component broke the protocol.
    Transport,
    /// The run missed a real-time deadline (with `overrun = "abort"`).
    Deadline,
    /// A signal asked the orchestrator to stop while it waited for the step.
    Interrupted,
    /// The files a component is started with could not be written (a full disk): the
    /// run's results are lost, not the component.
    Unwritable,
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let what = match self.kind {
            FaultKind::Failed => "failed",
            FaultKind::Died => "died",
            FaultKind::TimedOut => "timed out",
            FaultKind::Transport => "lost its connection",
            FaultKind::Deadline => "missed a deadline",
            FaultKind::Interrupted => "was interrupted",
            FaultKind::Unwritable => "could not be given its files",
        };
        write!(f, "component '{}' {what}: {}", self.component, self.detail)
    }
}
