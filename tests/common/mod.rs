//! Helpers shared by the integration tests: they run the real `orchestrator` binary on
//! real configs and read the files it writes.
#![allow(dead_code)]

pub mod fmu;
pub mod misbehaving_fmu;
pub mod python;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

pub fn orchestrator() -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_orchestrator"));
    command.current_dir(repo());
    // As from a terminal: the stop signals at their defaults, whatever the harness ignores
    // (a shell's background job ignores SIGINT, nohup SIGHUP), since the bench keeps a
    // signal it was started with ignored.
    use std::os::unix::process::CommandExt;
    // SAFETY: only sigaction, async-signal-safe, between fork and exec.
    unsafe {
        command.pre_exec(|| {
            default_stop_signals();
            Ok(())
        })
    };
    command
}

/// SIGINT, SIGTERM and SIGHUP to their default dispositions in this process.
pub fn default_stop_signals() {
    use nix::sys::signal::{sigaction, SaFlags, SigAction, SigHandler, SigSet, Signal};
    let default = SigAction::new(SigHandler::SigDfl, SaFlags::empty(), SigSet::empty());
    for signal in [Signal::SIGINT, Signal::SIGTERM, Signal::SIGHUP] {
        // SAFETY: restoring a default disposition runs no code of ours.
        let _ = unsafe { sigaction(signal, &default) };
    }
}

pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("workspace root")
        .to_path_buf()
}

pub fn config(name: &str) -> PathBuf {
    repo().join("configs").join(format!("{name}.toml"))
}

/// A fresh, empty folder for one test's files.
pub fn scratch(name: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::SeqCst);
    let dir =
        Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}-{}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write config");
    path
}

/// The exit code of a run that completed but failed a verdict.
pub const EXIT_VERDICT: i32 = 4;

/// The shipped configs whose verdicts fail by design, run alone, with the verdicts that
/// fail (docs/SCENARIOS.md says why), each marked `expect = "fail"` in its config. Every
/// other shipped config passes all of its verdicts. `tests/golden_logs.rs` checks this
/// list against every shipped config (they fail, as expected, and the run exits 0).
pub const FAILING_BY_DESIGN: &[(&str, &[&str])] = &[
    // A short preview overshoots the path, a long one creeps in.
    ("hw2_lp5", &["overshoot"]),
    ("hw2_lp30", &["converges"]),
    // Open loop spins; s1 lets beta drift; s2 gives up some yaw-rate tracking.
    ("hw4_open", &["beta_small"]),
    ("hw4_s1", &["beta_small"]),
    ("hw4_s2", &["tracks_gamma_des"]),
    // The seed's linear equivalent control spins the car.
    (
        "hw4_s1_linear",
        &["beta_small", "in_boundary_layer", "tracks_gamma_des"],
    ),
    (
        "hw4_s2_linear",
        &["beta_small", "in_boundary_layer", "tracks_gamma_des"],
    ),
    // The sweeps run alone as the config they extend: s1, s1 with linear control.
    ("hw4_sweep", &["beta_small"]),
    // The studies run alone as s1 from straight ahead, 7 s: beta still drifts.
    ("hw4_study", &["beta_small"]),
    ("hw4_study_lhs", &["beta_small"]),
    (
        "hw4_linear_sweep",
        &["beta_small", "in_boundary_layer", "tracks_gamma_des"],
    ),
    // Sine with dwell at about 6.5 A without stability control: the car keeps yawing.
    ("hw4_swd_open", &["yaw_rate_1s", "yaw_rate_1_75s"]),
    // The 80 -> 50 km/h step demands -3 m/s^2 at once: no jerk limit in the upper level.
    ("hw5_speed", &["jerk"]),
    ("cr_std_cruise", &["jerk"]),
];

/// The verdicts of shipped config `name` that fail by design (none for most); a
/// [`variant`] of one (`NAME_variant`) inherits its base's.
pub fn failing_by_design(name: &str) -> Vec<&'static str> {
    let base = name.strip_suffix("_variant").unwrap_or(name);
    FAILING_BY_DESIGN
        .iter()
        .find(|(n, _)| *n == base)
        .map_or_else(Vec::new, |(_, v)| v.to_vec())
}

pub struct Run {
    pub output: Output,
    pub dir: PathBuf,
    /// The config's name (its file stem).
    pub config: String,
}

impl Run {
    pub fn code(&self) -> Option<i32> {
        self.output.status.code()
    }
    pub fn stderr(&self) -> String {
        String::from_utf8_lossy(&self.output.stderr).into_owned()
    }
    pub fn stdout(&self) -> String {
        String::from_utf8_lossy(&self.output.stdout).into_owned()
    }
    pub fn log(&self) -> Log {
        Log::read(&self.dir.join("log.csv"))
    }
    pub fn summary(&self) -> serde_json::Value {
        let text = std::fs::read_to_string(self.dir.join("summary.json")).expect("summary.json");
        serde_json::from_str(&text).expect("summary is JSON")
    }
    pub fn log_bytes(&self) -> Vec<u8> {
        std::fs::read(self.dir.join("log.csv")).expect("log.csv")
    }
    /// The names of the verdicts that failed, from the summary.
    pub fn failed_verdicts(&self) -> Vec<String> {
        self.summary()["verdicts"]
            .as_array()
            .map(|list| {
                list.iter()
                    .filter(|v| v["status"] == "fail")
                    .filter_map(|v| v["name"].as_str().map(str::to_string))
                    .collect()
            })
            .unwrap_or_default()
    }

    /// The names of the verdicts the config expects to fail (`expect = "fail"`), from
    /// the summary.
    pub fn expected_failures(&self) -> Vec<String> {
        self.summary()["verdicts"]
            .as_array()
            .map(|list| {
                list.iter()
                    .filter(|v| v["expect"] == "fail")
                    .filter_map(|v| v["name"].as_str().map(str::to_string))
                    .collect()
            })
            .unwrap_or_default()
    }

    /// Fails the test with the run's output unless it completed with no verdict failing
    /// but those of [`FAILING_BY_DESIGN`] for its config (a shortened run may evaluate
    /// fewer).
    pub fn assert_ok(&self) -> &Self {
        let code = self.code();
        let allowed = failing_by_design(&self.config);
        let expected = code == Some(0)
            || (code == Some(EXIT_VERDICT)
                && self
                    .failed_verdicts()
                    .iter()
                    .all(|v| allowed.contains(&v.as_str())));
        assert!(
            expected,
            "run failed (exit {code:?}, verdicts failed {:?}, by design {allowed:?}):\n{}\n{}",
            if code == Some(EXIT_VERDICT) {
                self.failed_verdicts()
            } else {
                Vec::new()
            },
            self.stdout(),
            self.stderr()
        );
        self
    }
}

/// Runs a command to its end, failing the test with its stderr unless it succeeds.
pub fn succeed(command: &mut Command) -> Output {
    let output = command.bounded_output().expect("the command starts");
    assert!(
        output.status.success(),
        "{:?} failed:\n{}",
        command,
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

/// Runs a scenario to completion with its results in a scratch folder.
pub fn run(config: &Path, extra: &[&str]) -> Run {
    let name = config.file_stem().and_then(|s| s.to_str()).unwrap_or("run");
    let dir = scratch(name);
    let output = orchestrator()
        .arg(config)
        .arg("--out")
        .arg(&dir)
        .args(extra)
        .bounded_output()
        .expect("orchestrator runs");
    Run {
        output,
        dir,
        config: name.to_string(),
    }
}

/// Runs config `name` as processes and in-process: both succeed, each summary names its
/// hosting, and the two logs are byte for byte the same.
pub fn assert_hostings_agree(name: &str) {
    let processes = run(&config(name), &[]);
    let in_process = run(&config(name), &["--in-process"]);
    processes.assert_ok();
    in_process.assert_ok();
    assert_eq!(processes.summary()["hosting"], "processes");
    assert_eq!(in_process.summary()["hosting"], "in-process");
    assert!(
        processes.log_bytes() == in_process.log_bytes(),
        "{name}: hostings differ"
    );
}

/// A signal log: header names without units, and the rows.
pub struct Log {
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Log {
    /// Reads a log, checking that every row is complete and numeric.
    pub fn read(path: &Path) -> Log {
        let text = std::fs::read_to_string(path).expect("log.csv");
        let mut lines = text.lines();
        let header: Vec<String> = lines
            .next()
            .expect("header")
            .split(',')
            .map(|h| h.split(" [").next().unwrap_or(h).to_string())
            .collect();
        let rows = lines
            .enumerate()
            .map(|(i, line)| {
                let cells: Vec<f64> = line
                    .split(',')
                    .map(|c| {
                        c.parse()
                            .unwrap_or_else(|_| panic!("row {}: '{c}' is not a number", i + 2))
                    })
                    .collect();
                assert_eq!(
                    cells.len(),
                    header.len(),
                    "row {} is incomplete: {line}",
                    i + 2
                );
                cells
            })
            .collect();
        Log { header, rows }
    }

    pub fn column(&self, name: &str) -> Vec<f64> {
        let i = self
            .header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header));
        self.rows.iter().map(|r| r[i]).collect()
    }

    pub fn last(&self, name: &str) -> f64 {
        *self.column(name).last().expect("rows")
    }
}

pub fn relative_error(actual: f64, expected: f64) -> f64 {
    (actual - expected).abs() / expected.abs()
}

/// Process ids of the children of `parent` (from /proc), with their command lines.
pub fn children(parent: u32) -> Vec<(u32, String)> {
    let mut found = Vec::new();
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return found;
    };
    for entry in entries.flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            continue;
        };
        let Some((_, rest)) = stat.rsplit_once(')') else {
            continue;
        };
        let ppid: u32 = rest
            .split_whitespace()
            .nth(1)
            .and_then(|p| p.parse().ok())
            .unwrap_or(0);
        if ppid == parent {
            let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
            let cmdline = String::from_utf8_lossy(&cmdline).replace('\0', " ");
            found.push((pid, cmdline));
        }
    }
    found
}

/// The child of `parent` hosting component `instance`.
pub fn component_pid(parent: u32, instance: &str) -> Option<u32> {
    let needle = format!("--instance {instance} ");
    children(parent)
        .into_iter()
        .find(|(_, cmd)| cmd.contains(&needle))
        .map(|(pid, _)| pid)
}

/// Whether a process exists and is not a zombie.
pub fn alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => !stat
            .rsplit_once(')')
            .is_some_and(|(_, rest)| rest.trim_start().starts_with('Z')),
        Err(_) => false,
    }
}

pub fn wait_until(timeout: Duration, mut condition: impl FnMut() -> bool) -> bool {
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        if condition() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    condition()
}

/// What iceoryx2 keeps for the runs of orchestrator `pid`: its shared memory in
/// `/dev/shm` (named after the run's prefix) and the runs' root folders.
pub fn shared_memory_of(pid: u32) -> Vec<PathBuf> {
    let file = format!("{}{pid}_", transport::PREFIX_START);
    let root = format!("{}{pid}-", transport::ROOT_START);
    std::fs::read_dir(transport::SHM_DIR)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name.starts_with(&file) || name.starts_with(&root)
        })
        .map(|e| e.path())
        .collect()
}

/// A config that extends a shipped one and changes a few keys.
pub fn variant(dir: &Path, base: &str, extra: &str) -> PathBuf {
    let text = format!(
        "extends = {:?}\n{extra}\n",
        config(base).display().to_string()
    );
    write(dir, &format!("{base}_variant.toml"), &text)
}

/// Sends a signal by name (`KILL`, `STOP`, `TERM`, `INT`) to a process.
pub fn send_signal(pid: u32, name: &str) {
    use nix::sys::signal::Signal;
    let signal: Signal = format!("SIG{name}")
        .parse()
        .unwrap_or_else(|_| panic!("no signal {name}"));
    nix::sys::signal::kill(nix::unistd::Pid::from_raw(pid as i32), signal)
        .unwrap_or_else(|e| panic!("kill -{name} {pid}: {e}"));
}

/// A small deterministic generator (xorshift64): a trial plan reproducible from its seed.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.max(1))
    }
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    pub fn below(&mut self, n: u64) -> u64 {
        self.next() % n.max(1)
    }
}

/// Busy loops on `count` threads until dropped: a loaded machine for a test that must
/// hold under load.
pub struct CpuHogs {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    threads: Vec<std::thread::JoinHandle<()>>,
}

impl CpuHogs {
    pub fn start(count: usize) -> CpuHogs {
        use std::sync::atomic::{AtomicBool, Ordering};
        let stop = std::sync::Arc::new(AtomicBool::new(false));
        let threads = (0..count)
            .map(|_| {
                let stop = stop.clone();
                std::thread::spawn(move || {
                    let mut x = 0u64;
                    while !stop.load(Ordering::Relaxed) {
                        x = std::hint::black_box(
                            x.wrapping_mul(6364136223846793005).wrapping_add(1),
                        );
                    }
                })
            })
            .collect();
        CpuHogs { stop, threads }
    }
}

impl Drop for CpuHogs {
    fn drop(&mut self) {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

/// The longest a command of a test may take before the test calls it hung (a sweep or a
/// report of many runs on a machine at load 10 included).
pub const COMMAND_BOUND: std::time::Duration = std::time::Duration::from_secs(600);

/// `Command::output`, bounded: a command that has not ended within [`COMMAND_BOUND`] is
/// killed and the test fails naming it, instead of waiting for ever.
pub trait Bounded {
    fn bounded_output(&mut self) -> std::io::Result<std::process::Output>;
}

impl Bounded for std::process::Command {
    fn bounded_output(&mut self) -> std::io::Result<std::process::Output> {
        use std::io::Read;
        use std::process::Stdio;
        let shown = format!("{self:?}");
        let mut child = self.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn()?;
        let reader = |stream: Option<Box<dyn Read + Send>>| {
            std::thread::spawn(move || {
                let mut bytes = Vec::new();
                if let Some(mut stream) = stream {
                    let _ = stream.read_to_end(&mut bytes);
                }
                bytes
            })
        };
        let stdout = reader(
            child
                .stdout
                .take()
                .map(|s| Box::new(s) as Box<dyn Read + Send>),
        );
        let stderr = reader(
            child
                .stderr
                .take()
                .map(|s| Box::new(s) as Box<dyn Read + Send>),
        );
        let deadline = Instant::now() + COMMAND_BOUND;
        let status = loop {
            if let Some(status) = child.try_wait()? {
                break status;
            }
            if Instant::now() > deadline {
                let _ = child.kill();
                let _ = child.wait();
                panic!("{shown} did not end within {COMMAND_BOUND:?}");
            }
            std::thread::sleep(Duration::from_millis(2));
        };
        Ok(std::process::Output {
            status,
            stdout: stdout.join().unwrap_or_default(),
            stderr: stderr.join().unwrap_or_default(),
        })
    }
}
