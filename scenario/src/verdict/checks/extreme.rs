//! `min`, `max`, `abs_max`: the smallest value, the largest, the largest magnitude; over
//! a moving average of `average` (a duration) first, if given.

use std::collections::VecDeque;

use super::{
    at_time, keep_max, keep_min, Check, CheckKind, CheckTable, Extreme as Best, Found, Report,
    Sample, Statistic,
};
use cosim::display::time_text;
use crate::verdict::spec::MAX_BUFFERED_SAMPLES;

/// Which extreme.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Which {
    Min,
    Max,
    /// Of the magnitude.
    AbsMax,
}

impl Which {
    fn name(self) -> &'static str {
        match self {
            Which::Min => "min",
            Which::Max => "max",
            Which::AbsMax => "abs_max",
        }
    }
}

pub struct Kind(Which);

pub const MIN: Kind = Kind(Which::Min);
pub const MAX: Kind = Kind(Which::Max);
pub const ABS_MAX: Kind = Kind(Which::AbsMax);

impl CheckKind for Kind {
    fn name(&self) -> &'static str {
        self.0.name()
    }

    fn keys(&self) -> &'static [&'static str] {
        &[
            "signal",
            "reference",
            "from",
            "until",
            "average",
            "when",
            "min",
            "max",
        ]
    }

    fn quantities(&self) -> &'static [&'static str] {
        &["average"]
    }

    fn read(&self, table: &mut dyn CheckTable) -> Option<Box<dyn Check>> {
        let average = if table.has("average") {
            let n = table.steps("average")?;
            if n > 1 && table.has("when") {
                table.key_error(
                    "when",
                    "a moving average and a condition do not go together (the average needs consecutive samples)",
                );
            }
            n
        } else {
            1
        };
        Some(Box::new(Extreme {
            which: self.0,
            average,
        }))
    }
}

/// The extreme of the signal, over a moving average of `average` samples (1: none).
#[derive(Debug, Clone, PartialEq)]
pub struct Extreme {
    pub which: Which,
    pub average: usize,
}

impl Check for Extreme {
    fn name(&self) -> &'static str {
        self.which.name()
    }

    fn start(&self) -> Box<dyn Statistic> {
        Box::new(State {
            check: self.clone(),
            average: Average::new(self.average),
            best: None,
        })
    }
}

struct State {
    check: Extreme,
    average: Average,
    best: Option<Best>,
}

impl Statistic for State {
    fn sample(&mut self, s: &Sample) {
        if !s.gated {
            return;
        }
        let Some(value) = self.average.push(s.value) else {
            return;
        };
        match self.check.which {
            Which::Min => keep_min(&mut self.best, value, s.time),
            Which::AbsMax => keep_max(&mut self.best, value.abs(), s.time),
            Which::Max => keep_max(&mut self.best, value, s.time),
        }
    }

    fn found(&self, r: &Report) -> Found {
        let (window, gate, name) = (&r.window, &r.gate, &r.name);
        let Some(e) = self.best else {
            return Found::nothing(format!("no sample{window}{gate}"));
        };
        let (what, shown_name) = match self.check.which {
            Which::Min => ("smallest", name.clone()),
            Which::Max => ("largest", name.clone()),
            Which::AbsMax => ("largest", format!("|{name}|")),
        };
        let averaged = if self.check.average > 1 {
            format!(
                " (moving average over {} s)",
                time_text(self.check.average as f64 * r.step_size)
            )
        } else {
            String::new()
        };
        Found::value(
            e.value,
            Some(e.time),
            format!(
                "{what} {shown_name}{averaged}{window}{gate} = {} {}",
                r.show(e.value),
                at_time(e.time)
            ),
        )
    }
}

/// A moving average over the last `n` samples.
struct Average {
    n: usize,
    values: VecDeque<f64>,
    sum: f64,
    pushed: usize,
}

impl Average {
    fn new(n: usize) -> Self {
        Average {
            n,
            values: VecDeque::with_capacity(n.min(MAX_BUFFERED_SAMPLES)),
            sum: 0.0,
            pushed: 0,
        }
    }

    /// Adds `x`; the average of the last `n` samples once there are `n`.
    fn push(&mut self, x: f64) -> Option<f64> {
        if self.n <= 1 {
            return Some(x);
        }
        self.values.push_back(x);
        self.sum += x;
        if self.values.len() > self.n {
            self.sum -= self.values.pop_front().unwrap_or(0.0);
        }
        self.pushed += 1;
        // The running sum is summed afresh once per window, so that rounding cannot
        // accumulate over a long run.
        if self.pushed.is_multiple_of(self.n) {
            self.sum = self.values.iter().sum();
        }
        (self.values.len() == self.n).then(|| self.sum / self.n as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::Average;

    #[test]
    fn the_moving_average_does_not_drift_over_a_long_run() {
        let mut average = Average::new(7);
        let mut last = None;
        for k in 0..2_000_000u64 {
            last = average.push(1e6 + (k % 13) as f64 * 0.1);
        }
        // The last 7 samples, summed afresh.
        let expected: f64 = (2_000_000u64 - 7..2_000_000)
            .map(|k| 1e6 + (k % 13) as f64 * 0.1)
            .sum::<f64>()
            / 7.0;
        assert!((last.unwrap() - expected).abs() < 1e-9);
    }
}
