//! The worker processes of the transport baselines: `orchestrator bench-worker …`, started
//! by the bench itself. Each echoes what the master sends until told to stop.

use std::os::unix::process::CommandExt;
use std::process::{Child, Command, Stdio};

use cosim::transport::WaitStrategy;

/// How the bench's processes run.
#[derive(Debug, Clone)]
pub struct Setup {
    pub wait: WaitStrategy,
    pub cpus: Vec<usize>,
}

#[derive(Debug, Clone, clap::Args)]
pub struct WorkerArgs {
    /// `floor` (iceoryx2) or `socket` (the Unix socket on file descriptor 3).
    #[arg(long)]
    pub mode: String,
    #[arg(long, default_value = "")]
    pub prefix: String,
    #[arg(long, default_value_t = 0)]
    pub index: usize,
    #[arg(long, default_value = "blocking")]
    pub wait: String,
}

/// The value that tells a worker to stop.
pub const STOP: u64 = u64::MAX;

pub fn run(args: &WorkerArgs) -> i32 {
    cosim::transport::quiet_iceoryx_logging();
    let Some(wait) = WaitStrategy::parse(&args.wait) else {
        return 2;
    };
    let result = match args.mode.as_str() {
        "floor" => super::floor::serve(&args.prefix, args.index, wait),
        "socket" => super::socket::serve(wait),
        other => Err(format!("unknown mode '{other}'")),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("bench worker {}: {e}", args.index);
            1
        }
    }
}

/// Starts a worker: a re-execution of this binary, dying with its parent, pinned as set up.
pub fn spawn(setup: &Setup, args: &[String], socket_fd: Option<i32>) -> std::io::Result<Child> {
    let mut command = Command::new(std::env::current_exe()?);
    command
        .arg0("bench-worker")
        .arg("bench-worker")
        .args(args)
        .args(["--wait", setup.wait.as_str()])
        .stdin(Stdio::null())
        .stdout(Stdio::null());
    let cpus = crate::hosting::processes::cpu_set(&setup.cpus).map_err(std::io::Error::from)?;
    // SAFETY: only async-signal-safe calls between fork and exec.
    unsafe {
        command.pre_exec(move || {
            nix::sys::prctl::set_pdeathsig(nix::sys::signal::Signal::SIGKILL)
                .map_err(std::io::Error::from)?;
            if let Some(set) = &cpus {
                nix::sched::sched_setaffinity(nix::unistd::Pid::from_raw(0), set)
                    .map_err(std::io::Error::from)?;
            }
            // The worker finds its socket as descriptor 3, kept open across exec.
            if let Some(fd) = socket_fd {
                let kept = if fd == 3 {
                    nix::libc::fcntl(3, nix::libc::F_SETFD, 0)
                } else {
                    nix::libc::dup2(fd, 3)
                };
                if kept < 0 {
                    return Err(std::io::Error::last_os_error());
                }
            }
            Ok(())
        });
    }
    command.spawn()
}
