//! A bench unit symbol (`N*m/(rad/s)`, `%/(m/s^2)`) in SI base units, as FMI's
//! `<BaseUnit>` states a unit: exponents of kg, m, s, A, K, mol, cd and rad, and a factor
//! (`value_in_base = factor · value`). FMU import matches units by these exponents, FMU
//! export writes them.
//!
//! Besides the names the bench's own symbols are made of, the SI base and coherent derived
//! units an FMU may use are known (A, K, mol, cd, V, Ohm, H, F, C, S, Wb, T, W, J, Hz), in
//! the bench's syntax or Modelica's (`N.m`, `m/s2`, `s-1`), so that two units are the
//! same quantity when their exponents are ([`same_quantity`]).

/// Exponents of the SI base units (and rad, which FMI lists as a base unit too), in the
/// order kg, m, s, A, K, mol, cd, rad.
pub type Dimension = [i32; 8];

/// The names of [`Dimension`]'s exponents, as FMI's `<BaseUnit>` attributes.
pub const EXPONENT_NAMES: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseUnit {
    pub exponents: Dimension,
    pub factor: f64,
}

impl BaseUnit {
    pub const ONE: BaseUnit = BaseUnit {
        exponents: [0; 8],
        factor: 1.0,
    };

    /// `self · other^power`.
    fn times(self, other: BaseUnit, power: i32) -> BaseUnit {
        let mut exponents = self.exponents;
        for (e, o) in exponents.iter_mut().zip(other.exponents) {
            *e += o * power;
        }
        BaseUnit {
            exponents,
            factor: self.factor * other.factor.powi(power),
        }
    }
}

/// Why a unit symbol does not parse; `at` is the byte offset in the symbol. The message
/// names the symbol only for text after a complete unit, as it always has.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum UnitError {
    /// Text after a complete unit.
    UnexpectedText { symbol: String, at: usize },
    /// `^` not followed by a whole number.
    BadPower {
        symbol: String,
        power: String,
        at: usize,
    },
    /// A `(` without its `)`.
    MissingParenthesis { symbol: String, at: usize },
    /// A name that is none of the base units the bench's symbols are made of.
    UnknownName {
        symbol: String,
        name: String,
        at: usize,
    },
}

impl std::fmt::Display for UnitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            UnitError::UnexpectedText { symbol, at } => {
                write!(f, "unit '{symbol}': unexpected text at {at}")
            }
            UnitError::BadPower { power, at, .. } => {
                write!(f, "bad power '{power}' at {at}")
            }
            UnitError::MissingParenthesis { at, .. } => {
                write!(f, "missing ')' at {at}")
            }
            UnitError::UnknownName { name, at, .. } => {
                write!(f, "unknown unit name '{name}' at {at}")
            }
        }
    }
}

impl std::error::Error for UnitError {}

/// Parses a unit symbol: names joined by `*` and `/`, with `^n` powers and parentheses.
pub fn parse(symbol: &str) -> Result<BaseUnit, UnitError> {
    let mut parser = Parser {
        symbol,
        text: symbol.as_bytes(),
        at: 0,
    };
    let unit = parser.product()?;
    if parser.at != parser.text.len() {
        return Err(UnitError::UnexpectedText {
            symbol: symbol.to_string(),
            at: parser.at,
        });
    }
    Ok(unit)
}

/// The base units of one name the bench's symbols are made of.
fn named(name: &str) -> Option<BaseUnit> {
    //                     kg  m  s  A  K mol cd rad
    let base = |exponents: Dimension| BaseUnit {
        exponents,
        factor: 1.0,
    };
    Some(match name {
        "1" => BaseUnit::ONE,
        "%" => BaseUnit {
            factor: 0.01,
            ..BaseUnit::ONE
        },
        "kg" => base([1, 0, 0, 0, 0, 0, 0, 0]),
        "m" => base([0, 1, 0, 0, 0, 0, 0, 0]),
        "s" => base([0, 0, 1, 0, 0, 0, 0, 0]),
        "rad" => base([0, 0, 0, 0, 0, 0, 0, 1]),
        "N" => base([1, 1, -2, 0, 0, 0, 0, 0]),
        "Pa" => base([1, -1, -2, 0, 0, 0, 0, 0]),
        other => {
            return DERIVED
                .iter()
                .find(|(n, _)| *n == other)
                .map(|&(_, d)| base(d))
        }
    })
}

/// The SI base and coherent derived units an FMU may declare beyond the bench's own
/// names, by their exponents; also the names [`symbol_of`] prefers.
const DERIVED: [(&str, Dimension); 15] = [
    //        kg  m   s   A  K mol cd rad
    ("A", [0, 0, 0, 1, 0, 0, 0, 0]),
    ("K", [0, 0, 0, 0, 1, 0, 0, 0]),
    ("mol", [0, 0, 0, 0, 0, 1, 0, 0]),
    ("cd", [0, 0, 0, 0, 0, 0, 1, 0]),
    ("V", [1, 2, -3, -1, 0, 0, 0, 0]),
    ("Ohm", [1, 2, -3, -2, 0, 0, 0, 0]),
    ("H", [1, 2, -2, -2, 0, 0, 0, 0]),
    ("F", [-1, -2, 4, 2, 0, 0, 0, 0]),
    ("C", [0, 0, 1, 1, 0, 0, 0, 0]),
    ("S", [-1, -2, 3, 2, 0, 0, 0, 0]),
    ("Wb", [1, 2, -2, -1, 0, 0, 0, 0]),
    ("T", [1, 0, -2, -1, 0, 0, 0, 0]),
    ("W", [1, 2, -3, 0, 0, 0, 0, 0]),
    ("J", [1, 2, -2, 0, 0, 0, 0, 0]),
    ("Hz", [0, 0, -1, 0, 0, 0, 0, 0]),
];

/// Whether two unit symbols are the same quantity in the same unit: both parse and have
/// the same exponents and factor (`N*m` and `N.m`, `V` and `kg*m^2/(s^3*A)`), or, when
/// either does not parse, they are the same text.
pub fn same_quantity(a: &str, b: &str) -> bool {
    match (parse(a), parse(b)) {
        (Ok(x), Ok(y)) => x.exponents == y.exponents && x.factor == y.factor,
        _ => a == b,
    }
}

/// A coherent SI symbol of `dimension` that [`parse`] reads back: a derived unit's name
/// where one has these exponents (`V`), else the base units (`kg*m^2/(s^3*A)`).
pub fn symbol_of(dimension: &Dimension) -> String {
    if let Some((name, _)) = DERIVED.iter().find(|(_, d)| d == dimension) {
        return (*name).to_string();
    }
    let part = |name: &str, power: i32| match power {
        1 => name.to_string(),
        p => format!("{name}^{p}"),
    };
    let mut numerator = Vec::new();
    let mut denominator = Vec::new();
    for (name, &power) in EXPONENT_NAMES.iter().zip(dimension) {
        match power {
            0 => {}
            p if p > 0 => numerator.push(part(name, p)),
            p => denominator.push(part(name, -p)),
        }
    }
    let top = if numerator.is_empty() {
        "1".to_string()
    } else {
        numerator.join("*")
    };
    match denominator.len() {
        0 => top,
        1 => format!("{top}/{}", denominator[0]),
        _ => format!("{top}/({})", denominator.join("*")),
    }
}

struct Parser<'a> {
    symbol: &'a str,
    text: &'a [u8],
    at: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<u8> {
        self.text.get(self.at).copied()
    }

    /// `power (('*' | '.' | '/') power)*` (`.` is Modelica's `*`).
    fn product(&mut self) -> Result<BaseUnit, UnitError> {
        let mut unit = self.power()?;
        while let Some(op @ (b'*' | b'.' | b'/')) = self.peek() {
            self.at += 1;
            let next = self.power()?;
            unit = unit.times(next, if op == b'/' { -1 } else { 1 });
        }
        Ok(unit)
    }

    /// `atom ('^' integer)?`
    fn power(&mut self) -> Result<BaseUnit, UnitError> {
        let unit = self.atom()?;
        if self.peek() != Some(b'^') {
            return Ok(unit);
        }
        self.at += 1;
        let start = self.at;
        if self.peek() == Some(b'-') {
            self.at += 1;
        }
        while self.peek().is_some_and(|c| c.is_ascii_digit()) {
            self.at += 1;
        }
        let text = std::str::from_utf8(&self.text[start..self.at]).unwrap_or("");
        let n: i32 = text.parse().map_err(|_| UnitError::BadPower {
            symbol: self.symbol.to_string(),
            power: text.to_string(),
            at: start,
        })?;
        Ok(BaseUnit::ONE.times(unit, n))
    }

    /// A name, or a parenthesised product.
    fn atom(&mut self) -> Result<BaseUnit, UnitError> {
        if self.peek() == Some(b'(') {
            self.at += 1;
            let unit = self.product()?;
            if self.peek() != Some(b')') {
                return Err(UnitError::MissingParenthesis {
                    symbol: self.symbol.to_string(),
                    at: self.at,
                });
            }
            self.at += 1;
            return Ok(unit);
        }
        let start = self.at;
        while self
            .peek()
            .is_some_and(|c| c.is_ascii_alphanumeric() || c == b'%')
        {
            self.at += 1;
        }
        let name = std::str::from_utf8(&self.text[start..self.at]).unwrap_or("");
        let unknown = || UnitError::UnknownName {
            symbol: self.symbol.to_string(),
            name: name.to_string(),
            at: start,
        };
        // Modelica's powers: a name followed by its exponent (`m2`, `s-2`).
        let letters = name.trim_end_matches(|c: char| c.is_ascii_digit());
        let mut digits = &name[letters.len()..];
        let negative = !letters.is_empty()
            && digits.is_empty()
            && self.peek() == Some(b'-')
            && self.text.get(self.at + 1).is_some_and(u8::is_ascii_digit);
        if negative {
            let from = self.at + 1;
            let mut end = from;
            while self.text.get(end).is_some_and(u8::is_ascii_digit) {
                end += 1;
            }
            digits = std::str::from_utf8(&self.text[from..end]).unwrap_or("");
            self.at = end;
        }
        if letters.is_empty() || digits.is_empty() {
            return named(name).ok_or_else(unknown);
        }
        let base = named(letters).ok_or_else(unknown)?;
        let power: i32 = digits.parse().map_err(|_| unknown())?;
        Ok(BaseUnit::ONE.times(base, if negative { -power } else { power }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_si_unit_of_the_catalogue_parses() {
        for u in crate::units::UNITS {
            let parsed = parse(u.si).unwrap_or_else(|e| panic!("{}: {e}", u.si));
            assert!(parsed.factor > 0.0, "{}", u.si);
        }
    }

    #[test]
    fn derived_units() {
        let e = |s: &str| parse(s).unwrap().exponents;
        assert_eq!(e("m/s^2"), [0, 1, -2, 0, 0, 0, 0, 0]);
        assert_eq!(e("N*m/(rad/s)"), [1, 2, -1, 0, 0, 0, 0, -1]);
        assert_eq!(e("kg*m^2"), [1, 2, 0, 0, 0, 0, 0, 0]);
        assert_eq!(e("Pa/(m/s)"), [1, -2, -1, 0, 0, 0, 0, 0]);
        let gain = parse("%/(m/s^2)").unwrap();
        assert_eq!(
            (gain.exponents, gain.factor),
            ([0, -1, 2, 0, 0, 0, 0, 0], 0.01)
        );
        assert_eq!(
            parse("furlong").unwrap_err().to_string(),
            "unknown unit name 'furlong' at 0"
        );
        assert!(matches!(
            parse("m/(s"),
            Err(UnitError::MissingParenthesis { at: 4, .. })
        ));
    }

    #[test]
    fn electrical_and_modelica_units() {
        let e = |s: &str| parse(s).unwrap_or_else(|e| panic!("{s}: {e}")).exponents;
        assert_eq!(e("V"), e("kg*m^2/(s^3*A)"));
        assert_eq!(e("Ohm"), e("V/A"));
        assert_eq!(e("N.m/A"), e("Wb"));
        assert_eq!(e("m/s2"), e("m/s^2"));
        assert_eq!(e("s-1"), e("1/s"));
        assert_eq!(e("kg.m2"), e("kg*m^2"));
        assert!(same_quantity("N*m", "N.m"));
        assert!(same_quantity("V", "kg*m^2/(s^3*A)"));
        assert!(!same_quantity("V", "A"));
        assert!(same_quantity("furlong", "furlong"));
        assert!(!same_quantity("furlong", "m"));
        assert!(parse("sx2").is_err());
        for d in [
            e("V"),
            e("1/K"),
            e("N.m/A"),
            e("kg*m^2/(s^3*A^2*K)"),
            [0; 8],
        ] {
            let symbol = symbol_of(&d);
            assert_eq!(parse(&symbol).unwrap().exponents, d, "{symbol}");
        }
        assert_eq!(symbol_of(&e("V")), "V");
        assert_eq!(symbol_of(&e("1/K")), "1/K");
    }
}
