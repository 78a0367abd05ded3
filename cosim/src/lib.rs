//! The bench's shared contract.
//!
//! * [`description`], [`values`], [`component`] and [`units`]: the FMU-style component API.
//!   A component implementation depends on these only; it knows nothing about processes
//!   or shared memory.
//! * [`transport`]: the fixed-layout samples and the iceoryx2 ports through which the
//!   orchestrator drives a component living in another process, both sides of the
//!   protocol in one place.

pub mod component;
pub mod description;
pub mod transport;
pub mod units;
pub mod values;

pub use component::{Component, ComponentError, Kind};
pub use description::{Causality, ModelDescription, Role, StepTiming, Variable, VariableType};
pub use values::{Parameters, Table, Value};
