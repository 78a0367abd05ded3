//! A scenario measured as a user runs it: `engine::execution::execute`, the same hosting,
//! launch, logging and defaults as `orchestrator CONFIG`, only the run folder is a
//! scratch one, removed afterwards.

use std::path::{Path, PathBuf};

use engine::execution::{self, Ending, RunOptions};
use hosting::latency::LatencyRecorder;
use hosting::remote::NetworkFigures;
use scenario::Scenario;

use crate::candidates::Candidate;
use crate::error::BenchError;

/// How a measured run was hosted.
#[derive(Debug, Clone)]
pub enum Hosting {
    /// As processes, run the way the candidate says.
    Processes(Candidate),
    /// As processes, at the defaults (what `orchestrator CONFIG` does).
    Defaults,
    /// At the defaults, with these components (the sources) inside the orchestrator,
    /// stepped by the master in their place of the sequence.
    SomeInProcess(Vec<String>),
    InProcess,
}

impl Hosting {
    pub fn label(&self) -> String {
        match self {
            Hosting::Processes(c) => c.label(),
            Hosting::Defaults => "defaults".into(),
            Hosting::SomeInProcess(names) => format!("{} in-process", names.join(", ")),
            Hosting::InProcess => "in-process".into(),
        }
    }

    /// The hand-offs between processes of one step: one per component with a process,
    /// plus the master's.
    pub fn hand_offs(&self, scenario: &Scenario) -> usize {
        match self {
            Hosting::InProcess => 0,
            Hosting::SomeInProcess(names) => scenario.components.len() - names.len() + 1,
            _ => scenario.components.len() + 1,
        }
    }

    fn overrides(&self) -> Vec<String> {
        match self {
            Hosting::Processes(c) => c.overrides(),
            Hosting::Defaults => Vec::new(),
            Hosting::SomeInProcess(names) => names
                .iter()
                .map(|n| format!("components.{n}.hosting=\"in-process\""))
                .collect(),
            Hosting::InProcess => vec!["run.hosting=\"in-process\"".into()],
        }
    }
}

/// What one hosting of a scenario gave over the rounds.
pub struct Measured {
    pub step_latency: LatencyRecorder,
    /// Simulated seconds per wall-clock second, best round.
    pub real_time_factor: f64,
    /// What the defaults chose (`semaphore blocking, CPUs [1]`), for the defaults row.
    pub transport: String,
    /// Per other host: the network part of its hand-offs beside zenoh's floor measured
    /// over the same link in the same run (empty when every component is local).
    pub network: Vec<NetworkFigures>,
}

impl Measured {
    /// Adds another round's figures to these.
    pub fn merge(&mut self, other: Measured) {
        self.step_latency.merge(&other.step_latency);
        self.real_time_factor = self.real_time_factor.max(other.real_time_factor);
        for n in other.network {
            match self.network.iter_mut().find(|m| m.host == n.host) {
                Some(m) => {
                    m.hand_off_times.merge(&n.hand_off_times);
                    m.floor_times.merge(&n.floor_times);
                }
                None => self.network.push(n),
            }
        }
    }
}

fn scratch(round: usize) -> PathBuf {
    std::env::temp_dir().join(format!(
        "simbench-bench-{}-{round}-{}",
        std::process::id(),
        crate::process::nonce()
    ))
}

/// Runs `config` once hosted as asked; the round's figures.
pub fn run_once(config: &Path, hosting: &Hosting, round: usize) -> Result<Measured, BenchError> {
    let scenario = Scenario::load_with(config, &hosting.overrides()).map_err(BenchError::Config)?;
    let dir = scratch(round);
    let report = execution::execute(
        &scenario,
        &RunOptions {
            out_dir: Some(dir.clone()),
            ..Default::default()
        },
    );
    let _ = std::fs::remove_dir_all(&dir);
    let report = report.map_err(|e| BenchError::Variant {
        name: format!("{} ({})", scenario.name, hosting.label()),
        message: e.to_string(),
    })?;
    if report.ending != Ending::Completed {
        return Err(BenchError::Variant {
            name: format!("{} ({})", scenario.name, hosting.label()),
            message: report.summary.error.unwrap_or_default(),
        });
    }
    let s = &report.summary;
    let cpus = if s.cpus.is_empty() {
        "any".to_string()
    } else {
        format!("{:?}", s.cpus)
    };
    Ok(Measured {
        step_latency: report.step_latency,
        real_time_factor: s.real_time_factor,
        transport: format!("{} {}, CPUs {cpus}", s.events, s.wait),
        network: report.network,
    })
}

/// `n` sources in one stage, as a scenario file in `dir`: one release, `n` components,
/// no model work to speak of.
pub fn synthetic(n: usize, steps: u64, dir: &Path) -> std::io::Result<PathBuf> {
    let mut text = format!(
        "[run]\nstop_time = {}\nstep_size = 0.001\n",
        steps as f64 * 1e-3
    );
    for i in 0..n {
        text.push_str(&format!(
            "[components.c{i}]\nkind = \"steering_maneuver\"\nform = \"sine\"\namplitude = 0.1\nfrequency = 1\nstart_time = 0\nend_time = 1e9\n"
        ));
    }
    std::fs::create_dir_all(dir)?;
    let path = dir.join(format!("bench_{n}_sources.toml"));
    std::fs::write(&path, text)?;
    Ok(path)
}
