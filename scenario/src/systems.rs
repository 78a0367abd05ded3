//! System descriptions of other tools as plug-ins: a [`SystemFormat`] reads a file (an
//! SSP package) into the same tree a TOML config becomes — components, connections,
//! `[run]` defaults — with every value's origin in the file it came from, so that
//! validation, `--set` and the messages work as for TOML. A config names one with
//! `system = "x.ssp"` (the lowest layer, below `extends`), or the command line names it
//! alone (`orchestrator run x.ssp`). The binary registers the formats once
//! ([`register`]); the scenario layer names none.

use std::path::Path;
use std::sync::{Arc, RwLock};

use crate::document::{Sources, Table};
use crate::error::ConfigError;

/// What reads one format of system description.
pub trait SystemFormat: Send + Sync {
    /// The format as messages name it (`SSP`).
    fn name(&self) -> &str;

    /// What its files are, for messages (`an .ssp package, or a folder holding
    /// SystemStructure.ssd`).
    fn files(&self) -> &str;

    /// Whether `path` is this format's (by its name or what it is: `x.ssp`, a folder
    /// with `SystemStructure.ssd`), told without reading it.
    fn claims(&self, path: &Path) -> bool;

    /// The system at `path` as a config tree; the files it reads are added to `sources`
    /// (their text, for locations and the config hash).
    fn read(&self, path: &Path, sources: &mut Sources) -> Result<Table, ConfigError>;
}

static FORMATS: RwLock<Vec<Arc<dyn SystemFormat>>> = RwLock::new(Vec::new());

/// Makes `format` known to every load of this process.
pub fn register(format: Arc<dyn SystemFormat>) {
    FORMATS
        .write()
        .unwrap_or_else(|e| e.into_inner())
        .push(format);
    crate::document::install_system_reader(read);
}

/// The document's [`crate::document::SystemReader`]: the format that claims `path` reads
/// it; with `required`, a path no format claims is an error listing the formats.
fn read(path: &Path, sources: &mut Sources, required: bool) -> Result<Option<Table>, ConfigError> {
    match claiming(path) {
        Some(format) => format.read(path, sources).map(Some),
        None if required => Err(ConfigError::new(
            None,
            "",
            format!(
                "'{}' is not a system description this build reads ({})",
                path.display(),
                known().join("; ")
            ),
        )),
        None => Ok(None),
    }
}

/// The format that claims `path`, if one does.
pub fn claiming(path: &Path) -> Option<Arc<dyn SystemFormat>> {
    FORMATS
        .read()
        .unwrap_or_else(|e| e.into_inner())
        .iter()
        .find(|f| f.claims(path))
        .cloned()
}

/// The registered formats as messages list them (`SSP: an .ssp package, …`).
pub fn known() -> Vec<String> {
    FORMATS
        .read()
        .unwrap_or_else(|e| e.into_inner())
        .iter()
        .map(|f| format!("{}: {}", f.name(), f.files()))
        .collect()
}
