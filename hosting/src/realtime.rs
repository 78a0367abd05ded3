//! Real-time privileges for a paced run, where Linux permits them: `SCHED_FIFO` for the
//! orchestrator's master thread and (one priority lower) for the component processes,
//! memory locked with `mlockall` so that no page fault lands in a step, and the stack
//! pre-faulted. Where they are not permitted the run goes on at normal priority and
//! says once what was not granted and how to grant it.
//!
//! Why this cannot hang the machine: under `SCHED_FIFO` nothing of the run polls. The
//! master and the components wait in the kernel (`wait = "blocking"`; a priority with a
//! polling wait is refused), every wait has a timeout, the master's pacing spin is
//! bounded (`master::pacing::spin_for`), and the master runs above its components from
//! before it starts them until they are reaped, so a component stuck in a loop cannot
//! keep the master from noticing its timeout and killing it; at shutdown the components
//! go back to normal scheduling ([`set_normal_of`]) and are all killed before any is
//! reaped. The kernel's RT throttling (`sched_rt_runtime_us`, 95 % by default) is a
//! last resort beneath that, not part of the design.

use nix::libc;
use nix::sys::mman::{mlockall, munlockall, MlockAllFlags};
use nix::sys::resource::{getrlimit, Resource};
use serde::{Deserialize, Serialize};

/// Set in a component process's environment when it should lock its memory (the
/// orchestrator sets its scheduling before `exec`; memory locks do not survive `exec`).
pub const MEMLOCK_ENV: &str = "SIMBENCH_MEMLOCK";

/// Stack touched ahead of the run so that its pages exist (and are locked) before the
/// first step [bytes].
const PREFAULT_STACK_BYTES: usize = 512 << 10;

/// What a process of the run was granted, for the summary and the terminal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Privileges {
    /// `SCHED_FIFO 40`, or `SCHED_OTHER` when not asked or not granted.
    pub scheduler: String,
    /// The priority the components were started with (none: normal scheduling).
    pub component_priority: Option<u8>,
    /// `current and future`, `current`, or `no`.
    pub memory_locked: String,
    /// What was not granted and how to grant it (empty: everything asked was granted).
    pub not_granted: Vec<String>,
}

/// The facts that decide whether a process may use real-time scheduling and lock its
/// memory (`/proc/self/status`, `getrlimit`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Facts {
    pub root: bool,
    pub cap_sys_nice: bool,
    pub cap_ipc_lock: bool,
    /// `RLIMIT_RTPRIO` (the highest priority an unprivileged process may take).
    pub rtprio_limit: u64,
    /// `RLIMIT_MEMLOCK` [bytes]; `u64::MAX` for unlimited.
    pub memlock_limit: u64,
}

impl Facts {
    pub fn of_this_process() -> Facts {
        let caps = std::fs::read_to_string("/proc/self/status")
            .ok()
            .and_then(|s| {
                s.lines()
                    .find_map(|l| l.strip_prefix("CapEff:"))
                    .and_then(|v| u64::from_str_radix(v.trim(), 16).ok())
            })
            .unwrap_or(0);
        let limit = |resource| match getrlimit(resource) {
            Ok((current, _)) if current == libc::RLIM_INFINITY => u64::MAX,
            Ok((current, _)) => current,
            Err(_) => 0,
        };
        Facts {
            root: nix::unistd::geteuid().is_root(),
            cap_sys_nice: caps & (1 << CAP_SYS_NICE) != 0,
            cap_ipc_lock: caps & (1 << CAP_IPC_LOCK) != 0,
            rtprio_limit: limit(Resource::RLIMIT_RTPRIO),
            memlock_limit: limit(Resource::RLIMIT_MEMLOCK),
        }
    }

    /// May a process with these facts take `SCHED_FIFO` at `priority`?
    pub fn may_schedule(&self, priority: u8) -> bool {
        self.cap_sys_nice || self.rtprio_limit >= u64::from(priority)
    }

    /// May it lock all of its memory, today's and tomorrow's, without limit?
    pub fn may_lock_everything(&self) -> bool {
        self.cap_ipc_lock || self.memlock_limit == u64::MAX
    }
}

/// Capability numbers (linux/capability.h).
const CAP_IPC_LOCK: u32 = 14;
const CAP_SYS_NICE: u32 = 23;

/// Why `SCHED_FIFO` at `priority` was refused with `errno`, and what grants it.
pub fn scheduling_refused(errno: i32, priority: u8, facts: &Facts) -> String {
    let why = if errno == libc::EPERM && !facts.may_schedule(priority) {
        format!(
            "{}no CAP_SYS_NICE, RLIMIT_RTPRIO {}",
            if facts.root { "" } else { "not root, " },
            facts.rtprio_limit
        )
    } else if errno == libc::EPERM {
        // Permitted by the process's rights, refused all the same: a cgroup without a
        // real-time budget (cpu.rt_runtime_us = 0, as in most containers).
        "refused although permitted (a cgroup without real-time runtime? see cpu.rt_runtime_us)"
            .to_string()
    } else {
        format!("{}", std::io::Error::from_raw_os_error(errno))
    };
    format!(
        "SCHED_FIFO {priority} not granted ({why}): the run goes on at normal priority. To grant it: `sudo setcap cap_sys_nice,cap_ipc_lock+ep target/release/orchestrator`, or `ulimit -r {priority}` (rtprio in /etc/security/limits.conf), or run under rtkit; or set realtime_priority = \"off\""
    )
}

/// Why `mlockall` was refused with `errno`, and what grants it.
pub fn locking_refused(errno: i32, facts: &Facts) -> String {
    let limit = if facts.memlock_limit == u64::MAX {
        "unlimited".to_string()
    } else {
        format!("{} KiB", facts.memlock_limit / 1024)
    };
    format!(
        "memory not locked ({}; RLIMIT_MEMLOCK {limit}): page faults may land in steps. To grant it: `sudo setcap cap_sys_nice,cap_ipc_lock+ep target/release/orchestrator`, or `ulimit -l unlimited`",
        std::io::Error::from_raw_os_error(errno)
    )
}

/// Puts the calling thread under `SCHED_FIFO` at `priority`; the errno on failure.
/// Async-signal-safe (one system call): also used between `fork` and `exec`.
pub fn set_fifo(priority: u8) -> Result<(), i32> {
    set_fifo_of(0, priority)
}

/// Puts thread `tid` (0: the calling thread) under `SCHED_FIFO` at `priority`; the errno
/// of a refusal.
pub fn set_fifo_of(tid: u32, priority: u8) -> Result<(), i32> {
    let param = libc::sched_param {
        sched_priority: i32::from(priority),
    };
    let tid = libc::pid_t::try_from(tid).map_err(|_| libc::ESRCH)?;
    // SAFETY: a valid sched_param for a thread id.
    if unsafe { libc::sched_setscheduler(tid, libc::SCHED_FIFO, &param) } == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error().raw_os_error().unwrap_or(0))
    }
}

/// Back to normal scheduling for the calling thread: what the master does before it
/// waits for anything that is not bounded by its own timeouts (a component to end, a
/// full log queue), so that no wait at `SCHED_FIFO` can hold a CPU.
pub fn set_normal() {
    set_normal_of(0);
}

/// The calling thread's `SCHED_FIFO` priority, if it runs under `SCHED_FIFO`.
pub fn fifo_priority() -> Option<u8> {
    // SAFETY: sched_getscheduler and sched_getparam of the calling thread (pid 0) with a
    // valid sched_param; read-only.
    let policy = unsafe { libc::sched_getscheduler(0) };
    if policy != libc::SCHED_FIFO {
        return None;
    }
    let mut param = libc::sched_param { sched_priority: 0 };
    if unsafe { libc::sched_getparam(0, &mut param) } != 0 {
        return None;
    }
    u8::try_from(param.sched_priority).ok()
}

/// Runs `wait` at normal scheduling when the calling thread is under `SCHED_FIFO`, and
/// puts the thread back at its priority afterwards: for a wait whose end does not depend
/// on the run's own timeouts.
pub fn waiting_at_normal_priority<T>(wait: impl FnOnce() -> T) -> T {
    let priority = fifo_priority();
    if priority.is_some() {
        set_normal();
    }
    let value = wait();
    if let Some(p) = priority {
        let _ = set_fifo(p);
    }
    value
}

/// Back to normal scheduling for process (thread) `pid`, 0 for the calling thread. At the
/// end of a run every component is put back before it is stopped or killed: a killed
/// process still has to run its exit, and under `SCHED_FIFO` a process spinning at the
/// same priority on its CPU would never let it.
pub fn set_normal_of(pid: u32) {
    let param = libc::sched_param { sched_priority: 0 };
    let pid = libc::pid_t::try_from(pid).unwrap_or(0);
    // SAFETY: a valid sched_param; lowering a process's own child's policy is permitted.
    unsafe { libc::sched_setscheduler(pid, libc::SCHED_OTHER, &param) };
}

/// Leaves real-time mode: normal scheduling for the calling thread and no memory locked,
/// so that what the process does next (the summary, another run of a bench) runs as any
/// other program.
pub fn leave() {
    set_normal();
    let _ = munlockall();
}

/// Locks the process's memory: all of it, now and later, where that is permitted without
/// limit; else what is mapped now (a later allocation beyond a small limit must not
/// fail). Returns what was locked, or why nothing was.
pub fn lock_memory(facts: &Facts) -> (&'static str, Option<String>) {
    let (flags, what) = if facts.may_lock_everything() {
        (
            MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE,
            "current and future",
        )
    } else {
        (MlockAllFlags::MCL_CURRENT, "current")
    };
    match mlockall(flags) {
        Ok(()) => {
            prefault_stack();
            (what, None)
        }
        Err(errno) => ("no", Some(locking_refused(errno as i32, facts))),
    }
}

/// Touches [`PREFAULT_STACK_BYTES`] of stack so that those pages exist before the run.
#[inline(never)]
fn prefault_stack() {
    let mut block = [0u8; PREFAULT_STACK_BYTES];
    for i in (0..block.len()).step_by(4096) {
        block[i] = 1;
    }
    std::hint::black_box(&mut block);
}

/// Enters real-time mode on the calling thread, for a run asking for `priority`; the
/// components were started at `priority - 1`.
pub fn enter(priority: u8, components: bool) -> Privileges {
    let facts = Facts::of_this_process();
    let mut not_granted = Vec::new();
    let scheduler = match set_fifo(priority) {
        Ok(()) => format!("SCHED_FIFO {priority}"),
        Err(errno) => {
            not_granted.push(scheduling_refused(errno, priority, &facts));
            "SCHED_OTHER".to_string()
        }
    };
    let granted = not_granted.is_empty();
    let (memory_locked, refused) = lock_memory(&facts);
    not_granted.extend(refused);
    Privileges {
        scheduler,
        component_priority: (granted && components).then(|| component_priority(priority)),
        memory_locked: memory_locked.to_string(),
        not_granted,
    }
}

/// Real-time mode of the calling thread, left when dropped (however the run ends).
pub struct Entered {
    pub privileges: Privileges,
}

impl Entered {
    /// See [`enter`].
    pub fn new(priority: u8, components: bool) -> Entered {
        Entered {
            privileges: enter(priority, components),
        }
    }
}

impl Drop for Entered {
    fn drop(&mut self) {
        leave();
    }
}

/// The components' priority under a master at `priority`.
pub fn component_priority(priority: u8) -> u8 {
    priority.saturating_sub(1).max(1)
}

/// Whether the calling process may take `SCHED_FIFO` at `priority` (tried on a thread of
/// its own, which then ends: the caller's scheduling does not change).
pub fn probe(priority: u8) -> Result<(), i32> {
    std::thread::spawn(move || set_fifo(priority))
        .join()
        .unwrap_or(Err(0))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unprivileged() -> Facts {
        Facts {
            root: false,
            cap_sys_nice: false,
            cap_ipc_lock: false,
            rtprio_limit: 0,
            memlock_limit: 8 << 20,
        }
    }

    #[test]
    fn an_unprivileged_process_is_told_what_to_do() {
        let facts = unprivileged();
        assert!(!facts.may_schedule(40));
        let text = scheduling_refused(libc::EPERM, 40, &facts);
        for part in [
            "SCHED_FIFO 40 not granted",
            "not root, no CAP_SYS_NICE, RLIMIT_RTPRIO 0",
            "setcap cap_sys_nice,cap_ipc_lock+ep",
            "ulimit -r 40",
            "rtkit",
        ] {
            assert!(text.contains(part), "{text}");
        }
        let text = locking_refused(libc::ENOMEM, &facts);
        assert!(text.contains("RLIMIT_MEMLOCK 8192 KiB"), "{text}");
        assert!(!facts.may_lock_everything());
    }

    #[test]
    fn rtprio_or_the_capability_permit_scheduling() {
        let limited = Facts {
            rtprio_limit: 50,
            ..unprivileged()
        };
        assert!(limited.may_schedule(40));
        assert!(!limited.may_schedule(60));
        let capable = Facts {
            cap_sys_nice: true,
            ..unprivileged()
        };
        assert!(capable.may_schedule(98));
        // Permitted, and refused all the same: the cgroup.
        let text = scheduling_refused(libc::EPERM, 40, &capable);
        assert!(text.contains("cgroup"), "{text}");
    }

    #[test]
    fn components_run_below_the_master() {
        assert_eq!(component_priority(40), 39);
        assert_eq!(component_priority(2), 1);
    }
}
