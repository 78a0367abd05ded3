//! `within`: every sample stays in a band (`lower` and/or `upper`, or `target` and
//! `tolerance`); the statistic is the largest excursion.

use super::{at_time, keep_max, Check, CheckKind, CheckTable, Extreme, Found, Report, Sample, Statistic};

pub struct Kind;

impl CheckKind for Kind {
    fn name(&self) -> &'static str {
        "within"
    }

    fn keys(&self) -> &'static [&'static str] {
        &[
            "signal",
            "reference",
            "from",
            "until",
            "when",
            "lower",
            "upper",
            "target",
            "tolerance",
        ]
    }

    fn quantities(&self) -> &'static [&'static str] {
        &["lower", "upper", "target", "tolerance"]
    }

    fn read(&self, table: &mut dyn CheckTable) -> Option<Box<dyn Check>> {
        let band = match (
            table.in_signal_unit("lower"),
            table.in_signal_unit("upper"),
            table.in_signal_unit("target"),
            table.has("tolerance"),
        ) {
            (lower, upper, None, false) if lower.is_some() || upper.is_some() => {
                table.note_unit(lower.and_then(|l| l.1));
                table.note_unit(upper.and_then(|u| u.1));
                Some((
                    lower.map_or(f64::NEG_INFINITY, |l| l.0),
                    upper.map_or(f64::INFINITY, |u| u.0),
                ))
            }
            (None, None, Some((target, given)), true) => {
                table.note_unit(given);
                let half = table.tolerance()?.around(target);
                Some((target - half, target + half))
            }
            _ => {
                table.error("'within' takes a band: lower and/or upper, or target and tolerance");
                None
            }
        };
        let (lower, upper) = band?;
        if lower > upper {
            table.error("the band is empty: lower > upper");
        }
        Some(Box::new(Within { lower, upper }))
    }
}

/// Every sample stays in `[lower, upper]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Within {
    pub lower: f64,
    pub upper: f64,
}

impl Check for Within {
    fn name(&self) -> &'static str {
        "within"
    }

    fn band(&self) -> Option<(f64, f64)> {
        Some((self.lower, self.upper))
    }

    fn start(&self) -> Box<dyn Statistic> {
        Box::new(State {
            check: self.clone(),
            worst: None,
            first_outside: None,
            samples: 0,
            range: None,
        })
    }
}

struct State {
    check: Within,
    worst: Option<Extreme>,
    first_outside: Option<f64>,
    samples: u64,
    range: Option<(f64, f64)>,
}

impl Statistic for State {
    fn sample(&mut self, s: &Sample) {
        if !s.gated {
            return;
        }
        let (t, x) = (s.time, s.value);
        self.samples += 1;
        self.range = Some(self.range.map_or((x, x), |(lo, hi)| (lo.min(x), hi.max(x))));
        let excess = (self.check.lower - x).max(x - self.check.upper).max(0.0);
        if excess > 0.0 && self.first_outside.is_none() {
            self.first_outside = Some(t);
        }
        keep_max(&mut self.worst, excess, t);
    }

    fn found(&self, r: &Report) -> Found {
        let (name, window, gate) = (&r.name, &r.window, &r.gate);
        if self.samples == 0 {
            return Found::nothing(format!("no sample{window}{gate}"));
        }
        let band = r.band(self.check.lower, self.check.upper);
        let worst = self.worst.map_or(0.0, |w| w.value);
        let shown = self.range.map(|(lo, hi)| r.range(lo, hi));
        let range_text = shown.clone().unwrap_or_default();
        match self.first_outside {
            None => Found {
                shown,
                ..Found::value(
                    0.0,
                    None,
                    format!("{name} stays {band}{window}{gate} (from {range_text})"),
                )
            },
            Some(t) => {
                let text = format!(
                    "{name} is not {band} {} (by up to {}){window}{gate}",
                    at_time(t),
                    r.show(worst)
                );
                Found {
                    shown,
                    value: Some(worst),
                    time: Some(t),
                    text: text.clone(),
                    failure: Some(text),
                    nothing: None,
                }
            }
        }
    }
}
