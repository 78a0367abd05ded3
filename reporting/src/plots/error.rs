//! Why no figure was made: one error for the plots, below every file that makes them.

/// Why no figure was made: bad input (exit code 2) or a file that cannot be written (3).
#[derive(Debug, Clone, PartialEq)]
pub struct PlotError {
    pub output: bool,
    pub message: String,
}

impl PlotError {
    pub fn input(message: impl Into<String>) -> Self {
        PlotError {
            output: false,
            message: message.into(),
        }
    }

    pub fn output(message: impl Into<String>) -> Self {
        PlotError {
            output: true,
            message: message.into(),
        }
    }
}

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for PlotError {}
