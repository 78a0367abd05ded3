//! The typed model: what a built-in plant, controller or source implements. Its
//! parameters, inputs and outputs are Rust types; [`describe`] lists their variables.
//! [`crate::typed::kind`] registers it, hosted through [`crate::typed::Adapter`].

use crate::description::{ModelDescription, Role, StepTiming};
use crate::error::ComponentError;
use crate::typed::params::ParameterSet;
use crate::typed::ports::Ports;
use crate::values::Parameters;

/// A model with typed ports. It exists only configured: [`Model::new`] takes parameters
/// already read and checked, and refuses those it cannot work with.
pub trait Model: Sized + Send + 'static {
    /// The kind's name, as configs write it.
    const NAME: &'static str;
    const ROLE: Role;
    const TIMING: StepTiming;
    /// One line for `orchestrator describe`.
    const SUMMARY: &'static str;

    type Params: ParameterSet;
    /// Design results reported after set-up; `()` for none.
    type Calculated: Ports + Default;
    /// `()` for none.
    type Inputs: Ports;
    type Outputs: Ports;

    fn new(params: Self::Params) -> Result<Self, ComponentError>;

    /// [`Model::new`] from the parameters as a host gives them.
    fn from_parameters(parameters: &Parameters) -> Result<Self, ComponentError> {
        Self::new(Self::Params::from_parameters(parameters)?)
    }

    fn calculated(&self) -> Self::Calculated {
        Self::Calculated::default()
    }

    /// Takes new parameters between steps, keeping its state: `params` are the ones it
    /// was made with but for a tunable one ([`crate::typed::Param::tunable`]), read and
    /// checked again. A model that marks a parameter tunable implements this; the default
    /// refuses (the adapter never asks a model that marks none).
    fn retune(&mut self, params: Self::Params) -> Result<(), ComponentError> {
        let _ = params;
        Err(ComponentError::new(format!(
            "{} takes no parameter during a run",
            Self::NAME
        )))
    }

    /// Enters the run at `t0` with the inputs' start values. A continuous model returns
    /// its outputs at `t0`; a discrete one returns `None`, as this default does (its first
    /// step produces them).
    fn initialize(
        &mut self,
        _t0: f64,
        _inputs: Self::Inputs,
    ) -> Result<Option<Self::Outputs>, ComponentError> {
        Ok(None)
    }

    /// Advances over `[t, t + h)` with the inputs held; see [`StepTiming`] for where the
    /// outputs sit in time.
    fn step(
        &mut self,
        t: f64,
        h: f64,
        inputs: Self::Inputs,
    ) -> Result<Self::Outputs, ComponentError>;
}

/// The description of `M`: parameters, calculated parameters, inputs, outputs, each in
/// the order of its struct's fields.
pub fn describe<M: Model>() -> ModelDescription {
    let mut variables = M::Params::variables();
    variables.extend(M::Calculated::variables());
    variables.extend(M::Inputs::variables());
    variables.extend(M::Outputs::variables());
    ModelDescription {
        kind: M::NAME.into(),
        role: M::ROLE,
        timing: M::TIMING,
        summary: M::SUMMARY.into(),
        variables,
    }
}
