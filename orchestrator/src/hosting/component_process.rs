//! The component side of process hosting: what `orchestrator component …` runs in each
//! child process.

use std::path::PathBuf;
use std::time::Duration;

use cosim::transport::{self, ComponentLink, RunPrefix, ServeOptions};

use crate::{params_file, registry};

/// The arguments the orchestrator passes to a component process.
#[derive(Debug, Clone, clap::Args)]
pub struct ComponentArgs {
    /// The run's iceoryx2 prefix.
    #[arg(long)]
    pub prefix: String,
    /// The component's instance name in the scenario.
    #[arg(long)]
    pub instance: String,
    /// Its index in the scenario (its event id towards the master).
    #[arg(long)]
    pub index: usize,
    #[arg(long)]
    pub kind: String,
    /// Its parameters, SI, as written by the orchestrator.
    #[arg(long)]
    pub params: PathBuf,
    /// The orchestrator's pid; when it is gone, so is the component.
    #[arg(long)]
    pub master_pid: u32,
    /// Seconds without a command after which the component gives up [s].
    #[arg(long)]
    pub idle_timeout: f64,
    /// How to wait for commands: blocking or yield.
    #[arg(long, default_value = "blocking")]
    pub wait: String,
}

/// Exit codes of a component process.
pub mod exit {
    pub const TERMINATED: i32 = 0;
    pub const SETUP_FAILED: i32 = 3;
    pub const MASTER_GONE: i32 = 4;
    pub const IDLE_TIMEOUT: i32 = 5;
}

/// Runs one component until the master terminates it. Returns the process exit code.
pub fn run(args: &ComponentArgs) -> i32 {
    let fail = |message: String| {
        eprintln!("{}: {message}", args.instance);
        exit::SETUP_FAILED
    };
    let Some(kind) = registry::find(&args.kind) else {
        return fail(format!("unknown component kind '{}'", args.kind));
    };
    let description = (kind.describe)();
    if let Ok(name) = std::ffi::CString::new(description.role.as_str()) {
        let _ = nix::sys::prctl::set_name(&name);
    }
    transport::quiet_iceoryx_logging();
    let parameters = match params_file::read(&args.params) {
        Ok(p) => p,
        Err(e) => {
            return fail(format!(
                "cannot read parameters {}: {e}",
                args.params.display()
            ))
        }
    };
    let mut component = (kind.instantiate)();
    if let Err(e) = component.set_parameters(&parameters) {
        return fail(format!("refuses its parameters: {e}"));
    }
    let prefix = match RunPrefix::parse(&args.prefix) {
        Ok(p) => p,
        Err(e) => return fail(e.to_string()),
    };
    let Some(strategy) = transport::WaitStrategy::parse(&args.wait) else {
        return fail(format!("unknown wait strategy '{}'", args.wait));
    };
    let link = match ComponentLink::open(&prefix, &args.instance, args.index, strategy) {
        Ok(link) => link,
        Err(e) => return fail(e.to_string()),
    };
    let master_pid = args.master_pid;
    let options = ServeOptions {
        idle_timeout: Duration::from_secs_f64(args.idle_timeout.clamp(0.1, 86_400.0)),
        poll: Duration::from_millis(100),
        master_alive: Box::new(move || nix::unistd::getppid().as_raw() as u32 == master_pid),
    };
    match transport::serve(&link, component.as_mut(), &description, &options) {
        Ok(transport::component_side::ServeEnd::Terminated) => exit::TERMINATED,
        Ok(transport::component_side::ServeEnd::MasterGone) => {
            eprintln!("{}: the orchestrator is gone; exiting", args.instance);
            exit::MASTER_GONE
        }
        Ok(transport::component_side::ServeEnd::IdleTimeout) => {
            eprintln!(
                "{}: no command for {} s; exiting",
                args.instance, args.idle_timeout
            );
            exit::IDLE_TIMEOUT
        }
        Err(e) => fail(e.to_string()),
    }
}
