//! A component process's end of a run, and the loop that drives a [`cosim::Component`]
//! through the run: ready → initialise → step k, k+1 … → terminate.
//!
//! A component steps `k` when it has the master's tick for `k` and, from every producer it
//! reads, the sample of instant `k` (a discrete producer's step `k`, a continuous one's
//! step `k − 1` or its initial outputs). It then publishes its outputs and wakes the next
//! component of the step's sequence, or the master after the last (see [`crate::wiring`]).
//!
//! Samples that must already be on their way are polled for instead of waited on: when
//! the tick for `k` is here, every continuous producer's instant `k` was delivered before
//! the master released the step; when a discrete producer's step `k` is here, so is the
//! tick. A wait is only ever for something not yet sent, so no wake-up can be lost.

use std::collections::VecDeque;
use std::time::Instant;

use cosim::{Component, ComponentError, Stepped};
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use iceoryx2::service::Service;

use crate::error::TransportError;
use crate::launch::Launch;
use crate::ports::{
    block_on, port_error, service_error, service_name, ClockReader, OutputReader, OutputWriter,
    StatusWriter, Waker, BUFFER, CLOCK, MASTER, OUT, STATUS, WAKE,
};
use crate::samples::{Clock, Op, OutputHeader, Stage, StatusKind, StatusReport};
use crate::wait::EventFlavor;
use crate::wait::{Spell, WaitStrategy};
use crate::wiring::{InputWire, Timing};

/// Why the serve loop ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ServeEnd {
    /// The master asked the component to terminate.
    Terminated,
}

/// How the loop tells the process's watchdog that the run is alive.
pub struct ServeOptions {
    /// Called after every tick of the master's clock the component handled.
    pub on_tick: Box<dyn Fn()>,
}

/// Joins the run the launch file describes and serves it until `Terminate`.
pub fn serve(
    launch: &Launch,
    component: &mut dyn Component,
    fingerprint: u64,
    options: &ServeOptions,
) -> Result<ServeEnd, TransportError> {
    match launch.event_flavor()? {
        EventFlavor::Semaphore => {
            let ports = ComponentPorts::<crate::semaphore_ipc::Service>::open(launch, fingerprint)?;
            run_loop(ports, launch, component, options)
        }
        EventFlavor::Datagram => {
            let ports = ComponentPorts::<crate::datagram_ipc::Service>::open(launch, fingerprint)?;
            run_loop(ports, launch, component, options)
        }
    }
}

/// One producer this component reads: its samples in arrival order, not yet used.
struct Producer<S: Service> {
    name: String,
    timing: Timing,
    reader: OutputReader<S>,
    /// `(stage, instant, values)` of samples taken but not used yet.
    pending: VecDeque<(Stage, u64, Vec<f64>)>,
    /// Value buffers used up, kept for the next samples (no allocation per step).
    spare: Vec<Vec<f64>>,
    /// Width of its output samples.
    width: usize,
    /// Whether this component reads its values (else it only waits for its turn).
    data: bool,
    /// The last step it has published.
    stepped: Option<u64>,
    failed: bool,
}

impl<S: Service> Producer<S> {
    /// Whether step `k` needs nothing more from this producer: its turn, if it is the one
    /// before in the sequence, and the sample of instant `k`, if its values are read.
    fn has_what_step_needs(&self, k: u64, after: &str) -> bool {
        if self.failed {
            return true;
        }
        let turn = self.name != after || self.stepped.is_some_and(|s| s >= k);
        let values = !self.data || self.pending.iter().any(|(_, instant, _)| *instant >= k);
        turn && values
    }

    /// Drops the samples of instants before `step`, keeping their buffers.
    fn discard_before(&mut self, step: u64) {
        while self
            .pending
            .front()
            .is_some_and(|(_, instant, _)| *instant < step)
        {
            if let Some((_, _, values)) = self.pending.pop_front() {
                self.spare.push(values);
            }
        }
    }
}

struct ComponentPorts<S: Service> {
    clock: ClockReader<S>,
    out: OutputWriter<S>,
    status: StatusWriter<S>,
    producers: Vec<Producer<S>>,
    /// One waker per distinct process this one wakes.
    wakers: Vec<Waker<S>>,
    /// Whom to wake after a step: the next of the sequence (or the master), by index
    /// into `wakers`.
    next: usize,
    /// The same at the last instant.
    next_at_last_instant: usize,
    master: usize,
    listener: Listener<S>,
    listener_service: String,
    _node: Node<S>,
}

impl<S: Service> ComponentPorts<S> {
    fn open(launch: &Launch, fingerprint: u64) -> Result<Self, TransportError> {
        let run = launch.run_prefix()?;
        let wiring = &launch.wiring;
        let name = &wiring.name;
        let node = run.node::<S>(name)?;
        let clock_name = format!("{MASTER}/{CLOCK}");
        let clock = node
            .service_builder(&service_name(MASTER, CLOCK)?)
            .publish_subscribe::<Clock>()
            .open()
            .map_err(|e| service_error(&clock_name, e))?
            .subscriber_builder()
            .create()
            .map_err(|e| port_error(&clock_name, "subscriber", e))?;
        let out_name = format!("{name}/{OUT}");
        let out = node
            .service_builder(&service_name(name, OUT)?)
            .publish_subscribe::<[f64]>()
            .user_header::<OutputHeader>()
            .open()
            .map_err(|e| service_error(&out_name, e))?
            .publisher_builder()
            .initial_max_slice_len(wiring.outputs.max(1))
            .create()
            .map_err(|e| port_error(&out_name, "publisher", e))?;
        let status_name = format!("{name}/{STATUS}");
        let status = node
            .service_builder(&service_name(name, STATUS)?)
            .publish_subscribe::<StatusReport>()
            .open()
            .map_err(|e| service_error(&status_name, e))?
            .publisher_builder()
            .create()
            .map_err(|e| port_error(&status_name, "publisher", e))?;
        let mut producers = Vec::new();
        let data_producers = wiring.producers();
        for from in wiring.upstream() {
            let service = format!("{from}/{OUT}");
            let info = launch
                .producers
                .iter()
                .find(|p| p.name == from)
                .ok_or_else(|| {
                    TransportError::setup(format!(
                        "the launch file does not describe producer '{from}'"
                    ))
                })?;
            let subscriber = node
                .service_builder(&service_name(from, OUT)?)
                .publish_subscribe::<[f64]>()
                .user_header::<OutputHeader>()
                .open()
                .map_err(|e| service_error(&service, e))?
                .subscriber_builder()
                .buffer_size(BUFFER)
                .create()
                .map_err(|e| port_error(&service, "subscriber", e))?;
            producers.push(Producer {
                name: from.to_string(),
                timing: info.timing,
                reader: OutputReader::new(service, subscriber),
                pending: VecDeque::with_capacity(BUFFER),
                spare: Vec::new(),
                width: info.outputs,
                data: data_producers.contains(&from),
                stepped: None,
                failed: false,
            });
        }
        let waker = |owner: &str| -> Result<Waker<S>, TransportError> {
            let service = format!("{owner}/{WAKE}");
            let notifier = node
                .service_builder(&service_name(owner, WAKE)?)
                .event()
                .open()
                .map_err(|e| service_error(&service, e))?
                .notifier_builder()
                .create()
                .map_err(|e| port_error(&service, "notifier", e))?;
            Ok(Waker::new(service, notifier))
        };
        let mut targets: Vec<&str> = Vec::new();
        for name in [MASTER, &wiring.wakes, &wiring.wakes_at_last_instant] {
            if !targets.contains(&name) {
                targets.push(name);
            }
        }
        let position = |name: &str| targets.iter().position(|t| *t == name).unwrap_or(0);
        let (next, next_at_last_instant, master) = (
            position(&wiring.wakes),
            position(&wiring.wakes_at_last_instant),
            position(MASTER),
        );
        let wakers = targets
            .iter()
            .map(|t| waker(t))
            .collect::<Result<Vec<_>, _>>()?;
        let listener_service = format!("{name}/{WAKE}");
        let listener = node
            .service_builder(&service_name(name, WAKE)?)
            .event()
            .open()
            .map_err(|e| service_error(&listener_service, e))?
            .listener_builder()
            .create()
            .map_err(|e| port_error(&listener_service, "listener", e))?;
        Ok(ComponentPorts {
            clock: ClockReader::new(clock),
            out: OutputWriter::new(out_name, out),
            status: StatusWriter::new(status_name, status, fingerprint),
            producers,
            wakers,
            next,
            next_at_last_instant,
            master,
            listener,
            listener_service,
            _node: node,
        })
    }

    /// Takes the samples that arrived: with `need = Some(k)`, from each producer only
    /// until it has what step `k` needs (what comes later stays queued, one receive per
    /// producer and step on the usual path); with `None`, everything.
    fn drain_producers(&mut self, need: Option<u64>, after: &str) -> Result<bool, TransportError> {
        let mut arrived = false;
        for p in &mut self.producers {
            loop {
                if need.is_some_and(|k| p.has_what_step_needs(k, after)) {
                    break;
                }
                let width = p.width;
                let mut values = p.spare.pop().unwrap_or_else(|| vec![0.0; width]);
                let Some(sample) = p.reader.take(&mut values)? else {
                    p.spare.push(values);
                    break;
                };
                arrived = true;
                // A producer that asks to end the simulation stepped all the same.
                let stage = match sample.stage {
                    Stage::Ended => Stage::Step,
                    stage => stage,
                };
                if stage == Stage::Step {
                    let step = match p.timing {
                        Timing::Discrete => sample.instant,
                        Timing::Continuous => sample.instant.saturating_sub(1),
                    };
                    p.stepped = Some(p.stepped.map_or(step, |s| s.max(step)));
                }
                match stage {
                    Stage::Failed => {
                        p.failed = true;
                        p.spare.push(values);
                    }
                    // A discrete producer's initial outputs are never read: its step-0
                    // outputs are the ones at t_0. And a component that only waits for
                    // its turn keeps no values.
                    Stage::Init if p.timing == Timing::Discrete => p.spare.push(values),
                    _ if !p.data => p.spare.push(values),
                    stage => p.pending.push_back((stage, sample.instant, values)),
                }
            }
        }
        Ok(arrived)
    }
}

/// What the loop is waiting for before it can act on the oldest tick.
enum Readiness {
    /// Everything is here.
    Ready,
    /// Something already sent has not arrived: poll.
    InFlight,
    /// Something not yet sent: wait.
    Waiting,
    /// A producer failed: only `Terminate` can come.
    UpstreamFailed,
}

fn run_loop<S: Service>(
    mut ports: ComponentPorts<S>,
    launch: &Launch,
    component: &mut dyn Component,
    options: &ServeOptions,
) -> Result<ServeEnd, TransportError> {
    let wiring = &launch.wiring;
    let strategy = launch.wait_strategy()?;
    let mut outputs = vec![0.0; wiring.outputs];
    let mut inputs = wiring.input_starts.clone();
    let mut ticks: VecDeque<(Op, Clock)> = VecDeque::with_capacity(BUFFER);
    ports.status.report(StatusKind::Ready, 0, "")?;
    let mut spell = Spell::new(strategy);
    // How long a sample already on its way is polled for before the loop blocks (the
    // master nudges a late component): a poll that never ends would hold the CPU, and
    // under SCHED_FIFO hold it from everything of lower priority.
    let mut in_flight = Spell::new(WaitStrategy::Spin);
    // The last step this component has taken (or skipped, at the last instant).
    let mut last_step: Option<u64> = None;
    // Whether the component woke from a blocking wait unable to act: then it reads every
    // tick queued (a terminate may wait behind a step that cannot complete). Otherwise it
    // reads only what its next step needs, so that a poll costs a receive or two.
    let mut look_at_all = false;
    loop {
        let next_step = last_step.map_or(0, |s| s + 1);
        let mut arrived = match ports.drain_producers(Some(next_step), &wiring.after) {
            Ok(arrived) => arrived,
            Err(e) => return refuse_and_end(ports, component, next_step, &e),
        };
        while look_at_all || ticks.is_empty() {
            let tick = match ports.clock.take() {
                Ok(Some(tick)) => tick,
                Ok(None) => break,
                Err(e) => return refuse_and_end(ports, component, next_step, &e),
            };
            ticks.push_back(tick);
            arrived = true;
        }
        look_at_all = false;
        if arrived {
            spell.reset();
            in_flight.reset();
        }
        // Terminate wins over anything still queued: a step that cannot complete (a
        // producer died) must not keep the component from ending.
        if let Some(&(_, clock)) = ticks.iter().find(|(op, _)| *op == Op::Terminate) {
            let result = component.terminate();
            let message = result.err().map(|e| e.message).unwrap_or_default();
            ports
                .status
                .report(StatusKind::Terminated, clock.step, &message)?;
            return Ok(ServeEnd::Terminated);
        }
        let Some(&(op, clock)) = ticks.front() else {
            // A discrete producer has published a step this component has no tick for
            // yet: the tick is on its way.
            let tick_in_flight = ports.producers.iter().any(|p| {
                p.timing == Timing::Discrete
                    && p.stepped
                        .is_some_and(|s| last_step.is_none_or(|done| s > done))
            });
            look_at_all = wait(&ports, &mut spell, tick_in_flight.then_some(&mut in_flight))?;
            continue;
        };
        match op {
            // Handled above, wherever it is in the queue.
            Op::Terminate => {}
            Op::Initialize => {
                ticks.pop_front();
                (options.on_tick)();
                let started = Instant::now();
                let result = component
                    .initialize(clock.time, &wiring.input_starts, &mut outputs)
                    .map(|()| Stepped::Done);
                let took = elapsed_ns(started);
                finish(
                    &mut ports,
                    result,
                    Stage::Init,
                    clock,
                    0,
                    took,
                    &outputs,
                    strategy,
                    true,
                )?;
            }
            Op::Step => {
                let continuous_stage = clock.continuous != 0;
                if wiring.timing == Timing::Continuous && !continuous_stage {
                    // The last instant: only the discrete components produce its row.
                    ticks.pop_front();
                    last_step = Some(clock.step);
                    (options.on_tick)();
                    continue;
                }
                match gather(&mut ports, wiring, clock.step, &mut inputs)? {
                    Readiness::Ready => {
                        ticks.pop_front();
                        last_step = Some(clock.step);
                        (options.on_tick)();
                        let started = Instant::now();
                        let result =
                            component.do_step(clock.time, clock.step_size, &inputs, &mut outputs);
                        let took = elapsed_ns(started);
                        let instant = match wiring.timing {
                            Timing::Discrete => clock.step,
                            Timing::Continuous => clock.step + 1,
                        };
                        let at = Clock {
                            time: match wiring.timing {
                                Timing::Discrete => clock.time,
                                Timing::Continuous => clock.time + clock.step_size,
                            },
                            ..clock
                        };
                        // This step's inputs are used up: what stays pending is later.
                        for p in &mut ports.producers {
                            p.discard_before(clock.step + 1);
                        }
                        finish(
                            &mut ports,
                            result,
                            Stage::Step,
                            at,
                            instant,
                            took,
                            &outputs,
                            strategy,
                            continuous_stage,
                        )?;
                        if ticks.is_empty() {
                            // Whatever concerns this component next — its next turn, a
                            // terminate — comes with a wake-up: sleep now rather than look
                            // through every service again first. A wake-up taken here
                            // may be the terminate's: then read every tick queued.
                            look_at_all = wait(&ports, &mut spell, None)?;
                        }
                    }
                    Readiness::InFlight => {
                        look_at_all = wait(&ports, &mut spell, Some(&mut in_flight))?;
                    }
                    Readiness::Waiting | Readiness::UpstreamFailed => {
                        look_at_all = wait(&ports, &mut spell, None)?;
                    }
                }
            }
        }
    }
}

/// A sample this component read was corrupt or out of protocol: it does not step on it.
/// It reports why (the master names it, the producer and the step), tells its readers not
/// to wait, and waits for the master's Terminate — reading nothing else, which might be
/// corrupt too — until the master ends the run.
fn refuse_and_end<S: Service>(
    mut ports: ComponentPorts<S>,
    component: &mut dyn Component,
    step: u64,
    error: &TransportError,
) -> Result<ServeEnd, TransportError> {
    ports
        .status
        .report(StatusKind::Failed, step, &error.to_string())?;
    ports.out.publish(Stage::Failed, step, f64::NAN, 0, &[])?;
    ports.wakers[ports.master].wake()?;
    loop {
        // A corrupt tick is no terminate; only a good one ends the wait.
        match ports.clock.take() {
            Ok(Some((Op::Terminate, clock))) => {
                let result = component.terminate();
                let message = result.err().map(|e| e.message).unwrap_or_default();
                ports
                    .status
                    .report(StatusKind::Terminated, clock.step, &message)?;
                return Ok(ServeEnd::Terminated);
            }
            Ok(Some(_)) | Err(_) => continue,
            Ok(None) => {
                block_on(&ports.listener, &ports.listener_service)?;
            }
        }
    }
}

/// Publishes what a lifecycle call produced and wakes who needs it; a failure is published
/// as a `Failed` sample (so that readers do not wait for it) and a status report, a
/// request to end the simulation as an `Ended` sample after its status report.
#[allow(clippy::too_many_arguments)]
fn finish<S: Service>(
    ports: &mut ComponentPorts<S>,
    result: Result<Stepped, ComponentError>,
    stage: Stage,
    at: Clock,
    instant: u64,
    compute_ns: u64,
    outputs: &[f64],
    strategy: WaitStrategy,
    continuous_stage: bool,
) -> Result<(), TransportError> {
    let (stepped, failure) = match result {
        Ok(stepped) => (Some(stepped), None),
        Err(e) => (None, Some(e)),
    };
    match (&stepped, &failure) {
        (
            Some(Stepped::EndRequested {
                at: reached,
                reason,
            }),
            _,
        ) => {
            ports
                .status
                .report(StatusKind::EndRequested, at.step, reason)?;
            ports
                .out
                .publish(Stage::Ended, instant, *reached, compute_ns, outputs)?;
        }
        (Some(Stepped::Done), _) | (None, None) => ports
            .out
            .publish(stage, instant, at.time, compute_ns, outputs)?,
        (None, Some(e)) => {
            // The report first: when the master sees the failed sample, it is there.
            ports
                .status
                .report(StatusKind::Failed, at.step, &e.message)?;
            ports
                .out
                .publish(Stage::Failed, instant, at.time, compute_ns, &[])?;
        }
    }
    if !strategy.notifies() {
        return Ok(());
    }
    let whom = match (stage, &failure) {
        (Stage::Step, None) if continuous_stage => ports.next,
        (Stage::Step, None) => ports.next_at_last_instant,
        // An initial sample, or a failure: the master decides what comes next.
        _ => ports.master,
    };
    ports.wakers[whom].wake()
}

/// Fills `inputs` with the values of instant `step`, if every producer's sample is here.
fn gather<S: Service>(
    ports: &mut ComponentPorts<S>,
    wiring: &crate::wiring::ComponentWiring,
    step: u64,
    inputs: &mut [f64],
) -> Result<Readiness, TransportError> {
    let mut in_flight = false;
    let mut waiting = false;
    for p in &mut ports.producers {
        if p.failed {
            return Ok(Readiness::UpstreamFailed);
        }
        // The one before in the sequence must have had its turn at this step.
        if p.name == wiring.after && p.stepped.is_none_or(|s| s < step) {
            waiting = true;
        }
        if !p.data {
            continue;
        }
        // Samples of earlier instants are used up.
        p.discard_before(step);
        match p.pending.front() {
            Some((_, instant, _)) if *instant == step => {}
            Some((_, instant, _)) => {
                return Err(TransportError::Protocol {
                    service: p.reader.service().to_string(),
                    detail: format!(
                        "'{}' sent instant {instant} while {step} was still missing",
                        p.name
                    ),
                })
            }
            None if p.timing == Timing::Continuous => in_flight = true,
            None => waiting = true,
        }
    }
    if waiting {
        return Ok(Readiness::Waiting);
    }
    if in_flight {
        return Ok(Readiness::InFlight);
    }
    for (value, wire) in inputs.iter_mut().zip(&wiring.inputs) {
        if let InputWire::Connected {
            from,
            output,
            transform,
        } = wire
        {
            if let Some(p) = ports.producers.iter().find(|p| &p.name == from) {
                if let Some((_, _, values)) = p.pending.front() {
                    *value =
                        transform
                            .apply(values[*output])
                            .map_err(|e| TransportError::Unmapped {
                                detail: e.to_string(),
                            })?;
                }
            }
        }
    }
    Ok(Readiness::Ready)
}

/// Polls once (a yield) or blocks until woken; returns whether it blocked. `in_flight`:
/// what is awaited was sent already, so it is polled for, within that spell's budget.
fn wait<S: Service>(
    ports: &ComponentPorts<S>,
    spell: &mut Spell,
    in_flight: Option<&mut Spell>,
) -> Result<bool, TransportError> {
    if in_flight.is_some_and(|s| s.polls()) || spell.polls() {
        std::thread::yield_now();
        return Ok(false);
    }
    block_on(&ports.listener, &ports.listener_service).map(|_| true)
}

fn elapsed_ns(since: Instant) -> u64 {
    u64::try_from(since.elapsed().as_nanos()).unwrap_or(u64::MAX)
}
