//! zenoh's own round-trip floor over a link: one side echoes, the other sends a small
//! payload and waits for it to come back, one at a time, as a lockstep hand-off does. The
//! bench's network part of a step is judged against it.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::{Link, NetError};

/// How long the echo waits per receive before looking whether it should stop.
const ECHO_POLL: Duration = Duration::from_millis(50);

fn keys(name: &str) -> (String, String) {
    (
        format!("simbench/floor/{name}/ping"),
        format!("simbench/floor/{name}/pong"),
    )
}

/// The echoing side, on a thread of its own until dropped.
pub struct Echo {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Echo {
    /// Echoes every payload sent to `name`'s ping key back on its pong key.
    pub fn start(link: &Link, name: &str) -> Result<Echo, NetError> {
        let (ping, pong) = keys(name);
        let receiver = link.receiver(&ping)?;
        let sender = link.sender(&pong)?;
        let stop = Arc::new(AtomicBool::new(false));
        let stopping = stop.clone();
        let thread = std::thread::Builder::new()
            .name("zenoh-echo".into())
            .spawn(move || {
                while !stopping.load(Ordering::Relaxed) {
                    match receiver.recv_timeout(ECHO_POLL) {
                        Ok(Some(bytes)) => {
                            if sender.send(&bytes).is_err() {
                                return;
                            }
                        }
                        Ok(None) => {}
                        Err(_) => return,
                    }
                }
            })
            .map_err(|e| NetError::zenoh("starting the echo thread", e))?;
        Ok(Echo {
            stop,
            thread: Some(thread),
        })
    }
}

impl Drop for Echo {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// `count` round trips to the echo of `name`, each within `timeout`; first waits (within
/// `timeout`) until the echo answers at all, since a subscription reaches the other side
/// asynchronously.
pub fn round_trips(
    link: &Link,
    name: &str,
    count: usize,
    timeout: Duration,
) -> Result<Vec<Duration>, NetError> {
    let (ping, pong) = keys(name);
    let receiver = link.receiver(&pong)?;
    let sender = link.sender(&ping)?;
    let no_answer = |what: String| NetError::Zenoh {
        what,
        why: format!("no echo within {timeout:?}"),
    };
    // Sequence 0 announces; repeats of it are skipped below.
    let deadline = Instant::now() + timeout;
    loop {
        sender.send(&0u64.to_le_bytes())?;
        if receiver.recv_timeout(Duration::from_millis(20))?.is_some() {
            break;
        }
        if Instant::now() > deadline {
            return Err(no_answer(format!("reaching the echo of {name}")));
        }
    }
    let mut times = Vec::with_capacity(count);
    for seq in 1..=count as u64 {
        let started = Instant::now();
        sender.send(&seq.to_le_bytes())?;
        loop {
            let left = timeout.saturating_sub(started.elapsed());
            let Some(bytes) = receiver.recv_timeout(left)? else {
                return Err(no_answer(format!("round trip {seq} to {name}")));
            };
            if bytes.as_slice() == seq.to_le_bytes() {
                break;
            }
        }
        times.push(started.elapsed());
    }
    Ok(times)
}
