//! zenoh between two network namespaces joined by a veth pair, as two machines on a
//! cable: the round-trip floor is measured there, and a cut cable is noticed within the
//! link lease. Skipped, saying why, where namespaces
//! cannot be made (not root, no `ip`).

use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

const COMMAND_TIMEOUT: Duration = Duration::from_secs(20);

/// Runs a command to its end within `timeout`, killing it after; its stderr on failure.
fn run_bounded(command: &mut Command, timeout: Duration) -> Result<String, String> {
    let mut child = command
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("{command:?}: {e}"))?;
    let deadline = Instant::now() + timeout;
    loop {
        match child.try_wait().map_err(|e| e.to_string())? {
            Some(_) => break,
            None if Instant::now() > deadline => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(format!("{command:?} did not end within {timeout:?}"));
            }
            None => std::thread::sleep(Duration::from_millis(10)),
        }
    }
    let output = child.wait_with_output().map_err(|e| e.to_string())?;
    if output.status.success() {
        Ok(String::from_utf8_lossy(&output.stdout).into_owned())
    } else {
        Err(format!(
            "{command:?}: {}",
            String::from_utf8_lossy(&output.stderr).trim()
        ))
    }
}

fn ip(args: &[&str]) -> Result<String, String> {
    run_bounded(Command::new("ip").args(args), COMMAND_TIMEOUT)
}

/// Reads a child's stdout lines on a thread, so that each wait for one is bounded.
fn lines_of(child: &mut Child) -> std::sync::mpsc::Receiver<String> {
    let stdout = child.stdout.take().expect("stdout piped");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines() {
            let Ok(line) = line else { return };
            if tx.send(line).is_err() {
                return;
            }
        }
    });
    rx
}

/// Two namespaces, `a` at 192.0.2.1 and `b` at 192.0.2.2, joined by a veth pair; both
/// deleted when dropped, whatever happened (the veth ends go with them).
struct Namespaces {
    a: String,
    b: String,
    /// The veth end in `a`.
    va: String,
    created: Vec<String>,
}

impl Namespaces {
    fn create() -> Result<Namespaces, String> {
        static NEXT: AtomicU32 = AtomicU32::new(0);
        let id = format!(
            "{}{}",
            std::process::id() % 100_000,
            NEXT.fetch_add(1, Ordering::Relaxed)
        );
        // Interface names are at most 15 bytes.
        let (va, vb) = (format!("sb{id}a"), format!("sb{id}b"));
        let mut ns = Namespaces {
            a: format!("simbench-{id}-a"),
            b: format!("simbench-{id}-b"),
            va: va.clone(),
            created: Vec::new(),
        };
        for name in [ns.a.clone(), ns.b.clone()] {
            ip(&["netns", "add", &name])?;
            ns.created.push(name);
        }
        ip(&[
            "link", "add", &va, "netns", &ns.a, "type", "veth", "peer", "name", &vb, "netns", &ns.b,
        ])?;
        for (name, dev, address) in [(&ns.a, &va, "192.0.2.1/24"), (&ns.b, &vb, "192.0.2.2/24")] {
            ip(&["-n", name, "addr", "add", address, "dev", dev])?;
            ip(&["-n", name, "link", "set", dev, "up"])?;
            ip(&["-n", name, "link", "set", "lo", "up"])?;
        }
        Ok(ns)
    }
}

impl Drop for Namespaces {
    fn drop(&mut self) {
        for name in &self.created {
            if let Err(e) = ip(&["netns", "del", name]) {
                eprintln!("could not delete namespace {name}: {e}");
            }
        }
    }
}

/// Namespaces, or why a test cannot have them.
fn namespaces() -> Result<Namespaces, String> {
    if !nix_is_root() {
        return Err("not root".into());
    }
    Namespaces::create()
}

fn nix_is_root() -> bool {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("Uid:"))
                .map(|l| l.split_whitespace().nth(1) == Some("0"))
        })
        .unwrap_or(false)
}

/// The `floor` example, built beside this test by `--all-targets`.
fn floor_example() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable");
    let release = exe.parent().and_then(|d| d.parent()).expect("target dir");
    release.join("examples").join("floor")
}

/// A child ended when dropped: its stdin closed, then killed after a bound.
struct Echo(Child);

impl Drop for Echo {
    fn drop(&mut self) {
        drop(self.0.stdin.take());
        let deadline = Instant::now() + Duration::from_secs(5);
        while Instant::now() < deadline {
            if let Ok(Some(_)) = self.0.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn the_round_trip_floor_across_a_veth_pair() {
    let ns = match namespaces() {
        Ok(ns) => ns,
        Err(why) => {
            eprintln!("skipped: network namespaces cannot be made here ({why})");
            return;
        }
    };
    let floor = floor_example();
    assert!(floor.exists(), "{} not built", floor.display());
    let locator = "tcp/192.0.2.1:7447";
    let mut echo = Echo(
        Command::new("ip")
            .args(["netns", "exec", &ns.a])
            .arg(&floor)
            .args(["echo", locator])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("echo starts"),
    );
    let line = lines_of(&mut echo.0)
        .recv_timeout(Duration::from_secs(20))
        .expect("the echo listens within 20 s");
    assert_eq!(line.trim(), "listening");
    // The echo's standard input stays open until it is dropped.
    let _ = echo.0.stdin.as_mut().expect("stdin").flush();

    // The other namespace cannot reach this one's loopback: only the veth joins them.
    let out = run_bounded(
        Command::new("ip")
            .args(["netns", "exec", &ns.b])
            .arg(&floor)
            .args(["ping", locator, "2000"]),
        Duration::from_secs(60),
    )
    .expect("round trips across the veth");
    let figures: Vec<f64> = out
        .split_whitespace()
        .filter_map(|w| w.split_once('=').and_then(|(_, v)| v.parse().ok()))
        .collect();
    assert_eq!(figures.len(), 2, "{out}");
    eprintln!("zenoh round trip across a veth pair: {}", out.trim());
    assert!(figures[0] > 0.0 && figures[0] <= figures[1], "{out}");

    // Nothing listens at the address from the echo's own namespace for the other side's
    // loopback: a ping to 127.0.0.1 in `b` finds nobody.
    let refused = run_bounded(
        Command::new("ip")
            .args(["netns", "exec", &ns.b])
            .arg(&floor)
            .args(["ping", "tcp/127.0.0.1:7447", "1"]),
        Duration::from_secs(60),
    );
    assert!(refused.is_err(), "{refused:?}");
}

/// The echo in `a` and a watcher in `b`; the veth is taken down in `a`.
#[test]
fn a_cut_link_is_noticed_within_the_lease() {
    let ns = match namespaces() {
        Ok(ns) => ns,
        Err(why) => {
            eprintln!("skipped: network namespaces cannot be made here ({why})");
            return;
        }
    };
    let floor = floor_example();
    let locator = "tcp/192.0.2.1:7447";
    let spawn = |namespace: &str, args: &[&str], stdin: Stdio| {
        Command::new("ip")
            .args(["netns", "exec", namespace])
            .arg(&floor)
            .args(args)
            .stdin(stdin)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("starts")
    };
    let mut echo = Echo(spawn(&ns.a, &["echo", locator], Stdio::piped()));
    let echo_lines = lines_of(&mut echo.0);
    assert_eq!(
        echo_lines.recv_timeout(Duration::from_secs(20)).as_deref(),
        Ok("listening")
    );
    let mut watcher = Echo(spawn(&ns.b, &["watch", locator], Stdio::piped()));
    let watched = lines_of(&mut watcher.0);
    assert_eq!(
        watched.recv_timeout(Duration::from_secs(20)).as_deref(),
        Ok("came")
    );
    let cut = Instant::now();
    ip(&["-n", &ns.a, "link", "set", &ns.va, "down"]).expect("link down");
    let went = watched
        .recv_timeout(Duration::from_secs(20))
        .expect("the watcher notices within 20 s");
    let noticed = cut.elapsed();
    eprintln!("a cut veth noticed after {noticed:?} (lease 1 s): {went}");
    assert!(went.starts_with("went"), "{went}");
    // The lease is 1 s; on a busy machine allow some more, but not zenoh's default 10 s.
    assert!(noticed < Duration::from_secs(5), "{noticed:?}");
}
