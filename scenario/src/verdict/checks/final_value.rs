//! `final`: the value at the last step of the run.

use super::{Check, CheckKind, CheckTable, Found, Report, Sample, Statistic};
use cosim::display::time_text;

pub struct Kind;

impl CheckKind for Kind {
    fn name(&self) -> &'static str {
        "final"
    }

    fn keys(&self) -> &'static [&'static str] {
        &["signal", "reference", "min", "max"]
    }

    fn read(&self, _: &mut dyn CheckTable) -> Option<Box<dyn Check>> {
        Some(Box::new(Final))
    }
}

/// The value at the last step of the run.
#[derive(Debug, Clone, PartialEq)]
pub struct Final;

impl Check for Final {
    fn name(&self) -> &'static str {
        "final"
    }

    fn needs_until(&self, _: Option<f64>) -> Option<f64> {
        None
    }

    fn start(&self) -> Box<dyn Statistic> {
        Box::new(State(None))
    }
}

/// The last sample.
struct State(Option<(f64, f64)>);

impl Statistic for State {
    fn sample(&mut self, s: &Sample) {
        self.0 = Some((s.time, s.value));
    }

    fn found(&self, r: &Report) -> Found {
        match self.0 {
            Some((t, x)) => Found::value(
                x,
                Some(t),
                format!("{} = {} at the end ({} s)", r.name, r.show(x), time_text(t)),
            ),
            None => Found::nothing(format!("no sample{}", r.window)),
        }
    }
}
