//! The typed ends of a run's services, shared by both sides: each writer stamps its
//! samples' alive counter and CRC, each reader checks them, every error names the service.

use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::Service;

use crate::error::{port_detail, TransportError};
use crate::integrity::{self, AliveCounter, IntegrityError};
use crate::samples::{
    encode_message, Clock, Op, OutputHeader, Stage, StatusKind, StatusReport, MAX_MESSAGE_BYTES,
};

/// Samples a reader may hold unread: a lockstep run never has more than two in flight per
/// service; the rest is slack. The alive counter finds any that were overwritten.
pub(crate) const BUFFER: usize = 4;

/// The service names of a run, under its prefix.
pub(crate) fn service_name(owner: &str, endpoint: &str) -> Result<ServiceName, TransportError> {
    let name = format!("{owner}/{endpoint}");
    ServiceName::new(&name)
        .map_err(|e| TransportError::setup(format!("service name '{name}': {e:?}")))
}

pub(crate) const MASTER: &str = "master";
pub(crate) const OUT: &str = "out";
pub(crate) const STATUS: &str = "status";
pub(crate) const WAKE: &str = "wake";
pub(crate) const CLOCK: &str = "clock";

/// An output sample as a reader sees it; its values were copied into the reader's buffer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutputSample {
    pub stage: Stage,
    /// The step counter of the values' instant.
    pub instant: u64,
    pub time: f64,
    /// How long the producer's lifecycle call took [ns].
    pub compute_ns: u64,
}

/// Writes a component's output samples.
pub(crate) struct OutputWriter<S: Service> {
    service: String,
    publisher: Publisher<S, [f64], OutputHeader>,
    alive: u64,
}

impl<S: Service> OutputWriter<S> {
    pub fn new(service: String, publisher: Publisher<S, [f64], OutputHeader>) -> Self {
        OutputWriter {
            service,
            publisher,
            alive: 0,
        }
    }

    /// Loans a slice exactly as long as `values`, writes header and values in place, sends.
    pub fn publish(
        &mut self,
        stage: Stage,
        instant: u64,
        time: f64,
        compute_ns: u64,
        values: &[f64],
    ) -> Result<(), TransportError> {
        self.alive += 1;
        let mut header = OutputHeader {
            instant,
            time,
            alive: self.alive,
            compute_ns,
            stage: stage as u32,
            count: values.len() as u32,
            crc: 0,
            reserved: 0,
        };
        header.crc = integrity::output_crc(&header, values);
        let mut sample = self
            .publisher
            .loan_slice_uninit(values.len())
            .map_err(TransportError::loan(&self.service))?;
        *sample.user_header_mut() = header;
        sample
            .write_from_slice(values)
            .send()
            .map_err(TransportError::send(&self.service))?;
        Ok(())
    }
}

/// Reads one component's output samples, checking each.
pub(crate) struct OutputReader<S: Service> {
    service: String,
    subscriber: Subscriber<S, [f64], OutputHeader>,
    alive: AliveCounter,
}

impl<S: Service> OutputReader<S> {
    pub fn new(service: String, subscriber: Subscriber<S, [f64], OutputHeader>) -> Self {
        OutputReader {
            service,
            subscriber,
            alive: AliveCounter::default(),
        }
    }

    pub fn service(&self) -> &str {
        &self.service
    }

    /// Takes the next sample, if one arrived: checked, its values copied into `values`
    /// (which must be as long as the producer's outputs; a `Failed` sample has none).
    pub fn take(&mut self, values: &mut [f64]) -> Result<Option<OutputSample>, TransportError> {
        let Some(sample) = self
            .subscriber
            .receive()
            .map_err(TransportError::receive(&self.service))?
        else {
            return Ok(None);
        };
        let header = *sample.user_header();
        let payload = sample.payload();
        let integrity = |detail: IntegrityError| TransportError::Integrity {
            service: self.service.clone(),
            detail: format!("sample for instant {}: {detail}", header.instant),
        };
        let protocol = |detail: String| TransportError::Protocol {
            service: self.service.clone(),
            detail,
        };
        let count = header.count as usize;
        if count > payload.len() {
            return Err(integrity(IntegrityError::Count {
                counted: count,
                held: payload.len(),
            }));
        }
        let carried = &payload[..count];
        // Copy first, then check the copy: what is checked is what is used, whatever
        // another process writes into the shared sample in between.
        let checked: &[f64] = if count == values.len() {
            values.copy_from_slice(carried);
            values
        } else {
            carried
        };
        integrity::check_crc(header.crc, integrity::output_crc(&header, checked))
            .map_err(integrity)?;
        self.alive.accept(header.alive).map_err(integrity)?;
        let stage = Stage::from_wire(header.stage)
            .ok_or_else(|| protocol(format!("unknown stage {}", header.stage)))?;
        if stage != Stage::Failed && count != values.len() {
            return Err(protocol(format!(
                "{count} values where {} outputs are declared",
                values.len()
            )));
        }
        Ok(Some(OutputSample {
            stage,
            instant: header.instant,
            time: header.time,
            compute_ns: header.compute_ns,
        }))
    }
}

/// The master's clock, as one of its publisher.
pub(crate) struct ClockWriter<S: Service> {
    publisher: Publisher<S, Clock, ()>,
    alive: u64,
}

impl<S: Service> ClockWriter<S> {
    pub fn new(publisher: Publisher<S, Clock, ()>) -> Self {
        ClockWriter {
            publisher,
            alive: 0,
        }
    }

    pub fn tick(
        &mut self,
        op: Op,
        step: u64,
        time: f64,
        step_size: f64,
        continuous: bool,
    ) -> Result<(), TransportError> {
        self.send(op, step, time, step_size, continuous, false)
    }

    /// A tick whose CRC is wrong (every bit flipped): what a conforming master never
    /// sends, for the conformance check to see it refused.
    pub fn tick_corrupted(
        &mut self,
        op: Op,
        step: u64,
        time: f64,
        step_size: f64,
        continuous: bool,
    ) -> Result<(), TransportError> {
        self.send(op, step, time, step_size, continuous, true)
    }

    fn send(
        &mut self,
        op: Op,
        step: u64,
        time: f64,
        step_size: f64,
        continuous: bool,
        corrupt: bool,
    ) -> Result<(), TransportError> {
        let service = || format!("{MASTER}/{CLOCK}");
        self.alive += 1;
        let mut clock = Clock {
            alive: self.alive,
            step,
            time,
            step_size,
            op: op as u32,
            continuous: u32::from(continuous),
            crc: 0,
            reserved: 0,
        };
        clock.crc = integrity::clock_crc(&clock);
        if corrupt {
            clock.crc = !clock.crc;
        }
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(|e| TransportError::Loan {
                service: service(),
                detail: format!("{e:?}"),
            })?;
        sample
            .write_payload(clock)
            .send()
            .map_err(|e| TransportError::Send {
                service: service(),
                detail: format!("{e:?}"),
            })?;
        Ok(())
    }
}

/// A component's view of the master's clock.
pub(crate) struct ClockReader<S: Service> {
    subscriber: Subscriber<S, Clock, ()>,
    alive: AliveCounter,
}

impl<S: Service> ClockReader<S> {
    pub fn new(subscriber: Subscriber<S, Clock, ()>) -> Self {
        ClockReader {
            subscriber,
            alive: AliveCounter::default(),
        }
    }

    pub fn take(&mut self) -> Result<Option<(Op, Clock)>, TransportError> {
        let service = || format!("{MASTER}/{CLOCK}");
        let Some(sample) = self
            .subscriber
            .receive()
            .map_err(|e| TransportError::Receive {
                service: service(),
                detail: format!("{e:?}"),
            })?
        else {
            return Ok(None);
        };
        let clock = *sample.payload();
        let integrity = |detail: IntegrityError| TransportError::Integrity {
            service: service(),
            detail: format!("tick for step {}: {detail}", clock.step),
        };
        integrity::check_crc(clock.crc, integrity::clock_crc(&clock)).map_err(integrity)?;
        self.alive.accept(clock.alive).map_err(integrity)?;
        let op = Op::from_wire(clock.op).ok_or_else(|| TransportError::Protocol {
            service: service(),
            detail: format!("unknown op {}", clock.op),
        })?;
        Ok(Some((op, clock)))
    }
}

/// A status report as the master reads it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Status {
    pub kind: StatusKind,
    pub fingerprint: u64,
    pub step: u64,
    pub pid: u32,
    pub message: String,
}

pub(crate) struct StatusWriter<S: Service> {
    service: String,
    publisher: Publisher<S, StatusReport, ()>,
    alive: u64,
    fingerprint: u64,
}

impl<S: Service> StatusWriter<S> {
    pub fn new(
        service: String,
        publisher: Publisher<S, StatusReport, ()>,
        fingerprint: u64,
    ) -> Self {
        StatusWriter {
            service,
            publisher,
            alive: 0,
            fingerprint,
        }
    }

    pub fn report(
        &mut self,
        kind: StatusKind,
        step: u64,
        message: &str,
    ) -> Result<(), TransportError> {
        self.alive += 1;
        let mut text = [0u8; MAX_MESSAGE_BYTES];
        let message_len = encode_message(message, &mut text);
        let mut report = StatusReport {
            alive: self.alive,
            fingerprint: self.fingerprint,
            step,
            pid: std::process::id(),
            kind: kind as u32,
            message_len,
            crc: 0,
            message: text,
        };
        report.crc = integrity::status_crc(&report);
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(TransportError::loan(&self.service))?;
        sample
            .write_payload(report)
            .send()
            .map_err(TransportError::send(&self.service))?;
        Ok(())
    }
}

pub(crate) struct StatusReader<S: Service> {
    service: String,
    subscriber: Subscriber<S, StatusReport, ()>,
    alive: AliveCounter,
}

impl<S: Service> StatusReader<S> {
    pub fn new(service: String, subscriber: Subscriber<S, StatusReport, ()>) -> Self {
        StatusReader {
            service,
            subscriber,
            alive: AliveCounter::default(),
        }
    }

    pub fn take(&mut self) -> Result<Option<Status>, TransportError> {
        let Some(sample) = self
            .subscriber
            .receive()
            .map_err(TransportError::receive(&self.service))?
        else {
            return Ok(None);
        };
        let report = *sample.payload();
        let integrity = |detail: IntegrityError| TransportError::Integrity {
            service: self.service.clone(),
            detail: detail.to_string(),
        };
        integrity::check_crc(report.crc, integrity::status_crc(&report)).map_err(integrity)?;
        self.alive.accept(report.alive).map_err(integrity)?;
        let kind = StatusKind::from_wire(report.kind).ok_or_else(|| TransportError::Protocol {
            service: self.service.clone(),
            detail: format!("unknown status {}", report.kind),
        })?;
        Ok(Some(Status {
            kind,
            fingerprint: report.fingerprint,
            step: report.step,
            pid: report.pid,
            message: report.message(),
        }))
    }
}

/// Wakes the listener of one service.
pub(crate) struct Waker<S: Service> {
    service: String,
    notifier: Notifier<S>,
}

impl<S: Service> Waker<S> {
    pub fn new(service: String, notifier: Notifier<S>) -> Self {
        Waker { service, notifier }
    }

    pub fn wake(&self) -> Result<(), TransportError> {
        self.notifier
            .notify()
            .map(|_| ())
            .map_err(TransportError::notify(&self.service))
    }
}

/// Whether a wait ended because someone notified, or because a signal arrived.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Woken {
    Notified,
    Signal,
}

/// Blocks until the listener is notified or a signal interrupts the wait.
pub(crate) fn block_on<S: Service>(
    listener: &Listener<S>,
    service: &str,
) -> Result<Woken, TransportError> {
    woken(listener.blocking_wait(|_| {}), service)
}

/// Blocks until the listener is notified, a signal interrupts the wait, or `bound` has
/// passed (told as a wake-up: the waiter looks and waits again).
pub(crate) fn block_on_at_most<S: Service>(
    listener: &Listener<S>,
    service: &str,
    bound: std::time::Duration,
) -> Result<Woken, TransportError> {
    woken(listener.timed_wait(|_| {}, bound), service)
}

fn woken(waited: Result<u64, ListenerWaitError>, service: &str) -> Result<Woken, TransportError> {
    match waited {
        Ok(_) => Ok(Woken::Notified),
        Err(ListenerWaitError::InterruptSignal) => Ok(Woken::Signal),
        Err(e) => Err(TransportError::Wait {
            service: service.to_string(),
            detail: format!("{e:?}"),
        }),
    }
}

/// Maps a port-creation error to one naming the service and, for a full service, who
/// holds the slot.
pub(crate) fn port_error(
    service: &str,
    port: &'static str,
    e: impl std::fmt::Debug,
) -> TransportError {
    TransportError::Port {
        service: service.to_string(),
        port,
        detail: port_detail(e),
    }
}

pub(crate) fn service_error(service: &str, e: impl std::fmt::Debug) -> TransportError {
    TransportError::Service {
        service: service.to_string(),
        detail: port_detail(e),
    }
}
