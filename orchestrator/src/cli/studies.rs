//! `sweep`, `phase-plane` and `analyze`: studies over a scenario.

use std::io::IsTerminal;
use std::path::PathBuf;

use cosim::units::STANDARD_GRAVITY;
use reporting::plots::study;
use scenario::RunFlags;
use studies::steady_state::{self, Options};
use studies::sweep::{self as sweeps, SweepOptions};

use super::common::{
    load, mark_study, results_folder, EXIT_CONFIG, EXIT_FAILED, EXIT_IO, EXIT_VERDICT,
};

const DEG: f64 = std::f64::consts::PI / 180.0;
const KPH: f64 = 1.0 / 3.6;

#[derive(Debug, Clone, clap::Args)]
pub struct SweepArgs {
    /// A config with a [sweep] table.
    config: PathBuf,
    /// Runs at once (default: the number of cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Folder for the variants' run folders (default: runs/<scenario>/sweep-<date-time>-<pid>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Host each variant's components in-process.
    #[arg(long)]
    in_process: bool,
    /// With --out: clear the folder first if it holds files.
    #[arg(long)]
    force: bool,
    /// Override a config value, in TOML syntax, as `run` takes it (repeatable); laid over the base config, before each variant's own overrides.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Run only slice I of N of the variants sorted by name (1 <= I <= N), e.g. --shard 2/4, or `auto`, as `test --shard`.
    #[arg(long, value_name = "I/N|auto[/N]")]
    shard: Option<String>,
}

#[derive(Debug, Clone, clap::Args)]
pub struct PhasePlaneArgs {
    /// Configs with a [phase_plane] table; a config with a [sweep] gives one phase
    /// plane per variant (a steering angle, a speed …).
    #[arg(required = true)]
    configs: Vec<PathBuf>,
    /// Folder for the results (default: runs/<scenario>/<date-time>-<pid>/); with
    /// several phase planes, one subfolder each.
    #[arg(long)]
    out: Option<PathBuf>,
    /// With --out: clear the folder first if it holds files.
    #[arg(long)]
    force: bool,
    /// Override a config value, in TOML syntax, as `run` takes it (repeatable); laid over every config (before a [sweep] variant's own overrides).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
}

#[derive(Debug, Clone, clap::Args)]
pub struct AnalyzeArgs {
    /// Scenario config whose vehicle is analysed, e.g. configs/lecture.toml
    config: PathBuf,
    /// The component that holds the single-track parameters.
    #[arg(long, default_value = "plant")]
    component: String,
    /// Speeds for the gain and mode table [km/h], comma-separated; the config's own v_x
    /// is added.
    #[arg(long, value_delimiter = ',', default_values_t = steady_state::DEFAULT_SPEEDS_KPH)]
    speeds_kph: Vec<f64>,
    /// Circle radius for the Ackermann and steering angles [m].
    #[arg(long, default_value_t = steady_state::DEFAULT_RADIUS)]
    radius: f64,
    /// Lateral acceleration for the steering angle on that circle [m/s²].
    #[arg(long, visible_alias = "lateral-acceleration", default_value_t = steady_state::DEFAULT_LATERAL_ACCELERATION)]
    ay: f64,
    /// Steering ratio i_s (default: the `i_s` parameter of the component that has one).
    #[arg(long)]
    steering_ratio: Option<f64>,
    /// Target understeer gradients for the design inverses [deg/g], comma-separated
    /// (default: neutral steer and the config's K_us_target).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    targets_deg_per_g: Option<Vec<f64>>,
    /// C_f + C_r [N/rad, per tire] kept by the split design
    /// (default: the config's stiffness_sum, else the vehicle's C_f + C_r).
    #[arg(long)]
    stiffness_sum: Option<f64>,
    /// Print the report as JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Also write the JSON report to this file.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override a config value, in TOML syntax, as `run` takes it (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
}

impl AnalyzeArgs {
    /// The analysis's choices in SI.
    fn options(&self) -> Options {
        Options {
            component: self.component.clone(),
            speeds: self.speeds_kph.iter().map(|v| v * KPH).collect(),
            radius: self.radius,
            lateral_acceleration: self.ay,
            steering_ratio: self.steering_ratio,
            targets: self.targets_deg_per_g.as_ref().map(|t| {
                t.iter()
                    .map(|k| k * DEG / STANDARD_GRAVITY)
                    .collect::<Vec<_>>()
            }),
            stiffness_sum: self.stiffness_sum,
        }
    }
}

pub fn sweep(args: &SweepArgs) -> i32 {
    let shard = match super::common::shard(args.shard.as_deref()) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let Some(scenario) = load(&args.config, &args.overrides, &RunFlags::default()) else {
        return EXIT_CONFIG;
    };
    let out = match &args.out {
        Some(dir) => match results_folder(Some(dir), &scenario.name, args.force) {
            Ok(dir) => dir,
            Err(code) => return code,
        },
        None => match sweeps::default_folder(&scenario) {
            Ok(dir) => dir,
            Err(e) => {
                eprintln!("error: cannot create the sweep's folder: {e}");
                return EXIT_IO;
            }
        },
    };
    if let Err(code) = mark_study(&out, "sweep", &scenario.name) {
        return code;
    }
    let options = SweepOptions {
        jobs: args.jobs.unwrap_or_else(studies::parallel::default_jobs),
        out: out.clone(),
        in_process: args.in_process,
        overrides: args.overrides.clone(),
        shard,
    };
    let progress = progress_bar(sweeps::of_shard(&scenario.sweep, shard).len(), "variants");
    let metrics = |o: &sweeps::VariantOutcome| study::metrics(&scenario.sweep_metrics, &o.run_dir);
    let outcomes = sweeps::run(&args.config, &scenario, &options, metrics, |variant| {
        if let Some(bar) = &progress {
            bar.set_message(variant.to_string());
            bar.inc(1);
        }
    });
    if let Some(bar) = progress {
        bar.finish_and_clear();
    }
    let outcomes = match outcomes {
        Ok(o) => o,
        Err(sweeps::SweepError::Io { path, source }) => {
            eprintln!("error: cannot write {}: {source}", path.display());
            return EXIT_IO;
        }
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_CONFIG;
        }
    };
    for o in &outcomes {
        let status = match o.exit_code {
            Some(0) => "ok",
            Some(EXIT_VERDICT) => "verdicts failed",
            _ => "FAILED",
        };
        println!("{:<24} {status:<7} {}", o.variant, o.run_dir.display());
        if let Some(e) = &o.error {
            eprintln!("  {}: {e}", o.variant);
        }
    }
    let done: Vec<PathBuf> = outcomes
        .iter()
        .filter(|o| o.completed())
        .map(|o| o.run_dir.clone())
        .collect();
    if !done.is_empty() {
        let figures = reporting::plots::homework_figures(&scenario.name, &done, &out.join("plots"));
        if let Some(Err(e)) = figures {
            eprintln!("warning: the overlay plots of the sweep could not be made: {e}");
        }
    }
    if !scenario.sweep_metrics.is_empty() {
        let names: Vec<String> = scenario
            .sweep_metrics
            .iter()
            .map(|m| m.name.clone())
            .collect();
        let design = if scenario.sweep.iter().any(|v| v.drawn) {
            study::Design::Sample
        } else {
            study::Design::Grid
        };
        if let Err(e) = study::study_figures(&outcomes, &names, design, &out.join("plots")) {
            eprintln!("warning: the figures of the study's metrics could not be made: {e}");
        }
    }
    println!("table: {}", out.join(sweeps::RESULTS_CSV).display());
    println!("results: {}", out.display());
    if !outcomes.iter().all(|o| o.completed()) {
        EXIT_FAILED
    } else if !outcomes.iter().all(|o| o.succeeded()) {
        EXIT_VERDICT
    } else {
        0
    }
}

/// A progress bar on a terminal; nothing in CI or when stderr is redirected. With a total
/// of 0 (not known in advance) it counts without a bar; with one, it estimates the time
/// left from the rate so far (indicatif's `{eta}`).
pub(super) fn progress_bar(total: usize, what: &str) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() || std::env::var_os("CI").is_some() {
        return None;
    }
    let (bar, template) = if total == 0 {
        (
            indicatif::ProgressBar::no_length(),
            format!("{{pos}} {what} {{msg}}"),
        )
    } else {
        (
            indicatif::ProgressBar::new(total as u64),
            format!("{{bar:40}} {{pos}}/{{len}} {what}, {{elapsed}} elapsed, ETA {{eta}} {{msg}}"),
        )
    };
    if let Ok(style) = indicatif::ProgressStyle::with_template(&template) {
        bar.set_style(style);
    }
    Some(bar)
}

/// Every phase plane asked for: each config, or each variant of a config's [sweep].
pub fn phase_plane(args: &PhasePlaneArgs) -> i32 {
    let mut planes = Vec::new();
    for path in &args.configs {
        let Some(scenario) = load(path, &args.overrides, &RunFlags::default()) else {
            return EXIT_CONFIG;
        };
        if scenario.phase_plane.is_none() {
            eprintln!("error: {}: no [phase_plane] table", path.display());
            return EXIT_CONFIG;
        }
        match studies::phase_plane::planes_of(path, &scenario, &args.overrides) {
            Ok(more) => planes.extend(more),
            Err(errors) => {
                eprintln!("{errors}");
                return EXIT_CONFIG;
            }
        }
    }
    let name = match planes.as_slice() {
        [(_, one)] => one.name.clone(),
        _ => "phase_planes".to_string(),
    };
    let base = match results_folder(args.out.as_deref(), &name, args.force) {
        Ok(dir) => dir,
        Err(code) => return code,
    };
    if let Err(code) = mark_study(&base, "phase-plane", &name) {
        return code;
    }
    match studies::phase_plane::analyse_planes(&planes, &base) {
        Ok(reports) => reports.iter().for_each(|r| print!("{}", r.text())),
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_IO;
        }
    }
    println!("results: {}", base.display());
    0
}

pub fn analyze(args: &AnalyzeArgs) -> i32 {
    let Some(scenario) = load(&args.config, &args.overrides, &RunFlags::default()) else {
        return EXIT_CONFIG;
    };
    let report = match steady_state::analyse(&scenario, &args.options()) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_CONFIG;
        }
    };
    let json = match serde_json::to_string_pretty(&report.to_json()) {
        Ok(j) => j + "\n",
        Err(e) => {
            eprintln!("error: cannot format the report: {e}");
            return EXIT_IO;
        }
    };
    if let Some(out) = &args.out {
        if let Err(e) = std::fs::write(out, &json) {
            eprintln!("error: cannot write {}: {e}", out.display());
            return EXIT_IO;
        }
    }
    if args.json {
        print!("{json}");
    } else {
        print!("{}", report.text());
        if let Some(out) = &args.out {
            println!("json: {}", out.display());
        }
    }
    0
}
