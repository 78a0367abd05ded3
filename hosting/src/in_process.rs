//! Every component inside the orchestrator's process, called directly: the reference for
//! determinism and the baseline for the transport's overhead. Inputs are routed here,
//! level by level, exactly as the components route them to each other under process
//! hosting.
//!
//! A call that does not return (an FMU whose `doStep` hangs) cannot be taken back from
//! the thread that made it: every call is noted in [`Calls`], which a watchdog thread
//! reads, so that the run can still end at the step timeout, or at a signal, with its log
//! and summary written by that thread (see [`Calls::abandon`]).

use std::sync::Arc;

use super::calls::Calls;
use super::local::Local;
use super::{Backend, EndRequest, Fault, StepRequest};
use crate::latency::LatencyRecorder;
use scenario::Scenario;

pub struct InProcess {
    calls: Arc<Calls>,
    components: Vec<Local>,
    discrete_levels: Vec<Vec<usize>>,
    continuous: Vec<usize>,
    compute: Vec<LatencyRecorder>,
}

impl InProcess {
    /// Instantiates and configures every component, each call noted in `calls`.
    pub fn new(scenario: &Scenario, calls: Arc<Calls>) -> Result<Self, Fault> {
        let components = (0..scenario.components.len())
            .map(|c| Local::set_up(scenario, c, &calls))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(InProcess {
            calls,
            discrete_levels: scenario.plan.discrete_levels.clone(),
            continuous: scenario.plan.continuous.clone(),
            compute: vec![LatencyRecorder::new(); scenario.components.len()],
            components,
        })
    }

    /// Reads the inputs of a group's components from `outputs`. A component never reads
    /// its own group (a level depends on earlier levels and the plants only), so the
    /// group may then write its outputs into the same rows.
    fn gather(&mut self, group: &[usize], outputs: &[Vec<f64>]) -> Result<(), Vec<Fault>> {
        let faults: Vec<Fault> = group
            .iter()
            .filter_map(|&c| self.components[c].gather(outputs).err())
            .collect();
        if faults.is_empty() {
            Ok(())
        } else {
            Err(faults)
        }
    }

    /// Steps a group's components with the inputs gathered, writing their outputs into
    /// `into` and their requests to end into `ended`; every failure of the group is
    /// returned together.
    fn call(
        &mut self,
        group: &[usize],
        request: &StepRequest,
        into: &mut [Vec<f64>],
        ended: &mut Vec<EndRequest>,
    ) -> Result<(), Vec<Fault>> {
        let mut faults = Vec::new();
        for &c in group {
            match self.components[c].step(request, &mut into[c], &self.calls) {
                Ok((took, end)) => {
                    self.compute[c].record(took);
                    ended.extend(end);
                }
                Err(fault) => faults.push(fault),
            }
        }
        if faults.is_empty() {
            Ok(())
        } else {
            Err(faults)
        }
    }

    /// Steps the discrete levels in order, each reading and writing `outputs`.
    fn discrete_stage(
        &mut self,
        request: &StepRequest,
        outputs: &mut [Vec<f64>],
        ended: &mut Vec<EndRequest>,
    ) -> Result<(), Vec<Fault>> {
        for l in 0..self.discrete_levels.len() {
            let level = std::mem::take(&mut self.discrete_levels[l]);
            let result = self
                .gather(&level, outputs)
                .and_then(|()| self.call(&level, request, outputs, ended));
            self.discrete_levels[l] = level;
            result?;
        }
        Ok(())
    }

    /// The outputs of component `probe` at `t_0` after a zero-length step: for a plant whose
    /// derivative outputs are evaluated with the held inputs (`beta_dot`, …), its vector
    /// field at the start state under what the discrete components apply at `t_0` (open
    /// or closed loop). Used by the phase-plane analysis to find equilibria.
    pub fn probe_at_start(
        &mut self,
        scenario: &Scenario,
        probe: usize,
    ) -> Result<Vec<f64>, Vec<Fault>> {
        let mut outputs: Vec<Vec<f64>> = scenario
            .components
            .iter()
            .map(|c| vec![0.0; c.description.outputs().count()])
            .collect();
        let t0 = scenario.run.start_time;
        self.initialize(t0, scenario.run.step_size, &mut outputs)?;
        let request = StepRequest {
            step: 0,
            time: t0,
            step_size: scenario.run.step_size,
            continuous: false,
        };
        let mut ended = Vec::new();
        self.discrete_stage(&request, &mut outputs, &mut ended)?;
        let zero = StepRequest {
            step_size: 0.0,
            ..request
        };
        self.gather(&[probe], &outputs)?;
        self.call(&[probe], &zero, &mut outputs, &mut ended)?;
        Ok(outputs.swap_remove(probe))
    }
}

impl Backend for InProcess {
    fn initialize(
        &mut self,
        t0: f64,
        _step_size: f64,
        outputs: &mut [Vec<f64>],
    ) -> Result<(), Vec<Fault>> {
        let faults: Vec<Fault> = self
            .components
            .iter_mut()
            .zip(outputs)
            .filter_map(|(component, out)| component.initialize(t0, out, &self.calls).err())
            .collect();
        if faults.is_empty() {
            Ok(())
        } else {
            Err(faults)
        }
    }

    fn step(
        &mut self,
        request: &StepRequest,
        outputs: &mut [Vec<f64>],
        next: &mut [Vec<f64>],
    ) -> Result<Vec<EndRequest>, Vec<Fault>> {
        let mut ended = Vec::new();
        self.discrete_stage(request, outputs, &mut ended)?;
        if request.continuous {
            let continuous = std::mem::take(&mut self.continuous);
            let result = self
                .gather(&continuous, outputs)
                .and_then(|()| self.call(&continuous, request, next, &mut ended));
            self.continuous = continuous;
            result?;
        }
        Ok(ended)
    }

    fn compute_times(&self) -> &[LatencyRecorder] {
        &self.compute
    }

    fn set_override(&mut self, o: &scenario::overrides::Override) -> Result<(), Fault> {
        self.components[o.target.component].set_override(o.target.port, o.value)
    }

    fn shutdown(&mut self) -> Vec<Fault> {
        self.components
            .iter_mut()
            .filter_map(|component| component.terminate(&self.calls).err())
            .collect()
    }
}
