//! A bench unit symbol (`N*m/(rad/s)`, `%/(m/s^2)`) in SI base units, as FMI's
//! `<BaseUnit>` states a unit: exponents of kg, m, s, A, K, mol, cd and rad, and a factor
//! (`value_in_base = factor · value`). FMU import matches units by these exponents, FMU
//! export writes them.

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
        _ => return None,
    })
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

    /// `power (('*' | '/') power)*`
    fn product(&mut self) -> Result<BaseUnit, UnitError> {
        let mut unit = self.power()?;
        while let Some(op @ (b'*' | b'/')) = self.peek() {
            self.at += 1;
            let next = self.power()?;
            unit = unit.times(next, if op == b'*' { 1 } else { -1 });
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
        named(name).ok_or_else(|| UnitError::UnknownName {
            symbol: self.symbol.to_string(),
            name: name.to_string(),
            at: start,
        })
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
}
