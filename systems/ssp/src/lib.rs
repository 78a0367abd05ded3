//! SSP (System Structure and Parameterization, Modelica Association, 1.0 and 2.0) as a
//! system format of the bench: an `.ssp` package, or a folder holding
//! `SystemStructure.ssd`, read as the config tree a TOML scenario becomes.
//!
//! * **Components**: every `<ssd:Component>` of type FMU, nested systems flattened, named
//!   by their path below the top system (`SuT.mass`); `implementation="ModelExchange"`
//!   chooses the FMU's Model Exchange interface.
//! * **Connections**: traced through system connectors to the output that feeds each
//!   input; `ssc:LinearTransformation` and suppressed unit conversions become the
//!   connection's linear map (in SI, see [`flatten`]), the integer and boolean mappings
//!   its table of values.
//! * **Parameters**: `ssd:ParameterBindings` with inline or file `ssv:ParameterSet`s,
//!   `prefix`, and `ssm:ParameterMapping`s (inline or file, with linear and mapping
//!   transformations), as the FMUs' start values; each value remembers its file and line.
//! * **Experiment**: `DefaultExperiment` start and stop, the step of OMSimulator's
//!   `FixedStepMaster` annotation or OSP's `osp:FixedStepAlgorithm`: defaults a
//!   scenario over the system may change.
//!
//! [`write`] goes the other way: a system of FMUs as an SSP 1.0 package.
//!
//! Not supported, refused by name: signal dictionaries, components that are neither
//! FMUs nor CSV tables (`text/csv`, played by the `replay` kind),
//! an enumeration mapping on a connection whose connectors have no `<ssd:Enumerations>`
//! type (its names would have no integers), files inside an FMU
//! (`sourceBase="component"`). Annotations of other tools are noted as not used.

mod error;
pub mod flatten;
mod package;
mod parameters;
mod ssd;
mod table;
mod transformation;
pub mod write;
mod xml;

use std::path::Path;

use scenario::systems::SystemFormat;
use scenario::{ConfigError, Sources, Table};

pub use error::SspError;
pub use package::{is_ssp, CACHE_ENV};

/// The SSP format, for [`scenario::systems::register`].
pub struct Ssp;

impl SystemFormat for Ssp {
    fn name(&self) -> &str {
        "SSP"
    }

    fn files(&self) -> &str {
        "an .ssp package, a folder holding SystemStructure.ssd, or an .ssd file"
    }

    fn claims(&self, path: &Path) -> bool {
        package::is_ssp(path)
    }

    fn read(&self, path: &Path, sources: &mut Sources) -> Result<Table, ConfigError> {
        read(path, sources).map_err(|e| e.into_config_error(sources))
    }
}

/// The system at `path` as a config tree, its files added to `sources`.
pub fn read(path: &Path, sources: &mut Sources) -> Result<Table, SspError> {
    let package = package::open(path)?;
    let ssd = ssd::read(&package.root, &package.ssd, sources)?;
    for (at, message) in &ssd.notes {
        sources.note(*at, message.clone());
    }
    let flat = flatten::flatten(&ssd)?;
    for (at, message) in &flat.notes {
        sources.note(*at, message.clone());
    }
    Ok(table::to_table(&ssd, &flat))
}
