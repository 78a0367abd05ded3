//! What the processes of a run are, seen from the operating system: how one ended, and
//! the CPUs they are pinned to.

use std::os::unix::process::ExitStatusExt;
use std::process::ExitStatus;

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

/// Pins the calling thread (and the threads it starts later) to `cpus`.
pub fn pin_current_thread(cpus: &[usize]) -> nix::Result<()> {
    match cpu_set(cpus)? {
        Some(set) => nix::sched::sched_setaffinity(Pid::from_raw(0), &set),
        None => Ok(()),
    }
}
