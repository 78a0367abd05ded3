//! The standard's state machines for Co-Simulation and Model Exchange instances: their
//! states, which calls each allows, and which variables may be set in each.
//!
//! FMI 2 Co-Simulation and FMI 3 Co-Simulation without event mode have the same machine,
//! and FMI 2 and FMI 3 Model Exchange the same one (Event Mode, Continuous-Time Mode), so
//! one set of rules serves both versions. The instance checks them before every call, because
//! an FMU that sees a forbidden call may answer Error, which ends the instance.

use std::fmt;

use crate::attributes::{Causality, Initial, Variability};

/// Where an instance is in the standard's state machine (Co-Simulation: FMI 2, and FMI 3
/// without event mode, which here are the same; Model Exchange: FMI 2 and FMI 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InstanceState {
    /// After instantiation: parameters and start values may be set.
    Instantiated,
    /// Between enter and exit initialisation mode.
    InitializationMode,
    /// Initialised: `do_step`, inputs and tunable parameters.
    StepMode,
    /// `doStep` returned Discard: values may be read, then the instance terminated.
    StepDiscarded,
    /// Model Exchange: events are handled (discrete states updated); inputs, tunable
    /// parameters may be set.
    EventMode,
    /// Model Exchange: time and continuous states are set, derivatives and event
    /// indicators read; continuous inputs may be set.
    ContinuousTimeMode,
    /// After `terminate`: values may be read.
    Terminated,
    /// A call returned Error: values may be read for diagnostics only; then drop it.
    Error,
    /// A call (of this or another instance of the FMU) returned Fatal: no call at all.
    Fatal,
}

impl fmt::Display for InstanceState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            InstanceState::Instantiated => "Instantiated",
            InstanceState::InitializationMode => "Initialization Mode",
            InstanceState::StepMode => "Step Mode",
            InstanceState::StepDiscarded => "Step Discarded",
            InstanceState::EventMode => "Event Mode",
            InstanceState::ContinuousTimeMode => "Continuous-Time Mode",
            InstanceState::Terminated => "Terminated",
            InstanceState::Error => "Error",
            InstanceState::Fatal => "Fatal",
        })
    }
}

/// Where values may be read (in Error for diagnostics only).
pub(crate) const READABLE: &[InstanceState] = &[
    InstanceState::InitializationMode,
    InstanceState::StepMode,
    InstanceState::StepDiscarded,
    InstanceState::EventMode,
    InstanceState::ContinuousTimeMode,
    InstanceState::Terminated,
    InstanceState::Error,
];

/// Where values may be set (which ones: [`settable`]).
pub(crate) const WRITABLE: &[InstanceState] = &[
    InstanceState::Instantiated,
    InstanceState::InitializationMode,
    InstanceState::StepMode,
    InstanceState::EventMode,
    InstanceState::ContinuousTimeMode,
];

/// Whether a variable of these attributes may be set in `state`, or why not (FMI 2
/// section 4.2.4, FMI 3 section 4.2: before initialisation those with initial exact or
/// approx, during it those with initial exact, while stepping and in Event Mode tunable
/// parameters and inputs, in Continuous-Time Mode continuous inputs; inputs always before).
pub(crate) fn settable(
    causality: Causality,
    variability: Variability,
    initial: Option<Initial>,
    state: InstanceState,
) -> Result<(), &'static str> {
    if variability == Variability::Constant {
        return Err("it is a constant");
    }
    match causality {
        Causality::Independent => return Err("it is the independent variable"),
        Causality::StructuralParameter => {
            return Err(
                "structural parameters are set in Configuration Mode, which is not supported",
            )
        }
        _ => {}
    }
    let is_input = causality == Causality::Input;
    match state {
        InstanceState::Instantiated => {
            if is_input || matches!(initial, Some(Initial::Exact | Initial::Approx)) {
                Ok(())
            } else {
                Err("before initialisation only inputs and variables with initial exact or approx can be set")
            }
        }
        InstanceState::InitializationMode => {
            if is_input || initial == Some(Initial::Exact) {
                Ok(())
            } else {
                Err("in initialisation mode only inputs and variables with initial exact can be set")
            }
        }
        InstanceState::ContinuousTimeMode => {
            if is_input && variability == Variability::Continuous {
                Ok(())
            } else {
                Err("in Continuous-Time Mode only continuous inputs can be set (discrete ones in Event Mode)")
            }
        }
        InstanceState::StepMode | InstanceState::EventMode => {
            let tunable_parameter =
                causality == Causality::Parameter && variability == Variability::Tunable;
            if is_input || tunable_parameter {
                Ok(())
            } else {
                Err("while stepping only inputs and tunable parameters can be set")
            }
        }
        // No variable at all: the call's own state check says so.
        _ => Err("nothing can be set in this state"),
    }
}
