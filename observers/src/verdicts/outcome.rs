//! What a verdict gave: its status, value and message, as `summary.json` holds them and
//! as the terminal shows them.

use serde::{Deserialize, Serialize};

/// How a verdict ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    Pass,
    Fail,
    /// The run stopped (or ends) before the data the verdict needs.
    NotEvaluated,
    /// A verdict without bounds: its value is recorded, it never fails.
    Measured,
}

impl Status {
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Pass => "pass",
            Status::Fail => "FAIL",
            Status::NotEvaluated => "not evaluated",
            Status::Measured => "measured",
        }
    }
}

/// What the scenario expects of a verdict: to pass (the default), or to fail by design
/// (`expect = "fail"` with its reason).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Expect {
    #[default]
    Pass,
    Fail,
}

fn yes() -> bool {
    true
}

/// One verdict's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    pub name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    pub check: String,
    /// What was sampled (`plant.beta`; empty for a sequence).
    pub signal: String,
    pub status: Status,
    /// The statistic, SI (none when it could not be computed).
    pub value: Option<f64>,
    /// Its SI unit.
    pub unit: String,
    /// The statistic as shown (`16.26 deg`).
    pub shown: String,
    /// When the statistic was attained (the extreme, the event, the crossing), if it has
    /// a time.
    pub time: Option<f64>,
    /// Bounds, SI.
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// The bounds as shown (`<= 10 deg`).
    pub limit: String,
    /// One sentence: what was found, and why it passes or fails.
    pub message: String,
    /// What the scenario expects of it.
    #[serde(default)]
    pub expect: Expect,
    /// Why it is expected to fail (with `expect = "fail"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Whether it ended as expected: false for an unexpected failure or an unexpected
    /// pass (a verdict not evaluated is neither).
    #[serde(default = "yes")]
    pub as_expected: bool,
}

impl Outcome {
    /// Whether the statistic was outside its bounds (expected or not).
    pub fn failed(&self) -> bool {
        self.status == Status::Fail
    }

    /// Failed, as the scenario expects (by design).
    pub fn expected_failure(&self) -> bool {
        self.failed() && self.expect == Expect::Fail
    }

    /// Passed (or was measured) where the scenario expects it to fail.
    pub fn unexpected_pass(&self) -> bool {
        self.expect == Expect::Fail && matches!(self.status, Status::Pass | Status::Measured)
    }

    /// Failed though expected to pass.
    pub fn unexpected_failure(&self) -> bool {
        self.failed() && self.expect == Expect::Pass
    }

    /// Whether it counts against the run: an unexpected failure or an unexpected pass.
    pub fn counts_as_failed(&self) -> bool {
        self.unexpected_failure() || self.unexpected_pass()
    }

    /// Sets what the scenario expects, and whether the outcome is as expected.
    pub fn expecting(mut self, failure_reason: Option<&str>) -> Outcome {
        self.expect = match failure_reason {
            Some(_) => Expect::Fail,
            None => Expect::Pass,
        };
        self.reason = failure_reason.map(str::to_string);
        self.as_expected = !self.counts_as_failed();
        self
    }

    /// The result as the tables show it: `pass`, `FAIL`, `fail (expected: <reason>)`,
    /// `PASS (expected to fail)`.
    pub fn result_text(&self) -> String {
        if self.expected_failure() {
            format!("fail (expected: {})", self.reason.as_deref().unwrap_or(""))
        } else if self.unexpected_pass() {
            "PASS (expected to fail)".to_string()
        } else {
            self.status.as_str().to_string()
        }
    }
}

/// Whether any verdict counts against the run (failed unexpectedly, or passed where it
/// was expected to fail).
pub fn any_failed(outcomes: &[Outcome]) -> bool {
    outcomes.iter().any(Outcome::counts_as_failed)
}

/// The verdicts as a table for the terminal, one line each, then the failures' messages.
pub fn table(outcomes: &[Outcome]) -> String {
    if outcomes.is_empty() {
        return String::new();
    }
    let rows: Vec<[String; 5]> = outcomes
        .iter()
        .map(|o| {
            [
                o.name.clone(),
                o.check.clone(),
                if o.shown.is_empty() {
                    "-".into()
                } else {
                    o.shown.clone()
                },
                o.limit.clone(),
                o.result_text(),
            ]
        })
        .collect();
    let header = ["verdict", "check", "value", "limit", "result"];
    let mut widths = header.map(str::len);
    for row in &rows {
        for (w, cell) in widths.iter_mut().zip(row) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let line = |cells: [&str; 5]| {
        let mut text = String::new();
        for (i, (cell, w)) in cells.iter().zip(widths).enumerate() {
            if i + 1 == cells.len() {
                text.push_str(cell);
            } else {
                text.push_str(&format!("{cell:<w$}  "));
            }
        }
        text.trim_end().to_string() + "\n"
    };
    let mut out = line(header);
    for row in &rows {
        out.push_str(&line([&row[0], &row[1], &row[2], &row[3], &row[4]]));
    }
    let passed = outcomes
        .iter()
        .filter(|o| matches!(o.status, Status::Pass | Status::Measured))
        .count();
    let failed = outcomes.iter().filter(|o| o.failed()).count();
    let skipped = outcomes.len() - passed - failed;
    let expected = outcomes.iter().filter(|o| o.expected_failure()).count();
    let unexpected = outcomes.iter().filter(|o| o.unexpected_pass()).count();
    // Said only when the scenario expects failures, so other tables read as before.
    let mut expectations = String::new();
    if expected > 0 {
        expectations.push_str(&format!(" ({expected} as expected)"));
    }
    if unexpected > 0 {
        expectations.push_str(&format!(", {unexpected} passed where expected to fail"));
    }
    out.push_str(&format!(
        "verdicts   {passed} passed, {failed} failed{expectations}, {skipped} not evaluated\n"
    ));
    for o in outcomes
        .iter()
        .filter(|o| o.status != Status::Pass || o.unexpected_pass())
    {
        out.push_str(&format!("  {}: {}\n", o.name, o.message));
    }
    out
}
