//! `test` and `test merge`: scenarios as a CI test campaign, judged by their verdicts,
//! with JUnit XML for the CI server and shards for campaigns larger than one machine.

use std::path::{Path, PathBuf};

use studies::campaign::{self, CampaignError, CampaignOptions, CampaignResults};

use super::common::{mark_study, results_folder, EXIT_CONFIG, EXIT_IO};

#[derive(Debug, Clone, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct TestCommand {
    #[command(subcommand)]
    command: Option<TestSubcommand>,
    #[command(flatten)]
    run: TestArgs,
}

#[derive(Debug, Clone, clap::Subcommand)]
enum TestSubcommand {
    /// Join the results of a campaign's shards into one table (and one JUnit file).
    Merge(MergeArgs),
}

#[derive(Debug, Clone, clap::Args)]
pub struct TestArgs {
    /// Scenario configs; a config with a [sweep] is one test case per variant.
    #[arg(required = true)]
    configs: Vec<PathBuf>,
    /// Write the results as JUnit XML to this file.
    #[arg(long, value_name = "FILE")]
    junit: Option<PathBuf>,
    /// Run only slice I of N of the cases sorted by name (1 <= I <= N), e.g. --shard 2/4; `auto` takes it from a Slurm array, Kubernetes Indexed Job (`auto/N`) or GitLab `parallel`.
    #[arg(long, value_name = "I/N|auto[/N]")]
    shard: Option<String>,
    /// Runs at once (default: the number of cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Folder for the cases' run folders and results.json (default: runs/test/<date-time>-<pid>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// With --out: clear the folder first if it holds files.
    #[arg(long)]
    force: bool,
    /// Host each case's components in-process.
    #[arg(long)]
    in_process: bool,
    /// Override a config value, in TOML syntax, as `run` takes it (repeatable); laid over every config (before a [sweep] variant's own overrides).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
}

#[derive(Debug, Clone, clap::Args)]
struct MergeArgs {
    /// The folders of the shards' results (each with its results.json).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Write the merged results as JUnit XML to this file.
    #[arg(long, value_name = "FILE")]
    junit: Option<PathBuf>,
    /// Also write the merged results.json into this folder.
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn test(command: &TestCommand) -> i32 {
    match &command.command {
        Some(TestSubcommand::Merge(args)) => merge(args),
        None => run(&command.run),
    }
}

fn run(args: &TestArgs) -> i32 {
    let shard = match super::common::shard(args.shard.as_deref()) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let out = match results_folder(args.out.as_deref(), "test", args.force) {
        Ok(dir) => dir,
        Err(code) => return code,
    };
    if let Err(code) = mark_study(&out, "test", "test") {
        return code;
    }
    let options = CampaignOptions {
        jobs: args.jobs.unwrap_or_else(studies::parallel::default_jobs),
        out: out.clone(),
        in_process: args.in_process,
        shard,
        overrides: args.overrides.clone(),
    };
    let progress = super::studies::progress_bar(0, "cases");
    let results = campaign::run(&args.configs, &options, |case| {
        if let Some(bar) = &progress {
            bar.set_message(case.to_string());
            bar.inc(1);
        }
    });
    if let Some(bar) = progress {
        bar.finish_and_clear();
    }
    let results = match results {
        Ok(r) => r,
        Err(CampaignError::Io { path, source }) => {
            eprintln!("error: cannot write {}: {source}", path.display());
            return EXIT_IO;
        }
        Err(e @ CampaignError::Measure(_)) => {
            eprintln!("error: {e}");
            return super::common::EXIT_FAILED;
        }
        Err(e) => {
            eprintln!("{}", shown_error(&e));
            return EXIT_CONFIG;
        }
    };
    // The table and the JUnit file name each run folder where it is.
    let mut shown = results;
    for case in &mut shown.cases {
        case.run_dir = out.join(&case.run_dir);
    }
    finish(&shown, args.junit.as_deref(), Some(&out))
}

fn shown_error(e: &CampaignError) -> String {
    match e {
        CampaignError::Config(_) => e.to_string(),
        other => format!("error: {other}"),
    }
}

fn merge(args: &MergeArgs) -> i32 {
    let results = match campaign::merge(&args.dirs) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_CONFIG;
        }
    };
    if let Some(dir) = &args.out {
        if let Err(e) = campaign::write_merged(&results, dir) {
            eprintln!("error: {e}");
            return EXIT_IO;
        }
    }
    finish(&results, args.junit.as_deref(), args.out.as_deref())
}

/// Prints the table, writes the JUnit file, and gives the campaign's exit code.
fn finish(results: &CampaignResults, junit: Option<&Path>, folder: Option<&Path>) -> i32 {
    print!("{}", results.table());
    if let Some(path) = junit {
        if let Err(e) = std::fs::write(path, reporting::junit::write(results)) {
            eprintln!("error: cannot write {}: {e}", path.display());
            return EXIT_IO;
        }
        println!("junit: {}", path.display());
    }
    if let Some(dir) = folder {
        println!("results: {}", dir.display());
    }
    results.exit_code()
}
