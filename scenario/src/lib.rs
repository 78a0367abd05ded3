//! Scenario configs: loading (TOML with `extends`), validation against the component
//! descriptions, and the resolved [`Scenario`] the master runs.
//!
//! Validation reports every mistake it finds, each with file, line, column and key,
//! before anything is started.

mod components;
mod context;
pub mod document;
pub mod error;
mod held;
mod host_spec;
mod hosts;
pub mod inputs_file;
pub mod kinds;
mod load;
mod model;
pub mod overrides;
pub mod params_file;
pub mod phase_plane;
pub mod plan;
pub mod run_folder;
mod run_settings;
pub mod sampling;
pub mod suggest;
pub mod sweep;
pub mod systems;
pub mod verdict;
mod verdicts;
mod wiring;

pub use components::LOCAL_HOST;
pub use context::{join, listed, Context};
pub use document::{Document, Entry, Item, Node, Origin, Replaced, Sources, Table};
pub use error::{ConfigError, ConfigErrors};
pub use hosts::LocatorError;
pub use load::{component_settings, RunFlags, SettingError};
pub use model::*;
pub use plan::{InputSource, Linear, Transform, ValueMap};
pub use run_settings::usable_cpus;
