//! The component lifecycle: instantiate → set parameters → initialise → `do_step` … →
//! terminate. Inputs and outputs are passed as slices ordered like the description's
//! inputs and outputs (the FMU "value references").
//!
//! This dynamic trait is what hosts and the transport call. Built-in models are typed
//! ([`crate::typed`]) and adapted to it; a component whose variables are known only at run
//! time (an FMU, a component in another language) implements it directly.

use crate::description::ModelDescription;
pub use crate::error::ComponentError;
use crate::values::Parameters;

/// How a step that did not fail ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Stepped {
    /// The step was taken; the outputs are those of its end (or, for a discrete
    /// component, of its start).
    Done,
    /// The component asks to end the simulation after this step (an FMU's
    /// `terminateSimulation`, a test sequence that is over). Its outputs are valid at
    /// `at`: the step's end when it took the whole step (`t + h`; `t` for a discrete
    /// component), earlier when it stopped within it.
    EndRequested { at: f64, reason: String },
}

/// A simulation component (plant, controller or source).
pub trait Component: Send {
    /// Receives every parameter and state start value; checks them. Called once, before
    /// [`Component::initialize`].
    fn set_parameters(&mut self, parameters: &Parameters) -> Result<(), ComponentError>;

    /// Values of the calculated parameters, valid after `set_parameters`.
    fn calculated_parameters(&self) -> Vec<(String, f64)> {
        Vec::new()
    }

    /// Enters the run at `t0` with the inputs' start values. A continuous component leaves
    /// its outputs at `t0`; a discrete one may leave them untouched, as this default does
    /// (its first `do_step` produces them).
    fn initialize(
        &mut self,
        _t0: f64,
        _inputs: &[f64],
        _outputs: &mut [f64],
    ) -> Result<(), ComponentError> {
        Ok(())
    }

    /// Advances over `[t, t + h)` with the inputs held; see
    /// [`crate::description::StepTiming`] for where the outputs sit in time. A component
    /// may ask to end the simulation ([`Stepped::EndRequested`]).
    fn do_step(
        &mut self,
        t: f64,
        h: f64,
        inputs: &[f64],
        outputs: &mut [f64],
    ) -> Result<Stepped, ComponentError>;

    /// Takes a new value of the tunable parameter `name` (SI) between two steps, after
    /// [`Component::initialize`]: the next `do_step` uses it, every state is kept. Only
    /// a variable the description marks [`crate::Variable::tunable`] is ever asked for;
    /// this default refuses, for a component that has none.
    fn set_tunable(&mut self, name: &str, _value: f64) -> Result<(), ComponentError> {
        Err(ComponentError::new(format!(
            "'{name}' is not a tunable parameter: this component takes no parameter during a run"
        )))
    }

    fn terminate(&mut self) -> Result<(), ComponentError> {
        Ok(())
    }
}

/// A component kind: its description and how to make one.
#[derive(Clone, Copy)]
pub struct Kind {
    pub name: &'static str,
    pub describe: fn() -> ModelDescription,
    pub instantiate: fn() -> Box<dyn Component>,
}

impl std::fmt::Debug for Kind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Kind({})", self.name)
    }
}
