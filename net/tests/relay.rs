//! The fault-injecting relay (`examples/relay.rs`) in front of a zenoh link on loopback:
//! a link through it works, an added one-way delay shows in zenoh's round-trip floor
//! (twice: there and back), and a cut is noticed by a presence watch within the lease,
//! new connections are refused until it is restored, and the link comes back then; a
//! stall (bytes dropped, sockets open) is noticed by the lease alone.

use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

use net::{Link, LinkConfig, Seen};

const LEASE: Duration = Duration::from_secs(2);
const BOUND: Duration = Duration::from_secs(10);
const PRESENCE: &str = "simbench/t/agent";

fn free_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    l.local_addr().expect("address").port()
}

/// target/release/examples/relay, built beside this test by `cargo test`.
fn relay_binary() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable");
    let release = exe.parent().and_then(|d| d.parent()).expect("target dir");
    let binary = release.join("examples").join("relay");
    assert!(
        binary.exists(),
        "{} is missing: cargo test builds it (cargo build --release --workspace --all-targets too)",
        binary.display()
    );
    binary
}

/// A running relay, ended when dropped (standard input closed, then killed after a bound).
struct Relay {
    child: Child,
    stdin: Option<ChildStdin>,
    lines: Receiver<String>,
    address: String,
}

impl Relay {
    fn start(forward: &str) -> Relay {
        let binary = relay_binary();
        let mut child = Command::new(&binary)
            .args(["127.0.0.1:0", forward])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("{}: {e}", binary.display()));
        let stdin = child.stdin.take();
        let stdout = child.stdout.take().expect("stdout piped");
        let (tx, lines) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { return };
                if tx.send(line).is_err() {
                    return;
                }
            }
        });
        let mut relay = Relay {
            child,
            stdin,
            lines,
            address: String::new(),
        };
        let first = relay.line();
        relay.address = first
            .strip_prefix("listening ")
            .unwrap_or_else(|| panic!("relay said '{first}'"))
            .to_string();
        relay
    }

    fn line(&self) -> String {
        self.lines
            .recv_timeout(BOUND)
            .unwrap_or_else(|_| panic!("the relay said nothing within {BOUND:?}"))
    }

    /// Sends a command and waits for its `ok`.
    fn command(&mut self, command: &str) -> String {
        let stdin = self.stdin.as_mut().expect("stdin");
        writeln!(stdin, "{command}").expect("relay's stdin");
        stdin.flush().expect("relay's stdin");
        let answer = self.line();
        assert!(answer.starts_with("ok "), "'{command}': {answer}");
        answer
    }

    fn locator(&self) -> String {
        format!("tcp/{}", self.address)
    }
}

impl Drop for Relay {
    fn drop(&mut self) {
        drop(self.stdin.take());
        let deadline = Instant::now() + Duration::from_secs(5);
        while Instant::now() < deadline {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// An agent on loopback, a relay in front of it, and a run connected through the relay.
fn through_relay() -> (Link, Relay, Link) {
    let direct = format!("tcp/127.0.0.1:{}", free_port());
    let agent = Link::open(&LinkConfig {
        listen: vec![direct.clone()],
        lease: LEASE,
        ..LinkConfig::default()
    })
    .expect("agent listens");
    let relay = Relay::start(direct.trim_start_matches("tcp/"));
    let run = Link::open(&LinkConfig {
        connect: vec![relay.locator()],
        connect_timeout: BOUND,
        lease: LEASE,
        ..LinkConfig::default()
    })
    .expect("run connects through the relay");
    (agent, relay, run)
}

fn p50(link: &Link, name: &str, count: usize) -> Duration {
    let mut times = net::floor::round_trips(link, name, count, BOUND).expect("round trips");
    times.sort();
    times[times.len() / 2]
}

#[test]
fn a_delay_shows_twice_in_the_round_trip_floor() {
    let (agent, mut relay, run) = through_relay();
    let _echo = net::floor::Echo::start(&agent, "relay").expect("echo");
    let before = p50(&run, "relay", 300);
    relay.command("delay 1000");
    let delayed = p50(&run, "relay", 100);
    relay.command("delay 0");
    let after = p50(&run, "relay", 300);
    eprintln!("zenoh floor through the relay: p50 {before:?}, with 1 ms each way {delayed:?}, after {after:?}");
    let added = delayed.saturating_sub(before);
    assert!(
        added >= Duration::from_micros(1500),
        "1 ms each way added only {added:?} to the round trip"
    );
    // Sleeping overshoots on a busy machine, but not by seconds.
    assert!(added < Duration::from_millis(50), "added {added:?}");
    assert!(
        after < delayed,
        "delay 0 ends the delay: {after:?} vs {delayed:?}"
    );
    run.close().unwrap();
    agent.close().unwrap();
}

#[test]
fn a_cut_is_noticed_within_the_lease_and_a_restore_brings_the_link_back() {
    let (agent, mut relay, run) = through_relay();
    let _presence = agent.announce(PRESENCE).expect("announce");
    let watch = run.watch(PRESENCE).expect("watch");
    assert_eq!(watch.next(BOUND).unwrap(), Some(Seen::Came));

    let started = Instant::now();
    let answer = relay.command("cut");
    assert_eq!(answer, "ok cut 1", "one connection was cut");
    assert_eq!(
        watch.next(BOUND).unwrap(),
        Some(Seen::Went),
        "the cut was not noticed within {BOUND:?}"
    );
    let noticed = started.elapsed();
    eprintln!("a cut noticed after {noticed:?} (lease {LEASE:?})");
    assert!(noticed < LEASE, "noticed after {noticed:?}");
    // While cut, nobody gets through: a new connection is refused.
    let refused = std::net::TcpStream::connect_timeout(
        &relay.address.parse().expect("address"),
        Duration::from_secs(2),
    );
    assert!(
        refused.is_err(),
        "a connection through a cut relay was made"
    );

    relay.command("restore");
    // The run retries its connect locator: the agent's presence comes back.
    assert_eq!(
        watch.next(Duration::from_secs(20)).unwrap(),
        Some(Seen::Came),
        "the link did not come back within 20 s of the restore"
    );
    run.close().unwrap();
    agent.close().unwrap();
}

#[test]
fn a_stall_is_noticed_by_the_lease_alone() {
    let (agent, mut relay, run) = through_relay();
    let _presence = agent.announce(PRESENCE).expect("announce");
    let watch = run.watch(PRESENCE).expect("watch");
    assert_eq!(watch.next(BOUND).unwrap(), Some(Seen::Came));
    let started = Instant::now();
    relay.command("stall");
    // Nothing closes: only the missing keep-alives tell, after about a lease.
    assert_eq!(
        watch.next(BOUND).unwrap(),
        Some(Seen::Went),
        "a stalled link was not noticed within {BOUND:?}"
    );
    let noticed = started.elapsed();
    eprintln!("a stall noticed after {noticed:?} (lease {LEASE:?})");
    assert!(
        noticed < LEASE * 2,
        "noticed after {noticed:?}, lease {LEASE:?}"
    );
    relay.command("restore");
    run.close().unwrap();
    agent.close().unwrap();
}

#[test]
fn a_tls_link_works_through_the_relay() {
    // The relay forwards bytes, so mutual TLS passes through it untouched (the agent's
    // certificate names 127.0.0.1, the relay's address).
    let tmp = tempfile::tempdir().unwrap();
    let port = free_port();
    let keys = net::pki::init(
        tmp.path(),
        &net::pki::AgentInit {
            host: "agent1".into(),
            names: vec!["127.0.0.1".into()],
            port,
            valid_for: net::pki::DEFAULT_VALIDITY,
        },
    )
    .expect("init");
    let agent = Link::open(&LinkConfig {
        listen: vec![format!("tls/127.0.0.1:{port}")],
        tls: Some(keys.agent_tls()),
        lease: LEASE,
        ..LinkConfig::default()
    })
    .expect("agent listens");
    let mut relay = Relay::start(&format!("127.0.0.1:{port}"));
    let run = Link::open(&LinkConfig {
        connect: vec![format!("tls/{}", relay.address)],
        connect_timeout: BOUND,
        tls: Some(keys.run_tls()),
        lease: LEASE,
        ..LinkConfig::default()
    })
    .expect("run connects through the relay");
    let _echo = net::floor::Echo::start(&agent, "tls").expect("echo");
    let before = p50(&run, "tls", 300);
    relay.command("delay 500");
    let delayed = p50(&run, "tls", 50);
    eprintln!(
        "zenoh floor over TLS through the relay: p50 {before:?}, with 0.5 ms each way {delayed:?}"
    );
    assert!(delayed >= Duration::from_micros(1000), "{delayed:?}");
    run.close().unwrap();
    agent.close().unwrap();
}

#[test]
fn a_bad_command_is_answered_and_the_relay_goes_on() {
    let (agent, mut relay, run) = through_relay();
    let stdin = relay.stdin.as_mut().expect("stdin");
    writeln!(stdin, "delay soon").unwrap();
    stdin.flush().unwrap();
    let answer = relay.line();
    assert!(answer.starts_with("error "), "{answer}");
    assert!(answer.contains("soon"), "{answer}");
    assert_eq!(relay.command("delay 0"), "ok delay 0");
    assert_eq!(run.peers().len(), 1, "the link still stands");
    run.close().unwrap();
    agent.close().unwrap();
}
