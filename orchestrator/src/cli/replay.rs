//! `replay`: one component of a finished run, re-run against its recorded inputs and
//! compared with its recorded outputs.

use std::path::PathBuf;

use engine::execution::{self, Ending, RunOptions};
use engine::run_dir::LOG_FILE;
use kind_replay::rerun::{self, Comparison, Tolerance};

use super::common::{results_folder, EXIT_CONFIG, EXIT_FAILED, EXIT_IO, EXIT_VERDICT};

#[derive(Debug, Clone, clap::Args)]
pub struct ReplayArgs {
    /// A finished run's folder (log.csv, summary.json, components/).
    run: PathBuf,
    /// The component to re-run.
    #[arg(long)]
    component: String,
    /// Folder for the re-run (default: runs/<scenario>-replay-<component>/<date-time>-<pid>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// With --out: clear the folder first if it holds files.
    #[arg(long)]
    force: bool,
    /// How close each replayed value must be to the recorded one: ABS,REL, matched when
    /// |replayed - recorded| <= ABS + REL*|recorded| at every row (default 0,0: equal).
    #[arg(
        long,
        value_name = "ABS,REL",
        default_value = "0,0",
        allow_hyphen_values = true
    )]
    tolerance: String,
    /// Change a parameter of the replayed component, KEY=VALUE
    /// (`components.controller.K=2.5`, in the parameter's SI unit); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
}

pub fn replay(args: &ReplayArgs) -> i32 {
    let tolerance = match Tolerance::parse(&args.tolerance) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_CONFIG;
        }
    };
    let prepared = match rerun::prepare(&args.run, &args.component, &args.overrides) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_CONFIG;
        }
    };
    let out = match results_folder(args.out.as_deref(), &prepared.scenario.name, args.force) {
        Ok(dir) => dir,
        Err(code) => return code,
    };
    println!(
        "replay     {} of {}: {} rows against its recorded inputs",
        args.component,
        args.run.display(),
        prepared.scenario.run.steps + 1
    );
    for set in &args.overrides {
        println!("set        {set}");
    }
    println!("compares   {}", prepared.compared.join(", "));
    if !prepared.not_logged.is_empty() {
        println!(
            "not logged {} (not compared)",
            prepared.not_logged.join(", ")
        );
    }
    let options = RunOptions {
        out_dir: Some(out.clone()),
        bench: super::bench_identity(),
        ..RunOptions::default()
    };
    let report = match execution::execute(&prepared.scenario, &options) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: cannot write the results: {e}");
            return EXIT_IO;
        }
    };
    if report.ending != Ending::Completed {
        eprintln!(
            "error: the re-run did not complete: {}",
            report.summary.error.as_deref().unwrap_or("")
        );
        println!("results: {}", out.display());
        return EXIT_FAILED;
    }
    let comparison = match rerun::compare(
        &prepared.recorded_log,
        &out.join(LOG_FILE),
        &prepared.compared,
        tolerance,
    ) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_IO;
        }
    };
    let unit = |signal: &str| {
        prepared
            .scenario
            .logged
            .iter()
            .find(|s| s.name == signal)
            .map_or("1", |s| s.unit.as_str())
            .to_string()
    };
    print_table(&comparison, &unit);
    let matched = comparison.within_tolerance();
    match &comparison.first_difference {
        None => println!(
            "identical  {} rows of {} outputs, byte for byte",
            comparison.rows,
            prepared.compared.len()
        ),
        Some(d) if matched => println!(
            "within     tolerance {},{} (|error| <= abs + rel*|recorded|), though not identical: {d}",
            tolerance.abs, tolerance.rel
        ),
        Some(d) => eprintln!("differs    {d}"),
    }
    if !comparison.aligned {
        eprintln!("differs    the logs do not have the same rows at the same times");
    }
    let signals: Vec<serde_json::Value> = comparison
        .signals
        .iter()
        .map(|s| {
            serde_json::json!({
                "signal": s.signal,
                "unit": unit(&s.signal),
                "max_abs_error": finite(s.max_abs),
                "rms_error": finite(s.rms),
                "time_of_max": s.time_of_max,
                "rows_outside": s.rows_outside,
                "within_tolerance": s.within(),
            })
        })
        .collect();
    let mut verdict = serde_json::json!({
        "identical": comparison.identical(),
        "within_tolerance": matched,
        "tolerance": { "abs": tolerance.abs, "rel": tolerance.rel },
        "set": args.overrides,
        "rows": comparison.rows,
        "compared": prepared.compared,
        "signals": signals,
    });
    if let Some(d) = &comparison.first_difference {
        verdict["first_difference"] = serde_json::json!({
            "step": d.step,
            "time": d.time,
            "signal": d.signal,
            "recorded": d.recorded,
            "replayed": d.replayed,
        });
    }
    let text = serde_json::to_string_pretty(&verdict).unwrap_or_default() + "\n";
    for (name, text) in [
        (REPLAY_JSON, text),
        (REPLAY_CSV, table_csv(&comparison, &unit)),
    ] {
        let written = out.join(name);
        if let Err(e) = std::fs::write(&written, text) {
            eprintln!("error: cannot write {}: {e}", written.display());
            return EXIT_IO;
        }
    }
    println!("results: {}", out.display());
    if matched {
        0
    } else {
        EXIT_VERDICT
    }
}

/// The replay's verdict and its per-signal errors.
const REPLAY_JSON: &str = "replay.json";
const REPLAY_CSV: &str = "replay.csv";

/// JSON has no infinity: an infinite error (a non-finite value against another) is null.
fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// The per-signal error table on the terminal, a row per compared signal.
fn print_table(comparison: &Comparison, unit: &dyn Fn(&str) -> String) {
    let width = comparison
        .signals
        .iter()
        .map(|s| s.signal.len())
        .max()
        .unwrap_or(0)
        .max("signal".len());
    println!(
        "{:<width$}  {:>12}  {:>12}  {:>12}  {:<6}  within",
        "signal", "max |error|", "RMS error", "at t [s]", "unit"
    );
    for s in &comparison.signals {
        let at = s
            .time_of_max
            .map_or_else(|| "-".to_string(), |t| t.to_string());
        println!(
            "{:<width$}  {:>12.4e}  {:>12.4e}  {:>12}  {:<6}  {}",
            s.signal,
            s.max_abs,
            s.rms,
            at,
            unit(&s.signal),
            if s.within() { "yes" } else { "no" }
        );
    }
}

/// `replay.csv`: the same table, exact numbers (the shortest decimal that reads back).
fn table_csv(comparison: &Comparison, unit: &dyn Fn(&str) -> String) -> String {
    let mut text = String::from(
        "signal,unit,max_abs_error,rms_error,time_of_max [s],rows_outside,within_tolerance\n",
    );
    for s in &comparison.signals {
        let at = s.time_of_max.map_or_else(String::new, |t| t.to_string());
        text.push_str(&format!(
            "{},{},{},{},{at},{},{}\n",
            s.signal,
            unit(&s.signal),
            s.max_abs,
            s.rms,
            s.rows_outside,
            if s.within() { "yes" } else { "no" }
        ));
    }
    text
}
