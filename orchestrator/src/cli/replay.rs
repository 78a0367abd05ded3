//! `replay`: one component of a finished run, re-run against its recorded inputs and
//! compared with its recorded outputs.

use std::path::PathBuf;

use engine::execution::{self, Ending, RunOptions};
use engine::run_dir::LOG_FILE;
use kind_replay::rerun;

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
}

pub fn replay(args: &ReplayArgs) -> i32 {
    let prepared = match rerun::prepare(&args.run, &args.component) {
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
        "replay     {} of {}: {} steps against its recorded inputs",
        args.component,
        args.run.display(),
        prepared.scenario.run.steps + 1
    );
    println!("compares   {}", prepared.compared.join(", "));
    if !prepared.not_logged.is_empty() {
        println!(
            "not logged {} (not compared)",
            prepared.not_logged.join(", ")
        );
    }
    let options = RunOptions {
        out_dir: Some(out.clone()),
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
    let compared = rerun::compare(
        &prepared.recorded_log,
        &out.join(LOG_FILE),
        &prepared.compared,
    );
    let (code, verdict) = match compared {
        Ok(None) => (
            0,
            serde_json::json!({ "identical": true, "compared": prepared.compared }),
        ),
        Ok(Some(d)) => {
            eprintln!("differs    {d}");
            (
                EXIT_VERDICT,
                serde_json::json!({
                    "identical": false,
                    "compared": prepared.compared,
                    "step": d.step,
                    "time": d.time,
                    "signal": d.signal,
                    "recorded": d.recorded,
                    "replayed": d.replayed,
                }),
            )
        }
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_IO;
        }
    };
    if code == 0 {
        println!(
            "identical  {} rows of {} outputs, byte for byte",
            prepared.scenario.run.steps + 1,
            prepared.compared.len()
        );
    }
    let text = serde_json::to_string_pretty(&verdict).unwrap_or_default() + "\n";
    let written = out.join("replay.json");
    if let Err(e) = std::fs::write(&written, text) {
        eprintln!("error: cannot write {}: {e}", written.display());
        return EXIT_IO;
    }
    println!("results: {}", out.display());
    code
}
