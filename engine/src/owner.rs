//! The process that writes a results folder, as its reservation records it: the pid, the
//! process's start time and the boot it ran in. A pid alone does not name a process for
//! long — once it exits, the kernel hands the number to the next one — but a pid with its
//! start time (field 22 of `/proc/<pid>/stat`, clock ticks since boot) and the boot id
//! does: `clean` keeps a folder while its owner so named is alive, and only then.

use serde::{Deserialize, Serialize};

/// A process, named so that another one given the same pid later is not taken for it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Owner {
    pub pid: u32,
    /// When the process started: clock ticks since boot (`/proc/<pid>/stat` field 22).
    pub process_start_ticks: u64,
    /// `/proc/sys/kernel/random/boot_id` of the boot it ran in (ticks restart at boot).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub boot_id: Option<String>,
}

/// What `/proc` says of a pid now.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Liveness {
    /// The process that pid and start time name is running.
    Alive,
    /// No such process: the pid is free, reused by a process started at another time,
    /// a zombie (it has exited), or of another boot.
    Dead,
    /// `/proc` cannot be read here: nobody can tell.
    Unknown,
}

impl Owner {
    /// This process, or `None` without a readable `/proc`.
    pub fn this_process() -> Option<Owner> {
        let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
        let (_, start) = parse_stat(&stat)?;
        Some(Owner {
            pid: std::process::id(),
            process_start_ticks: start,
            boot_id: boot_id(),
        })
    }

    /// Whether this owner is still running.
    pub fn liveness(&self) -> Liveness {
        if !std::path::Path::new("/proc/self/stat").exists() {
            return Liveness::Unknown;
        }
        if let (Some(recorded), Some(now)) = (&self.boot_id, boot_id()) {
            if *recorded != now {
                return Liveness::Dead;
            }
        }
        match pid_liveness(self.pid) {
            PidState::Running(start) if start == self.process_start_ticks => Liveness::Alive,
            PidState::Running(_) | PidState::Gone => Liveness::Dead,
            PidState::Unreadable => Liveness::Unknown,
        }
    }
}

/// What `/proc/<pid>` holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PidState {
    /// A live process (not a zombie) with this start time.
    Running(u64),
    /// No process, or a zombie (it has exited; only its parent has not reaped it).
    Gone,
    /// It exists but its stat cannot be read or parsed.
    Unreadable,
}

/// The state of whatever process holds `pid` now.
pub fn pid_liveness(pid: u32) -> PidState {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => match parse_stat(&stat) {
            Some(('Z' | 'X' | 'x', _)) => PidState::Gone,
            Some((_, start)) => PidState::Running(start),
            None => PidState::Unreadable,
        },
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => PidState::Gone,
        // ESRCH: the process exited between the lookup and the read.
        Err(e) if e.raw_os_error() == Some(nix::libc::ESRCH) => PidState::Gone,
        Err(_) => PidState::Unreadable,
    }
}

/// The state letter (field 3) and start time (field 22) of a `/proc/<pid>/stat` line.
/// The command name (field 2) is in parentheses and may hold spaces and parentheses
/// itself, so the fields are counted from the last `)`.
fn parse_stat(stat: &str) -> Option<(char, u64)> {
    let (_, rest) = stat.rsplit_once(')')?;
    let mut fields = rest.split_whitespace();
    let state = fields.next()?.chars().next()?;
    // Field 3 was the state; field 22 is 19 further on.
    let start = fields.nth(18)?.parse().ok()?;
    Some((state, start))
}

fn boot_id() -> Option<String> {
    std::fs::read_to_string("/proc/sys/kernel/random/boot_id")
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stat_lines_are_parsed_past_a_command_name_with_parentheses() {
        let line = "4242 (or ch) (x) S 1 4242 4242 0 -1 4194560 100 0 0 0 1 2 0 0 20 0 1 0 \
                    987654 12345678 300 18446744073709551615 1 1 0 0 0 0 0 0 0 0 0 0 17 1 0 0";
        assert_eq!(parse_stat(line), Some(('S', 987_654)));
        assert_eq!(parse_stat("4242 (short) S 1 2"), None);
        assert_eq!(parse_stat("garbage"), None);
    }

    #[test]
    fn this_process_is_alive_and_a_wrong_start_time_is_not() {
        let me = Owner::this_process().expect("/proc is readable");
        assert_eq!(me.pid, std::process::id());
        assert_eq!(me.liveness(), Liveness::Alive);
        let reused = Owner {
            process_start_ticks: me.process_start_ticks + 1,
            ..me.clone()
        };
        assert_eq!(reused.liveness(), Liveness::Dead);
        let other_boot = Owner {
            boot_id: Some("not-this-boot".into()),
            ..me
        };
        assert_eq!(other_boot.liveness(), Liveness::Dead);
    }

    #[test]
    fn a_free_pid_is_gone() {
        // Above the kernel's largest pid (4194304): never a process.
        assert_eq!(pid_liveness(4_194_305), PidState::Gone);
    }
}
