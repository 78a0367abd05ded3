//! The scenario model: what a validated config is — its components with their kinds and
//! parameters, its run settings, its plan, the signals it logs and the verdicts it
//! judges — the data a run is made from.

use std::path::PathBuf;
use std::time::Duration;

use cosim::{ModelDescription, Parameters};
use transport::{EventFlavor, WaitStrategy};

pub use crate::host_spec::{HostSpec, HostTls, Locator, LocatorProtocol};
use crate::plan::InputSource;

use crate::plan::Plan;

/// Where the components run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hosting {
    /// Each component in a process of its own, exchanging samples over iceoryx2.
    Processes,
    /// All components inside the orchestrator, called directly.
    InProcess,
}

impl Hosting {
    pub fn as_str(self) -> &'static str {
        match self {
            Hosting::Processes => "processes",
            Hosting::InProcess => "in-process",
        }
    }
}

/// The `[run]` table.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSettings {
    /// `t_0` [s].
    pub start_time: f64,
    /// Communication step `h` [s].
    pub step_size: f64,
    /// Number of steps `N`; the run ends at `t_N = t_0 + N·h`.
    pub steps: u64,
    /// Longest wait for one component's answer to one command.
    pub step_timeout: Duration,
    /// Longest wait for a component process to start and connect.
    pub startup_timeout: Duration,
    pub hosting: Hosting,
    /// How the master and the component processes wait for each other.
    pub wait: WaitStrategy,
    /// What carries a notification between the processes of the run.
    pub events: EventFlavor,
    /// Where the processes of the run run.
    pub cpus: CpuPlacement,
    /// What a NaN or infinite output does.
    pub on_non_finite: NonFinitePolicy,
    /// Real-time pacing (none: as fast as possible).
    pub pacing: Option<Pacing>,
}

/// Where the processes of a run run.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum CpuPlacement {
    /// All on one CPU of the orchestrator's affinity mask, chosen at launch (default): a
    /// lockstep step is a chain of hand-offs, cheapest on one core; a cross-core wake-up
    /// of an idle virtual CPU costs tens of microseconds.
    #[default]
    Auto,
    /// Wherever the OS puts them.
    Any,
    /// Pinned to these CPUs.
    Cpus(Vec<usize>),
}

impl CpuPlacement {
    pub fn describe(&self) -> String {
        match self {
            CpuPlacement::Auto => "auto".into(),
            CpuPlacement::Any => "any".into(),
            CpuPlacement::Cpus(c) => format!("{c:?}"),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NonFinitePolicy {
    /// Stop the run naming the signal and the step (default).
    Stop,
    /// Go on, recording the event in the summary.
    Continue,
}

/// Steps paced to the wall clock: simulated time runs `factor` times real time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pacing {
    pub factor: f64,
    pub overrun: Overrun,
    /// The real-time scheduling the run asks for.
    pub priority: RealtimePriority,
}

/// What a missed real-time deadline does. Pacing never changes a result: whatever the
/// policy, every step runs and the log is the unpaced run's, byte for byte.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Overrun {
    /// Count it and go on (default); the schedule stays absolute, so late steps follow
    /// each other at once until the run is back on its wall-clock times.
    Warn,
    /// Stop the run.
    Abort,
    /// Count it and give the lost time up: the schedule is re-based so that the next step
    /// starts now, and the steps after it keep their period from there (no burst).
    Skip,
}

impl Overrun {
    pub fn as_str(self) -> &'static str {
        match self {
            Overrun::Warn => "warn",
            Overrun::Abort => "abort",
            Overrun::Skip => "skip",
        }
    }
}

/// `[run] realtime_priority`: the `SCHED_FIFO` priority of a paced run's orchestrator
/// (its components get one less, so that a component stuck in a loop cannot starve the
/// master's timeouts), with its memory locked. Only ever when asked for: never implied by
/// pacing, nor by being root.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RealtimePriority {
    /// [`DEFAULT_REALTIME_PRIORITY`] where permitted, under `wait = "blocking"`.
    Auto,
    /// Normal scheduling, memory not locked (default).
    Off,
    /// This priority (2 to 98), where permitted.
    Fifo(u8),
}

impl RealtimePriority {
    /// The priority to ask for under wait strategy `wait`, if any: a process that polls
    /// (`yield`, `spin`) must never run under `SCHED_FIFO` (it would hold its CPU).
    pub fn requested(self, wait: WaitStrategy) -> Option<u8> {
        match self {
            RealtimePriority::Off => None,
            _ if wait != WaitStrategy::Blocking => None,
            RealtimePriority::Auto => Some(DEFAULT_REALTIME_PRIORITY),
            RealtimePriority::Fifo(p) => Some(p),
        }
    }
}

impl RunSettings {
    /// `t_k = t_0 + k·h`, from the step counter, never accumulated.
    pub fn time(&self, step: u64) -> f64 {
        self.start_time + step as f64 * self.step_size
    }
}

/// One component as configured.
#[derive(Debug, Clone)]
pub struct ComponentSpec {
    pub name: String,
    pub kind: std::sync::Arc<dyn crate::kinds::ComponentKind>,
    pub description: ModelDescription,
    /// Every parameter and state start value, SI.
    pub parameters: Parameters,
    /// Per input, in description order.
    pub inputs: Vec<InputSource>,
    /// Start value of each input (the value at `t_0` before any exchange).
    pub input_starts: Vec<f64>,
    /// Calculated parameters, from a dry set-up of the component.
    pub calculated: Vec<(String, f64)>,
    /// Its own `hosting`, if it has one (else it is hosted as the run says: see
    /// [`Scenario::hosting_of`]).
    pub hosting: Option<Hosting>,
    /// `host = "NAME"`: the `[hosts.NAME]` whose agent runs it; `None` on this machine.
    pub host: Option<String>,
}

/// A logged signal: an output of a component.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Signal {
    pub component: usize,
    pub output: usize,
    /// `component.variable`.
    pub name: String,
    pub unit: String,
    /// The variable's description, for the MDF 4 channel comment.
    pub description: String,
    /// What its integer values mean (`0 = "speed"`), for a value-to-text conversion.
    pub labels: Vec<(i64, String)>,
}

/// `[log.groups.NAME]`: more signals logged at a rate of their own, to `log-NAME.csv`
/// (and a data group of their own in `log.mf4`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogGroup {
    /// A file-safe word: letters, digits, `_` and `-`.
    pub name: String,
    pub signals: Vec<Signal>,
    /// Every `every`-th step is logged, step 0 first.
    pub every: u64,
}

/// A validated scenario, ready to run.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The config file's stem (`hw1_step_50kph`).
    pub name: String,
    pub path: PathBuf,
    /// SHA-256 over every file read (the config and its bases), in order.
    pub config_hash: String,
    pub run: RunSettings,
    pub components: Vec<ComponentSpec>,
    pub plan: Plan,
    pub logged: Vec<Signal>,
    /// The grid of a phase-plane analysis, if the config has one.
    pub phase_plane: Option<PhasePlaneSpec>,
    /// The variants of `[sweep]`, if any.
    pub sweep: Vec<Variant>,
    /// The columns of the sweep's results table, `[sweep.metrics]`.
    pub sweep_metrics: Vec<Metric>,
    /// The criteria of `[verdicts.<name>]` that are enabled.
    pub verdicts: Vec<crate::verdict::VerdictSpec>,
    /// `[log] format = ["csv", "mf4"]`: an MDF 4 copy of the log, `log.mf4`, beside
    /// `log.csv` (which is always written).
    pub log_mf4: bool,
    /// `[log] decimate` (or `rate_hz`): the main log keeps every `log_every`-th step,
    /// step 0 first (1: every step). Verdicts see every step all the same.
    pub log_every: u64,
    /// `[log.groups.NAME]`, in the order of the config.
    pub log_groups: Vec<LogGroup>,
    /// `[hosts.NAME]`: the other machines components may run on, in the order of the
    /// config.
    pub hosts: Vec<HostSpec>,
    /// How long reading and validating it took, FMUs unpacked included (zero for a
    /// scenario made in code).
    pub load_time: std::time::Duration,
    /// What its files hold that does not take effect, each with its place (an SSP's
    /// annotation of another tool), for `check` and the run to say.
    pub notes: Vec<String>,
    /// The timed overrides of `[[overrides]]` (or of `--overrides FILE`), by step.
    pub overrides: Vec<crate::held::Override>,
}

impl Scenario {
    /// Where component `c` runs: its own `hosting`, else the run's; a component on
    /// another host is in a process there.
    pub fn hosting_of(&self, c: usize) -> Hosting {
        if self.components[c].host.is_some() {
            return Hosting::Processes;
        }
        self.components[c].hosting.unwrap_or(self.run.hosting)
    }

    /// The `[hosts.NAME]` component `c` runs on, `None` for this machine.
    pub fn host_of(&self, c: usize) -> Option<&HostSpec> {
        let name = self.components[c].host.as_deref()?;
        self.hosts.iter().find(|h| h.name == name)
    }

    /// Whether some component runs on another host.
    pub fn has_remote(&self) -> bool {
        self.components.iter().any(|c| c.host.is_some())
    }

    /// Whether every component runs inside the orchestrator.
    pub fn all_in_process(&self) -> bool {
        (0..self.components.len()).all(|c| self.hosting_of(c) == Hosting::InProcess)
    }

    /// The run's hosting as the summary names it: `processes`, `in-process`, or `mixed`
    /// when some components run in the orchestrator and the others in processes.
    pub fn hosting_name(&self) -> &'static str {
        let in_process = (0..self.components.len())
            .filter(|&c| self.hosting_of(c) == Hosting::InProcess)
            .count();
        match in_process {
            0 => Hosting::Processes.as_str(),
            n if n == self.components.len() => Hosting::InProcess.as_str(),
            _ => "mixed",
        }
    }
}

/// One axis of the grid: a state of the plant.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The state variable (`beta`, `gamma`).
    pub state: &'static str,
    /// Its derivative output (`beta_dot`, `gamma_dot`).
    pub rate: &'static str,
    pub from: f64,
    pub to: f64,
    pub spacing: f64,
    /// Distance to a stable equilibrium under which a trajectory counts as converged.
    pub tolerance: f64,
}

impl Axis {
    /// The grid values, `from` to `to` inclusive, computed from an integer counter.
    pub fn values(&self) -> Vec<f64> {
        (0..self.count())
            .map(|i| self.from + i as f64 * self.spacing)
            .collect()
    }

    /// How many grid values there are.
    pub fn count(&self) -> usize {
        ((self.to - self.from) / self.spacing).round() as usize + 1
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct PhasePlaneSpec {
    /// The component whose states are set (the plant).
    pub plant: usize,
    pub axes: [Axis; 2],
    /// Steps each trajectory runs (the horizon over the run's step size).
    pub steps: u64,
    /// Every how many steps a trajectory point is written.
    pub record_every: u64,
    /// Newton starts per axis (an evenly spaced grid over the axes' ranges).
    pub newton_grid: usize,
}

/// One variant: a name (its folder) and `key=value` overrides in TOML syntax, exactly as
/// `--set` takes them, and for a scaled sweep, the multiple its one scaled value is of a
/// measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    pub name: String,
    pub overrides: Vec<String>,
    pub scaled: Option<Scaled>,
    /// The study's parameters of the variant, `(key, value as TOML text)` in the sweep's
    /// key order: what a grid or sample set (the values drawn), for the results table.
    pub parameters: Vec<(String, String)>,
    /// Its values were drawn (`[sweep.sample]`), not chosen.
    pub drawn: bool,
}

/// A column of a sweep's results table (`[sweep.metrics]`): a name and what it measures
/// of each variant's run.
#[derive(Debug, Clone, PartialEq)]
pub struct Metric {
    pub name: String,
    pub expr: MetricExpr,
}

/// What a metric measures: a reduction of a logged signal, or a verdict's value.
#[derive(Debug, Clone, PartialEq)]
pub enum MetricExpr {
    /// `max|plant.beta|`, `mean plant.gamma`: the reduction of the signal over the run
    /// (of its magnitude with `| |`), in the log's (SI) unit.
    Signal {
        reduction: Reduction,
        magnitude: bool,
        signal: String,
    },
    /// `verdict.<name>`: the value the verdict measured.
    Verdict(String),
}

/// How a signal's samples become one number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reduction {
    Max,
    Min,
    Mean,
    Rms,
    Final,
}

/// A value of a variant that is a multiple of what another scenario measures.
#[derive(Debug, Clone, PartialEq)]
pub struct Scaled {
    /// The parameter set (`components.driver.amplitude`), SI.
    pub key: String,
    /// Its SI unit (the measurement's must be the same).
    pub unit: String,
    pub multiple: f64,
    pub measure: Measure,
    /// The largest value, SI.
    pub cap: Option<f64>,
}

/// A verdict of another scenario whose value a scaled sweep uses.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Measure {
    /// The config, as resolved against the file that names it.
    pub config: PathBuf,
    pub verdict: String,
}

impl Scaled {
    /// The value for a measurement.
    pub fn value(&self, measured: f64) -> f64 {
        let x = self.multiple * measured;
        match self.cap {
            Some(cap) if x.abs() > cap => cap.copysign(x),
            _ => x,
        }
    }
}

/// Default communication step [s] (the reference semantics' 1 ms).
pub const DEFAULT_STEP_SIZE: f64 = 1e-3;
/// Default longest wait for one answer of a component [s].
pub const DEFAULT_STEP_TIMEOUT: f64 = 2.0;
/// Default longest wait for the component processes to start [s].
pub const DEFAULT_STARTUP_TIMEOUT: f64 = 10.0;

/// The master's `SCHED_FIFO` priority under `realtime_priority = "auto"`: below the
/// interrupt threads of a PREEMPT_RT kernel (50), so that the timer and the disk the log
/// goes to are still served.
pub const DEFAULT_REALTIME_PRIORITY: u8 = 40;
