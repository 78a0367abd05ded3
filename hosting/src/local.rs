//! One component inside the orchestrator's process, called directly: every component of
//! an in-process run, and a component hosted in-process in a run of processes (which the
//! master steps in its place of the step's sequence).
//!
//! Each call is noted in [`Calls`] before it is made, so that the watchdog thread can end
//! the run at the call's timeout should it never return; a panic is the component's
//! failure, not the orchestrator's.

use std::time::{Duration, Instant};

use cosim::{Component, Stepped};

use super::calls::{Call, Calls};
use super::{EndRequest, Fault, FaultKind, StepRequest};
use scenario::{InputSource, Scenario};

pub(crate) struct Local {
    /// Its index among the scenario's components.
    pub index: usize,
    name: String,
    component: Box<dyn Component>,
    input_starts: Vec<f64>,
    /// Its inputs, gathered before each call.
    inputs: Inputs,
}

/// The inputs of a component the master steps in its place (here, or on another host):
/// gathered from the outputs of the instant, as the connections transform them, with
/// what overrides hold of its inputs and outputs.
pub(crate) struct Inputs {
    name: String,
    /// Where each input comes from.
    sources: Vec<InputSource>,
    /// The inputs of the next call, reused every step.
    pub values: Vec<f64>,
    /// What overrides hold of its inputs and outputs.
    pub held: crate::overrides::Held,
}

impl Inputs {
    pub fn of(scenario: &Scenario, c: usize) -> Inputs {
        let spec = &scenario.components[c];
        Inputs {
            name: spec.name.clone(),
            sources: spec.inputs.clone(),
            values: spec.input_starts.clone(),
            held: crate::overrides::Held::of(&spec.description, &spec.parameters),
        }
    }

    /// Reads the inputs from `outputs`, the outputs of the instant; a value a
    /// connection's map does not list fails the component (as it fails its process).
    pub fn gather(&mut self, outputs: &[Vec<f64>]) -> Result<(), Fault> {
        for (value, source) in self.values.iter_mut().zip(&self.sources) {
            *value = match source {
                InputSource::Connected {
                    component,
                    output,
                    transform,
                } => match transform.apply(outputs[*component][*output]) {
                    Ok(x) => x,
                    Err(e) => {
                        return Err(Fault {
                            component: self.name.clone(),
                            kind: FaultKind::Failed,
                            detail: e.to_string(),
                        })
                    }
                },
                InputSource::Fixed(x) => *x,
            };
        }
        self.held.apply_inputs(&mut self.values);
        Ok(())
    }
}

impl Local {
    /// Instantiates component `c` and gives it its parameters.
    pub fn set_up(scenario: &Scenario, c: usize, calls: &Calls) -> Result<Local, Fault> {
        let spec = &scenario.components[c];
        calls.begin(c, Call::SetUp, 0);
        let mut component = spec.kind.instantiate(&spec.name);
        let set = guarded(|| component.set_parameters(&spec.parameters));
        calls.end();
        let local = Local {
            index: c,
            name: spec.name.clone(),
            component,
            input_starts: spec.input_starts.clone(),
            inputs: Inputs::of(scenario, c),
        };
        set.map_err(|e| local.fault(e.to_string()))?;
        Ok(local)
    }

    pub fn fault(&self, detail: String) -> Fault {
        Fault {
            component: self.name.clone(),
            kind: FaultKind::Failed,
            detail,
        }
    }

    /// Reads its inputs from `outputs`, the outputs of the instant.
    pub fn gather(&mut self, outputs: &[Vec<f64>]) -> Result<(), Fault> {
        self.inputs.gather(outputs)
    }

    /// Holds one of its inputs or outputs at `value` (`None`: releases it), or sets a
    /// tunable parameter, from its next step on.
    pub fn set_override(
        &mut self,
        port: scenario::overrides::Port,
        value: Option<f64>,
    ) -> Result<(), Fault> {
        self.inputs
            .held
            .set(port, value)
            .map_err(|e| self.fault(e.to_string()))
    }

    /// Initialises it at `t0` with its inputs' start values; its outputs go to `out`.
    pub fn initialize(&mut self, t0: f64, out: &mut [f64], calls: &Calls) -> Result<(), Fault> {
        let (component, inputs) = (&mut self.component, &self.input_starts);
        calls.begin(self.index, Call::Initialize, 0);
        let result = guarded(|| component.initialize(t0, inputs, out));
        calls.end();
        result.map_err(|e| self.fault(e.to_string()))
    }

    /// Steps it with the inputs gathered last; its outputs go to `out`. Returns how long
    /// the call took, and its request to end the simulation, if it makes one.
    pub fn step(
        &mut self,
        request: &StepRequest,
        out: &mut [f64],
        calls: &Calls,
    ) -> Result<(Duration, Option<EndRequest>), Fault> {
        let (component, inputs, held) = (
            &mut self.component,
            &self.inputs.values,
            &mut self.inputs.held,
        );
        let started = Instant::now();
        calls.begin_at(self.index, Call::Step, request.step, started);
        let result = guarded(|| {
            held.retune(component.as_mut())?;
            component.do_step(request.time, request.step_size, inputs, out)
        });
        calls.end();
        let took = started.elapsed();
        if result.is_ok() {
            self.inputs.held.apply_outputs(out);
        }
        match result {
            Ok(Stepped::Done) => Ok((took, None)),
            Ok(Stepped::EndRequested { at, reason }) => Ok((
                took,
                Some(EndRequest {
                    component: self.index,
                    at,
                    reason,
                }),
            )),
            Err(e) => Err(self.fault(e.to_string())),
        }
    }

    pub fn terminate(&mut self, calls: &Calls) -> Result<(), Fault> {
        let component = &mut self.component;
        calls.begin(self.index, Call::Terminate, 0);
        let result = guarded(|| component.terminate());
        calls.end();
        result.map_err(|e| self.fault(format!("terminate: {e}")))
    }
}

/// Runs a lifecycle call; a panicking component must not take the orchestrator down: it
/// is a failure of that component, like a crash of its process.
fn guarded<T>(call: impl FnOnce() -> Result<T, cosim::ComponentError>) -> Result<T, CallError> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(call)) {
        Ok(Ok(value)) => Ok(value),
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

fn panic_text(panic: &Box<dyn std::any::Any + Send>) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_string())
}
