//! A sweep: every variant of a config's `[sweep]`, each a run of its own — a child
//! `orchestrator run` with the variant's `--set` overrides, so that a variant's log is
//! exactly what running it alone gives, and a variant that crashes takes nothing else
//! down — in parallel up to the number of cores. A scaled sweep (`[sweep.scale]`) first
//! runs the scenario that measures what its multiples are of.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use observers::verdicts::{Outcome, Status};
use scenario::sweep::{Measure, Variant};
use scenario::{ConfigErrors, Scenario};
use serde::{Deserialize, Serialize};

use crate::parallel;

/// How to run a sweep.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// The `orchestrator` executable that runs each variant.
    pub executable: PathBuf,
    /// Runs at once.
    pub jobs: usize,
    /// The folder that gets one run folder per variant.
    pub out: PathBuf,
    /// Host each variant's components in-process.
    pub in_process: bool,
}

/// How one variant ended.
#[derive(Debug, Clone, Serialize)]
pub struct VariantOutcome {
    pub variant: String,
    pub overrides: Vec<String>,
    pub run_dir: PathBuf,
    pub exit_code: Option<i32>,
    pub error: Option<String>,
}

/// The exit code of a run that completed but failed a verdict.
pub const EXIT_VERDICT: i32 = 4;

impl VariantOutcome {
    /// The run completed and its verdicts passed.
    pub fn succeeded(&self) -> bool {
        self.exit_code == Some(0)
    }

    /// The run completed (its verdicts may have failed): its results are whole.
    pub fn completed(&self) -> bool {
        matches!(self.exit_code, Some(0) | Some(EXIT_VERDICT))
    }
}

/// A variant with every override, its scaled value resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedVariant {
    pub name: String,
    pub overrides: Vec<String>,
}

/// What a measuring scenario gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Measured {
    pub config: PathBuf,
    pub verdict: String,
    /// SI.
    pub value: f64,
    pub unit: String,
    pub run_dir: PathBuf,
}

/// Why a sweep could not run.
#[derive(Debug)]
pub enum SweepError {
    /// The config has no `[sweep]`.
    NoVariants(PathBuf),
    /// Variants whose config is wrong (every variant is validated before any runs).
    InvalidVariants(Vec<ConfigErrors>),
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The scenario a scaled sweep measures with did not give its value.
    Measure(String),
}

impl std::fmt::Display for SweepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SweepError::NoVariants(path) => write!(f, "{}: no [sweep] variants", path.display()),
            SweepError::InvalidVariants(errors) => {
                let texts: Vec<String> = errors.iter().map(|e| e.to_string()).collect();
                f.write_str(&texts.join("\n"))
            }
            SweepError::Io { path, source } => {
                write!(f, "cannot write {}: {source}", path.display())
            }
            SweepError::Measure(message) => f.write_str(message),
        }
    }
}

impl std::error::Error for SweepError {}

/// The default folder of a sweep's results: `runs/<scenario>/sweep-<date-time>-<pid>/`.
pub fn default_folder(scenario: &Scenario) -> std::io::Result<PathBuf> {
    let dir = engine::run_dir::create(None, &scenario.name)?;
    let name = dir
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let renamed = dir.with_file_name(format!("sweep-{name}"));
    Ok(std::fs::rename(&dir, &renamed).map_or(dir, |()| renamed))
}

/// The measurements the scaled variants among `variants` need, each run once (as a child
/// `orchestrator run` into `<measures>/<config>/`), by measure.
pub fn measure(
    variants: &[&Variant],
    measures: &Path,
    options: &SweepOptions,
) -> Result<BTreeMap<Measure, Measured>, SweepError> {
    let mut needed: Vec<&Measure> = variants
        .iter()
        .filter_map(|v| v.scaled.as_ref().map(|s| &s.measure))
        .collect();
    needed.sort();
    needed.dedup();
    let mut found = BTreeMap::new();
    for m in needed {
        let stem = m
            .config
            .file_stem()
            .map_or_else(|| "measure".into(), |s| s.to_string_lossy().into_owned());
        let dir = measures.join(&stem);
        let mut command = Command::new(&options.executable);
        command
            .arg("run")
            .arg(&m.config)
            .arg("--out")
            .arg(&dir)
            .arg("-q");
        if options.in_process {
            command.arg("--in-process");
        }
        hosting::processes::die_with_parent(&mut command, nix::sys::signal::Signal::SIGTERM);
        let shown = m.config.display();
        let output = command
            .output()
            .map_err(|e| SweepError::Measure(format!("cannot run {shown}: {e}")))?;
        let summary =
            std::fs::read_to_string(dir.join(engine::execution::SUMMARY_FILE)).map_err(|e| {
                SweepError::Measure(format!(
                    "{shown} gave no summary ({e}): {}",
                    String::from_utf8_lossy(&output.stderr).trim()
                ))
            })?;
        let verdicts: Vec<Outcome> = serde_json::from_str::<serde_json::Value>(&summary)
            .ok()
            .and_then(|v| serde_json::from_value(v.get("verdicts")?.clone()).ok())
            .unwrap_or_default();
        let Some(v) = verdicts.iter().find(|v| v.name == m.verdict) else {
            let names: Vec<&str> = verdicts.iter().map(|v| v.name.as_str()).collect();
            return Err(SweepError::Measure(format!(
                "{shown} has no verdict '{}' (it has: {})",
                m.verdict,
                names.join(", ")
            )));
        };
        let value = match (v.status, v.value) {
            (Status::Measured | Status::Pass, Some(x)) if x.is_finite() => x,
            _ => {
                return Err(SweepError::Measure(format!(
                    "{shown}: verdict '{}' gave no value ({}: {})",
                    m.verdict,
                    v.status.as_str(),
                    v.message
                )))
            }
        };
        found.insert(
            m.clone(),
            Measured {
                config: m.config.clone(),
                verdict: m.verdict.clone(),
                value,
                unit: v.unit.clone(),
                run_dir: dir,
            },
        );
    }
    Ok(found)
}

/// Checks, without running anything, that every measurement the scaled variants of
/// `scenario` need exists: its config loads and has the verdict, in the unit of the
/// parameter it scales. One message per problem.
pub fn check_measures(scenario: &Scenario) -> Result<(), Vec<String>> {
    let mut problems = Vec::new();
    let mut checked: Vec<&Measure> = Vec::new();
    for v in &scenario.sweep {
        let Some(s) = &v.scaled else { continue };
        if checked.contains(&&s.measure) {
            continue;
        }
        checked.push(&s.measure);
        let shown = s.measure.config.display();
        match Scenario::load(&s.measure.config) {
            Err(e) => problems.push(format!(
                "sweep.scale.of: {shown} is not a valid config:\n{e}"
            )),
            Ok(other) => match other.verdicts.iter().find(|x| x.name == s.measure.verdict) {
                None => {
                    let names: Vec<&str> = other.verdicts.iter().map(|x| x.name.as_str()).collect();
                    problems.push(format!(
                        "sweep.scale.of: {shown} has no verdict '{}' (it has: {})",
                        s.measure.verdict,
                        names.join(", ")
                    ));
                }
                Some(x) if x.unit != s.unit => problems.push(format!(
                    "sweep.scale.of: verdict '{}' of {shown} is in {}, but '{}' in {}",
                    x.name, x.unit, s.key, s.unit
                )),
                Some(_) => {}
            },
        }
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(problems)
    }
}

/// The variants with every override: a scaled one's value from its measurement, whose
/// unit must be the scaled parameter's.
pub fn resolve(
    variants: &[&Variant],
    measured: &BTreeMap<Measure, Measured>,
) -> Result<Vec<ResolvedVariant>, SweepError> {
    variants
        .iter()
        .map(|v| {
            let value = match &v.scaled {
                None => None,
                Some(s) => {
                    let m = measured.get(&s.measure).ok_or_else(|| {
                        SweepError::Measure(format!("variant '{}': not measured", v.name))
                    })?;
                    if m.unit != s.unit {
                        return Err(SweepError::Measure(format!(
                            "variant '{}': {} is in {}, but '{}' in {}",
                            v.name, m.verdict, m.unit, s.key, s.unit
                        )));
                    }
                    Some(m.value)
                }
            };
            Ok(ResolvedVariant {
                name: v.name.clone(),
                overrides: v.overrides_with(value),
            })
        })
        .collect()
}

/// Validates every variant, then runs them all; `done(variant)` is called as each ends.
/// The outcomes are in the variants' order and also written to `sweep.json`.
pub fn run(
    config: &Path,
    scenario: &Scenario,
    options: &SweepOptions,
    done: impl Fn(&str) + Sync,
) -> Result<Vec<VariantOutcome>, SweepError> {
    if scenario.sweep.is_empty() {
        return Err(SweepError::NoVariants(config.to_path_buf()));
    }
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| SweepError::Io { path, source }
    };
    std::fs::create_dir_all(&options.out).map_err(io(&options.out))?;
    let all: Vec<&Variant> = scenario.sweep.iter().collect();
    let measured = measure(&all, &options.out.join(MEASURES_FOLDER), options)?;
    let variants = resolve(&all, &measured)?;
    let invalid: Vec<ConfigErrors> = variants
        .iter()
        .filter_map(|v| {
            Scenario::load_with(config, &v.overrides)
                .err()
                .map(|e| e.in_variant(&v.name))
        })
        .collect();
    if !invalid.is_empty() {
        return Err(SweepError::InvalidVariants(invalid));
    }
    let outcomes = parallel::map(
        variants.len(),
        options.jobs,
        |i| run_one(config, &variants[i], options),
        |i| done(&variants[i].name),
    );
    let summary = options.out.join("sweep.json");
    let text = serde_json::to_string_pretty(&outcomes).unwrap_or_default();
    std::fs::write(&summary, text + "\n").map_err(io(&summary))?;
    Ok(outcomes)
}

/// The subfolder of a sweep's folder where its measuring scenarios run.
pub const MEASURES_FOLDER: &str = "measures";

/// Runs one variant as a child `orchestrator run` into `options.out/<variant>`.
pub fn run_one(config: &Path, variant: &ResolvedVariant, options: &SweepOptions) -> VariantOutcome {
    let dir = options.out.join(&variant.name);
    let mut command = Command::new(&options.executable);
    command
        .arg("run")
        .arg(config)
        .arg("--out")
        .arg(&dir)
        .arg("-q");
    // SIGTERM: a variant's orchestrator then stops its own components in order.
    hosting::processes::die_with_parent(&mut command, nix::sys::signal::Signal::SIGTERM);
    for o in &variant.overrides {
        command.arg("--set").arg(o);
    }
    if options.in_process {
        command.arg("--in-process");
    }
    let output = command.output();
    let (exit_code, error) = match output {
        Ok(o) => {
            let stderr = String::from_utf8_lossy(&o.stderr).trim().to_string();
            let completed = matches!(o.status.code(), Some(0) | Some(EXIT_VERDICT));
            (o.status.code(), (!completed).then_some(stderr))
        }
        Err(e) => (None, Some(e.to_string())),
    };
    VariantOutcome {
        variant: variant.name.clone(),
        overrides: variant.overrides.clone(),
        run_dir: dir,
        exit_code,
        error,
    }
}
