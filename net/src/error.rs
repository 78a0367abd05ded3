use transport::integrity::IntegrityError;

/// What went wrong on a link between two machines.
#[derive(Debug, thiserror::Error)]
pub enum NetError {
    /// zenoh refused a setting, a session, a publisher or a subscriber.
    #[error("zenoh: {what}: {why}")]
    Zenoh { what: String, why: String },
    /// A TLS file named in the config cannot be used.
    #[error("TLS file {path}: {why}")]
    TlsFile {
        path: std::path::PathBuf,
        why: String,
    },
    /// A payload is not a sample of the kind expected.
    #[error("a {kind} payload of {len} bytes is not one: {why}")]
    Malformed {
        kind: &'static str,
        len: usize,
        why: String,
    },
    /// A payload fails its end-to-end check.
    #[error("a {kind} sample fails its check: {source}")]
    Integrity {
        kind: &'static str,
        source: IntegrityError,
    },
}

impl NetError {
    pub(crate) fn zenoh(what: impl Into<String>, why: impl std::fmt::Display) -> NetError {
        NetError::Zenoh {
            what: what.into(),
            why: why.to_string(),
        }
    }
}
