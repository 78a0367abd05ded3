//! What a late component process was doing, read from the kernel: whether it computed
//! (busy in a loop), waited for something that did not come, was stopped, or was ready
//! to run but not given a CPU by a loaded machine. A late component is named at its
//! timeout whatever the answer; the answer only makes the message say which it was.

use std::time::Duration;

/// What the kernel says a process is doing (field 3 of `/proc/<pid>/stat`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProcessState {
    Running,
    Sleeping,
    Stopped,
    Gone,
    Other(char),
}

impl ProcessState {
    pub fn of(pid: u32) -> ProcessState {
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            return ProcessState::Gone;
        };
        match stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.trim_start().chars().next())
        {
            Some('R') => ProcessState::Running,
            Some('S') | Some('D') => ProcessState::Sleeping,
            Some('T') | Some('t') => ProcessState::Stopped,
            Some('Z') | Some('X') | None => ProcessState::Gone,
            Some(c) => ProcessState::Other(c),
        }
    }

    pub fn describe(self) -> String {
        match self {
            ProcessState::Running => "running".into(),
            ProcessState::Sleeping => "sleeping".into(),
            ProcessState::Stopped => "stopped".into(),
            ProcessState::Gone => "gone".into(),
            ProcessState::Other(c) => format!("in state {c}"),
        }
    }
}

/// A process's use of the machine so far (`/proc/<pid>/schedstat` of its main thread):
/// time on a CPU, and time ready to run but queued for one.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ProcessLoad {
    pub on_cpu_ns: u64,
    pub queued_ns: u64,
}

impl ProcessLoad {
    pub fn of(pid: u32) -> ProcessLoad {
        let text = std::fs::read_to_string(format!("/proc/{pid}/schedstat")).unwrap_or_default();
        let mut fields = text
            .split_whitespace()
            .map(|f| f.parse::<u64>().unwrap_or(0));
        ProcessLoad {
            on_cpu_ns: fields.next().unwrap_or(0),
            queued_ns: fields.next().unwrap_or(0),
        }
    }

    /// What it did between `earlier` and now.
    pub fn since(&self, earlier: &ProcessLoad) -> ProcessLoad {
        ProcessLoad {
            on_cpu_ns: self.on_cpu_ns.saturating_sub(earlier.on_cpu_ns),
            queued_ns: self.queued_ns.saturating_sub(earlier.queued_ns),
        }
    }
}

/// Why a component was late, as far as the kernel can tell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lateness {
    /// Stopped (`SIGSTOP`, a debugger): it cannot answer until continued.
    Stopped,
    /// It computed through a good part of the wait (a tenth or more of it on a CPU, where
    /// a step of the bench's own models takes microseconds): caught in a loop, or slow.
    Busy,
    /// It was ready to run most of the wait but hardly got a CPU: the machine did not
    /// schedule it.
    NotScheduled,
    /// It slept: it waits for something that did not come.
    Waiting,
    /// Its process is gone.
    Gone,
}

impl Lateness {
    /// Judges a wait of `waited` from the process's state and what it did meanwhile.
    pub fn judge(state: ProcessState, during: ProcessLoad, waited: Duration) -> Lateness {
        let waited = waited.as_nanos();
        match state {
            ProcessState::Stopped => Lateness::Stopped,
            ProcessState::Gone => Lateness::Gone,
            _ if u128::from(during.on_cpu_ns) * 10 >= waited => Lateness::Busy,
            // Ready to run now but hardly run: the kernel counts the time a task waits
            // for a CPU only once it gets one, so one still waiting shows little of it.
            ProcessState::Running => Lateness::NotScheduled,
            _ if u128::from(during.queued_ns) * 2 > waited => Lateness::NotScheduled,
            _ => Lateness::Waiting,
        }
    }
}

/// A timed-out component's error: what the step took, what the process did meanwhile
/// (`during`: since it was first late, if known), and how loaded the machine was.
pub fn timeout_detail(
    what: &str,
    waited: Duration,
    pid: u32,
    during: Option<(ProcessLoad, Duration)>,
) -> String {
    format!(
        "no answer to its {what} within {} s ({})",
        seconds(waited),
        process_detail(pid, during)
    )
}

/// `pid 4711 is running; it was ready to run but … ; load average 5.20 on 2 CPUs`: what
/// the process did while late (`during`, if known) and how loaded the machine was.
pub fn process_detail(pid: u32, during: Option<(ProcessLoad, Duration)>) -> String {
    let state = settled_state(pid);
    let mut text = format!("pid {pid} is {}", state.describe());
    if let Some((load, over)) = during {
        let cpu = Duration::from_nanos(load.on_cpu_ns);
        let queued = Duration::from_nanos(load.queued_ns);
        let why = match Lateness::judge(state, load, over) {
            Lateness::Busy => format!(
                "; it used {} s of CPU while late (and waited {} s for one): busy, not waiting",
                seconds(cpu),
                seconds(queued)
            ),
            Lateness::NotScheduled => format!(
                "; it was ready to run but got {} s of CPU while late (and waited {} s for one): the machine did not schedule it{}",
                seconds(cpu),
                seconds(queued),
                holders_of_its_cpus(pid)
            ),
            Lateness::Waiting => format!(
                "; it used {} s of CPU while late: waiting for something that did not come",
                seconds(cpu)
            ),
            Lateness::Stopped | Lateness::Gone => String::new(),
        };
        text.push_str(&why);
    }
    text.push_str(&format!("; {}", machine_load()));
    text
}

/// `; CPU 0 is held by pid 4711 (spin) at SCHED_FIFO 39`: the real-time tasks of other
/// processes running on the CPUs `pid` may use, which explain why it got none; empty
/// when there are none (the machine was merely loaded).
fn holders_of_its_cpus(pid: u32) -> String {
    let Ok(allowed) = nix::sched::sched_getaffinity(nix::unistd::Pid::from_raw(pid as i32)) else {
        return String::new();
    };
    crate::rt_tasks::holders(&[pid, std::process::id()])
        .iter()
        .filter(|t| allowed.is_set(t.cpu).unwrap_or(false))
        .map(|t| {
            format!(
                "; CPU {} is held by pid {} ({}) at {} {}",
                t.cpu, t.pid, t.command, t.policy, t.priority
            )
        })
        .collect()
}

/// The state of `pid`, read three times a millisecond apart: a waiting process the
/// master just nudged is running for a moment, one the machine does not schedule stays
/// ready to run.
fn settled_state(pid: u32) -> ProcessState {
    let mut state = ProcessState::of(pid);
    for _ in 0..2 {
        if state != ProcessState::Running {
            break;
        }
        std::thread::sleep(Duration::from_millis(1));
        state = ProcessState::of(pid);
    }
    state
}

/// `load average 5.20 on 2 CPUs`, from `/proc/loadavg`.
pub fn machine_load() -> String {
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "?".into());
    // The machine's CPUs, not this process's: the orchestrator may be pinned to one.
    let cpus = std::fs::read_to_string("/proc/cpuinfo")
        .map(|t| t.lines().filter(|l| l.starts_with("processor")).count())
        .unwrap_or(0)
        .max(1);
    format!("load average {load} on {cpus} CPUs")
}

/// Seconds as a person reads them: milliseconds and below are not rounded away.
pub fn seconds(d: Duration) -> String {
    let s = d.as_secs_f64();
    if s >= 1.0 {
        format!("{s:.3}")
    } else {
        format!("{}", (s * 1e9).round() / 1e9)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(cpu_ms: u64, queued_ms: u64) -> ProcessLoad {
        ProcessLoad {
            on_cpu_ns: cpu_ms * 1_000_000,
            queued_ns: queued_ms * 1_000_000,
        }
    }

    #[test]
    fn the_kernel_tells_busy_from_waiting_from_not_scheduled() {
        let two = Duration::from_secs(2);
        let judge = |state, l| Lateness::judge(state, l, two);
        assert_eq!(judge(ProcessState::Running, load(1900, 50)), Lateness::Busy);
        // A loop on a loaded machine: a third of a CPU, queued the rest of the time.
        assert_eq!(
            judge(ProcessState::Running, load(600, 1300)),
            Lateness::Busy
        );
        assert_eq!(
            judge(ProcessState::Sleeping, load(30, 1800)),
            Lateness::NotScheduled
        );
        // Still waiting for its first CPU: nothing counted yet.
        assert_eq!(
            judge(ProcessState::Running, load(0, 0)),
            Lateness::NotScheduled
        );
        assert_eq!(judge(ProcessState::Sleeping, load(1, 2)), Lateness::Waiting);
        assert_eq!(judge(ProcessState::Stopped, load(0, 0)), Lateness::Stopped);
        assert_eq!(judge(ProcessState::Gone, load(1900, 0)), Lateness::Gone);
    }

    #[test]
    fn this_process_is_read_from_the_kernel() {
        // This thread: /proc/<tid> is a thread's own view.
        let me = nix::unistd::gettid().as_raw() as u32;
        assert_eq!(ProcessState::of(me), ProcessState::Running);
        let before = ProcessLoad::of(me);
        let spin = std::time::Instant::now();
        let mut x = 0u64;
        while spin.elapsed() < Duration::from_millis(20) {
            x = std::hint::black_box(x.wrapping_mul(31).wrapping_add(1));
        }
        // The kernel accounts a task's time when it leaves the CPU.
        std::thread::sleep(Duration::from_millis(1));
        assert!(ProcessLoad::of(me).since(&before).on_cpu_ns > 0);
        assert_eq!(ProcessState::of(u32::MAX), ProcessState::Gone);
        let text = timeout_detail("Step", Duration::from_millis(2500), me, None);
        assert!(
            text.starts_with(&format!(
                "no answer to its Step within 2.500 s (pid {me} is running; load average"
            )),
            "{text}"
        );
    }

    #[test]
    fn seconds_keep_their_milliseconds() {
        assert_eq!(seconds(Duration::from_millis(2421)), "2.421");
        assert_eq!(seconds(Duration::from_micros(1500)), "0.0015");
    }
}
