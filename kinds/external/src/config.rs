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
    match ExternalKind::describe(&words) {
        Ok(kind) => Some(Arc::new(kind)),
        Err(e) => {
            cx.error(command.item.origin, &key, e.to_string());
            None
        }
    }
}
