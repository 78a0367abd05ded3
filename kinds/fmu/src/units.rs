//! An FMU's units in the bench's terms. The bench is SI inside; an FMU declares each unit by
//! name and, usually, by its SI base-unit exponents with a factor and offset
//! (`value_SI = factor · value + offset`). A unit is matched to the bench's SI unit of the
//! same dimension, and the FMU's values are converted at its boundary, once per value.

use cosim::units;

pub use cosim::base_units::Dimension;

/// How an FMU's value in its unit becomes a bench value in the SI unit `si`.
#[derive(Debug, Clone, PartialEq)]
pub struct UnitMap {
    /// The bench's SI unit.
    pub si: String,
    pub factor: f64,
    pub offset: f64,
    /// Why the unit could not be matched, when it could not (then it is `1`, as is).
    pub note: Option<String>,
}

impl UnitMap {
    pub fn identity(si: &str) -> Self {
        UnitMap {
            si: si.to_string(),
            factor: 1.0,
            offset: 0.0,
            note: None,
        }
    }

    /// The bench value of an FMU value.
    pub fn to_si(&self, value: f64) -> f64 {
        if self.factor == 1.0 && self.offset == 0.0 {
            value
        } else {
            self.factor * value + self.offset
        }
    }

    /// The FMU value of a bench value.
    pub fn from_si(&self, value: f64) -> f64 {
        if self.factor == 1.0 && self.offset == 0.0 {
            value
        } else {
            (value - self.offset) / self.factor
        }
    }
}

/// The dimension of a bench SI unit symbol (`N*m/(rad/s)`), if every part is known.
pub fn dimension_of(symbol: &str) -> Option<Dimension> {
    cosim::base_units::parse(symbol).ok().map(|b| b.exponents)
}

/// The bench's SI unit of a dimension.
pub fn si_unit_of(dimension: &Dimension) -> Option<&'static str> {
    units::UNITS
        .iter()
        .filter(|u| u.factor == 1.0 && u.symbol == u.si)
        .find(|u| dimension_of(u.symbol).as_ref() == Some(dimension))
        .map(|u| u.symbol)
}

/// Maps an FMU unit:
/// 1. a name the bench knows: its own conversion (`km/h` to `m/s`);
/// 2. by the FMU's base-unit definition to the bench's SI unit of that dimension (`m/s2`
///    to `m/s^2`), or, where the bench has none (volts, ohms, kelvin), kept by its name
///    when it is coherent SI (factor 1, no offset: `V`, `N.m/A`) and else converted to
///    the coherent SI unit of its dimension (`mV` to `V`, `degC` to `K`);
/// 3. without a definition, by its name if that is an SI symbol ([`cosim::base_units`]);
/// 4. else kept as it is, by name, with a note: it connects only to the same name.
pub fn map_unit(name: &str, definition: Option<(Dimension, f64, f64)>) -> UnitMap {
    if let Some(u) = units::find(name) {
        return UnitMap {
            si: u.si.to_string(),
            factor: u.factor,
            offset: 0.0,
            note: None,
        };
    }
    let parsed = cosim::base_units::parse(name).ok();
    let definition = definition.or(parsed.map(|b| (b.exponents, b.factor, 0.0)));
    if let Some((dimension, factor, offset)) = definition {
        let si = match si_unit_of(&dimension) {
            Some(si) => si.to_string(),
            None if factor == 1.0 && offset == 0.0 && named_as(name, &dimension) => {
                name.to_string()
            }
            None => cosim::base_units::symbol_of(&dimension),
        };
        return UnitMap {
            si,
            factor,
            offset,
            note: None,
        };
    }
    UnitMap {
        si: name.to_string(),
        factor: 1.0,
        offset: 0.0,
        note: Some(format!(
            "unit '{name}' is neither one of the bench's nor defined in SI base units by the FMU: its values are taken as they are, and it connects only to the same unit"
        )),
    }
}

/// Whether `name` reads as a coherent unit of `dimension` (then it can name its values).
fn named_as(name: &str, dimension: &Dimension) -> bool {
    cosim::base_units::parse(name).is_ok_and(|b| b.exponents == *dimension && b.factor == 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bench_units_have_dimensions() {
        assert_eq!(dimension_of("m/s^2"), Some([0, 1, -2, 0, 0, 0, 0, 0]));
        assert_eq!(
            dimension_of("N*m/(rad/s)"),
            Some([1, 2, -1, 0, 0, 0, 0, -1])
        );
        assert_eq!(dimension_of("kg*m^2"), Some([1, 2, 0, 0, 0, 0, 0, 0]));
        assert_eq!(dimension_of("furlong"), None);
        // Every SI unit of the catalogue parses, and two of them never share a dimension
        // (else the match would be ambiguous) — but for the dimensionless ones.
        let mut seen: Vec<(Dimension, &str)> = Vec::new();
        for u in units::UNITS.iter().filter(|u| u.symbol == u.si) {
            let d = dimension_of(u.symbol).unwrap_or_else(|| panic!("{}", u.symbol));
            if d != [0; 8] {
                assert!(
                    !seen.iter().any(|(e, _)| *e == d),
                    "{} has the dimension of another SI unit",
                    u.symbol
                );
            }
            seen.push((d, u.symbol));
        }
    }

    #[test]
    fn fmu_units_map_to_si_with_their_conversion() {
        // Known by name: the bench's conversion.
        let kph = map_unit("km/h", None);
        assert_eq!(kph.si, "m/s");
        assert_eq!(kph.to_si(36.0), 10.0);
        // Unknown name, defined by base units: bar as 1e5 Pa.
        let bar = map_unit("myBar", Some(([1, -1, -2, 0, 0, 0, 0, 0], 1e5, 0.0)));
        assert_eq!(bar.si, "Pa");
        assert_eq!(bar.to_si(2.0), 2e5);
        assert_eq!(bar.from_si(2e5), 2.0);
        // Neither: kept by its name, said so.
        let odd = map_unit("parsec/fortnight", None);
        assert_eq!(odd.si, "parsec/fortnight");
        assert!(odd.note.is_some());
        // Degrees Celsius to kelvin, with its offset.
        let celsius = map_unit("degC", Some(([0, 0, 0, 0, 1, 0, 0, 0], 1.0, 273.15)));
        assert_eq!(celsius.si, "K");
        assert_eq!(celsius.to_si(20.0), 293.15);
        // Electrical units a Modelica tool writes: kept by name where coherent, else
        // converted to the coherent unit.
        let volt = map_unit("V", Some(([1, 2, -3, -1, 0, 0, 0, 0], 1.0, 0.0)));
        assert_eq!((volt.si.as_str(), volt.note.as_ref()), ("V", None));
        let torque_constant = map_unit("N.m/A", Some(([1, 2, -2, -1, 0, 0, 0, 0], 1.0, 0.0)));
        assert_eq!(torque_constant.si, "N.m/A");
        let millivolt = map_unit("mV", Some(([1, 2, -3, -1, 0, 0, 0, 0], 1e-3, 0.0)));
        assert_eq!(millivolt.si, "V");
        assert_eq!(millivolt.to_si(1500.0), 1.5);
        // No definition, but an SI name: understood all the same.
        let ohm = map_unit("Ohm", None);
        assert_eq!((ohm.si.as_str(), ohm.factor), ("Ohm", 1.0));
        let per_kelvin = map_unit("1/K", None);
        assert_eq!(per_kelvin.si, "1/K");
    }
}
