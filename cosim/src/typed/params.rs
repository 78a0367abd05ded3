//! A model's parameters as a Rust struct. Each field is declared with its variable (name,
//! unit, default, description) and a [`Param`] that reads it once from the config's
//! [`Parameters`], checks it and converts it, so that a model is constructed from values it
//! can use as they are: `Option<f64>` for a number that may stay unset, an enum for a
//! choice, a curve for a table, a loaded table for a file.

use std::path::PathBuf;

use crate::description::{Variable, VariableType};
use crate::error::ComponentError;
use crate::typed::choice::Choice;
use crate::typed::ports::Ports;
use crate::values::{Parameters, Table, Value};

/// A struct of parameters declared with [`crate::parameters!`].
pub trait ParameterSet: Sized {
    /// The variables of the fields, in field order.
    fn variables() -> Vec<Variable>;

    /// Reads, checks and converts every field.
    fn from_parameters(parameters: &Parameters) -> Result<Self, ComponentError>;
}

type Reader<T> = Box<dyn Fn(&Parameters) -> Result<T, ComponentError>>;

/// How one field of a parameter set is declared and read: its variables (one, or a whole
/// group's) and how its value comes out of the [`Parameters`].
pub struct Param<T> {
    variables: Vec<Variable>,
    read: Reader<T>,
}

impl<T: 'static> Param<T> {
    /// A field written by hand: for parameters whose units the user chooses (a signal
    /// profile's), or that are read together.
    pub fn new(
        variables: Vec<Variable>,
        read: impl Fn(&Parameters) -> Result<T, ComponentError> + 'static,
    ) -> Self {
        Param {
            variables,
            read: Box::new(read),
        }
    }

    pub fn variables(&self) -> &[Variable] {
        &self.variables
    }

    pub fn into_variables(self) -> Vec<Variable> {
        self.variables
    }

    pub fn read(&self, parameters: &Parameters) -> Result<T, ComponentError> {
        (self.read)(parameters)
    }

    /// Converts the value once it is read — a table into a curve, a group into the type
    /// it describes — or refuses it.
    pub fn then<U: 'static>(
        self,
        convert: impl Fn(T) -> Result<U, ComponentError> + 'static,
    ) -> Param<U> {
        let read = self.read;
        Param::new(self.variables, move |p| convert(read(p)?))
    }

    /// The name for messages: the variable's, for a single-variable field.
    fn name(&self) -> String {
        self.variables
            .first()
            .map(|v| v.name.clone())
            .unwrap_or_default()
    }

    fn edit(mut self, change: impl Fn(Variable) -> Variable) -> Self {
        self.variables = self.variables.into_iter().map(change).collect();
        self
    }
}

/// A real parameter the config must set, unless it is given a default or made optional.
pub fn real(name: &'static str, unit: &'static str, description: &'static str) -> Param<f64> {
    Param::new(
        vec![Variable::parameter(name, unit, description)],
        move |p| p.real(name),
    )
}

pub fn integer(name: &'static str, unit: &'static str, description: &'static str) -> Param<i64> {
    let variable = Variable::parameter(name, unit, description).with_type(VariableType::Integer);
    Param::new(vec![variable], move |p| p.integer(name))
}

pub fn boolean(name: &'static str, description: &'static str) -> Param<bool> {
    let variable = Variable::parameter(name, "1", description).with_type(VariableType::Boolean);
    Param::new(vec![variable], move |p| p.boolean(name))
}

/// One of the words of `C`, parsed here, once.
pub fn choice<C: Choice>(name: &'static str, default: C, description: &'static str) -> Param<C> {
    let variable = Variable::choice(name, C::WORDS, default.word(), description);
    Param::new(vec![variable], move |p| {
        let word = p.text(name)?;
        C::from_word(word).ok_or_else(|| ComponentError::new(format!("unknown {name} '{word}'")))
    })
}

/// Rows of numbers, one SI unit per column.
pub fn table(
    name: &'static str,
    column_units: &'static [&'static str],
    description: &'static str,
) -> Param<Table> {
    let variable = Variable::table(name, column_units, description);
    Param::new(vec![variable], move |p| p.table(name).cloned())
}

/// A data file, its path already resolved against the config's folder.
pub fn file(name: &'static str, description: &'static str) -> Param<PathBuf> {
    Param::new(vec![Variable::file(name, description)], move |p| {
        p.text(name).map(PathBuf::from)
    })
}

/// Another parameter set, its variables in place of this field's.
pub fn group<S: ParameterSet + 'static>() -> Param<S> {
    Param::new(S::variables(), S::from_parameters)
}

/// The start values of the states `S` declares as outputs (each field a
/// [`crate::typed::ports::Port::state`]): they arrive with the parameters. The variables
/// are the outputs', so this field declares none.
pub fn start_values<S: Ports + 'static>() -> Param<S> {
    Param::new(Vec::new(), |p| {
        let mut values = Vec::with_capacity(S::LEN);
        for v in S::variables() {
            if !v.start_settable {
                return Err(ComponentError::new(format!(
                    "'{}' is not a state: it has no start value",
                    v.name
                )));
            }
            values.push(p.finite(&v.name)?);
        }
        Ok(S::read(&values))
    })
}

impl Param<f64> {
    pub fn default(self, value: f64) -> Self {
        self.edit(|v| v.default(value))
    }

    /// May change during a run (an override): the model takes the new value in
    /// [`crate::typed::Model::retune`], its checks applied as at set-up.
    pub fn tunable(self) -> Self {
        self.edit(Variable::tunable)
    }

    /// The other name a config may use, with the factor that converts it to this one.
    pub fn alias(self, name: &'static str, factor: f64) -> Self {
        self.edit(|v| v.alias(name, factor))
    }

    /// May stay unset: the field is `Option<f64>`, `None` when the config does not give it.
    /// Checks before this apply to a value given.
    pub fn optional(self) -> Param<Option<f64>> {
        let name = self.name();
        let read = self.read;
        Param::new(
            self.variables.into_iter().map(Variable::optional).collect(),
            move |p| match p.get(&name) {
                None => Ok(None),
                Some(_) => read(p).map(Some),
            },
        )
    }

    /// Plausible between `low` and `high` (SI, both included): shown by `describe`,
    /// checked by the config and by the model.
    pub fn range(self, low: f64, high: f64) -> Self {
        let checked = self.edit(|v| v.range(low, high));
        let variable = checked.variables.first().cloned();
        let read = checked.read;
        Param::new(checked.variables, move |p| {
            let x = read(p)?;
            match variable.as_ref().and_then(|v| v.out_of_range(x)) {
                Some(why) => Err(ComponentError::new(format!("parameter {why}"))),
                None => Ok(x),
            }
        })
    }

    /// Finite and strictly positive (a mass, a length, a gain).
    pub fn positive(self) -> Self {
        self.check("> 0", |x| x.is_finite() && x > 0.0)
    }

    /// Finite and not negative (a drag coefficient, a time).
    pub fn non_negative(self) -> Self {
        self.check(">= 0", |x| x.is_finite() && x >= 0.0)
    }

    pub fn finite(self) -> Self {
        self.check("finite", f64::is_finite)
    }

    fn check(self, wanted: &'static str, ok: fn(f64) -> bool) -> Self {
        let name = self.name();
        let read = self.read;
        Param::new(self.variables, move |p| {
            let x = read(p)?;
            if ok(x) {
                Ok(x)
            } else {
                Err(ComponentError::new(format!(
                    "parameter '{name}' must be {wanted}, got {x}"
                )))
            }
        })
    }
}

impl Param<i64> {
    pub fn default(self, value: i64) -> Self {
        self.edit(|v| v.with_start(Value::Integer(value)))
    }

    /// Plausible between `low` and `high` (both included): shown by `describe`, checked
    /// by the config and by the model, as a real parameter's range.
    pub fn range(self, low: i64, high: i64) -> Self {
        let checked = self.edit(|v| v.range(low as f64, high as f64));
        let variable = checked.variables.first().cloned();
        let read = checked.read;
        Param::new(checked.variables, move |p| {
            let n = read(p)?;
            match variable
                .as_ref()
                .and_then(|v| v.out_of_range_value(&Value::Integer(n)))
            {
                Some(why) => Err(ComponentError::new(format!("parameter {why}"))),
                None => Ok(n),
            }
        })
    }
}

impl Param<bool> {
    pub fn default(self, value: bool) -> Self {
        self.edit(|v| v.with_start(Value::Boolean(value)))
    }
}

impl Param<Table> {
    pub fn default(self, value: Table) -> Self {
        self.edit(|v| v.with_start(Value::Table(value.clone())))
    }
}

/// Declares a struct of parameters and implements [`ParameterSet`] for it. Each field is
/// `name: Type = param`, where `param` is a [`Param<Type>`] that declares its variable
/// and reads it; the attributes (derives, doc comments) are the struct's own:
///
/// ```
/// use cosim::typed::params::{self, ParameterSet};
///
/// cosim::parameters! {
///     /// A spring.
///     #[derive(Debug, PartialEq)]
///     pub struct Spring {
///         /// Stiffness [N/m].
///         pub k: f64 = params::real("k", "N/m", "stiffness").positive(),
///         /// Preload [N], none if not given.
///         pub preload: Option<f64> = params::real("F_0", "N", "preload").optional(),
///     }
/// }
///
/// let mut p = cosim::Parameters::new();
/// p.set("k", cosim::Value::Real(2e4));
/// assert_eq!(Spring::from_parameters(&p), Ok(Spring { k: 2e4, preload: None }));
/// assert_eq!(Spring::variables()[1].name, "F_0");
/// ```
#[macro_export]
macro_rules! parameters {
    (
        $(#[$attr:meta])*
        $vis:vis struct $name:ident {
            $( $(#[$field_attr:meta])* $field_vis:vis $field:ident : $ty:ty = $param:expr ),+ $(,)?
        }
    ) => {
        $(#[$attr])*
        $vis struct $name {
            $( $(#[$field_attr])* $field_vis $field: $ty, )+
        }

        impl $crate::typed::ParameterSet for $name {
            fn variables() -> ::std::vec::Vec<$crate::Variable> {
                let mut variables = ::std::vec::Vec::new();
                $(
                    let param: $crate::typed::Param<$ty> = $param;
                    variables.extend(param.into_variables());
                )+
                variables
            }

            fn from_parameters(
                parameters: &$crate::Parameters,
            ) -> ::std::result::Result<Self, $crate::ComponentError> {
                ::std::result::Result::Ok($name {
                    $( $field: {
                        let param: $crate::typed::Param<$ty> = $param;
                        param.read(parameters)?
                    }, )+
                })
            }
        }
    };
}
