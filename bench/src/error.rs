//! Why a benchmark stopped.

/// Why a benchmark stopped.
#[derive(Debug)]
pub enum BenchError {
    /// A scenario to measure is wrong.
    Config(scenario::ConfigErrors),
    /// A variant failed to run.
    Variant { name: String, message: String },
    /// The scratch folder cannot be written.
    Io(std::io::Error),
}

impl std::fmt::Display for BenchError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BenchError::Config(errors) => errors.fmt(f),
            BenchError::Variant { name, message } => write!(f, "{name}: {message}"),
            BenchError::Io(e) => write!(f, "cannot write the bench's scratch files: {e}"),
        }
    }
}

impl std::error::Error for BenchError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            BenchError::Io(e) => Some(e),
            _ => None,
        }
    }
}
