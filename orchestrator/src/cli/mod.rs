//! The command line: parses the arguments, calls the libraries, prints, and maps every
//! outcome to an exit code. Nothing else lives here.
//!
//! Exit codes: 0 the run completed (and its verdicts passed); 1 it failed (a component
//! failed, died or timed out); 2 the config or the command line is wrong (nothing was
//! started); 3 the results could not be written; 4 the run completed but a verdict failed
//! (or a replay differs); 128 + n stopped by signal n (130 for Ctrl-C, 143 for SIGTERM).

mod agent;
mod bench;
mod clean;
mod common;
mod component_check;
mod fmu;
mod replay;
mod reporting;
mod run;
mod ssp;
mod studies;
mod system;
mod testing;
mod web;

use std::ffi::OsString;
use std::path::Path;

use clap::{CommandFactory, Parser, Subcommand};

use common::EXIT_CONFIG;
use scenario::suggest::edit_distance;

/// `0.1.0 (commit 7dcdde9)`: the commit from orchestrator/build.rs, "unknown" outside git.
const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (commit ",
    env!("BENCH_GIT_COMMIT"),
    ")"
);

/// The version and commit, for the files a run writes (log.mf4's header).
pub fn bench_identity() -> engine::execution::BenchIdentity {
    engine::execution::BenchIdentity {
        version: env!("CARGO_PKG_VERSION").to_string(),
        commit: env!("BENCH_GIT_COMMIT").to_string(),
    }
}

#[derive(Debug, Parser)]
#[command(
    name = "orchestrator",
    version = VERSION,
    about = "Runs a co-simulation scenario: components as processes over iceoryx2, one lockstep clock",
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    run: run::RunArgs,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a scenario (the default command).
    Run(run::RunArgs),
    /// Validate a scenario without running it.
    Check(run::CheckArgs),
    /// List the component kinds, or show one kind's model description (an external
    /// component's with --external -- COMMAND…).
    Describe {
        /// A component kind (see the list without one), or a path to an .fmu.
        #[arg(conflicts_with = "external")]
        kind: Option<String>,
        /// Print the model description as JSON (every field, ranges and choices included).
        #[arg(long)]
        json: bool,
        /// List every unit the bench knows instead: its name, SI unit, factor to SI and
        /// config key suffix (units come from this closed list).
        #[arg(long, conflicts_with_all = ["kind", "external"])]
        units: bool,
        /// Describe the program after `--` (it prints its description for --describe).
        #[arg(long, requires = "program")]
        external: bool,
        /// The external component's program and its arguments.
        #[arg(last = true, value_name = "COMMAND", requires = "external")]
        program: Vec<String>,
    },
    /// Check a component process against the wire protocol (docs/PROTOCOL.md): a program
    /// in any language (-- COMMAND…), a built-in kind, or a config's component.
    CheckComponent(component_check::CheckComponentArgs),
    /// Measure per-step latency: the transport floor, a Unix socket, the bench's lockstep
    /// for 1/2/4 components and in-process hosting side by side; and a scenario both ways.
    Bench(bench::BenchArgs),
    /// Run every variant of the config's [sweep] in parallel, then overlay their figures.
    Sweep(studies::SweepArgs),
    /// Run scenarios as test cases judged by their verdicts (JUnit XML, shards); `test
    /// merge DIR...` joins the shards' results.
    Test(testing::TestCommand),
    /// Re-run one component of a finished run against its recorded inputs and compare
    /// its outputs with the recorded ones.
    Replay(replay::ReplayArgs),
    /// One page per homework (report.md, report.html): figures, key numbers, parameters.
    Report(reporting::ReportArgs),
    /// Phase-plane analysis over the config's [phase_plane] grid (in-process, all cores).
    PhasePlane(studies::PhasePlaneArgs),
    /// Steady-state numbers of a scenario's single-track vehicle (K_us, EG, gains, designs).
    Analyze(studies::AnalyzeArgs),
    /// Figures (PNG, SVG) of finished runs: chosen signals, or a homework's figure set.
    Plot(reporting::PlotArgs),
    /// Package a component kind as an FMI 2.0 / 3.0 Co-Simulation FMU.
    ExportFmu(fmu::ExportArgs),
    /// Package a scenario as an SSP 1.0 system: its components as FMI 2.0 FMUs, its
    /// connections, parameter values (parameters.ssv) and default experiment.
    ExportSsp(ssp::ExportSspArgs),
    /// Remove old results folders in runs/ and its scenario folders (whole, only those
    /// the bench made, never a run still going), keeping the newest N of each scenario;
    /// asks before removing more than a few (--yes).
    Clean(clean::CleanArgs),
    /// Browse finished runs in a web browser: summaries, verdicts, figures, parameters,
    /// signals of several runs overlaid (prints the address to open).
    Serve(web::ServeArgs),
    /// Print a shell completion script: `orchestrator completions bash >
    /// ~/.local/share/bash-completion/completions/orchestrator`.
    Completions {
        /// The shell the script is for.
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
    /// Serve runs of other machines: start the components they place on this host
    /// (`host = "NAME"`), only of the kinds allowed, over zenoh (docs/REMOTE.md).
    Agent(agent::AgentArgs),
    /// Host one component (started by the orchestrator itself).
    #[command(hide = true)]
    Component {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<OsString>,
    },
    /// Run one variant of a sweep or a test campaign (started by the study itself).
    #[command(hide = true)]
    Variant {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<OsString>,
    },
    /// A worker of the bench's transport baselines (started by the bench itself).
    #[command(hide = true)]
    BenchWorker {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<OsString>,
    },
}

pub fn main() -> i32 {
    let args: Vec<OsString> = std::env::args_os().collect();
    if let Some(code) = unknown_subcommand(&args) {
        return code;
    }
    let cli = Cli::parse_from(args);
    let hidden = matches!(
        cli.command,
        Some(Command::Component { .. } | Command::BenchWorker { .. })
    );
    let problems = crate::kinds::register_all();
    let problems = if hidden { Vec::new() } else { problems };
    if !problems.is_empty() {
        for p in &problems {
            eprintln!("error: {p}");
        }
        return EXIT_CONFIG;
    }
    match cli.command {
        Some(Command::Component { args }) => hosting::component_process::main(&args),
        Some(Command::Variant { args }) => engine::variant_process::serve(&args, bench_identity()),
        Some(Command::BenchWorker { args }) => ::bench::worker::main(&args),
        Some(Command::Run(args)) => run::run(&args),
        Some(Command::Check(args)) => run::check(&args),
        Some(Command::Describe {
            kind,
            json,
            units,
            external,
            program,
        }) => {
            if units {
                run::describe_units(json)
            } else if external {
                run::describe_external(&program, json)
            } else {
                run::describe(kind.as_deref(), json)
            }
        }
        Some(Command::CheckComponent(args)) => component_check::check_component(&args),
        Some(Command::Bench(args)) => bench::run(&args),
        Some(Command::Sweep(args)) => studies::sweep(&args),
        Some(Command::Test(args)) => testing::test(&args),
        Some(Command::Replay(args)) => {
            hosting::signals::install();
            replay::replay(&args)
        }
        Some(Command::Report(args)) => reporting::report(&args),
        Some(Command::PhasePlane(args)) => studies::phase_plane(&args),
        Some(Command::Analyze(args)) => studies::analyze(&args),
        Some(Command::Plot(args)) => reporting::plot(&args),
        Some(Command::ExportFmu(args)) => fmu::export(&args),
        Some(Command::ExportSsp(args)) => ssp::export(&args),
        Some(Command::Clean(args)) => clean::clean(&args),
        Some(Command::Serve(args)) => web::serve(&args),
        Some(Command::Agent(args)) => agent::agent(&args),
        Some(Command::Completions { shell }) => {
            // The hidden commands (the orchestrator's own children) are not offered.
            let full = Cli::command();
            let mut shown = clap::Command::new("orchestrator")
                .version(VERSION)
                .args(full.get_arguments().cloned())
                .subcommands(full.get_subcommands().filter(|c| !c.is_hide_set()).cloned());
            clap_complete::generate(shell, &mut shown, "orchestrator", &mut std::io::stdout());
            0
        }
        None => run::run(&cli.run),
    }
}

/// `orchestrator chek x.toml`: `run` is the default command, so a first argument that is
/// no subcommand is taken for a config path, and clap's error would be about the config.
/// A first argument that is no subcommand, no existing file and does not look like a
/// path (no `/`, no `.`) is a mistyped subcommand: this says so, with the nearest
/// subcommand (`did you mean 'check'?`), and returns the exit code.
fn unknown_subcommand(args: &[OsString]) -> Option<i32> {
    let first = args.get(1)?.to_str()?;
    if first.starts_with('-') || first.contains(['/', '.']) || Path::new(first).exists() {
        return None;
    }
    let mut command = Cli::command();
    let names: Vec<String> = command
        .get_subcommands()
        .filter(|c| !c.is_hide_set())
        .flat_map(|c| {
            std::iter::once(c.get_name().to_string())
                .chain(c.get_visible_aliases().map(str::to_string))
        })
        .chain(std::iter::once("help".to_string()))
        .collect();
    if names.iter().any(|n| n == first) || command.get_subcommands().any(|c| c.get_name() == first)
    {
        return None;
    }
    let nearest = names
        .iter()
        .map(|n| (edit_distance(first, n), n))
        .filter(|(d, n)| *d <= (n.len() / 3).max(1) || n.starts_with(first))
        .min();
    let config = Path::new("configs").join(format!("{first}.toml"));
    let tip = match nearest {
        Some((_, name)) => format!("\n\n  tip: did you mean '{name}'?"),
        None if config.is_file() => format!(
            "\n\n  tip: a config is named by its path: orchestrator {}",
            config.display()
        ),
        None => format!(
            "\n\n  tip: the subcommands are {}; a config path runs it (`orchestrator run CONFIG`)",
            names.join(", ")
        ),
    };
    let error = command.error(
        clap::error::ErrorKind::InvalidSubcommand,
        format!("unrecognized subcommand '{first}' (and no file of that name){tip}"),
    );
    let _ = error.print();
    Some(EXIT_CONFIG)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_command_line_is_consistent() {
        Cli::command().debug_assert();
    }

    /// Every argument a user can give (of every visible subcommand, nested ones too) says
    /// what it is for in `--help`.
    #[test]
    fn every_argument_has_help() {
        fn walk(command: &clap::Command, path: &str, missing: &mut Vec<String>) {
            for arg in command.get_arguments() {
                let id = arg.get_id().as_str();
                if arg.is_hide_set() || id == "help" || id == "version" {
                    continue;
                }
                if arg.get_help().is_none() && arg.get_long_help().is_none() {
                    missing.push(format!("{path} {id}"));
                }
            }
            for sub in command.get_subcommands().filter(|c| !c.is_hide_set()) {
                walk(sub, &format!("{path} {}", sub.get_name()), missing);
            }
        }
        let mut missing = Vec::new();
        walk(&Cli::command(), "orchestrator", &mut missing);
        assert!(missing.is_empty(), "arguments without help: {missing:?}");
    }

    #[test]
    fn edit_distances() {
        assert_eq!(edit_distance("chek", "check"), 1);
        assert_eq!(edit_distance("", "run"), 3);
        assert_eq!(edit_distance("sweep", "sweep"), 0);
        assert_eq!(edit_distance("anlyze", "analyze"), 1);
    }
}
