//! Component kinds as plug-ins. A [`KindProvider`] answers to kind names (`fmu`, every
//! built-in model's name, …): it turns a component's config table into a
//! [`ComponentKind`] — the component's model description and what sets it up — and, in a
//! component process, makes the same kind again from what its process was told. The
//! binary registers the providers once ([`register`]); nothing outside a kind's own
//! module names it.

pub mod builtin;

use std::ffi::OsString;
use std::path::Path;
use std::sync::{Arc, RwLock};
use std::time::Duration;

use cosim::{Component, ModelDescription, Parameters};

use crate::context::Context;
use crate::document::{Entry, Table};

/// What knows one or more kinds of component.
pub trait KindProvider: Send + Sync {
    /// The kind names it answers to, as configs write them.
    fn names(&self) -> Vec<String>;

    /// The keys of a component's table that are the kind's own (the file of an FMU, the
    /// command of a program), besides `kind` and the model's variables.
    fn keys(&self) -> &[&'static str] {
        &[]
    }

    /// Reads the component at `path` (its table `table`, written at `entry`) as a kind
    /// named `name`: what it is, or `None` after telling `cx` what was wrong.
    fn read(
        &self,
        name: &str,
        cx: &mut Context,
        table: &Table,
        entry: &Entry,
        path: &str,
    ) -> Option<Arc<dyn ComponentKind>>;

    /// What `orchestrator describe` lists for each kind it answers to.
    fn descriptions(&self) -> Vec<ModelDescription>;

    /// `orchestrator describe TARGET` for something that is no kind name but that this
    /// provider can describe (a path to an FMU): `None` when it is not its business.
    fn describe(&self, _target: &str) -> Option<Result<Arc<dyn ComponentKind>, KindError>> {
        None
    }

    /// The kind `name` again, in the component process the orchestrator started for it
    /// with [`ComponentKind::process`]'s arguments, given its parameters.
    fn in_component_process(
        &self,
        name: &str,
        arguments: &[OsString],
        parameters: &Parameters,
    ) -> Result<Arc<dyn ComponentKind>, KindError>;

    /// Before a run that starts processes: removes what runs of orchestrators that are
    /// gone left behind for this kind (an FMU's unpack folder); `is_alive` tells whether
    /// a pid still runs.
    fn sweep_dead_runs(&self, _is_alive: &dyn Fn(u32) -> bool) {}
}

/// One component's kind, as a scenario resolved it.
pub trait ComponentKind: Send + Sync + std::fmt::Debug {
    /// The kind's name as a config writes it (`linear_bicycle`, `fmu`).
    fn name(&self) -> &str;

    /// The kind as messages name it (`linear_bicycle`, `FMU BouncingBall`).
    fn label(&self) -> String;

    fn description(&self) -> &ModelDescription;

    /// The fingerprint its component process reports in its handshake.
    fn fingerprint(&self) -> u64 {
        self.description().fingerprint()
    }

    /// Its variables that are not the bench's, with why (an FMU's strings).
    fn unsupported(&self) -> &[(String, String)] {
        &[]
    }

    /// How long loading it took beyond reading its config (an FMU's unpacking).
    fn unpack_time(&self) -> Duration {
        Duration::ZERO
    }

    /// Whether the config check may set it up in the orchestrator, to have it check its
    /// parameters and compute its calculated ones (not foreign code, nor a program).
    fn checked_in_orchestrator(&self) -> bool {
        false
    }

    /// Whether it can run inside the orchestrator ([`Self::instantiate`] gives a working
    /// instance), not only in a process of its own (an external program cannot).
    fn runs_in_orchestrator(&self) -> bool {
        true
    }

    /// A new, unconfigured instance in this process.
    fn instantiate(&self, instance: &str) -> Box<dyn Component>;

    /// How its component process is started.
    fn process(&self) -> ProcessEntry;

    /// How its process is started on another host when it needs a file of this machine
    /// there (an FMU's archive): the run sends the file to the agent, which starts
    /// `orchestrator component` with these arguments, its copy's path in place of one.
    /// `None`: [`Self::process`] serves there as here.
    fn on_another_host(&self) -> Option<SentFileEntry> {
        None
    }

    /// The kind itself, for a command that needs what only its crate knows (the export
    /// of an FMU component copies its file); `None` for kinds no command looks into.
    fn as_any(&self) -> Option<&dyn std::any::Any> {
        None
    }
}

/// How a component process is started.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ProcessEntry {
    /// The orchestrator's own binary, `orchestrator component --kind NAME ARGUMENTS…`:
    /// the kind's provider makes it again there ([`KindProvider::in_component_process`]).
    Own { arguments: Vec<OsString> },
    /// A program of its own (`COMMAND --launch FILE`), on iceoryx2's standard service
    /// (datagram events: the bindings for other languages speak only those).
    Program { command: Vec<String> },
}

/// A component process on another host that needs a file of this machine (see
/// [`ComponentKind::on_another_host`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SentFileEntry {
    /// The file here: its bytes are sent, its name kept.
    pub file: std::path::PathBuf,
    /// Its arguments after `orchestrator component --kind NAME`.
    pub arguments: Vec<OsString>,
    /// Which of them the agent replaces by the path of its copy of `file`.
    pub file_argument: usize,
}

impl ProcessEntry {
    /// The program for messages: the command as a person would type it, or `executable`.
    pub fn shown(&self, executable: &Path) -> String {
        match self {
            ProcessEntry::Own { .. } => executable.display().to_string(),
            ProcessEntry::Program { command } => shown_command(command),
        }
    }
}

/// A kind that cannot be made.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KindError(pub String);

impl std::fmt::Display for KindError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for KindError {}

/// The command line, words joined by spaces, each quoted when it needs to be.
pub fn shown_command(command: &[String]) -> String {
    command
        .iter()
        .map(|w| {
            if !w.is_empty()
                && w.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@".contains(c))
            {
                w.clone()
            } else {
                format!("'{}'", w.replace('\'', "'\\''"))
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

static PROVIDERS: RwLock<Vec<Arc<dyn KindProvider>>> = RwLock::new(Vec::new());

/// Makes the kinds of `provider` known (once per process, before any scenario is read; a
/// later provider's name does not replace an earlier one's).
pub fn register(provider: Arc<dyn KindProvider>) {
    PROVIDERS
        .write()
        .unwrap_or_else(|e| e.into_inner())
        .push(provider);
}

/// Every provider registered, in order.
pub fn providers() -> Vec<Arc<dyn KindProvider>> {
    PROVIDERS.read().unwrap_or_else(|e| e.into_inner()).clone()
}

/// The provider of kind `name`.
pub fn find(name: &str) -> Option<Arc<dyn KindProvider>> {
    providers()
        .into_iter()
        .find(|p| p.names().iter().any(|n| n == name))
}

/// Every kind name known, in the order registered.
pub fn names() -> Vec<String> {
    providers().iter().flat_map(|p| p.names()).collect()
}

/// The description of kind `name` for `describe`, if it has one without a config.
pub fn description(name: &str) -> Option<ModelDescription> {
    find(name)?
        .descriptions()
        .into_iter()
        .find(|d| d.kind == name)
}
