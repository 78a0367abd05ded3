//! `overshoot`: how far the signal goes past its target (its final value when no target is
//! given), in % of the step to it.

use super::{at_time, keep_max, keep_min, Check, CheckKind, CheckTable, Extreme, Found, Report, Sample, Statistic};
use crate::verdict::spec::Target;

pub struct Kind;

impl CheckKind for Kind {
    fn name(&self) -> &'static str {
        "overshoot"
    }

    fn keys(&self) -> &'static [&'static str] {
        &[
            "signal",
            "reference",
            "from",
            "until",
            "target",
            "min",
            "max",
        ]
    }

    fn quantities(&self) -> &'static [&'static str] {
        &["target"]
    }

    fn unit(&self, _: &str) -> String {
        "%".into()
    }

    fn read(&self, table: &mut dyn CheckTable) -> Option<Box<dyn Check>> {
        Some(Box::new(Overshoot {
            target: match table.in_signal_unit("target") {
                Some((v, _)) => Target::Value(v),
                None => Target::Final,
            },
        }))
    }
}

/// How far the signal goes past the target, in % of the step to it.
#[derive(Debug, Clone, PartialEq)]
pub struct Overshoot {
    pub target: Target,
}

impl Check for Overshoot {
    fn name(&self) -> &'static str {
        "overshoot"
    }

    fn start(&self) -> Box<dyn Statistic> {
        Box::new(State {
            target: self.target,
            start: None,
            last: None,
            max: None,
            min: None,
        })
    }
}

struct State {
    target: Target,
    start: Option<f64>,
    last: Option<f64>,
    max: Option<Extreme>,
    min: Option<Extreme>,
}

impl Statistic for State {
    fn sample(&mut self, s: &Sample) {
        let (t, x) = (s.time, s.value);
        if self.start.is_none() {
            self.start = Some(x);
        }
        self.last = Some(x);
        keep_max(&mut self.max, x, t);
        keep_min(&mut self.min, x, t);
    }

    fn found(&self, r: &Report) -> Found {
        let name = &r.name;
        let (Some(x0), Some(last), Some(max), Some(min)) = (self.start, self.last, self.max, self.min)
        else {
            return Found::nothing(format!("no sample{}", r.window));
        };
        let target = match self.target {
            Target::Value(v) => v,
            Target::Final => last,
        };
        let step = target - x0;
        if step == 0.0 {
            return Found::failure(format!(
                "{name} starts at its target {}: no step to overshoot",
                r.signal_show(target)
            ));
        }
        let peak = if step > 0.0 { max } else { min };
        let past = ((peak.value - target) * step.signum()).max(0.0);
        let percent = 100.0 * past / step.abs();
        Found::value(
            percent,
            Some(peak.time),
            format!(
                "{name} goes {} past its target {} (peak {} {}) on a step of {}",
                r.signal_show(past),
                r.signal_show(target),
                r.signal_show(peak.value),
                at_time(peak.time),
                r.signal_show(step.abs())
            ),
        )
    }
}
