//! The orchestrator's end of a run: it creates every service before any component exists
//! (so that no sample can be sent into the void), ticks the clock, reads every output for
//! the log, and reads the components' status reports.

use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use iceoryx2::service::Service;

use crate::error::TransportError;
use crate::ports::{
    block_on, block_on_at_most, port_error, service_error, service_name, ClockWriter, OutputReader,
    OutputSample, OutputWriter, Status, StatusReader, Waker, Woken, BUFFER, CLOCK, MASTER, OUT,
    STATUS, WAKE,
};
use crate::prefix::RunPrefix;
use crate::samples::{Clock, Op, OutputHeader, StatusReport};
use crate::shield::{shield, Shielded};
use crate::wait::EventFlavor;
use crate::wait::{Spell, WaitStrategy};
use crate::wiring::Wiring;

/// What the master does with the transport, whatever carries its events.
pub trait MasterExchange {
    /// Publishes a clock tick and wakes the components it concerns: every one for
    /// `Initialize` and `Terminate`, for a step the first of the step's sequence.
    fn release(
        &mut self,
        op: Op,
        step: u64,
        time: f64,
        step_size: f64,
        continuous: bool,
    ) -> Result<(), TransportError>;

    /// Takes component `c`'s next output sample, its values copied into `values`.
    fn take_output(
        &mut self,
        c: usize,
        values: &mut [f64],
    ) -> Result<Option<OutputSample>, TransportError>;

    /// Takes component `c`'s next status report.
    fn take_status(&mut self, c: usize) -> Result<Option<Status>, TransportError>;

    /// Waits for a notification, a signal, or (when the spell polls) one yield.
    fn wait(&self, spell: &mut Spell) -> Result<Woken, TransportError>;

    /// Wakes component `c`: its turn after one the master stepped, or a nudge when a step
    /// is late.
    fn wake(&self, c: usize) -> Result<(), TransportError>;

    /// Publishes the outputs of component `c`, which the master steps itself, as its own
    /// process would: on its output service, for its readers.
    fn publish(
        &mut self,
        c: usize,
        stage: crate::samples::Stage,
        instant: u64,
        time: f64,
        compute_ns: u64,
        values: &[f64],
    ) -> Result<(), TransportError>;

    /// Removes what dead component processes left in the run's services.
    fn clean_up_dead_nodes(&self);
}

/// Creates the run's services and the master's ports on them.
pub fn create_master(
    run: &RunPrefix,
    wiring: &Wiring,
    flavor: EventFlavor,
    strategy: WaitStrategy,
) -> Result<Box<dyn MasterExchange>, TransportError> {
    Ok(match flavor {
        EventFlavor::Semaphore => Box::new(ShieldedMaster::new(MasterPorts::<
            crate::semaphore_ipc::Service,
        >::create(
            run, wiring, strategy
        )?)),
        EventFlavor::Datagram => Box::new(ShieldedMaster::new(MasterPorts::<
            crate::datagram_ipc::Service,
        >::create(
            run, wiring, strategy
        )?)),
    })
}

/// The master's ports, each operation shielded: a panic of iceoryx2 on memory another
/// process altered is a [`TransportError::Corrupted`] naming the service, and the ports
/// are leaked from then on (see [`crate::shield`]).
struct ShieldedMaster<S: Service> {
    ports: Shielded<MasterPorts<S>>,
    /// Per component, its name (for the service an error names).
    names: Vec<String>,
}

impl<S: Service> ShieldedMaster<S> {
    fn new(ports: MasterPorts<S>) -> Self {
        ShieldedMaster {
            names: ports
                .wiring
                .components
                .iter()
                .map(|c| c.name.clone())
                .collect(),
            ports: Shielded::new(ports),
        }
    }
}

impl<S: Service> MasterExchange for ShieldedMaster<S> {
    fn release(
        &mut self,
        op: Op,
        step: u64,
        time: f64,
        step_size: f64,
        continuous: bool,
    ) -> Result<(), TransportError> {
        shield(
            || format!("{MASTER}/{CLOCK}"),
            || self.ports.release(op, step, time, step_size, continuous),
        )
    }

    fn take_output(
        &mut self,
        c: usize,
        values: &mut [f64],
    ) -> Result<Option<OutputSample>, TransportError> {
        let name = &self.names[c];
        shield(
            || format!("{name}/{OUT}"),
            || self.ports.take_output(c, values),
        )
    }

    fn take_status(&mut self, c: usize) -> Result<Option<Status>, TransportError> {
        let name = &self.names[c];
        shield(|| format!("{name}/{STATUS}"), || self.ports.take_status(c))
    }

    fn wait(&self, spell: &mut Spell) -> Result<Woken, TransportError> {
        shield(|| format!("{MASTER}/{WAKE}"), || self.ports.wait(spell))
    }

    fn wake(&self, c: usize) -> Result<(), TransportError> {
        let name = &self.names[c];
        shield(|| format!("{name}/{WAKE}"), || self.ports.wake(c))
    }

    fn publish(
        &mut self,
        c: usize,
        stage: crate::samples::Stage,
        instant: u64,
        time: f64,
        compute_ns: u64,
        values: &[f64],
    ) -> Result<(), TransportError> {
        let name = &self.names[c];
        shield(
            || format!("{name}/{OUT}"),
            || {
                self.ports
                    .publish(c, stage, instant, time, compute_ns, values)
            },
        )
    }

    fn clean_up_dead_nodes(&self) {
        let _ = shield(
            || "the run's nodes".into(),
            || {
                self.ports.clean_up_dead_nodes();
                Ok(())
            },
        );
    }
}

/// Whether the calling thread runs at `SCHED_FIFO` or `SCHED_RR`.
fn real_time_thread() -> bool {
    // SAFETY: sched_getscheduler of the calling thread (pid 0) reads, changes nothing.
    let policy = unsafe { nix::libc::sched_getscheduler(0) };
    policy == nix::libc::SCHED_FIFO || policy == nix::libc::SCHED_RR
}

/// The longest the master blocks before it looks at its deadlines again by itself.
const MASTER_WAIT_BOUND: std::time::Duration = std::time::Duration::from_millis(500);

/// Every notification of a run uses event id 0: a wake-up says "look", never what to
/// look at. A small id range keeps the listener's drain of its bitset short.
const EVENT_IDS: usize = 1;

/// The master's end of one component's output service.
enum OutputPort<S: Service> {
    Read(OutputReader<S>),
    Write(OutputWriter<S>),
}

pub(crate) struct MasterPorts<S: Service> {
    wiring: Wiring,
    strategy: WaitStrategy,
    pub(crate) clock: ClockWriter<S>,
    /// Per component, the master's reader of its outputs, or for one the master steps
    /// itself, the writer.
    outputs: Vec<OutputPort<S>>,
    statuses: Vec<StatusReader<S>>,
    wakers: Vec<Waker<S>>,
    pub(crate) listener: Listener<S>,
    pub(crate) listener_service: String,
    // Declared last: dropped after the ports, which removes the run's services.
    node: Node<S>,
}

impl<S: Service> MasterPorts<S> {
    pub(crate) fn create(
        run: &RunPrefix,
        wiring: &Wiring,
        strategy: WaitStrategy,
    ) -> Result<Self, TransportError> {
        let node = run.node::<S>("orchestrator")?;
        let n = wiring.components.len();
        let wake_name = format!("{MASTER}/{WAKE}");
        // Every component notifies the master, and so does the master's own watchdog.
        let listener = node
            .service_builder(&service_name(MASTER, WAKE)?)
            .event()
            .event_id_max_value(EVENT_IDS)
            .max_notifiers(n + 1)
            .max_listeners(1)
            .max_nodes(n + 2)
            .create()
            .map_err(|e| service_error(&wake_name, e))?
            .listener_builder()
            .create()
            .map_err(|e| port_error(&wake_name, "listener", e))?;
        let clock_name = format!("{MASTER}/{CLOCK}");
        let clock = node
            .service_builder(&service_name(MASTER, CLOCK)?)
            .publish_subscribe::<Clock>()
            .max_publishers(1)
            .max_subscribers(n.max(1))
            .max_nodes(n + 1)
            .subscriber_max_buffer_size(BUFFER)
            .history_size(0)
            .create()
            .map_err(|e| service_error(&clock_name, e))?
            .publisher_builder()
            .create()
            .map_err(|e| port_error(&clock_name, "publisher", e))?;
        let mut outputs = Vec::with_capacity(n);
        let mut statuses = Vec::with_capacity(n);
        let mut wakers = Vec::with_capacity(n);
        for (c, component) in wiring.components.iter().enumerate() {
            let name = &component.name;
            let readers = component.readers.len();
            let out_name = format!("{name}/{OUT}");
            let service = node
                .service_builder(&service_name(name, OUT)?)
                .publish_subscribe::<[f64]>()
                .user_header::<OutputHeader>()
                .max_publishers(1)
                .max_subscribers(readers + 1)
                .max_nodes(readers + 2)
                .subscriber_max_buffer_size(BUFFER)
                .history_size(0)
                .create()
                .map_err(|e| service_error(&out_name, e))?;
            outputs.push(if wiring.in_master[c] {
                let publisher = service
                    .publisher_builder()
                    .initial_max_slice_len(component.outputs.max(1))
                    .create()
                    .map_err(|e| port_error(&out_name, "publisher", e))?;
                OutputPort::Write(OutputWriter::new(out_name, publisher))
            } else {
                let subscriber = service
                    .subscriber_builder()
                    .create()
                    .map_err(|e| port_error(&out_name, "subscriber", e))?;
                OutputPort::Read(OutputReader::new(out_name, subscriber))
            });
            let status_name = format!("{name}/{STATUS}");
            let subscriber = node
                .service_builder(&service_name(name, STATUS)?)
                .publish_subscribe::<StatusReport>()
                .max_publishers(1)
                .max_subscribers(1)
                .max_nodes(2)
                .subscriber_max_buffer_size(BUFFER)
                .history_size(0)
                .create()
                .map_err(|e| service_error(&status_name, e))?
                .subscriber_builder()
                .create()
                .map_err(|e| port_error(&status_name, "subscriber", e))?;
            statuses.push(StatusReader::new(status_name, subscriber));
            let wake_name = format!("{name}/{WAKE}");
            let wakers_of_c = wiring.wakers_of(c);
            let notifier = node
                .service_builder(&service_name(name, WAKE)?)
                .event()
                .event_id_max_value(EVENT_IDS)
                .max_notifiers(wakers_of_c)
                .max_listeners(1)
                .max_nodes(wakers_of_c + 1)
                .create()
                .map_err(|e| service_error(&wake_name, e))?
                .notifier_builder()
                .create()
                .map_err(|e| port_error(&wake_name, "notifier", e))?;
            wakers.push(Waker::new(wake_name, notifier));
        }
        Ok(MasterPorts {
            wiring: wiring.clone(),
            strategy,
            clock: ClockWriter::new(clock),
            outputs,
            statuses,
            wakers,
            listener,
            listener_service: wake_name,
            node,
        })
    }
}

impl<S: Service> MasterExchange for MasterPorts<S> {
    fn release(
        &mut self,
        op: Op,
        step: u64,
        time: f64,
        step_size: f64,
        continuous: bool,
    ) -> Result<(), TransportError> {
        self.clock.tick(op, step, time, step_size, continuous)?;
        if !self.strategy.notifies() {
            return Ok(());
        }
        match op {
            Op::Step => {
                if let Some(first) = self.wiring.release_wakes(continuous) {
                    self.wakers[first].wake()?;
                }
            }
            Op::Initialize | Op::Terminate => {
                for (waker, _) in self
                    .wakers
                    .iter()
                    .zip(&self.wiring.in_master)
                    .filter(|(_, in_master)| !**in_master)
                {
                    waker.wake()?;
                }
            }
        }
        Ok(())
    }

    fn take_output(
        &mut self,
        c: usize,
        values: &mut [f64],
    ) -> Result<Option<OutputSample>, TransportError> {
        match &mut self.outputs[c] {
            OutputPort::Read(reader) => reader.take(values),
            OutputPort::Write(_) => Ok(None),
        }
    }

    fn take_status(&mut self, c: usize) -> Result<Option<Status>, TransportError> {
        self.statuses[c].take()
    }

    fn wait(&self, spell: &mut Spell) -> Result<Woken, TransportError> {
        if spell.polls() {
            std::thread::yield_now();
            return Ok(Woken::Notified);
        }
        // Under a real-time policy, blocking only: iceoryx2's timed wait on semaphore
        // events polls with sched_yield, which at SCHED_FIFO leaves the components of
        // lower priority on this CPU nothing (a run on one CPU stalled at every step).
        // There the watchdog's wake-up alone ends the wait.
        if real_time_thread() {
            return block_on(&self.listener, &self.listener_service);
        }
        // Bounded: the watchdog's wake-ups travel through the run's shared memory, and
        // memory another process altered can swallow them; the master then still looks
        // at its deadlines twice a second.
        block_on_at_most(&self.listener, &self.listener_service, MASTER_WAIT_BOUND)
    }

    fn wake(&self, c: usize) -> Result<(), TransportError> {
        self.wakers[c].wake()
    }

    fn publish(
        &mut self,
        c: usize,
        stage: crate::samples::Stage,
        instant: u64,
        time: f64,
        compute_ns: u64,
        values: &[f64],
    ) -> Result<(), TransportError> {
        match &mut self.outputs[c] {
            OutputPort::Write(writer) => writer.publish(stage, instant, time, compute_ns, values),
            OutputPort::Read(_) => Err(TransportError::setup(format!(
                "'{}' runs in a process of its own: the master does not publish its outputs",
                self.wiring.components[c].name
            ))),
        }
    }

    fn clean_up_dead_nodes(&self) {
        let _ = self.node.try_cleanup_dead_nodes();
    }
}

/// Wakes a waiting master from another thread of the orchestrator (its watchdog): made in
/// that thread, with a node of its own, because iceoryx2's ports stay in their thread.
pub struct MasterWaker {
    wake: Shielded<Box<dyn Fn() -> Result<(), TransportError>>>,
}

impl MasterWaker {
    pub fn open(run: &RunPrefix, flavor: EventFlavor) -> Result<Self, TransportError> {
        match flavor {
            EventFlavor::Semaphore => Self::open_as::<crate::semaphore_ipc::Service>(run),
            EventFlavor::Datagram => Self::open_as::<crate::datagram_ipc::Service>(run),
        }
    }

    fn open_as<S: Service + 'static>(run: &RunPrefix) -> Result<Self, TransportError> {
        let node = run.node::<S>("watchdog")?;
        let name = format!("{MASTER}/{WAKE}");
        let notifier = node
            .service_builder(&service_name(MASTER, WAKE)?)
            .event()
            .open()
            .map_err(|e| service_error(&name, e))?
            .notifier_builder()
            .create()
            .map_err(|e| port_error(&name, "notifier", e))?;
        let waker = Waker::new(name, notifier);
        Ok(MasterWaker {
            wake: Shielded::new(Box::new(move || {
                let _keep = &node;
                waker.wake()
            })),
        })
    }

    pub fn wake(&self) -> Result<(), TransportError> {
        shield(|| format!("{MASTER}/{WAKE}"), || (self.wake)())
    }
}
