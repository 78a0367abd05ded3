//! A sweep: every variant of a config's `[sweep]`, each a run of its own — a process of
//! its own with the variant's overrides ([`engine::variant_process`]), so that a
//! variant's log is exactly what running it alone gives, and a variant that crashes takes
//! nothing else down — in parallel up to the number of cores. A scaled sweep (`[sweep.scale]`) first
//! runs the scenario that measures what its multiples are of.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use engine::run_dir::{RunFolderError, MEASURES_FOLDER, SWEEP_FILE};
use engine::summary::Summary;
use engine::variant_process::{self, VariantRequest};
use observers::verdicts::Status;
use scenario::sweep::{Measure, Variant};
use scenario::{ConfigErrors, Scenario};
use serde::{Deserialize, Serialize};

use crate::parallel;

/// How to run a sweep.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// Runs at once.
    pub jobs: usize,
    /// The folder that gets one run folder per variant.
    pub out: PathBuf,
    /// Host each variant's components in-process.
    pub in_process: bool,
    /// The command line's `--set` overrides, laid over the config before each variant's
    /// own (so a variant's own override of the same key wins).
    pub overrides: Vec<String>,
    /// Run only this slice of the variants (by their place among all, sorted by name),
    /// as `test --shard` does with its cases.
    pub shard: Option<crate::shard::Shard>,
}

impl SweepOptions {
    /// Every override of a variant with `own` overrides: the command line's, then its own.
    pub fn overrides_of(&self, own: &[String]) -> Vec<String> {
        self.overrides.iter().chain(own).cloned().collect()
    }
}

/// How one variant ended.
#[derive(Debug, Clone, Serialize)]
pub struct VariantOutcome {
    pub variant: String,
    pub overrides: Vec<String>,
    pub run_dir: PathBuf,
    pub exit_code: Option<i32>,
    pub error: Option<String>,
    /// The study's parameters and their values (drawn, for a sample), as TOML values.
    pub parameters: serde_json::Map<String, serde_json::Value>,
    /// `pass`, `verdicts failed` or `failed` (the run did not complete).
    pub outcome: &'static str,
    /// Each `[sweep.metrics]` value of the run (null where it has none).
    pub metrics: serde_json::Map<String, serde_json::Value>,
}

impl VariantOutcome {
    /// The run completed and its verdicts passed.
    pub fn succeeded(&self) -> bool {
        self.exit_code == Some(engine::execution::exit::COMPLETED)
    }

    /// The run completed (its verdicts may have failed): its results are whole.
    pub fn completed(&self) -> bool {
        variant_process::completed(self.exit_code)
    }
}

/// A variant with every override, its scaled value resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedVariant {
    pub name: String,
    pub overrides: Vec<String>,
    /// The study's parameters, `(key, TOML text)`.
    pub parameters: Vec<(String, String)>,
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
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The config has no `[sweep]`.
    #[error("{}: no [sweep] variants", .0.display())]
    NoVariants(PathBuf),
    /// Variants whose config is wrong (every variant is validated before any runs).
    #[error("{0}")]
    InvalidVariants(ConfigErrors),
    #[error("cannot write {}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The scenario a scaled sweep measures with did not give its value.
    #[error(transparent)]
    Measure(#[from] MeasureError),
}

/// Config errors, one after the other.
pub(crate) fn shown_all(errors: &[ConfigErrors]) -> String {
    let texts: Vec<String> = errors.iter().map(|e| e.to_string()).collect();
    texts.join("\n")
}

/// Why a measuring scenario did not give its value.
#[derive(Debug, thiserror::Error)]
pub enum MeasureError {
    #[error("cannot run {}: {source}", config.display())]
    Run {
        config: PathBuf,
        source: std::io::Error,
    },
    #[error("{} gave no summary ({}): {stderr}", config.display(), why(source))]
    NoSummary {
        config: PathBuf,
        source: RunFolderError,
        stderr: String,
    },
    #[error("{} has no verdict '{verdict}' (it has: {})", config.display(), has.join(", "))]
    NoVerdict {
        config: PathBuf,
        verdict: String,
        has: Vec<String>,
    },
    #[error("{}: verdict '{verdict}' gave no value ({status}: {message})", config.display())]
    NoValue {
        config: PathBuf,
        verdict: String,
        status: &'static str,
        message: String,
    },
    #[error("variant '{variant}': not measured")]
    NotMeasured { variant: String },
    #[error("variant '{variant}': {verdict} is in {unit}, but '{key}' in {scaled_unit}")]
    Unit {
        variant: String,
        verdict: String,
        unit: String,
        key: String,
        scaled_unit: String,
    },
}

/// Why a summary could not be read, as a parenthesis after the config's name.
fn why(e: &RunFolderError) -> String {
    match e {
        RunFolderError::Read { source, .. } => source.to_string(),
        other => other.to_string(),
    }
}

/// What is wrong with a measurement a scaled sweep needs ([`check_measures`]).
#[derive(Debug, thiserror::Error)]
pub enum MeasureProblem {
    #[error("sweep.scale.of: {} is not a valid config:\n{errors}", config.display())]
    InvalidConfig {
        config: PathBuf,
        errors: ConfigErrors,
    },
    #[error(
        "sweep.scale.of: {} has no verdict '{verdict}' (it has: {})",
        config.display(),
        has.join(", ")
    )]
    NoVerdict {
        config: PathBuf,
        verdict: String,
        has: Vec<String>,
    },
    #[error(
        "sweep.scale.of: verdict '{verdict}' of {} is in {unit}, but '{key}' in {scaled_unit}",
        config.display()
    )]
    Unit {
        config: PathBuf,
        verdict: String,
        unit: String,
        key: String,
        scaled_unit: String,
    },
}

/// The default folder of a sweep's results: `runs/<scenario>/sweep-<date-time>-<pid>/`.
pub fn default_folder(scenario: &Scenario) -> std::io::Result<PathBuf> {
    let dir = engine::run_dir::create(None, &scenario.name)?;
    let name = dir
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let renamed = dir.with_file_name(format!("sweep-{name}"));
    Ok(std::fs::rename(&dir, &renamed).map_or(dir, |()| renamed))
}

/// The measurements the scaled variants among `variants` need, each run once (as a
/// variant of its own, into `<measures>/<config>/`), by measure.
pub fn measure(
    variants: &[&Variant],
    measures: &Path,
    options: &SweepOptions,
) -> Result<BTreeMap<Measure, Measured>, MeasureError> {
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
        let request = VariantRequest {
            config: m.config.clone(),
            overrides: Vec::new(),
            out: dir.clone(),
            in_process: options.in_process,
        };
        let config = || m.config.clone();
        let output = variant_process::run(&request).map_err(|source| MeasureError::Run {
            config: config(),
            source,
        })?;
        let summary = Summary::of_run(&dir).map_err(|source| MeasureError::NoSummary {
            config: config(),
            source,
            stderr: String::from_utf8_lossy(&output.stderr).trim().to_string(),
        })?;
        let verdicts = summary.verdicts;
        let Some(v) = verdicts.iter().find(|v| v.name == m.verdict) else {
            return Err(MeasureError::NoVerdict {
                config: config(),
                verdict: m.verdict.clone(),
                has: verdicts.iter().map(|v| v.name.clone()).collect(),
            });
        };
        let value = match (v.status, v.value) {
            (Status::Measured | Status::Pass, Some(x)) if x.is_finite() => x,
            _ => {
                return Err(MeasureError::NoValue {
                    config: config(),
                    verdict: m.verdict.clone(),
                    status: v.status.as_str(),
                    message: v.message.clone(),
                })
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
pub fn check_measures(scenario: &Scenario) -> Result<(), Vec<MeasureProblem>> {
    let mut problems = Vec::new();
    let mut checked: Vec<&Measure> = Vec::new();
    for v in &scenario.sweep {
        let Some(s) = &v.scaled else { continue };
        if checked.contains(&&s.measure) {
            continue;
        }
        checked.push(&s.measure);
        let config = s.measure.config.clone();
        match Scenario::load(&s.measure.config) {
            Err(errors) => problems.push(MeasureProblem::InvalidConfig { config, errors }),
            Ok(other) => match other.verdicts.iter().find(|x| x.name == s.measure.verdict) {
                None => problems.push(MeasureProblem::NoVerdict {
                    config,
                    verdict: s.measure.verdict.clone(),
                    has: other.verdicts.iter().map(|x| x.name.clone()).collect(),
                }),
                Some(x) if x.unit != s.unit => problems.push(MeasureProblem::Unit {
                    config,
                    verdict: x.name.clone(),
                    unit: x.unit.clone(),
                    key: s.key.clone(),
                    scaled_unit: s.unit.clone(),
                }),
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
) -> Result<Vec<ResolvedVariant>, MeasureError> {
    variants
        .iter()
        .map(|v| {
            let value = match &v.scaled {
                None => None,
                Some(s) => {
                    let m = measured
                        .get(&s.measure)
                        .ok_or_else(|| MeasureError::NotMeasured {
                            variant: v.name.clone(),
                        })?;
                    if m.unit != s.unit {
                        return Err(MeasureError::Unit {
                            variant: v.name.clone(),
                            verdict: m.verdict.clone(),
                            unit: m.unit.clone(),
                            key: s.key.clone(),
                            scaled_unit: s.unit.clone(),
                        });
                    }
                    Some(m.value)
                }
            };
            Ok(ResolvedVariant {
                name: v.name.clone(),
                overrides: v.overrides_with(value),
                parameters: v.parameters.clone(),
            })
        })
        .collect()
}

/// The variants a shard runs: those whose place among all, sorted by name, is the
/// shard's (every variant without a shard), in the config's order.
pub fn of_shard(variants: &[Variant], shard: Option<crate::shard::Shard>) -> Vec<&Variant> {
    let mut sorted: Vec<&str> = variants.iter().map(|v| v.name.as_str()).collect();
    sorted.sort_unstable();
    variants
        .iter()
        .filter(|v| {
            shard.is_none_or(|s| {
                sorted
                    .binary_search(&v.name.as_str())
                    .is_ok_and(|place| s.takes(place))
            })
        })
        .collect()
}

/// The config errors of the variants (their names and every override each is loaded
/// with), each error said once with the variants it is in; empty when all load.
pub fn invalid_variants<'v>(
    config: &Path,
    variants: impl Iterator<Item = (&'v str, Vec<String>)>,
) -> ConfigErrors {
    let per_variant: Vec<(String, ConfigErrors)> = variants
        .filter_map(|(name, overrides)| {
            Scenario::load_with(config, &overrides)
                .err()
                .map(|e| (name.to_string(), e))
        })
        .collect();
    ConfigErrors::of_variants(per_variant)
}

/// Validates every variant (of the shard), then runs them; `done(variant)` is called as
/// each ends, and `metrics(outcome)` gives each completed run's `[sweep.metrics]`. The
/// outcomes are in the variants' order and also written to `sweep.json` and
/// `results.csv`.
pub fn run(
    config: &Path,
    scenario: &Scenario,
    options: &SweepOptions,
    metrics: impl Fn(&VariantOutcome) -> serde_json::Map<String, serde_json::Value> + Sync,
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
    let all = of_shard(&scenario.sweep, options.shard);
    let measured = measure(&all, &options.out.join(MEASURES_FOLDER), options)?;
    let variants = resolve(&all, &measured)?;
    let invalid = invalid_variants(
        config,
        variants
            .iter()
            .map(|v| (v.name.as_str(), options.overrides_of(&v.overrides))),
    );
    if !invalid.0.is_empty() {
        return Err(SweepError::InvalidVariants(invalid));
    }
    let outcomes = parallel::map(
        variants.len(),
        options.jobs,
        |i| {
            let mut outcome = run_one(config, &variants[i], options);
            if outcome.completed() {
                outcome.metrics = metrics(&outcome);
            } else {
                outcome.metrics = scenario
                    .sweep_metrics
                    .iter()
                    .map(|m| (m.name.clone(), serde_json::Value::Null))
                    .collect();
            }
            outcome
        },
        |i| done(&variants[i].name),
    );
    let summary = options.out.join(SWEEP_FILE);
    let text = serde_json::to_string_pretty(&outcomes).unwrap_or_default();
    std::fs::write(&summary, text + "\n").map_err(io(&summary))?;
    let table = options.out.join(RESULTS_CSV);
    let names: Vec<&str> = scenario
        .sweep_metrics
        .iter()
        .map(|m| m.name.as_str())
        .collect();
    std::fs::write(&table, results_csv(&variants, &outcomes, &names)).map_err(io(&table))?;
    Ok(outcomes)
}

/// The results table of a sweep, in its folder.
pub const RESULTS_CSV: &str = "results.csv";

/// One row per variant: its name, each parameter's value (the union of the variants'
/// keys, in order of appearance), each metric (empty where the run has none) and how it
/// ended.
pub fn results_csv(
    variants: &[ResolvedVariant],
    outcomes: &[VariantOutcome],
    metrics: &[&str],
) -> String {
    let mut keys: Vec<&str> = Vec::new();
    for v in variants {
        for (k, _) in &v.parameters {
            if !keys.contains(&k.as_str()) {
                keys.push(k);
            }
        }
    }
    let mut header = vec!["variant".to_string()];
    header.extend(keys.iter().map(|k| csv_cell(k)));
    header.extend(metrics.iter().map(|m| csv_cell(m)));
    header.push("outcome".into());
    let mut text = header.join(",") + "\n";
    for (v, o) in variants.iter().zip(outcomes) {
        let mut row = vec![csv_cell(&v.name)];
        for k in &keys {
            let value = v.parameters.iter().find(|(p, _)| p == k).map(|(_, x)| x);
            // A TOML string's quotes are not part of the value.
            let shown = value.map_or_else(String::new, |x| {
                toml_value(x)
                    .as_str()
                    .map_or_else(|| x.clone(), str::to_string)
            });
            row.push(csv_cell(&shown));
        }
        for m in metrics {
            let cell = match o.metrics.get(*m) {
                Some(serde_json::Value::Number(n)) => n.to_string(),
                _ => String::new(),
            };
            row.push(cell);
        }
        row.push(o.outcome.to_string());
        text += &(row.join(",") + "\n");
    }
    text
}

/// A CSV cell, quoted when it holds a comma, a quote or a line break (RFC 4180).
fn csv_cell(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// A TOML value's text as JSON (a string as itself when it does not parse).
fn toml_value(text: &str) -> serde_json::Value {
    let parsed: Result<toml::Table, _> = format!("v = {text}").parse();
    parsed
        .ok()
        .and_then(|t| t.get("v").cloned())
        .and_then(|v| serde_json::to_value(v).ok())
        .unwrap_or_else(|| serde_json::Value::String(text.to_string()))
}

/// Runs one variant, in a process of its own, into `options.out/<variant>`.
pub fn run_one(config: &Path, variant: &ResolvedVariant, options: &SweepOptions) -> VariantOutcome {
    let dir = options.out.join(&variant.name);
    let request = VariantRequest {
        config: config.to_path_buf(),
        overrides: options.overrides_of(&variant.overrides),
        out: dir.clone(),
        in_process: options.in_process,
    };
    let (exit_code, error) = match variant_process::run(&request) {
        Ok(o) => {
            let stderr = String::from_utf8_lossy(&o.stderr).trim().to_string();
            let completed = variant_process::completed(o.status.code());
            (o.status.code(), (!completed).then_some(stderr))
        }
        Err(e) => (None, Some(e.to_string())),
    };
    let outcome = match exit_code {
        Some(engine::execution::exit::COMPLETED) => "pass",
        code if variant_process::completed(code) => "verdicts failed",
        _ => "failed",
    };
    VariantOutcome {
        variant: variant.name.clone(),
        overrides: variant.overrides.clone(),
        run_dir: dir,
        exit_code,
        error,
        parameters: variant
            .parameters
            .iter()
            .map(|(k, v)| (k.clone(), toml_value(v)))
            .collect(),
        outcome,
        metrics: serde_json::Map::new(),
    }
}
