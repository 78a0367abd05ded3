//! The worker processes of the hand-off floor: `orchestrator bench-worker …`, started by
//! the bench itself, pinned as the candidate says, dying with their parent.

use std::ffi::OsString;
use std::os::unix::process::CommandExt;
use std::process::{Child, Command, Stdio};

use transport::{EventFlavor, RunPrefix, WaitStrategy};

use crate::candidates::{Candidate, Cpus};

/// Runs a worker from the command line after `orchestrator bench-worker` (written by
/// [`spawn`] and its callers: `--prefix`, `--root`, `--index`, `--count`, `--events`,
/// `--wait`).
pub fn main(args: &[OsString]) -> i32 {
    transport::quiet_iceoryx_logging();
    let value = |key: &str| -> String {
        args.iter()
            .position(|a| a == key)
            .and_then(|i| args.get(i + 1))
            .map(|v| v.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let index: usize = value("--index").parse().unwrap_or(0);
    let count: usize = value("--count").parse().unwrap_or(0);
    let candidate = match (
        EventFlavor::parse(&value("--events")),
        WaitStrategy::parse(&value("--wait")),
    ) {
        (Some(events), Some(wait)) => Candidate {
            events,
            wait,
            cpus: Cpus::Any,
        },
        _ => {
            eprintln!("bench worker {index}: bad --events or --wait");
            return 2;
        }
    };
    let root = std::path::PathBuf::from(value("--root"));
    let result = RunPrefix::join(&value("--prefix"), &root)
        .map_err(|e| e.to_string())
        .and_then(|prefix| crate::chain::serve(&prefix, index, count, &candidate));
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("bench worker {index}: {e}");
            1
        }
    }
}

/// Starts a worker: a re-execution of this binary, dying with its parent, pinned as the
/// candidate says.
pub fn spawn(candidate: &Candidate, args: &[String]) -> std::io::Result<Child> {
    let mut command = Command::new(std::env::current_exe()?);
    command
        .arg0("bench-worker")
        .arg("bench-worker")
        .args(args)
        .args(["--events", candidate.events.as_str()])
        .args(["--wait", candidate.wait.as_str()])
        .stdin(Stdio::null())
        .stdout(Stdio::null());
    let cpus = hosting::processes::cpu_set(&candidate.cpu_list()).map_err(std::io::Error::from)?;
    // SAFETY: only async-signal-safe calls between fork and exec.
    unsafe {
        command.pre_exec(move || {
            nix::sys::prctl::set_pdeathsig(nix::sys::signal::Signal::SIGKILL)
                .map_err(std::io::Error::from)?;
            if let Some(set) = &cpus {
                nix::sched::sched_setaffinity(nix::unistd::Pid::from_raw(0), set)
                    .map_err(std::io::Error::from)?;
            }
            Ok(())
        });
    }
    command.spawn()
}

/// Waits for the workers, killing any that did not stop within a second.
pub fn reap(children: Vec<Child>) {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(1);
    for mut child in children {
        while std::time::Instant::now() < deadline {
            if let Ok(Some(_)) = child.try_wait() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        let _ = child.kill();
        let _ = child.wait();
    }
}

/// Distinguishes the scratch folders of one bench process.
pub fn nonce() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0x_b000);
    COUNTER.fetch_add(1, Ordering::Relaxed)
}
