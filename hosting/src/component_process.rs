//! The component side of process hosting: what `orchestrator component --instance NAME
//! --kind KIND --launch FILE` runs in each child process.

use std::ffi::OsString;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use transport::{Launch, ServeOptions};

use scenario::kinds;
use scenario::params_file;

/// Exit codes of a component process.
pub mod exit {
    pub const TERMINATED: i32 = 0;
    pub const SETUP_FAILED: i32 = 3;
    pub const MASTER_GONE: i32 = 4;
    pub const IDLE_TIMEOUT: i32 = 5;
}

/// The command line after `orchestrator component`.
#[derive(Debug, Clone, PartialEq)]
struct ComponentArgs {
    /// The component's instance name (also in the launch file; here for `ps`).
    instance: String,
    kind: String,
    launch: PathBuf,
    /// Everything else: the kind's own (see [`kinds::ProcessEntry::Own`]).
    kind_arguments: Vec<OsString>,
}

/// What is wrong with the command line of `orchestrator component`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
enum ArgsError {
    #[error("missing {key}")]
    Missing { key: &'static str },
    #[error("{key} is not UTF-8")]
    NotUtf8 { key: &'static str },
}

/// The options of `orchestrator component` itself, each with a value.
const OWN_OPTIONS: [&str; 3] = ["--instance", "--kind", "--launch"];

impl ComponentArgs {
    fn parse(args: &[OsString]) -> Result<Self, ArgsError> {
        let value = |key: &'static str| -> Result<&OsString, ArgsError> {
            args.iter()
                .position(|a| a == key)
                .and_then(|i| args.get(i + 1))
                .ok_or(ArgsError::Missing { key })
        };
        let text = |key: &'static str| -> Result<String, ArgsError> {
            value(key)?
                .to_str()
                .map(str::to_string)
                .ok_or(ArgsError::NotUtf8 { key })
        };
        let mut kind_arguments = Vec::new();
        let mut words = args.iter();
        while let Some(word) = words.next() {
            if OWN_OPTIONS.iter().any(|o| word == o) {
                words.next();
            } else {
                kind_arguments.push(word.clone());
            }
        }
        Ok(ComponentArgs {
            instance: text("--instance")?,
            kind: text("--kind")?,
            launch: PathBuf::from(value("--launch")?),
            kind_arguments,
        })
    }
}

/// Runs one component until the master terminates it, from the command line after
/// `orchestrator component`. Returns the process exit code.
pub fn main(command_line: &[OsString]) -> i32 {
    let args = match ComponentArgs::parse(command_line) {
        Ok(args) => args,
        Err(e) => {
            eprintln!("component: {e}");
            return exit::SETUP_FAILED;
        }
    };
    let fail = |message: String| {
        eprintln!("{}: {message}", args.instance);
        exit::SETUP_FAILED
    };
    let Some(provider) = kinds::find(&args.kind) else {
        return fail(format!("unknown component kind '{}'", args.kind));
    };
    transport::quiet_iceoryx_logging();
    let launch = match Launch::read(&args.launch) {
        Ok(l) => l,
        Err(e) => return fail(e.to_string()),
    };
    let parameters = match params_file::read(&launch.parameters) {
        Ok(p) => p,
        Err(e) => {
            return fail(format!(
                "cannot read parameters {}: {e}",
                launch.parameters.display()
            ))
        }
    };
    // Some kinds are made from their parameters (a replay's outputs are the config's).
    let kind = match provider.in_component_process(&args.kind, &args.kind_arguments, &parameters) {
        Ok(kind) => kind,
        Err(e) => return fail(e.to_string()),
    };
    let description = kind.description().clone();
    if let Ok(name) = std::ffi::CString::new(description.role.as_str()) {
        let _ = nix::sys::prctl::set_name(&name);
    }
    let mut component = kind.instantiate(&args.instance);
    if let Err(e) = component.set_parameters(&parameters) {
        return fail(format!("refuses its parameters: {e}"));
    }
    let last_tick = Arc::new(AtomicU64::new(0));
    watch_master(
        &args.instance,
        launch.master_pid,
        Duration::from_secs_f64(launch.idle_timeout.clamp(0.1, 86_400.0)),
        last_tick.clone(),
    );
    if std::env::var_os(crate::realtime::MEMLOCK_ENV).is_some() {
        // A paced run's component: no page fault in a step (the orchestrator reports
        // what its own process was not granted; the same holds here).
        let (_, refused) = crate::realtime::lock_memory(&crate::realtime::Facts::of_this_process());
        if let Some(why) = refused {
            eprintln!("{}: {why}", args.instance);
        }
    }
    let started = Instant::now();
    let options = ServeOptions {
        on_tick: Box::new(move || {
            last_tick.store(started.elapsed().as_millis() as u64, Ordering::Relaxed);
        }),
    };
    // Overrides reach a component process through the run's live file, if it has one.
    let feed = crate::overrides::LiveFeed::open(&args.launch, launch.index);
    let mut overridable =
        crate::overrides::Overridable::new(component.as_mut(), feed, &description, &parameters);
    match transport::serve(&launch, &mut overridable, kind.fingerprint(), &options) {
        Ok(transport::ServeEnd::Terminated) => exit::TERMINATED,
        Err(e) => fail(e.to_string()),
    }
}

/// A thread that ends the process when its master is gone (the kernel's death signal
/// covers a master that dies; this covers one that is stopped or hung) or silent for
/// longer than the idle timeout.
fn watch_master(instance: &str, master_pid: u32, idle: Duration, last_tick: Arc<AtomicU64>) {
    let instance = instance.to_string();
    let name = instance.clone();
    let started = Instant::now();
    let spawned = std::thread::Builder::new()
        .name("master-watch".into())
        .spawn(move || loop {
            std::thread::sleep(Duration::from_millis(100));
            if nix::unistd::getppid().as_raw() as u32 != master_pid {
                eprintln!("{instance}: the orchestrator is gone; exiting");
                std::process::exit(exit::MASTER_GONE);
            }
            let now = started.elapsed().as_millis() as u64;
            let silent =
                Duration::from_millis(now.saturating_sub(last_tick.load(Ordering::Relaxed)));
            if silent > idle {
                eprintln!(
                    "{instance}: no tick from the orchestrator for {} s; exiting",
                    silent.as_secs_f64()
                );
                std::process::exit(exit::IDLE_TIMEOUT);
            }
        });
    if let Err(e) = spawned {
        eprintln!("{name}: cannot watch the orchestrator: {e}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_command_line_is_read() {
        let args: Vec<OsString> = [
            "--instance",
            "plant",
            "--kind",
            "linear_bicycle",
            "--launch",
            "/tmp/x y/plant.launch.toml",
        ]
        .iter()
        .map(OsString::from)
        .collect();
        let parsed = ComponentArgs::parse(&args).unwrap();
        assert_eq!(parsed.kind, "linear_bicycle");
        assert!(parsed.kind_arguments.is_empty());
        assert_eq!(parsed.launch, PathBuf::from("/tmp/x y/plant.launch.toml"));
        assert!(ComponentArgs::parse(&args[..4]).is_err());
    }
}
