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
pub use crate::model::{Measure, Scaled, Variant};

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
    cx.check_keys(table, "sweep", &["key", "values", "variants", "scale"]);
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
            variants.push(Variant {
                name: file_safe(&name),
                overrides,
                scaled,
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
