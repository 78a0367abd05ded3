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
}

impl Outcome {
    pub fn failed(&self) -> bool {
        self.status == Status::Fail
    }
}

/// Whether any verdict failed.
pub fn any_failed(outcomes: &[Outcome]) -> bool {
    outcomes.iter().any(Outcome::failed)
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
                o.status.as_str().to_string(),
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
    out.push_str(&format!(
        "verdicts   {passed} passed, {failed} failed, {skipped} not evaluated\n"
    ));
    for o in outcomes.iter().filter(|o| o.status != Status::Pass) {
        out.push_str(&format!("  {}: {}\n", o.name, o.message));
    }
    out
}
