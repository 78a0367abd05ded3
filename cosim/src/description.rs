//! Model description: what a component exposes, in the spirit of an FMU's
//! `modelDescription.xml` — named variables with causality, type, unit and start value.

use crate::values::{Parameters, Value};

/// What a variable is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Fixed for the run, set before initialisation.
    Parameter,
    /// Derived by the component from its parameters (a design result such as `l_f` for a
    /// target understeer gradient); reported, never set.
    CalculatedParameter,
    /// Read by the component every step; connected to another component's output.
    Input,
    /// Produced by the component every step.
    Output,
    /// Internal; may have a settable start value (a state that is not an output).
    Local,
}

impl Causality {
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculated parameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
        }
    }

    /// "a parameter", "an input", … for messages.
    pub fn with_article(self) -> String {
        let word = self.as_str();
        let article = if word.starts_with(['a', 'e', 'i', 'o', 'u']) {
            "an"
        } else {
            "a"
        };
        format!("{article} {word}")
    }
}

/// The type of a variable's value. Inputs and outputs are always `Real` (the transport
/// carries `f64`); integer-valued signals such as a gear are reals with unit `1`.
#[derive(Debug, Clone, PartialEq)]
pub enum VariableType {
    Real,
    Integer,
    Boolean,
    /// One of a fixed set of words.
    Choice(Vec<String>),
    /// Rows of numbers; one SI unit per column.
    Table(Vec<String>),
    /// A path to a data file, relative to the config file that names it.
    File,
}

impl VariableType {
    pub fn name(&self) -> &'static str {
        match self {
            VariableType::Real => "real",
            VariableType::Integer => "integer",
            VariableType::Boolean => "boolean",
            VariableType::Choice(_) => "choice",
            VariableType::Table(_) => "table",
            VariableType::File => "file",
        }
    }
}

/// One variable of a component.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub causality: Causality,
    pub ty: VariableType,
    /// SI unit symbol from [`crate::units::UNITS`] (`"1"` for dimensionless).
    pub unit: String,
    /// Default value. A parameter without one must be set by the config; an input without
    /// one must be connected (or given a start value).
    pub start: Option<Value>,
    /// Whether a config may set the start value of this output or local (a state).
    pub start_settable: bool,
    /// A parameter that may stay unset or an input that may stay unconnected, with no
    /// default: a typed model sees `None`. See [`Variable::optional`] for its `start`.
    pub optional: bool,
    /// Another name a config may use, with the factor that converts it to this variable
    /// (`C_f_axle` for the per-tire `C_f`: factor 0.5).
    pub alias: Option<(String, f64)>,
    pub description: String,
    /// The plausible values of a real parameter or start value, SI, both ends included: a
    /// config outside them is refused (a mass of 1e-300 kg is a typo, not a car).
    pub range: Option<(f64, f64)>,
    /// What the integer values of an enumerated output mean (`0 = "speed"`): the log's
    /// MDF 4 copy shows them as text. Empty for an ordinary number.
    pub labels: Vec<(i64, String)>,
    /// A real parameter the component takes a new value of between steps
    /// ([`crate::Component::set_tunable`]), keeping its state: what an override may hold.
    pub tunable: bool,
}

impl Variable {
    /// A real variable; the constructors below name its causality.
    pub fn new(
        name: impl Into<String>,
        causality: Causality,
        unit: impl Into<String>,
        description: impl Into<String>,
    ) -> Self {
        Variable {
            name: name.into(),
            causality,
            ty: VariableType::Real,
            unit: unit.into(),
            start: None,
            start_settable: false,
            optional: false,
            range: None,
            alias: None,
            description: description.into(),
            labels: Vec::new(),
            tunable: false,
        }
    }

    /// Marks a real parameter as tunable: changed between steps by an override, the
    /// component keeping its state ([`Variable::tunable`]).
    pub fn tunable(mut self) -> Self {
        self.tunable = true;
        self
    }

    /// Whether an override may set this variable during a run: a tunable real parameter.
    pub fn is_tunable(&self) -> bool {
        self.tunable && self.causality == Causality::Parameter && self.ty == VariableType::Real
    }

    /// An enumerated variable: `labels` say what its integer values mean.
    pub fn labels(mut self, labels: &[(i64, &str)]) -> Self {
        self.labels = labels.iter().map(|&(v, l)| (v, l.to_string())).collect();
        self
    }

    /// A real parameter that the config must set.
    pub fn parameter(name: &'static str, unit: &'static str, description: &'static str) -> Self {
        Self::new(name, Causality::Parameter, unit, description)
    }

    /// A parameter chosen among fixed words, with its default.
    pub fn choice(
        name: &'static str,
        choices: &'static [&'static str],
        default: &'static str,
        description: &'static str,
    ) -> Self {
        Variable {
            ty: VariableType::Choice(choices.iter().map(|c| c.to_string()).collect()),
            start: Some(Value::Text(default.to_string())),
            ..Self::new(name, Causality::Parameter, "1", description)
        }
    }

    /// A table parameter (rows of numbers, one SI unit per column).
    pub fn table(
        name: &'static str,
        column_units: &'static [&'static str],
        description: &'static str,
    ) -> Self {
        Variable {
            ty: VariableType::Table(column_units.iter().map(|u| u.to_string()).collect()),
            ..Self::new(name, Causality::Parameter, "1", description)
        }
    }

    /// A data-file parameter.
    pub fn file(name: &'static str, description: &'static str) -> Self {
        Variable {
            ty: VariableType::File,
            ..Self::new(name, Causality::Parameter, "1", description)
        }
    }

    pub fn calculated(name: &'static str, unit: &'static str, description: &'static str) -> Self {
        Self::new(name, Causality::CalculatedParameter, unit, description)
    }

    /// An input that must be connected (or given a start value).
    pub fn input(name: &'static str, unit: &'static str, description: &'static str) -> Self {
        Self::new(name, Causality::Input, unit, description)
    }

    pub fn output(name: &'static str, unit: &'static str, description: &'static str) -> Self {
        Self::new(name, Causality::Output, unit, description)
    }

    pub fn local(name: &'static str, unit: &'static str, description: &'static str) -> Self {
        Self::new(name, Causality::Local, unit, description)
    }

    /// Gives a real variable a default: a parameter the config may leave at it, or an input
    /// that may stay unconnected.
    pub fn default(mut self, value: f64) -> Self {
        self.start = Some(Value::Real(value));
        self
    }

    /// Marks a parameter that may stay unset, or an input that may stay unconnected, with
    /// no default. An optional parameter has no start value (a typed model sees `None`);
    /// an optional input starts as NaN, the value an unconnected input carries on the
    /// wire, which has only `f64`.
    pub fn optional(mut self) -> Self {
        self.start = (self.causality == Causality::Input).then_some(Value::Real(f64::NAN));
        self.optional = true;
        self
    }

    /// Whether a config must give this parameter or input a value: it has neither a
    /// default nor is it optional.
    pub fn is_required(&self) -> bool {
        self.start.is_none() && !self.optional
    }

    /// The plausible values, SI, both ends included (see [`Variable::range`]).
    pub fn range(mut self, low: f64, high: f64) -> Self {
        self.range = Some((low, high));
        self
    }

    /// Why `x` is outside the plausible range, if it is.
    pub fn out_of_range(&self, x: f64) -> Option<String> {
        let (low, high) = self.range?;
        let inside = x >= low && x <= high;
        (!inside).then(|| self.outside(&crate::display::exact(x), low, high))
    }

    /// Why a real or integer value is outside the plausible range, if it is (other values
    /// have none). An integer is shown as written, not rounded to a double.
    pub fn out_of_range_value(&self, value: &Value) -> Option<String> {
        match value {
            Value::Real(x) => self.out_of_range(*x),
            Value::Integer(n) => {
                let (low, high) = self.range?;
                // The bounds are whole numbers far below 2^53, exact as doubles.
                let inside = (low..=high).contains(&(*n as f64));
                (!inside).then(|| self.outside(&n.to_string(), low, high))
            }
            _ => None,
        }
    }

    fn outside(&self, shown_value: &str, low: f64, high: f64) -> String {
        let shown = crate::display::exact;
        // A pure number ("1") reads better with no unit after it.
        let unit = match self.unit.as_str() {
            "" | "1" => String::new(),
            unit => format!(" {unit}"),
        };
        // A range open at one end (an FMU's `max` without a `min`) names its one bound.
        match (low.is_finite(), high.is_finite()) {
            (false, true) => format!(
                "{} = {shown_value}{unit} is above its plausible maximum {}{unit}",
                self.name,
                shown(high),
            ),
            (true, false) => format!(
                "{} = {shown_value}{unit} is below its plausible minimum {}{unit}",
                self.name,
                shown(low),
            ),
            _ => format!(
                "{} = {shown_value}{unit} is outside its plausible range {} to {}{unit}",
                self.name,
                shown(low),
                shown(high),
            ),
        }
    }

    /// Marks an output or local as a state whose start value the config may set.
    pub fn state(mut self, start: f64) -> Self {
        self.start = Some(Value::Real(start));
        self.start_settable = true;
        self
    }

    pub fn with_type(mut self, ty: VariableType) -> Self {
        self.ty = ty;
        self
    }

    pub fn with_start(mut self, value: Value) -> Self {
        self.start = Some(value);
        self
    }

    pub fn alias(mut self, name: &'static str, factor: f64) -> Self {
        self.alias = Some((name.to_string(), factor));
        self
    }
}

/// Where a component's outputs sit in time after `do_step(t_k, h)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepTiming {
    /// Sampled and held (controllers, sources): `do_step(t_k, h)` reads the inputs at
    /// `t_k` and produces the outputs held over `[t_k, t_k + h)`. Outputs may depend on
    /// the inputs of the same instant, so the master steps these in dependency order.
    Discrete,
    /// Integrated (plants): outputs are functions of the state; `do_step(t_k, h)`
    /// integrates over `[t_k, t_k + h)` with the inputs held and leaves the outputs at
    /// `t_k + h`. `initialize` leaves them at `t_0`.
    Continuous,
}

/// What kind of process hosts a component: shown as the process name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Plant,
    Controller,
    Source,
    /// A Functional Mock-up Unit, whatever it models.
    Fmu,
}

impl Role {
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Plant => "plant",
            Role::Controller => "controller",
            Role::Source => "source",
            Role::Fmu => "fmu",
        }
    }
}

/// A unit a variable declares that the bench does not accept
/// ([`ModelDescription::unit_issues`]).
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub struct UnitProblem {
    /// The component kind.
    pub kind: String,
    pub variable: String,
    /// The table column (from 1) whose unit it is; `None` for the variable's own unit.
    pub column: Option<usize>,
    pub unit: String,
    /// The SI unit to declare instead; `None` for a unit the bench does not know.
    pub si: Option<&'static str>,
}

impl std::fmt::Display for UnitProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let UnitProblem {
            kind,
            variable,
            column,
            unit,
            si,
        } = self;
        write!(f, "component kind '{kind}': variable '{variable}'")?;
        if let Some(column) = column {
            write!(f, " (column {column})")?;
        }
        match si {
            None => write!(
                f,
                ": unit '{unit}' is not a unit the bench knows (they are listed by `orchestrator describe --units`)"
            ),
            Some(si) => write!(
                f,
                ": unit '{unit}' is not SI; declare '{si}' (a config may still give {unit})"
            ),
        }
    }
}

/// Everything the orchestrator needs to know about a component kind before running it.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDescription {
    pub kind: String,
    pub role: Role,
    pub timing: StepTiming,
    pub summary: String,
    pub variables: Vec<Variable>,
}

impl ModelDescription {
    /// What is wrong with the units the variables declare: every unit comes from the
    /// closed list [`crate::units::UNITS`], and a variable declares an SI one (a row that
    /// is its own SI unit; configs may still give the others).
    pub fn unit_issues(&self) -> Vec<UnitProblem> {
        let mut problems = Vec::new();
        for v in &self.variables {
            let mut declared = vec![(v.unit.as_str(), None)];
            if let VariableType::Table(columns) = &v.ty {
                declared.extend(
                    columns
                        .iter()
                        .enumerate()
                        .map(|(i, u)| (u.as_str(), Some(i + 1))),
                );
            }
            for (unit, column) in declared {
                let si = match crate::units::find(unit) {
                    None => None,
                    Some(u) if u.si != u.symbol => Some(u.si),
                    Some(_) => continue,
                };
                problems.push(UnitProblem {
                    kind: self.kind.clone(),
                    variable: v.name.clone(),
                    column,
                    unit: unit.to_string(),
                    si,
                });
            }
        }
        problems
    }

    /// [`ModelDescription::unit_issues`] as messages, one each.
    pub fn unit_problems(&self) -> Vec<String> {
        self.unit_issues().iter().map(ToString::to_string).collect()
    }

    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    pub fn with_causality(&self, causality: Causality) -> impl Iterator<Item = &Variable> {
        self.variables
            .iter()
            .filter(move |v| v.causality == causality)
    }

    /// Inputs in the order of the `inputs` slice of `do_step`.
    pub fn inputs(&self) -> impl Iterator<Item = &Variable> {
        self.with_causality(Causality::Input)
    }

    /// Outputs in the order of the `outputs` slice of `do_step`.
    pub fn outputs(&self) -> impl Iterator<Item = &Variable> {
        self.with_causality(Causality::Output)
    }

    pub fn input_index(&self, name: &str) -> Option<usize> {
        self.inputs().position(|v| v.name == name)
    }

    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs().position(|v| v.name == name)
    }

    /// The tunable parameters, in description order: an override's
    /// `Port::Parameter(i)` is the `i`-th of them.
    pub fn tunables(&self) -> impl Iterator<Item = &Variable> {
        self.variables.iter().filter(|v| v.is_tunable())
    }

    /// Every parameter and settable state that has a default, at that default: what a
    /// component is given before a config sets anything. Optional parameters are left out.
    pub fn default_parameters(&self) -> Parameters {
        let mut parameters = Parameters::new();
        for v in &self.variables {
            let settable = v.causality == Causality::Parameter || v.start_settable;
            if let (true, false, Some(start)) = (settable, v.optional, &v.start) {
                parameters.set(v.name.as_str(), start.clone());
            }
        }
        parameters
    }

    /// A stable digest of the description, exchanged in the handshake so that a
    /// component process built from other code is refused.
    pub fn fingerprint(&self) -> u64 {
        let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
        let text = format!("{:?}", self);
        for byte in text.bytes() {
            hash ^= u64::from(byte);
            hash = hash.wrapping_mul(0x0100_0000_01b3);
        }
        hash
    }
}
