//! What the fault cases share: starting a run in the background, waiting for it with a
//! bound, and checking that a failed run left everything as promised.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::*;

/// The longest any run of the suite may take before the test calls it hung: a bound on
/// waits for events, far beyond what they take on a machine at load 10.
pub const RUN_BOUND: Duration = Duration::from_secs(120);

/// How soon a run must end after a fault that ends it at once (a component killed, a
/// signal): the product's figure is tens of milliseconds; this leaves room for a machine
/// at load 10 to schedule the processes that have to exit.
pub const PROMPT: Duration = Duration::from_secs(5);

/// The tests that time how fast a fault ends a run hold this shared; the stress tests,
/// which load the machine on purpose with CPU hogs, hold it exclusively, so that they do
/// not run beside each other (the suite's tests run two at a time).
static MACHINE: std::sync::RwLock<()> = std::sync::RwLock::new(());

/// Held by a test that measures how fast a fault ends a run.
pub fn timed() -> std::sync::RwLockReadGuard<'static, ()> {
    MACHINE.read().unwrap_or_else(|e| e.into_inner())
}

/// Held by a test that loads the machine on purpose.
pub fn loading() -> std::sync::RwLockWriteGuard<'static, ()> {
    MACHINE.write().unwrap_or_else(|e| e.into_inner())
}

/// A run started in the background; its stdout and stderr go to files next to `out`.
pub struct Started {
    pub child: Child,
    pub out: PathBuf,
    stderr: PathBuf,
}

impl Started {
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Waits (at most [`RUN_BOUND`]) for the run to end.
    pub fn wait(mut self, since: Instant) -> Ended {
        let deadline = Instant::now() + RUN_BOUND;
        let status = loop {
            if let Some(status) = self.child.try_wait().expect("wait for the orchestrator") {
                break status;
            }
            if Instant::now() > deadline {
                let _ = self.child.kill();
                let _ = self.child.wait();
                panic!("the orchestrator did not end within {RUN_BOUND:?}");
            }
            std::thread::sleep(Duration::from_millis(2));
        };
        Ended {
            code: status.code(),
            signal: std::os::unix::process::ExitStatusExt::signal(&status),
            stderr: std::fs::read_to_string(&self.stderr).unwrap_or_default(),
            after: since.elapsed(),
            out: self.out,
        }
    }

    /// Waits until the log holds more than `rows` rows; false if the run ended first
    /// or took longer than `timeout`.
    pub fn logged_more_than(&mut self, rows: usize, timeout: Duration) -> bool {
        let out = self.out.clone();
        wait_until(timeout, || {
            log_rows(&out) > rows || self.child.try_wait().ok().flatten().is_some()
        }) && log_rows(&out) > rows
    }

    /// Waits until the run steps, then gives the pid of the process hosting `instance`.
    pub fn component(&mut self, instance: &str) -> u32 {
        assert!(
            self.logged_more_than(200, RUN_BOUND),
            "the run did not log 200 rows within {RUN_BOUND:?}"
        );
        component_pid(self.pid(), instance).expect("component process")
    }
}

/// Starts `orchestrator CONFIG --out OUT EXTRA…`.
pub fn start(config: &Path, out: &Path, extra: &[&str]) -> Started {
    let mut command = orchestrator();
    command.arg(config).arg("--out").arg(out).args(extra);
    spawn(command, out)
}

/// Starts `command` (an orchestrator run writing to `out`) in the background.
pub fn spawn(mut command: Command, out: &Path) -> Started {
    let parent = out.parent().expect("out has a parent");
    let name = out.file_name().unwrap().to_string_lossy();
    let stdout = parent.join(format!("{name}.stdout"));
    let stderr = parent.join(format!("{name}.stderr"));
    let child = command
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&stdout).unwrap())
        .stderr(std::fs::File::create(&stderr).unwrap())
        .spawn()
        .expect("orchestrator starts");
    Started {
        child,
        out: out.to_path_buf(),
        stderr,
    }
}

/// How a run ended.
pub struct Ended {
    pub code: Option<i32>,
    pub signal: Option<i32>,
    pub stderr: String,
    /// From the fault to the orchestrator's exit.
    pub after: Duration,
    pub out: PathBuf,
}

impl Ended {
    pub fn summary(&self) -> serde_json::Value {
        let text = std::fs::read_to_string(self.out.join("summary.json")).expect("summary.json");
        serde_json::from_str(&text).expect("summary is JSON")
    }

    pub fn log(&self) -> Log {
        Log::read(&self.out.join("log.csv"))
    }
}

/// Rows in a log so far (a run in progress may be mid-row).
pub fn log_rows(out: &Path) -> usize {
    std::fs::read(out.join("log.csv")).map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count())
}

/// A failed run as docs/FAULTS.md promises it: exit 1 naming the component, every row of
/// the log whole and in steps of `h`, the summary agreeing, no process and no shared
/// memory left behind.
pub fn assert_clean_failure(ended: &Ended, orchestrator_pid: u32, named: &str, h: f64) {
    assert_eq!(
        ended.code,
        Some(1),
        "a failed run exits with 1: {}",
        ended.stderr
    );
    assert!(
        ended.stderr.contains(&format!("component '{named}'")),
        "the error names {named}: {}",
        ended.stderr
    );
    let log = ended.log();
    assert!(
        !log.rows.is_empty(),
        "the log holds the steps before the failure"
    );
    let summary = ended.summary();
    assert_eq!(summary["status"], "failed");
    assert_eq!(summary["rows_logged"].as_u64(), Some(log.rows.len() as u64));
    assert!(summary["error"].as_str().unwrap().contains(named));
    let time = log.column("time");
    assert!(time.windows(2).all(|w| ((w[1] - w[0]) - h).abs() < 1e-9));
    assert_nothing_left(orchestrator_pid);
}

/// No component outlives the orchestrator and no shared memory of its runs is left.
pub fn assert_nothing_left(orchestrator_pid: u32) {
    let gone = wait_until(RUN_BOUND, || {
        children(orchestrator_pid)
            .iter()
            .all(|(pid, _)| !alive(*pid))
    });
    assert!(gone, "a component outlived the run by {RUN_BOUND:?}");
    assert!(
        shared_memory_of(orchestrator_pid).is_empty(),
        "shared memory left: {:?}",
        shared_memory_of(orchestrator_pid)
    );
}

/// The iceoryx2 prefix of a run (what its files in `/dev/shm` start with).
pub fn run_prefix(out: &Path) -> String {
    launch_value(out, "prefix")
}

/// The run's private iceoryx2 root folder.
pub fn run_root(out: &Path) -> PathBuf {
    PathBuf::from(launch_value(out, "root"))
}

/// A string value of the plant's launch file.
fn launch_value(out: &Path, key: &str) -> String {
    let launch = std::fs::read_to_string(out.join("components/plant.launch.toml"))
        .expect("the plant's launch file");
    launch
        .lines()
        .find_map(|l| l.strip_prefix(&format!("{key} = ")))
        .unwrap_or_else(|| panic!("no {key} in the launch file"))
        .trim_matches('"')
        .to_string()
}

/// A command that runs `script` with `sh` as root of a private user and mount namespace
/// (`unshare -r -m`), with `$ORCHESTRATOR` naming the binary; `None` where this machine
/// does not allow unprivileged namespaces (then the case says so and is skipped).
pub fn in_private_mounts(script: &str) -> Option<Command> {
    let probe = Command::new("unshare")
        .args(["-r", "-m", "true"])
        .stderr(Stdio::null())
        .status();
    if !probe.is_ok_and(|s| s.success()) {
        eprintln!("SKIPPED: `unshare -r -m` is not allowed here");
        return None;
    }
    let mut command = Command::new("unshare");
    command
        .args(["-r", "-m", "sh", "-euc", script])
        .env("ORCHESTRATOR", env!("CARGO_BIN_EXE_orchestrator"))
        .current_dir(repo());
    Some(command)
}

/// How a command the test waited for ended.
pub struct Finished {
    pub code: Option<i32>,
    pub stderr: String,
    pub took: Duration,
}

/// Runs `command` (its stdin closed, its stderr captured through a file) and waits at
/// most `bound` for it to end; past it, kills it and fails naming `what` was waited for.
pub fn finish_within(mut command: Command, bound: Duration, what: &str) -> Finished {
    let dir = scratch("finish-within");
    let stderr_path = dir.join("stderr");
    let started = Instant::now();
    let mut child = command
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&stderr_path).expect("stderr file"))
        .spawn()
        .expect("the command starts");
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait for the command") {
            break status;
        }
        if started.elapsed() > bound {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what} did not end within {bound:?}");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    Finished {
        code: status.code(),
        stderr: std::fs::read_to_string(&stderr_path).unwrap_or_default(),
        took: started.elapsed(),
    }
}

/// The system call the main thread of `pid` is in (`/proc/<pid>/syscall`), if any.
pub fn main_thread_syscall(pid: u32) -> Option<u64> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/syscall")).ok()?;
    text.split_whitespace().next()?.parse().ok()
}

/// Linux x86_64's `clock_nanosleep`, where a pacing wait and C's `sleep` wait.
pub const CLOCK_NANOSLEEP: u64 = 230;

/// The seconds of the first `… no answer to its Step within 0.502 s …` in `stderr`: how
/// long the orchestrator waited for a late component, by its own clock.
pub fn waited_seconds(stderr: &str) -> f64 {
    stderr
        .split("no answer to its Step within ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no time waited for a Step in: {stderr}"))
}
