//! The bench's component API: what a model or controller implements, and nothing about
//! processes, shared memory or configs.
//!
//! * [`description`], [`values`], [`component`] and [`units`]: the FMU-style component API.
//!   A component implementation depends on these only; it knows nothing about processes
//!   or shared memory.
//! * [`data_file`]: the checks and bounded reads of the data files a config names.
//! * [`typed`]: built-in models with typed parameters and ports, adapted to
//!   [`Component`].

pub mod base_units;
pub mod component;
pub mod data_file;
pub mod description;
pub mod display;
pub mod error;
pub mod typed;
pub mod units;
pub mod values;

pub use component::{Component, Kind, Stepped};
pub use description::{
    Causality, ModelDescription, Role, StepTiming, UnitProblem, Variable, VariableType,
};
pub use error::ComponentError;
pub use values::{Parameters, Table, Value};
