//! What a verdict is, once its config table is read and resolved against the scenario's
//! components: the quantity it samples, the check it makes, its window and its bounds,
//! every number in SI. What each check computes is in [`super::checks`].

/// The most samples one verdict keeps (a moving average, a rate window, a settling
/// window to the final value): 2²² samples, 32 MiB.
pub const MAX_BUFFERED_SAMPLES: usize = 1 << 22;

/// Where a sampled value comes from at each step.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// Output `output` of component `component` (as the master observes it).
    Output { component: usize, output: usize },
    /// An input connected through a transformation: that output, transformed.
    Transformed {
        component: usize,
        output: usize,
        transform: crate::plan::Transform,
    },
    /// A constant of the run: a parameter, a calculated parameter, an unconnected input.
    Constant(f64),
}

impl Source {
    pub fn value(&self, outputs: &[Vec<f64>]) -> f64 {
        match self {
            &Source::Output { component, output } => outputs
                .get(component)
                .and_then(|values| values.get(output))
                .copied()
                .unwrap_or(f64::NAN),
            Source::Transformed {
                component,
                output,
                transform,
            } => {
                let (component, output) = (*component, *output);
                // A value the map lacks fails the run at this step (the input is fed
                // the same value); the verdict's sample is then not a number.
                transform
                    .apply(Source::Output { component, output }.value(outputs))
                    .unwrap_or(f64::NAN)
            }
            Source::Constant(x) => *x,
        }
    }
}

/// A signal a verdict samples: `source`, minus `reference` when there is one.
#[derive(Debug, Clone, PartialEq)]
pub struct Quantity {
    /// As the config names it: `plant.beta`, or `plant.v - driver.v_set`.
    pub name: String,
    pub source: Source,
    pub reference: Option<Source>,
    /// SI unit.
    pub unit: String,
}

impl Quantity {
    pub fn value(&self, outputs: &[Vec<f64>]) -> f64 {
        let x = self.source.value(outputs);
        match &self.reference {
            Some(r) => x - r.value(outputs),
            None => x,
        }
    }
}

/// The first time a quantity reaches a level (from whichever side it starts).
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    pub quantity: Quantity,
    pub level: f64,
    /// `plant.a_y reaches 0.3 g`, for messages.
    pub text: String,
}

/// Only the samples where `quantity` is within `[min, max]` count.
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    pub quantity: Quantity,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

impl Condition {
    pub fn holds(&self, outputs: &[Vec<f64>]) -> bool {
        let x = self.quantity.value(outputs);
        self.min.is_none_or(|m| x >= m) && self.max.is_none_or(|m| x <= m)
    }
}

/// The value a settling time or an overshoot is measured against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    Value(f64),
    /// The signal's value at the end of the window.
    Final,
}

/// The half-width of a settling band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tolerance {
    /// In the signal's unit.
    Absolute(f64),
    /// A fraction of |target|.
    Relative(f64),
}

impl Tolerance {
    pub fn around(&self, target: f64) -> f64 {
        match *self {
            Tolerance::Absolute(x) => x,
            Tolerance::Relative(f) => f * target.abs(),
        }
    }
}

/// How a value is shown: `symbol` and `si = shown · factor`.
#[derive(Debug, Clone, PartialEq)]
pub struct DisplayUnit {
    pub symbol: String,
    pub factor: f64,
}

impl DisplayUnit {
    pub fn si(unit: &str) -> Self {
        DisplayUnit {
            symbol: unit.to_string(),
            factor: 1.0,
        }
    }

    /// `16.26 deg`; a dimensionless value without a unit.
    pub fn show(&self, si: f64) -> String {
        if self.symbol == "1" {
            number(si / self.factor)
        } else {
            format!("{} {}", number(si / self.factor), self.symbol)
        }
    }
}

impl DisplayUnit {
    /// `in [-1, 1] km/h`.
    pub fn band(&self, lower: f64, upper: f64) -> String {
        let unit = if self.symbol == "1" {
            String::new()
        } else {
            format!(" {}", self.symbol)
        };
        format!(
            "in [{}, {}]{unit}",
            number(lower / self.factor),
            number(upper / self.factor)
        )
    }
}

/// A number as a table shows it: four significant digits.
pub fn number(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let magnitude = x.abs();
    if !(1e-3..1e6).contains(&magnitude) {
        return format!("{x:.3e}");
    }
    let digits = (3 - magnitude.log10().floor() as i32).max(0) as usize;
    let text = format!("{x:.digits$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::number;

    #[test]
    fn numbers_have_four_significant_digits() {
        assert_eq!(number(16.2635845), "16.26");
        assert_eq!(number(0.30008), "0.3001");
        assert_eq!(number(10.0), "10");
        assert_eq!(number(-3.0705), "-3.071");
        assert_eq!(number(10000.0), "10000");
        assert_eq!(number(2.5e-5), "2.500e-5");
        assert_eq!(number(0.0), "0");
    }
}
