//! The command line.
//!
//! Exit codes: 0 the run completed; 1 it failed (a component failed, died or timed out);
//! 2 the config or the command line is wrong (nothing was started); 3 the results could
//! not be written; 128 + n stopped by signal n (130 for Ctrl-C, 143 for SIGTERM).

use std::path::PathBuf;

use clap::{Parser, Subcommand};

use crate::config::{Hosting, Scenario};
use crate::execution::{self, Ending, RunOptions};
use crate::hosting::component_process::{self, ComponentArgs};
use crate::{bench, registry, signals};

pub const EXIT_FAILED: i32 = 1;
pub const EXIT_CONFIG: i32 = 2;
pub const EXIT_IO: i32 = 3;

#[derive(Debug, Parser)]
#[command(
    name = "orchestrator",
    about = "Runs a co-simulation scenario: components as processes over iceoryx2, one lockstep clock",
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    run: RunArgs,
}

#[derive(Debug, Clone, clap::Args)]
struct RunArgs {
    /// Scenario config (TOML), e.g. configs/hw1_step_50kph.toml
    #[arg(required = true)]
    config: Option<PathBuf>,
    /// Host every component inside the orchestrator's process.
    #[arg(long)]
    in_process: bool,
    /// Run folder for the results (default: runs/<scenario>/<date-time>-<pid>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print only the run folder.
    #[arg(long, short)]
    quiet: bool,
    /// How processes wait for each other: blocking (default) or yield (polling).
    #[arg(long, value_name = "STRATEGY")]
    wait: Option<String>,
    /// Pin every process of the run to these CPUs, e.g. --cpus 0 or --cpus 0,1.
    #[arg(long, value_delimiter = ',')]
    cpus: Option<Vec<usize>>,
    /// Pace the steps to the wall clock, FACTOR times real time (default 1).
    #[arg(long, value_name = "FACTOR", num_args = 0..=1, default_missing_value = "1")]
    realtime: Option<f64>,
    /// With --realtime: what a missed deadline does, warn (count it) or abort.
    #[arg(long, value_name = "POLICY")]
    overrun: Option<String>,
    /// Override a config value, in TOML syntax: --set components.plant.v_x_kph=30
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a scenario (the default command).
    Run(RunArgs),
    /// Validate a scenario without running it.
    Check { config: PathBuf },
    /// List the component kinds, or show one kind's model description.
    Describe { kind: Option<String> },
    /// Measure per-step latency: the transport floor, a Unix socket, the bench's lockstep
    /// for 1/2/4 components and in-process hosting side by side; and a scenario both ways.
    Bench(bench::BenchArgs),
    /// Run every variant of the config's [sweep] in parallel, then overlay their figures.
    Sweep(crate::sweep::SweepArgs),
    /// One page per homework (report.md, report.html): figures, key numbers, parameters.
    Report(crate::report::ReportArgs),
    /// Phase-plane analysis over the config's [phase_plane] grid (in-process, all cores).
    PhasePlane {
        /// Configs with a [phase_plane] table; a config with a [sweep] gives one phase
        /// plane per variant (a steering angle, a speed …).
        #[arg(required = true)]
        configs: Vec<PathBuf>,
        /// Folder for the results (default: runs/<scenario>/<date-time>-<pid>/); with
        /// several phase planes, one subfolder each.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Steady-state numbers of a scenario's single-track vehicle (K_us, EG, gains, designs).
    Analyze(crate::analysis::steady_state::AnalyzeArgs),
    /// Figures (PNG, SVG) of finished runs: chosen signals, or a homework's figure set.
    Plot(crate::plots::PlotArgs),
    /// Host one component (started by the orchestrator itself).
    #[command(hide = true)]
    Component(ComponentArgs),
    /// A worker of the bench's transport baselines (started by the bench itself).
    #[command(hide = true)]
    BenchWorker(bench::worker::WorkerArgs),
}

pub fn main() -> i32 {
    let cli = Cli::parse();
    match cli.command {
        Some(Command::Component(args)) => component_process::run(&args),
        Some(Command::BenchWorker(args)) => bench::worker::run(&args),
        Some(Command::Run(args)) => run(&args),
        Some(Command::Check { config }) => check(&config),
        Some(Command::Describe { kind }) => describe(kind.as_deref()),
        Some(Command::Bench(args)) => bench::run(&args),
        Some(Command::Sweep(args)) => crate::sweep::run(&args),
        Some(Command::Report(args)) => crate::report::run(&args),
        Some(Command::PhasePlane { configs, out }) => phase_planes(&configs, out.as_deref()),
        Some(Command::Analyze(args)) => crate::analysis::steady_state::run(&args),
        Some(Command::Plot(args)) => crate::plots::run(&args),
        None => run(&cli.run),
    }
}

/// Loads and validates a scenario, printing every error.
pub fn load(path: &std::path::Path) -> Option<Scenario> {
    report(Scenario::load(path))
}

pub fn load_with(path: &std::path::Path, overrides: &[String]) -> Option<Scenario> {
    report(Scenario::load_with(path, overrides))
}

fn report(loaded: Result<Scenario, crate::config::ConfigErrors>) -> Option<Scenario> {
    match loaded {
        Ok(s) => Some(s),
        Err(errors) => {
            eprintln!("{errors}");
            None
        }
    }
}

fn run(args: &RunArgs) -> i32 {
    let Some(path) = &args.config else {
        eprintln!("error: no scenario config given");
        return EXIT_CONFIG;
    };
    let Some(mut scenario) = load_with(path, &args.overrides) else {
        return EXIT_CONFIG;
    };
    if let Some(text) = &args.wait {
        let Some(wait) = cosim::transport::WaitStrategy::parse(text) else {
            eprintln!("error: --wait {text}: expected 'blocking' or 'yield'");
            return EXIT_CONFIG;
        };
        scenario.run.wait = wait;
    }
    if let Some(cpus) = &args.cpus {
        let allowed = crate::config::usable_cpus();
        if let Some(bad) = cpus.iter().find(|c| !allowed.contains(c)) {
            eprintln!("error: --cpus: CPU {bad} is not one this process may use ({allowed:?})");
            return EXIT_CONFIG;
        }
        scenario.run.cpus = cpus.clone();
    }
    if let Some(factor) = args.realtime {
        if !(factor.is_finite() && factor > 0.0) {
            eprintln!("error: --realtime {factor}: the factor must be > 0");
            return EXIT_CONFIG;
        }
        let overrun = scenario
            .run
            .pacing
            .map_or(crate::config::Overrun::Warn, |p| p.overrun);
        scenario.run.pacing = Some(crate::config::Pacing { factor, overrun });
    }
    if let Some(policy) = &args.overrun {
        let overrun = match policy.as_str() {
            "warn" => crate::config::Overrun::Warn,
            "abort" => crate::config::Overrun::Abort,
            other => {
                eprintln!("error: --overrun {other}: expected 'warn' or 'abort'");
                return EXIT_CONFIG;
            }
        };
        match &mut scenario.run.pacing {
            Some(pacing) => pacing.overrun = overrun,
            None => {
                eprintln!("error: --overrun needs --realtime (or realtime_factor in [run])");
                return EXIT_CONFIG;
            }
        }
    }
    signals::install();
    cosim::transport::quiet_iceoryx_logging();
    let options = RunOptions {
        hosting: if args.in_process {
            Hosting::InProcess
        } else {
            scenario.run.hosting
        },
        out_dir: args.out.clone(),
    };
    let report = match execution::execute(&scenario, &options) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: cannot write the results: {e}");
            return EXIT_IO;
        }
    };
    if !args.quiet {
        print!("{}", report.summary.text());
    }
    if let Some(error) = &report.summary.error {
        eprintln!("error: {error}");
    }
    println!("results: {}", report.run_dir.display());
    match report.ending {
        Ending::Completed => 0,
        Ending::Failed => EXIT_FAILED,
        Ending::Interrupted(signal) => 128 + signal,
    }
}

/// Every phase plane asked for: each config, or each variant of a config's [sweep].
fn phase_planes(paths: &[PathBuf], out: Option<&std::path::Path>) -> i32 {
    let mut planes: Vec<(String, Scenario)> = Vec::new();
    for path in paths {
        let Some(scenario) = load(path) else {
            return EXIT_CONFIG;
        };
        if scenario.phase_plane.is_none() {
            eprintln!("error: {}: no [phase_plane] table", path.display());
            return EXIT_CONFIG;
        }
        if scenario.sweep.is_empty() {
            planes.push((scenario.name.clone(), scenario));
            continue;
        }
        for variant in &scenario.sweep {
            let Some(mut s) = load_with(path, &variant.overrides) else {
                eprintln!("error: in variant '{}'", variant.name);
                return EXIT_CONFIG;
            };
            s.name = format!("{} ({})", scenario.name, variant.name);
            planes.push((format!("{}/{}", scenario.name, variant.name), s));
        }
    }
    let several = planes.len() > 1;
    let base = match out {
        Some(dir) => dir.to_path_buf(),
        None if several => match crate::run_dir::create(None, "phase_planes") {
            Ok(dir) => dir,
            Err(e) => return io_failure(&e),
        },
        None => match crate::run_dir::create(None, &planes[0].1.name) {
            Ok(dir) => dir,
            Err(e) => return io_failure(&e),
        },
    };
    for (name, scenario) in &planes {
        let dir = if several {
            base.join(name)
        } else {
            base.clone()
        };
        let spec = scenario.phase_plane.as_ref().expect("checked above");
        let result = std::fs::create_dir_all(&dir)
            .and_then(|()| crate::analysis::phase_plane::analyse(scenario, spec, &dir));
        match result {
            Ok(report) => print!("{}", report.text()),
            Err(e) => return io_failure(&e),
        }
    }
    println!("results: {}", base.display());
    0
}

fn io_failure(e: &std::io::Error) -> i32 {
    eprintln!("error: cannot write the results: {e}");
    EXIT_IO
}

fn check(path: &std::path::Path) -> i32 {
    let Some(scenario) = load(path) else {
        return EXIT_CONFIG;
    };
    println!(
        "{}: ok ({} components, {} steps of {} s)",
        path.display(),
        scenario.components.len(),
        scenario.run.steps,
        scenario.run.step_size
    );
    0
}

fn describe(kind: Option<&str>) -> i32 {
    let Some(name) = kind else {
        for k in registry::all() {
            let d = (k.describe)();
            println!("{:<20} {:<10} {}", k.name, d.role.as_str(), d.summary);
        }
        return 0;
    };
    let Some(k) = registry::find(name) else {
        eprintln!(
            "error: unknown kind '{name}'; known kinds: {}",
            registry::names().join(", ")
        );
        return EXIT_CONFIG;
    };
    let d = (k.describe)();
    println!(
        "{} ({}, {:?}): {}",
        d.kind,
        d.role.as_str(),
        d.timing,
        d.summary
    );
    for v in &d.variables {
        let takes_value = matches!(
            v.causality,
            cosim::Causality::Parameter | cosim::Causality::Input
        ) || v.start_settable;
        let start = match &v.start {
            _ if !takes_value => "-".to_string(),
            None => "required".to_string(),
            Some(cosim::Value::Real(x)) if x.is_nan() => "optional".to_string(),
            Some(cosim::Value::Real(x)) => format!("{x}"),
            Some(cosim::Value::Text(s)) => format!("\"{s}\""),
            Some(cosim::Value::Integer(i)) => format!("{i}"),
            Some(cosim::Value::Boolean(b)) => format!("{b}"),
            Some(cosim::Value::Table(_)) => "[]".to_string(),
        };
        let alias = v
            .alias
            .map(|(a, f)| format!(" (alias {a}, x{f})"))
            .unwrap_or_default();
        println!(
            "  {:<22} {:<20} {:<8} {:<12} {:<10} {}{alias}",
            v.name,
            v.causality.as_str(),
            v.ty.name(),
            v.unit,
            start,
            v.description
        );
    }
    0
}
