//! `orchestrator bench`: latency measured, never asserted. Every figure of one run is
//! measured in that run, the variants alternating round by round so that the machine's
//! noise hits all alike, and each is printed as a ratio to a baseline measured beside it:
//!
//! * the **floor**: a chain of worker processes passing an 8-byte sample, the least a
//!   lockstep of that many hand-offs can cost over this transport ([`chain`]);
//! * the bench's own dataflow for 1, 2 and 4 components, and for the scenario given, as a
//!   user runs them ([`scenario`]), for every way of waiting ([`candidates`]) and at the
//!   defaults, beside the floor chain of the same length and in-process hosting;
//! * for a scenario with components on other hosts, per host the network part of each
//!   hand-off beside zenoh's own round trip over the same link, measured in the same run;
//! * the cost of the end-to-end check (CRC) of the scenario's samples, per step;
//! * with `--realtime`, real-time pacing instead: wake-up latency and a soak ([`realtime`]);
//! * with `--fixed-cost`, what a run costs besides its steps, start to exit ([`fixed_cost`]);
//! * with `--serve-cost`, what a live view costs the run it watches ([`serve`]).

pub mod candidates;
pub mod chain;
mod error;
pub mod fixed_cost;
pub mod process;
pub mod realtime;
pub mod scenario;
pub mod serve;
pub mod worker;

pub use error::BenchError;

use std::path::PathBuf;
use std::time::Instant;

use ::scenario::Scenario;
use candidates::Candidate;
use hosting::latency::{LatencyRecorder, Percentiles};
use scenario::{Hosting, Measured};

/// What to measure.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// A scenario to measure as well (its log is written to a scratch folder).
    pub config: Option<PathBuf>,
    /// Rounds of each variant, alternating.
    pub rounds: usize,
    /// Steps per round of the floor and of the synthetic scenarios.
    pub steps: u64,
    /// Component counts of the synthetic scenarios.
    pub components: Vec<usize>,
    /// Only the defaults and the in-process baseline, not every candidate.
    pub quick: bool,
}

/// Measures and prints the tables.
pub fn run(options: &BenchOptions) -> Result<(), BenchError> {
    transport::quiet_iceoryx_logging();
    let usable = ::scenario::usable_cpus();
    let one_cpu = nix::sched::sched_getcpu()
        .ok()
        .filter(|c| usable.contains(c))
        .or_else(|| usable.first().copied())
        .unwrap_or(0);
    let candidates = if options.quick {
        Vec::new()
    } else {
        candidates::all(one_cpu)
    };
    let rounds = options.rounds.max(1);
    println!(
        "{} CPUs usable {usable:?}; {rounds} rounds, variants alternating; figures per step in us",
        usable.len()
    );
    let dir = std::env::temp_dir().join(format!("simbench-bench-{}", std::process::id()));
    let mut configs: Vec<(String, PathBuf)> = Vec::new();
    for &n in &options.components {
        let path = scenario::synthetic(n, options.steps, &dir).map_err(BenchError::Io)?;
        configs.push((format!("{n} source(s), one stage"), path));
    }
    if let Some(config) = &options.config {
        configs.push((config.display().to_string(), config.clone()));
    }
    let result = configs
        .iter()
        .try_for_each(|(title, path)| measure_config(title, path, &candidates, options, rounds));
    let _ = std::fs::remove_dir_all(&dir);
    result
}

/// The sources of a scenario that also has other components: hosted in the orchestrator,
/// they save two hand-offs each (none when every component is one).
fn sources(scenario: &Scenario) -> Vec<String> {
    let sources: Vec<String> = scenario
        .components
        .iter()
        .filter(|c| c.description.role == cosim::Role::Source)
        .map(|c| c.name.clone())
        .collect();
    if sources.len() == scenario.components.len() {
        Vec::new()
    } else {
        sources
    }
}

fn measure_config(
    title: &str,
    path: &std::path::Path,
    candidates: &[Candidate],
    options: &BenchOptions,
    rounds: usize,
) -> Result<(), BenchError> {
    let scenario = Scenario::load(path).map_err(BenchError::Config)?;
    let mut hostings: Vec<Hosting> = vec![Hosting::Defaults];
    hostings.extend(candidates.iter().cloned().map(Hosting::Processes));
    let sources = sources(&scenario);
    if !sources.is_empty() {
        hostings.push(Hosting::SomeInProcess(sources));
    }
    hostings.push(Hosting::InProcess);
    let mut runs: Vec<Option<Measured>> = hostings.iter().map(|_| None).collect();
    // The floor of the defaults' way of waiting, and of each candidate's.
    let floor_candidates: Vec<Candidate> = hostings
        .iter()
        .map(|h| match h {
            Hosting::Processes(c) => c.clone(),
            _ => default_candidate(&scenario),
        })
        .collect();
    let mut floors: Vec<LatencyRecorder> = vec![LatencyRecorder::new(); hostings.len()];
    for round in 0..rounds {
        for (i, hosting) in hostings.iter().enumerate() {
            let measured = scenario::run_once(path, hosting, round)?;
            match &mut runs[i] {
                Some(m) => m.merge(measured),
                None => runs[i] = Some(measured),
            }
            if !matches!(hosting, Hosting::InProcess) {
                // The floor of as many hand-offs: a chain of one worker per process.
                let length = hosting.hand_offs(&scenario) - 1;
                let samples = chain::measure(
                    length,
                    options.steps.min(scenario.run.steps),
                    &floor_candidates[i],
                )
                .map_err(|e| BenchError::Variant {
                    name: format!("floor chain of {length} ({})", floor_candidates[i].label()),
                    message: e.to_string(),
                })?;
                for s in samples {
                    floors[i].record(s);
                }
            }
        }
    }
    println!(
        "\n{title}: {} components, {} steps",
        scenario.components.len(),
        scenario.run.steps,
    );
    println!(
        "{:<34} {:>9} {:>8} {:>8} {:>8} {:>9} {:>8}  {:>10} {:>8}",
        "hosting", "hand-offs", "p50", "p99", "p99.9", "max", "x real", "floor p50", "x floor"
    );
    for (i, hosting) in hostings.iter().enumerate() {
        let Some(m) = &runs[i] else { continue };
        let p = m.step_latency.percentiles();
        let label = match hosting {
            Hosting::Defaults => format!("defaults ({})", m.transport),
            other => other.label(),
        };
        let (floor, ratio) = if matches!(hosting, Hosting::InProcess) {
            ("-".to_string(), "-".to_string())
        } else {
            let f = floors[i].percentiles();
            (
                format!("{:.2}", f.p50_us),
                format!("{:.2}", p.p50_us / f.p50_us.max(1e-9)),
            )
        };
        println!(
            "{label:<34} {:>9} {:>8.2} {:>8.2} {:>8.1} {:>9.1} {:>8.0}  {floor:>10} {ratio:>8}",
            hosting.hand_offs(&scenario),
            p.p50_us,
            p.p99_us,
            p.p999_us,
            p.max_us,
            m.real_time_factor
        );
    }
    // What hosting the sources in the orchestrator saves, beside the defaults.
    let some = hostings
        .iter()
        .position(|h| matches!(h, Hosting::SomeInProcess(_)));
    if let (Some(Some(defaults)), Some(i)) = (runs.first(), some) {
        if let Some(measured) = &runs[i] {
            let (a, b) = (
                defaults.step_latency.percentiles(),
                measured.step_latency.percentiles(),
            );
            println!(
                "{} saves {} hand-offs: {:.2} us per step at p50 ({:.2}x the defaults)",
                hostings[i].label(),
                hostings[0].hand_offs(&scenario) - hostings[i].hand_offs(&scenario),
                a.p50_us - b.p50_us,
                b.p50_us / a.p50_us.max(1e-9)
            );
        }
    }
    if let (Some(Some(defaults)), Some(Some(local))) = (runs.first(), runs.last()) {
        let (a, b): (Percentiles, Percentiles) = (
            defaults.step_latency.percentiles(),
            local.step_latency.percentiles(),
        );
        println!(
            "process hosting at the defaults costs {:.2} us per step more than in-process at p50 ({:.0}x)",
            a.p50_us - b.p50_us,
            a.p50_us / b.p50_us.max(1e-3)
        );
    }
    print_network(&hostings, &runs);
    print_integrity_cost(&scenario, runs.first().and_then(|m| m.as_ref()));
    Ok(())
}

/// Per hosting and other host: the network part of each hand-off (its round trip minus
/// the remote component's compute time), beside zenoh's own round trip over the same link
/// measured in the same runs, the baseline it is a ratio to.
fn print_network(hostings: &[Hosting], runs: &[Option<Measured>]) {
    let rows: Vec<(String, &hosting::remote::NetworkFigures)> = hostings
        .iter()
        .zip(runs)
        .filter_map(|(h, m)| m.as_ref().map(|m| (h.label(), m)))
        .flat_map(|(label, m)| m.network.iter().map(move |n| (label.clone(), n)))
        .collect();
    if rows.is_empty() {
        return;
    }
    println!(
        "network part of a hand-off to another host (round trip minus its compute) beside zenoh's round trip over the same link, in the same runs:"
    );
    println!(
        "{:<34} {:<12} {:>9} {:>8} {:>8}  {:>10} {:>10} {:>8} {:>8}",
        "hosting", "host", "hand-offs", "p50", "p99", "floor p50", "floor p99", "x floor", "p99 x"
    );
    for (label, n) in rows {
        if n.hand_off_times.count() == 0 || n.floor_times.count() == 0 {
            println!("{label:<34} {:<12} {:>9}  (nothing measured)", n.host, 0);
            continue;
        }
        let (p, f) = (n.hand_off_times.percentiles(), n.floor_times.percentiles());
        println!(
            "{label:<34} {:<12} {:>9} {:>8.2} {:>8.2}  {:>10.2} {:>10.2} {:>8.2} {:>8.2}",
            n.host,
            n.hand_off_times.count(),
            p.p50_us,
            p.p99_us,
            f.p50_us,
            f.p99_us,
            p.p50_us / f.p50_us.max(1e-9),
            p.p99_us / f.p99_us.max(1e-9)
        );
    }
}

/// The candidate the defaults amount to, for their floor: the scenario's own events and
/// wait, on one CPU as the automatic placement chooses.
fn default_candidate(scenario: &Scenario) -> Candidate {
    let usable = ::scenario::usable_cpus();
    let cpu = nix::sched::sched_getcpu()
        .ok()
        .filter(|c| usable.contains(c))
        .or_else(|| usable.first().copied())
        .unwrap_or(0);
    Candidate {
        events: scenario.run.events,
        wait: scenario.run.wait,
        cpus: match &scenario.run.cpus {
            ::scenario::CpuPlacement::Any => candidates::Cpus::Any,
            ::scenario::CpuPlacement::Cpus(c) => candidates::Cpus::One(c[0]),
            ::scenario::CpuPlacement::Auto => candidates::Cpus::One(cpu),
        },
    }
}

/// What the end-to-end check of the scenario's samples costs per step: each sample is
/// checked by each of its readers and by the master, and stamped once.
fn print_integrity_cost(scenario: &Scenario, defaults: Option<&Measured>) {
    let widths: Vec<usize> = scenario
        .components
        .iter()
        .map(|c| c.description.outputs().count())
        .collect();
    let wiring = hosting::processes::wiring_of(scenario);
    let crcs_per_step: usize = wiring.components.iter().map(|c| c.readers.len() + 2).sum();
    let header = transport::samples::OutputHeader::default();
    let values: Vec<Vec<f64>> = widths.iter().map(|&w| vec![0.25; w]).collect();
    let reps = 20_000;
    let started = Instant::now();
    let mut sink = 0u32;
    for _ in 0..reps {
        for v in &values {
            sink ^= transport::integrity::output_crc(&header, std::hint::black_box(v));
        }
    }
    std::hint::black_box(sink);
    let per_sample = started.elapsed().as_secs_f64() * 1e9 / (reps * values.len()) as f64;
    let per_step = per_sample * crcs_per_step as f64 / values.len() as f64;
    let share = defaults.map_or(String::new(), |m| {
        let p50 = m.step_latency.percentiles().p50_us * 1e3;
        format!(
            ", {:.2} % of the default step's p50",
            100.0 * per_step / p50.max(1.0)
        )
    });
    println!(
        "end-to-end check: {per_sample:.0} ns per CRC of a sample, {crcs_per_step} per step = {per_step:.0} ns per step{share}"
    );
}
