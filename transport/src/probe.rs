//! The far side of one component, for the conformance check (`orchestrator
//! check-component`): a run of that component alone, whose master and whose one producer
//! (the feed, which stands for everything the component reads) are both this end. It
//! ticks the clock, publishes the feed's samples, reads the component's outputs and
//! reports, waits with a timeout, and can send what a conforming master never sends — a
//! tick whose CRC is wrong — to see it refused.

use std::time::Duration;

use iceoryx2::prelude::*;
use iceoryx2::service::Service;

use crate::error::TransportError;
use crate::master::{MasterExchange, MasterPorts};
use crate::ports::{
    port_error, service_error, service_name, OutputSample, OutputWriter, Status, OUT,
};
use crate::prefix::RunPrefix;
use crate::samples::{Op, OutputHeader, Stage};
use crate::wait::{EventFlavor, WaitStrategy};
use crate::wiring::Wiring;

/// What the conformance check does with the transport.
pub trait Probe {
    /// Ticks the clock as the master does (and wakes as the master wakes).
    fn release(
        &mut self,
        op: Op,
        step: u64,
        time: f64,
        step_size: f64,
        continuous: bool,
    ) -> Result<(), TransportError>;

    /// Ticks the clock with a tick whose CRC is wrong.
    fn release_corrupted(
        &mut self,
        op: Op,
        step: u64,
        time: f64,
        step_size: f64,
        continuous: bool,
    ) -> Result<(), TransportError>;

    /// Publishes one sample of the feed.
    fn publish_feed(
        &mut self,
        stage: Stage,
        instant: u64,
        time: f64,
        values: &[f64],
    ) -> Result<(), TransportError>;

    /// Wakes component `c` of the wiring.
    fn wake(&self, c: usize) -> Result<(), TransportError>;

    /// Component `c`'s next output sample, its values copied into `values`.
    fn take_output(
        &mut self,
        c: usize,
        values: &mut [f64],
    ) -> Result<Option<OutputSample>, TransportError>;

    /// Component `c`'s next status report.
    fn take_status(&mut self, c: usize) -> Result<Option<Status>, TransportError>;

    /// Waits until `master/wake` is notified or `timeout` passed; whether it was notified.
    fn wait_for(&self, timeout: Duration) -> Result<bool, TransportError>;
}

/// Creates the services of `wiring` (whose component `feed` this end publishes for) and
/// the probe's ports on them.
pub fn create_probe(
    run: &RunPrefix,
    wiring: &Wiring,
    feed: &str,
    flavor: EventFlavor,
) -> Result<Box<dyn Probe>, TransportError> {
    Ok(match flavor {
        EventFlavor::Semaphore => Box::new(ProbePorts::<crate::semaphore_ipc::Service>::create(
            run, wiring, feed,
        )?),
        EventFlavor::Datagram => Box::new(ProbePorts::<crate::datagram_ipc::Service>::create(
            run, wiring, feed,
        )?),
    })
}

struct ProbePorts<S: Service> {
    feed: OutputWriter<S>,
    _feed_node: Node<S>,
    // Declared last: its node removes the run's services when dropped.
    master: MasterPorts<S>,
}

impl<S: Service> ProbePorts<S> {
    fn create(run: &RunPrefix, wiring: &Wiring, feed: &str) -> Result<Self, TransportError> {
        let master = MasterPorts::<S>::create(run, wiring, WaitStrategy::Blocking)?;
        let width = wiring
            .index(feed)
            .map_or(0, |i| wiring.components[i].outputs);
        let node = run.node::<S>(feed)?;
        let out_name = format!("{feed}/{OUT}");
        let publisher = node
            .service_builder(&service_name(feed, OUT)?)
            .publish_subscribe::<[f64]>()
            .user_header::<OutputHeader>()
            .open()
            .map_err(|e| service_error(&out_name, e))?
            .publisher_builder()
            .initial_max_slice_len(width.max(1))
            .create()
            .map_err(|e| port_error(&out_name, "publisher", e))?;
        Ok(ProbePorts {
            feed: OutputWriter::new(out_name, publisher),
            _feed_node: node,
            master,
        })
    }
}

impl<S: Service> Probe for ProbePorts<S> {
    fn release(
        &mut self,
        op: Op,
        step: u64,
        time: f64,
        step_size: f64,
        continuous: bool,
    ) -> Result<(), TransportError> {
        self.master.release(op, step, time, step_size, continuous)
    }

    fn release_corrupted(
        &mut self,
        op: Op,
        step: u64,
        time: f64,
        step_size: f64,
        continuous: bool,
    ) -> Result<(), TransportError> {
        self.master
            .clock
            .tick_corrupted(op, step, time, step_size, continuous)
    }

    fn publish_feed(
        &mut self,
        stage: Stage,
        instant: u64,
        time: f64,
        values: &[f64],
    ) -> Result<(), TransportError> {
        self.feed.publish(stage, instant, time, 0, values)
    }

    fn wake(&self, c: usize) -> Result<(), TransportError> {
        self.master.wake(c)
    }

    fn take_output(
        &mut self,
        c: usize,
        values: &mut [f64],
    ) -> Result<Option<OutputSample>, TransportError> {
        self.master.take_output(c, values)
    }

    fn take_status(&mut self, c: usize) -> Result<Option<Status>, TransportError> {
        self.master.take_status(c)
    }

    fn wait_for(&self, timeout: Duration) -> Result<bool, TransportError> {
        self.master
            .listener
            .timed_wait(|_| {}, timeout)
            .map(|woken| woken > 0)
            .map_err(|e| TransportError::Wait {
                service: self.master.listener_service.clone(),
                detail: format!("{e:?}"),
            })
    }
}
