//! What a verdict is, once its `[verdicts.<name>]` table is read (by `crate::verdicts`):
//! its check ([`checks`], one type each), what it samples and its window and bounds
//! ([`spec`]), ready to evaluate.

pub mod checks;
pub mod spec;

use checks::Check;
use spec::{Condition, DisplayUnit, Quantity};

/// One verdict of a scenario, ready to evaluate.
#[derive(Debug, Clone)]
pub struct VerdictSpec {
    /// The key of its table: `[verdicts.<name>]`.
    pub name: String,
    pub description: Option<String>,
    /// `expect = "fail"`: the verdict fails by design, for this reason; `None`: it is
    /// expected to pass.
    pub expect_failure: Option<String>,
    pub check: Box<dyn Check>,
    /// What is sampled (every check but `sequence`).
    pub quantity: Option<Quantity>,
    /// Window start and end [s]; `None`: the run's start, the run's end.
    pub from: Option<f64>,
    pub until: Option<f64>,
    /// Only the samples where this holds count.
    pub when: Option<Condition>,
    /// Bounds of the statistic, SI; neither: a measurement, shown and never failing.
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// The statistic's SI unit.
    pub unit: String,
    /// How the statistic and its bounds are shown.
    pub display: DisplayUnit,
    /// The run's step [s] (windows of `n` steps are `n·h` long).
    pub step_size: f64,
}

impl VerdictSpec {
    /// The last time whose sample the verdict needs, `None` for the run's end.
    pub fn needs_until(&self) -> Option<f64> {
        self.check.needs_until(self.until)
    }

    /// `≤ 10 deg`, `≥ 0.8 s`, `in [−1, 1] km/h`, or empty for a measurement.
    pub fn limit_text(&self) -> String {
        let show = |x: f64| self.display.show(x);
        match (self.check.band(), self.min, self.max) {
            (Some((lower, upper)), _, _) => self.display.band(lower, upper),
            (_, Some(lo), Some(hi)) => self.display.band(lo, hi),
            (_, Some(lo), None) => format!(">= {}", show(lo)),
            (_, None, Some(hi)) => format!("<= {}", show(hi)),
            (_, None, None) => String::new(),
        }
    }

    /// Whether the statistic has a bound (else the verdict is a measurement).
    pub fn is_bounded(&self) -> bool {
        self.min.is_some() || self.max.is_some() || self.check.band().is_some()
    }
}
