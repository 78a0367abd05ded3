//! `orchestrator bench`: latency measured, never asserted. Every figure of one run is
//! measured in that run, the variants alternating round by round so that the machine's
//! noise hits all alike, and the bench's own lockstep is reported as a ratio to a floor
//! measured beside it:
//!
//! * `floor`: a minimal iceoryx2 lockstep between the master and N worker processes
//!   (an 8-byte sample and an event each way, no model work, no checks);
//! * `socket`: the same lockstep over Unix stream sockets;
//! * `bench`: the orchestrator's own process hosting of N components in one stage;
//! * `in-process`: the same N components called directly;
//! * and, for the scenario given, its own steps hosted both ways.

mod floor;
pub mod scenario;
mod socket;
pub mod worker;

use std::path::PathBuf;
use std::time::Duration;

use cosim::transport::{self, WaitStrategy};

use crate::observers::latency::Percentiles;

#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// A scenario to measure as well, hosted both ways (its log is not written).
    pub config: Option<PathBuf>,
    /// Rounds of each variant, alternating.
    #[arg(long, default_value_t = 3)]
    pub rounds: usize,
    /// Steps per round of the transport comparison.
    #[arg(long, default_value_t = 5000)]
    pub steps: u64,
    /// Component counts of the transport comparison.
    #[arg(long, value_delimiter = ',', default_value = "1,2,4")]
    pub components: Vec<usize>,
    /// How every process waits: blocking or yield.
    #[arg(long, default_value = "blocking")]
    pub wait: String,
    /// Pin every process to these CPUs.
    #[arg(long, value_delimiter = ',')]
    pub cpus: Option<Vec<usize>>,
}

/// Per-step figures of one variant.
struct Figures {
    name: String,
    samples: Vec<Duration>,
}

impl Figures {
    fn percentiles(&self) -> Percentiles {
        Percentiles::of(&self.samples)
    }
}

pub fn run(args: &BenchArgs) -> i32 {
    transport::quiet_iceoryx_logging();
    let Some(wait) = WaitStrategy::parse(&args.wait) else {
        eprintln!(
            "error: --wait {}: expected 'blocking' or 'yield'",
            args.wait
        );
        return crate::cli::EXIT_CONFIG;
    };
    let cpus = args.cpus.clone().unwrap_or_default();
    if let Err(e) = crate::hosting::processes::pin_current_thread(&cpus) {
        eprintln!("error: cannot pin to CPUs {cpus:?}: {e}");
        return crate::cli::EXIT_CONFIG;
    }
    let setup = worker::Setup {
        wait,
        cpus: cpus.clone(),
    };
    println!(
        "transport lockstep, {} steps x {} rounds, wait = {}, cpus = {}",
        args.steps,
        args.rounds,
        wait.as_str(),
        if cpus.is_empty() {
            "any".to_string()
        } else {
            format!("{cpus:?}")
        }
    );
    println!(
        "{:<4} {:<11} {:>9} {:>9} {:>9} {:>9} {:>11} {:>8}",
        "N", "variant", "p50 [us]", "p99 [us]", "p99.9", "max [us]", "steps/s", "x floor"
    );
    for &n in &args.components {
        let mut variants: Vec<Figures> = ["floor", "socket", "bench", "in-process"]
            .iter()
            .map(|name| Figures {
                name: name.to_string(),
                samples: Vec::new(),
            })
            .collect();
        for _ in 0..args.rounds.max(1) {
            let results = [
                floor::measure(n, args.steps, &setup),
                socket::measure(n, args.steps, &setup),
                scenario::measure_synthetic(
                    n,
                    args.steps,
                    &setup,
                    crate::config::Hosting::Processes,
                ),
                scenario::measure_synthetic(
                    n,
                    args.steps,
                    &setup,
                    crate::config::Hosting::InProcess,
                ),
            ];
            for (figures, result) in variants.iter_mut().zip(results) {
                match result {
                    Ok(samples) => figures.samples.extend(samples),
                    Err(e) => {
                        eprintln!("error: {} with {n} components: {e}", figures.name);
                        return crate::cli::EXIT_FAILED;
                    }
                }
            }
        }
        let floor = variants[0].percentiles();
        for v in &variants {
            let p = v.percentiles();
            let rate = if p.mean_us > 0.0 {
                1e6 / p.mean_us
            } else {
                0.0
            };
            println!(
                "{n:<4} {:<11} {:>9.2} {:>9.2} {:>9.1} {:>9.1} {:>11.0} {:>8.2}",
                v.name,
                p.p50_us,
                p.p99_us,
                p.p999_us,
                p.max_us,
                rate,
                p.p50_us / floor.p50_us.max(1e-9)
            );
        }
    }
    match &args.config {
        Some(config) => scenario::run(config, args.rounds, &setup),
        None => 0,
    }
}
