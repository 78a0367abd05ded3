//! `ratio_to_peak`: the value at `at` in % of the largest magnitude over
//! `[peak_from, peak_until]` (signed: a value opposite to the peak is negative).

use super::{
    at_time, interpolate, time_tolerance, Check, CheckKind, CheckTable, Found, Report, Sample,
    Statistic,
};
use cosim::display::time_text;

pub struct Kind;

impl CheckKind for Kind {
    fn name(&self) -> &'static str {
        "ratio_to_peak"
    }

    fn keys(&self) -> &'static [&'static str] {
        &[
            "signal",
            "reference",
            "at",
            "peak_from",
            "peak_until",
            "min",
            "max",
        ]
    }

    fn quantities(&self) -> &'static [&'static str] {
        &["at", "peak_from", "peak_until"]
    }

    fn unit(&self, _: &str) -> String {
        "%".into()
    }

    fn read(&self, table: &mut dyn CheckTable) -> Option<Box<dyn Check>> {
        let (Some(at), Some(peak_from)) = (table.time("at"), table.time("peak_from")) else {
            if !table.has("at") || !table.has("peak_from") {
                table.error(
                    "'ratio_to_peak' needs at (the time of the value) and peak_from (where the peak is sought from)",
                );
            }
            return None;
        };
        let peak_until = if table.has("peak_until") {
            table.time("peak_until")?
        } else {
            at
        };
        if peak_from >= peak_until {
            table.key_error(
                "peak_from",
                &format!("the peak window must end after it starts ({peak_from} s to {peak_until} s)"),
            );
        }
        table.not_before_start("at", at);
        table.not_before_start("peak_from", peak_from);
        Some(Box::new(RatioToPeak {
            at,
            peak_from,
            peak_until,
        }))
    }
}

/// The value at `at` in % of the largest magnitude over `[peak_from, peak_until]`.
#[derive(Debug, Clone, PartialEq)]
pub struct RatioToPeak {
    pub at: f64,
    pub peak_from: f64,
    pub peak_until: f64,
}

impl Check for RatioToPeak {
    fn name(&self) -> &'static str {
        "ratio_to_peak"
    }

    fn needs_until(&self, _: Option<f64>) -> Option<f64> {
        Some(self.at.max(self.peak_until))
    }

    fn start(&self) -> Box<dyn Statistic> {
        Box::new(State {
            check: self.clone(),
            peak: None,
            previous: None,
            value: None,
        })
    }
}

struct State {
    check: RatioToPeak,
    /// The value of the largest magnitude, and when.
    peak: Option<(f64, f64)>,
    previous: Option<(f64, f64)>,
    value: Option<f64>,
}

impl Statistic for State {
    fn sample(&mut self, s: &Sample) {
        let (t, x) = (s.time, s.value);
        let RatioToPeak {
            at,
            peak_from,
            peak_until,
        } = self.check;
        if t >= peak_from - time_tolerance(peak_from)
            && t <= peak_until + time_tolerance(peak_until)
            && self.peak.is_none_or(|(p, _)| x.abs() > p.abs())
        {
            self.peak = Some((x, t));
        }
        if self.value.is_none() && t >= at - time_tolerance(at) {
            self.value = Some(interpolate(self.previous, at, t, x));
        }
        self.previous = Some((t, x));
    }

    fn found(&self, r: &Report) -> Found {
        let RatioToPeak {
            at,
            peak_from,
            peak_until,
        } = self.check;
        let name = &r.name;
        let (Some((p, tp)), Some(x)) = (self.peak, self.value) else {
            return Found::nothing(format!(
                "no sample between {} s and {} s",
                time_text(peak_from),
                time_text(peak_until)
            ));
        };
        if p == 0.0 {
            return Found::failure(format!(
                "{name} is 0 from {} s to {} s: no peak",
                time_text(peak_from),
                time_text(peak_until)
            ));
        }
        let ratio = 100.0 * x / p;
        Found::value(
            ratio,
            Some(at),
            format!(
                "{name} {} = {} is {} of its peak {} ({}, the largest magnitude from {} s to {} s)",
                at_time(at),
                r.signal_show(x),
                r.show(ratio),
                r.signal_show(p),
                at_time(tp),
                time_text(peak_from),
                time_text(peak_until)
            ),
        )
    }
}
