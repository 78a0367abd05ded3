//! The `[sweep]` table: the variants of an experiment, each a set of overrides of the
//! config, run by `orchestrator sweep`.
//!
//! ```toml
//! [sweep]                      # one key and its values …
//! key = "components.tracking.L_p"
//! values = [5, 10, 15, 30]
//!
//! [[sweep.variants]]           # … or named sets of overrides
//! name = "s2"
//! set = { "components.controller.surface" = "s2" }
//! ```
//!
//! A variant may also set one parameter to a multiple of what another scenario measures
//! (a verdict without bounds, such as the steering angle of FMVSS 126's slowly
//! increasing steer at 0.3 g), capped:
//!
//! ```toml
//! [sweep.scale]
//! key = "components.driver.amplitude"
//! of = { config = "../hw4_sis.toml", verdict = "angle_at_0_3g" }
//! max_deg = 270                # the cap, in the parameter's unit (optional)
//!
//! [[sweep.variants]]
//! name = "5.0A"
//! multiple = 5.0
//! set = { "verdicts.lateral_displacement.enabled" = true }
//! ```
//!
//! The sweep runs the measuring scenario first (once), then each variant with
//! `key = min(multiple · measured, cap)`.

use cosim::units::{self, KEY_SUFFIXES};
use cosim::{Causality, VariableType};

use crate::components::Resolved;
use crate::context::Context;
use crate::document::{Entry, Item, Node};
use crate::model::Signal;
pub use crate::model::{Measure, Metric, MetricExpr, Reduction, Scaled, Variant};
use crate::sampling::{self, Distribution, Method};

impl Variant {
    /// Every override of the variant, the scaled value (given its measurement) among them.
    pub fn overrides_with(&self, measured: Option<f64>) -> Vec<String> {
        let mut overrides = self.overrides.clone();
        if let (Some(s), Some(m)) = (&self.scaled, measured) {
            overrides.push(format!("{}={:?}", s.key, s.value(m)));
        }
        overrides
    }
}

pub fn read(cx: &mut Context, entry: Option<&Entry>, components: &[Resolved]) -> Vec<Variant> {
    let Some(entry) = entry else {
        return Vec::new();
    };
    let Some(table) = cx.table(entry, "sweep") else {
        return Vec::new();
    };
    cx.check_keys(
        table,
        "sweep",
        &[
            "key", "values", "variants", "scale", "grid", "sample", "metrics",
        ],
    );
    // One design per sweep: a mix would leave unclear which variants run.
    let designs: Vec<&Entry> = ["key", "variants", "grid", "sample"]
        .iter()
        .filter_map(|k| table.get(k))
        .collect();
    if let [_, second, ..] = designs.as_slice() {
        cx.error(
            second.key_origin,
            "sweep",
            format!(
                "'{}' and '{}' do not go together: a sweep has one of key/values, variants, grid or sample",
                designs[0].key, second.key
            ),
        );
        return Vec::new();
    }
    if let Some(grid) = table.get("grid") {
        return read_grid(cx, grid);
    }
    if let Some(sample) = table.get("sample") {
        return read_sample(cx, sample);
    }
    let scale = table
        .get("scale")
        .and_then(|e| read_scale(cx, e, components));
    let mut variants = Vec::new();
    match (table.get("key"), table.get("values")) {
        (Some(key), Some(values)) => {
            let Some(key_text) = cx.string(&key.item, "sweep.key") else {
                return variants;
            };
            let Node::Array(items) = &values.item.node else {
                cx.error(
                    values.item.origin,
                    "sweep.values",
                    "must be an array of values",
                );
                return variants;
            };
            let short = key_text.rsplit('.').next().unwrap_or(key_text);
            for item in items {
                let Some(value) = toml_text(item) else {
                    cx.error(
                        item.origin,
                        "sweep.values",
                        "a value must be a number, string, boolean or array",
                    );
                    continue;
                };
                variants.push(Variant {
                    name: file_safe(&format!("{short}={value}")),
                    overrides: vec![format!("{key_text}={value}")],
                    scaled: None,
                    parameters: vec![(key_text.to_string(), value)],
                    drawn: false,
                });
            }
        }
        (None, None) => {}
        (Some(e), None) | (None, Some(e)) => {
            cx.error(e.key_origin, "sweep", "'key' and 'values' go together");
        }
    }
    if let Some(list) = table.get("variants") {
        let Node::Array(items) = &list.item.node else {
            cx.error(
                list.item.origin,
                "sweep.variants",
                "must be an array of tables [[sweep.variants]]",
            );
            return variants;
        };
        for (i, item) in items.iter().enumerate() {
            let key = format!("sweep.variants[{i}]");
            let Node::Table(t) = &item.node else {
                cx.error(item.origin, &key, "must be a table with name and set");
                continue;
            };
            cx.check_keys(t, &key, &["name", "set", "multiple"]);
            let name = t.get("name").and_then(|e| {
                cx.string(&e.item, &format!("{key}.name"))
                    .map(str::to_string)
            });
            let multiple = t.get("multiple").and_then(|e| {
                let key = format!("{key}.multiple");
                let x = cx.number(&e.item, &key)?;
                if scale.is_none() {
                    cx.error(
                        e.item.origin,
                        &key,
                        "a multiple needs a [sweep.scale] saying of what",
                    );
                }
                Some(x).filter(|x| x.is_finite())
            });
            let empty = crate::document::Table::default();
            let set = match t.get("set") {
                Some(e) => cx.table(e, &format!("{key}.set")),
                None if multiple.is_some() => Some(&empty),
                None => None,
            };
            let (Some(name), Some(set)) = (name, set) else {
                cx.error(
                    item.origin,
                    &key,
                    "a variant needs a name and a set = { \"key\" = value } (or a multiple)",
                );
                continue;
            };
            let scaled = match (&scale, multiple) {
                (Some(s), Some(multiple)) => Some(Scaled {
                    multiple,
                    ..s.clone()
                }),
                _ => None,
            };
            let mut overrides = Vec::new();
            for e in &set.entries {
                match toml_text(&e.item) {
                    Some(value) => overrides.push(format!("{}={value}", e.key)),
                    None => cx.error(
                        e.item.origin,
                        &format!("{key}.set"),
                        "a value must be a number, string, boolean or array",
                    ),
                }
            }
            let parameters = overrides
                .iter()
                .filter_map(|o| o.split_once('='))
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect();
            variants.push(Variant {
                name: file_safe(&name),
                overrides,
                scaled,
                parameters,
                drawn: false,
            });
        }
    }
    let mut names: Vec<&str> = variants.iter().map(|v| v.name.as_str()).collect();
    names.sort_unstable();
    if names.windows(2).any(|w| w[0] == w[1]) {
        cx.error(entry.key_origin, "sweep", "two variants have the same name");
    }
    variants
}

/// What a variant's name calls each key: its last part (`K` of
/// `components.controller.K`), or the whole key where two keys end alike.
fn short_names(keys: &[&str]) -> Vec<String> {
    let last = |k: &str| k.rsplit('.').next().unwrap_or(k).to_string();
    keys.iter()
        .map(|k| {
            let unique = keys.iter().filter(|o| last(o) == last(k)).count() == 1;
            if unique {
                last(k)
            } else {
                k.to_string()
            }
        })
        .collect()
}

/// `[sweep.grid]`: every combination of the keys' values, the first key varying
/// slowest; a variant is named `K=2.0,mu=0.6`.
fn read_grid(cx: &mut Context, entry: &Entry) -> Vec<Variant> {
    const PATH: &str = "sweep.grid";
    let Some(table) = cx.table(entry, PATH) else {
        return Vec::new();
    };
    if table.entries.is_empty() {
        cx.error(
            entry.key_origin,
            PATH,
            "is empty: give each key its values, \"components.<name>.<parameter>\" = [1.0, 2.0]",
        );
        return Vec::new();
    }
    let mut axes: Vec<(&str, Vec<String>)> = Vec::new();
    for e in &table.entries {
        let key = format!("{PATH}.\"{}\"", e.key);
        let Node::Array(items) = &e.item.node else {
            cx.error(e.item.origin, &key, "must be an array of values");
            continue;
        };
        if items.is_empty() {
            cx.error(
                e.item.origin,
                &key,
                "has no values: an empty grid runs nothing",
            );
            continue;
        }
        let mut values = Vec::new();
        for item in items {
            match toml_text(item) {
                Some(v) => values.push(v),
                None => cx.error(
                    item.origin,
                    &key,
                    "a value must be a number, string, boolean or array",
                ),
            }
        }
        axes.push((&e.key, values));
    }
    if axes.len() != table.entries.len() {
        return Vec::new();
    }
    let keys: Vec<&str> = axes.iter().map(|(k, _)| *k).collect();
    let short = short_names(&keys);
    let total: usize = axes.iter().map(|(_, v)| v.len()).product();
    (0..total)
        .map(|n| {
            // The index in mixed radix, the last key fastest.
            let mut rest = n;
            let mut chosen = vec![0; axes.len()];
            for (k, (_, values)) in axes.iter().enumerate().rev() {
                chosen[k] = rest % values.len();
                rest /= values.len();
            }
            let parameters: Vec<(String, String)> = axes
                .iter()
                .zip(&chosen)
                .map(|((key, values), &i)| (key.to_string(), values[i].clone()))
                .collect();
            variant_of(&short, parameters)
        })
        .collect()
}

/// A grid's or a sample's variant: its parameters as overrides, its name from them
/// (unless given).
fn variant_of(short: &[String], parameters: Vec<(String, String)>) -> Variant {
    let name = short
        .iter()
        .zip(&parameters)
        .map(|(s, (_, v))| file_safe(&format!("{s}={v}")))
        .collect::<Vec<_>>()
        .join(",");
    Variant {
        name,
        overrides: parameters.iter().map(|(k, v)| format!("{k}={v}")).collect(),
        scaled: None,
        parameters,
        drawn: false,
    }
}

/// `[sweep.sample]`: `count` variants `sample-001` … drawn by a Latin hypercube or
/// Monte Carlo from the keys' distributions with the seed ([`sampling`]).
fn read_sample(cx: &mut Context, entry: &Entry) -> Vec<Variant> {
    const PATH: &str = "sweep.sample";
    let Some(table) = cx.table(entry, PATH) else {
        return Vec::new();
    };
    cx.check_keys(table, PATH, &["method", "count", "seed", "keys"]);
    let mut ok = true;
    let method = match table.get("method") {
        None => {
            cx.error(
                entry.key_origin,
                PATH,
                "'method' is missing: \"latin_hypercube\" or \"monte_carlo\"",
            );
            None
        }
        Some(e) => {
            let name = cx.string(&e.item, "sweep.sample.method");
            let method = name.and_then(Method::parse);
            if let (Some(name), None) = (name, method) {
                cx.error(
                    e.item.origin,
                    "sweep.sample.method",
                    format!(
                        "unknown method '{name}'; expected one of: {}{}",
                        Method::NAMES.join(", "),
                        crate::suggest::did_you_mean(name, Method::NAMES)
                    ),
                );
            }
            method
        }
    };
    let count = read_count(cx, table.get("count"), entry, "count", 1);
    let seed = read_count(cx, table.get("seed"), entry, "seed", 0);
    let mut keys: Vec<(&str, Distribution)> = Vec::new();
    match table.get("keys") {
        None => {
            cx.error(
                entry.key_origin,
                PATH,
                "'keys' is missing: [sweep.sample.keys] with \"components.<name>.<parameter>\" = { uniform = [low, high] }",
            );
            ok = false;
        }
        Some(e) => {
            if let Some(t) = cx.table(e, "sweep.sample.keys") {
                if t.entries.is_empty() {
                    cx.error(
                        e.key_origin,
                        "sweep.sample.keys",
                        "is empty: sample at least one key",
                    );
                    ok = false;
                }
                for k in &t.entries {
                    match read_distribution(cx, k) {
                        Some(d) => keys.push((&k.key, d)),
                        None => ok = false,
                    }
                }
            }
        }
    }
    let (Some(method), Some(count), Some(seed), true) = (method, count, seed, ok) else {
        return Vec::new();
    };
    let distributions: Vec<Distribution> = keys.iter().map(|(_, d)| d.clone()).collect();
    let names: Vec<&str> = keys.iter().map(|(k, _)| *k).collect();
    let width = count.to_string().len().max(3);
    sampling::draw(method, count as usize, seed, &distributions)
        .into_iter()
        .enumerate()
        .map(|(i, row)| {
            let parameters = names
                .iter()
                .zip(row)
                .map(|(k, d)| (k.to_string(), d.toml_text()))
                .collect();
            Variant {
                name: format!("sample-{:0width$}", i + 1),
                drawn: true,
                ..variant_of(&[], parameters)
            }
        })
        .collect()
}

/// A non-negative integer of `[sweep.sample]` (at least `min`).
fn read_count(
    cx: &mut Context,
    e: Option<&Entry>,
    table: &Entry,
    name: &str,
    min: i64,
) -> Option<u64> {
    let key = format!("sweep.sample.{name}");
    let Some(e) = e else {
        cx.error(
            table.key_origin,
            "sweep.sample",
            format!("'{name}' is missing"),
        );
        return None;
    };
    match e.item.node {
        Node::Int(i) if i >= min => Some(i as u64),
        Node::Int(i) => {
            cx.error(
                e.item.origin,
                &key,
                format!("must be at least {min}, got {i}"),
            );
            None
        }
        _ => {
            let what = e.item.node.kind();
            cx.error(
                e.item.origin,
                &key,
                format!("must be an integer, not {what}"),
            );
            None
        }
    }
}

/// One key's distribution: `{ uniform = [low, high] }`, `{ normal = { mean, sd, min?,
/// max? } }` or `{ list = [values] }`.
fn read_distribution(cx: &mut Context, e: &Entry) -> Option<Distribution> {
    const KINDS: [&str; 3] = ["uniform", "normal", "list"];
    let key = format!("sweep.sample.keys.\"{}\"", e.key);
    let t = cx.table(e, &key)?;
    let [d] = t.entries.as_slice() else {
        cx.error(
            e.item.origin,
            &key,
            "needs exactly one distribution: { uniform = [low, high] }, { normal = { mean = .., sd = .. } } or { list = [..] }",
        );
        return None;
    };
    let dkey = format!("{key}.{}", d.key);
    match d.key.as_str() {
        "uniform" => {
            let bounds = match &d.item.node {
                Node::Array(items) if items.len() == 2 => {
                    let a = cx.number(&items[0], &dkey)?;
                    let b = cx.number(&items[1], &dkey)?;
                    Some((a, b))
                }
                _ => None,
            };
            match bounds {
                Some((low, high)) if low.is_finite() && high.is_finite() && low <= high => {
                    Some(Distribution::Uniform { low, high })
                }
                _ => {
                    cx.error(
                        d.item.origin,
                        &dkey,
                        "must be [low, high], two finite numbers with low <= high",
                    );
                    None
                }
            }
        }
        "normal" => {
            let n = cx.table(d, &dkey)?;
            cx.check_keys(n, &dkey, &["mean", "sd", "min", "max"]);
            let get = |name: &str, cx: &mut Context| -> Option<Option<f64>> {
                match n.get(name) {
                    None => Some(None),
                    Some(x) => {
                        let v = cx.number(&x.item, &format!("{dkey}.{name}"))?;
                        if v.is_finite() {
                            Some(Some(v))
                        } else {
                            cx.error(x.item.origin, &format!("{dkey}.{name}"), "must be finite");
                            None
                        }
                    }
                }
            };
            let (mean, sd, min, max) = (
                get("mean", cx)?,
                get("sd", cx)?,
                get("min", cx)?,
                get("max", cx)?,
            );
            let (Some(mean), Some(sd)) = (mean, sd) else {
                cx.error(
                    d.item.origin,
                    &dkey,
                    "needs a mean and an sd: { mean = 0.8, sd = 0.1 }",
                );
                return None;
            };
            if sd < 0.0 {
                cx.error(d.item.origin, &dkey, format!("sd must be >= 0, got {sd}"));
                return None;
            }
            if let (Some(a), Some(b)) = (min, max) {
                if a >= b {
                    cx.error(
                        d.item.origin,
                        &dkey,
                        format!("min ({a}) must be below max ({b})"),
                    );
                    return None;
                }
            }
            Some(Distribution::Normal { mean, sd, min, max })
        }
        "list" => {
            let Node::Array(items) = &d.item.node else {
                cx.error(d.item.origin, &dkey, "must be an array of values");
                return None;
            };
            if items.is_empty() {
                cx.error(d.item.origin, &dkey, "is empty: list at least one value");
                return None;
            }
            let texts: Option<Vec<String>> = items.iter().map(toml_text).collect();
            let Some(texts) = texts else {
                cx.error(
                    d.item.origin,
                    &dkey,
                    "a value must be a number, string, boolean or array",
                );
                return None;
            };
            Some(Distribution::List(texts))
        }
        other => {
            cx.error(
                d.key_origin,
                &dkey,
                format!(
                    "unknown distribution '{other}'; expected one of: {}{}",
                    KINDS.join(", "),
                    crate::suggest::did_you_mean(other, KINDS)
                ),
            );
            None
        }
    }
}

/// `[sweep.metrics]`: `name = "expression"`, each checked against what the scenario
/// logs and its verdicts.
pub fn read_metrics(
    cx: &mut Context,
    entry: Option<&Entry>,
    logged: &[Signal],
    verdicts: &[crate::verdict::VerdictSpec],
) -> Vec<Metric> {
    let Some(Node::Table(table)) = entry.map(|e| &e.item.node) else {
        return Vec::new();
    };
    let Some(metrics) = table.get("metrics") else {
        return Vec::new();
    };
    let Some(t) = cx.table(metrics, "sweep.metrics") else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for e in &t.entries {
        let key = format!("sweep.metrics.{}", e.key);
        let Some(text) = cx.string(&e.item, &key) else {
            continue;
        };
        let expr = match MetricExpr::parse(text) {
            Ok(x) => x,
            Err(why) => {
                cx.error(e.item.origin, &key, why.to_string());
                continue;
            }
        };
        match &expr {
            MetricExpr::Signal { signal, .. } => {
                if !logged.iter().any(|s| &s.name == signal) {
                    let names = logged.iter().map(|s| s.name.as_str());
                    cx.error(
                        e.item.origin,
                        &key,
                        format!(
                            "'{signal}' is not a logged signal{}",
                            crate::suggest::did_you_mean(signal, names)
                        ),
                    );
                    continue;
                }
            }
            MetricExpr::Verdict(name) => {
                if !verdicts.iter().any(|v| &v.name == name) {
                    let names: Vec<&str> = verdicts.iter().map(|v| v.name.as_str()).collect();
                    cx.error(
                        e.item.origin,
                        &key,
                        format!(
                            "no enabled verdict '{name}' (the config has: {}){}",
                            names.join(", "),
                            crate::suggest::did_you_mean(name, names.iter().copied())
                        ),
                    );
                    continue;
                }
            }
        }
        out.push(Metric {
            name: e.key.clone(),
            expr,
        });
    }
    out
}

impl Reduction {
    pub const NAMES: [&'static str; 5] = ["max", "min", "mean", "rms", "final"];

    fn parse(name: &str) -> Option<Reduction> {
        Some(match name {
            "max" => Reduction::Max,
            "min" => Reduction::Min,
            "mean" => Reduction::Mean,
            "rms" => Reduction::Rms,
            "final" => Reduction::Final,
            _ => return None,
        })
    }

    pub fn name(self) -> &'static str {
        Reduction::NAMES[self as usize]
    }

    /// The reduction of `samples` (None for none, or a NaN among them).
    pub fn of(self, samples: &[f64]) -> Option<f64> {
        if samples.is_empty() || samples.iter().any(|x| x.is_nan()) {
            return None;
        }
        let n = samples.len() as f64;
        Some(match self {
            Reduction::Max => samples.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            Reduction::Min => samples.iter().copied().fold(f64::INFINITY, f64::min),
            Reduction::Mean => samples.iter().sum::<f64>() / n,
            Reduction::Rms => (samples.iter().map(|x| x * x).sum::<f64>() / n).sqrt(),
            Reduction::Final => samples[samples.len() - 1],
        })
    }
}

/// Why a text is not a metric.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MetricError {
    #[error("'verdict.' names no verdict")]
    NoVerdict,
    #[error("'{text}' is not a metric: write verdict.<name>, or one of {} followed by a signal, its magnitude in bars: max|plant.beta|, mean plant.gamma", Reduction::NAMES.join(", "))]
    NotAMetric { text: String },
    #[error("unknown reduction '{op}'; expected one of: {}{}", Reduction::NAMES.join(", "), crate::suggest::did_you_mean(op, Reduction::NAMES))]
    UnknownReduction { op: String },
}

impl MetricExpr {
    /// `verdict.<name>`, or `<reduction> <signal>` / `<reduction>|<signal>|` with a
    /// reduction of max, min, mean, rms, final.
    pub fn parse(text: &str) -> Result<MetricExpr, MetricError> {
        let text = text.trim();
        if let Some(name) = text.strip_prefix("verdict.") {
            if name.is_empty() {
                return Err(MetricError::NoVerdict);
            }
            return Ok(MetricExpr::Verdict(name.to_string()));
        }
        let wrong = || MetricError::NotAMetric {
            text: text.to_string(),
        };
        let split = text
            .find(|c: char| c == '|' || c.is_whitespace())
            .ok_or_else(wrong)?;
        let (op, rest) = text.split_at(split);
        let reduction = Reduction::parse(op)
            .ok_or_else(|| MetricError::UnknownReduction { op: op.to_string() })?;
        let rest = rest.trim();
        let (magnitude, signal) = match rest.strip_prefix('|') {
            Some(inner) => (true, inner.strip_suffix('|').ok_or_else(wrong)?.trim()),
            None => (false, rest),
        };
        if signal.is_empty() || signal.contains(|c: char| c == '|' || c.is_whitespace()) {
            return Err(wrong());
        }
        Ok(MetricExpr::Signal {
            reduction,
            magnitude,
            signal: signal.to_string(),
        })
    }
}

impl std::fmt::Display for MetricExpr {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MetricExpr::Verdict(name) => write!(f, "verdict.{name}"),
            MetricExpr::Signal {
                reduction,
                magnitude: true,
                signal,
            } => write!(f, "{}|{signal}|", reduction.name()),
            MetricExpr::Signal {
                reduction, signal, ..
            } => write!(f, "{} {signal}", reduction.name()),
        }
    }
}

/// `[sweep.scale]`: the key, the measurement, the cap.
fn read_scale(cx: &mut Context, entry: &Entry, components: &[Resolved]) -> Option<Scaled> {
    const PATH: &str = "sweep.scale";
    let table = cx.table(entry, PATH)?;
    let allowed: Vec<String> = ["key", "of", "max"]
        .iter()
        .map(|k| k.to_string())
        .chain(KEY_SUFFIXES.iter().map(|(s, _)| format!("max{s}")))
        .collect();
    let allowed: Vec<&str> = allowed.iter().map(String::as_str).collect();
    cx.check_keys(table, PATH, &allowed);
    let Some(key_entry) = table.get("key") else {
        cx.error(
            entry.key_origin,
            PATH,
            "'key' is missing: the parameter the multiples set",
        );
        return None;
    };
    let key = cx.string(&key_entry.item, "sweep.scale.key")?;
    // The parameter: components.<name>.<real parameter>, in its SI unit.
    let variable = key
        .strip_prefix("components.")
        .and_then(|rest| rest.split_once('.'))
        .and_then(|(component, variable)| {
            let c = components.iter().find(|c| c.spec.name == component)?;
            c.spec.description.variable(variable).cloned()
        })
        .filter(|v| v.causality == Causality::Parameter && v.ty == VariableType::Real);
    let Some(variable) = variable else {
        cx.error(
            key_entry.item.origin,
            "sweep.scale.key",
            format!("'{key}' is not a real parameter as components.<name>.<parameter> (its SI name, without a unit suffix)"),
        );
        return None;
    };
    let Some(of) = table.get("of") else {
        cx.error(
            entry.key_origin,
            PATH,
            "'of' is missing: of = { config = \"other.toml\", verdict = \"name\" }",
        );
        return None;
    };
    let of_table = cx.table(of, "sweep.scale.of")?;
    cx.check_keys(of_table, "sweep.scale.of", &["config", "verdict"]);
    let config = of_table
        .get("config")
        .and_then(|e| Some((cx.string(&e.item, "sweep.scale.of.config")?, e.item.origin)));
    let verdict = of_table
        .get("verdict")
        .and_then(|e| cx.string(&e.item, "sweep.scale.of.verdict"));
    let (Some((config, origin)), Some(verdict)) = (config, verdict) else {
        cx.error(
            of.item.origin,
            "sweep.scale.of",
            "names a config and one of its verdicts: of = { config = \"other.toml\", verdict = \"name\" }",
        );
        return None;
    };
    let dir = cx
        .sources
        .path(origin)
        .and_then(|p| p.parent())
        .unwrap_or(std::path::Path::new("."));
    let path = dir.join(config);
    if let Err(e) = cosim::data_file::check(&path) {
        cx.error(
            origin,
            "sweep.scale.of.config",
            format!("config '{}' {}", path.display(), e.reason()),
        );
        return None;
    }
    let mut cap = None;
    for e in &table.entries {
        let unit = if e.key == "max" {
            None
        } else if let Some(suffix) = e.key.strip_prefix("max") {
            KEY_SUFFIXES
                .iter()
                .find(|(s, _)| *s == suffix)
                .map(|(_, u)| *u)
        } else {
            continue;
        };
        let key = format!("{PATH}.{}", e.key);
        let x = cx.number(&e.item, &key)?;
        let factor = match unit {
            None => 1.0,
            Some(u) => match units::factor_to_si(u, &variable.unit) {
                Ok(f) => f,
                Err(err) => {
                    cx.error(
                        e.item.origin,
                        &key,
                        format!("{err} (the unit of {key_text})", key_text = variable.name),
                    );
                    return None;
                }
            },
        };
        if x.is_nan() || x <= 0.0 {
            cx.error(e.item.origin, &key, format!("the cap must be > 0, got {x}"));
            return None;
        }
        cap = Some(x * factor);
    }
    Some(Scaled {
        key: key.to_string(),
        unit: variable.unit.clone(),
        multiple: 1.0,
        measure: Measure {
            config: path.canonicalize().unwrap_or(path),
            verdict: verdict.to_string(),
        },
        cap,
    })
}

/// A value written back as TOML (what `--set` parses).
fn toml_text(item: &Item) -> Option<String> {
    Some(match &item.node {
        Node::Str(s) => toml::Value::String(s.clone()).to_string(),
        Node::Int(i) => i.to_string(),
        Node::Float(x) if x.is_finite() => format!("{x:?}"),
        Node::Float(x) => {
            if x.is_nan() {
                "nan".into()
            } else if *x > 0.0 {
                "inf".into()
            } else {
                "-inf".into()
            }
        }
        Node::Bool(b) => b.to_string(),
        Node::Array(items) => {
            let parts: Option<Vec<String>> = items.iter().map(toml_text).collect();
            format!("[{}]", parts?.join(", "))
        }
        Node::Table(_) => return None,
    })
}

fn file_safe(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "_.=-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}
