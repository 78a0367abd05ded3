//! `COMMAND --describe`, bounded: the program gets [`DESCRIBE_TIMEOUT`] to print at most
//! [`MAX_DESCRIBE_BYTES`] and exit 0. It runs in a process group of its own, dies with
//! the orchestrator, and the group is killed when it is done, so nothing it started stays.

use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use nix::sys::signal::{killpg, Signal};
use nix::sys::wait::{waitid, Id, WaitPidFlag, WaitStatus};
use nix::unistd::Pid;

use hosting::spawn;

/// Longest a program may take to describe itself.
pub const DESCRIBE_TIMEOUT: Duration = Duration::from_secs(10);
/// Most bytes a description may have.
pub const MAX_DESCRIBE_BYTES: usize = 1 << 20;
/// How much of its stderr an error quotes.
const STDERR_QUOTED: usize = 2000;

/// What the program wrote to stdout, if it exited 0 in time with a description of
/// acceptable size; otherwise why not.
pub fn run(command: &[String]) -> Result<Vec<u8>, DescribeError> {
    run_within(command, DESCRIBE_TIMEOUT, None)
}

/// As [`run`], in the folder `dir` (an agent's private folder for it).
pub fn run_in(command: &[String], dir: &std::path::Path) -> Result<Vec<u8>, DescribeError> {
    run_within(command, DESCRIBE_TIMEOUT, Some(dir))
}

/// Why `COMMAND --describe` gave no description. `stderr` is what the error quotes of
/// the program's stderr: `; its stderr ends: …`, or empty.
#[derive(Debug, thiserror::Error)]
pub enum DescribeError {
    #[error("the command is empty")]
    EmptyCommand,
    #[error("cannot start {program}: {source}")]
    Start {
        program: String,
        source: std::io::Error,
    },
    #[error("cannot wait for it: {0}")]
    Wait(std::io::Error),
    #[error("{} did not finish within {} s (killed){stderr}", super::DESCRIBE_FLAG, timeout.as_secs_f64())]
    TimedOut { timeout: Duration, stderr: String },
    #[error(
        "{} printed more than {MAX_DESCRIBE_BYTES} bytes",
        super::DESCRIBE_FLAG
    )]
    TooLong,
    #[error("{} failed: {exit}{stderr}", super::DESCRIBE_FLAG)]
    Failed { exit: String, stderr: String },
    #[error("{} printed nothing on stdout{stderr}", super::DESCRIBE_FLAG)]
    NothingPrinted { stderr: String },
}

fn run_within(
    command: &[String],
    timeout: Duration,
    dir: Option<&std::path::Path>,
) -> Result<Vec<u8>, DescribeError> {
    let Some((program, arguments)) = command.split_first() else {
        return Err(DescribeError::EmptyCommand);
    };
    let mut child = {
        let mut c = Command::new(program);
        c.args(arguments)
            .arg(super::DESCRIBE_FLAG)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        if let Some(dir) = dir {
            c.current_dir(dir);
        }
        spawn::own_group_dying_with_parent(&mut c);
        c.spawn().map_err(|source| DescribeError::Start {
            program: program.clone(),
            source,
        })?
    };
    let pid = child.id();
    let reader = |stream: Option<Box<dyn Read + Send>>, limit: usize| {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            if let Some(stream) = stream {
                // One byte more than allowed tells "too long" from "just fits".
                let _ = stream.take(limit as u64 + 1).read_to_end(&mut bytes);
            }
            bytes
        })
    };
    let stdout = reader(
        child
            .stdout
            .take()
            .map(|s| Box::new(s) as Box<dyn Read + Send>),
        MAX_DESCRIBE_BYTES,
    );
    let stderr = reader(
        child
            .stderr
            .take()
            .map(|s| Box::new(s) as Box<dyn Read + Send>),
        64 * 1024,
    );
    let started = Instant::now();
    let mut timed_out = false;
    // Wait for the exit without reaping, so that the group id cannot be reused before the
    // group is killed.
    loop {
        if has_exited(pid) {
            break;
        }
        if started.elapsed() >= timeout {
            timed_out = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let _ = killpg(Pid::from_raw(pid as i32), Signal::SIGKILL);
    let status = child.wait().map_err(DescribeError::Wait)?;
    let printed = stdout.join().unwrap_or_default();
    let errors = stderr.join().unwrap_or_default();
    let quoted = || {
        let text = String::from_utf8_lossy(&errors);
        let text = text.trim();
        if text.is_empty() {
            String::new()
        } else {
            let start = text
                .char_indices()
                .rev()
                .nth(STDERR_QUOTED)
                .map_or(0, |(i, _)| i);
            format!("; its stderr ends: {}", &text[start..])
        }
    };
    if timed_out {
        return Err(DescribeError::TimedOut {
            timeout,
            stderr: quoted(),
        });
    }
    // Before the exit status: a program cut off after the limit dies of SIGPIPE.
    if printed.len() > MAX_DESCRIBE_BYTES {
        return Err(DescribeError::TooLong);
    }
    if !status.success() {
        return Err(DescribeError::Failed {
            exit: hosting::processes::describe_exit(status),
            stderr: quoted(),
        });
    }
    if printed.iter().all(u8::is_ascii_whitespace) {
        return Err(DescribeError::NothingPrinted { stderr: quoted() });
    }
    Ok(printed)
}

fn has_exited(pid: u32) -> bool {
    let flags = WaitPidFlag::WEXITED | WaitPidFlag::WNOHANG | WaitPidFlag::WNOWAIT;
    !matches!(
        waitid(Id::Pid(Pid::from_raw(pid as i32)), flags),
        Ok(WaitStatus::StillAlive)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sh(script: &str) -> Vec<String> {
        // `sh -c SCRIPT --describe`: the flag becomes $0.
        vec!["sh".into(), "-c".into(), script.into()]
    }

    #[test]
    fn what_it_prints_is_returned() {
        assert_eq!(run(&sh("printf '{}'")).unwrap(), b"{}");
    }

    #[test]
    fn failures_are_named() {
        let e = run(&sh("echo broken >&2; exit 7")).unwrap_err().to_string();
        assert!(
            e.contains("exited with code 7") && e.contains("broken"),
            "{e}"
        );
        let e = run(&["/nonexistent/program".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("cannot start"), "{e}");
        let e = run(&sh("true")).unwrap_err().to_string();
        assert!(e.contains("printed nothing"), "{e}");
        let e = run(&sh("head -c 2000000 /dev/zero | tr '\\0' x"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("more than"), "{e}");
    }

    #[test]
    fn a_program_that_hangs_is_killed_with_what_it_started() {
        let started = Instant::now();
        // A child that keeps stdout open: the group kill ends it too.
        let e = run_within(
            &sh("sleep 600 & sleep 600"),
            Duration::from_millis(300),
            None,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("did not finish within 0.3 s"), "{e}");
        assert!(started.elapsed() < Duration::from_secs(5));
    }
}
