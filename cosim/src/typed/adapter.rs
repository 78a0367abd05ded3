//! [`Adapter`]: a typed [`Model`] as the dynamic [`Component`] the hosts and the transport
//! call. It keeps the `f64` slices at the edge: the model sees its own structs only.
//! [`kind`] registers a model as a [`Kind`] whose components are adapters.

use crate::component::{Component, Kind, Stepped};
use crate::error::ComponentError;
use crate::typed::model::{describe, Model};
use crate::typed::params::ParameterSet;
use crate::typed::ports::{PortValue, Ports};
use crate::values::Parameters;

/// Hosts a model: none before `set_parameters` (the lifecycle called out of order is an
/// error, not a panic), then the one [`Model::new`] built.
pub struct Adapter<M> {
    model: Option<M>,
    /// The parameters the model was made with (then tuned with): what a tunable
    /// parameter's new value is read together with.
    parameters: Parameters,
    /// Whether `initialize` was called: a tunable parameter changes between steps only.
    initialized: bool,
}

impl<M> Default for Adapter<M> {
    fn default() -> Self {
        Adapter {
            model: None,
            parameters: Parameters::new(),
            initialized: false,
        }
    }
}

impl<M: Model> Adapter<M> {
    /// The model, once configured.
    pub fn model(&self) -> Option<&M> {
        self.model.as_ref()
    }

    fn configured(&mut self) -> Result<&mut M, ComponentError> {
        self.model.as_mut().ok_or_else(not_set)
    }
}

#[cold]
fn not_set() -> ComponentError {
    ComponentError::new("parameters were not set")
}

/// Refuses a slice that does not fit the ports `P`.
#[inline]
fn check_len<P: Ports>(what: &'static str, values: &[f64]) -> Result<(), ComponentError> {
    if values.len() == P::LEN {
        Ok(())
    } else {
        Err(wrong_len(what, P::LEN, values.len()))
    }
}

/// Out of line: the step path only compares the lengths.
#[cold]
#[inline(never)]
fn wrong_len(what: &str, expected: usize, got: usize) -> ComponentError {
    ComponentError::new(format!("expected {expected} {what}, got {got}"))
}

impl<M: Model> Component for Adapter<M> {
    fn set_parameters(&mut self, parameters: &Parameters) -> Result<(), ComponentError> {
        self.model = None;
        self.initialized = false;
        self.model = Some(M::from_parameters(parameters)?);
        self.parameters = parameters.clone();
        Ok(())
    }

    fn calculated_parameters(&self) -> Vec<(String, f64)> {
        let Some(model) = &self.model else {
            return Vec::new();
        };
        let mut values = vec![0.0; M::Calculated::LEN];
        model.calculated().write(&mut values);
        let names = M::Calculated::variables().into_iter().map(|v| v.name);
        names.zip(values).collect()
    }

    fn initialize(
        &mut self,
        t0: f64,
        inputs: &[f64],
        outputs: &mut [f64],
    ) -> Result<(), ComponentError> {
        check_len::<M::Inputs>("inputs", inputs)?;
        check_len::<M::Outputs>("outputs", outputs)?;
        let model = self.configured()?;
        if let Some(at_start) = model.initialize(t0, M::Inputs::read(inputs))? {
            at_start.write(outputs);
        }
        self.initialized = true;
        Ok(())
    }

    fn set_tunable(&mut self, name: &str, value: f64) -> Result<(), ComponentError> {
        if self.model.is_none() {
            return Err(not_set());
        }
        if !self.initialized {
            return Err(ComponentError::new(format!(
                "parameter '{name}' set during the run before initialize"
            )));
        }
        let variables = M::Params::variables();
        let Some(variable) = variables.iter().find(|v| v.name == name && v.is_tunable()) else {
            let tunable: Vec<&str> = variables
                .iter()
                .filter(|v| v.is_tunable())
                .map(|v| v.name.as_str())
                .collect();
            let list = if tunable.is_empty() {
                "it has none".to_string()
            } else {
                format!("its tunable ones are {}", tunable.join(", "))
            };
            return Err(ComponentError::new(format!(
                "'{name}' is not a tunable parameter of {} ({list})",
                M::NAME
            )));
        };
        if let Some(why) = variable.out_of_range(value) {
            return Err(ComponentError::new(format!("parameter {why}")));
        }
        let mut tuned = self.parameters.clone();
        tuned.set(name, crate::Value::Real(value));
        // Read and checked as at set-up; a refused value leaves the model as it was.
        let params = M::Params::from_parameters(&tuned)?;
        self.configured()?.retune(params)?;
        self.parameters = tuned;
        Ok(())
    }

    fn do_step(
        &mut self,
        t: f64,
        h: f64,
        inputs: &[f64],
        outputs: &mut [f64],
    ) -> Result<Stepped, ComponentError> {
        check_len::<M::Inputs>("inputs", inputs)?;
        check_len::<M::Outputs>("outputs", outputs)?;
        let model = self.configured()?;
        model.step(t, h, M::Inputs::read(inputs))?.write(outputs);
        Ok(Stepped::Done)
    }
}

fn instantiate<M: Model>() -> Box<dyn Component> {
    Box::new(Adapter::<M>::default())
}

/// The kind of `M`, to register in a crate's `kinds()`.
pub const fn kind<M: Model>() -> Kind {
    Kind {
        name: M::NAME,
        describe: describe::<M>,
        instantiate: instantiate::<M>,
    }
}

#[cfg(test)]
mod tests {

    use super::*;
    use crate::typed::{describe, params, ports, Choice};
    use crate::{Causality, Role, StepTiming, Value};

    /// A choice whose parsing is counted.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    enum Law {
        Linear,
        Cubic,
    }

    thread_local! {
        // Per thread: the other tests of this module parse words too, in parallel.
        static WORDS_PARSED: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
    }

    impl Choice for Law {
        const WORDS: &'static [&'static str] = &["linear", "cubic"];

        fn word(self) -> &'static str {
            Self::WORDS[self as usize]
        }

        fn from_word(word: &str) -> Option<Self> {
            WORDS_PARSED.set(WORDS_PARSED.get() + 1);
            match word {
                "linear" => Some(Law::Linear),
                "cubic" => Some(Law::Cubic),
                _ => None,
            }
        }
    }

    crate::parameters! {
        struct SpringParams {
            k: f64 = params::real("k", "N/m", "stiffness").tunable().positive(),
            preload: Option<f64> = params::real("F_0", "N", "preload").finite().optional(),
            law: Law = params::choice("law", Law::Linear, "force law"),
            start: Travel = params::start_values(),
        }
    }

    crate::ports! {
        #[derive(Default)]
        struct SpringCalculated {
            k_3: f64 = ports::calculated("k_3", "N/m", "stiffness at 1 mm"),
        }
    }

    crate::ports! {
        struct SpringInputs {
            x_road: f64 = ports::input("x_road", "m", "road height"),
            gain: f64 = ports::input("gain", "1", "force gain").default(1.0),
            f_ext: Option<f64> = ports::input("F_ext", "N", "external force").optional(),
        }
    }

    crate::ports! {
        struct Travel {
            x: f64 = ports::output("x", "m", "travel").state(0.0),
        }
    }

    crate::ports! {
        struct SpringOutputs {
            force: f64 = ports::output("F", "N", "spring force"),
            travel: Travel = ports::group(),
        }
    }

    struct Spring {
        p: SpringParams,
        x: f64,
    }

    impl Model for Spring {
        const NAME: &'static str = "spring";
        const ROLE: Role = Role::Plant;
        const TIMING: StepTiming = StepTiming::Discrete;
        const SUMMARY: &'static str = "a spring";
        type Params = SpringParams;
        type Calculated = SpringCalculated;
        type Inputs = SpringInputs;
        type Outputs = SpringOutputs;

        fn new(p: SpringParams) -> Result<Self, ComponentError> {
            if p.law == Law::Cubic && p.preload.is_some() {
                return Err(ComponentError::new("a cubic spring takes no preload"));
            }
            Ok(Spring { x: p.start.x, p })
        }

        fn calculated(&self) -> SpringCalculated {
            SpringCalculated {
                k_3: self.p.k * 1e-3,
            }
        }

        fn retune(&mut self, p: SpringParams) -> Result<(), ComponentError> {
            self.p = p;
            Ok(())
        }

        fn step(
            &mut self,
            _t: f64,
            h: f64,
            u: SpringInputs,
        ) -> Result<SpringOutputs, ComponentError> {
            self.x += h * u.x_road;
            let spring = match self.p.law {
                Law::Linear => self.p.k * self.x,
                Law::Cubic => self.p.k * self.x.powi(3),
            };
            let force = u.gain * spring + self.p.preload.unwrap_or(0.0) + u.f_ext.unwrap_or(0.0);
            Ok(SpringOutputs {
                force,
                travel: Travel { x: self.x },
            })
        }
    }

    fn parameters(entries: &[(&str, Value)]) -> Parameters {
        let mut p = describe::<Spring>().default_parameters();
        p.set("k", Value::Real(100.0));
        for (name, value) in entries {
            p.set(*name, value.clone());
        }
        p
    }

    fn configured(entries: &[(&str, Value)]) -> Adapter<Spring> {
        let mut spring = Adapter::<Spring>::default();
        spring.set_parameters(&parameters(entries)).unwrap();
        spring
    }

    #[test]
    fn the_description_comes_from_the_types() {
        let d = describe::<Spring>();
        let names: Vec<_> = d.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(
            names,
            ["k", "F_0", "law", "k_3", "x_road", "gain", "F_ext", "F", "x"]
        );
        assert_eq!(
            (d.kind.as_str(), d.role, d.summary.as_str()),
            ("spring", Role::Plant, "a spring")
        );
        let causality = |name| d.variable(name).unwrap().causality;
        assert_eq!(causality("k_3"), Causality::CalculatedParameter);
        assert_eq!(causality("gain"), Causality::Input);
        assert_eq!(d.output_index("x"), Some(1));
        let k = d.variable("k").unwrap();
        assert!(k.is_required() && !k.optional);
        assert_eq!(k.unit, "N/m");
        let preload = d.variable("F_0").unwrap();
        assert!(preload.optional && !preload.is_required());
        let f_ext = d.variable("F_ext").unwrap();
        assert!(f_ext.optional && matches!(f_ext.start, Some(Value::Real(x)) if x.is_nan()));
        assert_eq!(d.variable("gain").unwrap().start, Some(Value::Real(1.0)));
        assert!(d.variable("x").unwrap().start_settable);
        // What a component starts from: defaults and state starts, never an optional one.
        let defaults = d.default_parameters();
        let given: Vec<_> = defaults.iter().map(|(name, _)| name.as_str()).collect();
        assert_eq!(given, ["law", "x"]);
    }

    #[test]
    fn inputs_are_read_and_outputs_written_by_name() {
        let mut spring = configured(&[("x", Value::Real(0.01))]);
        let mut out = [0.0; 2];
        spring
            .do_step(0.0, 0.5, &[0.02, 2.0, f64::NAN], &mut out)
            .unwrap();
        // x = 0.01 + 0.5·0.02, F = gain·k·x.
        assert!((out[1] - 0.02).abs() < 1e-15);
        assert!((out[0] - 2.0 * 100.0 * 0.02).abs() < 1e-12);
        spring
            .do_step(0.5, 0.0, &[0.0, 1.0, 3.0], &mut out)
            .unwrap();
        assert!((out[0] - (100.0 * 0.02 + 3.0)).abs() < 1e-12);
    }

    #[test]
    fn optional_parameters_are_none_until_given() {
        let spring = configured(&[]);
        assert_eq!(spring.model().unwrap().p.preload, None);
        let spring = configured(&[("F_0", Value::Real(5.0))]);
        assert_eq!(spring.model().unwrap().p.preload, Some(5.0));
        // A check applies to a value given.
        let mut spring = Adapter::<Spring>::default();
        let e = spring.set_parameters(&parameters(&[("F_0", Value::Real(f64::INFINITY))]));
        assert_eq!(
            e.unwrap_err().message,
            "parameter 'F_0' must be finite, got inf"
        );
    }

    #[test]
    fn choices_are_parsed_once() {
        let before = WORDS_PARSED.get();
        let mut spring = configured(&[
            ("law", Value::Text("cubic".into())),
            ("x", Value::Real(0.1)),
        ]);
        assert_eq!(spring.model().unwrap().p.law, Law::Cubic);
        let mut out = [0.0; 2];
        for k in 0..100 {
            spring
                .do_step(f64::from(k), 0.0, &[0.0, 1.0, f64::NAN], &mut out)
                .unwrap();
        }
        assert!((out[0] - 100.0 * 0.1f64.powi(3)).abs() < 1e-12);
        assert_eq!(WORDS_PARSED.get() - before, 1);
        assert_eq!(Law::Cubic.word(), "cubic");
    }

    #[test]
    fn bad_parameters_construct_nothing() {
        let mut spring = configured(&[]);
        let refused = |spring: &mut Adapter<Spring>, entries: &[(&str, Value)]| {
            spring
                .set_parameters(&parameters(entries))
                .unwrap_err()
                .message
        };
        assert_eq!(
            refused(&mut spring, &[("k", Value::Real(-1.0))]),
            "parameter 'k' must be > 0, got -1"
        );
        assert!(
            spring.model().is_none(),
            "a refused set-up leaves no model behind"
        );
        assert_eq!(
            refused(
                &mut spring,
                &[
                    ("law", Value::Text("cubic".into())),
                    ("F_0", Value::Real(1.0))
                ]
            ),
            "a cubic spring takes no preload"
        );
        assert_eq!(
            refused(&mut spring, &[("law", Value::Text("quartic".into()))]),
            "unknown law 'quartic'"
        );
        assert_eq!(
            refused(&mut spring, &[("x", Value::Real(f64::NAN))]),
            "parameter 'x' must be finite, got NaN"
        );
        let mut p = parameters(&[]);
        p.set("k", Value::Text("stiff".into()));
        let e = spring.set_parameters(&p).unwrap_err();
        assert_eq!(e.message, "parameter 'k' must be a number, not text");
        let e = spring.set_parameters(&Parameters::new()).unwrap_err();
        assert_eq!(e.message, "parameter 'k' is missing");
        assert!(spring.calculated_parameters().is_empty());
    }

    #[test]
    fn the_lifecycle_out_of_order_is_an_error() {
        let mut spring = Adapter::<Spring>::default();
        let mut out = [0.0; 2];
        let e = spring.do_step(0.0, 1e-3, &[0.0; 3], &mut out).unwrap_err();
        assert_eq!(e.message, "parameters were not set");
        assert!(spring.initialize(0.0, &[0.0; 3], &mut out).is_err());
        assert!(spring.calculated_parameters().is_empty());
        let mut spring = configured(&[]);
        let e = spring.do_step(0.0, 1e-3, &[0.0; 2], &mut out).unwrap_err();
        assert_eq!(e.message, "expected 3 inputs, got 2");
        let e = spring
            .do_step(0.0, 1e-3, &[0.0; 3], &mut [0.0; 3])
            .unwrap_err();
        assert_eq!(e.message, "expected 2 outputs, got 3");
        // A discrete model leaves its outputs to its first step.
        let mut out = [7.0; 2];
        spring.initialize(0.0, &[0.0; 3], &mut out).unwrap();
        assert_eq!(out, [7.0; 2]);
    }

    #[test]
    fn a_tunable_parameter_changes_between_steps_and_the_state_stays() {
        let d = describe::<Spring>();
        let tunable: Vec<_> = d.tunables().map(|v| v.name.as_str()).collect();
        assert_eq!(tunable, ["k"]);
        let mut spring = configured(&[("x", Value::Real(0.01))]);
        let e = spring.set_tunable("k", 200.0).unwrap_err();
        assert_eq!(
            e.message,
            "parameter 'k' set during the run before initialize"
        );
        let mut out = [0.0; 2];
        spring
            .initialize(0.0, &[0.0, 1.0, f64::NAN], &mut out)
            .unwrap();
        spring
            .do_step(0.0, 0.5, &[0.02, 1.0, f64::NAN], &mut out)
            .unwrap();
        assert!((out[0] - 100.0 * 0.02).abs() < 1e-12);
        spring.set_tunable("k", 300.0).unwrap();
        spring
            .do_step(0.5, 0.5, &[0.0, 1.0, f64::NAN], &mut out)
            .unwrap();
        // x kept (0.02), k new.
        assert!((out[1] - 0.02).abs() < 1e-15);
        assert!((out[0] - 300.0 * 0.02).abs() < 1e-12);
        // Refused values leave the model as it was.
        let e = spring.set_tunable("k", 0.0).unwrap_err();
        assert_eq!(e.message, "parameter 'k' must be > 0, got 0");
        let e = spring.set_tunable("F_0", 1.0).unwrap_err();
        assert_eq!(
            e.message,
            "'F_0' is not a tunable parameter of spring (its tunable ones are k)"
        );
        spring
            .do_step(1.0, 0.0, &[0.0, 1.0, f64::NAN], &mut out)
            .unwrap();
        assert!((out[0] - 300.0 * 0.02).abs() < 1e-12);
        let mut unset = Adapter::<Spring>::default();
        assert_eq!(
            unset.set_tunable("k", 1.0).unwrap_err().message,
            "parameters were not set"
        );
    }

    #[test]
    fn calculated_parameters_are_named() {
        let spring = configured(&[]);
        assert_eq!(
            spring.calculated_parameters(),
            vec![("k_3".to_string(), 0.1)]
        );
    }

    #[test]
    fn a_kind_hosts_the_adapter() {
        let kind = crate::typed::kind::<Spring>();
        assert_eq!(kind.name, "spring");
        assert_eq!(
            (kind.describe)().fingerprint(),
            describe::<Spring>().fingerprint()
        );
        let mut component = (kind.instantiate)();
        component.set_parameters(&parameters(&[])).unwrap();
        let mut out = [0.0; 2];
        component
            .do_step(0.0, 1.0, &[1.0, 1.0, f64::NAN], &mut out)
            .unwrap();
        assert_eq!(out, [100.0, 1.0]);
    }
}
