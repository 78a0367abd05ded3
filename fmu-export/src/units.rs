//! The bench's SI unit symbols (`N*m/(rad/s)`, `%/(m/s^2)` …) as FMI unit definitions:
//! exponents of the SI base units (and rad), a factor, and the display units the bench's
//! unit catalogue knows for that dimension.

use cosim::units::UNITS;

pub use cosim::base_units::{parse, BaseUnit};

/// The non-zero exponents of `unit` as FMI attributes, in the schema's order, then its
/// factor.
pub fn attributes(unit: &BaseUnit) -> Vec<(&'static str, String)> {
    let mut out: Vec<(&'static str, String)> = cosim::base_units::EXPONENT_NAMES
        .into_iter()
        .zip(unit.exponents)
        .filter(|(_, exponent)| *exponent != 0)
        .map(|(name, exponent)| (name, exponent.to_string()))
        .collect();
    if unit.factor != 1.0 {
        out.push(("factor", crate::number::number(unit.factor)));
    }
    out
}

/// The units the bench's catalogue offers for values in SI unit `si`, other than `si`
/// itself, with the FMI display factor (`display = factor · value`).
pub fn display_units(si: &str) -> Vec<(&'static str, f64)> {
    UNITS
        .iter()
        .filter(|u| u.si == si && u.symbol != si)
        .map(|u| (u.symbol, cosim::display::convert(si, u.symbol).0))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_units_of_an_angle() {
        let shown = display_units("rad");
        assert_eq!(shown, vec![("deg", 180.0 / std::f64::consts::PI)]);
        assert!(display_units("kg*m^2").is_empty());
    }
}
