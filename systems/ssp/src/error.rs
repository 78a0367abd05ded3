//! What can be wrong with an SSP, as one error type; [`SspError::into_config_error`]
//! turns it into the scenario layer's error, with file, line and column where it has a
//! place.

use std::io;
use std::path::{Path, PathBuf};

use scenario::{ConfigError, Origin, Sources};

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SspError {
    #[error("{}: cannot {action}: {source}", path.display())]
    Io {
        path: PathBuf,
        action: &'static str,
        source: io::Error,
    },
    #[error("{}: an SSP holds its system as SystemStructure.ssd, which it lacks", package.display())]
    NoSystemStructure { package: PathBuf },
    #[error("{}: not a readable SSP archive (a zip file): {why}", package.display())]
    NotAnArchive { package: PathBuf, why: String },
    /// `hint` says how to mend it (the variable that moves the cache).
    #[error(
        "the SSP cache {} is not a private folder of this user's: {why} ({hint})",
        path.display()
    )]
    CacheNotPrivate {
        path: PathBuf,
        why: String,
        hint: String,
    },
    /// A file that is not well-formed XML.
    #[error("{}: not well-formed XML: {why}", file.display())]
    Xml { file: PathBuf, why: String },
    /// Something at a place of a file read (its index in the sources): a missing or
    /// wrong attribute, an element not supported, a name that resolves to nothing.
    #[error("{message}")]
    At { at: Origin, message: String },
    /// A system that cannot be written as a package.
    #[error("cannot write the SSP: {why}")]
    Write { why: String },
}

impl SspError {
    pub fn io(path: &Path, action: &'static str, source: io::Error) -> Self {
        SspError::Io {
            path: path.to_path_buf(),
            action,
            source,
        }
    }

    pub fn at(at: Origin, message: impl Into<String>) -> Self {
        SspError::At {
            at,
            message: message.into(),
        }
    }

    pub fn into_config_error(self, sources: &Sources) -> ConfigError {
        match self {
            SspError::At { at, message } => sources.error(at, "", message),
            other => ConfigError::new(None, "", other.to_string()),
        }
    }
}
