//! `export-fmu`: a component kind as an FMI 2.0 / 3.0 Co-Simulation FMU. The packaging
//! lives in the `fmu-export` crate; this is its command line.

use std::path::{Path, PathBuf};

use simbench_fmu::layout::{Binding, FmiCausality};
use simbench_fmu::package::{self, ExportError};
use simbench_fmu::{FmiVersion, LIBRARY_FILE};

use super::common::{EXIT_CONFIG, EXIT_IO};

#[derive(Debug, Clone, clap::Args)]
pub struct ExportArgs {
    /// The component kind (`orchestrator describe` lists them).
    kind: String,
    /// FMI version of the FMU.
    #[arg(long, default_value = "2", value_parser = ["2", "3"])]
    fmi: String,
    /// Fix a parameter, or a start value with start.NAME, as a config's
    /// [components.<name>] table takes it (TOML syntax, unit suffixes): --set v_x_kph=50
    #[arg(long = "set", value_name = "NAME=VALUE")]
    settings: Vec<String>,
    /// The FMU file to write, e.g. plant.fmu
    #[arg(long)]
    out: PathBuf,
    /// The FMU's shared library (default: libsimbench_fmu.so of this executable's build,
    /// next to it or in deps/ beside it).
    #[arg(long)]
    library: Option<PathBuf>,
}

/// The library to package: `library` if given, else `libsimbench_fmu.so` as cargo
/// builds it into the target folder of this executable: next to it (`cargo build`) or in
/// `deps/` beside it (`cargo test` builds it there only), the newer of the two.
pub(super) fn library_path(library: Option<&Path>) -> Result<PathBuf, String> {
    if let Some(path) = library {
        return Ok(path.to_path_buf());
    }
    let exe = std::env::current_exe()
        .map_err(|e| format!("cannot find the orchestrator executable: {e}"))?;
    let dir = exe.parent().unwrap_or(Path::new("."));
    let beside = dir.join(LIBRARY_FILE);
    let newest = [beside.clone(), dir.join("deps").join(LIBRARY_FILE)]
        .into_iter()
        .filter_map(|p| {
            let modified = std::fs::metadata(&p).and_then(|m| m.modified()).ok()?;
            Some((modified, p))
        })
        .max_by_key(|(modified, _)| *modified)
        .map(|(_, p)| p);
    Ok(newest.unwrap_or(beside))
}

/// The bytes of the library to package (see [`library_path`]), or the error to show.
pub(super) fn library_bytes(library: Option<&Path>) -> Result<Vec<u8>, String> {
    let path = library_path(library)?;
    std::fs::read(&path).map_err(|e| {
        format!(
            "the FMU library {} cannot be read ({e}): build it with \
             `cargo build --release --workspace` (it lands next to the orchestrator \
             executable), or name it with --library",
            path.display()
        )
    })
}

pub fn export(args: &ExportArgs) -> i32 {
    let version = if args.fmi == "3" {
        FmiVersion::V3
    } else {
        FmiVersion::V2
    };
    let bytes = match library_bytes(args.library.as_deref()) {
        Ok(bytes) => bytes,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_CONFIG;
        }
    };
    let fmu = match package::export(&args.kind, &args.settings, version, &bytes) {
        Ok(fmu) => fmu,
        Err(ExportError::Settings(errors)) => {
            for e in &errors {
                eprintln!("error: {e}");
            }
            if errors.iter().any(|e| e.to_string().contains("is not set")) {
                eprintln!(
                    "hint: give every parameter without a default: --set NAME=VALUE \
                     (`orchestrator describe {}` lists them)",
                    args.kind
                );
            }
            return EXIT_CONFIG;
        }
        Err(e @ (ExportError::Layout(_) | ExportError::Description(_))) => {
            eprintln!("error: {e}");
            return EXIT_CONFIG;
        }
        Err(ExportError::Input(e)) => {
            eprintln!("error: {e}");
            return EXIT_CONFIG;
        }
    };
    if let Err(e) = write(&args.out, &fmu.bytes) {
        eprintln!("error: cannot write {}: {e}", args.out.display());
        return EXIT_IO;
    }
    let count = |keep: &dyn Fn(&simbench_fmu::layout::FmiVariable) -> bool| {
        fmu.variables.iter().filter(|v| keep(v)).count()
    };
    println!(
        "{}: FMI {} Co-Simulation FMU of {}: {} parameters ({} tunable), {} fixed at export, {} calculated parameters, {} inputs, {} outputs",
        args.out.display(),
        version.as_str(),
        fmu.model_identifier,
        count(&|v| v.causality == FmiCausality::Parameter),
        count(&|v| v.variability == simbench_fmu::layout::Variability::Tunable),
        count(&|v| v.binding == Binding::Constant),
        count(&|v| v.causality == FmiCausality::CalculatedParameter),
        count(&|v| v.causality == FmiCausality::Input),
        count(&|v| v.causality == FmiCausality::Output),
    );
    0
}

/// Writes the whole file or nothing: a temporary file beside it, renamed.
pub(super) fn write(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut temporary = path.as_os_str().to_owned();
    temporary.push(".partial");
    let temporary = PathBuf::from(temporary);
    std::fs::write(&temporary, bytes)?;
    std::fs::rename(&temporary, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&temporary);
    })
}
