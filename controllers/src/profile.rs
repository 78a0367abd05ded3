//! Signals of time that sources play back: constant, piecewise-linear table, ramp, and
//! sine window. The parameter names are the same in every source that uses one.

use cosim::{ComponentError, Parameters, Variable};
use plant::lookup::Curve;

const FORMS: &[&str] = &["constant", "table", "ramp", "sine"];

/// A signal `u(t)`.
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    Constant(f64),
    Table(Curve),
    /// `initial` before `start`, linear to `target` at `end`, then held.
    Ramp {
        initial: f64,
        target: f64,
        start: f64,
        end: f64,
    },
    /// `initial + amplitude·sin(2π·frequency·(t − start))` for `start ≤ t ≤ end`, else
    /// `initial`.
    Sine {
        initial: f64,
        amplitude: f64,
        frequency: f64,
        start: f64,
        end: f64,
    },
}

/// The parameters of a profile whose values are in `unit`; `table_columns` is
/// `["s", unit]`.
pub fn variables(unit: &'static str, table_columns: &'static [&'static str]) -> Vec<Variable> {
    vec![
        Variable::choice(
            "form",
            FORMS,
            "constant",
            "shape of the signal: constant, table, ramp or sine",
        ),
        Variable::parameter(
            "initial",
            unit,
            "value at the start (the constant, the value before a ramp, the sine's offset)",
        )
        .default(0.0),
        Variable::parameter("target", unit, "value a ramp ends at").default(f64::NAN),
        Variable::parameter("amplitude", unit, "sine amplitude").default(f64::NAN),
        Variable::parameter("frequency", "1/s", "sine frequency").default(f64::NAN),
        Variable::parameter("start_time", "s", "where a ramp or sine window begins")
            .default(f64::NAN),
        Variable::parameter("end_time", "s", "where a ramp or sine window ends").default(f64::NAN),
        Variable::table(
            "table",
            table_columns,
            "rows [time, value], linear between, held outside",
        )
        .with_start(cosim::Value::Table(Vec::new())),
    ]
}

fn window(p: &Parameters, form: &str) -> Result<(f64, f64), ComponentError> {
    let (start, end) = (p.real("start_time")?, p.real("end_time")?);
    if !(start.is_finite() && end.is_finite() && end > start) {
        return Err(ComponentError::new(format!(
            "a {form} needs start_time < end_time, got {start} and {end}"
        )));
    }
    Ok((start, end))
}

impl Profile {
    pub fn from_parameters(p: &Parameters) -> Result<Self, ComponentError> {
        let initial = p.finite("initial")?;
        match p.text("form")? {
            "constant" => Ok(Profile::Constant(initial)),
            "table" => Ok(Profile::Table(Curve::from_rows(
                "table",
                p.table("table")?,
            )?)),
            "ramp" => {
                let (start, end) = window(p, "ramp")?;
                Ok(Profile::Ramp {
                    initial,
                    target: p.finite("target")?,
                    start,
                    end,
                })
            }
            "sine" => {
                let (start, end) = window(p, "sine")?;
                Ok(Profile::Sine {
                    initial,
                    amplitude: p.finite("amplitude")?,
                    frequency: p.positive("frequency")?,
                    start,
                    end,
                })
            }
            other => Err(ComponentError::new(format!(
                "unknown profile form '{other}'"
            ))),
        }
    }

    pub fn eval(&self, t: f64) -> f64 {
        match self {
            Profile::Constant(value) => *value,
            Profile::Table(curve) => curve.eval(t),
            Profile::Ramp {
                initial,
                target,
                start,
                end,
            } => {
                if t <= *start {
                    *initial
                } else if t >= *end {
                    *target
                } else {
                    initial + (target - initial) * (t - start) / (end - start)
                }
            }
            Profile::Sine {
                initial,
                amplitude,
                frequency,
                start,
                end,
            } => {
                if t >= *start && t <= *end {
                    initial
                        + amplitude * (2.0 * std::f64::consts::PI * frequency * (t - start)).sin()
                } else {
                    *initial
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cosim::Value;

    fn params(entries: &[(&str, Value)]) -> Parameters {
        let mut p = Parameters::new();
        for v in variables("rad", &["s", "rad"]) {
            p.set(v.name, v.start.clone().unwrap_or(Value::Real(f64::NAN)));
        }
        for (name, value) in entries {
            p.set(*name, value.clone());
        }
        p
    }

    #[test]
    fn ramp_is_held_at_both_ends() {
        let p = params(&[
            ("form", Value::Text("ramp".into())),
            ("target", Value::Real(2.0)),
            ("start_time", Value::Real(1.0)),
            ("end_time", Value::Real(1.2)),
        ]);
        let ramp = Profile::from_parameters(&p).unwrap();
        assert_eq!(ramp.eval(0.5), 0.0);
        assert!((ramp.eval(1.1) - 1.0).abs() < 1e-12);
        assert_eq!(ramp.eval(5.0), 2.0);
    }

    #[test]
    fn sine_window_is_zero_outside() {
        let p = params(&[
            ("form", Value::Text("sine".into())),
            ("amplitude", Value::Real(1.0)),
            ("frequency", Value::Real(0.5)),
            ("start_time", Value::Real(1.0)),
            ("end_time", Value::Real(3.0)),
        ]);
        let sine = Profile::from_parameters(&p).unwrap();
        assert_eq!(sine.eval(0.9), 0.0);
        assert!((sine.eval(1.5) - 1.0).abs() < 1e-12);
        assert_eq!(sine.eval(3.1), 0.0);
    }

    #[test]
    fn incomplete_forms_are_refused() {
        let p = params(&[("form", Value::Text("ramp".into()))]);
        assert!(Profile::from_parameters(&p).is_err());
        let p = params(&[("form", Value::Text("table".into()))]);
        assert!(Profile::from_parameters(&p).is_err());
    }
}
