//! How a component process is started, whatever runs in it: the orchestrator's own binary
//! for a built-in kind or an FMU (`orchestrator component …`, shown as `plant`,
//! `controller` or `source`), or an external component's program (`COMMAND --launch
//! FILE`). Either way the process is told its launch file on its command line and in
//! `SIMBENCH_LAUNCH`, has no stdin or stdout, writes its stderr to the file given, runs
//! in a process group of its own (a terminal's Ctrl-C reaches only the orchestrator), on
//! the CPUs given, and is killed by the kernel when the orchestrator dies.

use std::fs::File;
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Child, Command, Stdio};

use nix::sys::signal::Signal;
use nix::unistd::Pid;

use scenario::kinds::{ComponentKind, ProcessEntry};

/// The command that hosts one component of kind `kind` under the name `instance`: its
/// own program, or the orchestrator's binary as `orchestrator component …` (shown by `ps`
/// as its role: `plant`, `controller`, `source`).
pub fn component_command(
    kind: &dyn ComponentKind,
    instance: &str,
    role: cosim::Role,
    executable: &Path,
) -> Command {
    match kind.process() {
        ProcessEntry::Program { command } => {
            let (program, arguments) = command
                .split_first()
                .map_or(("", &[][..]), |(p, a)| (p.as_str(), a));
            let mut command = Command::new(program);
            command.args(arguments);
            command
        }
        ProcessEntry::Own { arguments } => {
            own_command(executable, role.as_str(), instance, kind.name(), arguments)
        }
    }
}

/// `orchestrator component --instance INSTANCE --kind KIND ARGUMENTS…`, shown by `ps` as
/// `role`: how the orchestrator, or an agent on another host, runs a kind of its own.
pub fn own_command(
    executable: &Path,
    role: &str,
    instance: &str,
    kind: &str,
    arguments: impl IntoIterator<Item = impl AsRef<std::ffi::OsStr>>,
) -> Command {
    let mut command = Command::new(executable);
    command
        .arg0(role)
        .arg("component")
        .args(["--instance", instance])
        .args(["--kind", kind])
        .args(arguments);
    command
}

/// How a component process of a paced run is scheduled: its `SCHED_FIFO` priority, given
/// by the master once every component is connected (see [`crate::processes::raise`]), and
/// whether it locks its memory (told by [`crate::realtime::MEMLOCK_ENV`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Realtime {
    pub priority: Option<u8>,
    pub lock_memory: bool,
}

/// Starts `command` as a component process told `launch`, its stderr into `stderr`,
/// pinned to `cpus` if given, at normal scheduling (its start-up, whatever it polls, must
/// not hold a CPU at `SCHED_FIFO`), locking its memory if `realtime` says.
pub fn spawn(
    mut command: Command,
    launch: &Path,
    stderr: File,
    cpus: Option<nix::sched::CpuSet>,
    realtime: Realtime,
) -> std::io::Result<Child> {
    let master = std::process::id();
    command
        .arg("--launch")
        .arg(launch)
        .env(transport::LAUNCH_ENV, launch)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(stderr);
    if realtime.lock_memory {
        command.env(crate::realtime::MEMLOCK_ENV, "1");
    }
    // SAFETY: between fork and exec only async-signal-safe calls are made (setpgid,
    // sched_setscheduler, sched_setaffinity, prctl, getppid, _exit), and the closure
    // allocates nothing.
    unsafe {
        command.pre_exec(move || {
            let _ = nix::unistd::setpgid(Pid::from_raw(0), Pid::from_raw(0));
            // A child inherits its parent's policy: one forked by a master at FIFO 40
            // would start there, and a spinning start-up would hold the master's CPU.
            crate::realtime::set_normal();
            if let Some(set) = &cpus {
                nix::sched::sched_setaffinity(Pid::from_raw(0), set)
                    .map_err(std::io::Error::from)?;
            }
            nix::sys::prctl::set_pdeathsig(Signal::SIGKILL).map_err(std::io::Error::from)?;
            if nix::unistd::getppid().as_raw() as u32 != master {
                // The orchestrator died before the death signal was armed.
                nix::libc::_exit(1);
            }
            Ok(())
        });
    }
    command.spawn()
}

/// Has a helper process (an external component's `--describe`) run in a process group of
/// its own, so that it and whatever it starts can be killed together, and be killed by
/// the kernel when the thread that starts it ends.
pub fn own_group_dying_with_parent(command: &mut Command) {
    // SAFETY: setpgid and prctl are async-signal-safe; nothing is allocated.
    unsafe {
        command.pre_exec(|| {
            let _ = nix::unistd::setpgid(Pid::from_raw(0), Pid::from_raw(0));
            nix::sys::prctl::set_pdeathsig(Signal::SIGKILL).map_err(std::io::Error::from)
        });
    }
}

/// Has the kernel send `signal` to the child started by `command` when the thread that
/// starts it ends — the orchestrator or one of its sweep workers — so no child outlives
/// the process that started it.
pub fn die_with_parent(command: &mut Command, signal: Signal) {
    // SAFETY: prctl is async-signal-safe.
    unsafe {
        command
            .pre_exec(move || nix::sys::prctl::set_pdeathsig(signal).map_err(std::io::Error::from));
    }
}

/// Has the child started by `command` be killed by the kernel when the thread that
/// starts it ends, and run on `cpus` if given (a benchmark's worker).
pub fn pinned_dying_with_parent(command: &mut Command, cpus: Option<nix::sched::CpuSet>) {
    // SAFETY: only async-signal-safe calls between fork and exec (prctl,
    // sched_setaffinity); nothing is allocated.
    unsafe {
        command.pre_exec(move || {
            nix::sys::prctl::set_pdeathsig(Signal::SIGKILL).map_err(std::io::Error::from)?;
            if let Some(set) = &cpus {
                nix::sched::sched_setaffinity(Pid::from_raw(0), set)
                    .map_err(std::io::Error::from)?;
            }
            Ok(())
        });
    }
}

/// The program a component of `kind` runs, for messages.
pub fn program_of(kind: &dyn ComponentKind, executable: &Path) -> String {
    kind.process().shown(executable)
}
