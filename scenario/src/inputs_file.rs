//! What fed each input of a component in a run, as `components/<name>.inputs.toml` in
//! the run folder: the output it was connected to (and its start value), or the constant
//! it held. With the component's parameters (`<name>.params.toml`) and the log, it is what
//! `orchestrator replay` re-runs the component from.
//!
//! ```toml
//! [beta]
//! from = "plant.beta"   # connected: the output that fed it
//! start = 0.3           # its value at t_0, before the first exchange (SI)
//!
//! [mu]
//! value = 0.85          # not connected: held at this value (SI)
//! ```

use std::path::Path;

use crate::model::Scenario;
use crate::plan::{InputSource, Linear, Transform, ValueMap};

/// Where one input's value came from.
#[derive(Debug, Clone, PartialEq)]
pub enum InputRecord {
    /// Connected to `from` (`plant.beta`) through `transform`, starting at `start`.
    Connected {
        from: String,
        start: f64,
        transform: Transform,
    },
    /// Held at a value.
    Fixed(f64),
}

/// The inputs of component `index` of `scenario`, in description order.
pub fn records(scenario: &Scenario, index: usize) -> Vec<(String, InputRecord)> {
    let Some(spec) = scenario.components.get(index) else {
        return Vec::new();
    };
    spec.description
        .inputs()
        .zip(&spec.inputs)
        .zip(&spec.input_starts)
        .map(|((v, source), &start)| {
            let record = match *source {
                InputSource::Connected {
                    component,
                    output,
                    ref transform,
                } => {
                    let from = scenario.components.get(component).map_or_else(
                        || "?".to_string(),
                        |c| {
                            let name = c
                                .description
                                .outputs()
                                .nth(output)
                                .map_or("?", |o| o.name.as_str());
                            format!("{}.{name}", c.name)
                        },
                    );
                    InputRecord::Connected {
                        from,
                        start,
                        transform: transform.clone(),
                    }
                }
                InputSource::Fixed(x) => InputRecord::Fixed(x),
            };
            (v.name.clone(), record)
        })
        .collect()
}

pub fn to_string(records: &[(String, InputRecord)]) -> String {
    let mut table = toml::Table::new();
    for (name, record) in records {
        let mut entry = toml::Table::new();
        match record {
            InputRecord::Connected {
                from,
                start,
                transform,
            } => {
                entry.insert("from".into(), toml::Value::String(from.clone()));
                entry.insert("start".into(), toml::Value::Float(*start));
                // Only a transformed connection says how (files stay as they were).
                match transform {
                    Transform::Linear(linear) if linear.is_identity() => {}
                    Transform::Linear(linear) => {
                        entry.insert("factor".into(), toml::Value::Float(linear.factor));
                        entry.insert("offset".into(), toml::Value::Float(linear.offset));
                    }
                    Transform::Map { map } => {
                        let entries = map
                            .entries
                            .iter()
                            .map(|e| {
                                toml::Value::Array(vec![
                                    toml::Value::Float(e[0]),
                                    toml::Value::Float(e[1]),
                                ])
                            })
                            .collect();
                        entry.insert("map".into(), toml::Value::Array(entries));
                    }
                }
            }
            InputRecord::Fixed(x) => {
                entry.insert("value".into(), toml::Value::Float(*x));
            }
        }
        table.insert(name.clone(), toml::Value::Table(entry));
    }
    toml::to_string(&table).unwrap_or_default()
}

/// Writes the records of every component of `scenario` into `dir`.
pub fn write_all(scenario: &Scenario, dir: &Path) -> std::io::Result<()> {
    let named = |path: &Path, e: std::io::Error| {
        std::io::Error::new(e.kind(), format!("{}: {e}", path.display()))
    };
    std::fs::create_dir_all(dir).map_err(|e| named(dir, e))?;
    for (i, c) in scenario.components.iter().enumerate() {
        let text = to_string(&records(scenario, i));
        let path = dir.join(crate::run_folder::inputs_file_name(&c.name));
        std::fs::write(&path, text).map_err(|e| named(&path, e))?;
    }
    Ok(())
}

/// A record of an inputs file that is not one [`write_all`] writes.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputsFileError {
    #[error("input '{input}' is not a table")]
    NotATable { input: String },
    #[error("input '{input}': '{key}' is not a number")]
    NotANumber { input: String, key: &'static str },
    #[error(
        "input '{input}': 'map' is not an array of [source, target] numbers, each source once"
    )]
    NotAMap { input: String },
    #[error("input '{input}': 'from' is not a string")]
    FromNotAString { input: String },
}

/// The records of a file written by [`write_all`], parsed as TOML (the reader bounds the
/// file and words its errors: `orchestrator replay` reads it from any folder).
pub fn from_table(table: &toml::Table) -> Result<Vec<(String, InputRecord)>, InputsFileError> {
    let number =
        |v: Option<&toml::Value>, what: &'static str, name: &str| -> Result<f64, InputsFileError> {
            match v {
                Some(toml::Value::Float(x)) => Ok(*x),
                Some(toml::Value::Integer(i)) => Ok(*i as f64),
                _ => Err(InputsFileError::NotANumber {
                    input: name.to_string(),
                    key: what,
                }),
            }
        };
    table
        .iter()
        .map(|(name, value)| {
            let Some(entry) = value.as_table() else {
                return Err(InputsFileError::NotATable {
                    input: name.clone(),
                });
            };
            let record = match entry.get("from") {
                Some(toml::Value::String(from)) => InputRecord::Connected {
                    from: from.clone(),
                    start: number(entry.get("start"), "start", name)?,
                    transform: match entry.get("map") {
                        Some(map) => Transform::Map {
                            map: value_map(map, from, name)?,
                        },
                        None => Transform::Linear(Linear {
                            factor: match entry.get("factor") {
                                None => 1.0,
                                v => number(v, "factor", name)?,
                            },
                            offset: match entry.get("offset") {
                                None => 0.0,
                                v => number(v, "offset", name)?,
                            },
                        }),
                    },
                },
                Some(_) => {
                    return Err(InputsFileError::FromNotAString {
                        input: name.clone(),
                    })
                }
                None => InputRecord::Fixed(number(entry.get("value"), "value", name)?),
            };
            Ok((name.clone(), record))
        })
        .collect()
}

/// A `map = [[source, target], ...]` of input `name`, fed from `from`.
fn value_map(value: &toml::Value, from: &str, name: &str) -> Result<ValueMap, InputsFileError> {
    let bad = || InputsFileError::NotAMap {
        input: name.to_string(),
    };
    let number = |v: &toml::Value| match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    let entries = value
        .as_array()
        .ok_or_else(bad)?
        .iter()
        .map(|e| match e.as_array().map(|a| a.as_slice()) {
            Some([s, t]) => Some([number(s)?, number(t)?]),
            _ => None,
        })
        .collect::<Option<Vec<_>>>()
        .ok_or_else(bad)?;
    ValueMap::new(format!("{from} -> {name}"), entries).map_err(|_| bad())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_read_back_bit_for_bit() {
        let records = vec![
            (
                "beta".to_string(),
                InputRecord::Connected {
                    from: "plant.beta".into(),
                    start: 0.1 + 0.2,
                    transform: Transform::IDENTITY,
                },
            ),
            (
                "gear".to_string(),
                InputRecord::Connected {
                    from: "box.gear".into(),
                    start: 2.0,
                    transform: Transform::Map {
                        map: ValueMap::new(
                            "box.gear -> gear".into(),
                            vec![[2.0, 1.0], [1.0, 2.0], [3.0, -0.5]],
                        )
                        .unwrap(),
                    },
                },
            ),
            (
                "v".to_string(),
                InputRecord::Connected {
                    from: "sensor.v".into(),
                    start: 1.0,
                    transform: Transform::Linear(Linear {
                        factor: 1.0 / 3.6,
                        offset: -0.1,
                    }),
                },
            ),
            ("mu".to_string(), InputRecord::Fixed(f64::NAN)),
            ("delta_f".to_string(), InputRecord::Fixed(-1.0 / 3.0)),
        ];
        let text = to_string(&records);
        let dir = std::env::temp_dir().join(format!("inputs-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("c.inputs.toml");
        std::fs::write(&path, &text).unwrap();
        let table = toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let back = from_table(&table).unwrap();
        assert_eq!(back.len(), 5);
        assert_eq!(back[0], records[0]);
        // A mapped connection keeps its table (sorted by source).
        assert_eq!(back[1], records[1]);
        // A transformed connection keeps its factor and offset bit for bit.
        assert_eq!(back[2], records[2]);
        assert!(matches!(back[3].1, InputRecord::Fixed(x) if x.is_nan()));
        assert_eq!(back[4], records[4]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
