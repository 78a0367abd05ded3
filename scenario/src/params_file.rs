//! A component's parameters as a TOML file: how the orchestrator hands them to a
//! component process (set-up only; nothing is serialised on the step path). The file
//! stays in the run folder as the record of what each component was given.

use std::path::Path;

use cosim::{Parameters, Value};

fn to_toml(value: &Value) -> toml::Value {
    match value {
        Value::Real(x) => toml::Value::Float(*x),
        Value::Integer(i) => toml::Value::Integer(*i),
        Value::Boolean(b) => toml::Value::Boolean(*b),
        Value::Text(s) => toml::Value::String(s.clone()),
        Value::Table(rows) => toml::Value::Array(
            rows.iter()
                .map(|row| toml::Value::Array(row.iter().map(|x| toml::Value::Float(*x)).collect()))
                .collect(),
        ),
    }
}

/// A parameter file could not be read, or a value in it is not a parameter's.
#[derive(Debug, thiserror::Error)]
pub enum ParamsFileError {
    /// The file could not be read (the reader names it).
    #[error("{source}")]
    Read {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
    /// The text is not TOML.
    #[error("{0}")]
    Toml(#[from] toml::de::Error),
    #[error("'{name}': a table cell is not a number")]
    CellNotNumber { name: String },
    #[error("'{name}': a table row is not an array")]
    RowNotArray { name: String },
    #[error("'{name}' has an unsupported value")]
    Unsupported { name: String },
}

fn from_toml(name: &str, value: &toml::Value) -> Result<Value, ParamsFileError> {
    Ok(match value {
        toml::Value::Float(x) => Value::Real(*x),
        toml::Value::Integer(i) => Value::Integer(*i),
        toml::Value::Boolean(b) => Value::Boolean(*b),
        toml::Value::String(s) => Value::Text(s.clone()),
        toml::Value::Array(rows) => Value::Table(
            rows.iter()
                .map(|row| match row {
                    toml::Value::Array(cells) => cells
                        .iter()
                        .map(|c| {
                            c.as_float().ok_or_else(|| ParamsFileError::CellNotNumber {
                                name: name.to_string(),
                            })
                        })
                        .collect(),
                    _ => Err(ParamsFileError::RowNotArray {
                        name: name.to_string(),
                    }),
                })
                .collect::<Result<_, _>>()?,
        ),
        _ => {
            return Err(ParamsFileError::Unsupported {
                name: name.to_string(),
            })
        }
    })
}

/// The parameters as a TOML table, one key each (bit-exact when read back).
pub fn to_table(parameters: &Parameters) -> toml::Table {
    let mut table = toml::Table::new();
    for (name, value) in parameters.iter() {
        table.insert(name.clone(), to_toml(value));
    }
    table
}

pub fn to_string(parameters: &Parameters) -> String {
    toml::to_string(&to_table(parameters)).expect("a table of plain values serialises")
}

pub fn write(path: &Path, parameters: &Parameters) -> std::io::Result<()> {
    std::fs::write(path, to_string(parameters))
}

pub fn from_str(text: &str) -> Result<Parameters, ParamsFileError> {
    let table: toml::Table = toml::from_str(text)?;
    from_table(&table)
}

/// Parameters from a TOML table written by [`to_table`].
pub fn from_table(table: &toml::Table) -> Result<Parameters, ParamsFileError> {
    let mut parameters = Parameters::new();
    for (name, value) in table {
        parameters.set(name.clone(), from_toml(name, value)?);
    }
    Ok(parameters)
}

pub fn read(path: &Path) -> Result<Parameters, ParamsFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| ParamsFileError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    from_str(&text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_bit_exact() {
        let mut p = Parameters::new();
        let awkward = [
            0.1,
            1.0 / 3.0,
            1e-300,
            123_456_789.123_456_78,
            -0.0,
            f64::MAX,
            5e-324,
            67248.0,
        ];
        for (i, x) in awkward.iter().enumerate() {
            p.set(format!("x{i}"), Value::Real(*x));
        }
        p.set("nan", Value::Real(f64::NAN));
        p.set("word", Value::Text("s1".into()));
        p.set("n", Value::Integer(-3));
        p.set("flag", Value::Boolean(true));
        p.set(
            "table",
            Value::Table(vec![vec![0.0, 0.1], vec![1.0, 1.0 / 3.0]]),
        );
        let back = from_str(&to_string(&p)).unwrap();
        for (name, value) in p.iter() {
            match (value, back.get(name).unwrap()) {
                (Value::Real(a), Value::Real(b)) => assert_eq!(a.to_bits(), b.to_bits(), "{name}"),
                (a, b) => assert_eq!(a, b),
            }
        }
    }
}
