//! `check-component`: the conformance check of a component process against
//! docs/PROTOCOL.md (kind_external::conformance), for a program in any language or a built-in
//! kind, each step reported as passed or failed.

use std::path::PathBuf;

use kind_external::conformance::{self, CheckOptions};
use kind_external::EXTERNAL_KIND;
use scenario::{ComponentSpec, Scenario};

use super::common::{EXIT_CONFIG, EXIT_FAILED};

#[derive(Debug, Clone, clap::Args)]
pub struct CheckComponentArgs {
    /// A built-in kind, hosted by `orchestrator component` as in a run.
    #[arg(long, conflicts_with_all = ["config", "program"])]
    kind: Option<String>,
    /// Take the component from a scenario config (with --component).
    #[arg(long, requires = "component", conflicts_with = "program")]
    config: Option<PathBuf>,
    /// The component of --config to check.
    #[arg(long, requires = "config")]
    component: Option<String>,
    /// A parameter, or an input's start value with start.NAME (the known input of every
    /// step), as a config's [components.<name>] table takes it: --set v_x_kph=100
    #[arg(long = "set", value_name = "NAME=VALUE", conflicts_with = "config")]
    settings: Vec<String>,
    /// Steps before the last instant.
    #[arg(long, default_value_t = 3)]
    steps: u64,
    /// Longest wait for one answer [s].
    #[arg(long, default_value_t = 5.0)]
    timeout: f64,
    /// Keep the launch, parameters and stderr files here (default: a temporary folder,
    /// removed afterwards).
    #[arg(long)]
    out: Option<PathBuf>,
    /// The program and its arguments (an external component), after `--`.
    #[arg(last = true, value_name = "COMMAND")]
    program: Vec<String>,
}

/// The component to check, as a config would configure it.
fn spec_of(args: &CheckComponentArgs) -> Result<ComponentSpec, Vec<String>> {
    if let (Some(path), Some(name)) = (&args.config, &args.component) {
        let scenario = Scenario::load(path).map_err(|e| vec![e.to_string()])?;
        return scenario
            .components
            .into_iter()
            .find(|c| &c.name == name)
            .ok_or_else(|| vec![format!("{} has no component '{name}'", path.display())]);
    }
    if let Some(kind) = &args.kind {
        return scenario::component_settings(kind, &args.settings).map_err(shown);
    }
    if args.program.is_empty() {
        return Err(vec![
            "name what to check: -- COMMAND… (a program), --kind KIND, or --config FILE --component NAME".into(),
        ]);
    }
    let words = toml::Value::Array(
        args.program
            .iter()
            .map(|w| toml::Value::String(w.clone()))
            .collect(),
    );
    let mut settings = vec![format!("command={words}")];
    settings.extend(args.settings.iter().cloned());
    scenario::component_settings(EXTERNAL_KIND, &settings).map_err(shown)
}

fn shown(errors: Vec<scenario::SettingError>) -> Vec<String> {
    errors.iter().map(ToString::to_string).collect()
}

pub fn check_component(args: &CheckComponentArgs) -> i32 {
    if !(args.timeout.is_finite() && args.timeout > 0.0 && args.timeout < 3600.0) {
        eprintln!("error: --timeout must be between 0 and 3600 s");
        return EXIT_CONFIG;
    }
    let spec = match spec_of(args) {
        Ok(spec) => spec,
        Err(errors) => {
            for e in errors {
                eprintln!("error: {e}");
            }
            return EXIT_CONFIG;
        }
    };
    let executable = match super::common::this_executable() {
        Ok(e) => e,
        Err(code) => return code,
    };
    transport::quiet_iceoryx_logging();
    let work_dir = args
        .out
        .clone()
        .unwrap_or_else(conformance::default_work_dir);
    let mut options = CheckOptions::new(executable, work_dir.clone());
    options.steps = args.steps;
    options.timeout = std::time::Duration::from_secs_f64(args.timeout);
    println!(
        "check-component: '{}', {} ({})",
        spec.name,
        spec.kind.label(),
        match spec.kind.process() {
            scenario::kinds::ProcessEntry::Program { command } =>
                scenario::kinds::shown_command(&command),
            scenario::kinds::ProcessEntry::Own { .. } =>
                format!("{} component", executable_name(&options.executable)),
        }
    );
    let outcomes = conformance::check(&spec, &options);
    for o in &outcomes {
        let verdict = if o.passed { "PASS" } else { "FAIL" };
        println!("{verdict}  {:<14} {}", o.name, o.detail);
    }
    let passed = outcomes.iter().filter(|o| o.passed).count();
    let failed = outcomes.len() - passed;
    println!("{passed} passed, {failed} failed");
    if args.out.is_none() {
        conformance::remove_work_dir(&work_dir);
    }
    if failed == 0 {
        0
    } else {
        EXIT_FAILED
    }
}

fn executable_name(path: &std::path::Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}
