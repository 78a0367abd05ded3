//! Any component kind of the bench as an FMI Co-Simulation FMU, FMI 2.0 or 3.0.
//!
//! One crate, two sides of one contract:
//!
//! * **packaging** ([`package`]: [`xml`], [`units`]), used by `orchestrator export-fmu`:
//!   the kind's model description becomes `modelDescription.xml`, the settings fixed at
//!   export go into `resources/simbench.toml` ([`settings`]), and the shared library built
//!   from this crate goes into `binaries/`, all zipped deterministically;
//! * **runtime** (this crate built as a `cdylib`, `libsimbench_fmu.so`): [`fmi2`] and
//!   [`fmi3`] put any [`cosim::Component`] behind the FMI C API. [`instance`] is the safe
//!   state machine between the two C APIs and the component; only those two modules touch
//!   raw pointers.
//!
//! Both sides derive the FMU's variables from the same [`layout`], so a value reference
//! means the same variable in the XML and in the library.
//!
//! The semantics are the bench's (docs/MODELS.md, section 2): one bench step is one
//! `doStep(t, h)`. A discrete component (controller, source) computes its outputs from
//! the inputs at `t` and holds them over `[t, t+h)`; they are what `doStep(t, h)` leaves.
//! A continuous one (plant) integrates over `[t, t+h)` with the inputs held and leaves
//! its outputs at `t + h`. After exiting initialisation the outputs are those of
//! `initialize` at `t_0`.

mod ffi;
pub mod fmi2;
pub mod fmi3;
pub mod instance;
pub mod layout;
pub mod number;
pub mod package;
pub mod settings;
pub mod units;
pub mod xml;

/// The FMI version of an FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiVersion {
    V2,
    V3,
}

impl FmiVersion {
    /// The `fmiVersion` attribute.
    pub fn as_str(self) -> &'static str {
        match self {
            FmiVersion::V2 => "2.0",
            FmiVersion::V3 => "3.0",
        }
    }

    /// The folder under `binaries/` for 64-bit Linux.
    pub fn platform(self) -> &'static str {
        match self {
            FmiVersion::V2 => "linux64",
            FmiVersion::V3 => "x86_64-linux",
        }
    }
}

/// File name of the shared library cargo builds from this crate.
pub const LIBRARY_FILE: &str = "libsimbench_fmu.so";

#[cfg(test)]
mod tests;

/// The kinds this library can run: every built-in model of `plant` and `controllers`
/// (the orchestrator registers the same, so that what it exports the library knows).
pub fn builtin_kinds() -> Vec<cosim::Kind> {
    let mut models = plant::kinds();
    models.extend(controllers::kinds());
    models
}

/// Registers the built-in kinds once, as the orchestrator does at its start: exporting
/// reads a kind's settings through the registry.
#[cfg(test)]
pub(crate) fn register_builtin_kinds() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let builtin = scenario::kinds::builtin::BuiltinKinds::new(builtin_kinds());
        scenario::kinds::register(std::sync::Arc::new(builtin));
    });
}
