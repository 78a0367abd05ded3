//! The `[verdicts.<name>]` tables: criteria on a scenario's signals, evaluated after the
//! run (the `observers` crate).
//!
//! ```toml
//! [verdicts.no_spin]
//! signal = "plant.beta"
//! check = "abs_max"
//! from = 5          # s; also until
//! max_deg = 10      # the statistic's bounds: min, max, with a unit suffix or { value, unit }
//! ```
//!
//! Every signal, unit and time is resolved here, against the components and the run, so
//! that a mistake is a config error with its file and line before anything runs.

use cosim::units::{self, KEY_SUFFIXES};
use cosim::{Causality, Value, VariableType};

use crate::components::Resolved;
use crate::context::{join, Context};
use crate::document::{Entry, Item, Node, Origin, Table};
use crate::model::RunSettings;
use crate::plan::InputSource;
use crate::verdict::checks::{self, CheckTable, KINDS};
use crate::verdict::spec::{
    Condition, DisplayUnit, Event, Quantity, Source, Tolerance, MAX_BUFFERED_SAMPLES,
};
use crate::verdict::VerdictSpec;

const ROOT: &str = "verdicts";

/// Keys every verdict takes besides its check's ([`checks::CheckKind::keys`]). Keys that
/// are numbers with a unit may carry a unit suffix (`max_deg`, `from_s`): see
/// [`is_quantity`].
const COMMON: &[&str] = &[
    "check",
    "description",
    "enabled",
    "expect",
    "reason",
    "unit",
];

/// The keys whose value is a number with a unit (and so may have a unit suffix) that
/// this reader reads itself: the bounds, the window, an event's level, a time's offset.
/// A check names its own ([`checks::CheckKind::quantities`]).
const QUANTITIES: &[&str] = &["min", "max", "level", "from", "until", "by"];

/// Whether key `name` is a number with a unit, for any table.
fn is_quantity(name: &str) -> bool {
    QUANTITIES.contains(&name) || KINDS.iter().any(|k| k.quantities().contains(&name))
}

/// A key as written, split into its name and the unit its suffix gives.
struct Key<'t> {
    entry: &'t Entry,
    suffix: Option<&'static str>,
}

/// The keys of one table, by name (`max_deg` is `max` in degrees).
struct Keys<'t> {
    path: String,
    found: Vec<(&'static str, Key<'t>)>,
    table_origin: Origin,
    /// For numbers given as a constant of the run (`max = "controller.Phi"`).
    components: &'t [Resolved],
}

impl<'t> Keys<'t> {
    /// Sorts `table`'s keys into the names `allowed`; reports the others, and names given
    /// twice (`max` and `max_deg`).
    fn read(
        cx: &mut Context,
        table: &'t Table,
        origin: Origin,
        path: &str,
        allowed: &[&'static str],
        components: &'t [Resolved],
    ) -> Keys<'t> {
        let mut found: Vec<(&'static str, Key<'t>)> = Vec::new();
        for entry in &table.entries {
            let key = join(path, &entry.key);
            let name = allowed
                .iter()
                .find(|a| **a == entry.key)
                .map(|a| (*a, None))
                .or_else(|| {
                    KEY_SUFFIXES.iter().find_map(|(suffix, unit)| {
                        let base = entry.key.strip_suffix(suffix)?;
                        allowed
                            .iter()
                            .find(|a| **a == base && is_quantity(a))
                            .map(|a| (*a, Some(*unit)))
                    })
                });
            let Some((name, suffix)) = name else {
                let suffixed: Vec<String> = allowed
                    .iter()
                    .filter(|a| is_quantity(a))
                    .flat_map(|a| KEY_SUFFIXES.iter().map(move |(s, _)| format!("{a}{s}")))
                    .collect();
                let candidates = allowed
                    .iter()
                    .copied()
                    .chain(suffixed.iter().map(String::as_str));
                let message = format!(
                    "unknown key; expected one of: {} (a number may carry a unit suffix: {}){}",
                    allowed.join(", "),
                    KEY_SUFFIXES
                        .iter()
                        .map(|(s, _)| *s)
                        .collect::<Vec<_>>()
                        .join(", "),
                    crate::suggest::did_you_mean(&entry.key, candidates)
                );
                cx.error(entry.key_origin, &key, message);
                continue;
            };
            if found.iter().any(|(n, _)| *n == name) {
                cx.error(
                    entry.key_origin,
                    &key,
                    format!("'{name}' is given twice (with and without a unit suffix)"),
                );
                continue;
            }
            found.push((name, Key { entry, suffix }));
        }
        Keys {
            path: path.to_string(),
            found,
            table_origin: origin,
            components,
        }
    }

    fn get(&self, name: &str) -> Option<&Key<'t>> {
        self.found.iter().find(|(n, _)| *n == name).map(|(_, k)| k)
    }

    fn has(&self, name: &str) -> bool {
        self.get(name).is_some()
    }

    /// The dotted key as written, for messages.
    fn key(&self, name: &str) -> String {
        match self.get(name) {
            Some(k) => join(&self.path, &k.entry.key),
            None => join(&self.path, name),
        }
    }

    fn string(&self, cx: &mut Context, name: &str) -> Option<&'t str> {
        let k = self.get(name)?;
        cx.string(&k.entry.item, &self.key(name))
    }

    /// A number in `si` (from a plain SI number, a suffix, `{ value, unit }`, or a constant
    /// of the run such as `"controller.Phi"`), and the unit it was written in. `None` when
    /// absent or wrong (then reported).
    fn quantity(
        &self,
        cx: &mut Context,
        name: &str,
        si: &str,
        what: &str,
    ) -> Option<(f64, Option<&'static str>)> {
        let k = self.get(name)?;
        let key = self.key(name);
        let item = &k.entry.item;
        let (number, unit) = match &item.node {
            Node::Float(x) => (*x, k.suffix),
            Node::Int(i) => (*i as f64, k.suffix),
            Node::Table(t) if k.suffix.is_none() => {
                cx.check_keys(t, &key, &["value", "unit"]);
                let value = t
                    .get("value")
                    .and_then(|e| cx.number(&e.item, &join(&key, "value")));
                let unit = t
                    .get("unit")
                    .and_then(|e| cx.string(&e.item, &join(&key, "unit")));
                match (value, unit) {
                    (Some(v), Some(u)) => match units::find(u) {
                        Some(found) => (v, Some(found.symbol)),
                        None => {
                            cx.error(item.origin, &key, format!("unknown unit '{u}'"));
                            return None;
                        }
                    },
                    _ => {
                        cx.error(
                            item.origin,
                            &key,
                            "a value with a unit is written { value = <number>, unit = \"<unit>\" }",
                        );
                        return None;
                    }
                }
            }
            Node::Table(_) | Node::Str(_) if k.suffix.is_some() => {
                cx.error(
                    item.origin,
                    &key,
                    "a key with a unit suffix takes a plain number",
                );
                return None;
            }
            Node::Str(text) => {
                let (found, unit) = source(cx, self.components, text, item.origin, &key)?;
                return match found {
                    Source::Constant(x) if unit == si => Some((x, None)),
                    Source::Constant(_) => {
                        cx.error(
                            item.origin,
                            &key,
                            format!("{text} is in {unit}, not in {si} (the unit of {what})"),
                        );
                        None
                    }
                    Source::Output { .. } | Source::Transformed { .. } => {
                        cx.error(
                            item.origin,
                            &key,
                            format!("{text} is a signal; a bound is a number or a constant of the run (a parameter or a calculated parameter)"),
                        );
                        None
                    }
                };
            }
            other => {
                let message = format!("must be a number in {si}, not {}", other.kind());
                cx.error(item.origin, &key, message);
                return None;
            }
        };
        if !number.is_finite() {
            cx.error(item.origin, &key, format!("must be finite, got {number}"));
            return None;
        }
        let factor = match unit {
            None => 1.0,
            Some(u) => match units::factor_to_si(u, si) {
                Ok(f) => f,
                Err(e) => {
                    cx.error(item.origin, &key, format!("{e} (the unit of {what})"));
                    return None;
                }
            },
        };
        Some((number * factor, unit))
    }

    fn origin(&self, name: &str) -> Origin {
        self.get(name)
            .map_or(self.table_origin, |k| k.entry.item.origin)
    }
}

/// A signal name resolved: where its value comes from, and its SI unit.
fn source(
    cx: &mut Context,
    components: &[Resolved],
    text: &str,
    origin: Origin,
    key: &str,
) -> Option<(Source, String)> {
    let Some((component, variable)) = cx.split_signal(text) else {
        cx.error(
            origin,
            key,
            format!("'{text}' is not of the form \"component.variable\""),
        );
        return None;
    };
    let Some(c) = cx.component(component) else {
        let names = crate::context::listed(components.iter().map(|c| c.spec.name.as_str()));
        let nearest = crate::suggest::did_you_mean(
            component,
            components.iter().map(|c| c.spec.name.as_str()),
        );
        cx.error(
            origin,
            key,
            format!("no component '{component}' (the scenario has: {names}){nearest}"),
        );
        return None;
    };
    let spec = &components[c].spec;
    let Some(var) = spec.description.variable(variable) else {
        let outputs: Vec<&str> = spec
            .description
            .outputs()
            .map(|v| v.name.as_str())
            .collect();
        cx.error(
            origin,
            key,
            format!(
                "'{component}' has no variable '{variable}' (its outputs: {}){}",
                outputs.join(", "),
                crate::suggest::did_you_mean(
                    variable,
                    spec.description.variables.iter().map(|v| v.name.as_str())
                )
            ),
        );
        return None;
    };
    if var.ty != VariableType::Real {
        cx.error(
            origin,
            key,
            format!(
                "{component}.{variable} is {} {}, not a number",
                var.causality.with_article(),
                var.ty.name()
            ),
        );
        return None;
    }
    let unit = var.unit.clone();
    let found = match var.causality {
        Causality::Output => spec
            .description
            .output_index(variable)
            .map(|output| Source::Output {
                component: c,
                output,
            }),
        Causality::Input => {
            let i = spec.description.input_index(variable);
            match i.and_then(|i| spec.inputs.get(i)) {
                Some(InputSource::Connected {
                    component,
                    output,
                    transform,
                }) if transform.is_identity() => Some(Source::Output {
                    component: *component,
                    output: *output,
                }),
                Some(InputSource::Connected {
                    component,
                    output,
                    transform,
                }) => Some(Source::Transformed {
                    component: *component,
                    output: *output,
                    transform: transform.clone(),
                }),
                Some(InputSource::Fixed(x)) => Some(Source::Constant(*x)),
                None => None,
            }
        }
        Causality::CalculatedParameter => {
            let value = spec
                .calculated
                .iter()
                .find(|(n, _)| n == variable)
                .map(|(_, v)| *v);
            if value.is_none() {
                // A built-in's set-up fails only with errors of its own, already reported.
                if !spec.kind.checked_in_orchestrator() || cx.errors.is_empty() {
                    cx.error(
                        origin,
                        key,
                        format!(
                            "{component}.{variable} has no value before the run (a calculated parameter is known from the component's set-up in the orchestrator, which an FMU's is not)"
                        ),
                    );
                }
                return None;
            }
            value.map(Source::Constant)
        }
        Causality::Parameter | Causality::Local => match spec.parameters.get(variable) {
            Some(Value::Real(x)) => Some(Source::Constant(*x)),
            _ => {
                cx.error(
                    origin,
                    key,
                    format!("{component}.{variable} has no value (an optional parameter left unset, or a local without a start value)"),
                );
                return None;
            }
        },
    };
    found.map(|s| (s, unit))
}

/// `signal` (and `reference`, subtracted) of a table.
fn quantity(
    cx: &mut Context,
    components: &[Resolved],
    keys: &Keys,
    signal_key: &str,
    with_reference: bool,
) -> Option<Quantity> {
    let (text, s, unit) = named_signal(
        cx,
        components,
        keys,
        signal_key,
        "name a signal as \"component.variable\"",
    )?;
    let mut q = Quantity {
        name: text.to_string(),
        source: s,
        reference: None,
        unit,
    };
    if with_reference && keys.has("reference") {
        let text = keys.string(cx, "reference")?;
        let (r, unit) = source(
            cx,
            components,
            text,
            keys.origin("reference"),
            &keys.key("reference"),
        )?;
        if unit != q.unit {
            cx.error(
                keys.origin("reference"),
                &keys.key("reference"),
                format!(
                    "{text} is in {unit}, {} in {}: a reference must have the signal's unit",
                    q.name, q.unit
                ),
            );
            return None;
        }
        q.name = format!("{} - {text}", q.name);
        q.reference = Some(r);
    }
    Some(q)
}

/// The signal key `name` names (its text, where it comes from, its unit); when the key is
/// missing, an error that says `hint`.
fn named_signal<'k>(
    cx: &mut Context,
    components: &[Resolved],
    keys: &'k Keys,
    name: &str,
    hint: &str,
) -> Option<(&'k str, Source, String)> {
    let Some(text) = keys.string(cx, name) else {
        if !keys.has(name) {
            cx.error(
                keys.table_origin,
                &keys.path,
                format!("'{name}' is missing: {hint}"),
            );
        }
        return None;
    };
    let (s, unit) = source(cx, components, text, keys.origin(name), &keys.key(name))?;
    Some((text, s, unit))
}

/// A speed signal (`speed`, `lead_speed`) in m/s.
fn speed(cx: &mut Context, components: &[Resolved], keys: &Keys, name: &str) -> Option<Source> {
    let (text, s, unit) = named_signal(cx, components, keys, name, "name a speed signal (m/s)")?;
    if unit != "m/s" {
        cx.error(
            keys.origin(name),
            &keys.key(name),
            format!("{text} is in {unit}; '{name}' must be a speed in m/s"),
        );
        return None;
    }
    Some(s)
}

/// A time [s]: a number (`from = 5`, `from_ms = 500`, `{ value, unit }`), a constant of the
/// run (`"driver.completion_time"`), or one with an offset
/// (`{ after = "driver.completion_time", by = 1.0 }`).
fn time(cx: &mut Context, components: &[Resolved], keys: &Keys, name: &str) -> Option<f64> {
    let k = keys.get(name)?;
    let key = keys.key(name);
    let item = &k.entry.item;
    let constant = |cx: &mut Context, text: &str, origin: Origin, key: &str| -> Option<f64> {
        let (s, unit) = source(cx, components, text, origin, key)?;
        match s {
            Source::Constant(t) if unit == "s" => Some(t),
            _ => {
                cx.error(
                    origin,
                    key,
                    format!("{text} must be a constant of the run in s (a parameter or a calculated parameter), to give a time"),
                );
                None
            }
        }
    };
    match &item.node {
        Node::Str(text) if k.suffix.is_none() => constant(cx, text, item.origin, &key),
        Node::Table(t) if k.suffix.is_none() && t.get("after").is_some() => {
            let inner = Keys::read(cx, t, item.origin, &key, &["after", "by"], components);
            let text = inner.string(cx, "after")?;
            let base = constant(cx, text, inner.origin("after"), &inner.key("after"))?;
            let by = if inner.has("by") {
                inner.quantity(cx, "by", "s", "a time")?.0
            } else {
                0.0
            };
            Some(base + by)
        }
        _ => keys.quantity(cx, name, "s", "a time").map(|(t, _)| t),
    }
}

/// A duration as a whole number of steps (`average`, `window`).
fn steps(cx: &mut Context, keys: &Keys, name: &str, run: &RunSettings) -> Option<usize> {
    let (d, _) = keys.quantity(cx, name, "s", "a duration")?;
    let exact = d / run.step_size;
    let n = exact.round();
    let (origin, key) = (keys.origin(name), keys.key(name));
    if d.is_nan() || d <= 0.0 || (exact - n).abs() > 1e-6 * exact.max(1.0) || n < 1.0 {
        cx.error(
            origin,
            &key,
            format!(
                "must be a positive whole number of steps of {} s, got {d} s",
                run.step_size
            ),
        );
        return None;
    }
    if n > MAX_BUFFERED_SAMPLES as f64 {
        cx.error(
            origin,
            &key,
            format!("{n} steps is more than a verdict keeps ({MAX_BUFFERED_SAMPLES} samples)"),
        );
        return None;
    }
    Some(n as usize)
}

/// `{ signal = "plant.a_y", level_g = 0.3 }` (and `reference`).
fn event(cx: &mut Context, components: &[Resolved], item: &Item, key: &str) -> Option<Event> {
    let Node::Table(t) = &item.node else {
        cx.error(
            item.origin,
            key,
            "an event is a table: { signal = \"component.variable\", level = <number> }",
        );
        return None;
    };
    let keys = Keys::read(
        cx,
        t,
        item.origin,
        key,
        &["signal", "reference", "level"],
        components,
    );
    let q = quantity(cx, components, &keys, "signal", true)?;
    let Some((level, given)) = keys.quantity(cx, "level", &q.unit, &q.name.clone()) else {
        if !keys.has("level") {
            cx.error(
                item.origin,
                key,
                "an event needs the level its signal reaches: level = <number>",
            );
        }
        return None;
    };
    let shown = given.and_then(units::find).map_or_else(
        || DisplayUnit::si(&q.unit),
        |u| DisplayUnit {
            symbol: u.symbol.to_string(),
            factor: u.factor,
        },
    );
    Some(Event {
        text: format!("{} reaches {}", q.name, shown.show(level)),
        quantity: q,
        level,
    })
}

/// `when = { signal = "scc.mode", min = 1, max = 1 }`.
fn condition(
    cx: &mut Context,
    components: &[Resolved],
    item: &Item,
    key: &str,
) -> Option<Condition> {
    let Node::Table(t) = &item.node else {
        cx.error(
            item.origin,
            key,
            "a condition is a table: { signal = \"component.variable\", min = <number>, max = <number> }",
        );
        return None;
    };
    let keys = Keys::read(
        cx,
        t,
        item.origin,
        key,
        &["signal", "reference", "min", "max"],
        components,
    );
    let q = quantity(cx, components, &keys, "signal", true)?;
    let name = q.name.clone();
    let min = keys.quantity(cx, "min", &q.unit, &name).map(|v| v.0);
    let max = keys.quantity(cx, "max", &q.unit, &name).map(|v| v.0);
    if min.is_none() && max.is_none() {
        cx.error(item.origin, key, "a condition needs min, max or both");
        return None;
    }
    Some(Condition {
        quantity: q,
        min,
        max,
    })
}

fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

pub fn read(
    cx: &mut Context,
    entry: Option<&Entry>,
    components: &[Resolved],
    run: Option<&RunSettings>,
) -> Vec<VerdictSpec> {
    let Some(entry) = entry else {
        return Vec::new();
    };
    let Some(table) = cx.table(entry, ROOT) else {
        return Vec::new();
    };
    let mut verdicts = Vec::new();
    for e in &table.entries {
        let path = join(ROOT, &e.key);
        if !valid_name(&e.key) {
            cx.error(
                e.key_origin,
                &path,
                "a verdict name is letters, digits, '_' or '-' (at most 64), so that --set can name it",
            );
            continue;
        }
        let Some(t) = cx.table(e, &path) else {
            continue;
        };
        let errors_before = cx.errors.len();
        let spec = read_verdict(cx, &e.key, t, e.key_origin, &path, components, run);
        match spec {
            Some((spec, true)) if cx.errors.len() == errors_before => verdicts.push(spec),
            _ => {}
        }
    }
    verdicts
}

/// One verdict and whether it is enabled.
fn read_verdict(
    cx: &mut Context,
    name: &str,
    table: &Table,
    origin: Origin,
    path: &str,
    components: &[Resolved],
    run: Option<&RunSettings>,
) -> Option<(VerdictSpec, bool)> {
    let names: Vec<&str> = KINDS.iter().map(|k| k.name()).collect();
    let Some(check_entry) = table.get("check") else {
        cx.error(
            origin,
            path,
            format!("'check' is missing; checks: {}", names.join(", ")),
        );
        return None;
    };
    let check_key = join(path, "check");
    let check_name = cx.string(&check_entry.item, &check_key)?;
    let Some(kind) = checks::kind(check_name) else {
        cx.error(
            check_entry.item.origin,
            &check_key,
            format!(
                "unknown check '{check_name}'; checks: {}{}",
                names.join(", "),
                crate::suggest::did_you_mean(check_name, names.iter().copied())
            ),
        );
        return None;
    };
    let (check_name, allowed) = (kind.name(), kind.keys());
    let mut all: Vec<&'static str> = COMMON.to_vec();
    all.extend_from_slice(allowed);
    let keys = Keys::read(cx, table, origin, path, &all, components);
    let description = keys.string(cx, "description").map(str::to_string);
    let enabled = match keys.get("enabled") {
        None => true,
        Some(k) => match k.entry.item.node {
            Node::Bool(b) => b,
            ref other => {
                let message = format!("must be true or false, not {}", other.kind());
                cx.error(k.entry.item.origin, &keys.key("enabled"), message);
                true
            }
        },
    };
    let expect_failure = expectation(cx, &keys);
    let run = run?;

    let signal = if allowed.contains(&"signal") {
        let with_reference = allowed.contains(&"reference");
        Some(quantity(cx, components, &keys, "signal", with_reference)?)
    } else {
        None
    };
    let signal_unit = signal.as_ref().map_or("s".to_string(), |q| q.unit.clone());
    let signal_name = signal.as_ref().map_or(String::new(), |q| q.name.clone());

    // The window.
    let from = time(cx, components, &keys, "from");
    let until = time(cx, components, &keys, "until");
    for (t, name) in [(from, "from"), (until, "until")] {
        if let Some(t) = t {
            not_before_start(cx, &keys, run, name, t);
        }
    }
    if let (Some(f), Some(u)) = (from, until) {
        if f >= u {
            cx.error(
                keys.origin("until"),
                &keys.key("until"),
                format!("the window must end after it starts (from {f} s, until {u} s)"),
            );
        }
    }
    let when = match keys.get("when") {
        Some(k) => Some(condition(cx, components, &k.entry.item, &keys.key("when"))?),
        None => None,
    };

    // The statistic's unit, and the check.
    let stat_unit = kind.unit(&signal_unit);
    let what = format!("the {check_name} of {signal_name}");
    let min = keys.quantity(cx, "min", &stat_unit, &what);
    let max = keys.quantity(cx, "max", &stat_unit, &what);
    let (min, max, written) = (
        min.map(|m| m.0),
        max.map(|m| m.0),
        // Units the config wrote, for showing the statistic in them.
        min.and_then(|m| m.1).or(max.and_then(|m| m.1)),
    );
    if let (Some(lo), Some(hi)) = (min, max) {
        if lo > hi {
            cx.error(
                keys.origin("max"),
                &keys.key("max"),
                format!("the bounds are empty: min {lo} > max {hi} {stat_unit}"),
            );
        }
    }
    let mut reading = Reading {
        cx,
        keys: &keys,
        components,
        run,
        origin,
        path,
        signal: signal.as_ref(),
        from,
        until,
        written,
    };
    let check = kind.read(&mut reading)?;
    let written = reading.written;

    // How the value is shown: the `unit` asked for, else the unit a bound was written in,
    // else the unit the sheets read it in (deg/s for a yaw rate), else SI.
    let display = match keys.get("unit") {
        Some(_) => {
            let text = keys.string(cx, "unit")?;
            match units::find(text) {
                Some(u) if u.si == stat_unit => DisplayUnit {
                    symbol: u.symbol.to_string(),
                    factor: u.factor,
                },
                Some(_) => {
                    cx.error(
                        keys.origin("unit"),
                        &keys.key("unit"),
                        format!("unit '{text}' cannot show {what} (in {stat_unit})"),
                    );
                    return None;
                }
                None => {
                    cx.error(
                        keys.origin("unit"),
                        &keys.key("unit"),
                        format!("unknown unit '{text}'"),
                    );
                    return None;
                }
            }
        }
        None => match written
            .and_then(units::find)
            .filter(|u| u.si == stat_unit)
            .or_else(|| units::find(cosim::display::sheet_unit(&stat_unit)))
        {
            Some(u) if u.si == stat_unit => DisplayUnit {
                symbol: u.symbol.to_string(),
                factor: u.factor,
            },
            _ => DisplayUnit::si(&stat_unit),
        },
    };
    let spec = VerdictSpec {
        name: name.to_string(),
        description,
        expect_failure,
        check,
        quantity: signal,
        from,
        until,
        when,
        min,
        max,
        unit: stat_unit,
        display,
        step_size: run.step_size,
    };
    Some((spec, enabled))
}

/// `expect = "pass" | "fail"` and its `reason`: the reason when the verdict is expected
/// to fail (a criterion the scenario fails by design), which it must give.
fn expectation(cx: &mut Context, keys: &Keys) -> Option<String> {
    let reason = keys.string(cx, "reason").map(str::to_string);
    let expect = match keys.get("expect") {
        None => "pass",
        Some(_) => keys.string(cx, "expect")?,
    };
    match expect {
        "pass" => None,
        "fail" => match reason {
            Some(r) if !r.trim().is_empty() => Some(r),
            _ => {
                cx.error(
                    keys.origin("expect"),
                    &keys.key("reason"),
                    "expect = \"fail\" needs a reason = \"...\": why the verdict fails by design",
                );
                None
            }
        },
        other => {
            cx.error(
                keys.origin("expect"),
                &keys.key("expect"),
                format!(
                    "expect must be \"pass\" or \"fail\", not '{other}'{}",
                    crate::suggest::did_you_mean(other, ["pass", "fail"])
                ),
            );
            None
        }
    }
}

/// Reports a time before the run's start.
fn not_before_start(cx: &mut Context, keys: &Keys, run: &RunSettings, name: &str, t: f64) {
    if t < run.start_time - 1e-9 {
        cx.error(
            keys.origin(name),
            &keys.key(name),
            format!("{t} s is before the run's start ({} s)", run.start_time),
        );
    }
}

/// A verdict's table as its check reads it, once the keys every verdict takes are read.
struct Reading<'r, 's, 't> {
    cx: &'r mut Context<'s>,
    keys: &'r Keys<'t>,
    components: &'r [Resolved],
    run: &'r RunSettings,
    /// The table's.
    origin: Origin,
    path: &'r str,
    signal: Option<&'r Quantity>,
    from: Option<f64>,
    until: Option<f64>,
    /// The unit the statistic is shown in, unless `unit` says.
    written: Option<&'static str>,
}

impl CheckTable for Reading<'_, '_, '_> {
    fn has(&self, key: &str) -> bool {
        self.keys.has(key)
    }

    fn error(&mut self, message: &str) {
        self.cx.error(self.origin, self.path, message);
    }

    fn key_error(&mut self, key: &str, message: &str) {
        self.cx
            .error(self.keys.origin(key), &self.keys.key(key), message);
    }

    fn string(&mut self, key: &str) -> Option<String> {
        self.keys.string(self.cx, key).map(str::to_string)
    }

    fn in_signal_unit(&mut self, key: &str) -> Option<(f64, Option<&'static str>)> {
        let (name, unit) = self.signal();
        let (name, unit) = (name.to_string(), unit.to_string());
        self.keys.quantity(self.cx, key, &unit, &name)
    }

    fn note_unit(&mut self, unit: Option<&'static str>) {
        if self.written.is_none() {
            self.written = unit;
        }
    }

    fn time(&mut self, key: &str) -> Option<f64> {
        time(self.cx, self.components, self.keys, key)
    }

    fn steps(&mut self, key: &str) -> Option<usize> {
        steps(self.cx, self.keys, key, self.run)
    }

    fn tolerance(&mut self) -> Option<Tolerance> {
        let (name, unit) = self.signal();
        let (name, unit) = (name.to_string(), unit.to_string());
        tolerance(self.cx, self.keys, &unit, &name)
    }

    fn speed(&mut self, key: &str) -> Option<Source> {
        speed(self.cx, self.components, self.keys, key)
    }

    fn array_len(&self, key: &str) -> Option<usize> {
        match &self.keys.get(key)?.entry.item.node {
            Node::Array(items) => Some(items.len()),
            _ => None,
        }
    }

    fn event(&mut self, key: &str, index: Option<usize>) -> Option<Event> {
        let item = &self.keys.get(key)?.entry.item;
        let path = self.keys.key(key);
        match index {
            None => event(self.cx, self.components, item, &path),
            Some(i) => match &item.node {
                Node::Array(items) => event(
                    self.cx,
                    self.components,
                    items.get(i)?,
                    &format!("{path}[{i}]"),
                ),
                _ => None,
            },
        }
    }

    fn not_before_start(&mut self, key: &str, time: f64) {
        not_before_start(self.cx, self.keys, self.run, key, time);
    }

    fn window(&self) -> (f64, f64) {
        (
            self.from.unwrap_or(self.run.start_time),
            self.until.unwrap_or(self.run.time(self.run.steps)),
        )
    }

    fn step_size(&self) -> f64 {
        self.run.step_size
    }

    fn signal(&self) -> (&str, &str) {
        self.signal
            .map_or(("", "s"), |q| (q.name.as_str(), q.unit.as_str()))
    }
}

/// `tolerance` in the signal's unit, or in % of the target (`tolerance_percent = 2`).
fn tolerance(cx: &mut Context, keys: &Keys, unit: &str, name: &str) -> Option<Tolerance> {
    let k = keys.get("tolerance")?;
    let relative = k.suffix == Some("%")
        || matches!(&k.entry.item.node, Node::Table(t) if t.get("unit").is_some_and(|u| u.item.node == Node::Str("%".into())));
    let value = if relative && unit != "%" {
        keys.quantity(cx, "tolerance", "%", name)
            .map(|(v, _)| Tolerance::Relative(v / 100.0))
    } else {
        keys.quantity(cx, "tolerance", unit, name)
            .map(|(v, _)| Tolerance::Absolute(v))
    }?;
    let size = match value {
        Tolerance::Absolute(x) | Tolerance::Relative(x) => x,
    };
    if size.is_nan() || size < 0.0 {
        cx.error(
            keys.origin("tolerance"),
            &keys.key("tolerance"),
            format!("must not be negative, got {size}"),
        );
        return None;
    }
    Some(value)
}
