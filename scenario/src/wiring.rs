//! `connections = ["driver.delta_f -> plant.delta_f", …]` and the `[log]` selection.

use std::collections::HashSet;

use cosim::Causality;

use crate::components::Resolved;
use crate::context::{join, listed, Context};
use crate::document::{Entry, Item, Node, Table};
use crate::kinds::ProcessEntry;
use crate::model::{LogGroup, Signal};
use crate::plan::{InputSource, Linear, Transform, ValueMap};

pub fn connect(cx: &mut Context, entry: Option<&Entry>, components: &mut [Resolved]) {
    let items: &[Item] = match entry.map(|e| &e.item) {
        None => &[],
        Some(Item {
            node: Node::Array(items),
            ..
        }) => items,
        Some(other) => {
            let message = format!(
                "must be an array of \"a.out -> b.in\" strings, not {}",
                other.node.kind()
            );
            cx.error(other.origin, "connections", message);
            &[]
        }
    };
    for (i, item) in items.iter().enumerate() {
        let key = format!("connections[{i}]");
        let Some(Connection { from, to, map }) = connection(cx, item, &key) else {
            continue;
        };
        let from = endpoint(cx, components, item, &key, &from, Causality::Output);
        let to = endpoint(cx, components, item, &key, &to, Causality::Input);
        let (Some((fc, fv)), Some((tc, tv))) = (from, to) else {
            continue;
        };
        let out = components[fc]
            .spec
            .description
            .outputs()
            .nth(fv)
            .expect("output")
            .clone();
        let inp = components[tc]
            .spec
            .description
            .inputs()
            .nth(tv)
            .expect("input")
            .clone();
        // The same quantity in the same unit, however written (`N*m`, an FMU's `N.m`):
        // every value is coherent SI inside the bench.
        if !cosim::base_units::same_quantity(&out.unit, &inp.unit) {
            let message = format!(
                "unit mismatch: {}.{} is in {}, {}.{} in {}",
                components[fc].spec.name,
                out.name,
                out.unit,
                components[tc].spec.name,
                inp.name,
                inp.unit
            );
            cx.error(item.origin, &key, message);
            continue;
        }
        if components[tc].input_connected[tv] {
            let message = format!(
                "input {}.{} is connected twice",
                components[tc].spec.name, inp.name
            );
            cx.error(item.origin, &key, message);
            continue;
        }
        components[tc].input_connected[tv] = true;
        let transform = match map {
            ConnectionMap::Linear(linear) => Transform::Linear(linear),
            ConnectionMap::Table(entries) => {
                let label = format!(
                    "{}.{} -> {}.{}",
                    components[fc].spec.name, out.name, components[tc].spec.name, inp.name
                );
                match ValueMap::new(label, entries) {
                    Ok(map) => Transform::Map { map },
                    Err(source) => {
                        let message =
                            format!("map: the value {source} is mapped to two different values");
                        cx.error(item.origin, &key, message);
                        continue;
                    }
                }
            }
        };
        if !transform.is_identity()
            && matches!(
                components[tc].spec.kind.process(),
                ProcessEntry::Program { .. }
            )
        {
            let message = format!(
                "{}.{} is an input of a program of its own, which reads its producers' samples itself: a transformation (factor, offset, map) cannot be applied to it",
                components[tc].spec.name, inp.name
            );
            cx.error(item.origin, &key, message);
            continue;
        }
        components[tc].spec.inputs[tv] = InputSource::Connected {
            component: fc,
            output: fv,
            transform,
        };
    }
    for c in components.iter() {
        for (i, v) in c.spec.description.inputs().enumerate() {
            if !c.input_connected[i] && !c.input_has_value[i] {
                let message = format!(
                    "input {}.{} [{}] ({}) is not connected; connect it or give it a value under [components.{}.start]",
                    c.spec.name, v.name, v.unit, v.description, c.spec.name
                );
                let key = join("components", &c.spec.name);
                cx.error(c.origin, &key, message);
            }
        }
    }
}

/// One entry of `connections`: `"a.y -> b.u"`, or a table `{ from = "a.y", to = "b.u",
/// factor = 2.0, offset = 0.0 }` whose input is `factor · output + offset` (SI), or
/// `{ from = "a.y", to = "b.u", map = [[1, 2], [2, 1]] }` whose input is the target of
/// the output's value (an SSP's integer or boolean mapping; a value not listed fails
/// the run).
struct Connection {
    from: String,
    to: String,
    map: ConnectionMap,
}

enum ConnectionMap {
    Linear(Linear),
    /// `[source, target]` pairs, as written.
    Table(Vec<[f64; 2]>),
}

const CONNECTION_KEYS: &[&str] = &["from", "to", "factor", "offset", "map"];

fn connection(cx: &mut Context, item: &Item, key: &str) -> Option<Connection> {
    let table = match &item.node {
        Node::Str(text) => {
            let Some((from, to)) = text.split_once("->") else {
                cx.error(
                    item.origin,
                    key,
                    format!("'{text}' is not of the form \"component.output -> component.input\""),
                );
                return None;
            };
            return Some(Connection {
                from: from.trim().to_string(),
                to: to.trim().to_string(),
                map: ConnectionMap::Linear(Linear::IDENTITY),
            });
        }
        Node::Table(table) => table,
        other => {
            let message = format!(
                "must be \"a.out -> b.in\" or {{ from = \"a.out\", to = \"b.in\", factor = …, offset = … }}, not {}",
                other.kind()
            );
            cx.error(item.origin, key, message);
            return None;
        }
    };
    cx.check_keys(table, key, CONNECTION_KEYS);
    let mut text = |name: &str| match table.get(name) {
        Some(e) => cx
            .string(&e.item, &join(key, name))
            .map(|s| s.trim().to_string()),
        None => {
            cx.error(
                item.origin,
                key,
                format!("a connection as a table needs '{name}'"),
            );
            None
        }
    };
    let (from, to) = (text("from"), text("to"));
    let mut number = |name: &str, default: f64| match table.get(name) {
        Some(e) => cx.number(&e.item, &join(key, name)).filter(|x| {
            if x.is_finite() {
                return true;
            }
            cx.error(e.item.origin, &join(key, name), "must be a finite number");
            false
        }),
        None => Some(default),
    };
    if let Some(e) = table.get("map") {
        let map_key = join(key, "map");
        if table.get("factor").is_some() || table.get("offset").is_some() {
            cx.error(
                e.item.origin,
                &map_key,
                "a connection has either a map or a factor and offset, not both",
            );
            return None;
        }
        let entries = map_entries(cx, &e.item, &map_key);
        return Some(Connection {
            from: from?,
            to: to?,
            map: ConnectionMap::Table(entries?),
        });
    }
    let (factor, offset) = (number("factor", 1.0), number("offset", 0.0));
    Some(Connection {
        from: from?,
        to: to?,
        map: ConnectionMap::Linear(Linear {
            factor: factor?,
            offset: offset?,
        }),
    })
}

/// `map = [[source, target], ...]`: finite numbers, at least one pair.
fn map_entries(cx: &mut Context, item: &Item, key: &str) -> Option<Vec<[f64; 2]>> {
    let message = "must be a non-empty array of [source, target] pairs of finite numbers";
    let Node::Array(pairs) = &item.node else {
        cx.error(item.origin, key, message);
        return None;
    };
    let mut entries = Vec::with_capacity(pairs.len());
    for (i, pair) in pairs.iter().enumerate() {
        let pair_key = format!("{key}[{i}]");
        let Node::Array(st) = &pair.node else {
            cx.error(pair.origin, &pair_key, message);
            return None;
        };
        let [s, t] = st.as_slice() else {
            cx.error(pair.origin, &pair_key, message);
            return None;
        };
        let (s, t) = (cx.number(s, &pair_key)?, cx.number(t, &pair_key)?);
        if !(s.is_finite() && t.is_finite()) {
            cx.error(pair.origin, &pair_key, message);
            return None;
        }
        entries.push([s, t]);
    }
    if entries.is_empty() {
        cx.error(item.origin, key, message);
        return None;
    }
    Some(entries)
}

/// Resolves `component.variable` and checks its causality; returns (component, index
/// among that causality).
fn endpoint(
    cx: &mut Context,
    components: &[Resolved],
    item: &Item,
    key: &str,
    text: &str,
    wanted: Causality,
) -> Option<(usize, usize)> {
    let Some((component, variable)) = cx.split_signal(text) else {
        cx.error(
            item.origin,
            key,
            format!("'{text}' is not of the form component.variable"),
        );
        return None;
    };
    let Some(c) = cx.component(component) else {
        let message = format!(
            "unknown component '{component}' (components: {}){}",
            listed(components.iter().map(|c| c.spec.name.as_str())),
            crate::suggest::did_you_mean(
                component,
                components.iter().map(|c| c.spec.name.as_str())
            )
        );
        cx.error(item.origin, key, message);
        return None;
    };
    let description = &components[c].spec.description;
    let Some(var) = description.variable(variable) else {
        let unsupported = components[c].spec.kind.unsupported();
        if let Some((_, why)) = unsupported.iter().find(|(n, _)| n == variable) {
            let message = format!("{component}.{variable} cannot be connected: {why}");
            cx.error(item.origin, key, message);
            return None;
        }
        let names: Vec<_> = description
            .with_causality(wanted)
            .map(|v| v.name.as_str())
            .collect();
        let message = format!(
            "unknown variable '{variable}' of component '{component}' ({} {}s: {})",
            description.kind,
            wanted.as_str(),
            names.join(", "),
        ) + &crate::suggest::did_you_mean(variable, names.iter().copied());
        cx.error(item.origin, key, message);
        return None;
    };
    if var.causality != wanted {
        let side = if wanted == Causality::Output {
            "from"
        } else {
            "to"
        };
        let message = format!(
            "causality mismatch: {component}.{variable} is {}, but a connection goes {side} {}",
            var.causality.with_article(),
            wanted.with_article()
        );
        cx.error(item.origin, key, message);
        return None;
    }
    let index = match wanted {
        Causality::Output => description.output_index(variable),
        _ => description.input_index(variable),
    };
    index.map(|i| (c, i))
}

/// The formats a log is written in.
pub const LOG_FORMATS: &[&str] = &["csv", "mf4"];

/// `[log] format = ["csv", "mf4"]`: whether an MDF 4 copy of the log is wanted (the CSV
/// is always written).
pub fn log_formats(cx: &mut Context, entry: Option<&Entry>) -> bool {
    let Some(Node::Table(table)) = entry.map(|e| &e.item.node) else {
        return false;
    };
    match table.get("format") {
        Some(format) => format_list(cx, &format.item),
        None => false,
    }
}

/// The value of `[log] format`: whether it asks for MDF 4.
pub fn format_list(cx: &mut Context, item: &Item) -> bool {
    let Node::Array(items) = &item.node else {
        let message = format!(
            "must be an array of formats ({}), not {}",
            LOG_FORMATS.join(", "),
            item.node.kind()
        );
        cx.error(item.origin, "log.format", message);
        return false;
    };
    let mut mf4 = false;
    for (i, item) in items.iter().enumerate() {
        let key = format!("log.format[{i}]");
        if let Some(s) = cx.string(item, &key) {
            match s {
                "csv" => {}
                "mf4" => mf4 = true,
                other => {
                    let message = format!(
                        "unknown log format '{other}'; expected one of: {}",
                        LOG_FORMATS.join(", ")
                    );
                    cx.error(item.origin, &key, message);
                }
            }
        }
    }
    mf4
}

/// `[log] signals = ["plant.*", "driver.delta_f"]`; by default every output.
pub fn logged_signals(
    cx: &mut Context,
    entry: Option<&Entry>,
    components: &[Resolved],
) -> Vec<Signal> {
    let mut patterns: Vec<(String, Option<&Item>)> = vec![("*.*".to_string(), None)];
    let mut aliases = None;
    if let Some(entry) = entry {
        if let Some(table) = cx.table(entry, "log") {
            cx.check_keys(
                table,
                "log",
                &[
                    "signals", "format", "aliases", "decimate", "rate_hz", "groups",
                ],
            );
            aliases = table.get("aliases");
            if let Some(signals) = table.get("signals") {
                if let Some(given) = pattern_list(cx, signals, "log.signals") {
                    patterns = given;
                }
            }
        }
    }
    let mut selected = select_signals(cx, &patterns, components, "log.signals");
    if let Some(aliases) = aliases {
        logged_aliases(cx, aliases, components, &mut selected);
    }
    selected
}

/// An array of `"component.output"` patterns at `key`, each with its item.
fn pattern_list<'e>(
    cx: &mut Context,
    entry: &'e Entry,
    key: &str,
) -> Option<Vec<(String, Option<&'e Item>)>> {
    match &entry.item.node {
        Node::Array(items) => {
            let mut patterns = Vec::with_capacity(items.len());
            for (i, item) in items.iter().enumerate() {
                if let Some(s) = cx.string(item, &format!("{key}[{i}]")) {
                    patterns.push((s.to_string(), Some(item)));
                }
            }
            Some(patterns)
        }
        other => {
            let message = format!(
                "must be an array of \"component.output\" patterns, not {}",
                other.kind()
            );
            cx.error(entry.item.origin, key, message);
            None
        }
    }
}

/// The outputs `patterns` match, each once, in the order first matched; a pattern (with
/// an item) that matches nothing is an error at `key[i]`.
fn select_signals(
    cx: &mut Context,
    patterns: &[(String, Option<&Item>)],
    components: &[Resolved],
    key: &str,
) -> Vec<Signal> {
    let mut selected: Vec<Signal> = Vec::new();
    // Linear in the patterns: each output is taken once (a set, not a scan of those taken),
    // a pattern seen before adds nothing, and a component named without `*` is looked up.
    let mut taken: HashSet<(usize, usize)> = HashSet::new();
    let mut seen: HashSet<&str> = HashSet::new();
    for (i, (pattern, item)) in patterns.iter().enumerate() {
        if !seen.insert(pattern.as_str()) {
            continue;
        }
        let (cp, vp) = cx.split_signal(pattern).unwrap_or((pattern.as_str(), "*"));
        let candidates: Vec<usize> = if cp.contains('*') {
            (0..components.len())
                .filter(|&ci| glob(cp, &components[ci].spec.name))
                .collect()
        } else {
            cx.component(cp).into_iter().collect()
        };
        let mut matched = false;
        for ci in candidates {
            let c = &components[ci];
            for (oi, v) in c.spec.description.outputs().enumerate() {
                if glob(vp, &v.name) {
                    matched = true;
                    if taken.insert((ci, oi)) {
                        selected.push(Signal {
                            component: ci,
                            output: oi,
                            name: format!("{}.{}", c.spec.name, v.name),
                            unit: v.unit.clone(),
                            description: v.description.clone(),
                            labels: v.labels.clone(),
                        });
                    }
                }
            }
        }
        if let (false, Some(item)) = (matched, item) {
            cx.error(
                item.origin,
                &format!("{key}[{i}]"),
                format!("'{pattern}' matches no output"),
            );
        }
    }
    selected
}

/// How many steps apart a log's rows are: `decimate = N` (every N-th step), or
/// `rate_hz = R`, which must divide the step rate `1/step_size` exactly. 1 when neither
/// is given (or the step size is unknown: its own error is told).
fn log_every(cx: &mut Context, table: &Table, key: &str, step_size: Option<f64>) -> u64 {
    let decimate = table.get("decimate");
    let rate = table.get("rate_hz");
    if let (Some(_), Some(r)) = (decimate, rate) {
        let message = "give 'decimate' or 'rate_hz', not both";
        cx.error(r.key_origin, &join(key, "rate_hz"), message);
        return 1;
    }
    if let Some(d) = decimate {
        let name = join(key, "decimate");
        return match d.item.node {
            Node::Int(n) if n >= 1 => n as u64,
            Node::Int(n) => {
                let message = format!("must be at least 1 (every step), not {n}");
                cx.error(d.item.origin, &name, message);
                1
            }
            ref other => {
                let message = format!("must be a whole number of steps, not {}", other.kind());
                cx.error(d.item.origin, &name, message);
                1
            }
        };
    }
    let Some(r) = rate else {
        return 1;
    };
    let name = join(key, "rate_hz");
    let Some(hz) = cx.number(&r.item, &name) else {
        return 1;
    };
    let Some(h) = step_size.filter(|h| *h > 0.0) else {
        return 1;
    };
    let step_rate = 1.0 / h;
    if !(hz > 0.0 && hz.is_finite()) {
        cx.error(
            r.item.origin,
            &name,
            format!("must be above 0 Hz, not {hz}"),
        );
        return 1;
    }
    let every = (step_rate / hz).round();
    // Exact up to the rounding of the step size's decimal text (1e-3 is not 1/1000).
    if every < 1.0 || ((every * hz) / step_rate - 1.0).abs() > 1e-9 {
        // Shown rounded: 1/h of a decimal step size is not always a round number.
        let shown = (step_rate * 1e6).round() / 1e6;
        let message = format!(
            "{hz} Hz does not divide the step rate {shown} Hz (step_size = {h} s) exactly; \
             give {shown} Hz divided by a whole number"
        );
        cx.error(r.item.origin, &name, message);
        return 1;
    }
    every as u64
}

/// `[log] decimate` / `rate_hz` of the main log.
pub fn main_log_every(cx: &mut Context, entry: Option<&Entry>, step_size: Option<f64>) -> u64 {
    match entry.map(|e| &e.item.node) {
        Some(Node::Table(table)) => log_every(cx, table, "log", step_size),
        _ => 1,
    }
}

/// `[log.groups.NAME] signals = […], rate_hz = R` (or `decimate = N`).
pub fn log_groups(
    cx: &mut Context,
    entry: Option<&Entry>,
    components: &[Resolved],
    step_size: Option<f64>,
) -> Vec<LogGroup> {
    let Some(Node::Table(log)) = entry.map(|e| &e.item.node) else {
        return Vec::new();
    };
    let Some(groups) = log.get("groups") else {
        return Vec::new();
    };
    let Some(groups) = cx.table(groups, "log.groups") else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for group in &groups.entries {
        let key = join("log.groups", &group.key);
        let name = group.key.as_str();
        let file_safe = !name.is_empty()
            && name.len() <= 64
            && name
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
        if !file_safe {
            let message = format!(
                "group name '{name}' is not a file-safe word (letters, digits, '_' and '-', at most 64): it names log-{name}.csv"
            );
            cx.error(group.key_origin, &key, message);
            continue;
        }
        let Some(table) = cx.table(group, &key) else {
            continue;
        };
        cx.check_keys(table, &key, &["signals", "decimate", "rate_hz"]);
        let signals_key = join(&key, "signals");
        let Some(signals) = table.get("signals") else {
            cx.error(
                group.key_origin,
                &key,
                "a log group needs 'signals', an array of \"component.output\" patterns",
            );
            continue;
        };
        let Some(patterns) = pattern_list(cx, signals, &signals_key) else {
            continue;
        };
        if patterns.is_empty() {
            let message = "an empty group logs nothing: name at least one signal";
            cx.error(signals.item.origin, &signals_key, message);
            continue;
        }
        let every = log_every(cx, table, &key, step_size);
        let selected = select_signals(cx, &patterns, components, &signals_key);
        if !selected.is_empty() {
            out.push(LogGroup {
                name: name.to_string(),
                signals: selected,
                every,
            });
        }
    }
    out
}

/// `[log] aliases = [{ name = "SuT.y", signal = "SuT.gain.y" }]`: an output logged once
/// more under another name (an SSP system's connector, under its system's name).
fn logged_aliases(
    cx: &mut Context,
    entry: &Entry,
    components: &[Resolved],
    selected: &mut Vec<Signal>,
) {
    let Node::Array(items) = &entry.item.node else {
        let message = "must be an array of { name = \"…\", signal = \"component.output\" }";
        cx.error(entry.item.origin, "log.aliases", message);
        return;
    };
    for (i, item) in items.iter().enumerate() {
        let key = format!("log.aliases[{i}]");
        let Some(table) = cx.table_item(item, &key) else {
            continue;
        };
        cx.check_keys(table, &key, &["name", "signal"]);
        let text = |cx: &mut Context, name: &str| match table.get(name) {
            Some(e) => cx.string(&e.item, &join(&key, name)).map(str::to_string),
            None => {
                cx.error(item.origin, &key, format!("an alias needs '{name}'"));
                None
            }
        };
        let (Some(name), Some(signal)) = (text(cx, "name"), text(cx, "signal")) else {
            continue;
        };
        let Some((c, o)) = endpoint(cx, components, item, &key, &signal, Causality::Output) else {
            continue;
        };
        if selected.iter().any(|s| s.name == name) {
            cx.error(item.origin, &key, format!("'{name}' is logged already"));
            continue;
        }
        let unit = components[c]
            .spec
            .description
            .outputs()
            .nth(o)
            .map_or_else(String::new, |v| v.unit.clone());
        let variable = components[c].spec.description.outputs().nth(o);
        selected.push(Signal {
            component: c,
            output: o,
            name,
            unit,
            description: variable.map_or_else(String::new, |v| v.description.clone()),
            labels: variable.map_or_else(Vec::new, |v| v.labels.clone()),
        });
    }
}

/// `*` matches any run of characters; everything else matches itself. In time linear in
/// the product of the lengths (backtracking to the last `*` only), never exponential in
/// the number of stars.
fn glob(pattern: &str, text: &str) -> bool {
    // Bytes: '*' is ASCII, and a UTF-8 character never matches inside another.
    let (p, t) = (pattern.as_bytes(), text.as_bytes());
    let (mut pi, mut ti) = (0, 0);
    // The last star seen and the text position it is tried from.
    let mut star: Option<(usize, usize)> = None;
    while ti < t.len() {
        match p.get(pi) {
            Some(b'*') => {
                star = Some((pi, ti));
                pi += 1;
            }
            Some(&c) if c == t[ti] => {
                pi += 1;
                ti += 1;
            }
            _ => match star {
                Some((sp, st)) => {
                    star = Some((sp, st + 1));
                    pi = sp + 1;
                    ti = st + 1;
                }
                None => return false,
            },
        }
    }
    p[pi..].iter().all(|&c| c == b'*')
}

#[cfg(test)]
mod tests {
    use super::glob;

    #[test]
    fn globbing() {
        assert!(glob("*", "beta"));
        assert!(glob("plant", "plant"));
        assert!(glob("delta_*", "delta_f"));
        assert!(glob("*_dot", "beta_dot"));
        assert!(!glob("delta_*", "beta"));
        assert!(glob("a*b*c", "aXbYc"));
        assert!(glob("**", ""));
        assert!(glob("a*", "a"));
        assert!(!glob("a*b", "a"));
        assert!(glob("*ab", "aab"));
        assert!(glob("*é*", "aébc"));
        assert!(!glob("x", "xy"));
    }

    /// Many stars against a long name: backtracking to every star was exponential.
    #[test]
    fn globbing_is_not_exponential() {
        let text = "a".repeat(4096);
        let pattern = "*a".repeat(100) + "b";
        let started = std::time::Instant::now();
        assert!(!glob(&pattern, &text));
        assert!(glob(&("*a".repeat(100) + "*"), &text));
        assert!(started.elapsed() < std::time::Duration::from_secs(2));
    }
}
