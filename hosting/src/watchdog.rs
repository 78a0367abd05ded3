//! The master's watchdog: a thread that looks every [`TICK`] at what the master cannot see
//! while it sleeps in a blocking wait — a component process that ended, a signal that
//! asked the orchestrator to stop, a step that is taking long — and wakes the master when
//! one happened, so that every wait of the master ends within a tick of a reason to end.
//! The master's waits themselves are blocking (a semaphore has no timeout that does not
//! poll); the watchdog is their timeout.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use nix::sys::wait::{waitid, Id, WaitPidFlag, WaitStatus};
use nix::unistd::Pid;
use transport::{EventFlavor, MasterWaker, RunPrefix};

/// How often the watchdog looks.
pub const TICK: Duration = Duration::from_millis(10);

/// What the master and its watchdog share.
#[derive(Debug, Default)]
pub struct Shared {
    stop: AtomicBool,
    /// Nanoseconds since `epoch` at which the master started its current wait; 0 when it
    /// is not waiting.
    waiting_since: AtomicU64,
    /// Set when a component process ended; the master reaps and clears it.
    child_ended: AtomicBool,
}

/// The watchdog could not start.
#[derive(Debug, thiserror::Error)]
pub enum WatchdogError {
    #[error("cannot start the watchdog thread: {0}")]
    Thread(std::io::Error),
    #[error("the watchdog cannot wake the master: {0}")]
    Waker(transport::TransportError),
    #[error("the watchdog thread ended at once")]
    EndedAtOnce,
}

pub struct Watchdog {
    shared: Arc<Shared>,
    epoch: Instant,
    thread: Option<JoinHandle<()>>,
}

impl Watchdog {
    /// Starts watching the processes `pids` of the run `prefix`; fails when the thread
    /// cannot start or cannot reach the master's wake event.
    pub fn start(
        prefix: &RunPrefix,
        flavor: EventFlavor,
        pids: Vec<u32>,
    ) -> Result<Self, WatchdogError> {
        let shared = Arc::new(Shared::default());
        let epoch = Instant::now();
        let (s, run) = (shared.clone(), prefix.clone());
        let (ready, started) = std::sync::mpsc::sync_channel(1);
        // The thread inherits the master's scheduling: under SCHED_FIFO it outranks the
        // components as the master does, so that no component in a loop can keep the
        // master's waits from ending.
        let thread = std::thread::Builder::new()
            .name("watchdog".into())
            .spawn(move || {
                crate::signals::block_in_this_thread();
                match MasterWaker::open(&run, flavor) {
                    Ok(waker) => {
                        let _ = ready.send(Ok(()));
                        watch(&s, &waker, &pids, epoch);
                    }
                    Err(e) => {
                        let _ = ready.send(Err(e));
                    }
                }
            })
            .map_err(WatchdogError::Thread)?;
        let watchdog = Watchdog {
            shared,
            epoch,
            thread: Some(thread),
        };
        match started.recv() {
            Ok(Ok(())) => Ok(watchdog),
            Ok(Err(e)) => Err(WatchdogError::Waker(e)),
            Err(_) => Err(WatchdogError::EndedAtOnce),
        }
    }

    /// The master is about to wait (for a step, a start-up, a shutdown).
    pub fn waiting(&self) {
        let now = self.epoch.elapsed().as_nanos().max(1) as u64;
        self.shared.waiting_since.store(now, Ordering::Relaxed);
    }

    /// The master is done waiting.
    pub fn done(&self) {
        self.shared.waiting_since.store(0, Ordering::Relaxed);
    }

    /// Whether a component process ended since the last call.
    pub fn take_child_ended(&self) -> bool {
        self.shared.child_ended.swap(false, Ordering::Relaxed)
    }
}

impl Drop for Watchdog {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

fn watch(shared: &Shared, waker: &MasterWaker, pids: &[u32], epoch: Instant) {
    let mut ended = vec![false; pids.len()];
    while !shared.stop.load(Ordering::Relaxed) {
        std::thread::sleep(TICK);
        let mut wake = crate::signals::interrupted();
        for (pid, ended) in pids.iter().zip(&mut ended) {
            if !*ended && has_ended(*pid) {
                *ended = true;
                shared.child_ended.store(true, Ordering::Relaxed);
                wake = true;
            }
        }
        let since = shared.waiting_since.load(Ordering::Relaxed);
        if since != 0 {
            let now = epoch.elapsed().as_nanos() as u64;
            wake |= now.saturating_sub(since) >= TICK.as_nanos() as u64;
        }
        if wake {
            let _ = waker.wake();
        }
    }
}

/// Whether a child has exited or been killed, without reaping it (the master does).
fn has_ended(pid: u32) -> bool {
    let flags = WaitPidFlag::WEXITED | WaitPidFlag::WNOHANG | WaitPidFlag::WNOWAIT;
    match waitid(Id::Pid(Pid::from_raw(pid as i32)), flags) {
        Ok(WaitStatus::StillAlive) => false,
        Ok(_) => true,
        // Reaped already, or not our child: gone either way.
        Err(_) => true,
    }
}
