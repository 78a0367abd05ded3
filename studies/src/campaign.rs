//! A test campaign: many scenarios (and every variant of their sweeps), each a test case
//! judged by its verdicts, run in parallel within the cores, each in a process of its own
//! (the sweep's machinery) in a folder of its own.
//!
//! A campaign larger than one machine is cut into shards: shard `I/N` takes the cases
//! whose place in the campaign's cases, sorted by name (`config` or `config/variant`), is
//! `I − 1` modulo `N` — the same slice on every machine given the same configs, whatever
//! their timing. Each shard writes `results.json`; [`merge`] joins the shards' results
//! into those of the whole campaign, the same as one unsharded run gives (up to wall
//! times and folders).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use engine::execution::exit;
use engine::run_dir::{MEASURES_FOLDER, RESULTS_FILE};
use engine::summary::Summary;
use observers::verdicts::{Outcome, Status};
use scenario::{ConfigErrors, Scenario};
use serde::{Deserialize, Serialize};

use crate::parallel;
pub use crate::shard::{Shard, ShardError};
use crate::sweep::{self, MeasureError, ResolvedVariant, SweepOptions};

/// One test case: a config, or one variant of its sweep.
#[derive(Debug, Clone)]
pub struct Case {
    /// `hw4_sweep/s1`, or `hw1_step_50kph` for a config without a sweep.
    pub name: String,
    /// The test suite: the config's name.
    pub suite: String,
    pub config: PathBuf,
    /// The sweep variant, if the case is one.
    variant: Option<scenario::sweep::Variant>,
}

/// How a case ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CaseStatus {
    /// The run completed and every verdict ended as expected (a failure by design is
    /// expected).
    Passed,
    /// The run completed and a verdict failed unexpectedly, or passed where it was
    /// expected to fail.
    Failed,
    /// The run did not complete (a component failed, a variant's config is wrong …).
    Error,
    /// The run completed but none of its verdicts could be evaluated.
    Skipped,
}

impl CaseStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            CaseStatus::Passed => "pass",
            CaseStatus::Failed => "FAIL",
            CaseStatus::Error => "ERROR",
            CaseStatus::Skipped => "skipped",
        }
    }
}

/// One case's result, as `results.json` holds it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseResult {
    pub name: String,
    pub suite: String,
    pub config: PathBuf,
    /// Every override of the variant (none for a plain config).
    pub overrides: Vec<String>,
    pub status: CaseStatus,
    pub exit_code: Option<i32>,
    /// The run folder, relative to the campaign's folder.
    pub run_dir: PathBuf,
    /// Wall-clock seconds of the case.
    pub time_s: f64,
    /// Why the run did not complete.
    pub error: Option<String>,
    pub verdicts: Vec<Outcome>,
    /// When the case started: ISO 8601, UTC (empty in results written before it was kept).
    #[serde(default)]
    pub timestamp: String,
    /// The machine that ran it (shards may run on several).
    #[serde(default)]
    pub hostname: String,
}

/// What a campaign (or a shard) wrote.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampaignResults {
    /// The shard this is, if the campaign was cut.
    pub shard: Option<Shard>,
    /// The cases of the whole campaign (every shard), by name.
    pub campaign_cases: Vec<String>,
    /// This run's cases, sorted by name.
    pub cases: Vec<CaseResult>,
}

impl CampaignResults {
    pub fn count(&self, status: CaseStatus) -> usize {
        self.cases.iter().filter(|c| c.status == status).count()
    }

    /// 0 when every case passed (or was skipped), 4 when a verdict failed, 1 when a run
    /// did not complete.
    pub fn exit_code(&self) -> i32 {
        if self.count(CaseStatus::Error) > 0 {
            exit::FAILED
        } else if self.count(CaseStatus::Failed) > 0 {
            exit::VERDICT
        } else {
            exit::COMPLETED
        }
    }

    /// The results as a table: one line per case, then the failures' messages.
    pub fn table(&self) -> String {
        let rows: Vec<[String; 4]> = self
            .cases
            .iter()
            .map(|c| {
                let count =
                    |pick: fn(&Outcome) -> bool| c.verdicts.iter().filter(|v| pick(v)).count();
                let failed = count(Outcome::unexpected_failure);
                let unexpected = count(Outcome::unexpected_pass);
                let expected = count(Outcome::expected_failure);
                let mut verdicts = if c.verdicts.is_empty() {
                    "no verdicts".to_string()
                } else if failed > 0 {
                    format!("{failed} of {} failed", c.verdicts.len())
                } else if c.verdicts.len() == 1 {
                    "1 verdict".to_string()
                } else {
                    format!("{} verdicts", c.verdicts.len())
                };
                if unexpected > 0 {
                    verdicts.push_str(&format!(", {unexpected} passed unexpectedly"));
                }
                if expected > 0 {
                    verdicts.push_str(&format!(", {expected} failed as expected"));
                }
                [
                    c.name.clone(),
                    c.status.as_str().to_string(),
                    verdicts,
                    c.run_dir.display().to_string(),
                ]
            })
            .collect();
        let header = ["case", "result", "verdicts", "run folder"];
        let mut widths = header.map(str::len);
        for row in &rows {
            for (w, cell) in widths.iter_mut().zip(row) {
                *w = (*w).max(cell.chars().count());
            }
        }
        let line = |cells: [&str; 4]| {
            format!(
                "{:<w0$}  {:<w1$}  {:<w2$}  {}\n",
                cells[0],
                cells[1],
                cells[2],
                cells[3],
                w0 = widths[0],
                w1 = widths[1],
                w2 = widths[2]
            )
        };
        let mut out = line(header);
        for r in &rows {
            out.push_str(&line([&r[0], &r[1], &r[2], &r[3]]));
        }
        for c in &self.cases {
            if let Some(e) = &c.error {
                out.push_str(&format!("  {}: {}\n", c.name, first_line(e)));
            }
            for v in c.verdicts.iter().filter(|v| v.unexpected_failure()) {
                out.push_str(&format!("  {}: {}: {}\n", c.name, v.name, v.message));
            }
            for v in c.verdicts.iter().filter(|v| v.unexpected_pass()) {
                let reason = v.reason.as_deref().unwrap_or("");
                out.push_str(&format!(
                    "  {}: {}: passed, but is expected to fail ({reason}): {}\n",
                    c.name, v.name, v.message
                ));
            }
        }
        let shard = self.shard.map_or_else(String::new, |s| {
            format!(" (shard {s} of {} cases)", self.campaign_cases.len())
        });
        let expected: usize = self
            .cases
            .iter()
            .map(|c| c.verdicts.iter().filter(|v| v.expected_failure()).count())
            .sum();
        let expected = match expected {
            0 => String::new(),
            1 => " (1 verdict failed as expected)".to_string(),
            n => format!(" ({n} verdicts failed as expected)"),
        };
        out.push_str(&format!(
            "{} cases{shard}: {} passed{expected}, {} failed, {} errors, {} skipped\n",
            self.cases.len(),
            self.count(CaseStatus::Passed),
            self.count(CaseStatus::Failed),
            self.count(CaseStatus::Error),
            self.count(CaseStatus::Skipped)
        ));
        out
    }
}

fn first_line(text: &str) -> &str {
    text.lines().next().unwrap_or(text)
}

/// Why a campaign could not run.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// Configs (or variants) that are wrong: nothing was run.
    #[error("{}", sweep::shown_all(.0))]
    Config(Vec<ConfigErrors>),
    /// Two configs of one name.
    #[error(
        "two configs are named '{name}': {} and {} (a case is named after its config's file name)",
        first.display(),
        second.display()
    )]
    SameName {
        name: String,
        first: PathBuf,
        second: PathBuf,
    },
    #[error("no configs to test")]
    NoCases,
    /// A scaled variant's measurement did not give its value.
    #[error(transparent)]
    Measure(#[from] MeasureError),
    #[error("cannot write {}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// Why the results of a campaign's folder could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ResultsError {
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: not a campaign's results: {source}", path.display())]
    Malformed {
        path: PathBuf,
        source: serde_json::Error,
    },
}

/// Why shards' results could not be merged.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    #[error(transparent)]
    Results(#[from] ResultsError),
    #[error("no results to merge")]
    Nothing,
    #[error(
        "{} is of another campaign (other configs) than {}",
        dir.display(),
        first.display()
    )]
    OtherCampaign { dir: PathBuf, first: PathBuf },
    #[error("{} is shard {shard}, the others are of {count}", dir.display())]
    OtherCount {
        dir: PathBuf,
        shard: Shard,
        count: usize,
    },
    #[error("shard {shard} is given twice ({})", dir.display())]
    Twice { shard: Shard, dir: PathBuf },
    #[error("shards missing: {}", .0.join(", "))]
    Missing(Vec<String>),
    #[error("the shards hold {held} cases, the campaign has {campaign}")]
    Cases { held: usize, campaign: usize },
}

/// Every case of `configs`, sorted by name, each config validated with the command line's
/// `overrides` laid over it (and every variant of its sweep that does not need a
/// measurement, with its own overrides after those: the others are validated once
/// measured).
pub fn cases(configs: &[PathBuf], overrides: &[String]) -> Result<Vec<Case>, CampaignError> {
    let mut cases = Vec::new();
    let mut errors = Vec::new();
    let mut suites: BTreeMap<String, PathBuf> = BTreeMap::new();
    for path in configs {
        let scenario = match Scenario::load_with(path, overrides) {
            Ok(s) => s,
            Err(e) => {
                errors.push(e);
                continue;
            }
        };
        if let Some(other) = suites.insert(scenario.name.clone(), path.clone()) {
            return Err(CampaignError::SameName {
                name: scenario.name.clone(),
                first: other,
                second: path.clone(),
            });
        }
        if scenario.sweep.is_empty() {
            cases.push(Case {
                name: scenario.name.clone(),
                suite: scenario.name.clone(),
                config: path.clone(),
                variant: None,
            });
            continue;
        }
        if let Err(problems) = sweep::check_measures(&scenario) {
            errors.push(ConfigErrors(
                problems
                    .into_iter()
                    .map(|p| scenario::ConfigError::new(None, "", p.to_string()))
                    .collect(),
            ));
        }
        for v in &scenario.sweep {
            if v.scaled.is_none() {
                let all: Vec<String> = overrides.iter().chain(&v.overrides).cloned().collect();
                if let Err(e) = Scenario::load_with(path, &all) {
                    errors.push(e.in_variant(&v.name));
                }
            }
            cases.push(Case {
                name: format!("{}/{}", scenario.name, v.name),
                suite: scenario.name.clone(),
                config: path.clone(),
                variant: Some(v.clone()),
            });
        }
    }
    if !errors.is_empty() {
        return Err(CampaignError::Config(errors));
    }
    if cases.is_empty() {
        return Err(CampaignError::NoCases);
    }
    cases.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(cases)
}

/// How to run a campaign.
#[derive(Debug, Clone)]
pub struct CampaignOptions {
    pub jobs: usize,
    /// The campaign's folder: `<suite>/` (a config) or `<suite>/<variant>/` per case, and
    /// `results.json`.
    pub out: PathBuf,
    pub in_process: bool,
    pub shard: Option<Shard>,
    /// The command line's `--set` overrides, laid over every config (before a variant's
    /// own overrides).
    pub overrides: Vec<String>,
}

/// Runs the cases of `configs` (this shard's, if cut), writes `results.json`, and returns
/// the results; `done(case)` is called as each case ends.
pub fn run(
    configs: &[PathBuf],
    options: &CampaignOptions,
    done: impl Fn(&str) + Sync,
) -> Result<CampaignResults, CampaignError> {
    let all = cases(configs, &options.overrides)?;
    let campaign_cases: Vec<String> = all.iter().map(|c| c.name.clone()).collect();
    let mine: Vec<Case> = all
        .into_iter()
        .enumerate()
        .filter(|(i, _)| options.shard.is_none_or(|s| s.takes(*i)))
        .map(|(_, c)| c)
        .collect();
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| CampaignError::Io { path, source }
    };
    std::fs::create_dir_all(&options.out).map_err(io(&options.out))?;
    let resolved = resolve(&mine, options)?;
    let cases: Vec<CaseResult> = parallel::map(
        mine.len(),
        options.jobs,
        |i| run_case(&mine[i], &resolved[i], options),
        |i| done(&mine[i].name),
    );
    let results = CampaignResults {
        shard: options.shard,
        campaign_cases,
        cases,
    };
    write_results(&results, &options.out)?;
    Ok(results)
}

/// Each case's overrides: a scaled variant's from its measurement, made once per config
/// (into `<suite>/measures/`); every resolved variant validated.
fn resolve(
    cases: &[Case],
    options: &CampaignOptions,
) -> Result<Vec<ResolvedVariant>, CampaignError> {
    let mut by_suite: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for (i, c) in cases.iter().enumerate() {
        by_suite.entry(c.suite.as_str()).or_default().push(i);
    }
    let mut resolved: Vec<Option<ResolvedVariant>> = vec![None; cases.len()];
    let mut errors = Vec::new();
    for (suite, indices) in by_suite {
        let variants: Vec<&scenario::sweep::Variant> = indices
            .iter()
            .filter_map(|&i| cases[i].variant.as_ref())
            .collect();
        let sweep_options = sweep_options(options, suite);
        let measured = sweep::measure(
            &variants,
            &sweep_options.out.join(MEASURES_FOLDER),
            &sweep_options,
        )?;
        let mut variant_results = sweep::resolve(&variants, &measured)?.into_iter();
        for &i in &indices {
            let c = &cases[i];
            let r = match &c.variant {
                None => ResolvedVariant {
                    name: c.suite.clone(),
                    overrides: Vec::new(),
                    parameters: Vec::new(),
                },
                Some(_) => match variant_results.next() {
                    Some(r) => r,
                    None => continue,
                },
            };
            if c.variant.as_ref().is_some_and(|v| v.scaled.is_some()) {
                let all = sweep_options.overrides_of(&r.overrides);
                if let Err(e) = Scenario::load_with(&c.config, &all) {
                    errors.push(e.in_variant(&r.name));
                }
            }
            resolved[i] = Some(r);
        }
    }
    if !errors.is_empty() {
        return Err(CampaignError::Config(errors));
    }
    Ok(resolved
        .into_iter()
        .zip(cases)
        .map(|(r, c)| {
            r.unwrap_or_else(|| ResolvedVariant {
                name: c.suite.clone(),
                overrides: Vec::new(),
                parameters: Vec::new(),
            })
        })
        .collect())
}

/// The sweep options of one suite: a variant's folder is `<out>/<suite>/<variant>`, a
/// plain config's `<out>/<suite>`.
fn sweep_options(options: &CampaignOptions, suite: &str) -> SweepOptions {
    SweepOptions {
        jobs: 1,
        out: options.out.join(suite),
        in_process: options.in_process,
        overrides: options.overrides.clone(),
        shard: None,
    }
}

fn run_case(case: &Case, variant: &ResolvedVariant, options: &CampaignOptions) -> CaseResult {
    let sweep_options = match case.variant {
        Some(_) => sweep_options(options, &case.suite),
        None => SweepOptions {
            out: options.out.clone(),
            ..sweep_options(options, &case.suite)
        },
    };
    let timestamp = engine::run_dir::utc_iso8601(
        SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_secs()),
    );
    let started = Instant::now();
    let outcome = sweep::run_one(&case.config, variant, &sweep_options);
    let time_s = started.elapsed().as_secs_f64();
    // A run that did not get to write its summary has no verdicts.
    let verdicts: Vec<Outcome> =
        Summary::of_run(&outcome.run_dir).map_or_else(|_| Vec::new(), |s| s.verdicts);
    let status = match outcome.exit_code {
        Some(exit::COMPLETED)
            if !verdicts.is_empty()
                && verdicts.iter().all(|v| v.status == Status::NotEvaluated) =>
        {
            CaseStatus::Skipped
        }
        Some(exit::COMPLETED) => CaseStatus::Passed,
        Some(exit::VERDICT) => CaseStatus::Failed,
        _ => CaseStatus::Error,
    };
    let error = match status {
        CaseStatus::Error => Some(
            outcome
                .error
                .clone()
                .filter(|e| !e.is_empty())
                .unwrap_or_else(|| format!("the run ended with exit code {:?}", outcome.exit_code)),
        ),
        _ => None,
    };
    CaseResult {
        name: case.name.clone(),
        suite: case.suite.clone(),
        config: case.config.clone(),
        overrides: variant.overrides.clone(),
        status,
        exit_code: outcome.exit_code,
        run_dir: outcome
            .run_dir
            .strip_prefix(&options.out)
            .map_or_else(|_| outcome.run_dir.clone(), Path::to_path_buf),
        time_s,
        error,
        verdicts,
        timestamp,
        hostname: hostname(),
    }
}

/// This machine's name, as the kernel has it ("localhost" when it cannot be read).
fn hostname() -> String {
    ["/proc/sys/kernel/hostname", "/etc/hostname"]
        .iter()
        .find_map(|p| {
            std::fs::read_to_string(p)
                .ok()
                .map(|t| t.trim().to_string())
                .filter(|t| !t.is_empty())
        })
        .unwrap_or_else(|| "localhost".to_string())
}

fn write_results(results: &CampaignResults, dir: &Path) -> Result<(), CampaignError> {
    let path = dir.join(RESULTS_FILE);
    let text = serde_json::to_string_pretty(results).map_err(|e| CampaignError::Io {
        path: path.clone(),
        source: std::io::Error::other(e),
    })?;
    std::fs::write(&path, text + "\n").map_err(|source| CampaignError::Io { path, source })
}

/// Reads the `results.json` of a campaign folder.
pub fn read_results(dir: &Path) -> Result<CampaignResults, ResultsError> {
    let path = dir.join(RESULTS_FILE);
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(source) => return Err(ResultsError::Read { path, source }),
    };
    serde_json::from_str(&text).map_err(|source| ResultsError::Malformed { path, source })
}

/// Joins the results of a campaign's shards (their folders, in any order) into the
/// results of the whole campaign: every case once, sorted by name, each run folder
/// relative to where the shard's folder is. Refuses shards of different campaigns, a
/// shard given twice, and a campaign with shards missing.
pub fn merge(dirs: &[PathBuf]) -> Result<CampaignResults, MergeError> {
    let mut parts = Vec::new();
    for dir in dirs {
        parts.push((dir, read_results(dir)?));
    }
    let Some((_, first)) = parts.first() else {
        return Err(MergeError::Nothing);
    };
    let campaign = first.campaign_cases.clone();
    let count = first.shard.map_or(1, |s| s.count);
    let mut seen_shards = Vec::new();
    for (dir, part) in &parts {
        if part.campaign_cases != campaign {
            return Err(MergeError::OtherCampaign {
                dir: dir.to_path_buf(),
                first: parts[0].0.to_path_buf(),
            });
        }
        let shard = part.shard.unwrap_or(Shard { index: 1, count: 1 });
        if shard.count != count {
            return Err(MergeError::OtherCount {
                dir: dir.to_path_buf(),
                shard,
                count,
            });
        }
        if seen_shards.contains(&shard.index) {
            return Err(MergeError::Twice {
                shard,
                dir: dir.to_path_buf(),
            });
        }
        seen_shards.push(shard.index);
    }
    let missing: Vec<String> = (1..=count)
        .filter(|i| !seen_shards.contains(i))
        .map(|i| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(MergeError::Missing(missing));
    }
    let mut cases: Vec<CaseResult> = Vec::new();
    for (dir, part) in parts {
        for mut case in part.cases {
            case.run_dir = dir.join(&case.run_dir);
            cases.push(case);
        }
    }
    cases.sort_by(|a, b| a.name.cmp(&b.name));
    let names: Vec<String> = cases.iter().map(|c| c.name.clone()).collect();
    if names != campaign {
        return Err(MergeError::Cases {
            held: names.len(),
            campaign: campaign.len(),
        });
    }
    Ok(CampaignResults {
        shard: None,
        campaign_cases: campaign,
        cases,
    })
}

/// Writes merged results into `dir` (its `results.json`).
pub fn write_merged(results: &CampaignResults, dir: &Path) -> Result<(), CampaignError> {
    std::fs::create_dir_all(dir).map_err(|source| CampaignError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    write_results(results, dir)
}
