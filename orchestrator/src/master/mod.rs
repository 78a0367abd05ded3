//! The master algorithm: a fixed-step lockstep clock over the components of a scenario.
//!
//! At every step `k`, with `t_k = t_0 + k·h` computed from the counter:
//! 1. the discrete components, level by level, read their inputs at `t_k` and produce
//!    their outputs for `[t_k, t_k+h)` (zero-order hold);
//! 2. the observers see every signal at `t_k` (one log row);
//! 3. the continuous components read their inputs at `t_k` and integrate to `t_{k+1}`.
//!
//! No component advances on its own: each step starts only when every answer of the last
//! one is in. The same algorithm drives in-process and process hosting.

pub mod plan;

use std::time::{Duration, Instant};

use cosim::transport::samples::Op;

use crate::config::{InputSource, Scenario};
use crate::hosting::{Backend, Fault};

/// Sees the signals of every step, in order.
pub trait StepObserver {
    fn observe(&mut self, step: u64, time: f64, outputs: &[Vec<f64>]);
}

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq)]
pub enum Stop {
    /// Components failed; every failure of the stage is listed.
    Failed {
        step: Option<u64>,
        time: f64,
        faults: Vec<Fault>,
    },
    /// A signal asked the orchestrator to stop.
    Interrupted { step: u64, time: f64 },
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stop::Failed { step, time, faults } => {
                match step {
                    Some(k) => write!(f, "at step {k} (t = {time} s): ")?,
                    None => write!(f, "at initialisation (t = {time} s): ")?,
                }
                let texts: Vec<String> = faults.iter().map(|x| x.to_string()).collect();
                f.write_str(&texts.join("; "))
            }
            Stop::Interrupted { step, time } => {
                write!(f, "interrupted at step {step} (t = {time} s)")
            }
        }
    }
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Log rows written: steps whose every signal is known.
    pub rows: u64,
    /// Exchange time of each completed step (discrete stage + continuous stage).
    pub step_latencies: Vec<Duration>,
    pub wall_time: Duration,
    pub stop: Option<Stop>,
}

/// Runs the scenario to its end, or to the first failure or interruption.
pub fn run(
    scenario: &Scenario,
    backend: &mut dyn Backend,
    observer: &mut dyn StepObserver,
    interrupted: &dyn Fn() -> bool,
) -> Outcome {
    let started = Instant::now();
    let mut master = Master::new(scenario);
    let mut outcome = Outcome {
        rows: 0,
        step_latencies: Vec::with_capacity(scenario.run.steps as usize),
        wall_time: Duration::ZERO,
        stop: None,
    };
    let t0 = scenario.run.start_time;
    let all: Vec<usize> = (0..scenario.components.len()).collect();
    if let Err(faults) = master.initialize(backend, &all) {
        outcome.stop = Some(Stop::Failed {
            step: None,
            time: t0,
            faults,
        });
        outcome.wall_time = started.elapsed();
        return outcome;
    }
    let h = scenario.run.step_size;
    for k in 0..=scenario.run.steps {
        let t = scenario.run.time(k);
        let fail = |faults| {
            Some(Stop::Failed {
                step: Some(k),
                time: t,
                faults,
            })
        };
        let stage_start = Instant::now();
        for level in &scenario.plan.discrete_levels {
            if let Err(faults) = master.step(backend, level, k, t, h) {
                outcome.stop = fail(faults);
                break;
            }
        }
        if outcome.stop.is_some() {
            break;
        }
        let mut exchange = stage_start.elapsed();
        observer.observe(k, t, &master.outputs);
        outcome.rows += 1;
        if k == scenario.run.steps {
            break;
        }
        let stage_start = Instant::now();
        if let Err(faults) = master.step(backend, &scenario.plan.continuous, k, t, h) {
            outcome.stop = fail(faults);
            break;
        }
        exchange += stage_start.elapsed();
        outcome.step_latencies.push(exchange);
        if interrupted() {
            outcome.stop = Some(Stop::Interrupted { step: k, time: t });
            break;
        }
    }
    outcome.wall_time = started.elapsed();
    outcome
}

/// The outputs of component `probe` at `t_0` after a zero-length step: for a plant whose
/// derivative outputs are evaluated with the held inputs (`beta_dot`, …), its vector field
/// at the start state under what the discrete components apply at `t_0` (open or closed
/// loop). Used by the phase-plane analysis to find equilibria.
pub fn probe_at_start(
    scenario: &Scenario,
    backend: &mut dyn Backend,
    probe: usize,
) -> Result<Vec<f64>, Vec<Fault>> {
    let mut master = Master::new(scenario);
    let all: Vec<usize> = (0..scenario.components.len()).collect();
    master.initialize(backend, &all)?;
    let t0 = scenario.run.start_time;
    for level in &scenario.plan.discrete_levels {
        master.step(backend, level, 0, t0, scenario.run.step_size)?;
    }
    master.step(backend, &[probe], 0, t0, 0.0)?;
    Ok(master.outputs.swap_remove(probe))
}

/// The signals of the current instant and the input buffers.
struct Master<'a> {
    scenario: &'a Scenario,
    outputs: Vec<Vec<f64>>,
    inputs: Vec<Vec<f64>>,
}

impl<'a> Master<'a> {
    fn new(scenario: &'a Scenario) -> Self {
        Master {
            scenario,
            outputs: scenario
                .components
                .iter()
                .map(|c| vec![0.0; c.description.outputs().count()])
                .collect(),
            inputs: scenario
                .components
                .iter()
                .map(|c| c.input_starts.clone())
                .collect(),
        }
    }

    /// At `t_0` every input holds its start value.
    fn initialize(&mut self, backend: &mut dyn Backend, all: &[usize]) -> Result<(), Vec<Fault>> {
        let (t0, h) = (self.scenario.run.start_time, self.scenario.run.step_size);
        for &c in all {
            backend
                .start(
                    c,
                    Op::Initialize,
                    0,
                    t0,
                    h,
                    &self.scenario.components[c].input_starts,
                )
                .map_err(|f| vec![f])?;
        }
        backend.finish(all, &mut self.outputs)
    }

    /// Steps a group of independent components: all start, then all answer.
    fn step(
        &mut self,
        backend: &mut dyn Backend,
        group: &[usize],
        k: u64,
        t: f64,
        h: f64,
    ) -> Result<(), Vec<Fault>> {
        for &c in group {
            let inputs = &mut self.inputs[c];
            for (value, source) in inputs.iter_mut().zip(&self.scenario.components[c].inputs) {
                *value = match *source {
                    InputSource::Connected { component, output } => self.outputs[component][output],
                    InputSource::Fixed(x) => x,
                };
            }
            backend
                .start(c, Op::Step, k, t, h, inputs)
                .map_err(|f| vec![f])?;
        }
        backend.finish(group, &mut self.outputs)
    }
}
