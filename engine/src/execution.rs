//! One run of a scenario, end to end: run folder, hosting, master clock, log, summary.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering as AtomicOrdering};
use std::sync::{Arc, Mutex, OnceLock};

use crate::run_dir::{COMPONENTS_FOLDER, LOG_FILE, MF4_FILE, SUMMARY_FILE, TIMING_FILE};
use crate::summary::{ComponentSummary, EndedBy, RealtimeSummary, Summary, SummaryFile};
use hosting::calls::{Call, Calls};
use hosting::latency::LatencyRecorder;
use hosting::phases::{self, Phases};
use hosting::realtime;
use hosting::signals;
use hosting::start::{start_components, StartWith};
use hosting::{Backend, Fault, Placement};
use master::pacing;
use master::timing::{SlackPercentiles, WorstStep};
use master::{self, ObserverError, Outcome, StepObserver, Stop};
use observers::csv_log::CsvLog;
use observers::verdicts::{Outcome as Verdict, RunEnd, VerdictObserver};
use scenario::{inputs_file, params_file};
use scenario::{CpuPlacement, Hosting, Scenario};

#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// What to do when the named run folder holds files already.
    pub existing: crate::run_dir::Existing,
    /// The run folder; by default a new one under `runs/`.
    pub out_dir: Option<PathBuf>,
    /// Told how many steps are done, from the master's thread, at most ten times a second
    /// (a progress bar), and once at the last step (so that a bar ends at its total).
    pub progress: Option<Progress>,
    /// The bench's version and commit, for the header of log.mf4 (empty: "unknown").
    pub bench: BenchIdentity,
    /// One more observer, told each step after the log and the verdicts (a live view);
    /// the run takes it.
    pub watcher: Option<Watcher>,
    /// The handle that steers the run (pause, step, overrides, stop) and reads its
    /// status from other threads; `None`: the run goes its own way.
    pub control: Option<master::RunControl>,
}

/// An observer a caller adds to a run (see [`RunOptions::watcher`]). It runs on the
/// master's thread, so it must not wait for anything.
#[derive(Clone)]
pub struct Watcher(pub Arc<Mutex<Option<Box<dyn StepObserver + Send>>>>);

impl Watcher {
    pub fn new(observer: Box<dyn StepObserver + Send>) -> Watcher {
        Watcher(Arc::new(Mutex::new(Some(observer))))
    }
}

impl std::fmt::Debug for Watcher {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Watcher")
    }
}

/// Which build of the bench ran: the command line's version and commit.
#[derive(Debug, Clone, Default)]
pub struct BenchIdentity {
    pub version: String,
    pub commit: String,
}

/// The file of `[log.groups.NAME]`, beside log.csv.
pub fn group_log_file(name: &str) -> String {
    format!("log-{name}.csv")
}

/// What is told the steps done as a run goes: `(step, steps planned)`.
#[derive(Clone)]
pub struct Progress(pub std::sync::Arc<dyn Fn(u64, u64) + Send + Sync>);

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Progress")
    }
}

/// Calls a [`Progress`] at most every [`Ticker::INTERVAL`]: it reads the clock (a vDSO
/// call, no system call) once every [`Ticker::EVERY`] steps only.
struct Ticker {
    progress: Progress,
    planned: u64,
    last: std::time::Instant,
}

impl Ticker {
    const EVERY: u64 = 64;
    const INTERVAL: std::time::Duration = std::time::Duration::from_millis(100);

    fn new(progress: Progress, planned: u64) -> Ticker {
        Ticker {
            progress,
            planned,
            last: std::time::Instant::now(),
        }
    }

    /// `step` is the instant `k` just observed: `k` steps done of `planned`. The last
    /// one is always told, so that a bar ends at its total (`planned` of `planned`).
    fn step(&mut self, step: u64) {
        if step >= self.planned {
            (self.progress.0)(step, self.planned);
            return;
        }
        if !step.is_multiple_of(Self::EVERY) {
            return;
        }
        let now = std::time::Instant::now();
        if now.duration_since(self.last) >= Self::INTERVAL {
            self.last = now;
            (self.progress.0)(step, self.planned);
        }
    }
}

/// How a run ended, for the exit code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    Completed,
    Failed,
    /// Stopped by a signal (its number).
    Interrupted(i32),
    /// The log could not be written; the summary says how far it got.
    ResultsLost,
}

impl Ending {
    fn of(stop: Option<&Stop>) -> Ending {
        match stop {
            None => Ending::Completed,
            Some(Stop::Interrupted { .. }) => Ending::Interrupted(signals::received().unwrap_or(2)),
            // Stopped by its user: told as a Ctrl-C is.
            Some(Stop::Stopped { .. }) => Ending::Interrupted(2),
            Some(Stop::Observer { .. }) | Some(Stop::Unwritable { .. }) => Ending::ResultsLost,
            // A component whose files could not be written: the results are lost.
            Some(Stop::Failed { faults, .. })
                if !faults.is_empty()
                    && faults
                        .iter()
                        .all(|f| f.kind == hosting::FaultKind::Unwritable) =>
            {
                Ending::ResultsLost
            }
            Some(Stop::Failed { .. }) => Ending::Failed,
        }
    }

    /// The process's exit code for a run that ended so (a completed run whose verdicts
    /// failed gets [`exit::VERDICT`] from the caller, which judges them).
    pub fn exit_code(self) -> i32 {
        match self {
            Ending::Completed => exit::COMPLETED,
            Ending::Failed => exit::FAILED,
            Ending::Interrupted(signal) => exit::signalled(signal),
            Ending::ResultsLost => exit::IO,
        }
    }
}

/// The exit codes of the bench's commands, and of a variant's process
/// ([`crate::variant_process`]).
pub mod exit {
    /// The run completed (and its verdicts passed).
    pub const COMPLETED: i32 = 0;
    /// It failed: a component failed, died or timed out.
    pub const FAILED: i32 = 1;
    /// The config or the command line is wrong: nothing was started.
    pub const CONFIG: i32 = 2;
    /// The results could not be written.
    pub const IO: i32 = 3;
    /// The run completed, but a verdict failed unexpectedly or passed where it was
    /// expected to fail (or `test` found such a case, or a replay differs): not a crashed
    /// run. A failure the config expects (`expect = "fail"`) does not give it.
    pub const VERDICT: i32 = 4;

    /// Stopped by signal `signal` (130 for Ctrl-C, 143 for SIGTERM).
    pub fn signalled(signal: i32) -> i32 {
        128 + signal
    }
}

/// Loads the scenario a run command runs, with the signal handlers installed first (a
/// signal while it loads — an FMU can take seconds to unpack — ends the command as one
/// during the run does). Every config error is printed; `Err` is the exit code.
pub fn load_to_run(
    config: &Path,
    overrides: &[String],
    flags: &scenario::RunFlags,
) -> Result<Scenario, i32> {
    signals::install();
    let scenario = Scenario::load_with_flags(config, overrides, flags)
        .map_err(|errors| eprintln!("{errors}"))
        .ok();
    if let Some(signal) = signals::received() {
        eprintln!("interrupted while reading the config: nothing was run");
        return Err(exit::signalled(signal));
    }
    scenario.ok_or(exit::CONFIG)
}

/// What a run command tells of a run [`execute`] ended — its summary and verdicts unless
/// `quiet`, then the real-time privileges not granted, its error, the verdicts failed and
/// its folder — and its exit code.
pub fn conclude(report: Result<RunReport, ExecuteError>, quiet: bool) -> i32 {
    let report = match report {
        Ok(r) => r,
        Err(e) if e.folder_in_use() => {
            eprintln!("error: --out {e}");
            return exit::CONFIG;
        }
        Err(e) => {
            eprintln!("error: cannot write the results: {e}");
            return exit::IO;
        }
    };
    if !quiet {
        print!("{}", report.summary.text());
        print!(
            "{}",
            observers::verdicts::outcome::table(&report.summary.verdicts)
        );
    }
    // What real-time privileges were not granted, and how to grant them: said once.
    for note in report
        .summary
        .realtime
        .iter()
        .flat_map(|r| &r.privileges.not_granted)
    {
        eprintln!("warning: {note}");
    }
    if let Some(error) = &report.summary.error {
        eprintln!("error: {error}");
    }
    let verdicts = &report.summary.verdicts;
    let named = |pick: fn(&Verdict) -> bool| -> Vec<&str> {
        verdicts
            .iter()
            .filter(|v| pick(v))
            .map(|v| v.name.as_str())
            .collect()
    };
    // An expected failure does not fail the run; a verdict that passes where it was
    // expected to fail does.
    let failed = named(Verdict::unexpected_failure);
    let unexpected_passes = named(Verdict::unexpected_pass);
    let expected = named(Verdict::expected_failure);
    if !failed.is_empty() {
        eprintln!("verdicts failed: {}", failed.join(", "));
    }
    if !unexpected_passes.is_empty() {
        eprintln!(
            "verdicts passed that were expected to fail: {}",
            unexpected_passes.join(", ")
        );
    }
    if !expected.is_empty() && failed.is_empty() && unexpected_passes.is_empty() {
        println!(
            "verdicts failed as expected (by design): {}; the run passes",
            expected.join(", ")
        );
    }
    let failed = [failed, unexpected_passes].concat();
    println!("results: {}", report.run_dir.display());
    match report.ending {
        Ending::Completed if !failed.is_empty() => exit::VERDICT,
        ending => ending.exit_code(),
    }
}

/// Why a run could not be given its results folder or its summary: nothing was run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExecuteError {
    /// The folder could not be made (or, named with `--out`, holds files already).
    #[error(transparent)]
    RunFolder(#[from] crate::run_dir::RunDirError),
    /// Its summary's room could not be reserved.
    #[error("{}: {source}", path.display())]
    SummaryFile {
        path: PathBuf,
        source: std::io::Error,
    },
}

impl ExecuteError {
    /// Whether the folder named holds files already: the command line's mistake.
    pub fn folder_in_use(&self) -> bool {
        matches!(
            self,
            ExecuteError::RunFolder(crate::run_dir::RunDirError::NotEmpty { .. })
        )
    }
}

pub struct RunReport {
    pub run_dir: PathBuf,
    pub summary: Summary,
    pub ending: Ending,
    /// Every step's exchange time, for a caller that merges several runs' (the bench).
    pub step_latency: LatencyRecorder,
    /// Per other host, the network part of its hand-offs and zenoh's floor (the bench).
    pub network: Vec<hosting::remote::NetworkFigures>,
}

/// Runs a validated scenario. Fails only when the run folder cannot be written; every
/// failure of the run itself is in the report.
pub fn execute(scenario: &Scenario, options: &RunOptions) -> Result<RunReport, ExecuteError> {
    let unpack: std::time::Duration = scenario
        .components
        .iter()
        .map(|c| c.kind.unpack_time())
        .sum();
    let mut phases = Phases {
        validation_s: phases::seconds(scenario.load_time.saturating_sub(unpack)),
        unpack_s: phases::seconds(unpack),
        ..Phases::default()
    };
    let run_dir =
        crate::run_dir::create_with(options.out_dir.as_deref(), &scenario.name, options.existing)?;
    // From here on every way the run ends is told in its summary, a crash too.
    let summary_path = run_dir.join(SUMMARY_FILE);
    let summary_file = SummaryFile::reserve(&summary_path, &scenario.name).map_err(|source| {
        ExecuteError::SummaryFile {
            path: summary_path.clone(),
            source,
        }
    })?;
    signals::arm_crash_summary(
        summary_file.fd(),
        |signal| crash_summary(scenario, signal),
        |signal| {
            format!(
                "error: {}\nresults: {}",
                crash_error(signal),
                run_dir.display()
            )
        },
    );
    let (cpus, chosen_by) = resolve_cpus(scenario);
    let explicit = matches!(scenario.run.cpus, CpuPlacement::Cpus(_));
    // An explicit CPU list pins every thread of the run, the log writer's too; the
    // automatic choice leaves the writer free to run beside the step chain.
    if explicit {
        if let Err(e) = pin(&cpus) {
            return Ok(ended_before_start(
                scenario,
                run_dir,
                summary_file,
                not_started(e),
                phases,
            ));
        }
    }
    let start_ns = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    let started = CsvLog::create(
        &run_dir.join(LOG_FILE),
        &scenario.logged,
        scenario.log_every,
    )
    .and_then(|log| {
        let groups = scenario
            .log_groups
            .iter()
            .map(|g| CsvLog::create(&run_dir.join(group_log_file(&g.name)), &g.signals, g.every))
            .collect::<std::io::Result<Vec<_>>>()?;
        inputs_file::write_all(scenario, &run_dir.join(COMPONENTS_FOLDER))?;
        if scenario.all_in_process() {
            write_parameter_records(scenario, &run_dir)?;
        }
        let may_override = options.control.is_some() || !scenario.overrides.is_empty();
        let overrides = may_override
            .then(|| OverridesFile::create(&run_dir.join(scenario::run_folder::OVERRIDES_FILE)))
            .transpose()?;
        Ok((log, groups, overrides))
    });
    let (log, groups, overrides) = match started {
        Ok(logs) => logs,
        Err(e) => {
            let stop = Stop::Unwritable {
                error: e.to_string(),
            };
            return Ok(ended_before_start(
                scenario,
                run_dir,
                summary_file,
                stop,
                phases,
            ));
        }
    };
    // Behind a lock: an in-process run whose component call hangs is ended by its
    // watchdog thread, which then writes what the master's thread cannot.
    let observed = Mutex::new(Some(Observers {
        log,
        groups,
        verdicts: VerdictObserver::new(&scenario.verdicts),
        progress: options
            .progress
            .clone()
            .map(|p| Ticker::new(p, scenario.run.steps)),
        watcher: options.watcher.as_ref().and_then(|w| lock(&w.0).take()),
        overrides,
    }));
    let summary_file = Mutex::new(Some(summary_file));
    let mut observers = Locked(&observed);
    if !explicit && !scenario.all_in_process() {
        if let Err(e) = pin(&cpus) {
            drop(taken(&observed));
            let summary_file = taken(&summary_file).expect("the run's summary file");
            return Ok(ended_before_start(
                scenario,
                run_dir,
                summary_file,
                not_started(e),
                phases,
            ));
        }
    }
    // The master's priority, if the run asks for one; its components get one less where
    // the master got its own.
    let priority = scenario
        .run
        .pacing
        .and_then(|p| p.priority.requested(scenario.run.wait));
    // The master takes its priority before it starts any component and keeps it until
    // every component is reaped, so that it always outranks them: a component spinning
    // at its priority cannot keep the master from timing it out and killing it.
    let processes = !scenario.all_in_process();
    let entered = priority.map(|p| realtime::Entered::new(p, processes));
    let privileges = entered.as_ref().map(|e| e.privileges.clone());
    let component_realtime = hosting::spawn::Realtime {
        priority: privileges.as_ref().and_then(|p| p.component_priority),
        lock_memory: priority.is_some(),
    };
    // Every call of a component inside the orchestrator is watched: one that never
    // returns is ended at its timeout by the watchdog of calls.
    let calls = Arc::new(Calls::default());
    let done = AtomicBool::new(false);
    let prefix = OnceLock::new();
    let abandoned = Abandoned {
        scenario,
        run_dir: &run_dir,
        observed: &observed,
        summary_file: &summary_file,
        privileges: privileges.clone(),
        prefix: &prefix,
    };
    let start_with = StartWith {
        run_dir: &run_dir,
        cpus: &cpus,
        cpus_chosen_by: chosen_by,
        realtime: component_realtime,
        controlled: options.control.is_some(),
        calls: calls.clone(),
        prefix: &prefix,
    };
    let in_orchestrator =
        (0..scenario.components.len()).any(|c| scenario.hosting_of(c) == Hosting::InProcess);
    let (outcome, hosted, late_faults) = std::thread::scope(|scope| {
        let watchdog = in_orchestrator
            .then(|| scope.spawn(|| watch_calls(scenario, &calls, &done, &abandoned)));
        let backend = start_components(scenario, &start_with, &mut phases);
        let result = host_and_run(
            scenario,
            &mut observers,
            backend,
            privileges.clone(),
            &mut phases,
            options.control.as_ref(),
        );
        done.store(true, AtomicOrdering::Relaxed);
        if let Some(watchdog) = watchdog {
            watchdog.thread().unpark();
        }
        result
    });
    drop(entered);
    let results_started = std::time::Instant::now();
    let Observers {
        log,
        groups,
        verdicts,
        ..
    } = taken(&observed).expect("the run's observers");
    let summary_file = taken(&summary_file).expect("the run's summary file");
    let closed = log.close();
    let (rows, log_rows, mut log_error) = (closed.steps, closed.rows, closed.error);
    for group in groups {
        let closed = group.close();
        if log_error.is_none() {
            log_error = closed.error;
        }
    }
    if scenario.log_mf4 && log_error.is_none() {
        // The MDF 4 copy, streamed from the CSVs (which it does not change).
        if let Err(e) = write_mf4(scenario, &run_dir, &options.bench, start_ns) {
            log_error = Some(ObserverError::Mdf4 {
                reason: e.to_string(),
            });
        }
    }
    if let (Some(record), None) = (&outcome.pacing, &log_error) {
        if let Err(e) = record.write_series(&run_dir.join(TIMING_FILE)) {
            log_error = Some(ObserverError::Timing {
                reason: e.to_string(),
            });
        }
    }
    // A run that could have overrides lists those applied (none: the header alone).
    let may_override = options.control.is_some() || !scenario.overrides.is_empty();
    if may_override && log_error.is_none() {
        if let Err(e) = write_overrides(scenario, &outcome.overrides, &run_dir) {
            log_error = Some(ObserverError::Overrides {
                reason: e.to_string(),
            });
        }
    }
    phases.results_s = phases::seconds(results_started.elapsed());
    let mut stop = outcome.stop.clone();
    if let (Some(error), None | Some(Stop::Observer { .. })) = (&log_error, &stop) {
        let step = rows.saturating_sub(1);
        stop = Some(Stop::Observer {
            step,
            time: scenario.run.time(step),
            error: error.clone(),
        });
    }
    if stop.is_none() && !late_faults.is_empty() {
        stop = Some(Stop::Failed {
            step: Some(scenario.run.steps),
            time: scenario.run.time(scenario.run.steps),
            faults: late_faults,
        });
    }
    let mut ending = Ending::of(stop.as_ref());
    let mut summary = summarize(scenario, &outcome, rows, stop.as_ref(), &hosted);
    summary.log_rows = log_rows;
    summary.phases = phases;
    summary.verdicts = verdicts.finish(RunEnd {
        completed: stop.is_none(),
        // A run a component ended early ends there, as planned.
        planned_end: outcome
            .ended
            .as_ref()
            .map_or(scenario.run.time(scenario.run.steps), |e| e.last_logged),
    });
    if let Some(control) = &options.control {
        let verdicts = summary
            .verdicts
            .iter()
            .map(|v| (v.name.clone(), v.result_text()))
            .collect();
        control.finish(verdicts, run_dir.display().to_string());
    }
    if let Err(why) = summary_file.write(&summary) {
        // Told on the terminal with the run's own error, if it had one.
        summary.error = Some(match summary.error.take() {
            Some(error) => format!("{error}; then {why}"),
            None => why.to_string(),
        });
        if ending == Ending::Completed {
            ending = Ending::ResultsLost;
        }
    }
    Ok(RunReport {
        run_dir,
        summary,
        ending,
        step_latency: outcome.step_latency,
        network: hosted.network,
    })
}

/// Why the orchestrator crashed with `signal`, as its summary and stderr say it.
fn crash_error(signal: &str) -> String {
    format!(
        "the orchestrator crashed with {signal} during the run: the shared memory of the run was altered or removed (by another process of this user?), or this is a bug; the log holds the steps written before"
    )
}

/// The summary a crash leaves: what is known before the run, and why it ended.
fn crash_summary(scenario: &Scenario, signal: &str) -> String {
    let summary = serde_json::json!({
        "scenario": scenario.name,
        "config_file": scenario.path.display().to_string(),
        "config_hash": scenario.config_hash,
        "hosting": scenario.hosting_name(),
        "status": "failed",
        "error": crash_error(signal),
        "crashed_with": signal,
        "log_file": LOG_FILE,
    });
    serde_json::to_string_pretty(&summary).expect("a summary serializes") + "\n"
}

/// The stop of a run that could not be set up for a reason of the machine's (CPUs to pin
/// to).
fn not_started(e: std::io::Error) -> Stop {
    Stop::Failed {
        step: None,
        time: 0.0,
        faults: vec![Fault {
            component: "orchestrator".into(),
            kind: hosting::FaultKind::Transport,
            detail: e.to_string(),
        }],
    }
}

/// The report of a run that ended before it started (its log or its components' files
/// could not be written, its CPUs not pinned to), its summary written in the room
/// reserved for it.
fn ended_before_start(
    scenario: &Scenario,
    run_dir: PathBuf,
    summary_file: SummaryFile,
    stop: Stop,
    phases: Phases,
) -> RunReport {
    let hosted = Hosted {
        pids: Vec::new(),
        compute: Vec::new(),
        placement: Placement::default(),
        network: Vec::new(),
        privileges: None,
    };
    let outcome = Outcome::new(Some(stop.clone()));
    let mut summary = summarize(scenario, &outcome, 0, Some(&stop), &hosted);
    summary.phases = phases;
    if let Err(why) = summary_file.write(&summary) {
        summary.error = Some(format!("{stop}; then {why}"));
    }
    RunReport {
        run_dir,
        summary,
        ending: Ending::of(Some(&stop)),
        step_latency: outcome.step_latency,
        network: Vec::new(),
    }
}

/// The CPUs of the run and why: the list the config gives, none for `any`, and for
/// `auto` (process hosting) one CPU that no other program's real-time task holds (on such
/// a CPU the run would get nothing), the one the orchestrator runs on if it can.
fn resolve_cpus(scenario: &Scenario) -> (Vec<usize>, &'static str) {
    match &scenario.run.cpus {
        CpuPlacement::Cpus(cpus) => (cpus.clone(), "the config"),
        CpuPlacement::Any => (Vec::new(), "the OS (cpus = \"any\")"),
        CpuPlacement::Auto if scenario.all_in_process() => (Vec::new(), "the OS (one process)"),
        CpuPlacement::Auto => {
            let usable = scenario::usable_cpus();
            let held = hosting::rt_tasks::held_cpus();
            let free: Vec<usize> = usable
                .iter()
                .copied()
                .filter(|c| !held.contains(c))
                .collect();
            let here = nix::sched::sched_getcpu().ok().filter(|c| free.contains(c));
            let choice = here
                .or_else(|| free.first().copied())
                .or_else(|| usable.first().copied());
            match choice {
                Some(cpu) => (vec![cpu], "auto: one CPU for the whole lockstep chain"),
                None => (Vec::new(), "the OS (no usable CPU found)"),
            }
        }
    }
}

/// What the hosting left besides the outcome: process ids, compute times, placement,
/// and the real-time privileges the master got.
struct Hosted {
    pids: Vec<Option<u32>>,
    compute: Vec<LatencyRecorder>,
    placement: Placement,
    privileges: Option<realtime::Privileges>,
    /// Per other host, the network part of its hand-offs.
    network: Vec<hosting::remote::NetworkFigures>,
}

/// Runs the master over a backend that could be set up, and shuts it down; `privileges`
/// are what the master was granted, for the summary.
fn host_and_run(
    scenario: &Scenario,
    log: &mut dyn StepObserver,
    backend: Result<Box<dyn Backend>, Vec<Fault>>,
    privileges: Option<realtime::Privileges>,
    phases: &mut Phases,
    control: Option<&master::RunControl>,
) -> (Outcome, Hosted, Vec<Fault>) {
    let mut backend = match backend {
        Ok(b) => b,
        Err(faults) => {
            let outcome = Outcome::new(Some(Stop::from_start_up(
                scenario.run.start_time,
                faults,
                signals::interrupted(),
            )));
            let hosted = Hosted {
                pids: Vec::new(),
                compute: Vec::new(),
                placement: Placement::default(),
                network: Vec::new(),
                privileges,
            };
            return (outcome, hosted, Vec::new());
        }
    };
    let outcome = phases::timed(&mut phases.stepping_s, || {
        master::run_with(
            scenario,
            backend.as_mut(),
            log,
            &signals::interrupted,
            control,
        )
    });
    let shutdown_started = std::time::Instant::now();
    let faults = backend.shutdown();
    let hosted = Hosted {
        pids: backend.pids(),
        compute: backend.compute_times().to_vec(),
        placement: backend.placement(),
        network: backend.network(),
        privileges,
    };
    // Its ports and node go with it.
    drop(backend);
    phases.shutdown_s += phases::seconds(shutdown_started.elapsed());
    (outcome, hosted, faults)
}

/// Pins the orchestrator's thread to `cpus`; the error says so.
fn pin(cpus: &[usize]) -> std::io::Result<()> {
    hosting::processes::pin_current_thread(cpus).map_err(|e| {
        let e = std::io::Error::from(e);
        std::io::Error::new(
            e.kind(),
            format!("cannot pin the run to CPUs {cpus:?}: {e}"),
        )
    })
}

/// `overrides.csv`: every override applied, at its step and grid time.
fn write_overrides(
    scenario: &Scenario,
    applied: &[scenario::overrides::Override],
    run_dir: &Path,
) -> std::io::Result<()> {
    let path = run_dir.join(scenario::run_folder::OVERRIDES_FILE);
    let mut text = String::from(scenario::overrides::CSV_HEADER);
    text.push('\n');
    for o in applied {
        text.push_str(&o.csv_line(scenario.run.time(o.step)));
        text.push('\n');
    }
    std::fs::write(&path, text)
        .map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", path.display())))
}

fn write_parameter_records(scenario: &Scenario, run_dir: &Path) -> std::io::Result<()> {
    let named = |path: &Path| {
        let shown = path.display().to_string();
        move |e: std::io::Error| std::io::Error::new(e.kind(), format!("{shown}: {e}"))
    };
    let dir = run_dir.join(COMPONENTS_FOLDER);
    std::fs::create_dir_all(&dir).map_err(named(&dir))?;
    for c in &scenario.components {
        let path = dir.join(crate::run_dir::params_file_name(&c.name));
        params_file::write(&path, &c.parameters).map_err(named(&path))?;
    }
    Ok(())
}

/// log.mf4 from log.csv and the groups' CSVs, a data group each, with the variables'
/// descriptions and labels and the run's identity in its header.
fn write_mf4(
    scenario: &Scenario,
    run_dir: &Path,
    bench: &BenchIdentity,
    start_ns: u64,
) -> std::io::Result<()> {
    use observers::mdf4::{Column, Log, RunInfo};
    let columns = |signals: &[scenario::Signal]| -> Vec<Column> {
        signals
            .iter()
            .map(|s| Column {
                description: s.description.clone(),
                labels: s.labels.clone(),
            })
            .collect()
    };
    let known = |text: &str| {
        if text.is_empty() {
            "unknown".to_string()
        } else {
            text.to_string()
        }
    };
    let main = (run_dir.join(LOG_FILE), columns(&scenario.logged));
    let groups: Vec<_> = scenario
        .log_groups
        .iter()
        .map(|g| (run_dir.join(group_log_file(&g.name)), columns(&g.signals)))
        .collect();
    let logs: Vec<Log> = std::iter::once(&main)
        .chain(&groups)
        .map(|(csv, columns)| Log { csv, columns })
        .collect();
    let run = RunInfo {
        scenario: scenario.name.clone(),
        config_hash: scenario.config_hash.clone(),
        bench_version: known(&bench.version),
        commit: known(&bench.commit),
        start_ns,
    };
    observers::mdf4::write(&run_dir.join(MF4_FILE), &run, &logs).map(|_| ())
}

fn summarize(
    scenario: &Scenario,
    outcome: &Outcome,
    rows: u64,
    stop: Option<&Stop>,
    hosted: &Hosted,
) -> Summary {
    let simulated = rows.saturating_sub(1) as f64 * scenario.run.step_size;
    let wall = outcome.wall_time.as_secs_f64();
    let placement = &hosted.placement;
    Summary {
        scenario: scenario.name.clone(),
        config_file: scenario.path.display().to_string(),
        config_hash: scenario.config_hash.clone(),
        hosting: scenario.hosting_name().into(),
        status: match stop {
            None => "completed",
            Some(Stop::Failed { .. })
            | Some(Stop::Observer { .. })
            | Some(Stop::Unwritable { .. }) => "failed",
            Some(Stop::Interrupted { .. }) => "interrupted",
            Some(Stop::Stopped { .. }) => "stopped",
        }
        .into(),
        error: stop.map(|s| s.to_string()),
        overrides: outcome
            .overrides
            .iter()
            .map(|o| crate::summary::OverrideSummary {
                step: o.step,
                time_s: scenario.run.time(o.step),
                signal: o.signal.clone(),
                value: o.value,
                who: o.who.clone(),
            })
            .collect(),
        network: hosted
            .network
            .iter()
            .map(|n| {
                let figures = crate::summary::NetworkSummary {
                    endpoint: n.endpoint.clone(),
                    hand_offs: n.hand_offs,
                    p50_us: n.p50_us,
                    p99_us: n.p99_us,
                    floor_p50_us: n.floor_p50_us,
                    floor_p99_us: n.floor_p99_us,
                    floor_round_trips: n.floor_round_trips,
                    ratio: n.ratio(),
                };
                (n.host.clone(), figures)
            })
            .collect(),
        ended_by: outcome.ended.as_ref().map(|e| EndedBy {
            component: e.component.clone(),
            time_s: e.at,
            reason: e.reason.clone(),
            last_logged_s: e.last_logged,
        }),
        start_time_s: scenario.run.start_time,
        step_size_s: scenario.run.step_size,
        steps_planned: scenario.run.steps,
        rows_logged: rows,
        log_every: scenario.log_every,
        // With every step kept, the rows are the steps (the caller tells otherwise).
        log_rows: rows.saturating_sub(1) / scenario.log_every.max(1) + u64::from(rows > 0),
        simulated_time_s: simulated,
        wall_time_s: wall,
        real_time_factor: if wall > 0.0 { simulated / wall } else { 0.0 },
        step_latency: outcome.step_latency.percentiles(),
        step_latency_histogram: outcome.step_latency.histogram(),
        wait: placement.wait.into(),
        events: placement.events.into(),
        events_chosen_by: placement.events_chosen_by.clone(),
        cpus: placement.cpus.clone(),
        cpus_chosen_by: placement.cpus_chosen_by.into(),
        non_finite: outcome.non_finite.clone(),
        realtime: outcome
            .pacing
            .as_ref()
            .zip(scenario.run.pacing)
            .map(|(record, pacing)| RealtimeSummary {
                factor: pacing.factor,
                overrun: pacing.overrun.as_str().into(),
                deadline_misses: record.miss_count,
                worst_miss_us: record.worst_miss.as_secs_f64() * 1e6,
                first_misses: record
                    .first_misses
                    .iter()
                    .map(|(k, d)| (*k, d.as_secs_f64() * 1e6))
                    .collect(),
                start_jitter: record.start_lateness.percentiles(),
                start_jitter_histogram: record.start_lateness.histogram(),
                slack: SlackPercentiles::of(&record.slack),
                slack_histogram: record.slack.histogram(),
                worst_steps: record
                    .worst_steps()
                    .iter()
                    .map(|w| WorstStep::of(w, scenario.run.time(w.step)))
                    .collect(),
                slipped_us: record.slipped.as_secs_f64() * 1e6,
                wake: pacing::DEFAULT_WAKE.as_str().into(),
                spin_us: pacing::spin_for(scenario.run.step_size / pacing.factor * 1e9) as f64
                    / 1e3,
                privileges: hosted
                    .privileges
                    .clone()
                    .unwrap_or_else(|| realtime::Privileges {
                        scheduler: "SCHED_OTHER".into(),
                        component_priority: None,
                        memory_locked: "no".into(),
                        not_granted: Vec::new(),
                    }),
                requested_priority: pacing.priority.requested(scenario.run.wait),
                timing_file: TIMING_FILE.to_string(),
                timing_rows_dropped: record.rows_dropped,
            }),
        components: scenario
            .components
            .iter()
            .enumerate()
            .map(|(i, c)| ComponentSummary {
                name: c.name.clone(),
                kind: c.kind.label(),
                role: c.description.role.as_str().into(),
                hosting: scenario.hosting_of(i).as_str().into(),
                pid: hosted.pids.get(i).copied().flatten(),
                final_outputs: outcome
                    .final_outputs
                    .get(i)
                    .map(|values| {
                        c.description
                            .outputs()
                            .map(|v| v.name.to_string())
                            .zip(values.iter().copied())
                            .collect()
                    })
                    .unwrap_or_default(),
                compute_time: hosted
                    .compute
                    .get(i)
                    .map(|l| l.percentiles())
                    .unwrap_or_default(),
                compute_time_histogram: hosted
                    .compute
                    .get(i)
                    .map(|l| l.histogram())
                    .unwrap_or_default(),
                calculated_parameters: c
                    .calculated
                    .iter()
                    .map(|(k, v)| (k.to_string(), *v))
                    .collect::<BTreeMap<_, _>>(),
                units: c
                    .description
                    .variables
                    .iter()
                    .filter(|v| {
                        matches!(
                            v.causality,
                            cosim::Causality::CalculatedParameter | cosim::Causality::Output
                        )
                    })
                    .map(|v| (v.name.to_string(), v.unit.to_string()))
                    .collect(),
            })
            .collect(),
        log_file: LOG_FILE.to_string(),
        verdicts: Vec::new(),
        phases: Phases::default(),
    }
}

/// What the master's observer is: the log, then the verdicts (which never fail), and
/// the progress, if told.
struct Observers {
    log: CsvLog,
    /// `[log.groups.NAME]`, each its own file and rate.
    groups: Vec<CsvLog>,
    verdicts: VerdictObserver,
    progress: Option<Ticker>,
    watcher: Option<Box<dyn StepObserver + Send>>,
    /// `overrides.csv` as the run goes, when it may have overrides.
    overrides: Option<OverridesFile>,
}

/// `overrides.csv` written as the run goes: the header at the start, each override's line
/// as it is applied, straight to the file (no buffer), so that a run killed on its way
/// keeps them; the end writes the whole file again ([`write_overrides`]).
struct OverridesFile(std::fs::File);

impl OverridesFile {
    fn create(path: &Path) -> std::io::Result<OverridesFile> {
        use std::io::Write;
        let named =
            |e: std::io::Error| std::io::Error::new(e.kind(), format!("{}: {e}", path.display()));
        let mut file = std::fs::File::create(path).map_err(named)?;
        file.write_all(format!("{}\n", scenario::overrides::CSV_HEADER).as_bytes())
            .map_err(named)?;
        Ok(OverridesFile(file))
    }

    fn add(&mut self, o: &scenario::overrides::Override, time: f64) {
        use std::io::Write;
        // A failure here is told by the end's write of the whole file.
        let _ = self
            .0
            .write_all(format!("{}\n", o.csv_line(time)).as_bytes());
    }
}

impl StepObserver for Observers {
    fn observe(&mut self, step: u64, time: f64, outputs: &[Vec<f64>]) -> Result<(), ObserverError> {
        if let Some(ticker) = &mut self.progress {
            ticker.step(step);
        }
        self.log.observe(step, time, outputs)?;
        for group in &mut self.groups {
            group.observe(step, time, outputs)?;
        }
        self.verdicts.observe(step, time, outputs)?;
        match &mut self.watcher {
            Some(watcher) => watcher.observe(step, time, outputs),
            None => Ok(()),
        }
    }

    fn paced(&mut self, step: u64, misses: u64) {
        if let Some(watcher) = &mut self.watcher {
            watcher.paced(step, misses);
        }
    }

    fn overridden(&mut self, o: &scenario::overrides::Override, time: f64) {
        if let Some(file) = &mut self.overrides {
            file.add(o, time);
        }
    }
}

/// The observers as the master's thread sees them, locked for each step.
struct Locked<'a>(&'a Mutex<Option<Observers>>);

impl StepObserver for Locked<'_> {
    fn observe(&mut self, step: u64, time: f64, outputs: &[Vec<f64>]) -> Result<(), ObserverError> {
        match lock(self.0).as_mut() {
            Some(observers) => observers.observe(step, time, outputs),
            // Taken by the watchdog, which ends the run: nothing more is logged.
            None => Err(ObserverError::EndedByWatchdog),
        }
    }

    fn paced(&mut self, step: u64, misses: u64) {
        if let Some(observers) = lock(self.0).as_mut() {
            observers.paced(step, misses);
        }
    }

    fn overridden(&mut self, o: &scenario::overrides::Override, time: f64) {
        if let Some(observers) = lock(self.0).as_mut() {
            observers.overridden(o, time);
        }
    }
}

fn lock<T>(mutex: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    mutex
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

fn taken<T>(mutex: &Mutex<Option<T>>) -> Option<T> {
    lock(mutex).take()
}

/// What the in-process watchdog needs to end a run whose master's thread is stuck in a
/// component's call.
struct Abandoned<'a> {
    scenario: &'a Scenario,
    run_dir: &'a Path,
    observed: &'a Mutex<Option<Observers>>,
    summary_file: &'a Mutex<Option<SummaryFile>>,
    privileges: Option<realtime::Privileges>,
    /// The run's iceoryx2 prefix, if it has processes: their files go with the run.
    prefix: &'a OnceLock<transport::RunPrefix>,
}

/// The in-process watchdog: every tick it looks at the component call in progress; one
/// that has not returned within its timeout (the start-up timeout for a component's
/// set-up, the step timeout for any other call), or while a signal asks to stop, ends
/// the run (see [`end_abandoned`]). Returns when `done`.
fn watch_calls(scenario: &Scenario, calls: &Calls, done: &AtomicBool, abandoned: &Abandoned) {
    signals::block_in_this_thread();
    const TICK: std::time::Duration = std::time::Duration::from_millis(10);
    while !done.load(AtomicOrdering::Relaxed) {
        // Woken at once when the run is done.
        std::thread::park_timeout(TICK);
        let Some(call) = calls.in_progress() else {
            continue;
        };
        let step = (call.call == Call::Step).then_some(call.step);
        let time = scenario.run.time(call.step);
        let timeout = match call.call {
            Call::SetUp => scenario.run.startup_timeout,
            _ => scenario.run.step_timeout,
        };
        let stop = if signals::interrupted() && call.for_ >= TICK {
            Stop::Interrupted { step, time }
        } else if call.for_ >= timeout {
            let name = &scenario.components[call.component].name;
            Stop::Failed {
                step,
                time,
                faults: vec![Fault {
                    component: name.clone(),
                    kind: hosting::FaultKind::TimedOut,
                    detail: format!(
                        "no answer to its {} within {} s (in-process: its call has not returned, and cannot be taken back; the run ends here)",
                        call.call.as_str(),
                        master::time_text(call.for_.as_secs_f64())
                    ),
                }],
            }
        } else {
            continue;
        };
        if calls.abandon(&call) {
            end_abandoned(abandoned, &stop);
        }
    }
}

/// Ends a run whose master's thread is stuck in a call: the log closed with every whole
/// step, the summary written, the error told as the command line tells it, and the
/// process ended with the run's exit code — the stuck thread cannot be ended otherwise.
/// (So a caller of [`execute`] with in-process hosting gives it a process of its own.)
fn end_abandoned(abandoned: &Abandoned, stop: &Stop) -> ! {
    let scenario = abandoned.scenario;
    let ending = match stop {
        Stop::Interrupted { .. } => Ending::Interrupted(signals::received().unwrap_or(2)),
        _ => Ending::Failed,
    };
    let mut rows = 0;
    let mut outcomes = Vec::new();
    if let Some(Observers {
        log,
        groups,
        verdicts,
        ..
    }) = taken(abandoned.observed)
    {
        rows = log.close().steps;
        for group in groups {
            let _ = group.close();
        }
        outcomes = verdicts.finish(RunEnd {
            completed: false,
            planned_end: scenario.run.time(scenario.run.steps),
        });
    }
    let hosted = Hosted {
        pids: Vec::new(),
        compute: Vec::new(),
        placement: Placement::default(),
        network: Vec::new(),
        privileges: abandoned.privileges.clone(),
    };
    let mut summary = summarize(
        scenario,
        &Outcome::new(Some(stop.clone())),
        rows,
        Some(stop),
        &hosted,
    );
    summary.verdicts = outcomes;
    if let Some(file) = taken(abandoned.summary_file) {
        if let Err(why) = file.write(&summary) {
            eprintln!("error: {why}");
        }
    }
    eprintln!("error: {stop}");
    println!("results: {}", abandoned.run_dir.display());
    // The component processes end with this one (their parent-death signal).
    if let Some(prefix) = abandoned.prefix.get() {
        transport::remove_run_files(prefix);
    }
    realtime::leave();
    std::process::exit(ending.exit_code())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    /// However fast the steps go, the last is told: a bar ends at its total.
    #[test]
    fn the_ticker_tells_the_last_step() {
        let told = Arc::new(Mutex::new(Vec::new()));
        let sink = told.clone();
        let progress = Progress(Arc::new(move |step, planned| {
            sink.lock().unwrap().push((step, planned));
        }));
        let mut ticker = Ticker::new(progress, 1000);
        for step in 0..=1000 {
            ticker.step(step);
        }
        let told = told.lock().unwrap();
        assert_eq!(told.last(), Some(&(1000, 1000)), "{told:?}");
        // Between, only every EVERY-th step may be told (and at most once an interval).
        let every = Ticker::EVERY;
        assert!(
            told[..told.len() - 1].iter().all(|(s, _)| s % every == 0),
            "{told:?}"
        );
        assert!(told.len() as u64 <= 1000 / every + 2, "{told:?}");
    }
}
