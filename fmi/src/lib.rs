//! Import of FMI 2.0 and FMI 3.0 **Co-Simulation** and **Model Exchange** FMUs on linux
//! x86_64.
//!
//! An FMU is a zip archive with a `modelDescription.xml` and a shared library per
//! platform. This crate unpacks it, reads the description into Rust types, loads the
//! library and drives it through its C API, checking every status. It knows nothing of
//! the bench: an adapter above it turns an [`Instance`] into a bench component.
//!
//! # Use
//!
//! ```no_run
//! use fmi::{Experiment, Fmu};
//!
//! # fn main() -> Result<(), fmi::FmuError> {
//! let fmu = Fmu::unpack("BouncingBall.fmu")?;          // private folder, removed on drop
//! let description = fmu.description();                 // variables, units, experiment
//! let Some(h) = description.variable("h") else { return Ok(()) };
//! let mut instance = fmu.instantiate("ball", |message| eprintln!("{message}"))?;
//!
//! let experiment = Experiment::from_default(&description.default_experiment);
//! // parameters and start values: `instance.set_f64(..)` here
//! instance.enter_initialization_mode(&experiment)?;
//! instance.exit_initialization_mode()?;
//! let (t0, step) = (experiment.start_time, 0.01);
//! for k in 0..300 {
//!     let t = t0 + k as f64 * step;                       // from a counter, never summed
//!     // inputs at t: `instance.set_f64(..)`
//!     instance.do_step(t, t0 + (k + 1) as f64 * step - t)?;
//!     let _height = instance.get_f64(h)?;                 // outputs at t + h
//! }
//! instance.terminate()?;
//! # Ok(())
//! # }                                                    // drop: freeInstance
//! ```
//!
//! # Lifecycle
//!
//! | this crate | FMI 2 | FMI 3 |
//! |---|---|---|
//! | [`Fmu::instantiate`] | `fmi2Instantiate(fmi2CoSimulation, guid, file:// URI of resources)` | `fmi3InstantiateCoSimulation(token, resources path + "/", no event mode, no early return)` |
//! | `set_*` in [`InstanceState::Instantiated`] | parameters, start values (initial exact/approx), inputs | same |
//! | [`Instance::enter_initialization_mode`] | `fmi2SetupExperiment` + `fmi2EnterInitializationMode` | `fmi3EnterInitializationMode(tolerance, start, stop)` |
//! | [`Instance::exit_initialization_mode`] | `fmi2ExitInitializationMode` | `fmi3ExitInitializationMode` |
//! | inputs at `t_k`, [`Instance::do_step`]`(t_k, h)`, outputs read after it | `fmi2DoStep(t, h, fmi2True)` | `fmi3DoStep(t, h, true, …)`, its flags in [`StepOutcome`] |
//! | [`Instance::terminate`] | `fmi2Terminate` | `fmi3Terminate` |
//! | drop | `fmi2FreeInstance` (not after Fatal) | `fmi3FreeInstance` (not after Fatal) |
//!
//! Model Exchange ([`Fmu::instantiate_model_exchange`]): the same instantiation and
//! initialisation, after which the instance is in Event Mode; the caller integrates
//! (a solver is not this crate's business) with [`Instance::update_discrete_states`],
//! [`Instance::enter_continuous_time_mode`], [`Instance::set_time`],
//! [`Instance::set_continuous_states`], [`Instance::get_derivatives`],
//! [`Instance::get_event_indicators`], [`Instance::completed_integrator_step`] and
//! [`Instance::enter_event_mode`], each checked against the Model Exchange state machine.
//!
//! Calls the standard forbids in a state (a `do_step` before initialisation, setting an
//! output, anything after Fatal) are refused with an [`FmuError`] before they reach the
//! FMU. OK and Warning succeed (a Warning is also logged under [`IMPORTER_CATEGORY`]);
//! Discard, Error and Fatal become [`FmuError::Call`] with the function, status, time and
//! the FMU's last error message.
//!
//! Values: typed getters and setters by value reference for every scalar type
//! ([`Instance::get_float64`], [`Instance::set_int64`] …), and for signals
//! [`Instance::get_f64`] / [`Instance::set_f64`], which convert only where `f64` is
//! exact (an Int64 beyond ±2^53 is refused, not rounded).
//!
//! # Not supported (yet)
//!
//! Scheduled Execution; an FMU whose Model Exchange and Co-Simulation interfaces name
//! different binaries (it is run through one); arrays as signals (they are parsed and
//! flagged by [`Variable::is_array`]); clocks; FMI 3 event mode, early return and
//! intermediate update; Configuration Mode (structural parameters); FMU state
//! get/set/serialise; directional derivatives; FMI 2 input derivatives and asynchronous
//! steps; `fmi*Reset`; `fmi*SetDebugLogging` categories (logging is simply on); FMI 3
//! `<Alias>` names; platforms other than linux x86_64; FMI 1.0.

mod archive;
mod attributes;
mod binary;
mod description;
mod elf;
mod error;
mod fmi2;
mod fmi3;
mod instance;
mod logger;
mod state;
mod symbols;
mod value;

pub use archive::{Fmu, UnpackOptions};
pub use description::{
    BaseUnit, Causality, CoSimulation, DefaultExperiment, Dimension, DisplayUnit, EnumerationItem,
    FmiVersion, Initial, LogCategory, ModelDescription, ModelExchange, TypeDefinition, Unit,
    Variability, Variable, VariableType,
};
pub use error::{FmuError, ShapeError, Status};
pub use instance::{
    DiscreteStatesUpdate, Experiment, Instance, IntegratorStep, Interface, StepOutcome,
};
pub use logger::{LogCallback, LogMessage, IMPORTER_CATEGORY};
pub use state::InstanceState;
pub use value::Value;
