//! A model's inputs, outputs and calculated parameters as Rust structs: fields of `f64` (or
//! `Option<f64>` for an input that may stay unconnected, or a group of such fields), used
//! by name in the model. The field order is the wire order: a struct is read from and
//! written to the transport's `f64` slices by position, here and nowhere else.

use std::marker::PhantomData;

use crate::description::Variable;

/// What fills a run of consecutive slots of an `f64` slice.
pub trait PortValue: Sized {
    /// The number of slots.
    const LEN: usize;

    /// From `values[..LEN]` (`values` holds at least `LEN`).
    fn read(values: &[f64]) -> Self;

    /// Into `values[..LEN]` (`values` holds at least `LEN`).
    fn write(&self, values: &mut [f64]);
}

/// A struct of ports declared with [`crate::ports!`] (or `()`, for none).
pub trait Ports: PortValue {
    /// The variables of the fields, in field (wire) order.
    fn variables() -> Vec<Variable>;
}

impl PortValue for f64 {
    const LEN: usize = 1;

    #[inline]
    fn read(values: &[f64]) -> Self {
        values[0]
    }

    #[inline]
    fn write(&self, values: &mut [f64]) {
        values[0] = *self;
    }
}

/// An optional input: NaN on the wire, the value an unconnected one carries, is `None`.
impl PortValue for Option<f64> {
    const LEN: usize = 1;

    #[inline]
    fn read(values: &[f64]) -> Self {
        Some(values[0]).filter(|x| !x.is_nan())
    }

    #[inline]
    fn write(&self, values: &mut [f64]) {
        values[0] = self.unwrap_or(f64::NAN);
    }
}

impl PortValue for () {
    const LEN: usize = 0;

    fn read(_values: &[f64]) -> Self {}

    fn write(&self, _values: &mut [f64]) {}
}

impl Ports for () {
    fn variables() -> Vec<Variable> {
        Vec::new()
    }
}

/// How one field of a port struct is declared: its variable, or a group's variables.
/// Only the description uses it; reading and writing go by the field's type.
pub struct Port<T> {
    variables: Vec<Variable>,
    value: PhantomData<fn() -> T>,
}

impl<T> Port<T> {
    fn of(variables: Vec<Variable>) -> Self {
        Port {
            variables,
            value: PhantomData,
        }
    }

    pub fn into_variables(self) -> Vec<Variable> {
        self.variables
    }

    fn edit(mut self, change: impl Fn(Variable) -> Variable) -> Self {
        self.variables = self.variables.into_iter().map(change).collect();
        self
    }
}

/// An input that must be connected (or given a start value), unless given a default.
pub fn input(name: &'static str, unit: &'static str, description: &'static str) -> Port<f64> {
    Port::of(vec![Variable::input(name, unit, description)])
}

pub fn output(name: &'static str, unit: &'static str, description: &'static str) -> Port<f64> {
    Port::of(vec![Variable::output(name, unit, description)])
}

/// A design result, reported once after set-up ([`crate::typed::Model::calculated`]).
pub fn calculated(name: &'static str, unit: &'static str, description: &'static str) -> Port<f64> {
    Port::of(vec![Variable::calculated(name, unit, description)])
}

/// Another port struct, its variables in place of this field's.
pub fn group<S: Ports>() -> Port<S> {
    Port::of(S::variables())
}

impl Port<f64> {
    /// The value of an input that is not connected.
    pub fn default(self, value: f64) -> Self {
        self.edit(|v| v.default(value))
    }

    /// Plausible start values between `low` and `high` (SI): checked by the config.
    pub fn range(self, low: f64, high: f64) -> Self {
        self.edit(|v| v.range(low, high))
    }

    /// An output that is a state, with the start value a config may change (it arrives
    /// with the parameters: [`crate::typed::params::start_values`]).
    pub fn state(self, start: f64) -> Self {
        self.edit(|v| v.state(start))
    }

    /// An enumerated output: what its integer values mean (`(0, "speed")`), shown as
    /// text by the log's MDF 4 copy.
    pub fn labels(self, labels: &[(i64, &str)]) -> Self {
        self.edit(|v| v.labels(labels))
    }

    /// An input that may stay unconnected, with no default: the field is `Option<f64>`.
    pub fn optional(self) -> Port<Option<f64>> {
        Port::of(self.variables.into_iter().map(Variable::optional).collect())
    }
}

/// Declares a struct of ports and implements [`Ports`] for it. Each field is
/// `name: Type = port`, where `port` is a [`Port<Type>`] that declares its variable; the
/// attributes (derives, doc comments) are the struct's own:
///
/// ```
/// use cosim::typed::{ports, PortValue, Ports};
///
/// cosim::ports! {
///     /// What a spring reports.
///     #[derive(Debug, PartialEq)]
///     pub struct SpringOutputs {
///         pub force: f64 = ports::output("F", "N", "spring force"),
///         pub travel: f64 = ports::output("x", "m", "compression").state(0.0),
///     }
/// }
///
/// let mut wire = [0.0; 2];
/// SpringOutputs { force: 10.0, travel: 5e-4 }.write(&mut wire);
/// assert_eq!(wire, [10.0, 5e-4]);
/// assert_eq!(SpringOutputs::variables()[0].name, "F");
/// ```
#[macro_export]
macro_rules! ports {
    (
        $(#[$attr:meta])*
        $vis:vis struct $name:ident {
            $( $(#[$field_attr:meta])* $field_vis:vis $field:ident : $ty:ty = $port:expr ),+ $(,)?
        }
    ) => {
        $(#[$attr])*
        $vis struct $name {
            $( $(#[$field_attr])* $field_vis $field: $ty, )+
        }

        impl $crate::typed::PortValue for $name {
            const LEN: usize = 0 $( + <$ty as $crate::typed::PortValue>::LEN )+;

            #[inline]
            fn read(values: &[f64]) -> Self {
                let mut at = 0;
                let ports = $name {
                    $( $field: {
                        let value = <$ty as $crate::typed::PortValue>::read(&values[at..]);
                        at += <$ty as $crate::typed::PortValue>::LEN;
                        value
                    }, )+
                };
                let _ = at;
                ports
            }

            #[inline]
            fn write(&self, values: &mut [f64]) {
                let mut at = 0;
                $(
                    $crate::typed::PortValue::write(&self.$field, &mut values[at..]);
                    at += <$ty as $crate::typed::PortValue>::LEN;
                )+
                let _ = at;
            }
        }

        impl $crate::typed::Ports for $name {
            fn variables() -> ::std::vec::Vec<$crate::Variable> {
                let mut variables = ::std::vec::Vec::new();
                $(
                    let port: $crate::typed::Port<$ty> = $port;
                    variables.extend(port.into_variables());
                )+
                variables
            }
        }
    };
}
