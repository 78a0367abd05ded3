//! `run`, `check` and `describe`: one scenario, and the component kinds it is made of.

use std::path::PathBuf;

use engine::execution::{self, RunOptions};
use engine::run_dir::Existing;
use scenario::kinds;
use scenario::RunFlags;

use super::common::{load, EXIT_CONFIG};

#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// Scenario config (TOML), e.g. configs/hw1_step_50kph.toml, or an SSP system
    /// (x.ssp, a folder holding SystemStructure.ssd)
    #[arg(required = true)]
    config: Option<PathBuf>,
    /// Host every component inside the orchestrator's process.
    #[arg(long)]
    in_process: bool,
    /// Run folder for the results (default: runs/<scenario>/<date-time>-<pid>/); one that
    /// holds files already is refused.
    #[arg(long)]
    out: Option<PathBuf>,
    /// With --out: clear the folder first if it holds files.
    #[arg(long)]
    force: bool,
    /// Print only the run folder.
    #[arg(long, short)]
    quiet: bool,
    /// How processes wait for each other: blocking (default), spin (poll briefly, then
    /// block) or yield (poll).
    #[arg(long, value_name = "STRATEGY")]
    wait: Option<String>,
    /// Where the processes run: auto (default: all on one CPU), any (the OS decides), or
    /// CPU numbers, e.g. --cpus 0 or --cpus 0,1.
    #[arg(long, value_name = "CPUS")]
    cpus: Option<String>,
    /// Pace the steps to the wall clock, FACTOR times real time (default 1).
    #[arg(long, value_name = "FACTOR", num_args = 0..=1, default_missing_value = "1")]
    realtime: Option<f64>,
    /// With --realtime: what a missed deadline does: warn (count it, default), abort, or
    /// skip (count it and re-base the schedule at now).
    #[arg(long, value_name = "POLICY")]
    overrun: Option<String>,
    /// With --realtime: SCHED_FIFO priority of the orchestrator (components one less),
    /// only when asked for: off (default), auto (40 where permitted), or 2 to 98.
    #[arg(long, value_name = "PRIORITY")]
    realtime_priority: Option<String>,
    /// Override a config value, in TOML syntax: --set components.plant.v_x_kph=30
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// The log's formats, comma-separated, as [log] format: csv (always written), mf4
    /// (an ASAM MDF 4 copy, log.mf4, beside log.csv).
    #[arg(long, value_name = "FORMATS", value_delimiter = ',')]
    log_format: Option<Vec<String>>,
    /// Serve a live view of the run to a web browser (prints its address): on ADDR, by
    /// default loopback and a free port (docs/WEB.md).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1")]
    serve: Option<String>,
    /// With --serve: keep the page up after the run, until Ctrl-C.
    #[arg(long, requires = "serve")]
    keep_serving: bool,
    /// Apply the overrides an earlier run recorded (its overrides.csv) at the same
    /// steps, in place of the config's [[overrides]].
    #[arg(long = "overrides", value_name = "FILE")]
    overrides_file: Option<PathBuf>,
}

impl RunArgs {
    fn flags(&self) -> RunFlags {
        RunFlags {
            wait: self.wait.clone(),
            cpus: self.cpus.clone(),
            realtime_factor: self.realtime,
            overrun: self.overrun.clone(),
            realtime_priority: self.realtime_priority.clone(),
            in_process: self.in_process,
            log_format: self.log_format.clone(),
        }
    }
}

#[derive(Debug, Clone, clap::Args)]
pub struct CheckArgs {
    /// Scenario config (TOML) or SSP system to validate.
    config: PathBuf,
    /// Override a config value, in TOML syntax, as `run` takes it.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
}

pub fn run(args: &RunArgs) -> i32 {
    let Some(path) = &args.config else {
        eprintln!("error: no scenario config given");
        return EXIT_CONFIG;
    };
    let mut scenario = match execution::load_to_run(path, &args.overrides, &args.flags()) {
        Ok(s) => s,
        Err(code) => return code,
    };
    if let Some(file) = &args.overrides_file {
        match scenario.read_overrides(file) {
            Ok(overrides) => scenario.overrides = overrides,
            Err(e) => {
                eprintln!("error: --overrides {e}");
                return EXIT_CONFIG;
            }
        }
    }
    if !args.quiet {
        for note in &scenario.notes {
            eprintln!("note: {note}");
        }
    }
    transport::quiet_iceoryx_logging();
    // On a terminal only (not in CI, not piped, not with --quiet), like the sweep's.
    let bar = if args.quiet {
        None
    } else {
        super::studies::progress_bar(scenario.run.steps as usize, "steps")
    };
    // A live view steers the run (pause, step, overrides, stop) through its handle.
    let control = args.serve.is_some().then(engine::control::RunControl::new);
    let live = match (&args.serve, &control) {
        (Some(addr), Some(control)) => {
            match super::web::LiveView::start(&scenario, addr, control) {
                Ok(view) => Some(view),
                Err(code) => return code,
            }
        }
        _ => None,
    };
    let options = RunOptions {
        out_dir: args.out.clone(),
        existing: if args.force {
            Existing::Clear
        } else {
            Existing::Refuse
        },
        progress: bar.clone().map(|bar| {
            execution::Progress(std::sync::Arc::new(move |step, _| bar.set_position(step)))
        }),
        bench: super::bench_identity(),
        watcher: live
            .as_ref()
            .map(|view| execution::Watcher::new(Box::new(view.feed.observer()))),
        control: control.clone(),
    };
    let report = execution::execute(&scenario, &options);
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let Some(view) = live else {
        return execution::conclude(report, args.quiet);
    };
    let summary = match &report {
        Ok(r) => serde_json::to_value(&r.summary).unwrap_or_default(),
        Err(e) => serde_json::json!({"status": "failed", "error": e.to_string()}),
    };
    // The terminal is told first: with --keep-serving the page stays after.
    let code = execution::conclude(report, args.quiet);
    view.finish(summary, args.keep_serving);
    code
}

pub fn check(args: &CheckArgs) -> i32 {
    let Some(scenario) = load(&args.config, &args.overrides, &RunFlags::default()) else {
        return EXIT_CONFIG;
    };
    if let Err(problems) = studies::sweep::check_measures(&scenario) {
        for p in problems {
            eprintln!("error: {p}");
        }
        return EXIT_CONFIG;
    }
    // Every variant of a sweep, as `sweep` validates them before it runs any (a scaled
    // variant without the value it is given once measured).
    let invalid = studies::sweep::invalid_variants(
        &args.config,
        scenario.sweep.iter().map(|v| {
            let own = v.overrides_with(None);
            (
                v.name.as_str(),
                args.overrides.iter().chain(&own).cloned().collect(),
            )
        }),
    );
    if !invalid.0.is_empty() {
        eprintln!("{invalid}");
        return EXIT_CONFIG;
    }
    let Some(expiring) = run_certificates(&scenario) else {
        return EXIT_CONFIG;
    };
    let verdicts = match scenario.verdicts.len() {
        0 => String::new(),
        1 => ", 1 verdict".to_string(),
        n => format!(", {n} verdicts"),
    };
    println!(
        "{}: ok ({} components, {} steps of {} s{verdicts})",
        args.config.display(),
        scenario.components.len(),
        scenario.run.steps,
        scenario.run.step_size
    );
    for note in scenario.notes.iter().chain(&expiring) {
        println!("note: {note}");
    }
    let end = scenario.run.time(scenario.run.steps);
    for v in &scenario.verdicts {
        if let Some(t) = v.needs_until().filter(|t| *t > end + 1e-9) {
            println!(
                "note: verdict '{}' needs data up to {t} s, after the run's end ({end} s): it will not be evaluated",
                v.name
            );
        }
    }
    0
}

/// How soon before its end a run certificate is noted at `check`.
const EXPIRY_NOTICE_DAYS: i64 = 30;

/// The run's own certificate for each TLS host a component uses, against this machine's
/// clock: an expired one (or one not yet valid) is an error, named here because the
/// agent's refusal would reach the run only as a timeout; one near its end is a note.
/// `None` after printing the errors.
fn run_certificates(scenario: &scenario::Scenario) -> Option<Vec<String>> {
    let used = |name: &str| {
        (0..scenario.components.len()).any(|c| scenario.host_of(c).is_some_and(|h| h.name == name))
    };
    let mut notes = Vec::new();
    let mut failed = false;
    for spec in scenario.hosts.iter().filter(|h| used(&h.name)) {
        match hosting::remote::check_run_certificate(spec) {
            Ok(None) => {}
            Ok(Some(validity)) => {
                let left = net::pki::now()
                    .map(|now| {
                        (validity.not_after.unix_timestamp() - now.unix_timestamp()) / 86_400
                    })
                    .unwrap_or(i64::MAX);
                if left < EXPIRY_NOTICE_DAYS {
                    notes.push(format!(
                        "hosts.{}: the run's certificate expires on {} (UTC), in {left} day(s); {}",
                        spec.name,
                        net::pki::day(validity.not_after),
                        hosting::remote::RENEW_RUN_CERTIFICATE
                    ));
                }
            }
            Err(e) => {
                eprintln!("error: hosts.{}: {e}", spec.name);
                failed = true;
            }
        }
    }
    (!failed).then_some(notes)
}

pub fn describe(kind: Option<&str>, json: bool) -> i32 {
    let Some(name) = kind else {
        let all: Vec<cosim::ModelDescription> = kinds::providers()
            .iter()
            .flat_map(|p| p.descriptions())
            .collect();
        if json {
            let list: Vec<serde_json::Value> =
                all.iter().map(|d| description_json(d, &[])).collect();
            println!("{}", serde_json::Value::Array(list));
        } else {
            for d in &all {
                println!("{:<20} {:<10} {}", d.kind, d.role.as_str(), d.summary);
            }
        }
        return 0;
    };
    let show = |d: &cosim::ModelDescription, unsupported: &[(String, String)]| {
        if json {
            println!("{:#}", description_json(d, unsupported));
        } else {
            print_description(d, unsupported);
        }
    };
    if let Some(description) = kinds::description(name) {
        show(&description, &[]);
        return 0;
    }
    if scenario::systems::claiming(std::path::Path::new(name)).is_some() {
        return super::system::describe(std::path::Path::new(name), json);
    }
    // Something a provider can describe that is no kind's name: an FMU's file.
    match kinds::providers().iter().find_map(|p| p.describe(name)) {
        Some(Ok(kind)) => {
            show(kind.description(), kind.unsupported());
            0
        }
        Some(Err(e)) => {
            eprintln!("error: {e}");
            EXIT_CONFIG
        }
        None => {
            eprintln!(
                "error: unknown kind '{name}'; known kinds: {} (fmu: or a path to an .fmu; external: describe --external -- COMMAND){}",
                kinds::names().join(", "),
                scenario::suggest::did_you_mean(name, kinds::names().iter().map(String::as_str))
            );
            EXIT_CONFIG
        }
    }
}

/// `describe --units`: the closed list of units, with the config key suffixes that carry
/// each.
pub fn describe_units(json: bool) -> i32 {
    let suffix = |symbol: &str| {
        cosim::units::KEY_SUFFIXES
            .iter()
            .filter(|(_, s)| *s == symbol)
            .map(|(suffix, _)| *suffix)
            .collect::<Vec<_>>()
    };
    if json {
        let list: Vec<serde_json::Value> = cosim::units::UNITS
            .iter()
            .map(|u| {
                serde_json::json!({
                    "unit": u.symbol,
                    "si": u.si,
                    "factor": u.factor,
                    "key_suffixes": suffix(u.symbol),
                })
            })
            .collect();
        println!("{:#}", serde_json::Value::Array(list));
        return 0;
    }
    println!(
        "{:<14} {:<14} {:<24} key suffix",
        "unit", "SI unit", "factor to SI"
    );
    for u in cosim::units::UNITS {
        let suffixes = suffix(u.symbol);
        println!(
            "{:<14} {:<14} {:<24} {}",
            u.symbol,
            u.si,
            cosim::display::exact(u.factor),
            if suffixes.is_empty() {
                "-".to_string()
            } else {
                suffixes.join(", ")
            }
        );
    }
    0
}

/// The text `describe` shows for a variable's default.
fn default_text(v: &cosim::Variable) -> String {
    let takes_value = matches!(
        v.causality,
        cosim::Causality::Parameter | cosim::Causality::Input
    ) || v.start_settable;
    match &v.start {
        _ if !takes_value => "-".to_string(),
        None if v.optional => "optional".to_string(),
        None => "required".to_string(),
        Some(cosim::Value::Real(x)) if x.is_nan() => "optional".to_string(),
        Some(cosim::Value::Real(x)) => format!("{x}"),
        Some(cosim::Value::Text(s)) => format!("\"{s}\""),
        Some(cosim::Value::Integer(i)) => format!("{i}"),
        Some(cosim::Value::Boolean(b)) => format!("{b}"),
        Some(cosim::Value::Table(_)) => "[]".to_string(),
    }
}

/// `LOW..HIGH` of a variable's plausible range, `-` for none.
fn range_text(v: &cosim::Variable) -> String {
    v.range
        .map_or_else(|| "-".to_string(), |(low, high)| format!("{low}..{high}"))
}

/// A model description as JSON: what `describe --json` prints and tools read.
fn description_json(
    d: &cosim::ModelDescription,
    unsupported: &[(String, String)],
) -> serde_json::Value {
    use serde_json::json;
    let variables: Vec<serde_json::Value> = d
        .variables
        .iter()
        .map(|v| {
            let choices = match &v.ty {
                cosim::VariableType::Choice(words) => json!(words),
                _ => serde_json::Value::Null,
            };
            let columns = match &v.ty {
                cosim::VariableType::Table(units) => json!(units),
                _ => serde_json::Value::Null,
            };
            json!({
                "name": v.name,
                "causality": v.causality.as_str(),
                // Set during a run by an override (a real parameter only).
                "tunable": v.is_tunable(),
                "type": v.ty.name(),
                "unit": v.unit,
                "default": default_text(v),
                // An integer's range in integers (substeps: 1 to 10000, not 1.0).
                "range": v.range.map(|(low, high)| match v.ty {
                    cosim::VariableType::Integer => json!([low as i64, high as i64]),
                    _ => json!([low, high]),
                }),
                "choices": choices,
                "column_units": columns,
                "alias": v.alias.as_ref().map(|(a, f)| json!({"name": a, "factor": f})),
                "description": v.description,
            })
        })
        .collect();
    let unsupported: Vec<serde_json::Value> = unsupported
        .iter()
        .map(|(name, why)| json!({"name": name, "why": why}))
        .collect();
    json!({
        "kind": d.kind,
        "role": d.role.as_str(),
        "timing": format!("{:?}", d.timing).to_lowercase(),
        "summary": d.summary,
        "variables": variables,
        "not_signals": unsupported,
    })
}

/// An external component's description: what `COMMAND --describe` printed, checked, as
/// `describe KIND` shows a kind, then its fingerprint.
pub fn describe_external(program: &[String], json: bool) -> i32 {
    let here = std::path::Path::new(".");
    let command = kind_external::resolve_command(program, here);
    match kind_external::ExternalKind::describe(&command) {
        Ok(kind) if json => {
            let mut shown = description_json(&kind.description, &[]);
            shown["fingerprint"] = format!("{:#018x}", kind.fingerprint).into();
            println!("{shown:#}");
            0
        }
        Ok(kind) => {
            print_description(&kind.description, &[]);
            println!(
                "  fingerprint {:#018x} (FNV-1a 64 of what --describe printed)",
                kind.fingerprint
            );
            0
        }
        Err(e) => {
            eprintln!("error: {e}");
            EXIT_CONFIG
        }
    }
}

/// A kind's model description, one line per variable; then the variables it leaves out.
fn print_description(d: &cosim::ModelDescription, unsupported: &[(String, String)]) {
    println!(
        "{} ({}, {:?}): {}",
        d.kind,
        d.role.as_str(),
        d.timing,
        d.summary
    );
    for v in &d.variables {
        let alias = v
            .alias
            .as_ref()
            .map(|(a, f)| format!(" (alias {a}, x{f})"))
            .unwrap_or_default();
        // After the description, as an alias: the columns stay one word each.
        let tunable = if v.is_tunable() { " (tunable)" } else { "" };
        println!(
            "  {:<22} {:<20} {:<8} {:<12} {:<10} {:<16} {}{alias}{tunable}",
            v.name,
            v.causality.as_str(),
            v.ty.name(),
            v.unit,
            default_text(v),
            range_text(v),
            v.description
        );
    }
    for (variable, why) in unsupported {
        println!("  {variable:<22} not a bench variable: {why}");
    }
}
