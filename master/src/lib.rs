pub mod control;
pub mod pacing;
pub mod timing;

use std::path::PathBuf;
use std::time::{Duration, Instant};

pub use crate::control::{ControlError, OverrideRecord, RunControl, RunState, RunStatus};
pub use crate::timing::PacingRecord;
use hosting::latency::LatencyRecorder;
use hosting::{Backend, EndRequest, Fault, FaultKind, StepRequest};
use scenario::overrides::Override;
use scenario::{NonFinitePolicy, Overrun, Scenario};

/// Sees the signals of every step, in order. An observer that cannot go on (its file
/// cannot be written) stops the run.
pub trait StepObserver {
    fn observe(&mut self, step: u64, time: f64, outputs: &[Vec<f64>]) -> Result<(), ObserverError>;

    /// A paced run's step `step` was timed: `misses` deadlines missed so far (for a
    /// live view; the summary has the full record).
    fn paced(&mut self, _step: u64, _misses: u64) {}

    /// Override `o` was applied before its step, at the step's grid time `time` (so that
    /// its record is kept at once, not only at the end).
    fn overridden(&mut self, _o: &Override, _time: f64) {}
}

/// Why an observer could not go on, or the run's results could not be written: a file
/// of the run (the log, its MDF 4 copy, the timing series) could not be written, or the
/// run was ended under it. The reasons are the I/O errors' texts.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObserverError {
    /// The log's writer could not write a batch of rows.
    #[error("cannot write the log {}: {reason}", file.display())]
    Log { file: PathBuf, reason: String },
    /// The log's writer thread panicked.
    #[error("the writer of {} panicked", file.display())]
    LogWriterPanicked { file: PathBuf },
    /// The MDF 4 copy of the log could not be written.
    #[error("cannot write the MDF 4 log: {reason}")]
    Mdf4 { reason: String },
    /// The timing series could not be written (the reason names the file).
    #[error("{reason}")]
    Timing { reason: String },
    /// The list of the overrides applied could not be written (the reason names the file).
    #[error("{reason}")]
    Overrides { reason: String },
    /// The watchdog took the observers: nothing more is logged.
    #[error("the run was ended by its watchdog")]
    EndedByWatchdog,
}

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq)]
pub enum Stop {
    /// Components failed; every failure of the step is listed.
    Failed {
        step: Option<u64>,
        time: f64,
        faults: Vec<Fault>,
    },
    /// A signal asked the orchestrator to stop: at a step, or (no step) while the run
    /// was starting.
    Interrupted { step: Option<u64>, time: f64 },
    /// An observer (the log) could not take the step.
    Observer {
        step: u64,
        time: f64,
        error: ObserverError,
    },
    /// The run's files could not be written before it started (a full disk).
    Unwritable { error: String },
    /// Its control handle asked it to stop (`by`: who), before step `step`.
    Stopped { step: u64, time: f64, by: String },
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stop::Failed { step, time, faults } => {
                match step {
                    Some(k) => write!(f, "at step {k} (t = {} s): ", time_text(*time))?,
                    None => write!(f, "at initialisation (t = {} s): ", time_text(*time))?,
                }
                let texts: Vec<String> = faults.iter().map(|x| x.to_string()).collect();
                f.write_str(&texts.join("; "))
            }
            Stop::Interrupted {
                step: Some(step),
                time,
            } => {
                write!(f, "interrupted at step {step} (t = {} s)", time_text(*time))
            }
            Stop::Interrupted { step: None, .. } => f.write_str("interrupted while starting"),
            Stop::Observer { step, time, error } => {
                write!(f, "at step {step} (t = {} s): {error}", time_text(*time))
            }
            Stop::Unwritable { error } => write!(f, "before the start: {error}"),
            Stop::Stopped { step, time, by } => write!(
                f,
                "stopped by {by} before step {step} (t = {} s)",
                time_text(*time)
            ),
        }
    }
}

impl Stop {
    /// Why a run that did not get to its first step stopped: a signal that came while it
    /// started (`interrupted`, or a fault that says so) is an interruption, like one
    /// during the steps, whatever else it made fail.
    pub fn from_start_up(t0: f64, faults: Vec<Fault>, interrupted: bool) -> Stop {
        if interrupted || faults.iter().any(|f| f.kind == FaultKind::Interrupted) {
            Stop::Interrupted {
                step: None,
                time: t0,
            }
        } else {
            Stop::Failed {
                step: None,
                time: t0,
                faults,
            }
        }
    }
}

pub use cosim::display::time_text;

/// What a run produced.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Log rows written: steps whose every signal is known.
    pub rows: u64,
    /// Exchange time of each completed step (both stages, all components).
    pub step_latency: LatencyRecorder,
    pub wall_time: Duration,
    pub stop: Option<Stop>,
    /// Outputs that were NaN or infinite (under `on_non_finite = "continue"`).
    pub non_finite: Vec<NonFinite>,
    /// Real-time pacing figures, if the run was paced.
    pub pacing: Option<PacingRecord>,
    /// Every output at the last logged instant.
    pub final_outputs: Vec<Vec<f64>>,
    /// A component asked to end the simulation: the run ended there, completed.
    pub ended: Option<Ended>,
    /// The overrides applied, in order.
    pub overrides: Vec<Override>,
}

/// How a run that a component asked to end ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Ended {
    /// The component that asked (the first of the step, if several did).
    pub component: String,
    /// Where its outputs were valid when it asked.
    pub at: f64,
    pub reason: String,
    /// The last instant logged: `at` itself when that is an instant of the grid, else
    /// the instant before (the component stopped within a step).
    pub last_logged: f64,
}

impl std::fmt::Display for Ended {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "terminated by component '{}' at t = {} s ({})",
            self.component,
            time_text(self.at),
            self.reason
        )?;
        if self.last_logged < self.at {
            write!(
                f,
                "; that is within a step: the log ends at t = {} s",
                time_text(self.last_logged)
            )?;
        }
        Ok(())
    }
}

impl Outcome {
    /// Nothing run yet; `stop` says why, if the run ends here.
    pub fn new(stop: Option<Stop>) -> Outcome {
        Outcome {
            rows: 0,
            step_latency: LatencyRecorder::new(),
            wall_time: Duration::ZERO,
            stop,
            non_finite: Vec::new(),
            pacing: None,
            final_outputs: Vec::new(),
            ended: None,
            overrides: Vec::new(),
        }
    }
}

/// The first time an output was not finite, and how often it was.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NonFinite {
    pub signal: String,
    pub first_step: Option<u64>,
    pub first_time: f64,
    pub first_value: String,
    pub count: u64,
}

/// Runs the scenario to its end, or to the first failure or interruption.
pub fn run(
    scenario: &Scenario,
    backend: &mut dyn Backend,
    observer: &mut dyn StepObserver,
    interrupted: &dyn Fn() -> bool,
) -> Outcome {
    run_with(scenario, backend, observer, interrupted, None)
}

/// [`run`], steered through `control` if given: its commands are taken at each step
/// boundary, and its status kept. The scenario's timed overrides apply either way.
pub fn run_with(
    scenario: &Scenario,
    backend: &mut dyn Backend,
    observer: &mut dyn StepObserver,
    interrupted: &dyn Fn() -> bool,
    control: Option<&RunControl>,
) -> Outcome {
    if let Some(control) = control {
        control.begin(
            scenario.override_table(),
            scenario.run.steps,
            scenario.run.start_time,
            scenario.run.time(scenario.run.steps),
            scenario.components.iter().map(|c| c.name.clone()).collect(),
            scenario.verdicts.iter().map(|v| v.name.clone()).collect(),
        );
    }
    let outcome = run_loop(scenario, backend, observer, interrupted, control);
    if let Some(control) = control {
        let why = match (&outcome.stop, &outcome.ended) {
            (Some(stop), _) => stop.to_string(),
            (None, Some(ended)) => ended.to_string(),
            (None, None) => "completed".to_string(),
        };
        control.update(|s| {
            s.state = RunState::Ended;
            s.ended = Some(why);
        });
    }
    outcome
}

fn run_loop(
    scenario: &Scenario,
    backend: &mut dyn Backend,
    observer: &mut dyn StepObserver,
    interrupted: &dyn Fn() -> bool,
    control: Option<&RunControl>,
) -> Outcome {
    let started = Instant::now();
    let mut master = Master::new(scenario);
    let mut outcome = Outcome {
        pacing: scenario.run.pacing.map(|_| PacingRecord::default()),
        ..Outcome::new(None)
    };
    let t0 = scenario.run.start_time;
    let h = scenario.run.step_size;
    let all: Vec<usize> = (0..scenario.components.len()).collect();
    let initialised = backend
        .initialize(t0, h, &mut master.outputs)
        .and_then(|()| master.check_finite(&all, None, t0, false));
    if let Err(faults) = initialised {
        outcome.stop = Some(Stop::from_start_up(t0, faults, interrupted()));
        outcome.wall_time = started.elapsed();
        outcome.non_finite = master.non_finite;
        return outcome;
    }
    let mut pacer = scenario
        .run
        .pacing
        .map(|p| pacing::Pacer::new(&scenario.run, p));
    // The last instant: the planned one, or the one a component asks to end at.
    let mut last = scenario.run.steps;
    let mut k = 0;
    // The next of the scenario's timed overrides, and how long the run was paused.
    let mut scheduled = scenario.overrides.iter().peekable();
    let mut paused = Duration::ZERO;
    if let Some(control) = control {
        control.update(|s| {
            s.state = RunState::Running;
            for c in &mut s.components {
                c.1 = "stepping".into();
            }
        });
    }
    while k <= last {
        let t = scenario.run.time(k);
        let mut due: Vec<Override> = Vec::new();
        while let Some(o) = scheduled.next_if(|o| o.step <= k) {
            due.push(o.clone());
        }
        if let Some(control) = control {
            let mut pause_began = None;
            let boundary = control.boundary(t, h, interrupted, &mut |now_paused| {
                if now_paused {
                    pause_began = Some(Instant::now());
                } else if let Some(began) = pause_began.take() {
                    let pause = began.elapsed();
                    paused += pause;
                    if let Some(pacer) = &mut pacer {
                        pacer.paused(pause);
                    }
                }
            });
            if let Some(by) = boundary.stop {
                outcome.stop = Some(Stop::Stopped {
                    step: k,
                    time: t,
                    by,
                });
                break;
            }
            if interrupted() {
                outcome.stop = Some(Stop::Interrupted {
                    step: Some(k),
                    time: t,
                });
                break;
            }
            due.extend(
                boundary
                    .overrides
                    .into_iter()
                    .map(|o| Override { step: k, ..o }),
            );
        }
        if let Err(fault) = apply_overrides(backend, due, &mut outcome, control, scenario, observer)
        {
            outcome.stop = Some(Stop::Failed {
                step: Some(k),
                time: t,
                faults: vec![fault],
            });
            break;
        }
        let mut start_jitter_ns = 0;
        if let Some(pacer) = &mut pacer {
            match pacer.start(t, interrupted) {
                Some(late) => start_jitter_ns = late,
                None => {
                    outcome.stop = Some(Stop::Interrupted {
                        step: Some(k),
                        time: t,
                    });
                    break;
                }
            }
        }
        let request = StepRequest {
            step: k,
            time: t,
            step_size: h,
            continuous: k < last,
        };
        let stage_start = Instant::now();
        let stepped = backend.step(&request, &mut master.outputs, &mut master.next);
        let exchange = stage_start.elapsed();
        let (stepped, end_requests) = match stepped {
            Ok(requests) => (Ok(()), requests),
            Err(faults) => (Err(faults), Vec::new()),
        };
        let step = Finished { k, t, last };
        if let Some(stop) = master.finish_step(scenario, step, stepped, observer, &mut outcome) {
            outcome.stop = Some(stop);
            break;
        }
        if let Some(control) = control {
            let running = started.elapsed().saturating_sub(paused).as_secs_f64();
            let misses = outcome.pacing.as_ref().map_or(0, |p| p.miss_count);
            control.update(|s| {
                s.step = Some(k);
                s.time = t;
                s.real_time_factor = if running > 0.0 {
                    (t - t0) / running
                } else {
                    0.0
                };
                s.deadline_misses = misses;
            });
        }
        if let Some(request) = end_requests.first() {
            let ended = ending(scenario, request, k, last);
            // A continuous component that reached the next instant: that instant's row
            // is logged, as at a planned end (the discrete components' last step).
            let next_is_last = ended.last_logged > t;
            outcome.ended = Some(ended);
            if next_is_last {
                last = k + 1;
            } else {
                outcome.final_outputs = master.logged_outputs(scenario, k == last);
                outcome.step_latency.record(exchange);
                break;
            }
        }
        if k == last {
            outcome.final_outputs = master.outputs.clone();
            break;
        }
        outcome.step_latency.record(exchange);
        if let (Some(pacer), Some(record)) = (&mut pacer, &mut outcome.pacing) {
            let offset = pacer.offset_of(t);
            let timing = pacer.finish(k, scenario.run.time(k + 1), start_jitter_ns, exchange);
            record.record(offset, timing);
            record.slipped = Duration::from_nanos(pacer.slipped_ns());
            observer.paced(k, record.miss_count);
            if timing.slack_ns < 0 && pacer.overrun() == Overrun::Abort {
                let late = timing.slack_ns.unsigned_abs() as f64 / 1e3;
                outcome.stop = Some(Stop::Failed {
                    step: Some(k),
                    time: t,
                    faults: vec![Fault {
                        component: "orchestrator".into(),
                        kind: FaultKind::Deadline,
                        detail: format!(
                            "step {k} ended {late:.1} us after its real-time deadline (overrun = \"abort\")"
                        ),
                    }],
                });
                break;
            }
        }
        if interrupted() {
            outcome.stop = Some(Stop::Interrupted {
                step: Some(k),
                time: t,
            });
            break;
        }
        k += 1;
    }
    outcome.wall_time = started.elapsed();
    outcome.non_finite = master.non_finite;
    outcome
}

/// Holds what `due` says at the components, records each override, tells the observer
/// and the control handle; the first that cannot be applied is the fault returned.
fn apply_overrides(
    backend: &mut dyn Backend,
    due: Vec<Override>,
    outcome: &mut Outcome,
    control: Option<&RunControl>,
    scenario: &Scenario,
    observer: &mut dyn StepObserver,
) -> Result<(), Fault> {
    for o in due {
        backend.set_override(&o)?;
        observer.overridden(&o, scenario.run.time(o.step));
        if let Some(control) = control {
            let record = OverrideRecord {
                step: o.step,
                time: scenario.run.time(o.step),
                signal: o.signal.clone(),
                value: o.value,
                who: o.who.clone(),
            };
            control.update(|s| s.overrides.push(record));
        }
        outcome.overrides.push(o);
    }
    Ok(())
}

/// Where a run ends that `request` asks to end in step `k` (of `last`): a discrete
/// component's outputs are those of `t_k`, whose row is the last; a continuous one that
/// reached `t_{k+1}` has that row logged next; one that stopped within the step leaves
/// `t_k` as the last row.
fn ending(scenario: &Scenario, request: &EndRequest, k: u64, last: u64) -> Ended {
    let spec = &scenario.components[request.component];
    let continuous = spec.description.timing == cosim::StepTiming::Continuous;
    let t = scenario.run.time(k);
    let next = scenario.run.time(k + 1);
    // The component's time, read back from the instant it computed: equal to the
    // master's to round-off when it took the whole step.
    let tolerance = 1e-9 * next.abs().max(scenario.run.step_size);
    let last_logged = if continuous && k < last && (request.at - next).abs() <= tolerance {
        next
    } else {
        t
    };
    Ended {
        component: spec.name.clone(),
        at: request.at,
        reason: request.reason.clone(),
        last_logged,
    }
}

/// The step the backend just ran: `k` at `t_k`, of the run's last instant so far.
#[derive(Debug, Clone, Copy)]
struct Finished {
    k: u64,
    t: f64,
    last: u64,
}

/// The signals of the current instant, and the continuous components' next ones.
struct Master<'a> {
    scenario: &'a Scenario,
    outputs: Vec<Vec<f64>>,
    next: Vec<Vec<f64>>,
    non_finite: Vec<NonFinite>,
}

impl<'a> Master<'a> {
    fn new(scenario: &'a Scenario) -> Self {
        let zeros: Vec<Vec<f64>> = scenario
            .components
            .iter()
            .map(|c| vec![0.0; c.description.outputs().count()])
            .collect();
        Master {
            scenario,
            next: zeros.clone(),
            outputs: zeros,
            non_finite: Vec::new(),
        }
    }

    /// After the backend ran step `k`: checks the discrete outputs level by level, logs
    /// the row of `t_k`, checks the continuous outputs of `t_{k+1}` and makes them
    /// current. A failure of the continuous stage still logs the row of `t_k`, whose
    /// values are all known. Returns why the run stops, if it does.
    fn finish_step(
        &mut self,
        scenario: &Scenario,
        Finished { k, t, last }: Finished,
        stepped: Result<(), Vec<Fault>>,
        observer: &mut dyn StepObserver,
        outcome: &mut Outcome,
    ) -> Option<Stop> {
        let failed = |faults| Stop::Failed {
            step: Some(k),
            time: t,
            faults,
        };
        let continuous_only = |faults: &[Fault]| {
            !faults.is_empty()
                && faults.iter().all(|f| {
                    scenario
                        .components
                        .iter()
                        .find(|c| c.name == f.component)
                        .is_some_and(|c| c.description.timing == cosim::StepTiming::Continuous)
                })
        };
        if let Err(faults) = &stepped {
            if faults.iter().any(|f| f.kind == FaultKind::Interrupted) {
                return Some(Stop::Interrupted {
                    step: Some(k),
                    time: t,
                });
            }
            if !continuous_only(faults) {
                return Some(failed(faults.clone()));
            }
        }
        for level in &scenario.plan.discrete_levels {
            if let Err(faults) = self.check_finite(level, Some(k), t, false) {
                return Some(failed(faults));
            }
        }
        if let Err(error) = observer.observe(k, t, &self.outputs) {
            return Some(Stop::Observer {
                step: k,
                time: t,
                error,
            });
        }
        outcome.rows += 1;
        if let Err(faults) = stepped {
            return Some(failed(faults));
        }
        if k == last {
            return None;
        }
        let continuous = &scenario.plan.continuous;
        if let Err(faults) =
            self.check_finite(continuous, Some(k + 1), scenario.run.time(k + 1), true)
        {
            return Some(failed(faults));
        }
        for &c in continuous {
            std::mem::swap(&mut self.outputs[c], &mut self.next[c]);
        }
        None
    }

    /// The outputs of the row just logged: the continuous components' are in `next` again
    /// once they were made current for the next instant (unless this was the last).
    fn logged_outputs(&self, scenario: &Scenario, last: bool) -> Vec<Vec<f64>> {
        let mut outputs = self.outputs.clone();
        if !last {
            for &c in &scenario.plan.continuous {
                outputs[c].clone_from(&self.next[c]);
            }
        }
        outputs
    }

    /// Checks the outputs a group just produced (in `next` for the continuous stage): a
    /// NaN or infinity stops the run naming the signal, or is recorded and let through,
    /// as the config says.
    fn check_finite(
        &mut self,
        group: &[usize],
        step: Option<u64>,
        time: f64,
        in_next: bool,
    ) -> Result<(), Vec<Fault>> {
        let mut faults = Vec::new();
        for &c in group {
            let values = if in_next {
                &self.next[c]
            } else {
                &self.outputs[c]
            };
            for (i, &x) in values.iter().enumerate() {
                if x.is_finite() {
                    continue;
                }
                let spec = &self.scenario.components[c];
                let name = spec
                    .description
                    .outputs()
                    .nth(i)
                    .map_or("?", |v| v.name.as_str());
                let signal = format!("{}.{name}", spec.name);
                match self.non_finite.iter_mut().find(|e| e.signal == signal) {
                    Some(event) => event.count += 1,
                    None => self.non_finite.push(NonFinite {
                        signal: signal.clone(),
                        first_step: step,
                        first_time: time,
                        first_value: x.to_string(),
                        count: 1,
                    }),
                }
                if self.scenario.run.on_non_finite == NonFinitePolicy::Stop {
                    faults.push(Fault {
                        component: spec.name.clone(),
                        kind: FaultKind::Failed,
                        detail: format!("output {signal} is {x}"),
                    });
                }
            }
        }
        if faults.is_empty() {
            Ok(())
        } else {
            Err(faults)
        }
    }
}
