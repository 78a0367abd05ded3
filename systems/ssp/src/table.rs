//! A flattened system as the config tree a TOML scenario becomes: `[run]` from the default
//! experiment and the step annotation, one `[components."<path>"]` of kind `fmu` per
//! component (`replay` per CSV table) with the values its bindings give, and the connections. Every value keeps
//! the place in the SSD or parameter file it came from.

use scenario::{Entry, Item, Node, Origin, Table, Transform};

use crate::flatten::{Flat, FlatComponent};
use crate::parameters::Value;
use crate::ssd::{ConnectorKind, Implementation, Media, Ssd};

/// The kind an SSP's FMU components become (the FMU kind's name).
const FMU_KIND: &str = "fmu";
/// The kind a CSV table becomes: it plays columns of a CSV file.
const REPLAY_KIND: &str = "replay";

pub fn to_table(ssd: &Ssd, flat: &Flat) -> Table {
    let mut root = Table::default();
    let mut run = Table::default();
    if let Some((t, at)) = ssd.start_time {
        put(&mut run, "start_time", Node::Float(t), at);
    }
    if let Some((t, at)) = ssd.stop_time {
        put(&mut run, "stop_time", Node::Float(t), at);
    }
    if let Some((h, at)) = ssd.system.step_size {
        put(&mut run, "step_size", Node::Float(h), at);
    }
    if !run.entries.is_empty() {
        put(&mut root, "run", Node::Table(run), ssd.system.at);
    }
    let mut components = Table::default();
    for c in &flat.components {
        put(&mut components, &c.name, Node::Table(component(c)), c.at);
    }
    put(
        &mut root,
        "components",
        Node::Table(components),
        ssd.system.at,
    );
    let connections = flat
        .connections
        .iter()
        .map(|c| {
            let from = format!("{}.{}", c.from.0, c.from.1);
            let to = format!("{}.{}", c.to.0, c.to.1);
            let node = if c.transform.is_identity() {
                Node::Str(format!("{from} -> {to}"))
            } else {
                let mut t = Table::default();
                put(&mut t, "from", Node::Str(from), c.at);
                put(&mut t, "to", Node::Str(to), c.at);
                match &c.transform {
                    Transform::Linear(linear) => {
                        put(&mut t, "factor", Node::Float(linear.factor), c.at);
                        put(&mut t, "offset", Node::Float(linear.offset), c.at);
                    }
                    Transform::Map { map } => {
                        let pair = |e: &[f64; 2]| Item {
                            node: Node::Array(
                                e.iter()
                                    .map(|&x| Item {
                                        node: Node::Float(x),
                                        origin: c.at,
                                    })
                                    .collect(),
                            ),
                            origin: c.at,
                        };
                        let pairs = map.entries.iter().map(pair).collect();
                        put(&mut t, "map", Node::Array(pairs), c.at);
                    }
                }
                Node::Table(t)
            };
            Item { node, origin: c.at }
        })
        .collect();
    put(
        &mut root,
        "connections",
        Node::Array(connections),
        ssd.system.at,
    );
    if !flat.aliases.is_empty() {
        let aliases = flat
            .aliases
            .iter()
            .map(|a| {
                let mut t = Table::default();
                put(&mut t, "name", Node::Str(a.name.clone()), a.at);
                let signal = format!("{}.{}", a.signal.0, a.signal.1);
                put(&mut t, "signal", Node::Str(signal), a.at);
                Item {
                    node: Node::Table(t),
                    origin: a.at,
                }
            })
            .collect();
        let mut log = Table::default();
        put(&mut log, "aliases", Node::Array(aliases), ssd.system.at);
        put(&mut root, "log", Node::Table(log), ssd.system.at);
    }
    root
}

fn component(c: &FlatComponent) -> Table {
    let mut table = Table::default();
    if c.media == Media::Csv {
        // Each output connector plays the column of its name.
        put(&mut table, "kind", Node::Str(REPLAY_KIND.into()), c.at);
        put(&mut table, "file", Node::Str(c.source.clone()), c.source_at);
        let mut outputs = Table::default();
        for column in &c.columns {
            put(&mut outputs, column, Node::Str(column.clone()), c.at);
        }
        put(&mut table, "outputs", Node::Table(outputs), c.at);
        return table;
    }
    put(&mut table, "kind", Node::Str(FMU_KIND.into()), c.at);
    put(&mut table, "fmu", Node::Str(c.source.clone()), c.source_at);
    let interface = match c.implementation {
        Implementation::Any => None,
        Implementation::CoSimulation => Some("co-simulation"),
        Implementation::ModelExchange => Some("model-exchange"),
    };
    if let Some(interface) = interface {
        put(&mut table, "interface", Node::Str(interface.into()), c.at);
    }
    // Inputs and outputs take start values, everything else is a parameter.
    let mut start = Table::default();
    for value in &c.values {
        let node = value_node(&value.value, value.at);
        match value.kind {
            Some(ConnectorKind::Input | ConnectorKind::Output) => {
                put(&mut start, &value.variable, node, value.at)
            }
            _ => put(&mut table, &value.variable, node, value.at),
        }
    }
    if !start.entries.is_empty() {
        put(&mut table, "start", Node::Table(start), c.at);
    }
    table
}

fn value_node(value: &Value, at: Origin) -> Node {
    match value {
        Value::Real { value, unit: None } => Node::Float(*value),
        Value::Real {
            value,
            unit: Some(unit),
        } => {
            let mut t = Table::default();
            put(&mut t, "value", Node::Float(*value), at);
            put(&mut t, "unit", Node::Str(unit.clone()), at);
            Node::Table(t)
        }
        Value::Integer(i) => Node::Int(*i),
        Value::Boolean(b) => Node::Bool(*b),
        Value::String(s) | Value::Enumeration(s) => Node::Str(s.clone()),
    }
}

fn put(table: &mut Table, key: &str, node: Node, at: Origin) {
    table.entries.push(Entry {
        key: key.to_string(),
        key_origin: at,
        item: Item { node, origin: at },
    });
}
