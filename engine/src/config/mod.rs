//! Scenario configs: loading (TOML with `extends`), validation against the component
//! descriptions, and the resolved [`Scenario`] the master runs.
//!
//! Validation reports every mistake it finds, each with file, line, column and key,
//! before anything is started.

mod components;
pub mod document;
pub mod error;
pub mod phase_plane;
pub mod sweep;
mod verdicts;
mod wiring;

use std::path::{Path, PathBuf};
use std::time::Duration;

use cosim::display::exact;
use cosim::{ModelDescription, Parameters};
use sha2::{Digest, Sha256};
use transport::{EventFlavor, WaitStrategy};

pub use document::{Document, Entry, Item, Node, Origin, Replaced, Sources, Table};
pub use error::{ConfigError, ConfigErrors};

use crate::master::plan::Plan;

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

/// Where an input's value comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InputSource {
    /// Output `output` of component `component`.
    Connected { component: usize, output: usize },
    /// A constant: the input's start value.
    Fixed(f64),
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
}

/// A logged signal: an output of a component.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Signal {
    pub component: usize,
    pub output: usize,
    /// `component.variable`.
    pub name: String,
    pub unit: String,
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
    pub phase_plane: Option<phase_plane::PhasePlaneSpec>,
    /// The variants of `[sweep]`, if any.
    pub sweep: Vec<sweep::Variant>,
    /// The criteria of `[verdicts.<name>]` that are enabled.
    pub verdicts: Vec<crate::verdicts::VerdictSpec>,
    /// `[log] format = ["csv", "mf4"]`: an MDF 4 copy of the log, `log.mf4`, beside
    /// `log.csv` (which is always written).
    pub log_mf4: bool,
    /// How long reading and validating it took, FMUs unpacked included (zero for a
    /// scenario made in code).
    pub load_time: std::time::Duration,
}

/// The run settings a command line may give (`--wait`, `--cpus`, `--realtime`,
/// `--overrun`, `--realtime-priority`, `--in-process`): laid over the config's `[run]` table as if it said
/// them, so that they are validated once, by the same code, with the same errors.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunFlags {
    pub wait: Option<String>,
    /// `0,1`, `auto` or `any`.
    pub cpus: Option<String>,
    pub realtime_factor: Option<f64>,
    pub overrun: Option<String>,
    /// `auto`, `off` or a priority.
    pub realtime_priority: Option<String>,
    pub in_process: bool,
    /// `--log-format csv,mf4`: the log's formats, as `[log] format`.
    pub log_format: Option<Vec<String>>,
}

impl RunFlags {
    fn apply(&self, document: &mut Document) -> Result<(), ConfigError> {
        let text = |s: &str| toml::Value::String(s.to_string()).to_string();
        if let Some(wait) = &self.wait {
            document.apply_setting("--wait", "run.wait", &text(wait))?;
        }
        if let Some(cpus) = &self.cpus {
            let numbers: Option<Vec<u64>> =
                cpus.split(',').map(|c| c.trim().parse().ok()).collect();
            let value = match numbers {
                Some(list) => toml::Value::Array(
                    list.into_iter()
                        .map(|c| toml::Value::Integer(c.min(i64::MAX as u64) as i64))
                        .collect(),
                )
                .to_string(),
                None => text(cpus),
            };
            document.apply_setting("--cpus", "run.cpus", &value)?;
        }
        if let Some(factor) = self.realtime_factor {
            let value = toml::Value::Float(factor).to_string();
            document.apply_setting("--realtime", "run.realtime_factor", &value)?;
        }
        if let Some(overrun) = &self.overrun {
            document.apply_setting("--overrun", "run.overrun", &text(overrun))?;
        }
        if let Some(priority) = &self.realtime_priority {
            let value = match priority.trim().parse::<i64>() {
                Ok(n) => toml::Value::Integer(n).to_string(),
                Err(_) => text(priority),
            };
            document.apply_setting("--realtime-priority", "run.realtime_priority", &value)?;
        }
        if self.in_process {
            document.apply_setting("--in-process", "run.hosting", &text("in-process"))?;
        }
        if let Some(formats) = &self.log_format {
            let value = toml::Value::Array(
                formats
                    .iter()
                    .map(|f| toml::Value::String(f.trim().to_string()))
                    .collect(),
            )
            .to_string();
            document.apply_setting("--log-format", "log.format", &value)?;
        }
        Ok(())
    }
}

impl Scenario {
    pub fn load(path: &Path) -> Result<Scenario, ConfigErrors> {
        Scenario::load_with(path, &[])
    }

    /// Loads with command-line overrides (`--set key=value`) laid over the config.
    pub fn load_with(path: &Path, overrides: &[String]) -> Result<Scenario, ConfigErrors> {
        Scenario::load_with_flags(path, overrides, &RunFlags::default())
    }

    /// Loads with `--set` overrides and the run flags of a command line laid over the
    /// config, in that order.
    pub fn load_with_flags(
        path: &Path,
        overrides: &[String],
        flags: &RunFlags,
    ) -> Result<Scenario, ConfigErrors> {
        let started = std::time::Instant::now();
        let mut document = Document::load(path)?;
        document.apply_overrides(overrides)?;
        flags.apply(&mut document)?;
        let scenario = Scenario::from_document(&document)?;
        Ok(Scenario {
            load_time: started.elapsed(),
            ..scenario
        })
    }

    pub fn from_document(document: &Document) -> Result<Scenario, ConfigErrors> {
        let mut cx = Context::new(&document.sources);
        let top_keys = [
            "run",
            "components",
            "connections",
            "log",
            "phase_plane",
            "sweep",
            "verdicts",
        ];
        cx.check_keys(&document.root, "", &top_keys);
        let run = cx.run_settings(document.root.get("run"));
        cx.check_replaced(&document.replaced);
        let mut components = components::read(&mut cx, document.root.get("components"));
        wiring::connect(&mut cx, document.root.get("connections"), &mut components);
        let logged = wiring::logged_signals(&mut cx, document.root.get("log"), &components);
        let log_mf4 = wiring::log_formats(&mut cx, document.root.get("log"));
        let plan = cx.finish_plan(&components);
        let step_size = run.as_ref().map(|r| r.step_size);
        let phase_plane = phase_plane::read(
            &mut cx,
            document.root.get("phase_plane"),
            &components,
            step_size,
        );
        let sweep = sweep::read(&mut cx, document.root.get("sweep"), &components);
        let verdicts = verdicts::read(
            &mut cx,
            document.root.get("verdicts"),
            &components,
            run.as_ref(),
        );
        if !cx.errors.is_empty() {
            return Err(ConfigErrors(cx.errors));
        }
        let (Some(run), Some(plan)) = (run, plan) else {
            return Err(ConfigErrors(cx.errors));
        };
        let components = components.into_iter().map(|c| c.spec).collect();
        Ok(Scenario {
            name: document
                .path
                .file_stem()
                .map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned()),
            path: document.path.clone(),
            config_hash: config_hash(&document.sources),
            run,
            components,
            plan,
            logged,
            phase_plane,
            sweep,
            verdicts,
            log_mf4,
            load_time: std::time::Duration::ZERO,
        })
    }
}

/// One component kind configured from `name=value` settings, as a
/// `[components.<name>]` table would configure it: each setting is a key of that table
/// in TOML syntax (`v_x_kph=50`, `'form="ramp"'`, `start.beta=0.1` for a start value),
/// converted to SI by the config's own rules and checked the same way, the component's
/// dry set-up included. `orchestrator export-fmu` fixes an FMU's settings with it.
///
/// Errors are one message per mistake, each naming the setting it is about.
pub fn component_settings(kind: &str, settings: &[String]) -> Result<ComponentSpec, Vec<String>> {
    if crate::kinds::find(kind).is_none() {
        return Err(vec![format!(
            "unknown component kind '{kind}'; known kinds: {}",
            crate::kinds::names().join(", ")
        )]);
    }
    const NAME: &str = "component";
    let prefix = format!("components.{NAME}.");
    let malformed: Vec<String> = settings
        .iter()
        .filter(|s| !s.contains('='))
        .map(|s| format!("--set '{s}' is not of the form name=value"))
        .collect();
    if !malformed.is_empty() {
        return Err(malformed);
    }
    let shown = |e: &ConfigError| -> String {
        let message = e.message.replace(&prefix, "");
        let index = e.location.as_ref().and_then(|at| {
            let file = at.file.to_string_lossy();
            file.strip_prefix("--set #")?.parse::<usize>().ok()
        });
        match index.and_then(|i| settings.get(i.wrapping_sub(1))) {
            Some(text) => format!("--set {text}: {message}"),
            None => message,
        }
    };
    let prepare = || -> Result<Document, ConfigError> {
        let mut document = Document::parse(Path::new("export"), "")?;
        let kind_text = toml::Value::String(kind.to_string()).to_string();
        document.apply_setting("kind", &format!("{prefix}kind"), &kind_text)?;
        let prefixed: Vec<String> = settings
            .iter()
            .map(|s| format!("{prefix}{}", s.trim_start()))
            .collect();
        document.apply_overrides(&prefixed)?;
        Ok(document)
    };
    let document = prepare().map_err(|e| vec![shown(&e)])?;
    let mut cx = Context::new(&document.sources);
    let mut components = components::read(&mut cx, document.root.get("components"));
    if !cx.errors.is_empty() {
        return Err(cx.errors.iter().map(shown).collect());
    }
    match components.pop() {
        Some(resolved) if components.is_empty() => Ok(resolved.spec),
        _ => Err(vec![format!(
            "settings of '{kind}' do not make one component"
        )]),
    }
}

fn config_hash(sources: &Sources) -> String {
    let mut hasher = Sha256::new();
    for (path, text) in sources.files() {
        hasher.update(path.file_name().map_or(&[][..], |n| n.as_encoded_bytes()));
        hasher.update([0]);
        hasher.update(text.as_bytes());
        hasher.update([0]);
    }
    hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Validation state: the sources for locations and the errors found so far.
pub struct Context<'a> {
    pub sources: &'a Sources,
    pub errors: Vec<ConfigError>,
    /// Each component's index by name, once they are read: every connection, verdict and
    /// reference looks a name up here, in constant time (a scan per lookup made a config
    /// of many components and connections quadratic).
    components: std::collections::HashMap<String, usize>,
}

impl<'a> Context<'a> {
    fn new(sources: &'a Sources) -> Self {
        Context {
            sources,
            errors: Vec::new(),
            components: std::collections::HashMap::new(),
        }
    }

    /// Indexes the components read, by name.
    pub fn index_components<'n>(&mut self, names: impl Iterator<Item = &'n str>) {
        self.components = names
            .enumerate()
            .map(|(i, name)| (name.to_string(), i))
            .collect();
    }

    /// The index of component `name`.
    pub fn component(&self, name: &str) -> Option<usize> {
        self.components.get(name).copied()
    }

    pub fn error(&mut self, origin: Origin, key: &str, message: impl Into<String>) {
        let e = self.sources.error(origin, key, message);
        self.errors.push(e);
    }

    /// Reports every key of `table` not in `allowed`.
    pub fn check_keys(&mut self, table: &Table, path: &str, allowed: &[&str]) {
        for entry in &table.entries {
            if !allowed.contains(&entry.key.as_str()) {
                let key = join(path, &entry.key);
                let message = format!("unknown key; expected one of: {}", allowed.join(", "));
                self.error(entry.key_origin, &key, message);
            }
        }
    }

    pub fn table<'t>(&mut self, entry: &'t Entry, key: &str) -> Option<&'t Table> {
        match &entry.item.node {
            Node::Table(t) => Some(t),
            other => {
                let message = format!("must be a table, not {}", other.kind());
                self.error(entry.item.origin, key, message);
                None
            }
        }
    }

    pub fn number(&mut self, item: &Item, key: &str) -> Option<f64> {
        match item.node {
            Node::Float(x) => Some(x),
            Node::Int(i) => Some(i as f64),
            ref other => {
                let message = format!("must be a number, not {}", other.kind());
                self.error(item.origin, key, message);
                None
            }
        }
    }

    pub fn string<'t>(&mut self, item: &'t Item, key: &str) -> Option<&'t str> {
        match &item.node {
            Node::Str(s) => Some(s),
            other => {
                let message = format!("must be a string, not {}", other.kind());
                self.error(item.origin, key, message);
                None
            }
        }
    }

    /// The existing regular file that key `name` of the component table `table` (at
    /// `path`, its entry `entry`) names, relative to the config file that names it; `missing` says
    /// how to give it when the key is absent. Also the key's origin, for later errors.
    pub fn required_file(
        &mut self,
        table: &Table,
        entry: &Entry,
        path: &str,
        name: &str,
        missing: &str,
    ) -> Option<(std::path::PathBuf, Origin)> {
        let key = join(path, name);
        let Some(file) = table.get(name) else {
            self.error(entry.key_origin, &key, missing);
            return None;
        };
        let text = self.string(&file.item, &key)?;
        let dir = self
            .sources
            .path(file.item.origin)
            .and_then(|p| p.parent())
            .unwrap_or(std::path::Path::new("."));
        let file_path = dir.join(text);
        // What it is, told without opening it (a FIFO would block).
        if let Err(e) = cosim::data_file::check(&file_path) {
            self.error(file.item.origin, &key, e.to_string());
            return None;
        }
        Some((file_path, file.item.origin))
    }

    fn run_settings(&mut self, entry: Option<&Entry>) -> Option<RunSettings> {
        let Some(entry) = entry else {
            self.errors.push(ConfigError::new(
                None,
                "run",
                "the [run] table is missing (it needs at least stop_time)",
            ));
            return None;
        };
        let table = self.table(entry, "run")?;
        self.check_keys(
            table,
            "run",
            &[
                "start_time",
                "stop_time",
                "step_size",
                "step_timeout",
                "startup_timeout",
                "hosting",
                "wait",
                "events",
                "cpus",
                "on_non_finite",
                "realtime_factor",
                "overrun",
                "realtime_priority",
            ],
        );
        let seconds = |cx: &mut Self, key: &str, default: Option<f64>| -> Option<(f64, Origin)> {
            match table.get(key) {
                Some(e) => cx
                    .number(&e.item, &join("run", key))
                    .map(|x| (x, e.item.origin)),
                None if default.is_some() => default.map(|d| (d, entry.key_origin)),
                None => {
                    cx.error(
                        entry.key_origin,
                        &join("run", key),
                        "is required (in seconds)",
                    );
                    None
                }
            }
        };
        let start = seconds(self, "start_time", Some(0.0));
        let stop = seconds(self, "stop_time", None);
        let step = seconds(self, "step_size", Some(DEFAULT_STEP_SIZE));
        let step_timeout = seconds(self, "step_timeout", Some(DEFAULT_STEP_TIMEOUT));
        let startup_timeout = seconds(self, "startup_timeout", Some(DEFAULT_STARTUP_TIMEOUT));
        let hosting = match table.get("hosting") {
            None => Some(Hosting::Processes),
            Some(e) => self.hosting(&e.item),
        };
        let wait = match table.get("wait") {
            None => Some(WaitStrategy::Blocking),
            Some(e) => self.wait_strategy(&e.item),
        };
        let events = match self.word(table, "run.events", "events", EVENTS) {
            Some(word) => word.map_or(Some(EventFlavor::default()), EventFlavor::parse),
            None => None,
        };
        let cpus = match table.get("cpus") {
            None => Some(CpuPlacement::Auto),
            Some(e) => self.cpu_placement(&e.item),
        };
        let on_non_finite =
            match self.word(table, "run.on_non_finite", "on_non_finite", ON_NON_FINITE) {
                Some(Some("continue")) => Some(NonFinitePolicy::Continue),
                Some(_) => Some(NonFinitePolicy::Stop),
                None => None,
            };
        let overrun = match self.word(table, "run.overrun", "overrun", OVERRUNS) {
            Some(Some("abort")) => Some(Overrun::Abort),
            Some(Some("skip")) => Some(Overrun::Skip),
            Some(_) => Some(Overrun::Warn),
            None => None,
        };
        let priority = self.realtime_priority(table, wait);
        let pacing = match table.get("realtime_factor") {
            None => {
                for key in ["overrun", "realtime_priority"] {
                    if let Some(e) = table.get(key) {
                        let message = "has no effect without realtime_factor (or --realtime)";
                        self.error(e.item.origin, &join("run", key), message);
                    }
                }
                Some(None)
            }
            Some(e) => match self.realtime_factor(&e.item) {
                Some(factor) => overrun.zip(priority).map(|(overrun, priority)| {
                    Some(Pacing {
                        factor,
                        overrun,
                        priority,
                    })
                }),
                None => None,
            },
        };
        let ((start, _), (stop, stop_at), (step, step_at)) = (start?, stop?, step?);
        let mut valid = true;
        if !(step.is_finite() && step > 0.0) {
            self.error(
                step_at,
                "run.step_size",
                format!("must be > 0 s, got {step}"),
            );
            valid = false;
        }
        if !(start.is_finite() && stop.is_finite() && stop > start) {
            self.error(
                stop_at,
                "run.stop_time",
                format!("must be after start_time ({start} s), got {stop}"),
            );
            valid = false;
        }
        let timeout = |cx: &mut Self, value: Option<(f64, Origin)>, key: &str| {
            let (x, at) = value?;
            if (MIN_TIMEOUT..=MAX_TIMEOUT).contains(&x) {
                Some(Duration::from_secs_f64(x))
            } else {
                cx.error(
                    at,
                    &join("run", key),
                    format!(
                        "must be between {MIN_TIMEOUT} and {MAX_TIMEOUT} s, got {}",
                        exact(x)
                    ),
                );
                None
            }
        };
        let step_timeout = timeout(self, step_timeout, "step_timeout");
        let startup_timeout = timeout(self, startup_timeout, "startup_timeout");
        if !valid {
            return None;
        }
        let count = (stop - start) / step;
        let steps = count.round();
        if count > MAX_STEPS {
            let message = format!(
                "the run ({} s to {} s) has {count:e} steps of {} s; at most {MAX_STEPS:e}",
                exact(start),
                exact(stop),
                exact(step)
            );
            self.error(stop_at, "run.stop_time", message);
            return None;
        }
        // t_k = t_0 + k·h must tell every step from the next in a double.
        if start.abs().max(stop.abs()) / step > MAX_TIME_PER_STEP {
            let message = format!(
                "a step of {} s is too small for times up to {} s: consecutive steps would round to the same time",
                exact(step),
                exact(start.abs().max(stop.abs()))
            );
            self.error(step_at, "run.step_size", message);
            return None;
        }
        if (count - steps).abs() > 1e-6 * count.max(1.0) || steps < 1.0 {
            let message = format!(
                "the run ({start} s to {stop} s) is not a whole number of steps of {step} s"
            );
            self.error(stop_at, "run.stop_time", message);
            return None;
        }
        if let Some(Some(p)) = &pacing {
            if step / p.factor > MAX_PACED_STEP {
                let message = format!(
                    "a step of {step} s at {} times real time lasts {} s; at most {MAX_PACED_STEP} s",
                    p.factor,
                    step / p.factor
                );
                self.error(stop_at, "run.realtime_factor", message);
                return None;
            }
        }
        Some(RunSettings {
            start_time: start,
            step_size: step,
            steps: steps as u64,
            step_timeout: step_timeout?,
            startup_timeout: startup_timeout?,
            hosting: hosting?,
            wait: wait?,
            events: events?,
            cpus: cpus?,
            on_non_finite: on_non_finite?,
            pacing: pacing?,
        })
    }

    /// `realtime_priority = "auto"`, `"off"` or a `SCHED_FIFO` priority; a priority needs
    /// `wait = "blocking"` (`wait` as read, if it could be).
    fn realtime_priority(
        &mut self,
        table: &Table,
        wait: Option<WaitStrategy>,
    ) -> Option<RealtimePriority> {
        const KEY: &str = "run.realtime_priority";
        let Some(e) = table.get("realtime_priority") else {
            return Some(RealtimePriority::Off);
        };
        let priority = match &e.item.node {
            Node::Str(s) if s == "auto" => RealtimePriority::Auto,
            Node::Str(s) if s == "off" => RealtimePriority::Off,
            Node::Int(n) if (MIN_REALTIME_PRIORITY..=MAX_REALTIME_PRIORITY).contains(n) => {
                RealtimePriority::Fifo(*n as u8)
            }
            _ => {
                let message = format!(
                    "must be \"auto\", \"off\" or a SCHED_FIFO priority from {MIN_REALTIME_PRIORITY} to {MAX_REALTIME_PRIORITY}"
                );
                self.error(e.item.origin, KEY, message);
                return None;
            }
        };
        if let (RealtimePriority::Fifo(_), Some(w)) = (priority, wait) {
            if w != WaitStrategy::Blocking {
                let message = format!(
                    "needs wait = \"blocking\": a process that polls ('{}') under SCHED_FIFO holds its CPU",
                    w.as_str()
                );
                self.error(e.item.origin, KEY, message);
                return None;
            }
        }
        Some(priority)
    }

    /// An optional word among `choices`: `Some(None)` when absent, `None` when wrong.
    fn word<'t>(
        &mut self,
        table: &'t Table,
        key: &str,
        name: &str,
        choices: &[&str],
    ) -> Option<Option<&'t str>> {
        let Some(e) = table.get(name) else {
            return Some(None);
        };
        self.choice(&e.item, key, choices).map(Some)
    }

    /// A word among `choices`.
    fn choice<'t>(&mut self, item: &'t Item, key: &str, choices: &[&str]) -> Option<&'t str> {
        let text = self.string(item, key)?;
        if choices.contains(&text) {
            Some(text)
        } else {
            let message = format!("'{text}' is not one of: {}", choices.join(", "));
            self.error(item.origin, key, message);
            None
        }
    }

    /// `run.hosting`.
    fn hosting(&mut self, item: &Item) -> Option<Hosting> {
        match self.string(item, "run.hosting")? {
            "processes" => Some(Hosting::Processes),
            "in-process" => Some(Hosting::InProcess),
            other => {
                let message =
                    format!("unknown hosting '{other}'; expected 'processes' or 'in-process'");
                self.error(item.origin, "run.hosting", message);
                None
            }
        }
    }

    /// `run.wait`.
    fn wait_strategy(&mut self, item: &Item) -> Option<WaitStrategy> {
        let text = self.string(item, "run.wait")?;
        WaitStrategy::parse(text).or_else(|| {
            let message =
                format!("unknown wait strategy '{text}'; expected 'blocking', 'yield' or 'spin'");
            self.error(item.origin, "run.wait", message);
            None
        })
    }

    /// `run.realtime_factor`.
    fn realtime_factor(&mut self, item: &Item) -> Option<f64> {
        let f = self.number(item, "run.realtime_factor")?;
        if (MIN_REALTIME_FACTOR..=MAX_REALTIME_FACTOR).contains(&f) {
            return Some(f);
        }
        self.error(
            item.origin,
            "run.realtime_factor",
            format!(
                "must be between {MIN_REALTIME_FACTOR:e} and {MAX_REALTIME_FACTOR:e} (simulated seconds per wall-clock second), got {}",
                exact(f)
            ),
        );
        None
    }

    /// The config's values a command line replaced are checked as if they stood, by the
    /// same code: a config whose `hosting` is wrong is wrong whatever flag runs it, so
    /// that `check` and a run with `--in-process` agree. Only values valid or not by
    /// themselves are: `cpus` is left out (a placement valid on one machine may not be
    /// on another, and `--cpus` is how a run moves it), as is `realtime_priority` (which
    /// depends on `wait`).
    fn check_replaced(&mut self, replaced: &[Replaced]) {
        for r in replaced {
            let before = self.errors.len();
            match r.key.as_str() {
                "run.hosting" => {
                    self.hosting(&r.item);
                }
                "run.wait" => {
                    self.wait_strategy(&r.item);
                }
                "run.events" => {
                    self.choice(&r.item, "run.events", EVENTS);
                }
                "run.on_non_finite" => {
                    self.choice(&r.item, "run.on_non_finite", ON_NON_FINITE);
                }
                "run.overrun" => {
                    self.choice(&r.item, "run.overrun", OVERRUNS);
                }
                "run.realtime_factor" => {
                    self.realtime_factor(&r.item);
                }
                "log.format" => {
                    wiring::format_list(self, &r.item);
                }
                _ => {}
            }
            for e in &mut self.errors[before..] {
                e.message.push_str(&format!(
                    " (the config's own value, which {} replaces)",
                    r.by
                ));
            }
        }
    }

    /// `cpus = [0, 1]` (indices of CPUs this process may use), `"auto"` or `"any"`.
    fn cpu_placement(&mut self, item: &Item) -> Option<CpuPlacement> {
        let allowed = usable_cpus();
        let wrong = |cx: &mut Self, origin| {
            let message = format!(
                "must be \"auto\", \"any\" or a list of CPU numbers this process may use: {allowed:?}"
            );
            cx.error(origin, "run.cpus", message);
            None
        };
        let items = match &item.node {
            Node::Str(s) if s == "auto" => return Some(CpuPlacement::Auto),
            Node::Str(s) if s == "any" => return Some(CpuPlacement::Any),
            Node::Array(items) if !items.is_empty() => items,
            _ => return wrong(self, item.origin),
        };
        let mut cpus = Vec::new();
        for i in items {
            match i.node {
                Node::Int(n) if n >= 0 && allowed.contains(&(n as usize)) => cpus.push(n as usize),
                _ => return wrong(self, i.origin),
            }
        }
        Some(CpuPlacement::Cpus(cpus))
    }

    fn finish_plan(&mut self, components: &[components::Resolved]) -> Option<Plan> {
        let timings: Vec<_> = components
            .iter()
            .map(|c| c.spec.description.timing)
            .collect();
        let inputs: Vec<_> = components.iter().map(|c| c.spec.inputs.clone()).collect();
        match Plan::new(&timings, &inputs) {
            Ok(plan) => Some(plan),
            Err(cycle) => {
                let names: Vec<_> = cycle
                    .iter()
                    .map(|&i| components[i].spec.name.as_str())
                    .collect();
                let origin = components[cycle[0]].origin;
                let message = format!(
                    "algebraic loop: the discrete components {} feed each other within one step",
                    names.join(" -> ")
                );
                self.error(origin, "connections", message);
                None
            }
        }
    }
}

/// The CPUs this process may run on (its affinity mask).
pub fn usable_cpus() -> Vec<usize> {
    match nix::sched::sched_getaffinity(nix::unistd::Pid::from_raw(0)) {
        Ok(set) => (0..nix::sched::CpuSet::count())
            .filter(|&c| set.is_set(c).unwrap_or(false))
            .collect(),
        Err(_) => (0..std::thread::available_parallelism().map_or(1, |n| n.get())).collect(),
    }
}

const EVENTS: &[&str] = &["semaphore", "datagram"];
const ON_NON_FINITE: &[&str] = &["stop", "continue"];
const OVERRUNS: &[&str] = &["warn", "abort", "skip"];

/// The most steps a run may have: at a microsecond each, eleven days.
const MAX_STEPS: f64 = 1e12;
/// The largest |t| / h: beyond it, consecutive step times round to the same double
/// (whose precision is 2^-52 ≈ 2.2e-16 relative), with a margin.
const MAX_TIME_PER_STEP: f64 = 1e15;
/// Pacing factors a run may be given, and the longest wall-clock step pacing may ask for [s].
const MIN_REALTIME_FACTOR: f64 = 1e-6;
const MAX_REALTIME_FACTOR: f64 = 1e6;
const MAX_PACED_STEP: f64 = 3600.0;
/// `SCHED_FIFO` priorities a run may ask for: the components run one below the master,
/// and 99 is left to the kernel's own watchdog threads.
const MIN_REALTIME_PRIORITY: i64 = 2;
const MAX_REALTIME_PRIORITY: i64 = 98;
/// The master's `SCHED_FIFO` priority under `realtime_priority = "auto"`: below the
/// interrupt threads of a PREEMPT_RT kernel (50), so that the timer and the disk the log
/// goes to are still served.
pub const DEFAULT_REALTIME_PRIORITY: u8 = 40;
/// Timeouts a run may be given [s]: a millisecond to a day.
const MIN_TIMEOUT: f64 = 1e-3;
const MAX_TIMEOUT: f64 = 86_400.0;

/// Default communication step [s] (the reference semantics' 1 ms).
pub const DEFAULT_STEP_SIZE: f64 = 1e-3;
/// Default longest wait for one answer of a component [s].
pub const DEFAULT_STEP_TIMEOUT: f64 = 2.0;
/// Default longest wait for the component processes to start [s].
pub const DEFAULT_STARTUP_TIMEOUT: f64 = 10.0;

/// The most names a message lists; the rest are counted.
const LISTED_NAMES: usize = 20;

/// `a, b, c` — or the first [`LISTED_NAMES`] and how many more, so that a message about
/// one of thousands of names stays a line.
pub(crate) fn listed<'n>(names: impl ExactSizeIterator<Item = &'n str>) -> String {
    let count = names.len();
    let mut text = names.take(LISTED_NAMES).collect::<Vec<_>>().join(", ");
    if count > LISTED_NAMES {
        text.push_str(&format!(", … ({count} in all)"));
    }
    text
}

pub(crate) fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}
