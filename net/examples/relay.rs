//! A user-space TCP relay that injects faults, for network tests on a kernel without
//! `netem`: `relay LISTEN FORWARD` accepts on LISTEN (`127.0.0.1:0` picks a port) and
//! relays each connection to FORWARD, printing `listening ADDRESS` once ready.
//!
//! Commands on standard input, one a line, each answered `ok …` (or `error …`) on
//! standard output:
//!
//! * `delay US`: from now on every byte is held US microseconds in each direction (one
//!   way; a round trip gets twice that); `delay 0` ends it;
//! * `cut`: closes both sides of every relayed connection and stops listening, so that
//!   new connections are refused, as a pulled cable;
//! * `stall`: from now on bytes are dropped in both directions while the connections stay
//!   open, as a cable pulled where neither end sees the socket close: only a lease
//!   notices;
//! * `restore`: ends a stall, and after a cut listens again at the same address;
//! * `quit`, or standard input closing: exits.

use std::collections::{HashMap, VecDeque};
use std::io::{BufRead, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread;
use std::time::{Duration, Instant};

/// How often the listener looks whether it was cut, and the forward connect's bound.
const POLL: Duration = Duration::from_millis(2);
const CONNECT_TIMEOUT: Duration = Duration::from_secs(5);
/// How long `restore` keeps trying to bind the address again.
const REBIND_BOUND: Duration = Duration::from_secs(5);

/// What the command loop and the relaying threads share.
struct State {
    delay_us: AtomicU64,
    cut: AtomicBool,
    stall: AtomicBool,
    /// Whether the accept loop holds its listener: `cut` and `restore` answer once it
    /// has followed, so that a test's next connect sees the new state.
    listening: AtomicBool,
    quit: AtomicBool,
    /// Both sockets of every live relayed connection, to shut them on `cut`.
    streams: Mutex<HashMap<u64, (TcpStream, TcpStream)>>,
    next_id: AtomicU64,
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [listen, forward] = &args[..] else {
        eprintln!(
            "usage: relay LISTEN_ADDRESS FORWARD_ADDRESS (e.g. relay 127.0.0.1:0 127.0.0.1:7447)"
        );
        std::process::exit(2);
    };
    if let Err(e) = run(listen, forward) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn run(listen: &str, forward: &str) -> Result<(), String> {
    let forward: SocketAddr = forward
        .parse()
        .map_err(|e| format!("'{forward}' is not an address: {e}"))?;
    let listener = bind(listen)?;
    let address = listener
        .local_addr()
        .map_err(|e| format!("the listening address: {e}"))?;
    let state = Arc::new(State {
        delay_us: AtomicU64::new(0),
        cut: AtomicBool::new(false),
        stall: AtomicBool::new(false),
        listening: AtomicBool::new(true),
        quit: AtomicBool::new(false),
        streams: Mutex::new(HashMap::new()),
        next_id: AtomicU64::new(0),
    });
    let accepting = {
        let state = state.clone();
        thread::spawn(move || accept_loop(listener, address, forward, &state))
    };
    say(&format!("listening {address}"));

    let stdin = std::io::stdin();
    for line in stdin.lock().lines() {
        let Ok(line) = line else { break };
        let words: Vec<&str> = line.split_whitespace().collect();
        match words[..] {
            ["delay", us] => match us.parse::<u64>() {
                Ok(us) => {
                    state.delay_us.store(us, Ordering::SeqCst);
                    say(&format!("ok delay {us}"));
                }
                Err(_) => say(&format!("error '{us}' is not a count of microseconds")),
            },
            ["cut"] => {
                state.cut.store(true, Ordering::SeqCst);
                let streams = std::mem::take(&mut *state.streams.lock().expect("streams"));
                for (a, b) in streams.values() {
                    let _ = a.shutdown(Shutdown::Both);
                    let _ = b.shutdown(Shutdown::Both);
                }
                if followed(&state, false) {
                    say(&format!("ok cut {}", streams.len()));
                } else {
                    say("error the listener did not close");
                }
            }
            ["stall"] => {
                state.stall.store(true, Ordering::SeqCst);
                say("ok stall");
            }
            ["restore"] => {
                state.stall.store(false, Ordering::SeqCst);
                state.cut.store(false, Ordering::SeqCst);
                if followed(&state, true) {
                    say("ok restore");
                } else {
                    say(&format!("error could not listen at {address} again"));
                }
            }
            ["quit"] => break,
            [] => {}
            _ => say(&format!(
                "error '{line}': expected delay US, cut, stall, restore or quit"
            )),
        }
    }
    state.quit.store(true, Ordering::SeqCst);
    let _ = accepting.join();
    Ok(())
}

/// Waits (bounded) until the accept loop is `listening` or not.
fn followed(state: &State, listening: bool) -> bool {
    let deadline = Instant::now() + REBIND_BOUND + Duration::from_secs(1);
    while Instant::now() < deadline {
        if state.listening.load(Ordering::SeqCst) == listening {
            return true;
        }
        thread::sleep(POLL);
    }
    false
}

fn say(line: &str) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{line}");
    let _ = out.flush();
}

fn bind(address: &str) -> Result<TcpListener, String> {
    let listener =
        TcpListener::bind(address).map_err(|e| format!("listening on {address}: {e}"))?;
    listener
        .set_nonblocking(true)
        .map_err(|e| format!("listening on {address}: {e}"))?;
    Ok(listener)
}

/// Accepts until quit; while cut, does not listen at all (connections are refused).
fn accept_loop(
    listener: TcpListener,
    address: SocketAddr,
    forward: SocketAddr,
    state: &Arc<State>,
) {
    let mut listener = Some(listener);
    while !state.quit.load(Ordering::SeqCst) {
        if state.cut.load(Ordering::SeqCst) {
            listener = None;
            state.listening.store(false, Ordering::SeqCst);
            thread::sleep(POLL);
            continue;
        }
        let Some(l) = &listener else {
            // Restored: the same address again (std sets SO_REUSEADDR on listeners).
            let deadline = Instant::now() + REBIND_BOUND;
            while !state.cut.load(Ordering::SeqCst) {
                match bind(&address.to_string()) {
                    Ok(l) => {
                        listener = Some(l);
                        state.listening.store(true, Ordering::SeqCst);
                        break;
                    }
                    Err(e) if Instant::now() > deadline => {
                        eprintln!("error: restoring: {e}");
                        return;
                    }
                    Err(_) => thread::sleep(POLL),
                }
            }
            continue;
        };
        match l.accept() {
            Ok((client, _)) => {
                if let Err(e) = relay(client, forward, state) {
                    eprintln!("relay: {e}");
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => thread::sleep(POLL),
            Err(e) => {
                eprintln!("relay: accepting: {e}");
                thread::sleep(POLL);
            }
        }
    }
}

/// Connects to `forward` and pumps both ways, each on a reader and a writer thread.
fn relay(client: TcpStream, forward: SocketAddr, state: &Arc<State>) -> Result<(), String> {
    client
        .set_nonblocking(false)
        .map_err(|e| format!("client socket: {e}"))?;
    let server = TcpStream::connect_timeout(&forward, CONNECT_TIMEOUT)
        .map_err(|e| format!("connecting to {forward}: {e}"))?;
    for s in [&client, &server] {
        // Latency is the point of the tests: no Nagle on the relay's own sockets.
        let _ = s.set_nodelay(true);
    }
    let clone = |s: &TcpStream| s.try_clone().map_err(|e| format!("socket: {e}"));
    let id = state.next_id.fetch_add(1, Ordering::SeqCst);
    state
        .streams
        .lock()
        .expect("streams")
        .insert(id, (clone(&client)?, clone(&server)?));
    if state.cut.load(Ordering::SeqCst) {
        // Cut while this one was being made: it goes too.
        let _ = client.shutdown(Shutdown::Both);
        let _ = server.shutdown(Shutdown::Both);
    }
    pump(id, clone(&client)?, clone(&server)?, state.clone());
    pump(id, server, client, state.clone());
    Ok(())
}

/// Bytes read and when they are due; `None` when the reading side ended.
type Chunk = Option<(Instant, Vec<u8>)>;
type Queue = (Mutex<VecDeque<Chunk>>, Condvar);

/// Bytes read from `from`, each chunk due `delay` after it was read, written to `to` in
/// order when due; both sockets shut when either side ends.
fn pump(id: u64, mut from: TcpStream, mut to: TcpStream, state: Arc<State>) {
    let queue: Arc<Queue> = Arc::new((Mutex::new(VecDeque::new()), Condvar::new()));
    let reading = queue.clone();
    let delay = state.clone();
    thread::spawn(move || {
        let mut buf = vec![0u8; 64 * 1024];
        let push = |item| {
            let (q, c) = &*reading;
            q.lock().expect("queue").push_back(item);
            c.notify_one();
        };
        loop {
            match from.read(&mut buf) {
                Ok(0) | Err(_) => break,
                Ok(n) => push(Some((
                    Instant::now() + Duration::from_micros(delay.delay_us.load(Ordering::SeqCst)),
                    buf[..n].to_vec(),
                ))),
            }
        }
        push(None);
    });
    thread::spawn(move || {
        let (q, c) = &*queue;
        loop {
            let item = {
                let mut q = q.lock().expect("queue");
                loop {
                    if let Some(item) = q.pop_front() {
                        break item;
                    }
                    q = c.wait(q).expect("queue");
                }
            };
            let Some((due, bytes)) = item else { break };
            let now = Instant::now();
            if due > now {
                thread::sleep(due - now);
            }
            if state.stall.load(Ordering::SeqCst) {
                continue;
            }
            if to.write_all(&bytes).is_err() {
                break;
            }
        }
        let _ = to.shutdown(Shutdown::Both);
        state.streams.lock().expect("streams").remove(&id);
    });
}
