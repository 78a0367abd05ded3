//! The real-time tasks of the machine, as `/proc` shows them: which CPUs other programs
//! hold at `SCHED_FIFO` or `SCHED_RR`. A run placed on such a CPU, or waiting for one,
//! gets none of it; the run's placement avoids them and a late component names them.

/// A task the kernel runs at a real-time policy (`SCHED_FIFO`, `SCHED_RR`): on a CPU it
/// holds, no task of a lower or equal real-time priority (nor, beyond the kernel's
/// throttling, any normal one) runs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RealTimeTask {
    pub pid: u32,
    pub command: String,
    pub cpu: usize,
    pub policy: &'static str,
    pub priority: u32,
    pub running: bool,
}

impl RealTimeTask {
    /// Reads a task from the text of its `/proc/<pid>/task/<tid>/stat`; None for a task
    /// of a normal policy or a text that does not parse.
    fn parse(stat: &str) -> Option<RealTimeTask> {
        let (head, rest) = stat.rsplit_once(')')?;
        let (pid, command) = head.split_once(" (")?;
        let fields: Vec<&str> = rest.split_whitespace().collect();
        // Fields 3 (state), 39 (processor), 40 (rt_priority), 41 (policy) of proc(5).
        let policy = match *fields.get(38)? {
            "1" => "SCHED_FIFO",
            "2" => "SCHED_RR",
            _ => return None,
        };
        Some(RealTimeTask {
            pid: pid.trim().parse().ok()?,
            command: command.to_string(),
            cpu: fields.get(36)?.parse().ok()?,
            policy,
            priority: fields.get(37)?.parse().ok()?,
            running: *fields.first()? == "R",
        })
    }
}

/// Every task of the machine at a real-time policy, as `/proc` shows them (threads
/// included: a real-time thread holds a CPU as well as a process).
pub fn real_time_tasks() -> Vec<RealTimeTask> {
    let Ok(processes) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    let mut tasks = Vec::new();
    for process in processes.flatten() {
        let name = process.file_name();
        let Some(pid) = name
            .to_str()
            .filter(|n| n.bytes().all(|b| b.is_ascii_digit()))
        else {
            continue;
        };
        let Ok(threads) = std::fs::read_dir(process.path().join("task")) else {
            continue;
        };
        for thread in threads.flatten() {
            let Ok(stat) = std::fs::read_to_string(thread.path().join("stat")) else {
                continue;
            };
            // A thread's stat names the thread; the holder is its process.
            if let Some(mut task) = RealTimeTask::parse(&stat) {
                task.pid = pid.parse().unwrap_or(task.pid);
                task.command = std::fs::read_to_string(process.path().join("comm"))
                    .map(|c| c.trim().to_string())
                    .unwrap_or(task.command);
                tasks.push(task);
            }
        }
    }
    tasks
}

/// The CPUs on which a task of another process runs at a real-time policy now.
pub fn held_cpus() -> Vec<usize> {
    holders(&[std::process::id()])
        .into_iter()
        .map(|t| t.cpu)
        .collect()
}

/// One running real-time task per CPU that has one, by CPU (the lowest pid where
/// several), leaving out the processes `except`.
pub fn holders(except: &[u32]) -> Vec<RealTimeTask> {
    let mut held: Vec<RealTimeTask> = real_time_tasks()
        .into_iter()
        .filter(|t| t.running && !except.contains(&t.pid))
        .collect();
    held.sort_by_key(|t| (t.cpu, t.pid));
    held.dedup_by_key(|t| t.cpu);
    held
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_real_time_task_is_read_from_its_stat() {
        // A spinning python3 at SCHED_FIFO 39 on CPU 0 (a real line, fields 3 to 52).
        let fifo = "4711 (python3) R 4700 4711 4700 0 -1 4194304 1004 0 0 0 2003 0 0 0 -40 0 1 0 \
            3123 17620992 2301 18446744073709551615 1 1 0 0 0 0 0 16781312 2 0 0 0 17 0 39 1 0 0 \
            0 0 0 0 0 0 0 0 0";
        assert_eq!(
            RealTimeTask::parse(fifo),
            Some(RealTimeTask {
                pid: 4711,
                command: "python3".into(),
                cpu: 0,
                policy: "SCHED_FIFO",
                priority: 39,
                running: true,
            })
        );
        // A name with a parenthesis and spaces, at SCHED_RR, sleeping, on CPU 1.
        let rr = fifo
            .replace("(python3) R", "(a (b) c) S")
            .replace(" 17 0 39 1 ", " 17 1 5 2 ");
        let task = RealTimeTask::parse(&rr).unwrap();
        assert_eq!(
            (
                task.command.as_str(),
                task.cpu,
                task.policy,
                task.priority,
                task.running
            ),
            ("a (b) c", 1, "SCHED_RR", 5, false)
        );
        // SCHED_OTHER is not one; nor a cut line.
        assert_eq!(
            RealTimeTask::parse(&fifo.replace(" 17 0 39 1 ", " 17 0 0 0 ")),
            None
        );
        assert_eq!(RealTimeTask::parse("4711 (x) R 1 2"), None);
    }
}
