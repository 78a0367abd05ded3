//! The validation context: the sources for locations, the errors found so far, the
//! components by name, and the readers of plain values every table uses.

use crate::document::{Entry, Item, Node, Origin, Sources, Table};
use crate::error::ConfigError;

/// Validation state: the sources for locations and the errors found so far.
pub struct Context<'a> {
    pub sources: &'a Sources,
    pub errors: Vec<ConfigError>,
    /// Each component's index by name, once they are read: every connection, verdict and
    /// reference looks a name up here, in constant time (a scan per lookup made a config
    /// of many components and connections quadratic).
    components: std::collections::HashMap<String, usize>,
    /// The scenario's `[hosts.NAME]`, once read: a kind whose program runs on another
    /// host (an external one) is described there.
    pub hosts: Vec<crate::host_spec::HostSpec>,
}

impl<'a> Context<'a> {
    pub(crate) fn new(sources: &'a Sources) -> Self {
        Context {
            sources,
            errors: Vec::new(),
            components: std::collections::HashMap::new(),
            hosts: Vec::new(),
        }
    }

    /// Indexes the components read, by name.
    pub fn index_components<'n>(&mut self, names: impl Iterator<Item = &'n str>) {
        self.components = names
            .enumerate()
            .map(|(i, name)| (name.to_string(), i))
            .collect();
    }

    /// The index of component `name`.
    pub fn component(&self, name: &str) -> Option<usize> {
        self.components.get(name).copied()
    }

    /// `component.variable` split where a component's name ends: the longest name of a
    /// component read so far that `text` starts with (a system's nested component is
    /// `SuT.mass`, and an FMU's variable may hold dots too), else at the first dot.
    pub fn split_signal<'t>(&self, text: &'t str) -> Option<(&'t str, &'t str)> {
        let known = self
            .components
            .keys()
            .filter(|name| {
                text.len() > name.len() + 1
                    && text.starts_with(name.as_str())
                    && text.as_bytes()[name.len()] == b'.'
            })
            .map(|name| name.len())
            .max();
        match known {
            Some(n) => Some((&text[..n], &text[n + 1..])),
            None => text.split_once('.'),
        }
    }

    pub fn error(&mut self, origin: Origin, key: &str, message: impl Into<String>) {
        let e = self.sources.error(origin, key, message);
        self.errors.push(e);
    }

    /// Reports every key of `table` not in `allowed`.
    pub fn check_keys(&mut self, table: &Table, path: &str, allowed: &[&str]) {
        for entry in &table.entries {
            if !allowed.contains(&entry.key.as_str()) {
                let key = join(path, &entry.key);
                let message = format!(
                    "unknown key; expected one of: {}{}",
                    allowed.join(", "),
                    crate::suggest::did_you_mean(&entry.key, allowed.iter().copied())
                );
                self.error(entry.key_origin, &key, message);
            }
        }
    }

    pub fn table<'t>(&mut self, entry: &'t Entry, key: &str) -> Option<&'t Table> {
        self.table_item(&entry.item, key)
    }

    pub fn table_item<'t>(&mut self, item: &'t Item, key: &str) -> Option<&'t Table> {
        match &item.node {
            Node::Table(t) => Some(t),
            other => {
                let message = format!("must be a table, not {}", other.kind());
                self.error(item.origin, key, message);
                None
            }
        }
    }

    pub fn number(&mut self, item: &Item, key: &str) -> Option<f64> {
        match item.node {
            Node::Float(x) => Some(x),
            Node::Int(i) => Some(i as f64),
            ref other => {
                let message = format!("must be a number, not {}", other.kind());
                self.error(item.origin, key, message);
                None
            }
        }
    }

    pub fn string<'t>(&mut self, item: &'t Item, key: &str) -> Option<&'t str> {
        match &item.node {
            Node::Str(s) => Some(s),
            other => {
                let message = format!("must be a string, not {}", other.kind());
                self.error(item.origin, key, message);
                None
            }
        }
    }

    /// The existing regular file that key `name` of the component table `table` (at
    /// `path`, its entry `entry`) names, relative to the config file that names it; `missing` says
    /// how to give it when the key is absent. Also the key's origin, for later errors.
    pub fn required_file(
        &mut self,
        table: &Table,
        entry: &Entry,
        path: &str,
        name: &str,
        missing: &str,
    ) -> Option<(std::path::PathBuf, Origin)> {
        let key = join(path, name);
        let Some(file) = table.get(name) else {
            self.error(entry.key_origin, &key, missing);
            return None;
        };
        let text = self.string(&file.item, &key)?;
        let dir = self
            .sources
            .path(file.item.origin)
            .and_then(|p| p.parent())
            .unwrap_or(std::path::Path::new("."));
        let file_path = dir.join(text);
        // What it is, told without opening it (a FIFO would block).
        if let Err(e) = cosim::data_file::check(&file_path) {
            self.error(file.item.origin, &key, e.to_string());
            return None;
        }
        Some((file_path, file.item.origin))
    }

    /// An optional word among `choices`: `Some(None)` when absent, `None` when wrong.
    pub fn word<'t>(
        &mut self,
        table: &'t Table,
        key: &str,
        name: &str,
        choices: &[&str],
    ) -> Option<Option<&'t str>> {
        let Some(e) = table.get(name) else {
            return Some(None);
        };
        self.choice(&e.item, key, choices).map(Some)
    }

    /// A word among `choices`.
    pub fn choice<'t>(&mut self, item: &'t Item, key: &str, choices: &[&str]) -> Option<&'t str> {
        let text = self.string(item, key)?;
        if choices.contains(&text) {
            Some(text)
        } else {
            let message = format!("'{text}' is not one of: {}", choices.join(", "));
            self.error(item.origin, key, message);
            None
        }
    }
}

/// The most names a message lists; the rest are counted.
const LISTED_NAMES: usize = 20;

/// `a, b, c` — or the first [`LISTED_NAMES`] and how many more, so that a message about
/// one of thousands of names stays a line.
pub fn listed<'n>(names: impl ExactSizeIterator<Item = &'n str>) -> String {
    let count = names.len();
    let mut text = names.take(LISTED_NAMES).collect::<Vec<_>>().join(", ");
    if count > LISTED_NAMES {
        text.push_str(&format!(", … ({count} in all)"));
    }
    text
}

pub fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}
