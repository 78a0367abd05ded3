//! The hand-off floor: the least a lockstep over this transport can cost. The master and
//! `n` worker processes pass one 8-byte sample along a chain — master → worker 1 → … →
//! worker n → master — each publishing to the next and waking it, nothing else: no model,
//! no checks, no log. A step of a scenario whose dataflow has `n` levels after the
//! master's release costs at least one such round.

use std::time::{Duration, Instant};

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::Service;
use transport::{EventFlavor, RunPrefix, Spell, TransportError, WaitStrategy};

use crate::candidates::Candidate;
use crate::process;

/// The value that tells a worker to stop.
pub const STOP: u64 = u64::MAX;

/// Why the floor chain could not be built or run.
#[derive(Debug)]
pub enum ChainError {
    /// The run's prefix or a node cannot be made.
    Transport(TransportError),
    /// An iceoryx2 call failed: what was being made or done, and iceoryx2's error.
    Ipc { what: &'static str, detail: String },
    /// A worker cannot be started.
    Spawn(std::io::Error),
    /// The warm-up got no answer from the chain.
    NoAnswer,
    /// A timed wait for the previous stage ran out.
    Timeout,
}

impl std::fmt::Display for ChainError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ChainError::Transport(e) => e.fmt(f),
            ChainError::Ipc { what, detail } => write!(f, "{what}: {detail}"),
            ChainError::Spawn(e) => write!(f, "cannot start a worker: {e}"),
            ChainError::NoAnswer => f.write_str("no worker answered"),
            ChainError::Timeout => f.write_str("no hand-off within the timeout"),
        }
    }
}

impl std::error::Error for ChainError {}

impl From<TransportError> for ChainError {
    fn from(e: TransportError) -> Self {
        ChainError::Transport(e)
    }
}

type Error = ChainError;

fn failed(what: &'static str, e: impl std::fmt::Debug) -> Error {
    ChainError::Ipc {
        what,
        detail: format!("{e:?}"),
    }
}

/// The ends of one link of the chain: what a process reads and whom it wakes.
struct Link<S: Service> {
    input: Subscriber<S, u64, ()>,
    output: Publisher<S, u64, ()>,
    wake_next: Notifier<S>,
    woken: Listener<S>,
    _node: Node<S>,
}

/// Stage `i` of the chain: 0 is the master, 1..=n the workers. Process `i` reads
/// `chain/<i>` and writes `chain/<i+1 mod n+1>`.
fn link<S: Service>(prefix: &RunPrefix, i: usize, n: usize) -> Result<Link<S>, Error> {
    let node = prefix.node::<S>(&format!("chain{i}"))?;
    let next = (i + 1) % (n + 1);
    let name = |stage: usize, what: &str| -> Result<ServiceName, Error> {
        ServiceName::new(&format!("chain/{stage}/{what}")).map_err(|e| failed("name", e))
    };
    let data = |stage: usize| -> Result<_, Error> {
        node.service_builder(&name(stage, "data")?)
            .publish_subscribe::<u64>()
            .subscriber_max_buffer_size(2)
            .history_size(0)
            .open_or_create()
            .map_err(|e| failed("data service", e))
    };
    let wake = |stage: usize| -> Result<_, Error> {
        node.service_builder(&name(stage, "wake")?)
            .event()
            .open_or_create()
            .map_err(|e| failed("wake service", e))
    };
    Ok(Link {
        input: data(i)?
            .subscriber_builder()
            .create()
            .map_err(|e| failed("subscriber", e))?,
        output: data(next)?
            .publisher_builder()
            .create()
            .map_err(|e| failed("publisher", e))?,
        wake_next: wake(next)?
            .notifier_builder()
            .create()
            .map_err(|e| failed("notifier", e))?,
        woken: wake(i)?
            .listener_builder()
            .create()
            .map_err(|e| failed("listener", e))?,
        _node: node,
    })
}

impl<S: Service> Link<S> {
    fn send(&self, value: u64, wait: WaitStrategy) -> Result<(), Error> {
        let sample = self.output.loan_uninit().map_err(|e| failed("loan", e))?;
        sample
            .write_payload(value)
            .send()
            .map_err(|e| failed("send", e))?;
        if wait.notifies() {
            self.wake_next.notify().map_err(|e| failed("notify", e))?;
        }
        Ok(())
    }

    /// The next value from the previous stage. With a timeout (the warm-up, while the
    /// chain connects) the wait is a timed one; without, a blocking one, as the bench's
    /// own processes wait (a semaphore's timed wait polls). A worker whose parent dies is
    /// killed by the kernel; the master is woken by its last worker.
    fn receive(&self, wait: WaitStrategy, timeout: Option<Duration>) -> Result<u64, Error> {
        let deadline = timeout.map(|t| Instant::now() + t);
        let mut spell = Spell::new(wait);
        loop {
            if let Some(sample) = self.input.receive().map_err(|e| failed("receive", e))? {
                return Ok(*sample.payload());
            }
            if deadline.is_some_and(|d| Instant::now() >= d) {
                return Err(ChainError::Timeout);
            }
            if spell.polls() {
                std::thread::yield_now();
            } else if let Some(t) = timeout {
                let _ = self
                    .woken
                    .timed_wait(|_| {}, t.min(Duration::from_millis(20)));
            } else {
                let _ = self.woken.blocking_wait(|_| {});
            }
        }
    }
}

/// A worker of the chain: passes every value on until [`STOP`].
pub fn serve(prefix: &RunPrefix, i: usize, n: usize, candidate: &Candidate) -> Result<(), Error> {
    match candidate.events {
        EventFlavor::Semaphore => {
            serve_as::<transport::semaphore_ipc::Service>(prefix, i, n, candidate.wait)
        }
        EventFlavor::Datagram => {
            serve_as::<transport::datagram_ipc::Service>(prefix, i, n, candidate.wait)
        }
    }
}

fn serve_as<S: Service>(
    prefix: &RunPrefix,
    i: usize,
    n: usize,
    wait: WaitStrategy,
) -> Result<(), Error> {
    let link = link::<S>(prefix, i, n)?;
    loop {
        let value = link.receive(wait, None)?;
        link.send(value, wait)?;
        if value == STOP {
            return Ok(());
        }
    }
}

/// Round trips of a chain of `n` workers under `candidate`, one duration per round trip.
pub fn measure(n: usize, steps: u64, candidate: &Candidate) -> Result<Vec<Duration>, Error> {
    match candidate.events {
        EventFlavor::Semaphore => {
            measure_as::<transport::semaphore_ipc::Service>(n, steps, candidate)
        }
        EventFlavor::Datagram => {
            measure_as::<transport::datagram_ipc::Service>(n, steps, candidate)
        }
    }
}

fn measure_as<S: Service>(
    n: usize,
    steps: u64,
    candidate: &Candidate,
) -> Result<Vec<Duration>, Error> {
    let prefix = RunPrefix::create(std::process::id())?;
    // The master's link first: the services exist before any worker opens them.
    let master = link::<S>(&prefix, 0, n)?;
    let mut children = Vec::new();
    for i in 1..=n {
        let args = vec![
            "--prefix".to_string(),
            prefix.as_str().to_string(),
            "--root".to_string(),
            prefix.root().display().to_string(),
            "--index".to_string(),
            i.to_string(),
            "--count".to_string(),
            n.to_string(),
        ];
        match process::spawn(candidate, &args) {
            Ok(child) => children.push(child),
            Err(e) => {
                process::reap(children);
                transport::remove_run_files(&prefix);
                return Err(ChainError::Spawn(e));
            }
        }
    }
    // Until every worker is connected the first value may be lost: warm up with retries.
    let mut result = Err(ChainError::NoAnswer);
    for _ in 0..50 {
        if master.send(0, candidate.wait).is_err() {
            break;
        }
        if master
            .receive(candidate.wait, Some(Duration::from_millis(200)))
            .is_ok()
        {
            result = Ok(());
            break;
        }
    }
    let measured = result.and_then(|()| {
        let mut samples = Vec::with_capacity(steps as usize);
        for k in 1..=steps {
            let start = Instant::now();
            master.send(k, candidate.wait)?;
            while master.receive(candidate.wait, None)? != k {}
            samples.push(start.elapsed());
        }
        Ok(samples)
    });
    let _ = master.send(STOP, candidate.wait);
    process::reap(children);
    drop(master);
    transport::remove_run_files(&prefix);
    measured
}
