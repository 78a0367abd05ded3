//! What the processes of a run are, seen from the operating system: how one ended, and
//! the CPUs they are pinned to, and how they are freed from them.

use std::os::unix::process::ExitStatusExt;
use std::process::ExitStatus;

use std::sync::OnceLock;

use nix::sched::CpuSet;
use nix::sys::signal::Signal;
use nix::unistd::Pid;

pub fn describe_exit(status: ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(code), _) => format!("exited with code {code}"),
        (None, Some(sig)) => {
            let signal = Signal::try_from(sig).ok();
            let name = signal.map_or_else(|| format!("signal {sig}"), |s| s.as_str().to_string());
            // What a crash of the bench's own component most likely means.
            let why = match signal {
                Some(Signal::SIGSEGV | Signal::SIGBUS) => {
                    " (a crash: memory it read was not what it should be — the run's shared memory altered or removed by another process, or a bug in the component)"
                }
                _ => "",
            };
            format!("was killed by {name}{why}")
        }
        _ => "ended".to_string(),
    }
}

/// The CPU set for `cpus` (none when empty).
pub fn cpu_set(cpus: &[usize]) -> nix::Result<Option<nix::sched::CpuSet>> {
    if cpus.is_empty() {
        return Ok(None);
    }
    let mut set = nix::sched::CpuSet::new();
    for &cpu in cpus {
        set.set(cpu)?;
    }
    Ok(Some(set))
}

/// The CPUs the orchestrator had before it first pinned a run: where a run's processes go
/// back to when the run is over.
static BEFORE_PINNING: OnceLock<CpuSet> = OnceLock::new();

/// Pins the calling thread (and the threads it starts later) to `cpus`.
pub fn pin_current_thread(cpus: &[usize]) -> nix::Result<()> {
    match cpu_set(cpus)? {
        Some(set) => {
            if let Ok(before) = nix::sched::sched_getaffinity(Pid::from_raw(0)) {
                BEFORE_PINNING.get_or_init(|| before);
            }
            nix::sched::sched_setaffinity(Pid::from_raw(0), &set)
        }
        None => Ok(()),
    }
}

/// Puts every thread of component process `pid` under `SCHED_FIFO` at `priority`: done by
/// the master once every component has connected, so that no start-up (an interpreter's
/// imports, an FMU's instantiation, a poll for a service another component is making)
/// runs at a priority that keeps the others on its CPU from starting. A refusal leaves it
/// at normal scheduling.
pub fn raise(pid: u32, priority: u8) {
    for tid in threads_of(pid) {
        let _ = crate::realtime::set_fifo_of(tid, priority);
    }
}

/// The threads of process `pid` (0: the orchestrator); the process alone where they
/// cannot be listed (one gone already has nothing to change).
fn threads_of(pid: u32) -> Vec<u32> {
    let tasks = if pid == 0 {
        "/proc/self/task".to_string()
    } else {
        format!("/proc/{pid}/task")
    };
    let threads: Vec<u32> = std::fs::read_dir(tasks)
        .map(|entries| {
            entries
                .flatten()
                .filter_map(|e| e.file_name().to_str()?.parse().ok())
                .collect()
        })
        .unwrap_or_default();
    if threads.is_empty() {
        vec![pid]
    } else {
        threads
    }
}

/// Frees process `pid` (0: the orchestrator) from the run: each of its threads back at
/// normal scheduling and on the CPUs the orchestrator had before it pinned the run. A
/// killed process still has to run its exit: at `SCHED_FIFO`, or pinned to a CPU that a
/// real-time task of another program holds, it would wait for that CPU as long as the
/// task holds it, and so would the orchestrator reaping it.
pub fn release(pid: u32) {
    for tid in threads_of(pid) {
        crate::realtime::set_normal_of(tid);
        if let Some(set) = BEFORE_PINNING.get() {
            let _ = nix::sched::sched_setaffinity(Pid::from_raw(tid as i32), set);
        }
    }
}
