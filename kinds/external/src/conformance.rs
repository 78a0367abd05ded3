//! The conformance check of a component process (`orchestrator check-component`): what a
//! third-party implementer runs before joining a bench. The component is started exactly
//! as a run starts it (launch file, parameters file, process group, stderr file), alone,
//! with this end as its master and as the one producer it reads (the feed, which connects
//! every input); it is then driven through the protocol and each step is reported as
//! passed or failed with what came back:
//!
//! 1. the handshake (`Ready`, its fingerprint, its pid) after it took its parameters;
//! 2. `Initialize` and its initial sample;
//! 3. a few steps with known inputs (the inputs' start values) and, at the last instant,
//!    the step only discrete components take; every sample's stage, instant, time,
//!    length, CRC and alive counter, and the wake-up of the master after it;
//! 4. its tunable parameters, if it declares any: each set to its own value before step 1
//!    and released before step 2 through the run's live file, both steps taken;
//! 5. `Terminate`: its `Terminated` report and exit code 0;
//! 6. in a second process, a tick whose CRC is wrong, which it must refuse;
//! 7. in a third, silence, after which it must give up by itself (the idle timeout).

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::Child;
use std::time::{Duration, Instant};

use transport::probe::{create_probe, Probe};
use transport::samples::{Op, Stage, StatusKind};
use transport::wiring::{ComponentWiring, InputWire, Timing, Wiring};
use transport::{EventFlavor, Launch, OutputSample, ProducerInfo, RunPrefix, TransportError};

use hosting::processes::describe_exit;
use hosting::spawn;
use scenario::kinds::ProcessEntry;
use scenario::params_file;
use scenario::ComponentSpec;

/// How the check drives the component.
#[derive(Debug, Clone)]
pub struct CheckOptions {
    /// The orchestrator binary, which hosts the built-in kinds.
    pub executable: PathBuf,
    /// Where the launch, parameters and stderr files go.
    pub work_dir: PathBuf,
    /// Steps before the last instant.
    pub steps: u64,
    pub start_time: f64,
    pub step_size: f64,
    /// Longest wait for one answer.
    pub timeout: Duration,
    /// Longest wait for the process to connect.
    pub startup_timeout: Duration,
    /// The idle timeout of the third process.
    pub idle_timeout: Duration,
}

impl CheckOptions {
    pub fn new(executable: PathBuf, work_dir: PathBuf) -> Self {
        CheckOptions {
            executable,
            work_dir,
            steps: 3,
            start_time: 0.0,
            step_size: 1e-3,
            timeout: Duration::from_secs(5),
            startup_timeout: Duration::from_secs(10),
            idle_timeout: Duration::from_secs(1),
        }
    }
}

/// One step of the check.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    pub name: String,
    pub passed: bool,
    /// What came back.
    pub detail: String,
}

fn pass(name: &str, detail: String) -> Outcome {
    Outcome {
        name: name.into(),
        passed: true,
        detail,
    }
}

fn fail(name: &str, detail: impl ToString) -> Outcome {
    Outcome {
        name: name.into(),
        passed: false,
        detail: detail.to_string(),
    }
}

/// The name of the producer that stands for everything the component reads.
const FEED: &str = "check_feed";

/// Runs the whole check on `spec`.
pub fn check(spec: &ComponentSpec, options: &CheckOptions) -> Vec<Outcome> {
    let mut outcomes = vec![describe_outcome(spec)];
    outcomes.extend(lifecycle(spec, options));
    outcomes.push(malformed_tick(spec, options));
    outcomes.push(idle_timeout(spec, options));
    outcomes
}

fn describe_outcome(spec: &ComponentSpec) -> Outcome {
    let d = &spec.description;
    let counts = format!(
        "{} parameters, {} inputs, {} outputs, {} ({})",
        d.with_causality(cosim::Causality::Parameter).count(),
        d.inputs().count(),
        d.outputs().count(),
        d.role.as_str(),
        match d.timing {
            cosim::StepTiming::Discrete => "discrete",
            cosim::StepTiming::Continuous => "continuous",
        }
    );
    let kind = &spec.kind;
    match kind.process() {
        ProcessEntry::Program { command } => pass(
            "describe",
            format!(
                "`{} --describe` printed a valid description of '{}': {counts}; fingerprint {:#018x}",
                scenario::kinds::shown_command(&command),
                d.kind,
                kind.fingerprint()
            ),
        ),
        ProcessEntry::Own { .. } => pass(
            "describe",
            format!("{}: {counts}; fingerprint {:#018x}", kind.label(), kind.fingerprint()),
        ),
    }
}

/// A component alone with the probe.
struct Session {
    probe: Box<dyn Probe>,
    child: Child,
    stderr_path: PathBuf,
    prefix: RunPrefix,
    outputs: Vec<String>,
    inputs: Vec<f64>,
    timing: Timing,
    exit: Option<std::process::ExitStatus>,
    /// The live file of overrides, in the first process of a component with tunable
    /// parameters: each one's index among them, name and value given.
    live: Option<(hosting::overrides::LiveWriter, Vec<Settable>)>,
}

/// A tunable parameter the check sets: its index among the tunable ones, its name and
/// the value it was given.
type Settable = (usize, String, f64);

/// Why a probe session could not start, or its component did not answer as due: the
/// reason a check fails with.
#[derive(Debug, thiserror::Error)]
enum ProbeError {
    #[error("{0}")]
    Transport(#[from] TransportError),
    #[error("cannot make {}: {source}", path.display())]
    MakeFolder {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot write {}: {source}", path.display())]
    WriteParameters {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot create {}: {source}", path.display())]
    CreateStderr {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot start {program}: {source}")]
    Spawn {
        program: String,
        source: std::io::Error,
    },
    #[error("reported {kind:?} where Ready was due: {message}")]
    NotReady { kind: StatusKind, message: String },
    #[error("Ready with fingerprint {reported:#018x} where its description gives {expected:#018x} (docs/PROTOCOL.md, the fingerprint)")]
    Fingerprint { reported: u64, expected: u64 },
    #[error("Ready from pid {reported} where the process started is {started} (a wrapper that does not exec?)")]
    Pid { reported: u32, started: u32 },
    /// The process ended (how, with its stderr's last line) before its handshake.
    #[error("its process {end} before Ready")]
    EndedBeforeReady { end: String },
    #[error("no Ready within {} s", within.as_secs_f64())]
    NoReady { within: Duration },
    /// The process ended (how, with its stderr's last line) while a sample was due.
    #[error("its process {end}")]
    Ended { end: String },
    #[error("{0}")]
    Live(String),
}

/// The tunable parameters of `spec` that have a value to set (given or a default): their
/// index among the tunable ones, name and value.
fn tunables_given(spec: &ComponentSpec) -> Vec<Settable> {
    spec.description
        .tunables()
        .enumerate()
        .filter_map(|(i, v)| {
            let x = match spec.parameters.get(&v.name).or(v.start.as_ref()) {
                Some(cosim::Value::Real(x)) => *x,
                Some(cosim::Value::Integer(n)) => *n as f64,
                _ => return None,
            };
            Some((i, v.name.clone(), x))
        })
        .collect()
}

/// Index of the component in the probe's wiring (the feed is 0).
const DUT: usize = 1;

impl Session {
    fn start(
        spec: &ComponentSpec,
        options: &CheckOptions,
        label: &str,
        idle_timeout: Duration,
    ) -> Result<Session, ProbeError> {
        let d = &spec.description;
        let n_inputs = d.inputs().count();
        let timing: Timing = d.timing.into();
        let feed = ComponentWiring {
            name: FEED.into(),
            timing: Timing::Discrete,
            outputs: n_inputs,
            inputs: Vec::new(),
            input_starts: Vec::new(),
            readers: Vec::new(),
            wakes: String::new(),
            wakes_at_last_instant: String::new(),
            after: String::new(),
        };
        let dut = ComponentWiring {
            name: spec.name.clone(),
            timing,
            outputs: d.outputs().count(),
            inputs: (0..n_inputs)
                .map(|output| InputWire::Connected {
                    from: FEED.into(),
                    output,
                    transform: transport::wiring::Transform::IDENTITY,
                })
                .collect(),
            input_starts: spec.input_starts.clone(),
            readers: Vec::new(),
            wakes: String::new(),
            wakes_at_last_instant: String::new(),
            after: String::new(),
        };
        let wiring = Wiring::new(vec![feed, dut], &[0, DUT]);
        let flavor = match spec.kind.process() {
            ProcessEntry::Program { .. } => EventFlavor::Datagram,
            ProcessEntry::Own { .. } => EventFlavor::default(),
        };
        let prefix = RunPrefix::create(std::process::id())?;
        let probe = create_probe(&prefix, &wiring, FEED, flavor)?;
        let dir = &options.work_dir;
        std::fs::create_dir_all(dir).map_err(|source| ProbeError::MakeFolder {
            path: dir.clone(),
            source,
        })?;
        let file = |suffix: &str| dir.join(format!("{}.{label}.{suffix}", spec.name));
        let params_path = file("params.toml");
        let launch_path = file("launch.toml");
        let stderr_path = file("stderr.log");
        params_file::write(&params_path, &spec.parameters).map_err(|source| {
            ProbeError::WriteParameters {
                path: params_path.clone(),
                source,
            }
        })?;
        // Where a run has it: beside the launch file, where the bench's own component
        // processes look, and named in the launch file for a program.
        let live_path = dir.join(hosting::overrides::LIVE_FILE);
        let _ = std::fs::remove_file(&live_path);
        let settable = tunables_given(spec);
        let live = if label == "lifecycle" && !settable.is_empty() {
            let writer = hosting::overrides::LiveWriter::create(dir).map_err(|source| {
                ProbeError::WriteParameters {
                    path: live_path.clone(),
                    source,
                }
            })?;
            Some((writer, settable))
        } else {
            None
        };
        let launch = Launch {
            protocol: transport::samples::PROTOCOL_VERSION,
            prefix: prefix.as_str().to_string(),
            root: prefix.root().to_path_buf(),
            events: flavor.as_str().to_string(),
            wait: "blocking".into(),
            index: DUT,
            master_pid: std::process::id(),
            idle_timeout: idle_timeout.as_secs_f64(),
            parameters: params_path,
            wiring: wiring.components[DUT].clone(),
            producers: vec![ProducerInfo {
                name: FEED.into(),
                timing: Timing::Discrete,
                outputs: n_inputs,
            }],
            overrides: live.as_ref().map(|_| live_path.clone()),
        };
        launch.write(&launch_path)?;
        let stderr = File::create(&stderr_path).map_err(|source| ProbeError::CreateStderr {
            path: stderr_path.clone(),
            source,
        })?;
        let command =
            spawn::component_command(spec.kind.as_ref(), &spec.name, d.role, &options.executable);
        let child = spawn::spawn(command, &launch_path, stderr, None, Default::default()).map_err(
            |source| ProbeError::Spawn {
                program: spawn::program_of(spec.kind.as_ref(), &options.executable),
                source,
            },
        )?;
        Ok(Session {
            probe,
            child,
            stderr_path,
            prefix,
            outputs: d.outputs().map(|v| v.name.clone()).collect(),
            inputs: spec.input_starts.clone(),
            timing,
            exit: None,
            live,
        })
    }

    /// Writes the live file's lines that set every tunable parameter to its value given
    /// (or release it: `value` false) from step `k` on; what was written, for the report.
    fn retune(&mut self, k: u64, set: bool) -> Result<Option<String>, ProbeError> {
        let Some((writer, tunables)) = &mut self.live else {
            return Ok(None);
        };
        let mut shown = Vec::new();
        for (index, name, value) in tunables.iter() {
            let o = scenario::overrides::Override {
                step: k,
                signal: name.clone(),
                target: scenario::overrides::Target {
                    component: DUT,
                    port: scenario::overrides::Port::Parameter(*index),
                },
                value: set.then_some(*value),
                who: "check-component".into(),
            };
            writer
                .write(&o)
                .map_err(|e| ProbeError::Live(e.to_string()))?;
            shown.push(if set {
                format!("{name} = {value}")
            } else {
                name.clone()
            });
        }
        Ok(Some(shown.join(", ")))
    }

    /// How the process ended, if it did, with the tail of its stderr.
    fn ended(&mut self) -> Option<String> {
        if self.exit.is_none() {
            self.exit = self.child.try_wait().ok().flatten();
        }
        self.exit
            .map(|status| format!("{}{}", describe_exit(status), self.stderr_tail()))
    }

    fn stderr_tail(&self) -> String {
        let text = std::fs::read_to_string(&self.stderr_path).unwrap_or_default();
        let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
        match lines.last() {
            Some(last) => format!("; its stderr ends: {last}"),
            None => String::new(),
        }
    }

    /// Waits for the handshake; the detail of a pass or the reason of a failure.
    fn handshake(&mut self, spec: &ComponentSpec, within: Duration) -> Result<String, ProbeError> {
        let started = Instant::now();
        loop {
            match self.probe.take_status(DUT) {
                Ok(Some(status)) => {
                    let took = started.elapsed();
                    if status.kind != StatusKind::Ready {
                        return Err(ProbeError::NotReady {
                            kind: status.kind,
                            message: status.message,
                        });
                    }
                    let expected = spec.kind.fingerprint();
                    if status.fingerprint != expected {
                        return Err(ProbeError::Fingerprint {
                            reported: status.fingerprint,
                            expected,
                        });
                    }
                    if status.pid != self.child.id() {
                        return Err(ProbeError::Pid {
                            reported: status.pid,
                            started: self.child.id(),
                        });
                    }
                    return Ok(format!(
                        "Ready after {} ms with its parameters taken: fingerprint {:#018x}, pid {}",
                        took.as_millis(),
                        status.fingerprint,
                        status.pid
                    ));
                }
                Ok(None) => {}
                Err(e) => return Err(e.into()),
            }
            if let Some(end) = self.ended() {
                return Err(ProbeError::EndedBeforeReady { end });
            }
            if started.elapsed() >= within {
                return Err(ProbeError::NoReady { within });
            }
            let _ = self.probe.wait_for(Duration::from_millis(20));
        }
    }

    /// Waits for the component's next output sample: the sample, its values, and whether
    /// the master was woken before it was seen.
    fn next_output(
        &mut self,
        within: Duration,
    ) -> Result<Option<(OutputSample, Vec<f64>, bool)>, ProbeError> {
        let started = Instant::now();
        let mut values = vec![0.0; self.outputs.len()];
        let mut woken = false;
        loop {
            match self.probe.take_output(DUT, &mut values) {
                Ok(Some(sample)) => {
                    // A wake-up sent right after the sample may trail it by a moment.
                    if !woken {
                        woken = self
                            .probe
                            .wait_for(Duration::from_millis(200))
                            .unwrap_or(false);
                    }
                    return Ok(Some((sample, values, woken)));
                }
                Ok(None) => {}
                Err(e) => return Err(e.into()),
            }
            if started.elapsed() >= within {
                return Ok(None);
            }
            if let Some(end) = self.ended() {
                return Err(ProbeError::Ended { end });
            }
            let left = within.saturating_sub(started.elapsed());
            woken |= self.probe.wait_for(left.min(Duration::from_millis(50)))?;
        }
    }

    /// The status report that explains a failed sample, if there is one.
    fn failure_message(&mut self) -> String {
        let mut message = String::new();
        while let Ok(Some(status)) = self.probe.take_status(DUT) {
            if status.kind == StatusKind::Failed {
                message = status.message;
            }
        }
        message
    }

    fn shown(&self, values: &[f64]) -> String {
        self.outputs
            .iter()
            .zip(values)
            .map(|(n, x)| format!("{n} = {x}"))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Checks one output sample against what was due.
    fn expect_sample(
        &mut self,
        name: &str,
        stage: Stage,
        instant: u64,
        time: f64,
        within: Duration,
    ) -> Outcome {
        match self.next_output(within) {
            Err(e) => fail(name, e),
            Ok(None) => fail(
                name,
                format!(
                    "no sample within {} s (did it wait for its turn and its inputs?)",
                    within.as_secs_f64()
                ),
            ),
            Ok(Some((sample, values, woken))) => {
                if sample.stage == Stage::Failed {
                    let message = self.failure_message();
                    return fail(name, format!("the component failed: {message}"));
                }
                let mut wrong = Vec::new();
                // A step after which it asks to end the simulation is a step all the same,
                // its outputs valid at the time it says (that instant's, or earlier).
                let ends = stage == Stage::Step && sample.stage == Stage::Ended;
                if sample.stage != stage && !ends {
                    wrong.push(format!("stage {:?} where {stage:?} was due", sample.stage));
                }
                if sample.instant != instant {
                    wrong.push(format!(
                        "instant {} where {instant} was due",
                        sample.instant
                    ));
                }
                let time_right = if ends {
                    sample.time <= time
                } else {
                    sample.time.to_bits() == time.to_bits()
                };
                if !time_right {
                    wrong.push(format!("time {} where {time} was due", sample.time));
                }
                if !woken {
                    wrong.push("it did not wake master/wake after publishing".into());
                }
                let got = format!(
                    "instant {}, t = {} s: {}{}",
                    sample.instant,
                    sample.time,
                    self.shown(&values),
                    if ends {
                        " (it asks to end the simulation)"
                    } else {
                        ""
                    }
                );
                if wrong.is_empty() {
                    pass(
                        name,
                        format!("{got}; CRC and alive counter right, master woken"),
                    )
                } else {
                    fail(name, format!("{}; got {got}", wrong.join("; ")))
                }
            }
        }
    }

    /// Ticks step `k` (the feed's sample of instant `k` with it) and wakes the component.
    fn tick_step(
        &mut self,
        k: u64,
        time: f64,
        h: f64,
        continuous: bool,
        corrupt: bool,
    ) -> Result<(), TransportError> {
        let release = if corrupt {
            self.probe
                .release_corrupted(Op::Step, k, time, h, continuous)
        } else {
            self.probe.release(Op::Step, k, time, h, continuous)
        };
        release?;
        let inputs = self.inputs.clone();
        self.probe.publish_feed(Stage::Step, k, time, &inputs)?;
        self.probe.wake(DUT)
    }

    fn initialize(&mut self, t0: f64, h: f64) -> Result<(), TransportError> {
        self.probe.release(Op::Initialize, 0, t0, h, true)?;
        let inputs = self.inputs.clone();
        self.probe.publish_feed(Stage::Init, 0, t0, &inputs)
    }

    /// Waits for the process to end.
    fn await_exit(&mut self, within: Duration) -> Option<std::process::ExitStatus> {
        let started = Instant::now();
        while started.elapsed() < within {
            if self.ended().is_some() {
                return self.exit;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        None
    }
}

impl Drop for Session {
    fn drop(&mut self) {
        if self.exit.is_none() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
        transport::remove_run_files(&self.prefix);
    }
}

fn time_of(options: &CheckOptions, k: u64) -> f64 {
    options.start_time + k as f64 * options.step_size
}

/// The first process: handshake, initialize, steps, last instant, terminate.
fn lifecycle(spec: &ComponentSpec, options: &CheckOptions) -> Vec<Outcome> {
    let mut outcomes = Vec::new();
    let mut session = match Session::start(spec, options, "lifecycle", idle_of(options)) {
        Ok(s) => s,
        Err(e) => return vec![fail("start", e)],
    };
    outcomes.push(pass(
        "start",
        format!(
            "pid {}, launch and parameters files in {}",
            session.child.id(),
            options.work_dir.display()
        ),
    ));
    match session.handshake(spec, options.startup_timeout) {
        Ok(detail) => outcomes.push(pass("handshake", detail)),
        Err(e) => {
            outcomes.push(fail("handshake", e));
            return outcomes;
        }
    }
    let (t0, h) = (options.start_time, options.step_size);
    if let Err(e) = session.initialize(t0, h) {
        outcomes.push(fail("initialize", e));
        return outcomes;
    }
    let init = session.expect_sample("initialize", Stage::Init, 0, t0, options.timeout);
    let ok = init.passed;
    outcomes.push(init);
    if !ok {
        return outcomes;
    }
    let inputs = spec
        .description
        .inputs()
        .zip(&spec.input_starts)
        .map(|(v, x)| format!("{} = {x}", v.name))
        .collect::<Vec<_>>()
        .join(", ");
    // Set before step 1 and released before step 2, when both come before the last instant.
    let mut tuned: Vec<String> = Vec::new();
    for k in 0..=options.steps {
        let last = k == options.steps;
        let time = time_of(options, k);
        let name = if last {
            "last instant".to_string()
        } else {
            format!("step {k}")
        };
        if (k == 1 || k == 2) && k < options.steps {
            match session.retune(k, k == 1) {
                Ok(Some(written)) if k == 1 => tuned.push(format!("set {written} before step 1")),
                Ok(Some(written)) => tuned.push(format!("released {written} before step 2")),
                Ok(None) => {}
                Err(e) => {
                    outcomes.push(fail("tunables", e));
                    return outcomes;
                }
            }
        }
        if let Err(e) = session.tick_step(k, time, h, !last, false) {
            outcomes.push(fail(&name, e));
            return outcomes;
        }
        let outcome = match (session.timing, last) {
            (Timing::Discrete, _) => {
                let mut o = session.expect_sample(&name, Stage::Step, k, time, options.timeout);
                if k == 0 && o.passed {
                    o.detail = format!("inputs {inputs} -> {}", o.detail);
                }
                o
            }
            (Timing::Continuous, false) => {
                session.expect_sample(&name, Stage::Step, k + 1, time + h, options.timeout)
            }
            (Timing::Continuous, true) => match session.next_output(Duration::from_millis(300)) {
                Ok(None) => pass(
                    &name,
                    "nothing published, as a continuous component must".into(),
                ),
                Ok(Some((sample, _, _))) => fail(
                    &name,
                    format!(
                        "published instant {} where a continuous component does not step",
                        sample.instant
                    ),
                ),
                Err(e) => fail(&name, e),
            },
        };
        let ok = outcome.passed;
        outcomes.push(outcome);
        if !ok {
            if !tuned.is_empty() {
                outcomes.push(fail(
                    "tunables",
                    format!("{}: {name} was not taken", tuned.join("; ")),
                ));
            }
            return outcomes;
        }
        if k == 2 && !tuned.is_empty() {
            outcomes.push(pass(
                "tunables",
                format!(
                    "{} (docs/PROTOCOL.md, section 2.3): both steps taken",
                    tuned.join("; ")
                ),
            ));
        }
    }
    outcomes.push(terminate(&mut session, options));
    outcomes
}

fn terminate(session: &mut Session, options: &CheckOptions) -> Outcome {
    const NAME: &str = "terminate";
    let started = Instant::now();
    if let Err(e) = session.probe.release(Op::Terminate, 0, 0.0, 0.0, false) {
        return fail(NAME, e.to_string());
    }
    let mut report = None;
    while started.elapsed() < options.timeout && report.is_none() {
        match session.probe.take_status(DUT) {
            Ok(Some(status)) => report = Some(status),
            Ok(None) => {
                if session.ended().is_some() {
                    break;
                }
                let _ = session.probe.wait_for(Duration::from_millis(20));
            }
            Err(e) => return fail(NAME, e.to_string()),
        }
    }
    let Some(status) = report else {
        return fail(
            NAME,
            match session.ended() {
                Some(end) => format!("no Terminated report: its process {end}"),
                None => format!(
                    "no Terminated report within {} s",
                    options.timeout.as_secs_f64()
                ),
            },
        );
    };
    if status.kind != StatusKind::Terminated {
        return fail(
            NAME,
            format!(
                "reported {:?} where Terminated was due: {}",
                status.kind, status.message
            ),
        );
    }
    let Some(exit) = session.await_exit(options.timeout) else {
        return fail(
            NAME,
            format!(
                "Terminated, but the process did not exit within {} s",
                options.timeout.as_secs_f64()
            ),
        );
    };
    let took = started.elapsed().as_millis();
    match (exit.code(), status.message.is_empty()) {
        (Some(0), true) => pass(NAME, format!("Terminated, exit code 0 after {took} ms")),
        (Some(0), false) => pass(
            NAME,
            format!(
                "Terminated with a failure of terminate: {}; exit code 0 after {took} ms",
                status.message
            ),
        ),
        _ => fail(
            NAME,
            format!("Terminated, but its process {}", describe_exit(exit)),
        ),
    }
}

fn idle_of(options: &CheckOptions) -> Duration {
    // The first two processes must not give up while the check drives them.
    options.startup_timeout + options.timeout * 4
}

/// A second process gets a tick whose CRC is wrong: it must refuse it — exit non-zero
/// (or report a failure) without stepping.
fn malformed_tick(spec: &ComponentSpec, options: &CheckOptions) -> Outcome {
    const NAME: &str = "bad CRC tick";
    let mut session = match Session::start(spec, options, "malformed", idle_of(options)) {
        Ok(s) => s,
        Err(e) => return fail(NAME, format!("cannot start a second process: {e}")),
    };
    if let Err(e) = session.handshake(spec, options.startup_timeout) {
        return fail(NAME, format!("the second process did not get ready: {e}"));
    }
    let (t0, h) = (options.start_time, options.step_size);
    let init = session
        .initialize(t0, h)
        .map(|()| session.expect_sample(NAME, Stage::Init, 0, t0, options.timeout));
    match init {
        Ok(o) if o.passed => {}
        Ok(o) => {
            return fail(
                NAME,
                format!("the second process did not initialize: {}", o.detail),
            )
        }
        Err(e) => return fail(NAME, e),
    }
    let started = Instant::now();
    if let Err(e) = session.tick_step(0, t0, h, true, true) {
        return fail(NAME, e);
    }
    loop {
        let mut values = vec![0.0; session.outputs.len()];
        match session.probe.take_output(DUT, &mut values) {
            Ok(Some(sample)) if sample.stage == Stage::Failed => {
                let message = session.failure_message();
                return pass(NAME, format!("refused: reported the failure '{message}'"));
            }
            Ok(Some(sample)) => {
                return fail(
                    NAME,
                    format!(
                        "accepted a tick whose CRC is wrong: published {:?} for instant {}",
                        sample.stage, sample.instant
                    ),
                )
            }
            Ok(None) => {}
            Err(e) => {
                return fail(
                    NAME,
                    format!("after the bad tick it sent a bad sample: {e}"),
                )
            }
        }
        if let Some(exit) = session.ended() {
            let took = started.elapsed().as_millis();
            return match session.exit.and_then(|s| s.code()) {
                Some(0) => fail(
                    NAME,
                    format!("after {took} ms its process {exit}: a refusal exits non-zero"),
                ),
                _ => pass(
                    NAME,
                    format!("refused after {took} ms, publishing nothing: its process {exit}"),
                ),
            };
        }
        if started.elapsed() >= options.timeout {
            return fail(
                NAME,
                format!(
                    "neither refused nor answered within {} s: a run would wait for its step timeout",
                    options.timeout.as_secs_f64()
                ),
            );
        }
        let _ = session.probe.wait_for(Duration::from_millis(20));
    }
}

/// A third process hears nothing after its handshake: it must give up by itself.
fn idle_timeout(spec: &ComponentSpec, options: &CheckOptions) -> Outcome {
    const NAME: &str = "idle timeout";
    let idle = options.idle_timeout;
    let mut session = match Session::start(spec, options, "idle", idle) {
        Ok(s) => s,
        Err(e) => return fail(NAME, format!("cannot start a third process: {e}")),
    };
    if let Err(e) = session.handshake(spec, options.startup_timeout) {
        return fail(NAME, format!("the third process did not get ready: {e}"));
    }
    let started = Instant::now();
    let margin = Duration::from_secs(3);
    match session.await_exit(idle + margin) {
        Some(status) => {
            let took = started.elapsed().as_secs_f64();
            let end = session.ended().unwrap_or_default();
            match status.code() {
                Some(0) | None => fail(NAME, format!("after {took:.2} s its process {end}: giving up exits with code 5")),
                Some(5) => pass(NAME, format!("gave up {took:.2} s after its handshake (idle timeout {} s): its process {end}", idle.as_secs_f64())),
                Some(code) => pass(NAME, format!("its process exited with code {code} {took:.2} s after its handshake (idle timeout {} s; the protocol asks for code 5)", idle.as_secs_f64())),
            }
        }
        None => fail(
            NAME,
            format!(
                "still running {} s after its handshake with no tick (idle timeout {} s)",
                (idle + margin).as_secs_f64(),
                idle.as_secs_f64()
            ),
        ),
    }
}

/// Where the check writes its files by default: a fresh folder under the temp folder.
pub fn default_work_dir() -> PathBuf {
    std::env::temp_dir().join(format!("simbench-check-{}", std::process::id()))
}

/// Removes the check's folder.
pub fn remove_work_dir(dir: &Path) {
    let _ = std::fs::remove_dir_all(dir);
}
