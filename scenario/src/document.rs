//! A config document: TOML files merged along their `extends` chain into one tree whose
//! every value remembers the file and place it came from.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use toml::de::{DeTable, DeValue};

use crate::error::{ConfigError, Location};

/// The files a document was read from; an [`Origin`] indexes into them.
#[derive(Debug, Default, Clone)]
pub struct Sources {
    files: Vec<(PathBuf, String)>,
    /// The config files merged so far (canonical paths): a base that two files extend (a
    /// diamond) is merged once.
    merged: Vec<PathBuf>,
    /// The files (their indices) in the order they were laid over each other: a file
    /// after its bases, `--set` overrides last. A later one's value wins.
    laid: Vec<usize>,
    /// Bytes read over every file, bounded by [`MAX_TOTAL_BYTES`].
    total_bytes: u64,
    /// What a reader of the files noted without it being a mistake (an SSP's annotation
    /// the bench does not use), for `check` and the run to say.
    notes: Vec<(Origin, String)>,
    /// Per file, where its lines start: an error's line and column are found in
    /// logarithmic time, not by rescanning the file (100 000 errors in a 4 MB file took a
    /// minute that way).
    lines: Vec<LineIndex>,
}

/// The byte offsets of a text's lines, and how many characters precede every
/// [`CHECKPOINT_BYTES`]-th byte (columns count characters, and a line may be megabytes).
#[derive(Debug, Default, Clone)]
struct LineIndex {
    starts: Vec<usize>,
    checkpoints: Vec<usize>,
}

const CHECKPOINT_BYTES: usize = 256;

/// Whether a byte starts a character (is not a UTF-8 continuation byte).
fn starts_char(b: &u8) -> bool {
    b & 0xC0 != 0x80
}

impl LineIndex {
    fn new(text: &str) -> Self {
        let bytes = text.as_bytes();
        let newlines = bytes.iter().enumerate().filter(|(_, b)| **b == b'\n');
        let starts = std::iter::once(0)
            .chain(newlines.map(|(i, _)| i + 1))
            .collect();
        let mut checkpoints = Vec::with_capacity(bytes.len() / CHECKPOINT_BYTES + 1);
        let mut chars = 0;
        for chunk in bytes.chunks(CHECKPOINT_BYTES) {
            checkpoints.push(chars);
            chars += chunk.iter().filter(|b| starts_char(b)).count();
        }
        // The end of the text, for an offset there.
        checkpoints.push(chars);
        LineIndex {
            starts,
            checkpoints,
        }
    }

    /// Characters before byte `offset`.
    fn chars_before(&self, bytes: &[u8], offset: usize) -> usize {
        let checkpoint = offset / CHECKPOINT_BYTES;
        let from = checkpoint * CHECKPOINT_BYTES;
        self.checkpoints[checkpoint]
            + bytes[from..offset]
                .iter()
                .filter(|b| starts_char(b))
                .count()
    }

    /// 1-based line and column (in characters) of byte `offset`.
    fn locate(&self, text: &str, offset: usize) -> (usize, usize) {
        let line = self.starts.partition_point(|&s| s <= offset).max(1);
        let start = self.starts[line - 1];
        let bytes = text.as_bytes();
        let column = self.chars_before(bytes, offset) - self.chars_before(bytes, start) + 1;
        (line, column)
    }
}

impl Sources {
    /// Where a file comes in the order the files were laid over each other: a file that
    /// extends another comes after it, `--set` after every file.
    pub fn precedence(&self, file: usize) -> usize {
        self.laid
            .iter()
            .position(|f| *f == file)
            .unwrap_or(usize::MAX)
    }

    pub fn location(&self, origin: Origin) -> Option<Location> {
        let (path, text) = self.files.get(origin.file)?;
        let offset = origin.offset.min(text.len());
        let (line, column) = self.lines.get(origin.file)?.locate(text, offset);
        Some(Location {
            file: path.clone(),
            line,
            column,
        })
    }

    pub fn path(&self, origin: Origin) -> Option<&Path> {
        self.files.get(origin.file).map(|(p, _)| p.as_path())
    }

    /// Every file in the order read, with its text (for the config hash).
    pub fn files(&self) -> &[(PathBuf, String)] {
        &self.files
    }

    pub fn error(&self, origin: Origin, key: &str, message: impl Into<String>) -> ConfigError {
        ConfigError::new(self.location(origin), key, message)
    }

    /// Notes something read that is not a mistake but does not take effect.
    pub fn note(&mut self, origin: Origin, message: String) {
        self.notes.push((origin, message));
    }

    /// The notes, each with its place, as [`ConfigError`]s to print.
    pub fn notes(&self) -> Vec<ConfigError> {
        self.notes
            .iter()
            .map(|(origin, message)| self.error(*origin, "", message.clone()))
            .collect()
    }

    /// Adds a file a [`crate::systems::SystemFormat`] read (an SSD, a parameter set) with
    /// its text, laid under what comes after it; returns its index for [`Origin`]s.
    pub fn add_file(&mut self, path: &Path, text: String) -> Result<usize, ConfigError> {
        self.total_bytes += text.len() as u64;
        if self.total_bytes > MAX_TOTAL_BYTES || self.files.len() >= MAX_FILES {
            return Err(ConfigError::new(
                None,
                "",
                format!(
                    "cannot read '{}': a config and its files may hold at most {MAX_FILES} files and {MAX_TOTAL_BYTES} bytes in all",
                    path.display()
                ),
            ));
        }
        let file = self.files.len();
        self.lines.push(LineIndex::new(&text));
        self.files.push((path.to_path_buf(), text));
        self.laid.push(file);
        Ok(file)
    }
}

/// Where a value was written: file index and byte offset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Origin {
    pub file: usize,
    pub offset: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Node {
    Str(String),
    Int(i64),
    Float(f64),
    Bool(bool),
    Array(Vec<Item>),
    Table(Table),
}

impl Node {
    pub fn kind(&self) -> &'static str {
        match self {
            Node::Str(_) => "a string",
            Node::Int(_) => "an integer",
            Node::Float(_) => "a number",
            Node::Bool(_) => "a boolean",
            Node::Array(_) => "an array",
            Node::Table(_) => "a table",
        }
    }
}

/// A value and where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Item {
    pub node: Node,
    pub origin: Origin,
}

/// A table entry: the key, where the key was written, and the value.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    pub key: String,
    pub key_origin: Origin,
    pub item: Item,
}

/// Entries in the order written (bases first).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    pub entries: Vec<Entry>,
}

impl Table {
    pub fn get(&self, key: &str) -> Option<&Entry> {
        self.entries.iter().find(|e| e.key == key)
    }

    /// The value at a dotted key (`run.hosting`, `components."SuT.mass".m`), through
    /// nested tables.
    pub fn lookup(&self, dotted: &str) -> Option<&Item> {
        let parts = split_key(dotted)?;
        let (last, path) = parts.split_last()?;
        let mut table = self;
        for part in path {
            match &table.get(part)?.item.node {
                Node::Table(t) => table = t,
                _ => return None,
            }
        }
        Some(&table.get(last)?.item)
    }

    fn remove(&mut self, key: &str) -> Option<Entry> {
        let i = self.entries.iter().position(|e| e.key == key)?;
        Some(self.entries.remove(i))
    }

    /// Lays `overlay` over `self`: tables merge key by key, the root's `connections` are
    /// added to the base's, any other value is replaced.
    fn merge(&mut self, overlay: Table) {
        self.clear_retyped_components(&overlay);
        self.merge_with(overlay, APPENDED_AT_ROOT);
    }

    /// A component that `overlay` gives another `kind` is another component: the base's
    /// table of it is emptied (in its place, so the components keep their order), and
    /// only the overlay's keys are its keys.
    fn clear_retyped_components(&mut self, overlay: &Table) {
        let Some(Node::Table(top)) = overlay.get(COMPONENTS).map(|e| &e.item.node) else {
            return;
        };
        let Some(base) = self.entries.iter_mut().find(|e| e.key == COMPONENTS) else {
            return;
        };
        let Node::Table(base) = &mut base.item.node else {
            return;
        };
        for component in &top.entries {
            let Node::Table(new) = &component.item.node else {
                continue;
            };
            let Some(old) = base.entries.iter_mut().find(|e| e.key == component.key) else {
                continue;
            };
            let Node::Table(old_table) = &old.item.node else {
                continue;
            };
            if let (Some(new_kind), Some(old_kind)) = (kind_of(new), kind_of(old_table)) {
                if new_kind != old_kind {
                    old.item = Item {
                        node: Node::Table(Table::default()),
                        origin: component.item.origin,
                    };
                    old.key_origin = component.key_origin;
                }
            }
        }
    }

    fn merge_with(&mut self, overlay: Table, appended: &[&str]) {
        // The keys' places, found once: a merge is linear in both tables (a scan per key
        // made a base and a file of 60 000 keys each take half a minute).
        let mut places: HashMap<String, usize> = self
            .entries
            .iter()
            .enumerate()
            .map(|(i, e)| (e.key.clone(), i))
            .collect();
        for entry in overlay.entries {
            let append = appended.contains(&entry.key.as_str());
            match places.get(&entry.key).map(|&i| &mut self.entries[i]) {
                Some(existing) => match (&mut existing.item.node, entry.item.node) {
                    (Node::Table(base), Node::Table(top)) => base.merge_with(top, &[]),
                    (Node::Array(base), Node::Array(top)) if append => base.extend(top),
                    (_, node) => {
                        existing.item = Item {
                            node,
                            origin: entry.item.origin,
                        };
                        existing.key_origin = entry.key_origin;
                    }
                },
                None => {
                    places.insert(entry.key.clone(), self.entries.len());
                    self.entries.push(entry);
                }
            }
        }
    }
}

/// The root table of the components, whose `kind` says whether a file's table of one is
/// laid over its base's or replaces it.
const COMPONENTS: &str = "components";

/// A component table's `kind`, if it names one.
fn kind_of(table: &Table) -> Option<&str> {
    match &table.get("kind")?.item.node {
        Node::Str(kind) => Some(kind),
        _ => None,
    }
}

/// Root arrays that a file adds to its bases' instead of replacing: a variant wires what
/// it adds, the base keeps its own wiring.
const APPENDED_AT_ROOT: &[&str] = &["connections"];

/// A loaded document: the merged root table and its sources.
#[derive(Debug, Clone)]
pub struct Document {
    pub root: Table,
    pub sources: Sources,
    /// The file the user named.
    pub path: PathBuf,
    /// The config's values that the command line replaced, in order: validation checks
    /// them too (a config is not valid because a flag hides its mistake).
    pub replaced: Vec<Replaced>,
}

/// A value of the config laid over by the command line.
#[derive(Debug, Clone, PartialEq)]
pub struct Replaced {
    /// The dotted key (`run.hosting`).
    pub key: String,
    /// The config's value, where it was written.
    pub item: Item,
    /// What replaced it (`--in-process`, `--set #1`).
    pub by: String,
}

const EXTENDS: &str = "extends";
/// The key naming a system description of another tool (an SSP) that a config is laid
/// over, below its `extends` bases.
const SYSTEM: &str = "system";
/// The largest config file read [bytes].
const MAX_CONFIG_BYTES: u64 = 4 << 20;
/// The most a config and all its bases may hold together [bytes], and how many files.
const MAX_TOTAL_BYTES: u64 = 16 << 20;
const MAX_FILES: usize = 512;

impl Document {
    /// Reads `path` and, first, every file its `extends` names (relative to it, in order);
    /// a system description of another tool (`x.ssp`) is read by its format.
    pub fn load(path: &Path) -> Result<Document, ConfigError> {
        let mut sources = Sources::default();
        let root = match read_system_file(path, &mut sources, false)? {
            Some(root) => root,
            None => load_file(path, &mut sources, &mut Vec::new())?,
        };
        Ok(Document {
            root,
            sources,
            path: path.to_path_buf(),
            replaced: Vec::new(),
        })
    }

    /// Reads a document from text; `extends` is resolved against the folder of `name`.
    pub fn parse(name: &Path, text: &str) -> Result<Document, ConfigError> {
        let mut sources = Sources::default();
        let root = parse_file(name, text.to_string(), &mut sources, &mut Vec::new())?;
        Ok(Document {
            root,
            sources,
            path: name.to_path_buf(),
            replaced: Vec::new(),
        })
    }
}

impl Document {
    /// Lays command-line overrides (`components.plant.v_x_kph=30`, values in TOML syntax)
    /// over the merged document; an error points at the override that is wrong.
    /// Lays one setting of the command line over the config, `key` to a TOML `value`,
    /// with `origin` (the flag, `--wait`) as the source errors name.
    /// The components whose table has `key` (`hosting`), in the order written.
    pub fn components_with(&self, key: &str) -> Vec<String> {
        let Some(Node::Table(components)) = self.root.get("components").map(|e| &e.item.node)
        else {
            return Vec::new();
        };
        components
            .entries
            .iter()
            .filter(|c| matches!(&c.item.node, Node::Table(t) if t.get(key).is_some()))
            .map(|c| c.key.clone())
            .collect()
    }

    pub fn apply_setting(
        &mut self,
        origin: &str,
        key: &str,
        value: &str,
    ) -> Result<(), ConfigError> {
        let toml = format!("{key} = {value}\n");
        let overlay = parse_file(Path::new(origin), toml, &mut self.sources, &mut Vec::new())?;
        self.lay_over(key, overlay, origin);
        Ok(())
    }

    /// Merges a command line's `overlay` (which sets `key`), remembering the value it
    /// replaces.
    fn lay_over(&mut self, key: &str, overlay: Table, by: &str) {
        if let Some(item) = self.root.lookup(key) {
            self.replaced.push(Replaced {
                key: key.to_string(),
                item: item.clone(),
                by: by.to_string(),
            });
        }
        self.root.merge(overlay);
    }

    pub fn apply_overrides(&mut self, overrides: &[String]) -> Result<(), ConfigError> {
        for (i, text) in overrides.iter().enumerate() {
            let name = PathBuf::from(format!("--set #{}", i + 1));
            let Some((key, value)) = text.split_once('=') else {
                return Err(ConfigError::new(
                    None,
                    "",
                    format!("--set '{text}' is not of the form key=value"),
                ));
            };
            let key = key.trim();
            if split_key(key).is_none() {
                return Err(ConfigError::new(
                    None,
                    "",
                    format!("--set '{text}': '{key}' is not a dotted key"),
                ));
            }
            let toml = format!("{key} = {}\n", value.trim());
            let overlay = parse_file(&name, toml, &mut self.sources, &mut Vec::new())?;
            self.lay_over(key, overlay, &name.to_string_lossy());
        }
        Ok(())
    }
}

/// The parts of a dotted key as TOML writes them: bare parts of letters, digits, `_` and
/// `-`, or quoted ones (`"y[1]"`, `"SuT.mass"`) holding anything but a quote; `None` if
/// it is not such a key.
pub fn split_key(key: &str) -> Option<Vec<String>> {
    let mut parts = Vec::new();
    let mut rest = key;
    loop {
        let (part, after) = match rest.strip_prefix('"') {
            Some(quoted) => {
                let end = quoted.find('"')?;
                (&quoted[..end], &quoted[end + 1..])
            }
            None => {
                let end = rest.find('.').unwrap_or(rest.len());
                let bare = &rest[..end];
                let valid = !bare.is_empty()
                    && bare
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
                if !valid {
                    return None;
                }
                (bare, &rest[end..])
            }
        };
        parts.push(part.to_string());
        match after.strip_prefix('.') {
            Some(next) => rest = next,
            None if after.is_empty() => return Some(parts),
            None => return None,
        }
    }
}

fn load_file(
    path: &Path,
    sources: &mut Sources,
    chain: &mut Vec<PathBuf>,
) -> Result<Table, ConfigError> {
    let cannot = |why: String| {
        ConfigError::new(
            None,
            "",
            format!("cannot read config file '{}': {why}", path.display()),
        )
    };
    // A config is a small regular text file: not a device, a FIFO or a folder that would
    // block or never end (told without opening it), and read bounded.
    let too_many = || {
        cannot(format!(
            "a config and its bases may hold at most {MAX_FILES} files and {MAX_TOTAL_BYTES} bytes in all"
        ))
    };
    let length = cosim::data_file::check(path).map_err(|e| cannot(e.reason()))?;
    if sources.total_bytes + length > MAX_TOTAL_BYTES || sources.files.len() >= MAX_FILES {
        return Err(too_many());
    }
    let text =
        cosim::data_file::read_text(path, MAX_CONFIG_BYTES).map_err(|e| cannot(e.reason()))?;
    sources.total_bytes += text.len() as u64;
    if sources.total_bytes > MAX_TOTAL_BYTES {
        return Err(too_many());
    }
    parse_file(path, text, sources, chain)
}

fn parse_file(
    path: &Path,
    text: String,
    sources: &mut Sources,
    chain: &mut Vec<PathBuf>,
) -> Result<Table, ConfigError> {
    let canonical = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
    if chain.contains(&canonical) {
        return Err(ConfigError::new(
            None,
            EXTENDS,
            format!(
                "'{}' extends itself (through {})",
                path.display(),
                chain_text(chain)
            ),
        ));
    }
    let file = sources.files.len();
    sources.lines.push(LineIndex::new(&text));
    sources.files.push((path.to_path_buf(), text));
    let text = &sources.files[file].1;
    let parsed = DeTable::parse(text).map_err(|e| {
        let origin = Origin {
            file,
            offset: e.span().map_or(0, |s| s.start),
        };
        sources.error(origin, "", format!("invalid TOML: {}", e.message()))
    })?;
    let mut table = convert_table(parsed.get_ref(), file, sources)?;
    let mut merged = Table::default();
    if let Some(system) = table.remove(SYSTEM) {
        let dir = path.parent().unwrap_or(Path::new("."));
        merged.merge(read_system(&system, dir, sources)?);
    }
    if let Some(extends) = table.remove(EXTENDS) {
        chain.push(canonical.clone());
        let dir = path.parent().unwrap_or(Path::new("."));
        for (base, origin) in extends_list(&extends, sources)? {
            let base_path = dir.join(&base);
            if let Err(e) = cosim::data_file::check(&base_path) {
                return Err(sources.error(
                    origin,
                    EXTENDS,
                    format!("base config '{}' {}", base_path.display(), e.reason()),
                ));
            }
            // A base reached twice (two bases extending a common one) is merged once:
            // merging it again would only repeat what it says.
            let canonical_base = base_path
                .canonicalize()
                .unwrap_or_else(|_| base_path.clone());
            if sources.merged.contains(&canonical_base) && !chain.contains(&canonical_base) {
                continue;
            }
            merged.merge(load_file(&base_path, sources, chain)?);
        }
        chain.pop();
    }
    merged.merge(table);
    sources.merged.push(canonical);
    sources.laid.push(file);
    Ok(merged)
}

/// The system description `system = "x.ssp"` names (relative to the config's folder), as
/// its format reads it.
fn read_system(entry: &Entry, dir: &Path, sources: &mut Sources) -> Result<Table, ConfigError> {
    let Node::Str(name) = &entry.item.node else {
        return Err(sources.error(
            entry.item.origin,
            SYSTEM,
            "must be the file name of a system description (an SSP)",
        ));
    };
    let path = dir.join(name);
    let at_key = |sources: &Sources, mut e: ConfigError| {
        if e.location.is_none() {
            e.location = sources.location(entry.item.origin);
            e.key = SYSTEM.to_string();
        }
        e
    };
    match read_system_file(&path, sources, true) {
        Ok(Some(table)) => Ok(table),
        Ok(None) => Err(sources.error(
            entry.item.origin,
            SYSTEM,
            format!("'{name}': this build reads no system descriptions"),
        )),
        Err(e) => Err(at_key(sources, e)),
    }
}

/// Reads a system description of another tool at `path`: `Ok(None)` when no format
/// claims it (with `required`, an error saying which formats there are instead). The
/// reader is [`crate::systems`]'s, installed when a format is registered: the document
/// names no format.
pub type SystemReader =
    fn(path: &Path, sources: &mut Sources, required: bool) -> Result<Option<Table>, ConfigError>;

static SYSTEM_READER: std::sync::RwLock<Option<SystemReader>> = std::sync::RwLock::new(None);

pub(crate) fn install_system_reader(reader: SystemReader) {
    *SYSTEM_READER.write().unwrap_or_else(|e| e.into_inner()) = Some(reader);
}

fn read_system_file(
    path: &Path,
    sources: &mut Sources,
    required: bool,
) -> Result<Option<Table>, ConfigError> {
    let reader = *SYSTEM_READER.read().unwrap_or_else(|e| e.into_inner());
    match reader {
        Some(read) => read(path, sources, required),
        None => Ok(None),
    }
}

fn chain_text(chain: &[PathBuf]) -> String {
    chain
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(" -> ")
}

fn extends_list(entry: &Entry, sources: &Sources) -> Result<Vec<(String, Origin)>, ConfigError> {
    let wrong = |origin| {
        sources.error(
            origin,
            EXTENDS,
            "must be a file name or an array of file names",
        )
    };
    match &entry.item.node {
        Node::Str(s) => Ok(vec![(s.clone(), entry.item.origin)]),
        Node::Array(items) => items
            .iter()
            .map(|item| match &item.node {
                Node::Str(s) => Ok((s.clone(), item.origin)),
                _ => Err(wrong(item.origin)),
            })
            .collect(),
        _ => Err(wrong(entry.item.origin)),
    }
}

fn convert_table(
    table: &DeTable<'_>,
    file: usize,
    sources: &Sources,
) -> Result<Table, ConfigError> {
    let mut entries = Vec::with_capacity(table.len());
    for (key, value) in table.iter() {
        let key_origin = Origin {
            file,
            offset: key.span().start,
        };
        entries.push(Entry {
            key: key.get_ref().to_string(),
            key_origin,
            item: convert_value(value.get_ref(), value.span().start, file, sources)?,
        });
    }
    Ok(Table { entries })
}

fn convert_value(
    value: &DeValue<'_>,
    offset: usize,
    file: usize,
    sources: &Sources,
) -> Result<Item, ConfigError> {
    let origin = Origin { file, offset };
    let node = match value {
        DeValue::String(s) => Node::Str(s.to_string()),
        DeValue::Integer(i) => {
            Node::Int(i64::from_str_radix(i.as_str(), i.radix()).map_err(|_| {
                sources.error(origin, "", format!("integer {i} does not fit in 64 bits"))
            })?)
        }
        DeValue::Float(x) => Node::Float(parse_float(x.as_str()).ok_or_else(|| {
            sources.error(origin, "", format!("'{}' is not a number", x.as_str()))
        })?),
        DeValue::Boolean(b) => Node::Bool(*b),
        DeValue::Datetime(_) => {
            return Err(sources.error(origin, "", "dates and times are not config values"))
        }
        DeValue::Array(items) => Node::Array(
            items
                .iter()
                .map(|item| convert_value(item.get_ref(), item.span().start, file, sources))
                .collect::<Result<_, _>>()?,
        ),
        DeValue::Table(t) => Node::Table(convert_table(t, file, sources)?),
    };
    Ok(Item { node, origin })
}

fn parse_float(text: &str) -> Option<f64> {
    let clean: String = text.chars().filter(|c| *c != '_').collect();
    match clean.as_str() {
        "inf" | "+inf" => Some(f64::INFINITY),
        "-inf" => Some(f64::NEG_INFINITY),
        "nan" | "+nan" | "-nan" => Some(f64::NAN),
        other => other.parse().ok(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locations_are_one_based() {
        let doc = Document::parse(Path::new("x.toml"), "a = 1\n[t]\nb = 'x'\n").unwrap();
        let t = doc.root.get("t").unwrap();
        let Node::Table(t) = &t.item.node else {
            panic!()
        };
        let b = t.get("b").unwrap();
        let at = doc.sources.location(b.key_origin).unwrap();
        assert_eq!((at.line, at.column), (3, 1));
    }

    #[test]
    fn locations_are_those_of_a_count_from_the_start() {
        let text = "a = 1\n\nb = \"é€😀\" # x\n".repeat(40) + &"x".repeat(700) + "é\nz\n";
        let index = LineIndex::new(&text);
        for offset in (0..=text.len()).filter(|&o| text.is_char_boundary(o)) {
            let before = &text[..offset];
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            assert_eq!(
                index.locate(&text, offset),
                (line, column),
                "offset {offset}"
            );
        }
        let exact = "y".repeat(2 * CHECKPOINT_BYTES);
        assert_eq!(
            LineIndex::new(&exact).locate(&exact, exact.len()),
            (1, exact.len() + 1)
        );
    }

    #[test]
    fn another_kind_replaces_the_component_s_table() {
        let dir = std::env::temp_dir().join(format!("simbench-doc-kind-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let base = "[components.a]\nkind = 'x'\np = 1\n[components.b]\nkind = 'y'\nq = 2\n";
        std::fs::write(dir.join("base.toml"), base).unwrap();
        let top = "extends = 'base.toml'\n[components.a]\nkind = 'z'\nr = 3\n[components.b]\nkind = 'y'\ns = 4\n";
        let doc = Document::parse(&dir.join("top.toml"), top).unwrap();
        let keys = |c: &str| -> Vec<String> {
            match &doc.root.lookup(&format!("components.{c}")).unwrap().node {
                Node::Table(t) => t.entries.iter().map(|e| e.key.clone()).collect(),
                other => panic!("{other:?}"),
            }
        };
        // Another kind: only the new table's keys; the same kind: merged.
        assert_eq!(keys("a"), ["kind", "r"]);
        assert_eq!(keys("b"), ["kind", "q", "s"]);
        let Node::Table(components) = &doc.root.lookup("components").unwrap().node else {
            panic!()
        };
        let order: Vec<&str> = components.entries.iter().map(|e| e.key.as_str()).collect();
        assert_eq!(order, ["a", "b"], "the components keep their order");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn overlay_replaces_values_and_merges_tables() {
        let dir = std::env::temp_dir().join(format!("doc-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let base = "x = 1\nconnections = ['a']\n[t]\na = 1\nb = 2\n";
        std::fs::write(dir.join("base.toml"), base).unwrap();
        let top = "extends = 'base.toml'\nx = 2\nconnections = ['b']\n[t]\nb = 3\n";
        std::fs::write(dir.join("top.toml"), top).unwrap();
        let doc = Document::load(&dir.join("top.toml")).unwrap();
        assert_eq!(doc.root.get("x").unwrap().item.node, Node::Int(2));
        let Node::Table(t) = &doc.root.get("t").unwrap().item.node else {
            panic!()
        };
        assert_eq!(t.get("a").unwrap().item.node, Node::Int(1));
        assert_eq!(t.get("b").unwrap().item.node, Node::Int(3));
        let Node::Array(wires) = &doc.root.get("connections").unwrap().item.node else {
            panic!()
        };
        assert_eq!(wires.len(), 2, "connections add up");
        std::fs::write(dir.join("loop.toml"), "extends = 'loop.toml'\n").unwrap();
        let err = Document::load(&dir.join("loop.toml")).unwrap_err();
        assert!(err.message.contains("extends itself"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
