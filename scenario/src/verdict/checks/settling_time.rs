//! `settling_time`: the time from the window's start after which the signal stays within
//! `tolerance` of `target` (of its final value when no target is given).

use super::{Check, CheckKind, CheckTable, Found, Report, Sample, Statistic};
use cosim::display::time_text;
use crate::verdict::spec::{Target, Tolerance, MAX_BUFFERED_SAMPLES};

pub struct Kind;

impl CheckKind for Kind {
    fn name(&self) -> &'static str {
        "settling_time"
    }

    fn keys(&self) -> &'static [&'static str] {
        &[
            "signal",
            "reference",
            "from",
            "until",
            "target",
            "tolerance",
            "min",
            "max",
        ]
    }

    fn quantities(&self) -> &'static [&'static str] {
        &["target", "tolerance"]
    }

    fn unit(&self, _: &str) -> String {
        "s".into()
    }

    fn read(&self, table: &mut dyn CheckTable) -> Option<Box<dyn Check>> {
        let target = match table.in_signal_unit("target") {
            Some((v, _)) => Target::Value(v),
            None => Target::Final,
        };
        if !table.has("tolerance") {
            table.error(
                "'tolerance' is missing: the half-width of the band (in the signal's unit, or in % of the target)",
            );
            return None;
        }
        let tolerance = table.tolerance()?;
        if target == Target::Final {
            let (start, end) = table.window();
            let samples = (end - start) / table.step_size();
            if samples > MAX_BUFFERED_SAMPLES as f64 {
                table.error(&format!(
                    "settling to the final value keeps the window's samples: {samples:.0} is more than {MAX_BUFFERED_SAMPLES}; give a target or a shorter window"
                ));
            }
        }
        Some(Box::new(SettlingTime { target, tolerance }))
    }
}

/// Time from the window's start after which the signal stays within the band.
#[derive(Debug, Clone, PartialEq)]
pub struct SettlingTime {
    pub target: Target,
    pub tolerance: Tolerance,
}

impl Check for SettlingTime {
    fn name(&self) -> &'static str {
        "settling_time"
    }

    fn start(&self) -> Box<dyn Statistic> {
        Box::new(State {
            check: self.clone(),
            last_outside: None,
            settled_at: None,
            last_inside: false,
            kept: Vec::new(),
        })
    }
}

struct State {
    check: SettlingTime,
    last_outside: Option<f64>,
    settled_at: Option<f64>,
    last_inside: bool,
    /// For a target of the final value, the window's samples.
    kept: Vec<(f64, f64)>,
}

impl Statistic for State {
    fn sample(&mut self, s: &Sample) {
        let (t, x) = (s.time, s.value);
        match self.check.target {
            Target::Final => self.kept.push((t, x)),
            Target::Value(target) => {
                let inside = (x - target).abs() <= self.check.tolerance.around(target);
                if !inside {
                    self.last_outside = Some(t);
                    self.settled_at = None;
                } else if self.settled_at.is_none() {
                    self.settled_at = Some(t);
                }
                self.last_inside = inside;
            }
        }
    }

    fn found(&self, r: &Report) -> Found {
        let (name, window) = (&r.name, &r.window);
        let Some(start) = r.first_time else {
            return Found::nothing(format!("no sample{window}"));
        };
        let tolerance = self.check.tolerance;
        let (target_value, last_outside, settled_at, last_inside) = match self.check.target {
            Target::Value(v) => (v, self.last_outside, self.settled_at, self.last_inside),
            Target::Final => {
                let kept = &self.kept;
                let Some(&(_, f)) = kept.last() else {
                    return Found::nothing(format!("no sample{window}"));
                };
                let band = tolerance.around(f);
                let outside = kept.iter().rposition(|(_, x)| (x - f).abs() > band);
                let settled = match outside {
                    None => kept.first().map(|s| s.0),
                    Some(i) => kept.get(i + 1).map(|s| s.0),
                };
                (f, outside.map(|i| kept[i].0), settled, true)
            }
        };
        let band = format!(
            "{} ± {}",
            r.signal_show(target_value),
            r.signal_show(tolerance.around(target_value))
        );
        match (settled_at, last_inside) {
            (Some(t), true) => Found::value(
                t - start,
                Some(t),
                format!(
                    "{name} is within {band} from {} s on ({} after {} s){}",
                    time_text(t),
                    r.show(t - start),
                    time_text(start),
                    last_outside.map_or_else(String::new, |o| format!(
                        "; last outside at {} s",
                        time_text(o)
                    ))
                ),
            ),
            _ => Found::failure(format!(
                "{name} does not settle within {band}{window}: still outside at {} s",
                last_outside.map_or_else(|| "its end".into(), time_text)
            )),
        }
    }
}
