//! The bench's own child processes: starting a worker (a re-execution of this binary,
//! pinned as the candidate says, dying with its parent), reaping them, and a nonce for
//! their scratch folders.

use std::os::unix::process::CommandExt;
use std::process::{Child, Command, Stdio};

use crate::candidates::Candidate;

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
    hosting::spawn::pinned_dying_with_parent(&mut command, cpus);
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
