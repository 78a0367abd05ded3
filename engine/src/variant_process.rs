//! A study's variant, run in a process of its own: what `orchestrator variant --config
//! FILE --out DIR [--set KEY=VALUE]… [--in-process]` runs, the binary's hidden entry
//! ([`serve`]), started by a sweep or a test campaign with [`spawn`] or [`run`].
//!
//! Its own process, so that a variant's log is exactly what running it alone gives, and a
//! variant that crashes (or whose in-process component hangs) takes nothing else down. It
//! runs as `orchestrator run CONFIG --out DIR -q` does, and ends with the same exit codes
//! ([`crate::execution::exit`]): it prints the run folder on stdout and what went wrong
//! on stderr. Its parent ending sends it SIGTERM, on which it stops its own components in
//! order.

use std::ffi::OsString;
use std::path::PathBuf;
use std::process::{Child, Command, Output, Stdio};

use crate::execution::{self, exit, RunOptions};
use crate::run_dir::Existing;
use scenario::RunFlags;

/// The hidden subcommand of the binary that calls [`serve`].
pub const SUBCOMMAND: &str = "variant";

/// One variant to run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VariantRequest {
    /// The scenario's config.
    pub config: PathBuf,
    /// The variant's config overrides, in TOML syntax (`components.plant.v_x_kph=30`).
    pub overrides: Vec<String>,
    /// Its run folder (refused if it holds files).
    pub out: PathBuf,
    /// Host its components in its own process.
    pub in_process: bool,
}

/// The options of the subcommand, each with a value.
const CONFIG: &str = "--config";
const OUT: &str = "--out";
const SET: &str = "--set";
/// The option without a value.
const IN_PROCESS: &str = "--in-process";

impl VariantRequest {
    /// The command line after the subcommand.
    fn to_args(&self) -> Vec<OsString> {
        let mut args: Vec<OsString> = vec![
            CONFIG.into(),
            self.config.clone().into(),
            OUT.into(),
            self.out.clone().into(),
        ];
        for o in &self.overrides {
            args.push(SET.into());
            args.push(o.into());
        }
        if self.in_process {
            args.push(IN_PROCESS.into());
        }
        args
    }

    /// Reads what [`VariantRequest::to_args`] writes.
    fn parse(args: &[OsString]) -> Result<VariantRequest, VariantArgsError> {
        let mut config = None;
        let mut out = None;
        let mut request = VariantRequest::default();
        let mut words = args.iter();
        while let Some(word) = words.next() {
            let mut value = || {
                words.next().ok_or_else(|| VariantArgsError::NoValue {
                    option: word.to_string_lossy().into_owned(),
                })
            };
            match word.to_str() {
                Some(CONFIG) => config = Some(PathBuf::from(value()?)),
                Some(OUT) => out = Some(PathBuf::from(value()?)),
                Some(SET) => request.overrides.push(
                    value()?
                        .to_str()
                        .ok_or(VariantArgsError::NotUtf8 { option: SET })?
                        .to_string(),
                ),
                Some(IN_PROCESS) => request.in_process = true,
                _ => {
                    return Err(VariantArgsError::Unknown {
                        argument: word.to_string_lossy().into_owned(),
                    })
                }
            }
        }
        request.config = config.ok_or(VariantArgsError::Missing { option: CONFIG })?;
        request.out = out.ok_or(VariantArgsError::Missing { option: OUT })?;
        Ok(request)
    }
}

/// What is wrong with a variant process's command line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
enum VariantArgsError {
    #[error("{option} needs a value")]
    NoValue { option: String },
    #[error("{option} is not UTF-8")]
    NotUtf8 { option: &'static str },
    #[error("unknown argument '{argument}'")]
    Unknown { argument: String },
    #[error("missing {option}")]
    Missing { option: &'static str },
}

/// Starts the variant's process: this executable's [`SUBCOMMAND`], its stdout and stderr
/// captured, its stdin closed, sent SIGTERM when the thread that starts it ends.
pub fn spawn(request: &VariantRequest) -> std::io::Result<Child> {
    let mut command = Command::new(std::env::current_exe()?);
    command
        .arg(SUBCOMMAND)
        .args(request.to_args())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    // SIGTERM: the variant then stops its own components in order.
    hosting::spawn::die_with_parent(&mut command, nix::sys::signal::Signal::SIGTERM);
    command.spawn()
}

/// Runs the variant to its end: its exit status and what it printed.
pub fn run(request: &VariantRequest) -> std::io::Result<Output> {
    spawn(request)?.wait_with_output()
}

/// Whether a variant that exited so completed (its verdicts may have failed): its
/// results are whole.
pub fn completed(exit_code: Option<i32>) -> bool {
    matches!(exit_code, Some(exit::COMPLETED) | Some(exit::VERDICT))
}

/// The variant's process: runs the request's scenario as `orchestrator run -q` does, as
/// the build `bench` (for the log's metadata). Returns the exit code.
pub fn serve(command_line: &[OsString], bench: execution::BenchIdentity) -> i32 {
    let request = match VariantRequest::parse(command_line) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {SUBCOMMAND}: {e}");
            return exit::CONFIG;
        }
    };
    let flags = RunFlags {
        in_process: request.in_process,
        ..RunFlags::default()
    };
    let scenario = match execution::load_to_run(&request.config, &request.overrides, &flags) {
        Ok(s) => s,
        Err(code) => return code,
    };
    transport::quiet_iceoryx_logging();
    let options = RunOptions {
        out_dir: Some(request.out.clone()),
        existing: Existing::Refuse,
        progress: None,
        bench,
        watcher: None,
        control: None,
    };
    execution::conclude(execution::execute(&scenario, &options), true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_reads_back_from_its_command_line() {
        let request = VariantRequest {
            config: "configs/a b.toml".into(),
            overrides: vec!["components.plant.v_x_kph=-30".into(), "x=\"--out\"".into()],
            out: "/tmp/sweep/v_x=30".into(),
            in_process: true,
        };
        assert_eq!(VariantRequest::parse(&request.to_args()), Ok(request));
        let plain = VariantRequest {
            in_process: false,
            overrides: Vec::new(),
            ..VariantRequest::default()
        };
        assert!(VariantRequest::parse(&plain.to_args()).is_ok());
        assert!(VariantRequest::parse(&["--config".into()]).is_err());
        assert!(VariantRequest::parse(&["--out".into(), "x".into()]).is_err());
    }
}
