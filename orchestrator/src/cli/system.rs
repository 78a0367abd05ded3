//! `orchestrator describe x.ssp`: a system of another tool as the bench reads it: the
//! flattened components, each value its bindings set and where it was written (file and
//! line), the connections with their transformations, the run's defaults, and the notes.

use std::path::Path;

use scenario::{Document, Item, Node, Scenario, Sources, Table};

use super::common::EXIT_CONFIG;

pub fn describe(path: &Path, json: bool) -> i32 {
    let document = match Document::load(path) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_CONFIG;
        }
    };
    // Validated as a run would be: a mistake is shown, not described away.
    if let Err(errors) = Scenario::from_document(&document) {
        eprintln!("{errors}");
        return EXIT_CONFIG;
    }
    let sources = &document.sources;
    let place = |item: &Item| {
        sources.location(item.origin).map_or_else(String::new, |l| {
            let file = l.file.file_name().map_or_else(
                || l.file.display().to_string(),
                |f| f.to_string_lossy().into_owned(),
            );
            format!("{file}:{}", l.line)
        })
    };
    let components = table(&document.root, "components");
    let connections = match document.root.get("connections").map(|e| &e.item.node) {
        Some(Node::Array(items)) => items.as_slice(),
        _ => &[],
    };
    let run = table(&document.root, "run");
    if json {
        let values = |t: &Table| -> Vec<serde_json::Value> {
            flattened(t, "")
                .into_iter()
                .map(|(key, item)| {
                    serde_json::json!({ "key": key, "value": shown(&item.node), "from": place(item) })
                })
                .collect()
        };
        let out = serde_json::json!({
            "system": path.display().to_string(),
            "run": run.map(values).unwrap_or_default(),
            "components": components.map_or_else(Vec::new, |t| t.entries.iter().map(|c| {
                serde_json::json!({
                    "name": c.key,
                    "settings": match &c.item.node { Node::Table(t) => values(t), _ => Vec::new() },
                })
            }).collect()),
            "connections": connections.iter().map(|c| serde_json::json!({
                "connection": shown(&c.node), "from": place(c),
            })).collect::<Vec<_>>(),
            "notes": sources.notes().iter().map(ToString::to_string).collect::<Vec<_>>(),
        });
        println!("{out:#}");
        return 0;
    }
    println!("system {}", path.display());
    if let Some(run) = run {
        for (key, item) in flattened(run, "run.") {
            println!("  {key} = {}  ({})", shown(&item.node), place(item));
        }
    }
    println!("components:");
    for c in components.map_or(&[][..], |t| t.entries.as_slice()) {
        println!("  {}", c.key);
        if let Node::Table(settings) = &c.item.node {
            for (key, item) in flattened(settings, "") {
                println!("    {key} = {}  ({})", shown(&item.node), place(item));
            }
        }
    }
    println!("connections:");
    for c in connections {
        println!("  {}  ({})", shown(&c.node), place(c));
    }
    print_notes(sources);
    0
}

fn print_notes(sources: &Sources) {
    for note in sources.notes() {
        println!("note: {note}");
    }
}

fn table<'t>(root: &'t Table, key: &str) -> Option<&'t Table> {
    match &root.get(key)?.item.node {
        Node::Table(t) => Some(t),
        _ => None,
    }
}

/// The leaves of `table` with dotted keys, a `{ value, unit }` kept whole.
fn flattened<'t>(table: &'t Table, prefix: &str) -> Vec<(String, &'t Item)> {
    let mut out = Vec::new();
    for e in &table.entries {
        let key = format!("{prefix}{}", e.key);
        match &e.item.node {
            Node::Table(t) if t.get("unit").is_none() => {
                out.extend(flattened(t, &format!("{key}.")))
            }
            _ => out.push((key, &e.item)),
        }
    }
    out
}

/// A value as TOML would write it.
fn shown(node: &Node) -> String {
    match node {
        Node::Str(s) => format!("{s:?}"),
        Node::Int(i) => i.to_string(),
        Node::Float(x) => format!("{x:?}"),
        Node::Bool(b) => b.to_string(),
        Node::Array(items) => format!(
            "[{}]",
            items
                .iter()
                .map(|i| shown(&i.node))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        Node::Table(t) => format!(
            "{{ {} }}",
            t.entries
                .iter()
                .map(|e| format!("{} = {}", e.key, shown(&e.item.node)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}
