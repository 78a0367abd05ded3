//! zenoh's own round-trip floor over a link: one side echoes, the other sends a payload
//! and waits for the answer, one at a time, as a lockstep hand-off does. The bench's
//! network part of a step is judged against it, like for like: the same put and put on
//! publishers of the same kind, and (with [`round_trips_sized`]) payloads of the sizes of
//! a hand-off's tick and answer.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::{Link, NetError};

/// How long the echo waits per receive before looking whether it should stop.
const ECHO_POLL: Duration = Duration::from_millis(50);
/// The largest answer an echo makes when asked for a size (a hand-off's answer is a
/// sample: far less).
pub const MAX_ANSWER: usize = 64 * 1024;
/// A ping's bytes: its sequence number, then (when longer) the size of the answer asked.
const SEQ: usize = 8;
const ASKED: usize = SEQ + 4;

/// The sizes of one round trip's payloads [bytes]: what is sent and what comes back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sizes {
    pub ping: usize,
    pub pong: usize,
}

impl Sizes {
    /// A sequence number each way.
    pub const SMALLEST: Sizes = Sizes {
        ping: SEQ,
        pong: SEQ,
    };
}

/// What the echo sends back for `ping`: the ping itself, or (when it asks for a size)
/// its sequence number padded to that size.
fn answer(ping: &[u8]) -> Vec<u8> {
    if ping.len() < ASKED {
        return ping.to_vec();
    }
    let asked = u32::from_le_bytes(ping[SEQ..ASKED].try_into().expect("4 bytes")) as usize;
    let mut pong = vec![0u8; asked.clamp(SEQ, MAX_ANSWER)];
    pong[..SEQ].copy_from_slice(&ping[..SEQ]);
    pong
}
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
                            if sender.send(&answer(&bytes)).is_err() {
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

/// `count` round trips of sequence numbers to the echo of `name` (see
/// [`round_trips_sized`]).
pub fn round_trips(
    link: &Link,
    name: &str,
    count: usize,
    timeout: Duration,
) -> Result<Vec<Duration>, NetError> {
    round_trips_sized(link, name, count, Sizes::SMALLEST, timeout)
}

/// `count` round trips to the echo of `name`, each within `timeout`, with payloads of
/// `sizes` (at least a sequence number; the answer at most [`MAX_ANSWER`]); first waits
/// (within `timeout`) until the echo answers at all, since a subscription reaches the
/// other side asynchronously.
pub fn round_trips_sized(
    link: &Link,
    name: &str,
    count: usize,
    sizes: Sizes,
    timeout: Duration,
) -> Result<Vec<Duration>, NetError> {
    let (ping, pong) = keys(name);
    let receiver = link.receiver(&pong)?;
    let sender = link.sender(&ping)?;
    let no_answer = |what: String| NetError::Zenoh {
        what,
        why: format!("no echo within {timeout:?}"),
    };
    let asks_size = sizes != Sizes::SMALLEST;
    let mut payload = vec![
        0u8;
        if asks_size {
            sizes.ping.max(ASKED)
        } else {
            SEQ
        }
    ];
    if asks_size {
        let pong_len = sizes.pong.clamp(SEQ, MAX_ANSWER) as u32;
        payload[SEQ..ASKED].copy_from_slice(&pong_len.to_le_bytes());
    }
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
        payload[..SEQ].copy_from_slice(&seq.to_le_bytes());
        let started = Instant::now();
        sender.send(&payload)?;
        loop {
            let left = timeout.saturating_sub(started.elapsed());
            let Some(bytes) = receiver.recv_timeout(left)? else {
                return Err(no_answer(format!("round trip {seq} to {name}")));
            };
            if bytes.get(..SEQ) == Some(&seq.to_le_bytes()[..]) {
                break;
            }
        }
        times.push(started.elapsed());
    }
    Ok(times)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_echo_answers_with_the_size_asked() {
        let mut ping = vec![0u8; 40];
        ping[..SEQ].copy_from_slice(&7u64.to_le_bytes());
        ping[SEQ..ASKED].copy_from_slice(&100u32.to_le_bytes());
        let pong = answer(&ping);
        assert_eq!(pong.len(), 100);
        assert_eq!(&pong[..SEQ], &7u64.to_le_bytes());
        // A bare sequence number comes back as it is; a size beyond the bound is bounded.
        assert_eq!(answer(&3u64.to_le_bytes()), 3u64.to_le_bytes());
        ping[SEQ..ASKED].copy_from_slice(&u32::MAX.to_le_bytes());
        assert_eq!(answer(&ping).len(), MAX_ANSWER);
    }
}
