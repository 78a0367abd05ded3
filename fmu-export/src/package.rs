//! Packaging: a kind and its settings, and the shared library, into an FMU (a zip).
//!
//! Deterministic: the same kind, settings and library give the same bytes. The entries
//! come in a fixed order with fixed timestamps (1980-01-01 00:00) and permissions, and
//! nothing inside names a path of the machine that exported it (file parameters are
//! copied into `resources/` and named relative to it).

use std::io::{Cursor, Write};
use std::path::{Path, PathBuf};

use cosim::{Causality, Value, VariableType};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

use crate::settings::{self, Settings, SETTINGS_FILE};
use crate::{layout, xml, FmiVersion};

/// Why an FMU could not be made.
#[derive(Debug)]
pub enum ExportError {
    /// The kind or a setting is wrong (one error per mistake).
    Settings(Vec<scenario::SettingError>),
    /// The kind's variables have no FMI layout.
    Layout(layout::LayoutError),
    /// The model description cannot be written.
    Description(xml::XmlError),
    /// A file the FMU needs could not be read.
    Input(InputError),
}

/// A file the FMU needs could not be read, or the FMU not zipped.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    #[error("cannot read '{}' (parameter {parameter}): {source}", path.display())]
    Read {
        path: PathBuf,
        parameter: String,
        source: std::io::Error,
    },
    #[error("cannot zip the FMU: {0}")]
    Zip(zip::result::ZipError),
}

impl std::fmt::Display for ExportError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ExportError::Settings(errors) => {
                let texts: Vec<String> = errors.iter().map(ToString::to_string).collect();
                f.write_str(&texts.join("\n"))
            }
            ExportError::Layout(e) => e.fmt(f),
            ExportError::Description(e) => e.fmt(f),
            ExportError::Input(e) => e.fmt(f),
        }
    }
}

/// An FMU in memory.
#[derive(Debug, Clone)]
pub struct Fmu {
    pub model_identifier: String,
    pub model_description: String,
    /// The FMU's variables, by value reference.
    pub variables: Vec<layout::FmiVariable>,
    pub bytes: Vec<u8>,
}

/// The communication step the description proposes: the bench's default.
pub const DEFAULT_STEP_SIZE: f64 = scenario::DEFAULT_STEP_SIZE;

/// Builds the FMU of component kind `kind` with `settings` (`name=value`, TOML syntax, as
/// a config's `[components.<name>]` table takes them) around `library` (the bytes of
/// `libsimbench_fmu.so`).
pub fn export(
    kind: &str,
    settings: &[String],
    version: FmiVersion,
    library: &[u8],
) -> Result<Fmu, ExportError> {
    let spec = scenario::component_settings(kind, settings).map_err(ExportError::Settings)?;
    let description = spec.description;
    // File parameters: the file goes into resources/<parameter>/<file name>, and the
    // settings name it there.
    let mut parameters = spec.parameters;
    let mut files: Vec<(String, Vec<u8>)> = Vec::new();
    for v in description.with_causality(Causality::Parameter) {
        if v.ty != VariableType::File {
            continue;
        }
        let Some(Value::Text(path)) = parameters.get(&v.name).cloned() else {
            continue;
        };
        let path = Path::new(&path);
        let bytes = std::fs::read(path).map_err(|source| {
            ExportError::Input(InputError::Read {
                path: path.to_path_buf(),
                parameter: v.name.clone(),
                source,
            })
        })?;
        let file_name = path
            .file_name()
            .map_or_else(|| "data".into(), |n| n.to_string_lossy().into_owned());
        let relative = format!("{}/{file_name}", v.name);
        parameters.set(v.name.as_str(), Value::Text(relative.clone()));
        files.push((format!("resources/{relative}"), bytes));
    }
    let input_starts = description
        .inputs()
        .map(|v| v.name.clone())
        .zip(spec.input_starts.iter().copied())
        .collect();
    let fixed = Settings {
        kind: description.kind.clone(),
        fingerprint: settings::fingerprint(&description),
        parameters,
        input_starts,
    };
    let settings_text = fixed.to_toml();
    let token = settings::token(version, &settings_text);
    let variables = layout::variables(&description, &fixed).map_err(ExportError::Layout)?;
    let generation_tool = format!(
        "simbench {} (orchestrator export-fmu)",
        env!("CARGO_PKG_VERSION")
    );
    let header = xml::Header {
        model_identifier: &description.kind,
        token: &token,
        generation_tool: &generation_tool,
        start_time: 0.0,
        step_size: DEFAULT_STEP_SIZE,
    };
    let model_description = xml::model_description(version, &description, &variables, &header)
        .map_err(ExportError::Description)?;
    let library_entry = format!("binaries/{}/{}.so", version.platform(), description.kind);
    let mut entries: Vec<(String, Vec<u8>)> = vec![
        (
            "modelDescription.xml".into(),
            model_description.clone().into_bytes(),
        ),
        (library_entry, library.to_vec()),
        (
            format!("resources/{SETTINGS_FILE}"),
            settings_text.into_bytes(),
        ),
    ];
    files.sort();
    entries.extend(files);
    let bytes = zip(&entries).map_err(|e| ExportError::Input(InputError::Zip(e)))?;
    Ok(Fmu {
        model_identifier: description.kind.clone(),
        model_description,
        variables,
        bytes,
    })
}

/// A zip of `entries`, in their order, deflated, with fixed times and permissions.
fn zip(entries: &[(String, Vec<u8>)]) -> zip::result::ZipResult<Vec<u8>> {
    let mut writer = ZipWriter::new(Cursor::new(Vec::new()));
    let options = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .last_modified_time(DateTime::default())
        .unix_permissions(0o644);
    for (name, bytes) in entries {
        writer.start_file(name.as_str(), options)?;
        writer.write_all(bytes)?;
    }
    Ok(writer.finish()?.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIBRARY: &[u8] = b"\x7fELF not really";

    fn linear_bicycle() -> Vec<String> {
        crate::register_builtin_kinds();
        [
            "m=1723.8",
            "I_z=4175",
            "L=2.7",
            "l_f=1.24",
            "C_f=67248",
            "C_r=53248",
            "v_x_kph=50",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    }

    #[test]
    fn the_same_settings_give_the_same_bytes() {
        let a = export("linear_bicycle", &linear_bicycle(), FmiVersion::V2, LIBRARY).unwrap();
        let b = export("linear_bicycle", &linear_bicycle(), FmiVersion::V2, LIBRARY).unwrap();
        assert_eq!(a.bytes, b.bytes);
        let c = export("linear_bicycle", &linear_bicycle(), FmiVersion::V3, LIBRARY).unwrap();
        assert_ne!(a.bytes, c.bytes);
        assert!(a.model_description.contains("guid=\"{"));
        assert!(c.model_description.contains("instantiationToken=\"{"));
        // km/h converted once, at export.
        assert!(
            a.model_description
                .contains(&format!("start=\"{:?}\"", 50.0 / 3.6)),
            "{}",
            a.model_description
        );
    }

    #[test]
    fn mistakes_are_reported_each() {
        let mut settings = linear_bicycle();
        settings.push("foo=1".into());
        settings.push("design=\"everything\"".into());
        let Err(ExportError::Settings(errors)) =
            export("linear_bicycle", &settings, FmiVersion::V3, LIBRARY)
        else {
            panic!("accepted")
        };
        assert_eq!(errors.len(), 2, "{errors:?}");
        let first = errors[0].to_string();
        assert!(first.contains("--set foo=1") && first.contains("no parameter 'foo'"));
        let Err(ExportError::Settings(errors)) =
            export("linear_bicycle", &[], FmiVersion::V3, LIBRARY)
        else {
            panic!("accepted")
        };
        assert!(
            errors
                .iter()
                .any(|e| e.to_string().contains("parameter 'm' [kg]")),
            "{errors:?}"
        );
        assert!(matches!(
            export("warp_drive", &[], FmiVersion::V2, LIBRARY),
            Err(ExportError::Settings(_))
        ));
    }
}
