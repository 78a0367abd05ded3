//! `orchestrator sweep CONFIG`: every variant of the config's `[sweep]`, each a run of its
//! own (a child `orchestrator` with the variant's `--set` overrides, so a variant's log is
//! exactly what running it alone gives), in parallel up to the number of cores; then the
//! variants' figures overlaid.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use serde::Serialize;

use crate::config::sweep::Variant;

#[derive(Debug, Clone, clap::Args)]
pub struct SweepArgs {
    pub config: PathBuf,
    /// Runs at once (default: the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Folder for the variants' run folders (default: runs/<scenario>/sweep-<date-time>-<pid>/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Host each variant's components in-process.
    #[arg(long)]
    pub in_process: bool,
}

#[derive(Debug, Clone, Serialize)]
struct Outcome {
    variant: String,
    overrides: Vec<String>,
    run_dir: String,
    exit_code: Option<i32>,
    error: Option<String>,
}

pub fn run(args: &SweepArgs) -> i32 {
    let Some(scenario) = crate::cli::load(&args.config) else {
        return crate::cli::EXIT_CONFIG;
    };
    if scenario.sweep.is_empty() {
        eprintln!("error: {}: no [sweep] variants", args.config.display());
        return crate::cli::EXIT_CONFIG;
    }
    // Every variant is validated before any runs.
    let mut valid = true;
    for v in &scenario.sweep {
        if crate::cli::load_with(&args.config, &v.overrides).is_none() {
            eprintln!("error: in variant '{}' ({})", v.name, v.overrides.join(" "));
            valid = false;
        }
    }
    if !valid {
        return crate::cli::EXIT_CONFIG;
    }
    let out = match &args.out {
        Some(dir) => dir.clone(),
        None => match crate::run_dir::create(None, &scenario.name) {
            Ok(dir) => {
                // The default folder is named like a run's; a sweep's reads better as such.
                let renamed = dir.with_file_name(format!(
                    "sweep-{}",
                    dir.file_name()
                        .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
                ));
                std::fs::rename(&dir, &renamed)
                    .map(|()| renamed)
                    .unwrap_or(dir)
            }
            Err(e) => return io_error(&e),
        },
    };
    if let Err(e) = std::fs::create_dir_all(&out) {
        return io_error(&e);
    }
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, scenario.sweep.len());
    let outcomes = run_all(&args.config, &scenario.sweep, &out, jobs, args.in_process);
    let failed = outcomes.iter().filter(|o| o.exit_code != Some(0)).count();
    for o in &outcomes {
        let status = if o.exit_code == Some(0) {
            "ok"
        } else {
            "FAILED"
        };
        println!("{:<24} {status:<7} {}", o.variant, o.run_dir);
        if let Some(e) = &o.error {
            eprintln!("  {}: {e}", o.variant);
        }
    }
    let text = serde_json::to_string_pretty(&outcomes).unwrap_or_default();
    if let Err(e) = std::fs::write(out.join("sweep.json"), text + "\n") {
        return io_error(&e);
    }
    let ok_dirs: Vec<PathBuf> = outcomes
        .iter()
        .filter(|o| o.exit_code == Some(0))
        .map(|o| PathBuf::from(&o.run_dir))
        .collect();
    if !ok_dirs.is_empty() {
        overlay_plots(&scenario.name, &ok_dirs, &out.join("plots"));
    }
    println!("results: {}", out.display());
    if failed > 0 {
        crate::cli::EXIT_FAILED
    } else {
        0
    }
}

fn io_error(e: &std::io::Error) -> i32 {
    eprintln!("error: cannot write the results: {e}");
    crate::cli::EXIT_IO
}

/// Runs the variants on `jobs` workers; results in the variants' order.
fn run_all(
    config: &Path,
    variants: &[Variant],
    out: &Path,
    jobs: usize,
    in_process: bool,
) -> Vec<Outcome> {
    let progress = progress_bar(variants.len());
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Outcome>>> = Mutex::new(vec![None; variants.len()]);
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(variant) = variants.get(i) else {
                    break;
                };
                let outcome = run_one(config, variant, &out.join(&variant.name), in_process);
                if let Some(bar) = &progress {
                    bar.set_message(variant.name.clone());
                    bar.inc(1);
                }
                results.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(outcome);
            });
        }
    });
    if let Some(bar) = progress {
        bar.finish_and_clear();
    }
    results
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .flatten()
        .collect()
}

/// A progress bar on a terminal; nothing in CI or when stderr is redirected.
fn progress_bar(total: usize) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() || std::env::var_os("CI").is_some() {
        return None;
    }
    let bar = indicatif::ProgressBar::new(total as u64);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} variants {msg}")
    {
        bar.set_style(style);
    }
    Some(bar)
}

fn run_one(config: &Path, variant: &Variant, dir: &Path, in_process: bool) -> Outcome {
    let mut command = match std::env::current_exe() {
        Ok(exe) => Command::new(exe),
        Err(e) => {
            return Outcome {
                variant: variant.name.clone(),
                overrides: variant.overrides.clone(),
                run_dir: dir.display().to_string(),
                exit_code: None,
                error: Some(e.to_string()),
            }
        }
    };
    command
        .arg("run")
        .arg(config)
        .arg("--out")
        .arg(dir)
        .arg("-q");
    // SIGTERM: a variant's orchestrator then stops its own components in order.
    crate::hosting::processes::die_with_parent(&mut command, nix::sys::signal::Signal::SIGTERM);
    for o in &variant.overrides {
        command.arg("--set").arg(o);
    }
    if in_process {
        command.arg("--in-process");
    }
    let output = command.output();
    let (exit_code, error) = match output {
        Ok(o) => {
            let stderr = String::from_utf8_lossy(&o.stderr).trim().to_string();
            (o.status.code(), (!o.status.success()).then_some(stderr))
        }
        Err(e) => (None, Some(e.to_string())),
    };
    Outcome {
        variant: variant.name.clone(),
        overrides: variant.overrides.clone(),
        run_dir: dir.display().to_string(),
        exit_code,
        error,
    }
}

/// The homework's figure set when the scenario is one (`hw2_…`), overlaying the variants.
fn overlay_plots(scenario: &str, dirs: &[PathBuf], out: &Path) {
    let homework = ["hw1", "hw2", "hw4", "hw5"]
        .into_iter()
        .find(|h| scenario.starts_with(h));
    let Some(homework) = homework else { return };
    let args = crate::plots::PlotArgs {
        inputs: dirs.to_vec(),
        signals: Vec::new(),
        x: "time".into(),
        overlay: false,
        equal_axes: false,
        si: false,
        homework: Some(homework.to_string()),
        out: Some(out.to_path_buf()),
        name: "signals".into(),
        format: vec!["png".into(), "svg".into()],
        size: None,
    };
    if crate::plots::run(&args) != 0 {
        eprintln!("warning: the overlay plots of the sweep could not be made");
    }
}
