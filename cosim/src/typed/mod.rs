//! Typed built-in models. A model declares its parameters, inputs and outputs as Rust
//! types, is constructed from parameters already checked and converted, reads its inputs
//! and returns its outputs by name; [`Adapter`] turns it into the dynamic
//! [`crate::Component`] that hosts and the transport speak (`f64` slices in description
//! order), and generates its description from the types.
//!
//! * [`params`]: a parameter set, [`crate::parameters!`]; each field read once, checked,
//!   typed (`Option<f64>` for an optional number, an enum for a choice, a curve for a table).
//! * [`ports`]: inputs, outputs and calculated parameters, [`crate::ports!`]; structs of
//!   `f64` whose field order is the wire order.
//! * [`choice`]: the words of a choice parameter as an enum, [`crate::choice!`].
//! * [`model`]: the [`Model`] trait and its description.
//! * [`adapter`]: [`Adapter`], the component on top of a model, and the [`crate::Kind`]
//!   of a model.
//!
//! The dynamic [`crate::Component`] stays the base: a component whose variables are known
//! only at run time (an FMU, a component in another language) implements it directly.

pub mod adapter;
pub mod choice;
pub mod model;
pub mod params;
pub mod ports;

pub use adapter::{kind, Adapter};
pub use choice::Choice;
pub use model::{describe, Model};
pub use params::{Param, ParameterSet};
pub use ports::{Port, PortValue, Ports};
