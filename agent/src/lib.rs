//! `orchestrator agent`: runs components of a run for an orchestrator on another
//! machine.
//!
//! It listens only where it is told (one zenoh locator; `tls/` with mutual
//! authentication, or `tcp/` when explicitly insecure) and answers [`net::remote::OPEN_KEY`]
//! and [`net::remote::DESCRIBE_KEY`] (an external program described where it runs).
//! For each run that asks, on a thread of its own (several runs may be served at once):
//! it refuses a kind or a command not on its allowlists ([`allow`]), makes a private work
//! folder (0700), and starts each component as the orchestrator would (`orchestrator
//! component …`, or the external program as `COMMAND --launch FILE`) over a private
//! iceoryx2 root of its own, where the agent is the component's master
//! ([`bridge`]): it ticks its clock, publishes its inputs as they came over zenoh and
//! sends its outputs back. When the run ends, or its orchestrator's presence goes (it was
//! killed, or the link was lost), the agent kills the processes and removes their folder
//! and shared-memory files.

pub mod allow;
mod bridge;
mod describe;
mod run;

use std::path::PathBuf;
use std::time::Duration;

use net::{Link, LinkConfig, LinkTls, NetError};

/// How long the agent waits for a request before it looks whether it should stop.
const POLL: Duration = Duration::from_millis(200);

/// What an agent is told.
#[derive(Debug, Clone)]
pub struct AgentConfig {
    /// The one zenoh locator it listens on.
    pub listen: String,
    /// Mutual TLS (for a `tls/` locator).
    pub tls: Option<LinkTls>,
    /// The kinds it runs.
    pub allow: Vec<String>,
    /// The external programs it runs (and describes), whole command lines.
    pub allow_commands: Vec<allow::AllowedCommand>,
    /// Where each run's private folder is made.
    pub work_dir: PathBuf,
    /// The orchestrator binary its components run as (`orchestrator component`).
    pub executable: PathBuf,
    /// How long a silent orchestrator is kept before it counts as gone.
    pub lease: Duration,
}

/// Why an agent could not serve at all (a run's own failures are that run's).
#[derive(Debug, thiserror::Error)]
pub enum AgentError {
    #[error("{0}")]
    Net(#[from] NetError),
    #[error("work folder {path}: {why}")]
    WorkDir { path: PathBuf, why: String },
}

/// Serves runs until `stop` says so; tells `ready` once it listens.
pub fn serve(
    config: &AgentConfig,
    stop: &(dyn Fn() -> bool + Sync),
    ready: &dyn Fn(),
) -> Result<(), AgentError> {
    make_private_dir(&config.work_dir)?;
    let link = Link::open(&LinkConfig {
        listen: vec![config.listen.clone()],
        connect: Vec::new(),
        connect_timeout: Duration::ZERO,
        tls: config.tls.clone(),
        lease: config.lease,
    })?;
    let requests = link.answer(net::remote::OPEN_KEY)?;
    let describes = link.answer(net::remote::DESCRIBE_KEY)?;
    ready();
    let described = &describes;
    let runs = std::thread::scope(|scope| {
        // Descriptions on a thread of their own: one takes up to describe's timeout.
        scope.spawn(move || describe::serve(config, described, stop, scope));
        serve_runs(config, &link, &requests, stop)
    });
    // The runs end with the session: their orchestrators see this agent leave.
    drop(requests);
    drop(describes);
    let _ = link.close();
    for r in runs {
        let _ = r.join();
    }
    Ok(())
}

/// Serves each run's opening on a thread of its own until `stop` says so; the runs'
/// threads.
fn serve_runs(
    config: &AgentConfig,
    link: &Link,
    requests: &net::Requests,
    stop: &(dyn Fn() -> bool + Sync),
) -> Vec<std::thread::JoinHandle<()>> {
    let mut runs = Vec::new();
    while !stop() {
        let request = match requests.next(POLL) {
            Ok(Some(r)) => r,
            Ok(None) => {
                runs.retain(|r: &std::thread::JoinHandle<()>| !r.is_finished());
                continue;
            }
            Err(e) => {
                eprintln!("agent: {e}");
                break;
            }
        };
        let (link, config) = (link.clone(), config.clone());
        let started = std::thread::Builder::new()
            .name("agent-run".into())
            .spawn(move || run::serve_run(&link, &config, request));
        match started {
            Ok(handle) => runs.push(handle),
            Err(e) => eprintln!("agent: cannot start a thread for a run: {e}"),
        }
    }
    runs
}

/// Makes `dir` (and its parents) and makes sure only this user can enter it.
pub(crate) fn make_private_dir(dir: &std::path::Path) -> Result<(), AgentError> {
    use std::os::unix::fs::{DirBuilderExt, PermissionsExt};
    let fail = |why: String| AgentError::WorkDir {
        path: dir.to_path_buf(),
        why,
    };
    std::fs::DirBuilder::new()
        .recursive(true)
        .mode(0o700)
        .create(dir)
        .map_err(|e| fail(e.to_string()))?;
    let meta = std::fs::symlink_metadata(dir).map_err(|e| fail(e.to_string()))?;
    if !meta.is_dir() {
        return Err(fail("not a folder".into()));
    }
    if meta.permissions().mode() & 0o077 != 0 {
        std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o700))
            .map_err(|e| fail(format!("cannot make it private: {e}")))?;
    }
    Ok(())
}

/// Where runs' folders go by default: the user's runtime folder, else the temporary one.
pub fn default_work_dir() -> PathBuf {
    let base = std::env::var_os("XDG_RUNTIME_DIR")
        .map(PathBuf::from)
        .filter(|p| p.is_dir())
        .unwrap_or_else(std::env::temp_dir);
    base.join(format!("simbench-agent-{}", nix_uid()))
}

fn nix_uid() -> u32 {
    std::fs::metadata("/proc/self")
        .map(|m| std::os::unix::fs::MetadataExt::uid(&m))
        .unwrap_or(0)
}
