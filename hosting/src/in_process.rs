//! Every component inside the orchestrator's process, called directly: the reference for
//! determinism and the baseline for the transport's overhead. Inputs are routed here,
//! level by level, exactly as the components route them to each other under process
//! hosting.
//!
//! A call that does not return (an FMU whose `doStep` hangs) cannot be taken back from
//! the thread that made it: every call is noted in [`Calls`], which a watchdog thread
//! reads, so that the run can still end at the step timeout, or at a signal, with its log
//! and summary written by that thread (see [`Calls::abandon`]).

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use cosim::Component;

use super::{Backend, Fault, FaultKind, StepRequest};
use crate::latency::LatencyRecorder;
use scenario::{InputSource, Scenario};

pub struct InProcess {
    calls: Arc<Calls>,
    names: Vec<String>,
    components: Vec<Box<dyn Component>>,
    /// Per component, where each input comes from.
    sources: Vec<Vec<InputSource>>,
    input_starts: Vec<Vec<f64>>,
    discrete_levels: Vec<Vec<usize>>,
    continuous: Vec<usize>,
    /// Input buffers, reused every step.
    inputs: Vec<Vec<f64>>,
    compute: Vec<LatencyRecorder>,
}

impl InProcess {
    /// Instantiates and configures every component, each call noted in `calls`.
    pub fn new(scenario: &Scenario, calls: Arc<Calls>) -> Result<Self, Fault> {
        let mut components = Vec::with_capacity(scenario.components.len());
        for (c, spec) in scenario.components.iter().enumerate() {
            calls.begin(c, Call::SetUp, 0);
            let mut component = spec.kind.instantiate(&spec.name);
            let set = component.set_parameters(&spec.parameters);
            calls.end();
            set.map_err(|e| Fault {
                component: spec.name.clone(),
                kind: FaultKind::Failed,
                detail: e.message,
            })?;
            components.push(component);
        }
        let input_starts: Vec<Vec<f64>> = scenario
            .components
            .iter()
            .map(|c| c.input_starts.clone())
            .collect();
        Ok(InProcess {
            calls,
            names: scenario.components.iter().map(|c| c.name.clone()).collect(),
            sources: scenario
                .components
                .iter()
                .map(|c| c.inputs.clone())
                .collect(),
            inputs: input_starts.clone(),
            input_starts,
            discrete_levels: scenario.plan.discrete_levels.clone(),
            continuous: scenario.plan.continuous.clone(),
            compute: vec![LatencyRecorder::new(); scenario.components.len()],
            components,
        })
    }

    fn fault(&self, c: usize, message: String) -> Fault {
        Fault {
            component: self.names[c].clone(),
            kind: FaultKind::Failed,
            detail: message,
        }
    }

    /// Reads the inputs of a group's components from `outputs`. A component never reads
    /// its own group (a level depends on earlier levels and the plants only), so the
    /// group may then write its outputs into the same rows.
    fn gather(&mut self, group: &[usize], outputs: &[Vec<f64>]) {
        for &c in group {
            for (value, source) in self.inputs[c].iter_mut().zip(&self.sources[c]) {
                *value = match *source {
                    InputSource::Connected { component, output } => outputs[component][output],
                    InputSource::Fixed(x) => x,
                };
            }
        }
    }

    /// Steps a group's components with the inputs gathered, writing their outputs into
    /// `into`; every failure of the group is returned together.
    fn call(
        &mut self,
        group: &[usize],
        request: &StepRequest,
        into: &mut [Vec<f64>],
    ) -> Result<(), Vec<Fault>> {
        let mut faults = Vec::new();
        for &c in group {
            let (component, inputs, out) = (&mut self.components[c], &self.inputs[c], &mut into[c]);
            let started = Instant::now();
            self.calls.begin_at(c, Call::Step, request.step, started);
            let result =
                guarded(|| component.do_step(request.time, request.step_size, inputs, out));
            self.calls.end();
            self.compute[c].record(started.elapsed());
            if let Err(e) = result {
                faults.push(self.fault(c, e.to_string()));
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
    ) -> Result<(), Vec<Fault>> {
        for l in 0..self.discrete_levels.len() {
            let level = std::mem::take(&mut self.discrete_levels[l]);
            self.gather(&level, outputs);
            let result = self.call(&level, request, outputs);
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
        self.discrete_stage(&request, &mut outputs)?;
        let zero = StepRequest {
            step_size: 0.0,
            ..request
        };
        self.gather(&[probe], &outputs);
        self.call(&[probe], &zero, &mut outputs)?;
        Ok(outputs.swap_remove(probe))
    }
}

/// Runs a lifecycle call; a panicking component must not take the orchestrator down: it
/// is a failure of that component, like a crash of its process.
fn guarded(call: impl FnOnce() -> Result<(), cosim::ComponentError>) -> Result<(), CallError> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(call)) {
        Ok(Ok(())) => Ok(()),
        Ok(Err(e)) => Err(CallError::Failed(e)),
        Err(panic) => Err(CallError::Panicked(panic_text(&panic))),
    }
}

/// Why a lifecycle call of an in-process component failed.
#[derive(Debug, thiserror::Error)]
enum CallError {
    /// The component reported an error: its message.
    #[error("{}", .0.message)]
    Failed(cosim::ComponentError),
    /// The component panicked: the panic's text.
    #[error("panicked: {0}")]
    Panicked(String),
}

impl Backend for InProcess {
    fn initialize(
        &mut self,
        t0: f64,
        _step_size: f64,
        outputs: &mut [Vec<f64>],
    ) -> Result<(), Vec<Fault>> {
        let mut faults = Vec::new();
        let calls = self
            .components
            .iter_mut()
            .zip(&self.input_starts)
            .zip(outputs);
        for (c, ((component, inputs), out)) in calls.enumerate() {
            self.calls.begin(c, Call::Initialize, 0);
            let result = guarded(|| component.initialize(t0, inputs, out));
            self.calls.end();
            if let Err(e) = result {
                faults.push(Fault {
                    component: self.names[c].clone(),
                    kind: FaultKind::Failed,
                    detail: e.to_string(),
                });
            }
        }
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
    ) -> Result<(), Vec<Fault>> {
        self.discrete_stage(request, outputs)?;
        if request.continuous {
            let continuous = std::mem::take(&mut self.continuous);
            self.gather(&continuous, outputs);
            let result = self.call(&continuous, request, next);
            self.continuous = continuous;
            result?;
        }
        Ok(())
    }

    fn compute_times(&self) -> &[LatencyRecorder] {
        &self.compute
    }

    fn shutdown(&mut self) -> Vec<Fault> {
        let mut faults = Vec::new();
        for (c, (name, component)) in self.names.iter().zip(&mut self.components).enumerate() {
            self.calls.begin(c, Call::Terminate, 0);
            let result = component.terminate();
            self.calls.end();
            if let Err(e) = result {
                faults.push(Fault {
                    component: name.clone(),
                    kind: FaultKind::Failed,
                    detail: format!("terminate: {e}"),
                });
            }
        }
        faults
    }
}

fn panic_text(panic: &Box<dyn std::any::Any + Send>) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_string())
}

/// A lifecycle call, for messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Call {
    SetUp,
    Initialize,
    Step,
    Terminate,
}

impl Call {
    pub fn as_str(self) -> &'static str {
        match self {
            Call::SetUp => "set-up",
            Call::Initialize => "Initialize",
            Call::Step => "Step",
            Call::Terminate => "Terminate",
        }
    }

    fn code(self) -> usize {
        self as usize
    }

    fn of(code: usize) -> Call {
        [Call::SetUp, Call::Initialize, Call::Step, Call::Terminate][code.min(3)]
    }
}

/// The component call in progress, if any, as the master's thread noted it: which
/// component, which call, at which step, since when. Read by the in-process watchdog.
pub struct Calls {
    epoch: Instant,
    /// Nanoseconds since `epoch` (at least 1) at which the call began; [`IDLE`] between
    /// calls, [`ABANDONED`] once the watchdog has taken the run over.
    started_ns: AtomicU64,
    component: AtomicUsize,
    call: AtomicUsize,
    step: AtomicU64,
}

const IDLE: u64 = 0;
const ABANDONED: u64 = u64::MAX;

/// A call in progress, as [`Calls::in_progress`] saw it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InCall {
    pub component: usize,
    pub call: Call,
    pub step: u64,
    /// How long it has been going.
    pub for_: Duration,
    started_ns: u64,
}

impl Default for Calls {
    fn default() -> Self {
        Calls {
            epoch: Instant::now(),
            started_ns: AtomicU64::new(IDLE),
            component: AtomicUsize::new(0),
            call: AtomicUsize::new(0),
            step: AtomicU64::new(0),
        }
    }
}

impl Calls {
    fn begin(&self, component: usize, call: Call, step: u64) {
        self.begin_at(component, call, step, Instant::now());
    }

    /// As [`Self::begin`], for a call whose start the caller read the clock for already.
    fn begin_at(&self, component: usize, call: Call, step: u64, at: Instant) {
        self.component.store(component, Ordering::Relaxed);
        self.call.store(call.code(), Ordering::Relaxed);
        self.step.store(step, Ordering::Relaxed);
        let since = at.saturating_duration_since(self.epoch).as_nanos().max(1) as u64;
        self.started_ns.store(since, Ordering::Release);
    }

    /// The call returned. If the watchdog took the run over meanwhile, this thread must
    /// not go on (the watchdog is writing the results and ends the process): it waits
    /// for that end.
    fn end(&self) {
        if self.started_ns.swap(IDLE, Ordering::AcqRel) == ABANDONED {
            loop {
                std::thread::park();
            }
        }
    }

    /// The call in progress, if there is one.
    pub fn in_progress(&self) -> Option<InCall> {
        let started_ns = self.started_ns.load(Ordering::Acquire);
        if started_ns == IDLE || started_ns == ABANDONED {
            return None;
        }
        let now = self.epoch.elapsed().as_nanos() as u64;
        Some(InCall {
            component: self.component.load(Ordering::Relaxed),
            call: Call::of(self.call.load(Ordering::Relaxed)),
            step: self.step.load(Ordering::Relaxed),
            for_: Duration::from_nanos(now.saturating_sub(started_ns)),
            started_ns,
        })
    }

    /// Takes the run over from the master's thread, stuck in `call`: true if that call
    /// had not returned yet (from then on the master's thread stops at its end). The
    /// caller then ends the run itself and the process with it.
    pub fn abandon(&self, call: &InCall) -> bool {
        self.started_ns
            .compare_exchange(
                call.started_ns,
                ABANDONED,
                Ordering::AcqRel,
                Ordering::Acquire,
            )
            .is_ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_call_is_seen_and_only_a_call_in_progress_can_be_abandoned() {
        let calls = Calls::default();
        assert!(calls.in_progress().is_none());
        calls.begin(2, Call::Step, 41);
        let seen = calls.in_progress().unwrap();
        assert_eq!((seen.component, seen.call, seen.step), (2, Call::Step, 41));
        calls.end();
        // That call returned: it cannot be abandoned any more, nor can none.
        assert!(!calls.abandon(&seen));
        assert!(calls.in_progress().is_none());
        calls.begin(0, Call::Initialize, 0);
        let stuck = calls.in_progress().unwrap();
        assert!(calls.abandon(&stuck));
        assert!(
            calls.in_progress().is_none(),
            "abandoned: nothing more to watch"
        );
    }
}
