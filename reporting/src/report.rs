//! `orchestrator report CONFIG`: one self-contained page per homework — the figures, the
//! key numbers and the parameters used — as `report.md` (images beside it) and
//! `report.html` (images inlined).
//!
//! A report config (`configs/reports/`) names its sections; each section is a scenario config, run as what it
//! is (a sweep, a phase plane, or one run), by the same library functions the commands use:
//!
//! ```toml
//! [report]
//! title = "HW2 — lane keeping with preview"
//! homework = "hw2"                       # the figure set
//! analyze = "hw1_step_50kph.toml"        # optional: the steady-state analysis
//! [[report.sections]]
//! title = "Preview distances 5, 10, 15, 30 m"
//! config = "hw2_sweep.toml"
//! numbers = ["tracking.y_r", "controller.delta_f"]  # final, min, max per variant
//! notes = "What the reader sees, where the spec expects it."  # optional free text
//! ```
//!
//! The config is read like a scenario: an unknown key (`titel`) is an error with file,
//! line and column. Numbers are shown in the sheets' units ([`cosim::display::sheet_unit`]),
//! paths relative to the repository (or to the report config). A section that fails is
//! marked on the page with its error and run folder, and the page is still written.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use cosim::display::{convert, format_number, sheet_unit, sheet_value};
use engine::run_dir;
use engine::summary::Summary;
use scenario::{ConfigError, ConfigErrors, Document, Node, Scenario, Table};
use studies::phase_plane::PhasePlaneError;
use studies::sweep::{SweepError, SweepOptions};

use crate::plots::{Format, PlotError, PlotRequest, Selection};

/// How to make a report page.
#[derive(Debug, Clone)]
pub struct ReportOptions {
    /// The report config (see `configs/reports/`).
    pub config: PathBuf,
    /// Folder for the page, its figures and its runs.
    pub out: PathBuf,
    /// The command line's `--set` overrides, laid over every scenario a section (and the
    /// steady-state analysis) loads, before a sweep variant's own.
    pub overrides: Vec<String>,
    /// What made the page, for its header.
    pub provenance: Provenance,
}

/// What made a page, so that it can be traced back: the bench's version and commit (known
/// to the orchestrator's build only, so handed down) and the command line.
#[derive(Debug, Clone, Default)]
pub struct Provenance {
    /// `0.1.0`.
    pub version: String,
    /// The git commit the bench is built from (`unknown` outside git).
    pub commit: String,
    /// The command line's words after the program's name.
    pub command: Vec<String>,
}

/// A word of a command line as a shell takes it back: quoted where it holds more than
/// letters, digits and `_-./:=,+@%`.
fn shell_word(word: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "_-./:=,+@%".contains(c);
    if !word.is_empty() && word.chars().all(plain) {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', "'\\''"))
    }
}

/// Why a page could not be made.
#[derive(Debug)]
pub enum ReportError {
    /// The report config is wrong.
    Config(SpecError),
    /// Sections could not be run or drawn: the page was written with them marked.
    Sections {
        page: PathBuf,
        /// Title and error of each failed section.
        failed: Vec<(String, String)>,
    },
    /// The page could not be written.
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

impl std::fmt::Display for ReportError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReportError::Config(e) => e.fmt(f),
            ReportError::Sections { page, failed } => {
                for (i, (title, message)) in failed.iter().enumerate() {
                    if i > 0 {
                        writeln!(f)?;
                    }
                    write!(f, "section '{title}': {message}")?;
                }
                write!(
                    f,
                    "\n{} of the page's sections failed; they are marked in {}",
                    failed.len(),
                    page.display()
                )
            }
            ReportError::Io { path, source } => {
                write!(f, "cannot write {}: {source}", path.display())
            }
        }
    }
}

impl std::error::Error for ReportError {}

/// Why the report config cannot be read.
#[derive(Debug)]
pub enum SpecError {
    /// The file cannot be read or parsed, or a key of it is wrong (file, line, column,
    /// key).
    Config(ConfigError),
    /// The file has no `[report]` table.
    NoReportTable { path: PathBuf },
    /// `[report]` names no homework.
    NoHomework { path: PathBuf },
    /// A file the config names does not exist.
    MissingFile { path: PathBuf },
    /// The command line's `--set` overrides are wrong for a scenario the report runs
    /// (each error once, at its `--set #N`).
    Overrides(Vec<scenario::ConfigError>),
}

impl std::fmt::Display for SpecError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SpecError::Config(e) => e.fmt(f),
            SpecError::NoReportTable { path } => {
                write!(
                    f,
                    "{}: a report config has a [report] table",
                    path.display()
                )
            }
            SpecError::NoHomework { path } => {
                write!(f, "{}: [report] needs homework = \"hw1\"…", path.display())
            }
            SpecError::MissingFile { path } => {
                write!(f, "file '{}' does not exist", path.display())
            }
            SpecError::Overrides(errors) => {
                for (i, e) in errors.iter().enumerate() {
                    if i > 0 {
                        write!(f, "\nerror: ")?;
                    }
                    e.fmt(f)?;
                }
                Ok(())
            }
        }
    }
}

impl std::error::Error for SpecError {}

/// Why a section of the page could not be made; its message goes on the page.
#[derive(Debug)]
pub enum SectionError {
    /// The section's scenario config (or a phase plane's) is wrong.
    Config(ConfigErrors),
    Sweep(SweepError),
    /// A variant of the sweep did not complete.
    Variant {
        variant: String,
        error: String,
    },
    PhasePlane(PhasePlaneError),
    /// The run could not be started or its files written.
    Run(engine::execution::ExecuteError),
    /// The run ended with an error.
    RunFailed(String),
    /// The figures or a run's log.
    Plot(PlotError),
    /// A file or folder of the runs cannot be read.
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A run's parameter file is not TOML.
    Parameters {
        path: PathBuf,
        source: toml::de::Error,
    },
}

impl std::fmt::Display for SectionError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SectionError::Config(e) => e.fmt(f),
            SectionError::Sweep(e) => e.fmt(f),
            SectionError::Variant { variant, error } => {
                write!(f, "variant '{variant}' failed: {error}")
            }
            SectionError::PhasePlane(e) => e.fmt(f),
            SectionError::Run(e) => e.fmt(f),
            SectionError::RunFailed(error) => write!(f, "the run failed: {error}"),
            SectionError::Plot(e) => e.fmt(f),
            SectionError::Read { path, source } => write!(f, "{}: {source}", path.display()),
            SectionError::Parameters { path, source } => {
                write!(f, "{}: {source}", path.display())
            }
        }
    }
}

impl std::error::Error for SectionError {}

struct Section {
    title: String,
    config: PathBuf,
    numbers: Vec<String>,
    notes: Option<String>,
}

struct ReportSpec {
    title: String,
    homework: String,
    analyze: Option<PathBuf>,
    notes: Option<String>,
    sections: Vec<Section>,
    /// Where paths on the page are shown from: the repository's root, else the config's
    /// folder.
    root: PathBuf,
}

/// The keys a report config may have.
const REPORT_KEYS: &[&str] = &["title", "homework", "analyze", "notes", "sections"];
const SECTION_KEYS: &[&str] = &["title", "config", "numbers", "notes"];

/// The repository holding `path` (the nearest folder up with `.git`), else the folder
/// of `path`.
fn repository_root(path: &Path) -> PathBuf {
    let dir = std::fs::canonicalize(path)
        .ok()
        .and_then(|p| p.parent().map(Path::to_path_buf))
        .unwrap_or_else(|| path.parent().unwrap_or(Path::new(".")).to_path_buf());
    dir.ancestors()
        .find(|d| d.join(".git").exists())
        .map_or(dir.clone(), Path::to_path_buf)
}

/// A path as the page shows it: relative to `root` where it lies under it, `..` resolved.
fn shown_path(path: &Path, root: &Path) -> String {
    let absolute = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    match absolute.strip_prefix(root) {
        Ok(relative) => relative.display().to_string(),
        Err(_) => path.display().to_string(),
    }
}

/// Text with every absolute path under `root` made relative to it.
fn without_machine_paths(text: &str, root: &Path) -> String {
    let prefix = format!("{}/", root.display());
    if root.as_os_str().is_empty() || prefix == "/" {
        return text.to_string();
    }
    text.replace(&prefix, "")
}

/// The page as blocks, written out as Markdown and as HTML.
enum Block {
    Heading(usize, String),
    Text(String),
    /// A section or analysis that failed, with its error.
    Failed(String),
    Pre(String),
    Table(Vec<String>, Vec<Vec<String>>),
    Image(PathBuf, String),
}

/// Runs every section of the report config and writes `report.md` and `report.html` into
/// the out folder; returns the path of the HTML page. A section that fails is marked on
/// the page, which is written all the same, and the error is [`ReportError::Sections`].
pub fn run(options: &ReportOptions) -> Result<PathBuf, ReportError> {
    let spec = read_spec(&options.config).map_err(ReportError::Config)?;
    check_overrides(&spec, &options.overrides).map_err(ReportError::Config)?;
    let out = &options.out;
    std::fs::create_dir_all(out).map_err(|source| ReportError::Io {
        path: out.clone(),
        source,
    })?;
    let font = crate::plots::figure::write_font_file(&out.join("fonts")).map_err(|source| {
        ReportError::Io {
            path: out.join("fonts"),
            source,
        }
    })?;
    let mut blocks = vec![Block::Heading(1, spec.title.clone())];
    blocks.push(header_table(options, &spec.root));
    if let Some(notes) = &spec.notes {
        blocks.push(Block::Text(notes.clone()));
    }
    let mut failed = Vec::new();
    if let Some(config) = &spec.analyze {
        let title = "Steady-state analysis";
        blocks.push(Block::Heading(2, title.into()));
        let analysis = Scenario::load_with(config, &options.overrides)
            .map_err(|e| e.to_string())
            .and_then(|scenario| {
                studies::steady_state::analyse(&scenario, &Default::default())
                    .map_err(|e| e.to_string())
            });
        match analysis {
            Ok(analysis) => {
                let text = analysis.text().replace(
                    &config.display().to_string(),
                    &shown_path(config, &spec.root),
                );
                blocks.push(Block::Pre(without_machine_paths(&text, &spec.root)));
            }
            Err(message) => {
                let message = without_machine_paths(&message, &spec.root);
                blocks.push(Block::Failed(format!(
                    "This analysis failed: {message} (config `{}`).",
                    shown_path(config, &spec.root)
                )));
                failed.push((title.to_string(), message));
            }
        }
    }
    for (i, section) in spec.sections.iter().enumerate() {
        let folder = format!("section-{}", i + 1);
        let dir = out.join(&folder);
        let context = Context {
            spec: &spec,
            options,
            font: &font,
        };
        let (mut partial, outcome) = render_section(section, &dir, &context);
        match outcome {
            Ok(()) => blocks.extend(partial),
            Err(error) => {
                let message = without_machine_paths(&error.to_string(), &spec.root);
                if partial.is_empty() {
                    partial.push(Block::Heading(2, section.title.clone()));
                }
                partial.insert(
                    1,
                    Block::Failed(format!(
                        "This section failed: {message}. Its runs are in `{folder}/` beside this page."
                    )),
                );
                blocks.extend(partial);
                failed.push((section.title.clone(), message));
            }
        }
    }
    write_page(&spec.title, &blocks, out).map_err(|source| ReportError::Io {
        path: out.clone(),
        source,
    })?;
    let page = out.join(run_dir::REPORT_HTML_FILE);
    if failed.is_empty() {
        Ok(page)
    } else {
        Err(ReportError::Sections { page, failed })
    }
}

/// The page's header: the bench's version and commit, the date (UTC) and the command
/// line that made it (paths under the repository relative to it).
fn header_table(options: &ReportOptions, root: &Path) -> Block {
    let p = &options.provenance;
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let words: Vec<String> = std::iter::once("orchestrator".to_string())
        .chain(
            p.command
                .iter()
                .map(|w| shell_word(&without_machine_paths(w, root))),
        )
        .collect();
    Block::Table(
        vec!["made by".into(), String::new()],
        vec![
            vec![
                "bench".into(),
                format!("{} (commit {})", p.version, p.commit),
            ],
            vec![
                "date (UTC)".into(),
                format!("{}Z", run_dir::utc_iso8601(now)),
            ],
            vec!["command".into(), format!("`{}`", words.join(" "))],
        ],
    )
}

/// What every section is made with.
struct Context<'a> {
    spec: &'a ReportSpec,
    options: &'a ReportOptions,
    /// The one copy of the font that the SVGs reference.
    font: &'a Path,
}

fn read_spec(path: &Path) -> Result<ReportSpec, SpecError> {
    let document = Document::load(path).map_err(SpecError::Config)?;
    let sources = &document.sources;
    let error =
        |origin, key: &str, message: &str| SpecError::Config(sources.error(origin, key, message));
    let strict = |t: &Table, prefix: &str, allowed: &[&str]| -> Result<(), SpecError> {
        for e in &t.entries {
            if !allowed.contains(&e.key.as_str()) {
                return Err(error(
                    e.key_origin,
                    &format!("{prefix}{}", e.key),
                    &format!(
                        "unknown key; expected one of: {}{}",
                        allowed.join(", "),
                        scenario::suggest::did_you_mean(&e.key, allowed.iter().copied())
                    ),
                ));
            }
        }
        Ok(())
    };
    strict(&document.root, "", &["report"])?;
    let table = match document.root.get("report").map(|e| &e.item.node) {
        Some(Node::Table(t)) => t,
        _ => {
            return Err(SpecError::NoReportTable {
                path: path.to_path_buf(),
            })
        }
    };
    strict(table, "report.", REPORT_KEYS)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let text = |t: &Table, prefix: &str, key: &str| -> Result<Option<String>, SpecError> {
        match t.get(key) {
            None => Ok(None),
            Some(e) => match &e.item.node {
                Node::Str(s) => Ok(Some(s.clone())),
                other => Err(error(
                    e.item.origin,
                    &format!("{prefix}{key}"),
                    &format!("must be a string, not {}", other.kind()),
                )),
            },
        }
    };
    let file = |t: &Table, prefix: &str, key: &str| -> Result<Option<PathBuf>, SpecError> {
        let Some(name) = text(t, prefix, key)? else {
            return Ok(None);
        };
        let p = dir.join(&name);
        if p.is_file() {
            return Ok(Some(p));
        }
        Err(match t.get(key) {
            Some(e) => error(
                e.item.origin,
                &format!("{prefix}{key}"),
                &format!("file '{}' does not exist", p.display()),
            ),
            None => SpecError::MissingFile { path: p },
        })
    };
    let mut sections = Vec::new();
    if let Some(e) = table.get("sections") {
        let Node::Array(items) = &e.item.node else {
            return Err(error(
                e.item.origin,
                "report.sections",
                "must be an array of tables ([[report.sections]])",
            ));
        };
        for (i, item) in items.iter().enumerate() {
            let prefix = format!("report.sections[{i}].");
            let Node::Table(t) = &item.node else {
                return Err(error(
                    item.origin,
                    &format!("report.sections[{i}]"),
                    "a section is a table with title and config",
                ));
            };
            strict(t, &prefix, SECTION_KEYS)?;
            let numbers = match t.get("numbers") {
                None => Vec::new(),
                Some(e) => {
                    let bad = || {
                        error(
                            e.item.origin,
                            &format!("{prefix}numbers"),
                            "must be an array of signal names",
                        )
                    };
                    let Node::Array(a) = &e.item.node else {
                        return Err(bad());
                    };
                    a.iter()
                        .map(|i| match &i.node {
                            Node::Str(s) => Ok(s.clone()),
                            _ => Err(bad()),
                        })
                        .collect::<Result<Vec<_>, _>>()?
                }
            };
            sections.push(Section {
                title: text(t, &prefix, "title")?.unwrap_or_default(),
                config: file(t, &prefix, "config")?.ok_or_else(|| {
                    error(
                        item.origin,
                        &format!("report.sections[{i}]"),
                        "a section needs a config",
                    )
                })?,
                numbers,
                notes: text(t, &prefix, "notes")?,
            });
        }
    }
    Ok(ReportSpec {
        title: text(table, "report.", "title")?.unwrap_or_else(|| "Report".into()),
        homework: text(table, "report.", "homework")?.ok_or_else(|| SpecError::NoHomework {
            path: path.to_path_buf(),
        })?,
        analyze: file(table, "report.", "analyze")?,
        notes: text(table, "report.", "notes")?,
        sections,
        root: repository_root(path),
    })
}

/// The blocks of one section (on failure, those made so far), and its error if it failed.
fn render_section(
    section: &Section,
    dir: &Path,
    context: &Context,
) -> (Vec<Block>, Result<(), SectionError>) {
    let mut blocks = vec![Block::Heading(2, section.title.clone())];
    let outcome = section_body(section, dir, context, &mut blocks);
    (blocks, outcome)
}

/// Refuses, before anything runs, `overrides` that are wrong for a scenario the report
/// loads: the errors located at a `--set #N` (a section's own mistakes are the section's,
/// marked on the page).
fn check_overrides(spec: &ReportSpec, overrides: &[String]) -> Result<(), SpecError> {
    if overrides.is_empty() {
        return Ok(());
    }
    let configs = spec
        .analyze
        .iter()
        .chain(spec.sections.iter().map(|s| &s.config));
    let mut found: Vec<scenario::ConfigError> = Vec::new();
    for config in configs {
        let Err(errors) = Scenario::load_with(config, overrides) else {
            continue;
        };
        for e in errors.0 {
            let at_set = e
                .location
                .as_ref()
                .is_some_and(|at| at.file.to_string_lossy().starts_with("--set #"));
            if at_set && !found.contains(&e) {
                found.push(e);
            }
        }
    }
    if found.is_empty() {
        Ok(())
    } else {
        Err(SpecError::Overrides(found))
    }
}

fn section_body(
    section: &Section,
    dir: &Path,
    context: &Context,
    blocks: &mut Vec<Block>,
) -> Result<(), SectionError> {
    let options = context.options;
    let root = &context.spec.root;
    let page_dir = &options.out;
    let config = shown_path(&section.config, root);
    if let Some(notes) = &section.notes {
        blocks.push(Block::Text(notes.clone()));
    }
    let scenario =
        Scenario::load_with(&section.config, &options.overrides).map_err(SectionError::Config)?;
    blocks.push(Block::Text(format!(
        "Config `{config}` ({}), hash `{}`.",
        scenario.name, scenario.config_hash
    )));
    // The runs: each variant of a sweep, a phase plane, or the one run.
    let runs: Vec<(String, PathBuf)>;
    let plot_inputs: Vec<PathBuf>;
    let plots = dir.join(run_dir::PLOTS_FOLDER);
    if !scenario.sweep.is_empty() {
        let sweep = SweepOptions {
            jobs: studies::parallel::default_jobs(),
            out: dir.to_path_buf(),
            in_process: false,
            overrides: options.overrides.clone(),
            shard: None,
        };
        let metrics = |o: &studies::sweep::VariantOutcome| {
            crate::plots::study::metrics(&scenario.sweep_metrics, &o.run_dir)
        };
        let outcomes = studies::sweep::run(&section.config, &scenario, &sweep, metrics, |_| {})
            .map_err(SectionError::Sweep)?;
        if let Some(failed) = outcomes.iter().find(|o| !o.completed()) {
            return Err(SectionError::Variant {
                variant: failed.variant.clone(),
                error: failed.error.clone().unwrap_or_default(),
            });
        }
        runs = outcomes
            .into_iter()
            .map(|o| (o.variant, o.run_dir))
            .collect();
        plot_inputs = runs.iter().map(|(_, d)| d.clone()).collect();
    } else if scenario.phase_plane.is_some() {
        let planes =
            studies::phase_plane::planes_of(&section.config, &scenario, &options.overrides)
                .map_err(SectionError::Config)?;
        let reports =
            studies::phase_plane::analyse_planes(&planes, dir).map_err(SectionError::PhasePlane)?;
        for report in &reports {
            phase_plane_blocks(report, blocks);
        }
        runs = Vec::new();
        plot_inputs = vec![dir.to_path_buf()];
    } else {
        let run = engine::execution::execute(
            &scenario,
            &engine::execution::RunOptions {
                out_dir: Some(dir.to_path_buf()),
                ..Default::default()
            },
        )
        .map_err(SectionError::Run)?;
        if let Some(error) = &run.summary.error {
            return Err(SectionError::RunFailed(error.clone()));
        }
        runs = vec![(scenario.name.clone(), dir.to_path_buf())];
        plot_inputs = runs.iter().map(|(_, d)| d.clone()).collect();
    }
    // The figures.
    crate::plots::plot(&PlotRequest {
        inputs: plot_inputs,
        selection: Selection::Homework(context.spec.homework.clone()),
        out: Some(plots.clone()),
        formats: vec![Format::Png, Format::Svg],
        size: None,
        font_file: Some(context.font.to_path_buf()),
        si: false,
    })
    .map_err(SectionError::Plot)?;
    let mut images: Vec<PathBuf> = std::fs::read_dir(&plots)
        .map_err(|source| SectionError::Read {
            path: plots.clone(),
            source,
        })?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .collect();
    images.sort();
    for image in images {
        let relative = image.strip_prefix(page_dir).unwrap_or(&image).to_path_buf();
        let name = image
            .file_stem()
            .map_or(String::new(), |s| s.to_string_lossy().into_owned());
        blocks.push(Block::Image(relative, name));
    }
    // The key numbers, per run, in the sheets' units.
    if !runs.is_empty() && !section.numbers.is_empty() {
        let logs = runs
            .iter()
            .map(|(_, d)| crate::plots::data::RunLog::load(d).map_err(SectionError::Plot))
            .collect::<Result<Vec<_>, _>>()?;
        // One row per run and signal: a column per statistic keeps the table a page wide
        // however many signals and variants there are.
        let header = ["run", "signal", "final", "min", "max"]
            .map(String::from)
            .to_vec();
        let mut rows = Vec::new();
        for ((name, _), log) in runs.iter().zip(&logs) {
            for n in &section.numbers {
                let column = log.find(n).map_err(SectionError::Plot)?;
                let values = &log.data[column];
                let (min, max) = values
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                        (a.min(*x), b.max(*x))
                    });
                let last = values.last().copied().unwrap_or(f64::NAN);
                let si = &log.columns[column].unit;
                let (factor, unit) = convert(si, sheet_unit(si));
                let signal = if unit.is_empty() || unit == "1" {
                    n.clone()
                } else {
                    format!("{n} [{unit}]")
                };
                let mut row = vec![name.clone(), signal];
                row.extend([last, min, max].map(|x| format_number(x * factor)));
                rows.push(row);
            }
        }
        blocks.push(Block::Heading(3, "Key numbers".into()));
        blocks.push(Block::Table(header, rows));
    }
    if !runs.is_empty() {
        verdict_blocks(&runs, page_dir, blocks);
        parameter_blocks(&scenario, &runs, root, blocks)?;
    }
    Ok(())
}

/// The verdicts of every run, as the terminal's table words them (`pass`, `FAIL`,
/// `fail (expected: <reason>)`): one row per run and verdict.
fn verdict_blocks(runs: &[(String, PathBuf)], page_dir: &Path, blocks: &mut Vec<Block>) {
    let mut rows = Vec::new();
    let mut run_rows = Vec::new();
    for (name, dir) in runs {
        let folder = dir
            .strip_prefix(page_dir)
            .unwrap_or(dir)
            .display()
            .to_string();
        let summary = Summary::of_run(dir);
        // Each run's own hash: a sweep variant's overrides are part of its config.
        run_rows.push(vec![
            name.clone(),
            format!("`{folder}/`"),
            summary
                .as_ref()
                .map_or("-".to_string(), |s| format!("`{}`", s.config_hash)),
        ]);
        match summary {
            Ok(summary) => {
                for v in &summary.verdicts {
                    let dash = |s: &str| {
                        if s.is_empty() {
                            "-".to_string()
                        } else {
                            s.to_string()
                        }
                    };
                    rows.push(vec![
                        name.clone(),
                        v.name.clone(),
                        dash(&v.shown),
                        dash(&v.limit),
                        v.result_text(),
                    ]);
                }
            }
            Err(e) => rows.push(vec![
                name.clone(),
                "-".into(),
                "-".into(),
                "-".into(),
                format!("no verdicts: {e}"),
            ]),
        }
    }
    blocks.push(Block::Heading(3, "Runs".into()));
    blocks.push(Block::Table(
        ["run", "folder", "config hash (summary.json)"]
            .map(String::from)
            .to_vec(),
        run_rows,
    ));
    blocks.push(Block::Heading(3, "Verdicts".into()));
    if rows.is_empty() {
        blocks.push(Block::Text("The scenario has no verdicts.".into()));
        return;
    }
    blocks.push(Block::Table(
        ["run", "verdict", "value", "limit", "outcome"]
            .map(String::from)
            .to_vec(),
        rows,
    ));
}

/// A phase plane in the sheets' units: how many starts converge, and its equilibria with
/// their type, in deg and deg/s.
fn phase_plane_blocks(report: &studies::phase_plane::PhasePlaneReport, blocks: &mut Vec<Block>) {
    let (deg, _) = convert("rad", sheet_unit("rad"));
    let beta = |x: f64| format_number(x * deg);
    blocks.push(Block::Heading(
        3,
        format!("Phase plane {}", report.scenario),
    ));
    blocks.push(Block::Text(format!(
        "{} of {} starts converge within β ± {}, γ ± {} of a stable equilibrium in {} s.",
        report.converged,
        report.total,
        sheet_value(report.tolerance[0], "rad"),
        sheet_value(report.tolerance[1], "rad/s"),
        format_number(report.horizon_s)
    )));
    let eigenvalue = |re: f64, im: f64| {
        if im == 0.0 {
            format_number(re)
        } else {
            format!(
                "{} {} {}i",
                format_number(re),
                if im < 0.0 { "−" } else { "+" },
                format_number(im.abs())
            )
        }
    };
    let rows = report
        .equilibria
        .iter()
        .map(|e| {
            let ev = &e.eigenvalues;
            vec![
                beta(e.state[0]),
                beta(e.state[1]),
                e.kind.label().to_string(),
                format!(
                    "{}; {}",
                    eigenvalue(ev.re[0], ev.im[0]),
                    eigenvalue(ev.re[1], ev.im[1])
                ),
                format!("{:.1e}", e.residual),
            ]
        })
        .collect();
    blocks.push(Block::Table(
        [
            "β [deg]",
            "γ [deg/s]",
            "type",
            "eigenvalues [1/s]",
            "residual",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    ));
}

/// A parameter value of a run's `components/<name>.params.toml` as the page shows it:
/// numbers in the sheets' units with the unit, paths relative to the repository.
fn shown_parameter(value: &toml::Value, si: &str, root: &Path) -> Option<String> {
    match value {
        toml::Value::Float(x) if x.is_nan() => None,
        toml::Value::Float(x) => Some(sheet_value(*x, si)),
        toml::Value::Integer(i) => Some(sheet_value(*i as f64, si)),
        toml::Value::String(s) => Some(format!("\"{}\"", without_machine_paths(s, root))),
        other => Some(without_machine_paths(&other.to_string(), root)),
    }
}

/// The parameters: those every run shares once per component, then what each variant
/// changes; and the calculated parameters, once where every run has the same.
fn parameter_blocks(
    scenario: &Scenario,
    runs: &[(String, PathBuf)],
    root: &Path,
    blocks: &mut Vec<Block>,
) -> Result<(), SectionError> {
    let unit_of = |c: &scenario::ComponentSpec, name: &str| -> String {
        c.description
            .variables
            .iter()
            .find(|v| v.name == name)
            .map_or(String::new(), |v| v.unit.clone())
    };
    // Per component, per run: the parameters as shown.
    let mut common_rows = Vec::new();
    let mut changes: Vec<Vec<String>> = vec![Vec::new(); runs.len()];
    for c in &scenario.components {
        let mut per_run: Vec<Vec<(String, String)>> = Vec::new();
        for (_, dir) in runs {
            let path = dir
                .join(run_dir::COMPONENTS_FOLDER)
                .join(run_dir::params_file_name(&c.name));
            let text = std::fs::read_to_string(&path).map_err(|source| SectionError::Read {
                path: path.clone(),
                source,
            })?;
            let table: toml::Table = text.parse().map_err(|source| SectionError::Parameters {
                path: path.clone(),
                source,
            })?;
            per_run.push(
                table
                    .iter()
                    .filter_map(|(k, v)| {
                        shown_parameter(v, &unit_of(c, k), root).map(|s| (k.clone(), s))
                    })
                    .collect(),
            );
        }
        let mut keys: Vec<&String> = per_run.iter().flatten().map(|(k, _)| k).collect();
        keys.sort();
        keys.dedup();
        let value = |run: usize, key: &str| {
            per_run[run]
                .iter()
                .find(|(k, _)| k == key)
                .map_or("(unset)".to_string(), |(_, v)| v.clone())
        };
        let mut common = Vec::new();
        for key in keys {
            let first = value(0, key);
            if (1..runs.len()).all(|r| value(r, key) == first) {
                common.push(format!("{key} = {first}"));
            } else {
                for (r, change) in changes.iter_mut().enumerate() {
                    change.push(format!("{}.{key} = {}", c.name, value(r, key)));
                }
            }
        }
        common_rows.push(vec![
            format!("{} ({})", c.name, c.kind.label()),
            common.join("; "),
        ]);
    }
    let heading = if runs.len() > 1 {
        "Parameters every variant shares"
    } else {
        "Parameters"
    };
    blocks.push(Block::Heading(3, heading.into()));
    blocks.push(Block::Table(
        vec!["component".into(), "parameters".into()],
        common_rows,
    ));
    if !scenario.sweep.is_empty() {
        blocks.push(Block::Heading(3, "What each variant changes".into()));
        let rows = scenario
            .sweep
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let changed = changes.get(i).map_or(String::new(), |c| c.join("; "));
                vec![v.name.clone(), changed, v.overrides.join(", ")]
            })
            .collect();
        blocks.push(Block::Table(
            vec!["variant".into(), "parameters".into(), "set by".into()],
            rows,
        ));
    }
    // Calculated parameters: (component.name, unit) → value per run.
    let mut calculated: Vec<(String, String, Vec<Option<f64>>)> = Vec::new();
    for (r, (_, dir)) in runs.iter().enumerate() {
        // A run without a readable summary shows no calculated parameters.
        let components = Summary::of_run(dir).map_or_else(|_| Vec::new(), |s| s.components);
        for c in &components {
            let component = c.name.as_str();
            let spec = scenario.components.iter().find(|s| s.name == component);
            for (k, v) in &c.calculated_parameters {
                let name = format!("{component}.{k}");
                let index = match calculated.iter().position(|(n, _, _)| *n == name) {
                    Some(i) => i,
                    None => {
                        let unit = spec.map_or(String::new(), |s| unit_of(s, k));
                        calculated.push((name, unit, vec![None; runs.len()]));
                        calculated.len() - 1
                    }
                };
                calculated[index].2[r] = Some(*v).filter(|v| v.is_finite());
            }
        }
    }
    if !calculated.is_empty() {
        let rows = calculated
            .iter()
            .map(|(name, unit, values)| {
                let shown: Vec<String> = values
                    .iter()
                    .map(|v| v.map_or("-".to_string(), |x| sheet_value(x, unit)))
                    .collect();
                let value = if shown.iter().all(|v| *v == shown[0]) {
                    shown[0].clone()
                } else {
                    runs.iter()
                        .zip(&shown)
                        .map(|((run, _), v)| format!("{run}: {v}"))
                        .collect::<Vec<_>>()
                        .join("; ")
                };
                vec![name.clone(), value]
            })
            .collect();
        blocks.push(Block::Heading(3, "Calculated parameters".into()));
        blocks.push(Block::Table(vec!["parameter".into(), "value".into()], rows));
    }
    Ok(())
}

fn write_page(title: &str, blocks: &[Block], dir: &Path) -> std::io::Result<()> {
    let mut md = String::new();
    let mut html = String::from(
        "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>TITLE</title><style>\
         body{font-family:sans-serif;max-width:1250px;margin:2em auto;line-height:1.4}\
         table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;font-size:90%}\
         img{max-width:100%;border:1px solid #ddd;margin:0.5em 0}pre{background:#f6f6f6;padding:1em;overflow-x:auto}\
         .failed{border-left:4px solid #c00;background:#fff0f0;padding:0.5em 1em}\
         </style></head><body>\n",
    )
    .replacen("TITLE", &escape(title), 1);
    for block in blocks {
        match block {
            Block::Heading(level, text) => {
                let _ = writeln!(md, "{} {text}\n", "#".repeat(*level));
                let _ = writeln!(html, "<h{level}>{}</h{level}>", inline(text));
            }
            Block::Text(text) => {
                let _ = writeln!(md, "{text}\n");
                let _ = writeln!(html, "<p>{}</p>", inline(text));
            }
            Block::Failed(text) => {
                let _ = writeln!(md, "> **FAILED** — {text}\n");
                let _ = writeln!(
                    html,
                    "<p class=\"failed\"><strong>FAILED</strong> — {}</p>",
                    inline(text)
                );
            }
            Block::Pre(text) => {
                let _ = writeln!(md, "```\n{}\n```\n", text.trim_end());
                let _ = writeln!(html, "<pre>{}</pre>", escape(text));
            }
            Block::Table(header, rows) => {
                let _ = writeln!(
                    md,
                    "| {} |\n|{}|",
                    header.join(" | "),
                    vec!["---"; header.len()].join("|")
                );
                for row in rows {
                    let _ = writeln!(md, "| {} |", row.join(" | "));
                }
                md.push('\n');
                let _ = write!(html, "<table><tr>");
                for h in header {
                    let _ = write!(html, "<th>{}</th>", inline(h));
                }
                let _ = writeln!(html, "</tr>");
                for row in rows {
                    let _ = write!(html, "<tr>");
                    for cell in row {
                        let _ = write!(html, "<td>{}</td>", inline(cell));
                    }
                    let _ = writeln!(html, "</tr>");
                }
                let _ = writeln!(html, "</table>");
            }
            Block::Image(path, alt) => {
                let _ = writeln!(md, "![{alt}]({})\n", path.display());
                let bytes = std::fs::read(dir.join(path))?;
                let _ = writeln!(
                    html,
                    "<img alt=\"{}\" src=\"data:image/png;base64,{}\">",
                    escape(alt),
                    crate::encoding::base64(&bytes)
                );
            }
        }
    }
    html.push_str("</body></html>\n");
    std::fs::write(dir.join(run_dir::REPORT_MD_FILE), md)?;
    std::fs::write(dir.join(run_dir::REPORT_HTML_FILE), html)
}

/// Text as HTML: escaped, with Markdown's `code` spans as `<code>`.
fn inline(text: &str) -> String {
    let mut html = String::new();
    let mut parts = text.split('`').peekable();
    let mut code = false;
    while let Some(part) = parts.next() {
        if code && parts.peek().is_none() {
            // An unpaired backtick stays as written.
            html.push('`');
            html.push_str(&escape(part));
            break;
        }
        if code {
            let _ = write!(html, "<code>{}</code>", escape(part));
        } else {
            html.push_str(&escape(part));
        }
        code = !code;
    }
    html
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backticks_are_code_in_html() {
        assert_eq!(
            inline("Config `a<b>.toml` (x)."),
            "Config <code>a&lt;b&gt;.toml</code> (x)."
        );
        assert_eq!(inline("one ` tick"), "one ` tick");
    }

    #[test]
    fn machine_paths_are_made_relative() {
        let root = Path::new("/home/u/simbench");
        assert_eq!(
            without_machine_paths("sat_table = \"/home/u/simbench/configs/sat.csv\"", root),
            "sat_table = \"configs/sat.csv\""
        );
    }
}
