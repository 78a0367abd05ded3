//! `orchestrator bench`: the per-step cost of process hosting next to in-process hosting,
//! measured in the same run, alternating, so that the machine's noise hits both alike.

use std::path::PathBuf;

use cosim::transport::{self, RunPrefix};

use crate::config::Scenario;
use crate::hosting::in_process::InProcess;
use crate::hosting::processes::{Launch, Processes};
use crate::hosting::Backend;
use crate::master::{self, StepObserver};
use crate::observers::latency::Percentiles;

#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// Scenario config to measure (its log is not written).
    pub config: PathBuf,
    /// Rounds of each hosting, alternating.
    #[arg(long, default_value_t = 3)]
    pub rounds: usize,
}

struct Discard;

impl StepObserver for Discard {
    fn observe(&mut self, _: u64, _: f64, _: &[Vec<f64>]) {}
}

pub fn run(args: &BenchArgs) -> i32 {
    let Some(scenario) = crate::cli::load(&args.config) else {
        return crate::cli::EXIT_CONFIG;
    };
    transport::quiet_iceoryx_logging();
    let scratch = std::env::temp_dir().join(format!("simbench-bench-{}", std::process::id()));
    let executable = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => {
            eprintln!("error: {e}");
            return crate::cli::EXIT_IO;
        }
    };
    let mut local = Vec::new();
    let mut remote = Vec::new();
    for round in 0..args.rounds.max(1) {
        match measure_in_process(&scenario) {
            Ok(samples) => local.extend(samples),
            Err(e) => return fail(&e),
        }
        let prefix = RunPrefix::new(std::process::id(), round as u64 + 1);
        let launch = Launch {
            run_dir: &scratch,
            prefix: &prefix,
            executable: &executable,
        };
        let measured = measure_processes(&scenario, &launch);
        transport::remove_run_files(&prefix);
        match measured {
            Ok(samples) => remote.extend(samples),
            Err(e) => return fail(&e),
        }
    }
    let _ = std::fs::remove_dir_all(&scratch);
    let (a, b) = (Percentiles::of(&local), Percentiles::of(&remote));
    println!(
        "bench {} ({} components, {} steps x {} rounds)",
        scenario.name,
        scenario.components.len(),
        scenario.run.steps,
        args.rounds
    );
    println!(
        "{:<12} {:>10} {:>10} {:>10} {:>10}",
        "hosting", "p50 [us]", "p99 [us]", "max [us]", "mean [us]"
    );
    for (name, p) in [("in-process", &a), ("processes", &b)] {
        println!(
            "{name:<12} {:>10.2} {:>10.2} {:>10.1} {:>10.2}",
            p.p50_us, p.p99_us, p.max_us, p.mean_us
        );
    }
    println!(
        "overhead per step of process hosting: p50 {:.2} us, p99 {:.2} us ({:.0}x / {:.0}x in-process)",
        b.p50_us - a.p50_us,
        b.p99_us - a.p99_us,
        b.p50_us / a.p50_us.max(1e-3),
        b.p99_us / a.p99_us.max(1e-3)
    );
    0
}

fn fail(message: &str) -> i32 {
    eprintln!("error: {message}");
    crate::cli::EXIT_FAILED
}

fn measure_in_process(scenario: &Scenario) -> Result<Vec<std::time::Duration>, String> {
    let backend = InProcess::new(scenario).map_err(|f| f.to_string())?;
    measure(scenario, backend)
}

fn measure_processes(
    scenario: &Scenario,
    launch: &Launch,
) -> Result<Vec<std::time::Duration>, String> {
    let backend = Processes::launch(scenario, launch).map_err(|faults| {
        faults
            .iter()
            .map(|f| f.to_string())
            .collect::<Vec<_>>()
            .join("; ")
    })?;
    measure(scenario, backend)
}

fn measure(
    scenario: &Scenario,
    mut backend: impl Backend,
) -> Result<Vec<std::time::Duration>, String> {
    let outcome = master::run(scenario, &mut backend, &mut Discard, &|| false);
    backend.shutdown();
    match outcome.stop {
        None => Ok(outcome.step_latencies),
        Some(stop) => Err(stop.to_string()),
    }
}
