//! Units: every variable is SI inside the code; configs may state other units, which are
//! converted once, when the scenario is loaded.

/// A unit the bench knows: its symbol, the SI unit of the same dimension, and the factor
/// that converts a value in this unit into that SI unit (`si = value * factor`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unit {
    pub symbol: &'static str,
    pub si: &'static str,
    pub factor: f64,
}

/// Standard gravity [m/s²], used by the `g` and `deg/g` units.
pub const STANDARD_GRAVITY: f64 = 9.80665;

const DEG: f64 = std::f64::consts::PI / 180.0;

const fn unit(symbol: &'static str, si: &'static str, factor: f64) -> Unit {
    Unit { symbol, si, factor }
}

/// Every unit a config may use. The SI units variables declare are the rows with factor 1.
pub const UNITS: &[Unit] = &[
    unit("1", "1", 1.0),
    unit("%", "%", 1.0),
    unit("rad", "rad", 1.0),
    unit("deg", "rad", DEG),
    unit("rad/s", "rad/s", 1.0),
    unit("deg/s", "rad/s", DEG),
    unit("rpm", "rad/s", 2.0 * std::f64::consts::PI / 60.0),
    unit("rad/s^2", "rad/s^2", 1.0),
    unit("1/s^2", "1/s^2", 1.0),
    unit("deg/s^2", "rad/s^2", DEG),
    unit("m", "m", 1.0),
    unit("mm", "m", 1e-3),
    unit("cm", "m", 1e-2),
    unit("km", "m", 1e3),
    unit("m/s", "m/s", 1.0),
    unit("km/h", "m/s", 1.0 / 3.6),
    unit("kph", "m/s", 1.0 / 3.6),
    unit("m/s^2", "m/s^2", 1.0),
    unit("g", "m/s^2", STANDARD_GRAVITY),
    unit("m/s^3", "m/s^3", 1.0),
    unit("s", "s", 1.0),
    unit("ms", "s", 1e-3),
    unit("1/s", "1/s", 1.0),
    unit("Hz", "1/s", 1.0),
    unit("1/m", "1/m", 1.0),
    unit("rad/m", "rad/m", 1.0),
    unit("kg", "kg", 1.0),
    unit("t", "kg", 1e3),
    unit("kg*m^2", "kg*m^2", 1.0),
    unit("kg/m", "kg/m", 1.0),
    unit("N", "N", 1.0),
    unit("kN", "N", 1e3),
    unit("N/rad", "N/rad", 1.0),
    unit("N/deg", "N/rad", 1.0 / DEG),
    unit("N*m", "N*m", 1.0),
    unit("N*m/Pa", "N*m/Pa", 1.0),
    unit("N*m/(rad/s)", "N*m/(rad/s)", 1.0),
    unit("N*m/rpm", "N*m/(rad/s)", 30.0 / std::f64::consts::PI),
    // CommonRoad's vehicle parameters (plant/src/commonroad/parameters.rs).
    unit("m/s^4", "m/s^4", 1.0),
    unit("1/(m*s)", "1/(m*s)", 1.0),
    unit("1/(m*s^2)", "1/(m*s^2)", 1.0),
    unit("rad/m^2", "rad/m^2", 1.0),
    unit("N/m", "N/m", 1.0),
    unit("N*s/m", "N*s/m", 1.0),
    unit("N*m/rad", "N*m/rad", 1.0),
    unit("m/N", "m/N", 1.0),
    unit("Pa", "Pa", 1.0),
    unit("kPa", "Pa", 1e3),
    unit("MPa", "Pa", 1e6),
    unit("bar", "Pa", 1e5),
    unit("rad/(m/s^2)", "rad/(m/s^2)", 1.0),
    unit("deg/(m/s^2)", "rad/(m/s^2)", DEG),
    unit("deg/g", "rad/(m/s^2)", DEG / STANDARD_GRAVITY),
    unit("%/(m/s^2)", "%/(m/s^2)", 1.0),
    unit("%/(m/s)", "%/(m/s)", 1.0),
    unit("Pa/(m/s^2)", "Pa/(m/s^2)", 1.0),
    unit("MPa/(m/s^2)", "Pa/(m/s^2)", 1e6),
    unit("Pa/(m/s)", "Pa/(m/s)", 1.0),
    unit("MPa/(m/s)", "Pa/(m/s)", 1e6),
];

/// Key suffixes that carry a unit, as the scenario conventions allow (`delta_f_deg = 6`,
/// a verdict's `max_deg = 10` or `from_s = 5`). A key is first looked up as written, then
/// with each suffix taken off in this order (longer suffixes first).
pub const KEY_SUFFIXES: &[(&str, &str)] = &[
    ("_deg_per_g", "deg/g"),
    ("_deg_per_s", "deg/s"),
    ("_deg", "deg"),
    ("_kph", "km/h"),
    ("_MPa", "MPa"),
    ("_percent", "%"),
    ("_ms", "ms"),
    ("_s", "s"),
    ("_m", "m"),
    ("_g", "g"),
];

/// Looks a unit up by its symbol.
pub fn find(symbol: &str) -> Option<&'static Unit> {
    UNITS.iter().find(|u| u.symbol == symbol)
}

/// Why a value in one unit cannot be given to a variable in another.
#[derive(Debug, Clone, PartialEq)]
pub enum UnitError {
    Unknown(String),
    Incompatible { given: String, expected: String },
}

impl std::fmt::Display for UnitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            UnitError::Unknown(s) => write!(f, "unknown unit '{s}'"),
            UnitError::Incompatible { given, expected } => {
                write!(f, "unit '{given}' cannot be converted to '{expected}'")
            }
        }
    }
}

/// The factor that converts a value given in `given` into the SI unit `si` a variable
/// declares.
pub fn factor_to_si(given: &str, si: &str) -> Result<f64, UnitError> {
    let unit = find(given).ok_or_else(|| UnitError::Unknown(given.to_string()))?;
    if unit.si != si {
        return Err(UnitError::Incompatible {
            given: given.to_string(),
            expected: si.to_string(),
        });
    }
    Ok(unit.factor)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_si_unit_is_its_own_row() {
        for u in UNITS {
            let si = find(u.si).expect("SI unit listed");
            assert_eq!(si.factor, 1.0, "{}", u.symbol);
            assert_eq!(si.si, si.symbol);
        }
        for (_, symbol) in KEY_SUFFIXES {
            assert!(find(symbol).is_some());
        }
    }

    #[test]
    fn conversions() {
        assert_eq!(factor_to_si("km/h", "m/s").unwrap(), 1.0 / 3.6);
        assert!((factor_to_si("deg", "rad").unwrap() * 180.0 - std::f64::consts::PI).abs() < 1e-15);
        assert_eq!(
            factor_to_si("deg", "m"),
            Err(UnitError::Incompatible {
                given: "deg".into(),
                expected: "m".into()
            })
        );
        assert_eq!(
            factor_to_si("furlong", "m"),
            Err(UnitError::Unknown("furlong".into()))
        );
    }
}
