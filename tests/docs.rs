//! The documents in `docs/` against the code, where a machine can check them:
//!
//! * `docs/MODELS.md` holds, for every component kind, the table of its variables between
//!   `<!-- BEGIN describe KIND -->` and `<!-- END describe KIND -->`. The table is generated
//!   from what the real binary prints for `orchestrator describe KIND`; the test regenerates
//!   it and compares it with the document. After changing a model description, run
//!
//!       SIMBENCH_UPDATE_DOCS=1 cargo test --release --test docs
//!
//!   which rewrites the tables in place (only the text between the markers), then review
//!   the diff and the prose around the table.
//! * `docs/SCENARIOS.md` names every file under `configs/` (as `configs/<path>`), and every
//!   `configs/….toml` or `….csv` path it names exists.
//! * `docs/PROTOCOL.md` gives the sample layouts byte by byte: its tables (after
//!   `<!-- layout NAME size=… align=… type=… -->`) must equal the Rust layouts of
//!   `transport::samples` field by field, and it names the protocol version.
//! * `README.md` links every page of `docs/` it hands the reader on to, and keeps the test
//!   command `.ci/run` runs; every relative link of the README and of `docs/` names a file
//!   that exists and, after `#`, a heading of it (GitHub's anchors).
//! * Nothing points outside the repository (`../shared`).
//!
//! Only `describe` is run: the test takes milliseconds.

mod common;

use std::path::{Path, PathBuf};

use common::{orchestrator, repo, succeed};

/// Set to rewrite the generated tables of `docs/MODELS.md` instead of failing on them.
const UPDATE_VARIABLE: &str = "SIMBENCH_UPDATE_DOCS";
const REGENERATE: &str = "SIMBENCH_UPDATE_DOCS=1 cargo test --release --test docs";
const MODELS: &str = "docs/MODELS.md";
const SCENARIOS: &str = "docs/SCENARIOS.md";

/// One component kind as `orchestrator describe KIND` prints it.
struct Kind {
    name: String,
    role: String,
    timing: String,
    summary: String,
    variables: Vec<Row>,
}

/// One variable as `describe` prints it: every field as text, as printed.
struct Row {
    name: String,
    causality: String,
    ty: String,
    unit: String,
    /// `required`, `optional` (no default, may stay unset), `-` (not settable) or the value.
    default: String,
    /// The description, with the alias note `describe` appends.
    description: String,
    /// `LOW to HIGH` (SI), or empty.
    range: String,
}

/// The columns of a generated table: header and cell. A new field of the description (a
/// plausible range, say) is one more `Row` field, filled by `parse_row`, and one more
/// entry here; the documents then follow with one regeneration.
type Cell = fn(&Row) -> String;
const COLUMNS: &[(&str, Cell)] = &[
    ("variable", |r| code(&r.name)),
    ("causality", |r| r.causality.clone()),
    ("type", |r| r.ty.clone()),
    ("unit", |r| code(&r.unit)),
    ("default", |r| default_cell(&r.default)),
    ("plausible range", |r| r.range.clone()),
    ("description", |r| escape(&r.description)),
];

fn code(text: &str) -> String {
    format!("`{text}`")
}

fn default_cell(default: &str) -> String {
    match default {
        "required" | "optional" => default.to_string(),
        "-" => "–".to_string(),
        value => code(value),
    }
}

/// Plain text safe in a Markdown table cell on GitHub.
fn escape(text: &str) -> String {
    text.replace('|', "\\|")
        .replace('*', "\\*")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn stdout_of(args: &[&str]) -> String {
    let output = succeed(orchestrator().args(args));
    String::from_utf8(output.stdout).expect("describe prints UTF-8")
}

/// One kind as `describe KIND --json` prints it.
fn parse_kind(name: &str, text: &str) -> Kind {
    let json: serde_json::Value = serde_json::from_str(text)
        .unwrap_or_else(|e| panic!("describe {name} --json is not JSON: {e}"));
    let field = |v: &serde_json::Value, key: &str| v[key].as_str().unwrap_or_default().to_string();
    let variables = json["variables"]
        .as_array()
        .unwrap_or_else(|| panic!("describe {name} --json has no variables"))
        .iter()
        .map(|v| {
            let alias = match v["alias"]["name"].as_str() {
                Some(a) => format!(" (alias {a}, x{})", v["alias"]["factor"]),
                None => String::new(),
            };
            let range = match v["range"].as_array() {
                Some(r) if r.len() == 2 => format!("{} to {}", r[0], r[1]),
                _ => String::new(),
            };
            Row {
                name: field(v, "name"),
                causality: match v["tunable"].as_bool() {
                    Some(true) => format!("tunable {}", field(v, "causality")),
                    _ => field(v, "causality"),
                },
                ty: field(v, "type"),
                unit: field(v, "unit"),
                default: field(v, "default"),
                description: format!("{}{alias}", field(v, "description")),
                range,
            }
        })
        .collect();
    Kind {
        name: name.into(),
        role: field(&json, "role"),
        timing: field(&json, "timing"),
        summary: field(&json, "summary"),
        variables,
    }
}

/// Every kind the binary knows, described by the binary.
fn kinds() -> Vec<Kind> {
    let listing: serde_json::Value =
        serde_json::from_str(&stdout_of(&["describe", "--json"])).expect("describe --json");
    let names: Vec<String> = listing
        .as_array()
        .expect("a list of kinds")
        .iter()
        .filter_map(|k| k["kind"].as_str().map(str::to_string))
        .collect();
    assert!(names.len() >= 11, "describe lists too few kinds: {names:?}");
    names
        .iter()
        .map(|name| parse_kind(name, &stdout_of(&["describe", name, "--json"])))
        .collect()
}

fn begin_marker(kind: &str) -> String {
    format!("<!-- BEGIN describe {kind} -->")
}

fn end_marker(kind: &str) -> String {
    format!("<!-- END describe {kind} -->")
}

/// What goes between the markers of `kind`.
fn table(kind: &Kind) -> String {
    let mut text = format!(
        "\n<!-- generated from `orchestrator describe {}` by tests/docs.rs; edit the model description, then run {REGENERATE} -->\n\n",
        kind.name
    );
    text.push_str(&format!(
        "`{}` ({}, {}): {}\n\n",
        kind.name,
        kind.role,
        kind.timing,
        escape(&kind.summary)
    ));
    let headers: Vec<&str> = COLUMNS.iter().map(|(h, _)| *h).collect();
    text.push_str(&format!("| {} |\n", headers.join(" | ")));
    text.push_str(&format!("|{}\n", "---|".repeat(COLUMNS.len())));
    for row in &kind.variables {
        let cells: Vec<String> = COLUMNS.iter().map(|(_, cell)| cell(row)).collect();
        text.push_str(&format!("| {} |\n", cells.join(" | ")));
    }
    text.push('\n');
    text
}

/// The text between the markers of `kind` in `document`: `Ok((start, end))` byte offsets,
/// or why there is none.
fn block(document: &str, kind: &str) -> Result<(usize, usize), String> {
    let (begin, end) = (begin_marker(kind), end_marker(kind));
    let starts: Vec<usize> = document.match_indices(&begin).map(|(i, _)| i).collect();
    match starts.as_slice() {
        [] => Err(format!(
            "{MODELS} has no table for kind '{kind}': write its section, put the lines\n    {begin}\n    {end}\nwhere the table belongs, then run {REGENERATE}"
        )),
        [start] => {
            let inner = start + begin.len();
            match document[inner..].find(&end) {
                Some(length) => Ok((inner, inner + length)),
                None => Err(format!("{MODELS}: '{begin}' has no '{end}' after it")),
            }
        }
        _ => Err(format!("{MODELS}: '{begin}' appears {} times", starts.len())),
    }
}

fn read(relative: &str) -> String {
    let path = repo().join(relative);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The first line where two texts differ, for the failure message.
fn first_difference(expected: &str, actual: &str) -> String {
    let (mut e, mut a) = (expected.lines(), actual.lines());
    for line in 1.. {
        match (e.next(), a.next()) {
            (None, None) => break,
            (x, y) if x == y => continue,
            (x, y) => {
                return format!(
                    "line {line} of the table:\n      describe: {}\n      document: {}",
                    x.unwrap_or("(nothing)"),
                    y.unwrap_or("(nothing)")
                )
            }
        }
    }
    "whitespace only".into()
}

#[test]
fn models_md_holds_every_kind_as_describe_prints_it() {
    let kinds = kinds();
    let mut document = read(MODELS);
    let update = std::env::var_os(UPDATE_VARIABLE).is_some();
    let mut problems = Vec::new();
    for kind in &kinds {
        let (start, end) = match block(&document, &kind.name) {
            Ok(found) => found,
            Err(problem) => {
                problems.push(problem);
                continue;
            }
        };
        let expected = table(kind);
        if document[start..end] == expected {
            continue;
        }
        if update {
            document.replace_range(start..end, &expected);
        } else {
            problems.push(format!(
                "the table of '{}' in {MODELS} differs from `orchestrator describe {}` ({})",
                kind.name,
                kind.name,
                first_difference(&expected, &document[start..end])
            ));
        }
    }
    // A table of a kind that no longer exists.
    let known: Vec<&str> = kinds.iter().map(|k| k.name.as_str()).collect();
    for (i, _) in document.match_indices("<!-- BEGIN describe ") {
        let rest = &document[i + "<!-- BEGIN describe ".len()..];
        let name = rest.split_whitespace().next().unwrap_or_default();
        if !known.contains(&name) {
            problems.push(format!(
                "{MODELS} has a table for '{name}', which `orchestrator describe` does not list"
            ));
        }
    }
    if update {
        std::fs::write(repo().join(MODELS), &document).expect("write docs/MODELS.md");
    }
    let hint = if update {
        String::new()
    } else {
        format!("\nTo regenerate the tables: {REGENERATE}")
    };
    assert!(problems.is_empty(), "{}{hint}", problems.join("\n"));
    // What the tables guarantee, said once more without them: every variable of every kind
    // is in the document with its unit.
    for kind in &kinds {
        for v in &kind.variables {
            let cell = format!(
                "| {} | {} | {} | {} |",
                code(&v.name),
                v.causality,
                v.ty,
                code(&v.unit)
            );
            assert!(
                document.contains(&cell),
                "{MODELS} does not list {}.{} with unit {}",
                kind.name,
                v.name,
                v.unit
            );
        }
    }
}

/// Every file under `dir`, as paths relative to `root`, sorted.
fn files_under(root: &Path, dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            found.extend(files_under(root, &path));
        } else {
            found.push(path.strip_prefix(root).expect("under root").to_path_buf());
        }
    }
    found.sort();
    found
}

/// The `configs/…` paths a document names that end in `.toml` or `.csv`.
fn named_config_paths(document: &str) -> Vec<String> {
    let allowed = |c: char| c.is_ascii_alphanumeric() || "_./-".contains(c);
    document
        .match_indices("configs/")
        .map(|(i, _)| {
            let rest = &document[i..];
            let end = rest.find(|c| !allowed(c)).unwrap_or(rest.len());
            rest[..end].trim_end_matches('.').to_string()
        })
        .filter(|p| p.ends_with(".toml") || p.ends_with(".csv"))
        .collect()
}

#[test]
fn scenarios_md_names_every_config_and_only_configs_that_exist() {
    let document = read(SCENARIOS);
    let root = repo();
    let shipped: Vec<String> = files_under(&root, &root.join("configs"))
        .iter()
        .map(|p| p.to_string_lossy().replace('\\', "/"))
        .collect();
    assert!(shipped.len() > 40, "configs/ looks empty: {shipped:?}");
    let missing: Vec<&String> = shipped.iter().filter(|p| !document.contains(*p)).collect();
    assert!(
        missing.is_empty(),
        "{SCENARIOS} does not name these shipped files (write each as configs/<path>): {missing:?}"
    );
    let stale: Vec<String> = named_config_paths(&document)
        .into_iter()
        .filter(|p| !root.join(p).is_file())
        .collect();
    assert!(
        stale.is_empty(),
        "{SCENARIOS} names files that do not exist: {stale:?}"
    );
}

/// The pages of `docs/` the README hands the reader on to.
const PAGES: &[&str] = &[
    MODELS,
    SCENARIOS,
    PROTOCOL,
    "docs/CLI.md",
    "docs/CONFIG.md",
    "docs/COMPONENTS.md",
    "docs/RESULTS.md",
    "docs/STUDIES.md",
    "docs/HOSTING.md",
    "docs/REALTIME.md",
    "docs/FAULTS.md",
];

#[test]
fn the_documents_live_in_the_repository() {
    let readme = read("README.md");
    for link in PAGES {
        assert!(
            readme.contains(&format!("]({link}")),
            "README.md does not link {link}"
        );
    }
    let mut documents = vec!["README.md".to_string()];
    documents.extend(markdown_files_in("docs"));
    for file in PAGES {
        assert!(
            documents.iter().any(|d| d == file),
            "{file} is not in docs/"
        );
    }
    for file in &documents {
        let text = read(file);
        assert!(
            !text.contains("../shared") && !text.contains("/work/"),
            "{file} points outside the repository"
        );
    }
}

/// The test command `.ci/run` runs is the one the README gives a newcomer.
#[test]
fn readme_gives_the_test_command_ci_runs() {
    let ci = read(".ci/run");
    let command = ci
        .lines()
        .map(str::trim)
        .find(|l| l.starts_with("cargo test"))
        .expect(".ci/run runs cargo test");
    let readme = read("README.md");
    assert!(
        readme.lines().any(|l| l.trim() == command),
        "README.md does not give the test command .ci/run runs, '{command}', on a line of its own"
    );
}

/// The `.md` files of a folder of the repository, as relative paths, sorted.
fn markdown_files_in(dir: &str) -> Vec<String> {
    let root = repo();
    files_under(&root, &root.join(dir))
        .iter()
        .map(|p| p.to_string_lossy().replace('\\', "/"))
        .filter(|p| p.ends_with(".md"))
        .collect()
}

/// The anchors GitHub gives the headings of a Markdown text: lower case, letters, digits,
/// `-` and `_` kept, spaces made `-`, the rest dropped; a repeated one gets `-1`, `-2`, ….
/// Lines in fenced code blocks are not headings.
fn anchors(text: &str) -> Vec<String> {
    let mut found: Vec<String> = Vec::new();
    let mut seen: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced || !line.starts_with('#') {
            continue;
        }
        let title = line.trim_start_matches('#');
        if !title.starts_with(' ') {
            continue;
        }
        let slug: String = title
            .trim()
            .to_lowercase()
            .chars()
            .filter_map(|c| match c {
                ' ' => Some('-'),
                c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
                _ => None,
            })
            .collect();
        let repeats = seen.entry(slug.clone()).or_insert(0);
        found.push(if *repeats == 0 {
            slug
        } else {
            format!("{slug}-{repeats}")
        });
        *repeats += 1;
    }
    found
}

/// The targets of the inline links `[text](target)` of a Markdown text, outside code.
fn link_targets(text: &str) -> Vec<String> {
    let mut targets = Vec::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        for (i, _) in line.match_indices("](") {
            let rest = &line[i + 2..];
            if let Some(end) = rest.find(')') {
                targets.push(rest[..end].to_string());
            }
        }
    }
    targets
}

#[test]
fn every_relative_link_names_a_file_and_heading_that_exist() {
    let mut documents = vec!["README.md".to_string()];
    documents.extend(markdown_files_in("docs"));
    let mut problems = Vec::new();
    for file in &documents {
        let text = read(file);
        let folder = Path::new(file).parent().unwrap_or(Path::new(""));
        for target in link_targets(&text) {
            if target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            let (path, anchor) = match target.split_once('#') {
                Some((path, anchor)) => (path, Some(anchor)),
                None => (target.as_str(), None),
            };
            let linked = if path.is_empty() {
                PathBuf::from(file)
            } else {
                folder.join(path)
            };
            let full = repo().join(&linked);
            if !full.exists() {
                problems.push(format!("{file}: ({target}): no such file"));
                continue;
            }
            if let Some(anchor) = anchor {
                let linked_text = std::fs::read_to_string(&full).unwrap_or_default();
                if !anchors(&linked_text).iter().any(|a| a == anchor) {
                    problems.push(format!(
                        "{file}: ({target}): {} has no heading with anchor '#{anchor}'",
                        linked.display()
                    ));
                }
            }
        }
    }
    assert!(
        problems.is_empty(),
        "broken links:\n{}",
        problems.join("\n")
    );
}

/// One field of a layout as `docs/PROTOCOL.md` gives it.
#[derive(Debug, PartialEq)]
struct FieldRow {
    offset: usize,
    size: usize,
    name: String,
}

/// The table after `<!-- layout NAME size=… align=… type=… -->`: the marker's numbers
/// and type name, and the rows.
fn layout_table(document: &str, name: &str) -> (usize, usize, String, Vec<FieldRow>) {
    let marker = format!("<!-- layout {name} ");
    let start = document
        .find(&marker)
        .unwrap_or_else(|| panic!("{PROTOCOL} has no '{marker}…-->' before the table of {name}"));
    let rest = &document[start + marker.len()..];
    let (attributes, table) = rest.split_once("-->").expect("the marker ends");
    let attribute = |key: &str| -> String {
        attributes
            .split_whitespace()
            .find_map(|a| a.strip_prefix(&format!("{key}=")))
            .unwrap_or_else(|| panic!("{PROTOCOL}: the marker of {name} has no {key}="))
            .to_string()
    };
    let number = |key: &str| -> usize { attribute(key).parse().expect("a number") };
    let rows = table
        .lines()
        .skip_while(|l| l.trim().is_empty())
        .take_while(|l| l.starts_with('|'))
        .skip(2)
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            FieldRow {
                offset: cells[1]
                    .parse()
                    .unwrap_or_else(|_| panic!("{name}: offset in '{l}'")),
                size: cells[2]
                    .parse()
                    .unwrap_or_else(|_| panic!("{name}: size in '{l}'")),
                name: cells[3].trim_matches('`').to_string(),
            }
        })
        .collect();
    (number("size"), number("align"), attribute("type"), rows)
}

/// `(field, offset, size)` of a Rust layout.
macro_rules! fields {
    ($ty:ty, $value:expr, [$($field:ident),* $(,)?]) => {{
        let v: $ty = $value;
        vec![$(FieldRow {
            offset: std::mem::offset_of!($ty, $field),
            size: std::mem::size_of_val(&v.$field),
            name: stringify!($field).to_string(),
        }),*]
    }};
}

const PROTOCOL: &str = "docs/PROTOCOL.md";

#[test]
fn protocol_md_layouts_equal_the_rust_layouts() {
    use transport::samples::{Clock, OutputHeader, StatusReport, MAX_MESSAGE_BYTES};
    let document = read(PROTOCOL);
    let samples = read("transport/src/samples.rs");
    let clock = Clock {
        alive: 0,
        step: 0,
        time: 0.0,
        step_size: 0.0,
        op: 0,
        continuous: 0,
        crc: 0,
        reserved: 0,
    };
    let status = StatusReport {
        alive: 0,
        fingerprint: 0,
        step: 0,
        pid: 0,
        kind: 0,
        message_len: 0,
        crc: 0,
        message: [0; MAX_MESSAGE_BYTES],
    };
    let layouts = [
        (
            "OutputHeader",
            std::mem::size_of::<OutputHeader>(),
            std::mem::align_of::<OutputHeader>(),
            fields!(
                OutputHeader,
                OutputHeader::default(),
                [instant, time, alive, compute_ns, stage, count, crc, reserved]
            ),
        ),
        (
            "Clock",
            std::mem::size_of::<Clock>(),
            std::mem::align_of::<Clock>(),
            fields!(
                Clock,
                clock,
                [alive, step, time, step_size, op, continuous, crc, reserved]
            ),
        ),
        (
            "StatusReport",
            std::mem::size_of::<StatusReport>(),
            std::mem::align_of::<StatusReport>(),
            fields!(
                StatusReport,
                status,
                [
                    alive,
                    fingerprint,
                    step,
                    pid,
                    kind,
                    message_len,
                    crc,
                    message
                ]
            ),
        ),
    ];
    for (name, size, align, fields) in layouts {
        let (doc_size, doc_align, type_name, rows) = layout_table(&document, name);
        assert_eq!(
            (doc_size, doc_align),
            (size, align),
            "{PROTOCOL}: size and alignment of {name}"
        );
        assert_eq!(
            rows, fields,
            "{PROTOCOL}: the fields of {name} (offset, size, name, in order)"
        );
        // The type name iceoryx2 sees is the one the Rust type declares.
        let declared = format!("#[type_name(\"{type_name}\")]\npub struct {name}");
        assert!(
            samples.contains(&declared),
            "{PROTOCOL}: {name} is not '{type_name}' in transport/src/samples.rs"
        );
    }
    let version = format!("**Version {}.**", transport::samples::PROTOCOL_VERSION);
    assert!(
        document.contains(&version),
        "{PROTOCOL} does not say {version}"
    );
    let changelog = format!("\n| {} | ", transport::samples::PROTOCOL_VERSION);
    assert!(
        document.contains(&changelog),
        "{PROTOCOL}: no changelog entry for this version"
    );
}
