//! `kind = "external"` in a config: the `command` key, resolved against the config's
//! folder, and the program described at once, so that its variables are checked like any
//! kind's.

use std::sync::Arc;

use scenario::kinds::ComponentKind;
use scenario::{join, Context, Entry, Node, Table};

use super::{resolve_command, ExternalKind};

/// The key that names an external component's program.
pub const COMMAND: &str = "command";

/// Reads `command = ["python3", "x.py"]` of the component table `table` (at `path`) and
/// describes the program; `None` after reporting what was wrong.
pub fn read(
    cx: &mut Context,
    table: &Table,
    entry: &Entry,
    path: &str,
) -> Option<Arc<dyn ComponentKind>> {
    let key = join(path, COMMAND);
    let Some(command) = table.get(COMMAND) else {
        cx.error(
            entry.key_origin,
            &key,
            "a component of kind 'external' names its program: command = [\"python3\", \"controllers/x.py\"]",
        );
        return None;
    };
    let Node::Array(items) = &command.item.node else {
        let message = format!(
            "must be an array of strings (the program and its arguments), not {}",
            command.item.node.kind()
        );
        cx.error(command.item.origin, &key, message);
        return None;
    };
    let mut words = Vec::with_capacity(items.len());
    for item in items {
        words.push(cx.string(item, &key)?.to_string());
    }
    if words.is_empty() || words[0].is_empty() {
        cx.error(command.item.origin, &key, "names no program");
        return None;
    }
    let dir = cx
        .sources
        .path(command.item.origin)
        .and_then(|p| p.parent())
        .unwrap_or(std::path::Path::new("."));
    let words = resolve_command(&words, dir);
    let described = match host_of(cx, table, path) {
        Host::Here => ExternalKind::describe(&words),
        Host::There(host) => ExternalKind::describe_on(&host, &entry.key, &words),
        Host::Unknown => return None,
    };
    match described {
        Ok(kind) => Some(Arc::new(kind)),
        Err(e) => {
            cx.error(command.item.origin, &key, e.to_string());
            None
        }
    }
}

/// Where the program is described: where it runs.
enum Host {
    Here,
    There(scenario::HostSpec),
    /// A host the scenario has no table for (reported).
    Unknown,
}

/// The component's host, by its `host` key (`--set` applied); an unknown one is
/// reported here, since the component is not read further.
fn host_of(cx: &mut Context, table: &Table, path: &str) -> Host {
    let Some(entry) = table.get(HOST) else {
        return Host::Here;
    };
    // Anything but a string is reported when the component's keys are read.
    let Node::Str(name) = &entry.item.node else {
        return Host::Here;
    };
    if name == scenario::LOCAL_HOST {
        return Host::Here;
    }
    if let Some(host) = cx.hosts.iter().find(|h| &h.name == name) {
        return Host::There(host.clone());
    }
    let known: Vec<&str> = cx.hosts.iter().map(|h| h.name.as_str()).collect();
    let message = if known.is_empty() {
        format!("unknown host '{name}' (an external program is described on its host); the scenario has no [hosts.NAME] table")
    } else {
        format!(
            "unknown host '{name}' (an external program is described on its host); known hosts: {}",
            known.join(", ")
        )
    };
    cx.error(entry.item.origin, &join(path, HOST), message);
    Host::Unknown
}

/// The key that puts a component on another host.
const HOST: &str = "host";
