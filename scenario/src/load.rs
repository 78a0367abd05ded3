//! Loading a scenario: the config file and its bases into one document, the command
//! line laid over it, and every table read and validated into a [`Scenario`].

use std::path::Path;

use sha2::{Digest, Sha256};

use crate::context::Context;
use crate::document::{Document, Sources};
use crate::error::{ConfigError, ConfigErrors};
use crate::model::{ComponentSpec, Scenario};
use crate::{components, phase_plane, sweep, verdicts, wiring};

/// The run settings a command line may give (`--wait`, `--cpus`, `--realtime`,
/// `--overrun`, `--realtime-priority`, `--in-process`): laid over the config's `[run]` table as if it said
/// them, so that they are validated once, by the same code, with the same errors.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunFlags {
    pub wait: Option<String>,
    /// `0,1`, `auto` or `any`.
    pub cpus: Option<String>,
    pub realtime_factor: Option<f64>,
    pub overrun: Option<String>,
    /// `auto`, `off` or a priority.
    pub realtime_priority: Option<String>,
    pub in_process: bool,
    /// `--log-format csv,mf4`: the log's formats, as `[log] format`.
    pub log_format: Option<Vec<String>>,
}

impl RunFlags {
    fn apply(&self, document: &mut Document) -> Result<(), ConfigError> {
        let text = |s: &str| toml::Value::String(s.to_string()).to_string();
        if let Some(wait) = &self.wait {
            document.apply_setting("--wait", "run.wait", &text(wait))?;
        }
        if let Some(cpus) = &self.cpus {
            let numbers: Option<Vec<u64>> =
                cpus.split(',').map(|c| c.trim().parse().ok()).collect();
            let value = match numbers {
                Some(list) => toml::Value::Array(
                    list.into_iter()
                        .map(|c| toml::Value::Integer(c.min(i64::MAX as u64) as i64))
                        .collect(),
                )
                .to_string(),
                None => text(cpus),
            };
            document.apply_setting("--cpus", "run.cpus", &value)?;
        }
        if let Some(factor) = self.realtime_factor {
            let value = toml::Value::Float(factor).to_string();
            document.apply_setting("--realtime", "run.realtime_factor", &value)?;
        }
        if let Some(overrun) = &self.overrun {
            document.apply_setting("--overrun", "run.overrun", &text(overrun))?;
        }
        if let Some(priority) = &self.realtime_priority {
            let value = match priority.trim().parse::<i64>() {
                Ok(n) => toml::Value::Integer(n).to_string(),
                Err(_) => text(priority),
            };
            document.apply_setting("--realtime-priority", "run.realtime_priority", &value)?;
        }
        if self.in_process {
            // Every component, those with a hosting of their own too.
            document.apply_setting("--in-process", "run.hosting", &text("in-process"))?;
            for name in document.components_with("hosting") {
                let key = format!("components.{}.hosting", toml_key(&name));
                document.apply_setting("--in-process", &key, &text("in-process"))?;
            }
        }
        if let Some(formats) = &self.log_format {
            let value = toml::Value::Array(
                formats
                    .iter()
                    .map(|f| toml::Value::String(f.trim().to_string()))
                    .collect(),
            )
            .to_string();
            document.apply_setting("--log-format", "log.format", &value)?;
        }
        Ok(())
    }
}

/// `name` as a TOML key: bare when it can be (component names are checked to be bare
/// keys, but a wrong one must still reach the check).
fn toml_key(name: &str) -> String {
    if !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        name.to_string()
    } else {
        toml::Value::String(name.to_string()).to_string()
    }
}

impl Scenario {
    pub fn load(path: &Path) -> Result<Scenario, ConfigErrors> {
        Scenario::load_with(path, &[])
    }

    /// Loads with command-line overrides (`--set key=value`) laid over the config.
    pub fn load_with(path: &Path, overrides: &[String]) -> Result<Scenario, ConfigErrors> {
        Scenario::load_with_flags(path, overrides, &RunFlags::default())
    }

    /// Loads with `--set` overrides and the run flags of a command line laid over the
    /// config, in that order.
    pub fn load_with_flags(
        path: &Path,
        overrides: &[String],
        flags: &RunFlags,
    ) -> Result<Scenario, ConfigErrors> {
        let started = std::time::Instant::now();
        let mut document = Document::load(path)?;
        document.apply_overrides(overrides)?;
        flags.apply(&mut document)?;
        let scenario = Scenario::from_document(&document)?;
        Ok(Scenario {
            load_time: started.elapsed(),
            ..scenario
        })
    }

    pub fn from_document(document: &Document) -> Result<Scenario, ConfigErrors> {
        let mut cx = Context::new(&document.sources);
        let top_keys = [
            "run",
            "components",
            "connections",
            "hosts",
            "log",
            "phase_plane",
            "sweep",
            "verdicts",
            "overrides",
        ];
        cx.check_keys(&document.root, "", &top_keys);
        let run = cx.run_settings(document.root.get("run"));
        cx.check_replaced(&document.replaced);
        let hosts = crate::hosts::read(&mut cx, document.root.get("hosts"));
        cx.hosts = hosts.iter().map(|(h, _)| h.clone()).collect();
        let mut components = components::read(&mut cx, document.root.get("components"));
        check_hosts(&mut cx, &hosts, &components);
        wiring::connect(&mut cx, document.root.get("connections"), &mut components);
        let logged = wiring::logged_signals(&mut cx, document.root.get("log"), &components);
        let log_mf4 = wiring::log_formats(&mut cx, document.root.get("log"));
        let step_size = run.as_ref().map(|r| r.step_size);
        let log_every = wiring::main_log_every(&mut cx, document.root.get("log"), step_size);
        let log_groups =
            wiring::log_groups(&mut cx, document.root.get("log"), &components, step_size);
        let plan = cx.finish_plan(&components);
        let phase_plane = phase_plane::read(
            &mut cx,
            document.root.get("phase_plane"),
            &components,
            step_size,
        );
        let sweep = sweep::read(&mut cx, document.root.get("sweep"), &components);
        let verdicts = verdicts::read(
            &mut cx,
            document.root.get("verdicts"),
            &components,
            run.as_ref(),
        );
        let sweep_metrics =
            sweep::read_metrics(&mut cx, document.root.get("sweep"), &logged, &verdicts);
        let declared =
            crate::overrides::read(&mut cx, document.root.get("overrides"), run.as_ref());
        let table = crate::overrides::OverrideTable::of(
            components.iter().map(|c| &c.spec),
            run.as_ref()
                .map_or(crate::model::Hosting::Processes, |r| r.hosting),
        );
        let overrides = crate::overrides::check_declared(&mut cx, declared, &table, run.as_ref());
        if !cx.errors.is_empty() {
            return Err(ConfigErrors(cx.errors));
        }
        let (Some(run), Some(plan)) = (run, plan) else {
            return Err(ConfigErrors(cx.errors));
        };
        let components = components.into_iter().map(|c| c.spec).collect();
        Ok(Scenario {
            name: document
                .path
                .file_stem()
                .map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned()),
            path: document.path.clone(),
            config_hash: config_hash(&document.sources),
            run,
            components,
            plan,
            logged,
            phase_plane,
            sweep,
            sweep_metrics,
            verdicts,
            log_mf4,
            log_every,
            log_groups,
            hosts: hosts.into_iter().map(|(h, _)| h).collect(),
            load_time: std::time::Duration::ZERO,
            notes: document
                .sources
                .notes()
                .iter()
                .map(ToString::to_string)
                .collect(),
            overrides,
        })
    }
}

/// Every component's `host` names a `[hosts.NAME]`; `local` is this machine's name and no
/// table's.
fn check_hosts(
    cx: &mut Context,
    hosts: &[(crate::model::HostSpec, crate::document::Origin)],
    components: &[components::Resolved],
) {
    for (h, origin) in hosts {
        if h.name == components::LOCAL_HOST {
            let message = format!(
                "'{}' is this machine's name (host = \"{}\" runs a component here): name the host otherwise",
                h.name, h.name
            );
            cx.error(*origin, &format!("hosts.{}", h.name), message);
        }
    }
    for c in components {
        let (Some(host), Some(origin)) = (&c.spec.host, c.host_origin) else {
            continue;
        };
        if hosts.iter().any(|(h, _)| &h.name == host) {
            continue;
        }
        let names: Vec<&str> = hosts.iter().map(|(h, _)| h.name.as_str()).collect();
        let known = if names.is_empty() {
            "the scenario has no [hosts.NAME] table".to_string()
        } else {
            format!("known hosts: {}", names.join(", "))
        };
        let message = format!(
            "unknown host '{host}'; {known}{}",
            crate::suggest::did_you_mean(host, names.iter().copied())
        );
        cx.error(origin, &format!("components.{}.host", c.spec.name), message);
    }
}

/// One component kind configured from `name=value` settings, as a
/// `[components.<name>]` table would configure it: each setting is a key of that table
/// in TOML syntax (`v_x_kph=50`, `'form="ramp"'`, `start.beta=0.1` for a start value),
/// converted to SI by the config's own rules and checked the same way, the component's
/// dry set-up included. `orchestrator export-fmu` fixes an FMU's settings with it.
///
/// Errors are one per mistake, each naming the setting it is about.
pub fn component_settings(
    kind: &str,
    settings: &[String],
) -> Result<ComponentSpec, Vec<SettingError>> {
    if crate::kinds::find(kind).is_none() {
        return Err(vec![SettingError::UnknownKind {
            kind: kind.to_string(),
            known: crate::kinds::names(),
        }]);
    }
    const NAME: &str = "component";
    let prefix = format!("components.{NAME}.");
    let malformed: Vec<SettingError> = settings
        .iter()
        .filter(|s| !s.contains('='))
        .map(|s| SettingError::Malformed { setting: s.clone() })
        .collect();
    if !malformed.is_empty() {
        return Err(malformed);
    }
    let shown = |e: &ConfigError| -> SettingError {
        // The table's stand-in name is no name the user gave: the kind is.
        let message = e
            .message
            .replace(&prefix, "")
            .replace(&format!("'{NAME}' has"), &format!("'{kind}' has"));
        let index = e.location.as_ref().and_then(|at| {
            let file = at.file.to_string_lossy();
            file.strip_prefix("--set #")?.parse::<usize>().ok()
        });
        match index.and_then(|i| settings.get(i.wrapping_sub(1))) {
            Some(text) => SettingError::Setting {
                setting: text.clone(),
                message,
            },
            None => SettingError::Config { message },
        }
    };
    let prepare = || -> Result<Document, ConfigError> {
        let mut document = Document::parse(Path::new("export"), "")?;
        let kind_text = toml::Value::String(kind.to_string()).to_string();
        document.apply_setting("kind", &format!("{prefix}kind"), &kind_text)?;
        let prefixed: Vec<String> = settings
            .iter()
            .map(|s| format!("{prefix}{}", s.trim_start()))
            .collect();
        document.apply_overrides(&prefixed)?;
        Ok(document)
    };
    let document = prepare().map_err(|e| vec![shown(&e)])?;
    let mut cx = Context::new(&document.sources);
    let mut components = components::read(&mut cx, document.root.get("components"));
    if !cx.errors.is_empty() {
        return Err(cx.errors.iter().map(shown).collect());
    }
    match components.pop() {
        Some(resolved) if components.is_empty() => Ok(resolved.spec),
        _ => Err(vec![SettingError::NotOneComponent {
            kind: kind.to_string(),
        }]),
    }
}

/// One mistake in the settings given to [`component_settings`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SettingError {
    #[error(
        "unknown component kind '{kind}'; known kinds: {}{}",
        known.join(", "),
        crate::suggest::did_you_mean(kind, known.iter().map(String::as_str))
    )]
    UnknownKind { kind: String, known: Vec<String> },
    #[error("--set '{setting}' is not of the form name=value")]
    Malformed { setting: String },
    /// The config's own error about one setting (its component's prefix left out).
    #[error("--set {setting}: {message}")]
    Setting { setting: String, message: String },
    /// The config's own error, about no one setting.
    #[error("{message}")]
    Config { message: String },
    #[error("settings of '{kind}' do not make one component")]
    NotOneComponent { kind: String },
}

fn config_hash(sources: &Sources) -> String {
    let mut hasher = Sha256::new();
    for (path, text) in sources.files() {
        hasher.update(path.file_name().map_or(&[][..], |n| n.as_encoded_bytes()));
        hasher.update([0]);
        hasher.update(text.as_bytes());
        hasher.update([0]);
    }
    hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}
