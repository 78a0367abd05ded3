//! How numbers are shown to a person: a value's SI unit converted to the unit a sheet
//! uses (degrees, km/h …), from the one unit catalogue in [`crate::units`], and numbers
//! printed short.

use crate::units;

/// The factor from a value in SI unit `si` to the unit `wanted`, and the unit the values
/// are then in: `si` itself where `wanted` is empty, the same, unknown or of another
/// dimension.
pub fn convert(si: &str, wanted: &str) -> (f64, String) {
    if wanted.is_empty() || wanted == si {
        return (1.0, si.to_string());
    }
    match units::find(wanted) {
        Some(unit) if unit.si == si && unit.factor != 0.0 => {
            (shown_factor(unit), unit.symbol.to_string())
        }
        _ => (1.0, si.to_string()),
    }
}

/// The factor that shows an SI value in `unit`, exact where the catalogue's factor is a
/// reciprocal of a round number (180/π, 3.6, 1e-6).
fn shown_factor(unit: &units::Unit) -> f64 {
    match unit.symbol {
        "deg" | "deg/s" | "deg/s^2" => 180.0 / std::f64::consts::PI,
        "km/h" | "kph" => 3.6,
        "MPa" => 1e-6,
        _ => 1.0 / unit.factor,
    }
}

/// The unit in which the sheets show an SI angle unit (`rad/s` → `deg/s`); empty for the
/// others, which are shown as logged.
pub fn degrees_of(si: &str) -> &'static str {
    match si {
        "rad" => "deg",
        "rad/s" => "deg/s",
        "rad/s^2" => "deg/s^2",
        _ => "",
    }
}

/// The unit in which the sheets show a value of SI unit `si` (the run summary and the
/// report pages alike): angles in degrees (as [`degrees_of`]), speeds in km/h,
/// understeer gradients in deg/g (as `orchestrator analyze` shows them), pressures in
/// MPa; empty for the others, which are shown in SI.
pub fn sheet_unit(si: &str) -> &'static str {
    match si {
        "m/s" => "km/h",
        "rad/(m/s^2)" => "deg/g",
        "Pa" => "MPa",
        _ => degrees_of(si),
    }
}

/// An SI value as a person reads it: in [`sheet_unit`], [`format_number`]'s five
/// significant digits, with the unit (none for the dimensionless `1`): `-0.28278 deg/g`,
/// `7502.9 N`, `30 km/h`.
pub fn sheet_value(x: f64, si: &str) -> String {
    let (factor, unit) = convert(si, sheet_unit(si));
    let number = format_number(x * factor);
    if unit.is_empty() || unit == "1" {
        number
    } else {
        format!("{number} {unit}")
    }
}

/// Five significant digits, plain between 1e-3 and 1e6, trailing zeros dropped.
pub fn format_number(x: f64) -> String {
    if x == 0.0 {
        return "0".to_string();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    let magnitude = x.abs().log10().floor() as i32;
    if (-3..6).contains(&magnitude) {
        let decimals = (4 - magnitude).max(0) as usize;
        let s = format!("{x:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{x:.4e}")
    }
}

/// A step time as a person reads it: the shortest decimal that is the time rounded to
/// a nanosecond (`6.882`, not `6.882000000000001`).
pub fn time_text(t: f64) -> String {
    let rounded = (t * 1e9).round() / 1e9;
    format!("{rounded}")
}

/// A number exactly as given, short: plain for ordinary magnitudes, exponent notation for
/// very small or large ones (`1e-300`, not three hundred digits), for messages.
pub fn exact(x: f64) -> String {
    let magnitude = x.abs();
    if x == 0.0 || (1e-5..1e16).contains(&magnitude) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_exact_enough() {
        assert_eq!(format_number(1600.0), "1600");
        assert_eq!(format_number(1.143), "1.143");
        assert_eq!(format_number(0.0533333), "0.053333");
        assert_eq!(format_number(9.3084e-4), "9.3084e-4");
        assert_eq!(format_number(-2.5), "-2.5");
        assert_eq!(format_number(171887.338), "171887");
        assert_eq!(format_number(2.5e6), "2.5000e6");
    }

    #[test]
    fn extreme_numbers_are_short_and_exact() {
        assert_eq!(exact(1e-300), "1e-300");
        assert_eq!(exact(0.001), "0.001");
        assert_eq!(exact(2450.0), "2450");
        assert_eq!(exact(f64::MAX).parse::<f64>(), Ok(f64::MAX));
    }

    #[test]
    fn si_values_are_shown_in_the_sheets_units() {
        assert_eq!(
            convert("rad", "deg"),
            (180.0 / std::f64::consts::PI, "deg".into())
        );
        assert_eq!(convert("m/s", "km/h"), (3.6, "km/h".into()));
        assert_eq!(convert("Pa", "MPa"), (1e-6, "MPa".into()));
        assert_eq!(convert("rad", "m"), (1.0, "rad".into()));
        assert_eq!(convert("rad", ""), (1.0, "rad".into()));
        assert_eq!(degrees_of("rad/s"), "deg/s");
    }

    #[test]
    fn pages_show_values_in_the_sheets_units() {
        assert_eq!(
            sheet_value(-0.0005032783399588909, "rad/(m/s^2)"),
            "-0.28278 deg/g"
        );
        assert_eq!(sheet_value(8.333333333333334, "m/s"), "30 km/h");
        assert_eq!(sheet_value(1.4600000000000002, "m"), "1.46 m");
        assert_eq!(sheet_value(0.1, "rad"), "5.7296 deg");
        assert_eq!(sheet_value(2.0, "1"), "2");
        assert_eq!(
            sheet_value(0.0026220548239222928, "rad/(m/s^2)"),
            "1.4733 deg/g"
        );
        assert_eq!(sheet_value(7502.947482456139, "N"), "7502.9 N");
        assert_eq!(sheet_value(std::f64::consts::FRAC_PI_2, "rad"), "90 deg");
        assert_eq!(sheet_value(0.5, "1"), "0.5");
        assert_eq!(sheet_value(0.5, ""), "0.5");
    }
}
