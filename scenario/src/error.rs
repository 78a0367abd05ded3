//! Config errors that say where: file, line, column and the dotted key.

use std::fmt;
use std::path::PathBuf;

/// A place in a config file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    pub file: PathBuf,
    pub line: usize,
    pub column: usize,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ConfigError {
    pub location: Option<Location>,
    /// Dotted key path, such as `components.plant.v_x_kph` (empty for the whole file).
    pub key: String,
    pub message: String,
}

impl ConfigError {
    pub fn new(
        location: Option<Location>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        ConfigError {
            location,
            key: key.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(at) = &self.location {
            write!(f, "{}:{}:{}: ", at.file.display(), at.line, at.column)?;
        }
        if !self.key.is_empty() {
            write!(f, "key '{}': ", self.key)?;
        }
        f.write_str(&self.message)
    }
}

impl std::error::Error for ConfigError {}

/// Several config errors at once: validation reports every mistake it can find.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ConfigErrors(pub Vec<ConfigError>);

/// The most errors shown at once; the rest are counted.
const SHOWN_ERRORS: usize = 50;

impl fmt::Display for ConfigErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.0.iter().take(SHOWN_ERRORS).enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "error: {e}")?;
        }
        if self.0.len() > SHOWN_ERRORS {
            write!(
                f,
                "\n... and {} more errors (fix the ones above first)",
                self.0.len() - SHOWN_ERRORS
            )?;
        }
        Ok(())
    }
}

impl std::error::Error for ConfigErrors {}

impl ConfigErrors {
    /// The same errors, each saying that it is in a variant of a `[sweep]`.
    pub fn in_variant(mut self, variant: &str) -> Self {
        for e in &mut self.0 {
            e.message = format!("{} (in sweep variant '{variant}')", e.message);
        }
        self
    }
}

impl ConfigErrors {
    /// The errors of a sweep's variants, each said once with the variants it is in: a
    /// misspelt grid key is one mistake, not one per variant.
    pub fn of_variants(per_variant: Vec<(String, ConfigErrors)>) -> ConfigErrors {
        let mut met: Vec<(ConfigError, Vec<String>)> = Vec::new();
        for (variant, errors) in per_variant {
            for e in errors.0 {
                match met.iter_mut().find(|(seen, _)| *seen == e) {
                    Some((_, variants)) => variants.push(variant.clone()),
                    None => met.push((e, vec![variant.clone()])),
                }
            }
        }
        ConfigErrors(
            met.into_iter()
                .map(|(mut e, variants)| {
                    e.message = format!("{} ({})", e.message, in_variants(&variants));
                    e
                })
                .collect(),
        )
    }
}

/// `in sweep variant 'a'`, `in sweep variants 'a', 'b' and 'c'`, or the first three
/// and how many more.
fn in_variants(variants: &[String]) -> String {
    let quoted: Vec<String> = variants.iter().map(|v| format!("'{v}'")).collect();
    match quoted.as_slice() {
        [one] => format!("in sweep variant {one}"),
        [first @ .., last] if quoted.len() <= 3 => {
            format!("in sweep variants {} and {last}", first.join(", "))
        }
        _ => format!(
            "in sweep variants {} and {} more",
            quoted[..3].join(", "),
            quoted.len() - 3
        ),
    }
}

impl From<ConfigError> for ConfigErrors {
    fn from(e: ConfigError) -> Self {
        ConfigErrors(vec![e])
    }
}
