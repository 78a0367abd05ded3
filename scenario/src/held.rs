//! What an override is, as the scenario holds it and `overrides.csv` records it: the
//! data of [`crate::overrides`], apart from its checks, so that the scenario's model can
//! hold overrides without depending on the checks that take the model.

/// Who set the overrides of the scenario's `[[overrides]]`.
pub const BY_SCENARIO: &str = "scenario";

/// The header of `overrides.csv`.
pub const CSV_HEADER: &str = "step,time,signal,value,who";

/// The `value` column of a release.
pub const RELEASE: &str = "release";

/// Which variable of a component an override holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Port {
    /// Its input `i` (description order): the value the component is stepped with.
    Input(usize),
    /// Its output `i`: the value its readers and the log see.
    Output(usize),
    /// Its tunable parameter `i` (description order among the tunable ones): set on the
    /// component before its step; a release sets it back to its value before the first
    /// override.
    Parameter(usize),
}

/// The variable an override holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Target {
    pub component: usize,
    pub port: Port,
}

/// One override: from step `step` on, `signal` is held at `value` (`None`: released).
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    pub step: u64,
    pub signal: String,
    pub target: Target,
    pub value: Option<f64>,
    /// Who asked: `scenario`, `file`, `web`, … (one word, written to `overrides.csv`).
    pub who: String,
}

impl Override {
    /// Its line in `overrides.csv` (no newline), at `time`, the run's grid time of its
    /// step. The value is written in the shortest form that reads back to the same number.
    pub fn csv_line(&self, time: f64) -> String {
        let value = self
            .value
            .map_or_else(|| RELEASE.to_string(), |v| format!("{v:?}"));
        format!(
            "{},{},{},{value},{}",
            self.step,
            cosim::display::time_text(time),
            self.signal,
            self.who
        )
    }
}
