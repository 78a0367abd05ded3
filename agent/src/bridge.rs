//! One remote component: its process started as the orchestrator starts one, over a
//! private iceoryx2 root where the agent is its master, and its samples carried between
//! that shared memory and zenoh.
//!
//! The component is wired to one producer, [`FEED`], stepped by the agent itself: every
//! input of the component is output `i` of the feed, untransformed. The run gathers the
//! inputs (connections' transforms and overrides applied, as for a component it steps
//! itself) and sends them with the tick; the agent publishes them as the feed's sample
//! of the step and wakes the component, which then steps exactly as it would on the run's
//! machine and publishes its outputs, which the agent sends back.

use std::fs::File;
use std::path::PathBuf;
use std::process::{Child, ExitStatus};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

use net::remote::{self, ComponentStart, FromAgent, Refusal, ToAgent};
use net::Link;
use transport::integrity::{self, AliveCounter};
use transport::samples::{Op, OutputHeader, Stage, StatusKind};
use transport::wiring::{ComponentWiring, InputWire, Timing, Transform, Wiring};
use transport::{MasterExchange, ProducerInfo, RunPrefix, Spell, WaitStrategy};

/// The producer of a remote component's inputs, stepped by the agent.
pub(crate) const FEED: &str = "agent_feed";
/// The component's index in its private run (the feed is 0).
const COMPONENT: usize = 1;
/// How long a component gets to terminate before it is killed.
const TERMINATE_GRACE: Duration = Duration::from_secs(2);
/// How long the agent waits for a tick before it looks whether it should stop.
const POLL: Duration = Duration::from_millis(100);

pub(crate) type Ready = mpsc::Sender<(String, Result<(), (Refusal, String)>)>;

pub(crate) struct Bridge {
    pub link: Link,
    pub run: String,
    pub start: ComponentStart,
    pub folder: PathBuf,
    pub executable: PathBuf,
    /// Set when the run is over: the component is ended.
    pub stop: Arc<AtomicBool>,
}

/// A fault of the component, for the run.
type Fault = (Refusal, String);

/// The component's process and what the agent knows of its end.
struct Process {
    child: Child,
    exit: Option<ExitStatus>,
    stderr: PathBuf,
}

impl Process {
    /// How it ended, if it did: its exit and the end of its stderr.
    fn ended(&mut self) -> Option<String> {
        if self.exit.is_none() {
            self.exit = self.child.try_wait().ok().flatten();
        }
        let status = self.exit?;
        Some(format!(
            "its process (pid {}) {}{}",
            self.child.id(),
            hosting::processes::describe_exit(status),
            stderr_tail(&self.stderr)
        ))
    }

    fn kill(&mut self) {
        if self.exit.is_none() {
            let _ = self.child.kill();
            self.exit = self.child.wait().ok();
        }
    }
}

impl Drop for Process {
    fn drop(&mut self) {
        self.kill();
    }
}

/// Removes the private run's shared-memory files when dropped.
struct RunFiles(RunPrefix);

impl Drop for RunFiles {
    fn drop(&mut self) {
        transport::remove_run_files(&self.0);
    }
}

/// The component's private run: its master's ports, then the process, then the files
/// (dropped in this order: the process is killed before its files go).
struct Private {
    exchange: Box<dyn MasterExchange>,
    process: Process,
    strategy: WaitStrategy,
    _files: RunFiles,
}

impl Bridge {
    /// Starts the component, tells `ready`, then serves the run's ticks until it
    /// terminates the component or the run is over; everything is removed at the end.
    pub fn serve(self, ready: Ready) {
        let name = self.start.wiring.name.clone();
        let to = remote::to_component(&self.run, &name);
        let from = remote::from_component(&self.run, &name);
        let ports = self
            .link
            .receiver(&to)
            .and_then(|r| self.link.sender(&from).map(|s| (r, s)));
        let (receiver, sender) = match ports {
            Ok(p) => p,
            Err(e) => {
                let _ = ready.send((name, Err((Refusal::Transport, e.to_string()))));
                return;
            }
        };
        let mut private = match self.start_process() {
            Ok(p) => p,
            Err(fault) => {
                let _ = ready.send((name, Err(fault)));
                return;
            }
        };
        // The run subscribed before it asked: its receiver is known here soon.
        let heard_by = Instant::now() + Duration::from_secs_f64(self.start.startup_timeout_s);
        while !sender.is_heard().unwrap_or(false) {
            if Instant::now() > heard_by || self.stop.load(Ordering::Relaxed) {
                let detail = "the run's receiver of its outputs never showed".to_string();
                let _ = ready.send((name, Err((Refusal::Transport, detail))));
                return;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        if ready.send((name.clone(), Ok(()))).is_err() {
            return;
        }
        let mut stepper = Stepper {
            clock_alive: AliveCounter::default(),
            inputs_alive: AliveCounter::default(),
            alive: 0,
            values: vec![0.0; self.start.wiring.outputs],
            step_timeout: Duration::from_secs_f64(self.start.step_timeout_s),
        };
        let mut bytes = Vec::new();
        while !self.stop.load(Ordering::Relaxed) {
            let message = match receiver.recv_timeout(POLL) {
                Ok(Some(m)) => m,
                Ok(None) => continue,
                Err(e) => {
                    eprintln!("agent: run {}: '{name}': {e}", self.run);
                    break;
                }
            };
            let answer = match ToAgent::decode(&message) {
                Ok(tick) => stepper.handle(&mut private, tick),
                Err(e) => Some(FromAgent::Fault {
                    reason: Refusal::Transport,
                    detail: format!("the agent refused a tick: {e}"),
                }),
            };
            let Some(answer) = answer else { continue };
            let over = !matches!(answer, FromAgent::Output { .. });
            answer.encode(&mut bytes);
            if let Err(e) = sender.send(&bytes) {
                eprintln!("agent: run {}: '{name}': {e}", self.run);
                break;
            }
            if over {
                break;
            }
        }
        // Killed first, then its folder's files and shared memory go.
        drop(private);
        for file in [
            params_path(&self.folder, &name),
            launch_path(&self.folder, &name),
            stderr_path(&self.folder, &name),
        ] {
            let _ = std::fs::remove_file(file);
        }
    }

    /// Writes its files, creates its private run and starts its process; waits for its
    /// Ready (with the fingerprint the run expects) within the start-up timeout.
    fn start_process(&self) -> Result<Private, Fault> {
        let start = &self.start;
        let name = &start.wiring.name;
        let setup =
            |what: &str, e: &dyn std::fmt::Display| (Refusal::Transport, format!("{what}: {e}"));
        let strategy = WaitStrategy::parse(&start.wait)
            .ok_or_else(|| (Refusal::Malformed, format!("unknown wait '{}'", start.wait)))?;
        let params = params_path(&self.folder, name);
        std::fs::write(&params, &start.parameters)
            .map_err(|e| setup(&format!("cannot write {}", params.display()), &e))?;
        let prefix = RunPrefix::create(std::process::id())
            .map_err(|e| setup("its private iceoryx2 root", &e))?;
        let files = RunFiles(prefix.clone());
        let (wiring, fed) = fed_wiring(&start.wiring);
        // iceoryx2's bindings for other languages speak datagram events only (as in a
        // local run with an external component).
        let events = if start.command.is_some() {
            transport::EventFlavor::Datagram
        } else {
            transport::EventFlavor::Semaphore
        };
        let exchange = transport::create_master(&prefix, &wiring, events, strategy)
            .map_err(|e| setup("its services", &e))?;
        let launch = transport::Launch {
            protocol: transport::samples::PROTOCOL_VERSION,
            prefix: prefix.as_str().to_string(),
            root: prefix.root().to_path_buf(),
            events: events.as_str().to_string(),
            wait: strategy.as_str().to_string(),
            index: COMPONENT,
            master_pid: std::process::id(),
            idle_timeout: start.idle_timeout_s,
            parameters: params,
            wiring: fed,
            producers: vec![ProducerInfo {
                name: FEED.into(),
                timing: Timing::Discrete,
                outputs: start.wiring.inputs.len(),
            }],
            // A remote component's tunable parameters are not set mid-run.
            overrides: None,
        };
        let launch_file = launch_path(&self.folder, name);
        launch
            .write(&launch_file)
            .map_err(|e| setup("its launch file", &e))?;
        let stderr = stderr_path(&self.folder, name);
        let stderr_file = File::create(&stderr)
            .map_err(|e| setup(&format!("cannot create {}", stderr.display()), &e))?;
        let (command, program) = match &start.command {
            // Checked against the allowlist and resolved by the run's opening.
            Some(argv) => {
                let mut command = std::process::Command::new(&argv[0]);
                command.args(&argv[1..]).current_dir(&self.folder);
                (command, kind_external::shown_command(argv))
            }
            None => (
                hosting::spawn::own_command(
                    &self.executable,
                    &start.role,
                    name,
                    &start.kind,
                    &start.arguments,
                ),
                self.executable.display().to_string(),
            ),
        };
        let child = hosting::spawn::spawn(
            command,
            &launch_file,
            stderr_file,
            None,
            hosting::spawn::Realtime::default(),
        )
        .map_err(|e| {
            (
                Refusal::Died,
                format!("cannot start its process ({program}): {e}"),
            )
        })?;
        let mut private = Private {
            exchange,
            process: Process {
                child,
                exit: None,
                stderr,
            },
            strategy,
            _files: files,
        };
        self.await_ready(&mut private)?;
        transport::make_run_files_private(&prefix);
        Ok(private)
    }

    fn await_ready(&self, private: &mut Private) -> Result<(), Fault> {
        let timeout = Duration::from_secs_f64(self.start.startup_timeout_s);
        let deadline = Instant::now() + timeout;
        let mut spell = Spell::new(private.strategy);
        loop {
            match private.exchange.take_status(COMPONENT) {
                Ok(Some(status)) if status.kind == StatusKind::Ready => {
                    if status.fingerprint != self.start.fingerprint {
                        let why = if self.start.command.is_some() {
                            "its handshake's fingerprint is not that of the description it printed here when the scenario was loaded (did the program change since?)"
                        } else {
                            "its model description differs from the orchestrator's (the agent runs other code: the same build on both hosts?)"
                        };
                        return Err((Refusal::Transport, why.into()));
                    }
                    return Ok(());
                }
                Ok(Some(status)) => {
                    return Err((
                        Refusal::Failed,
                        format!(
                            "said {:?} where Ready was expected: {}",
                            status.kind, status.message
                        ),
                    ))
                }
                Ok(None) => {}
                Err(e) => return Err((Refusal::Transport, e.to_string())),
            }
            if let Some(how) = private.process.ended() {
                return Err((Refusal::Died, how));
            }
            if self.stop.load(Ordering::Relaxed) {
                return Err((Refusal::Transport, "the run ended".into()));
            }
            if Instant::now() >= deadline {
                return Err((
                    Refusal::TimedOut,
                    format!(
                        "did not connect within the start-up timeout of {} s",
                        timeout.as_secs_f64()
                    ),
                ));
            }
            private
                .exchange
                .wait(&mut spell)
                .map_err(|e| (Refusal::Transport, e.to_string()))?;
        }
    }
}

/// The component's wiring in its private run: the feed first (stepped by the agent),
/// then the component, each of its inputs the feed's output of the same number.
fn fed_wiring(wiring: &ComponentWiring) -> (Wiring, ComponentWiring) {
    let feed = ComponentWiring {
        name: FEED.into(),
        timing: Timing::Discrete,
        outputs: wiring.inputs.len(),
        inputs: Vec::new(),
        input_starts: Vec::new(),
        readers: Vec::new(),
        wakes: String::new(),
        wakes_at_last_instant: String::new(),
        after: String::new(),
    };
    let component = ComponentWiring {
        inputs: (0..wiring.inputs.len())
            .map(|output| InputWire::Connected {
                from: FEED.into(),
                output,
                transform: Transform::IDENTITY,
            })
            .collect(),
        readers: Vec::new(),
        ..wiring.clone()
    };
    let private = Wiring::with_master_hosting(vec![feed, component], &[0, 1], &[true, false]);
    let fed = private.components[COMPONENT].clone();
    (private, fed)
}

/// The ticks of one component, checked, and its answers.
struct Stepper {
    clock_alive: AliveCounter,
    inputs_alive: AliveCounter,
    /// The alive counter of the samples sent back.
    alive: u64,
    values: Vec<f64>,
    step_timeout: Duration,
}

impl Stepper {
    /// Hands a tick to the component and returns its answer (none is owed for a step
    /// of a continuous component at the last instant, which it skips).
    fn handle(&mut self, private: &mut Private, tick: ToAgent) -> Option<FromAgent> {
        let fault = |reason: Refusal, detail: String| Some(FromAgent::Fault { reason, detail });
        let ToAgent::Tick { clock, inputs } = tick;
        if let Err(e) = self.clock_alive.accept(clock.alive) {
            return fault(Refusal::Transport, format!("the run's tick: {e}"));
        }
        let exchange = &mut private.exchange;
        let op = Op::from_wire(clock.op);
        let result = match op {
            Some(Op::Terminate) => return Some(terminate(private)),
            Some(Op::Initialize) => exchange
                .release(
                    Op::Initialize,
                    clock.step,
                    clock.time,
                    clock.step_size,
                    true,
                )
                .map(|()| (Stage::Init, 0)),
            Some(Op::Step) => {
                let Some((header, values)) = inputs else {
                    return fault(
                        Refusal::Transport,
                        "a step's tick came without its inputs".into(),
                    );
                };
                if let Err(e) = self.inputs_alive.accept(header.alive) {
                    return fault(Refusal::Transport, format!("its inputs: {e}"));
                }
                if header.instant != clock.step {
                    return fault(
                        Refusal::Transport,
                        format!(
                            "inputs of instant {} with the tick of step {}",
                            header.instant, clock.step
                        ),
                    );
                }
                let continuous = clock.continuous != 0;
                exchange
                    .release(
                        Op::Step,
                        clock.step,
                        clock.time,
                        clock.step_size,
                        continuous,
                    )
                    .and_then(|()| {
                        exchange.publish(0, Stage::Step, clock.step, clock.time, 0, &values)
                    })
                    .and_then(|()| exchange.wake(COMPONENT))
                    .map(|()| (Stage::Step, clock.step))
            }
            None => return fault(Refusal::Transport, format!("op {} is none", clock.op)),
        };
        let (stage, step) = match result {
            Ok(r) => r,
            Err(e) => return fault(Refusal::Transport, e.to_string()),
        };
        Some(self.await_output(private, stage, step))
    }

    /// The component's sample of the tick, or what happened instead, within the step
    /// timeout.
    fn await_output(&mut self, private: &mut Private, stage: Stage, step: u64) -> FromAgent {
        let fault = |reason: Refusal, detail: String| FromAgent::Fault { reason, detail };
        let deadline = Instant::now() + self.step_timeout;
        let mut spell = Spell::new(private.strategy);
        loop {
            match private.exchange.take_output(COMPONENT, &mut self.values) {
                Ok(Some(sample)) if sample.stage == Stage::Failed => {
                    let message = last_status(private, StatusKind::Failed)
                        .unwrap_or_else(|| format!("failed at instant {}", sample.instant));
                    return fault(Refusal::Failed, message);
                }
                Ok(Some(sample)) => {
                    let ended = match sample.stage {
                        Stage::Ended => Some(
                            last_status(private, StatusKind::EndRequested)
                                .unwrap_or_else(|| "it asked to end the simulation".into()),
                        ),
                        s if s == stage => None,
                        other => {
                            return fault(
                                Refusal::Transport,
                                format!("sent {other:?} where {stage:?} was due"),
                            )
                        }
                    };
                    self.alive += 1;
                    let mut header = OutputHeader {
                        instant: sample.instant,
                        time: sample.time,
                        alive: self.alive,
                        compute_ns: sample.compute_ns,
                        stage: sample.stage as u32,
                        count: self.values.len() as u32,
                        crc: 0,
                        reserved: 0,
                    };
                    header.crc = integrity::output_crc(&header, &self.values);
                    return FromAgent::Output {
                        header,
                        values: self.values.clone(),
                        ended,
                    };
                }
                Ok(None) => {}
                Err(e) => return fault(Refusal::Transport, e.to_string()),
            }
            if let Some(how) = private.process.ended() {
                return fault(Refusal::Died, how);
            }
            if Instant::now() >= deadline {
                // It is killed when the run ends, which this answer brings about.
                return fault(
                    Refusal::TimedOut,
                    format!(
                        "did not answer {stage:?} of step {step} within the step timeout of {} s on the agent",
                        self.step_timeout.as_secs_f64()
                    ),
                );
            }
            if let Err(e) = private.exchange.wait(&mut spell) {
                return fault(Refusal::Transport, e.to_string());
            }
        }
    }
}

/// Asks the component to terminate and waits (a bound) for it to say so.
fn terminate(private: &mut Private) -> FromAgent {
    if let Err(e) = private.exchange.release(Op::Terminate, 0, 0.0, 0.0, false) {
        return FromAgent::Fault {
            reason: Refusal::Transport,
            detail: e.to_string(),
        };
    }
    let deadline = Instant::now() + TERMINATE_GRACE;
    let mut spell = Spell::new(private.strategy);
    loop {
        if let Ok(Some(status)) = private.exchange.take_status(COMPONENT) {
            if status.kind == StatusKind::Terminated {
                return FromAgent::Terminated {
                    message: status.message,
                };
            }
        }
        if let Some(how) = private.process.ended() {
            return FromAgent::Fault {
                reason: Refusal::Died,
                detail: how,
            };
        }
        if Instant::now() >= deadline || private.exchange.wait(&mut spell).is_err() {
            return FromAgent::Fault {
                reason: Refusal::TimedOut,
                detail: format!(
                    "did not terminate within {} s on the agent",
                    TERMINATE_GRACE.as_secs()
                ),
            };
        }
    }
}

/// The message of its last status report of `kind` (reported before the sample).
fn last_status(private: &mut Private, kind: StatusKind) -> Option<String> {
    let mut message = None;
    while let Ok(Some(status)) = private.exchange.take_status(COMPONENT) {
        if status.kind == kind {
            message = Some(status.message);
        }
    }
    message
}

fn params_path(folder: &std::path::Path, name: &str) -> PathBuf {
    folder.join(format!("{name}.params.toml"))
}

fn launch_path(folder: &std::path::Path, name: &str) -> PathBuf {
    folder.join(format!("{name}.launch.toml"))
}

fn stderr_path(folder: &std::path::Path, name: &str) -> PathBuf {
    folder.join(format!("{name}.stderr.log"))
}

fn stderr_tail(path: &std::path::Path) -> String {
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
