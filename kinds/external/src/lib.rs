//! Components in any language (`kind = "external"`): an executable that speaks the bench's
//! wire protocol (`docs/PROTOCOL.md`) and describes itself.
//!
//! `command = ["python3", "controllers/vsc.py"]` names the program and its arguments (an
//! element with a `/` is a path relative to the config, like any data file). The
//! orchestrator runs `COMMAND --describe` when it loads the scenario ([`describe`]): the
//! program prints its model description as JSON ([`json`]), which is checked like any
//! kind's and becomes the component's. Under process hosting the program is started as
//! `COMMAND --launch FILE`, like a built-in component process; its handshake fingerprint is
//! FNV-1a 64 of the exact bytes it printed for `--describe` ([`fingerprint`]), which any
//! language can compute. An external component cannot run in-process.

pub mod config;
pub mod conformance;
pub mod describe;
pub mod json;
pub mod remote;

use std::ffi::OsString;
use std::sync::Arc;

use cosim::{Component, ComponentError, ModelDescription, Parameters};

use scenario::kinds::{ComponentKind, KindError, KindProvider, ProcessEntry};
use scenario::{Context, Entry, Table};

/// The kind name of every external component.
pub const EXTERNAL_KIND: &str = "external";

/// The option appended to the command to have it print its description.
pub const DESCRIBE_FLAG: &str = "--describe";

/// What `kind = "external"` takes before its program is known: the command. Its variables
/// are then the program's own (`orchestrator describe --external -- COMMAND`).
pub fn kind_description() -> ModelDescription {
    ModelDescription {
        kind: EXTERNAL_KIND.into(),
        role: cosim::Role::Controller,
        timing: cosim::StepTiming::Discrete,
        summary: "a program in any language that speaks docs/PROTOCOL.md; its variables, role and timing are what COMMAND --describe prints".into(),
        variables: vec![cosim::Variable::file(
            "command",
            "the program and its arguments, [\"python3\", \"x.py\"]; an element with a / is relative to the config",
        )],
    }
}

/// A program could not be described: the command as typed, and why.
#[derive(Debug, thiserror::Error)]
#[error("`{command}`: {problem}")]
pub struct ExternalKindError {
    pub command: String,
    pub problem: DescribeProblem,
}

/// Why a program could not be described.
#[derive(Debug, thiserror::Error)]
pub enum DescribeProblem {
    /// `COMMAND --describe` printed no description.
    #[error("{0}")]
    Run(describe::DescribeError),
    /// What it printed is not a valid one.
    #[error("{0}")]
    Description(json::DescriptionError),
    /// Its host's agent did not describe it (boxed: it is the largest, and rare).
    #[error("{0}")]
    Remote(Box<remote::RemoteDescribeError>),
}

/// An external component's program, described.
#[derive(Debug, Clone, PartialEq)]
pub struct ExternalKind {
    /// The program and its arguments, paths resolved.
    pub command: Vec<String>,
    pub description: ModelDescription,
    /// FNV-1a 64 of the bytes `--describe` printed: what its handshake must report.
    pub fingerprint: u64,
}

impl ExternalKind {
    /// Runs `command --describe` and reads what it prints; every error says which command
    /// and what was wrong.
    pub fn describe(command: &[String]) -> Result<ExternalKind, ExternalKindError> {
        let failed = |problem: DescribeProblem| ExternalKindError {
            command: shown_command(command),
            problem,
        };
        let printed = describe::run(command).map_err(|e| failed(DescribeProblem::Run(e)))?;
        ExternalKind::of_printed(command, &printed)
    }

    /// Has host `host`'s agent run `command --describe` for component `component`, and
    /// reads what it printed there as [`ExternalKind::describe`] reads it here.
    pub fn describe_on(
        host: &scenario::HostSpec,
        component: &str,
        command: &[String],
    ) -> Result<ExternalKind, ExternalKindError> {
        let printed =
            remote::describe_on(host, component, command).map_err(|e| ExternalKindError {
                command: shown_command(command),
                problem: DescribeProblem::Remote(Box::new(e)),
            })?;
        ExternalKind::of_printed(command, &printed)
    }

    /// The program `command` that printed `printed` for `--describe`.
    fn of_printed(command: &[String], printed: &[u8]) -> Result<ExternalKind, ExternalKindError> {
        let description = json::parse(printed).map_err(|e| ExternalKindError {
            command: shown_command(command),
            problem: DescribeProblem::Description(e),
        })?;
        Ok(ExternalKind {
            command: command.to_vec(),
            description,
            fingerprint: fingerprint(printed),
        })
    }

    /// `external vsc_sliding_mode`, for messages and the summary.
    pub fn label(&self) -> String {
        format!("{EXTERNAL_KIND} {}", self.description.kind)
    }

    /// The command as a person would type it.
    pub fn shown(&self) -> String {
        shown_command(&self.command)
    }
}

pub use scenario::kinds::shown_command;

/// `kind = "external"`: programs that speak the wire protocol, each described by its own
/// `--describe` when the scenario is read.
pub struct ExternalKinds;

impl KindProvider for ExternalKinds {
    fn names(&self) -> Vec<String> {
        vec![EXTERNAL_KIND.to_string()]
    }

    fn keys(&self) -> &[&'static str] {
        &[config::COMMAND]
    }

    fn read(
        &self,
        _name: &str,
        cx: &mut Context,
        table: &Table,
        entry: &Entry,
        path: &str,
    ) -> Option<Arc<dyn ComponentKind>> {
        config::read(cx, table, entry, path)
    }

    fn descriptions(&self) -> Vec<ModelDescription> {
        vec![kind_description()]
    }

    fn in_component_process(
        &self,
        name: &str,
        _arguments: &[OsString],
        _parameters: &Parameters,
    ) -> Result<Arc<dyn ComponentKind>, KindError> {
        Err(KindError(format!(
            "a component of kind '{name}' runs its own program, not `orchestrator component`"
        )))
    }
}

impl ComponentKind for ExternalKind {
    fn name(&self) -> &str {
        EXTERNAL_KIND
    }

    fn label(&self) -> String {
        ExternalKind::label(self)
    }

    fn description(&self) -> &ModelDescription {
        &self.description
    }

    /// What `--describe` printed, hashed: what its handshake must report.
    fn fingerprint(&self) -> u64 {
        self.fingerprint
    }

    fn runs_in_orchestrator(&self) -> bool {
        false
    }

    fn instantiate(&self, _instance: &str) -> Box<dyn Component> {
        Box::new(NotInProcess::new(self))
    }

    fn process(&self) -> ProcessEntry {
        ProcessEntry::Program {
            command: self.command.clone(),
        }
    }
}

/// The handshake fingerprint of an external component: FNV-1a 64 (offset basis
/// 0xcbf29ce484222325, prime 0x100000001b3) of every byte `--describe` wrote to stdout.
pub fn fingerprint(printed: &[u8]) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for &byte in printed {
        hash ^= u64::from(byte);
        hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
    hash
}

/// Resolves the words of `command = [...]`: an element that contains a `/` and does not
/// start with one is a path relative to `dir` (the config's folder); the others — a
/// program found on `PATH` such as `python3`, an option — are kept as written.
pub fn resolve_command(words: &[String], dir: &std::path::Path) -> Vec<String> {
    words
        .iter()
        .map(|w| {
            if w.contains('/') && !w.starts_with('/') {
                let path = dir.join(w);
                let path = path.canonicalize().unwrap_or(path);
                path.to_string_lossy().into_owned()
            } else {
                w.clone()
            }
        })
        .collect()
}

/// What stands in for an external component where it cannot run: in the orchestrator's
/// own process (`--in-process`, studies that call components directly). Every call fails,
/// saying so.
pub struct NotInProcess {
    label: String,
}

impl NotInProcess {
    pub fn new(kind: &ExternalKind) -> Self {
        NotInProcess {
            label: kind.label(),
        }
    }

    fn refuse(&self) -> ComponentError {
        ComponentError::new(format!(
            "{} is a program of its own: it runs only under process hosting (not --in-process)",
            self.label
        ))
    }
}

impl Component for NotInProcess {
    fn set_parameters(&mut self, _parameters: &Parameters) -> Result<(), ComponentError> {
        Err(self.refuse())
    }

    fn do_step(
        &mut self,
        _t: f64,
        _h: f64,
        _inputs: &[f64],
        _outputs: &mut [f64],
    ) -> Result<cosim::Stepped, ComponentError> {
        Err(self.refuse())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fingerprint_is_fnv1a_64() {
        // The published test vectors of FNV-1a 64.
        assert_eq!(fingerprint(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fingerprint(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fingerprint(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn paths_resolve_against_the_config_and_words_stay() {
        let words: Vec<String> = ["python3", "ctl/x.py", "--gain", "/abs/y", "a=b"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let resolved = resolve_command(&words, std::path::Path::new("/nonexistent/cfg"));
        assert_eq!(
            resolved,
            [
                "python3",
                "/nonexistent/cfg/ctl/x.py",
                "--gain",
                "/abs/y",
                "a=b"
            ]
        );
        assert_eq!(
            shown_command(&["python3".into(), "a b.py".into()]),
            "python3 'a b.py'"
        );
    }
}
