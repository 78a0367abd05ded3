//! `bench`: latency measured, never asserted.

use std::path::PathBuf;

use ::bench::{BenchError, BenchOptions};

use super::common::{EXIT_CONFIG, EXIT_FAILED};

#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// A scenario to measure as well, e.g. configs/hw4_s1.toml.
    config: Option<PathBuf>,
    /// Rounds of each variant, alternating.
    #[arg(long, default_value_t = 3)]
    rounds: usize,
    /// Steps per round of the floor and of the synthetic scenarios.
    #[arg(long, default_value_t = 5000)]
    steps: u64,
    /// Component counts of the synthetic scenarios (0 for none).
    #[arg(long, value_delimiter = ',', default_value = "1,2,4")]
    components: Vec<usize>,
    /// Only the defaults and in-process, not every way of waiting.
    #[arg(long)]
    quick: bool,
    /// Real-time pacing instead: the wake-up latency of each way of waiting for a
    /// deadline, then a soak of the scenario (default configs/hw4_s1.toml) paced at real
    /// time, once per --priority.
    #[arg(long)]
    realtime: bool,
    /// The fixed cost of a run instead: the scenario (default configs/hw4_s1.toml) run
    /// from process start to exit, minus its stepping, as processes and in-process,
    /// beside the bare start of the binary; --runs of each.
    #[arg(long, conflicts_with = "realtime")]
    fixed_cost: bool,
    /// What a live view (`run --serve`) costs the run instead: the scenario (default
    /// configs/hw4_s1.toml) unpaced for --steps steps, without and with a live view and
    /// a page reading 20 signals, --rounds of each.
    #[arg(long, conflicts_with_all = ["realtime", "fixed_cost"])]
    serve_cost: bool,
    /// With --fixed-cost: runs of each variant.
    #[arg(long, default_value_t = 100, requires = "fixed_cost")]
    runs: usize,
    /// With --realtime: wall-clock length of each soak run [s] (e.g. 600).
    #[arg(long, default_value_t = 10.0, requires = "realtime")]
    duration: f64,
    /// With --realtime: wake-ups measured per way of waiting (0: none).
    #[arg(long, default_value_t = 1000, requires = "realtime")]
    wake_samples: u64,
    /// With --realtime: realtime_priority of each soak run, in order (off, auto, 2..98).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "off,auto",
        requires = "realtime"
    )]
    priority: Vec<String>,
    /// With --realtime: folder of the soak runs (default runs/bench-realtime/<date-time>-<pid>/).
    #[arg(long, requires = "realtime")]
    out: Option<PathBuf>,
    /// With --realtime: a config value for the soak runs, in TOML syntax, as `run` takes
    /// it: --set 'run.cpus="any"'.
    #[arg(long = "set", value_name = "KEY=VALUE", requires = "realtime")]
    overrides: Vec<String>,
}

/// The scenario a soak runs when none is given.
const DEFAULT_SOAK_CONFIG: &str = "configs/hw4_s1.toml";

fn run_realtime(args: &BenchArgs) -> i32 {
    if !(args.duration > 0.0 && args.duration <= ::bench::realtime::MAX_DURATION_S) {
        eprintln!(
            "error: --duration {}: expected seconds, more than 0 and at most {}",
            args.duration,
            ::bench::realtime::MAX_DURATION_S
        );
        return EXIT_CONFIG;
    }
    let config = args
        .config
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_SOAK_CONFIG));
    let out = match super::common::results_folder(args.out.as_deref(), "bench-realtime", false) {
        Ok(dir) => dir,
        Err(code) => return code,
    };
    if let Err(code) = super::common::mark_study(&out, "bench-realtime", "bench-realtime") {
        return code;
    }
    let options = ::bench::realtime::RealtimeOptions {
        config,
        duration_s: args.duration,
        wake_samples: args.wake_samples,
        priorities: args.priority.clone(),
        overrides: args.overrides.clone(),
        out,
    };
    hosting::signals::install();
    report(::bench::realtime::run(&options))
}

fn report(result: Result<(), BenchError>) -> i32 {
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            match e {
                BenchError::Config(_) => EXIT_CONFIG,
                BenchError::Variant { .. } => EXIT_FAILED,
                BenchError::Io(_) => super::common::EXIT_IO,
            }
        }
    }
}

pub fn run(args: &BenchArgs) -> i32 {
    if args.realtime {
        return run_realtime(args);
    }
    if args.serve_cost {
        let config = args
            .config
            .clone()
            .unwrap_or_else(|| PathBuf::from(DEFAULT_SOAK_CONFIG));
        return report(::bench::serve::run(&config, args.steps, args.rounds));
    }
    if args.fixed_cost {
        let options = ::bench::fixed_cost::FixedCostOptions {
            config: args
                .config
                .clone()
                .unwrap_or_else(|| PathBuf::from(DEFAULT_SOAK_CONFIG)),
            runs: args.runs,
        };
        return report(::bench::fixed_cost::run(&options));
    }
    let options = BenchOptions {
        config: args.config.clone(),
        rounds: args.rounds,
        steps: args.steps,
        components: args.components.iter().copied().filter(|&n| n > 0).collect(),
        quick: args.quick,
    };
    report(::bench::run(&options))
}
