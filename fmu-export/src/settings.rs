//! `resources/simbench.toml`: which kind an FMU holds and every value fixed at export,
//! in SI. Written by the packaging, read by the library at instantiation.

use cosim::{ModelDescription, Parameters};
use sha2::{Digest, Sha256};

use crate::FmiVersion;

/// Name of the settings file inside `resources/`.
pub const SETTINGS_FILE: &str = "simbench.toml";

const HEADER: &str = "# simbench FMU: the component kind and every value fixed at export (SI).\n\
# Read by the FMU's library at instantiation; file parameters name files in resources/.\n\n";

/// What an FMU holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    pub kind: String,
    /// [`ModelDescription::fingerprint`] of the kind when exported, in hex: a library
    /// built from other code refuses the FMU.
    pub fingerprint: String,
    /// Every parameter and state start value (defaults filled in), SI. A file parameter
    /// is a path relative to `resources/`.
    pub parameters: Parameters,
    /// Start value of each input, by name, in the description's order.
    pub input_starts: Vec<(String, f64)>,
}

/// The fingerprint of a description as the settings file writes it.
pub fn fingerprint(description: &ModelDescription) -> String {
    format!("{:016x}", description.fingerprint())
}

impl Settings {
    pub fn to_toml(&self) -> String {
        let mut root = toml::Table::new();
        root.insert("kind".into(), toml::Value::String(self.kind.clone()));
        root.insert(
            "fingerprint".into(),
            toml::Value::String(self.fingerprint.clone()),
        );
        root.insert(
            "parameters".into(),
            toml::Value::Table(scenario::params_file::to_table(&self.parameters)),
        );
        let mut inputs = toml::Table::new();
        for (name, x) in &self.input_starts {
            inputs.insert(name.clone(), toml::Value::Float(*x));
        }
        root.insert("inputs".into(), toml::Value::Table(inputs));
        // A table of plain values always serialises; an empty string would be refused
        // when read back.
        let body = toml::to_string(&root).unwrap_or_default();
        format!("{HEADER}{body}")
    }

    pub fn from_toml(text: &str) -> Result<Settings, SettingsError> {
        let root: toml::Table = toml::from_str(text)?;
        let word = |key: &'static str| -> Result<String, SettingsError> {
            root.get(key)
                .and_then(|v| v.as_str())
                .map(str::to_string)
                .ok_or(SettingsError::NotAWord { key })
        };
        let table = |key: &'static str| -> Result<&toml::Table, SettingsError> {
            root.get(key)
                .and_then(|v| v.as_table())
                .ok_or(SettingsError::MissingTable { key })
        };
        let parameters = scenario::params_file::from_table(table("parameters")?)
            .map_err(SettingsError::Parameters)?;
        let input_starts = table("inputs")?
            .iter()
            .map(|(name, v)| match v {
                toml::Value::Float(x) => Ok((name.clone(), *x)),
                toml::Value::Integer(i) => Ok((name.clone(), *i as f64)),
                _ => Err(SettingsError::InputNotNumber { name: name.clone() }),
            })
            .collect::<Result<_, _>>()?;
        Ok(Settings {
            kind: word("kind")?,
            fingerprint: word("fingerprint")?,
            parameters,
            input_starts,
        })
    }
}

/// Why the settings file of an FMU's resources cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum SettingsError {
    #[error("{0}")]
    Toml(#[from] toml::de::Error),
    #[error("'{key}' is missing or not a string")]
    NotAWord { key: &'static str },
    #[error("[{key}] is missing")]
    MissingTable { key: &'static str },
    /// The parameters table, as the engine reads a parameter file.
    #[error("{0}")]
    Parameters(#[from] scenario::params_file::ParamsFileError),
    #[error("inputs.{name} is not a number")]
    InputNotNumber { name: String },
}

/// The FMU's `guid` (FMI 2) or `instantiationToken` (FMI 3): a digest of the FMI
/// version and the settings file, so that the library can tell that the description it
/// is instantiated for is the one packaged with these resources.
pub fn token(version: FmiVersion, settings_text: &str) -> String {
    let mut hasher = Sha256::new();
    hasher.update(b"simbench-fmu\0");
    hasher.update(version.as_str().as_bytes());
    hasher.update([0]);
    hasher.update(settings_text.as_bytes());
    let hex: String = hasher
        .finalize()
        .iter()
        .take(16)
        .map(|b| format!("{b:02x}"))
        .collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use cosim::Value;

    #[test]
    fn settings_round_trip_bit_exact() {
        let mut parameters = Parameters::new();
        parameters.set("m", Value::Real(1723.8));
        parameters.set("l_f", Value::Real(f64::NAN));
        parameters.set("tiny", Value::Real(5e-324));
        parameters.set("form", Value::Text("ramp".into()));
        parameters.set("substeps", Value::Integer(4));
        parameters.set("enabled", Value::Boolean(false));
        parameters.set(
            "table",
            Value::Table(vec![vec![0.0, 0.1], vec![1.0, 1.0 / 3.0]]),
        );
        let settings = Settings {
            kind: "linear_bicycle".into(),
            fingerprint: "0123456789abcdef".into(),
            parameters,
            input_starts: vec![("delta_f".into(), 0.0), ("s".into(), f64::NAN)],
        };
        let text = settings.to_toml();
        let back = Settings::from_toml(&text).unwrap();
        assert_eq!(back.kind, settings.kind);
        assert_eq!(back.to_toml(), text);
        assert!(back.input_starts[1].1.is_nan());
        let token = token(FmiVersion::V2, &text);
        assert_eq!(token.len(), 38);
        assert_ne!(token, super::token(FmiVersion::V3, &text));
    }
}
