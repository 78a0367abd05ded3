//! A recorded CSV: a time column and named columns with their units in the header
//! (`time [s],plant.beta [rad],…`, as a run's `log.csv` writes them), read once, bounded,
//! the chosen columns converted to SI. Every malformed line is reported with the file and
//! line.

use std::path::Path;

use cosim::data_file::{self, excerpt};
use cosim::units;
use sha2::{Digest, Sha256};

/// The largest file a replay reads (256 MiB).
pub const MAX_RECORDING_BYTES: u64 = 256 << 20;
/// The most errors reported for one file before the rest are summed up.
const MAX_ERRORS: usize = 10;

/// One column of a recording, SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// As the header names it, without the unit (`plant.beta`).
    pub name: String,
    /// The SI unit its values were converted to.
    pub unit: String,
    pub values: Vec<f64>,
}

/// The chosen columns of a CSV file.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Strictly increasing [s].
    pub times: Vec<f64>,
    /// In the order asked for.
    pub columns: Vec<Column>,
    /// SHA-256 of the file's bytes, hex.
    pub digest: String,
}

/// `name [unit]` → (`name`, `unit`); a cell without a unit gives `None`.
pub fn split_header(cell: &str) -> (String, Option<String>) {
    let cell = cell.trim();
    match cell.rsplit_once(" [") {
        Some((name, unit)) if unit.ends_with(']') => (
            name.trim().to_string(),
            Some(unit.trim_end_matches(']').trim().to_string()),
        ),
        _ => (cell.to_string(), None),
    }
}

/// One mistake of a recording, with where it is: the file (as the caller names it) and
/// the line.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// The file cannot be read as a data file (missing, not regular, too big).
    #[error("{0}")]
    File(#[from] data_file::DataFileError),
    #[error("{file}:{line}: {problem}")]
    At {
        file: String,
        line: usize,
        problem: LineProblem,
    },
    /// More malformed lines than are listed.
    #[error("{file}: … and {count} more malformed lines")]
    More { file: String, count: usize },
    #[error("{file}: no data rows after the header")]
    NoRows { file: String },
}

/// What is wrong with one line of a recording. Cells and units are quoted only through
/// `excerpt` (a few printable characters), never the header.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LineProblem {
    #[error("the file is empty (no header)")]
    Empty,
    #[error("is not a CSV file: its first line is not a header of names ('name [unit]', separated by commas)")]
    NotCsv,
    /// `hint` is `; did you mean 'x'?` or empty.
    #[error("no column '{name}' among the header's {columns}{hint}")]
    NoColumn {
        name: String,
        columns: usize,
        hint: String,
    },
    #[error("column '{name}' appears {times} times")]
    Repeated { name: String, times: usize },
    #[error(
        "column '{name}' has no unit: write it as '{name} [unit]' ('[1]' for a number without one)"
    )]
    NoUnit { name: String },
    #[error("column '{name}': unknown unit {unit}")]
    UnknownUnit { name: String, unit: String },
    #[error("the time column '{name}' is in {unit}, not a time")]
    TimeNotATime { name: String, unit: String },
    #[error("{cells} cells, the header has {header}")]
    CellCount { cells: usize, header: usize },
    #[error("column '{name}': {cell} is not a number")]
    NotANumber { name: String, cell: String },
    #[error("the time {0} is not finite")]
    TimeNotFinite(f64),
    #[error("the time {time} s is not after the previous row's {previous} s")]
    TimeNotAfter { time: f64, previous: f64 },
}

/// Reads `path`, keeping `time_column` and `columns` (by name, without the unit). Only a
/// regular text file of at most [`MAX_RECORDING_BYTES`] is read (never a FIFO or a
/// device), and errors quote none of a file that is not a CSV file.
pub fn read(
    path: &Path,
    time_column: &str,
    columns: &[&str],
) -> Result<Recording, Vec<RecordingError>> {
    let shown = path.display().to_string();
    let text = data_file::read_text(path, MAX_RECORDING_BYTES).map_err(|e| vec![e.into()])?;
    let digest = Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    let mut recording = parse(&shown, &text, time_column, columns)?;
    recording.digest = digest;
    Ok(recording)
}

/// Parses CSV text; `source` names it in errors.
pub fn parse(
    source: &str,
    text: &str,
    time_column: &str,
    columns: &[&str],
) -> Result<Recording, Vec<RecordingError>> {
    let at = |line: usize, problem: LineProblem| RecordingError::At {
        file: source.to_string(),
        line,
        problem,
    };
    let mut errors: Vec<RecordingError> = Vec::new();
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let Some((header_line, header)) = lines.next() else {
        return Err(vec![at(1, LineProblem::Empty)]);
    };
    let header = header.strip_prefix('\u{feff}').unwrap_or(header);
    // Not a CSV file (a password file, the environment): nothing of it is shown.
    if !data_file::is_header_of_names(header) {
        return Err(vec![at(header_line, LineProblem::NotCsv)]);
    }
    let cells: Vec<(String, Option<String>)> = header.split(',').map(split_header).collect();
    // Where each wanted column is, and the factor to SI.
    let mut wanted: Vec<(usize, String, f64)> = Vec::new();
    for name in std::iter::once(&time_column).chain(columns.iter()) {
        let found: Vec<usize> = cells
            .iter()
            .enumerate()
            .filter(|(_, (n, _))| n == name)
            .map(|(i, _)| i)
            .collect();
        let index = match found.as_slice() {
            [i] => *i,
            [] => {
                // The header is not listed (it is the file's contents); a name close to
                // the one asked for is, being nearly what the config says already.
                let hint = closest(name, cells.iter().map(|(n, _)| n.as_str()))
                    .map_or_else(String::new, |n| format!("; did you mean '{n}'?"));
                errors.push(at(
                    header_line,
                    LineProblem::NoColumn {
                        name: name.to_string(),
                        columns: cells.len(),
                        hint,
                    },
                ));
                continue;
            }
            _ => {
                errors.push(at(
                    header_line,
                    LineProblem::Repeated {
                        name: name.to_string(),
                        times: found.len(),
                    },
                ));
                continue;
            }
        };
        let Some(unit) = &cells[index].1 else {
            errors.push(at(
                header_line,
                LineProblem::NoUnit {
                    name: name.to_string(),
                },
            ));
            continue;
        };
        let Some(known) = units::find(unit) else {
            errors.push(at(
                header_line,
                LineProblem::UnknownUnit {
                    name: name.to_string(),
                    unit: excerpt(unit),
                },
            ));
            continue;
        };
        if *name == time_column && known.si != "s" {
            errors.push(at(
                header_line,
                LineProblem::TimeNotATime {
                    name: name.to_string(),
                    unit: unit.clone(),
                },
            ));
            continue;
        }
        wanted.push((index, known.si.to_string(), known.factor));
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let mut times = Vec::new();
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); columns.len()];
    let mut more = 0usize;
    let mut report = |errors: &mut Vec<RecordingError>, message: RecordingError| {
        if errors.len() < MAX_ERRORS {
            errors.push(message);
        } else {
            more += 1;
        }
    };
    for (line, text) in lines {
        if text.trim().is_empty() {
            continue;
        }
        let row: Vec<&str> = text.split(',').collect();
        if row.len() != cells.len() {
            report(
                &mut errors,
                at(
                    line,
                    LineProblem::CellCount {
                        cells: row.len(),
                        header: cells.len(),
                    },
                ),
            );
            continue;
        }
        let mut parsed = Vec::with_capacity(wanted.len());
        let mut ok = true;
        for (index, _, factor) in &wanted {
            match row[*index].trim().parse::<f64>() {
                Ok(x) => parsed.push(x * factor),
                Err(_) => {
                    report(
                        &mut errors,
                        at(
                            line,
                            LineProblem::NotANumber {
                                name: cells[*index].0.clone(),
                                cell: excerpt(row[*index].trim()),
                            },
                        ),
                    );
                    ok = false;
                    break;
                }
            }
        }
        if !ok {
            continue;
        }
        let t = parsed[0];
        if !t.is_finite() {
            report(&mut errors, at(line, LineProblem::TimeNotFinite(t)));
            continue;
        }
        if let Some(&previous) = times.last() {
            if t <= previous {
                report(
                    &mut errors,
                    at(line, LineProblem::TimeNotAfter { time: t, previous }),
                );
                continue;
            }
        }
        times.push(t);
        for (column, x) in values.iter_mut().zip(&parsed[1..]) {
            column.push(*x);
        }
    }
    if more > 0 {
        errors.push(RecordingError::More {
            file: source.to_string(),
            count: more,
        });
    }
    if errors.is_empty() && times.is_empty() {
        errors.push(RecordingError::NoRows {
            file: source.to_string(),
        });
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    Ok(Recording {
        times,
        columns: columns
            .iter()
            .zip(wanted.iter().skip(1))
            .zip(values)
            .map(|((name, (_, unit, _)), values)| Column {
                name: name.to_string(),
                unit: unit.clone(),
                values,
            })
            .collect(),
        digest: String::new(),
    })
}

/// The name among `names` nearest to `wanted` within two edits (a typo), if any.
fn closest<'n>(wanted: &str, names: impl Iterator<Item = &'n str>) -> Option<&'n str> {
    const MAX_EDITS: usize = 2;
    const LONGEST: usize = 64;
    let wanted: Vec<char> = wanted.chars().collect();
    if wanted.len() > LONGEST {
        return None;
    }
    names
        .filter(|n| n.len() <= LONGEST && n.len().abs_diff(wanted.len()) <= MAX_EDITS)
        .map(|n| (edits(&wanted, n), n))
        .filter(|(d, _)| *d <= MAX_EDITS)
        .min_by_key(|(d, _)| *d)
        .map(|(_, n)| n)
}

/// Levenshtein distance.
fn edits(a: &[char], b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (above + 1)
                .min(row[j] + 1)
                .min(diagonal + usize::from(ca != cb));
            diagonal = above;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    const LOG: &str = "time [s],plant.beta [rad],plant.v [km/h],scc.mode [1]\n0,0.1,36,0\n0.5,0.2,72,1\n1,0.3,108,1\n";

    #[test]
    fn chosen_columns_are_read_in_si() {
        let r = parse("x.csv", LOG, "time", &["plant.v", "plant.beta"]).unwrap();
        assert_eq!(r.times, vec![0.0, 0.5, 1.0]);
        assert_eq!(r.columns[0].name, "plant.v");
        assert_eq!(r.columns[0].unit, "m/s");
        assert_eq!(r.columns[0].values, vec![10.0, 20.0, 30.0]);
        assert_eq!(r.columns[1].values, vec![0.1, 0.2, 0.3]);
    }

    fn texts(result: Result<Recording, Vec<RecordingError>>) -> Vec<String> {
        let Err(errors) = result else {
            panic!("the recording was read, errors were due")
        };
        errors.iter().map(ToString::to_string).collect()
    }

    #[test]
    fn malformed_lines_are_named() {
        let bad = "time [s],a [m],b\n0,1,2\n0,2,3\n1,x,4\n2,3\n";
        let errors = texts(parse("bad.csv", bad, "time", &["a"]));
        assert_eq!(
            errors,
            vec![
                "bad.csv:3: the time 0 s is not after the previous row's 0 s",
                "bad.csv:4: column 'a': 'x' is not a number",
                "bad.csv:5: 2 cells, the header has 3",
            ]
        );
        let errors = texts(parse("bad.csv", bad, "time", &["b", "c"]));
        assert!(
            errors[0].contains("bad.csv:1: column 'b' has no unit"),
            "{errors:?}"
        );
        assert!(errors[1].contains("bad.csv:1: no column 'c'"), "{errors:?}");
        assert!(parse("e.csv", "", "time", &[]).is_err());
        let units = texts(parse(
            "u.csv",
            "time [min],a [furlong]\n0,1\n",
            "time",
            &["a"],
        ));
        assert_eq!(units.len(), 2, "{units:?}");
        let typo = texts(parse("t.csv", LOG, "time", &["plant.bta", "nothing"]));
        assert_eq!(
            typo,
            vec![
                "t.csv:1: no column 'plant.bta' among the header's 4; did you mean 'plant.beta'?",
                "t.csv:1: no column 'nothing' among the header's 4",
            ]
        );
    }

    /// A file that is not a CSV file is refused saying so, and a cell that is not a number
    /// is quoted only when it is a few printable characters.
    #[test]
    fn contents_are_not_echoed() {
        let shadow = "root:$6$Zy8xSALT$c2VjcmV0aGFzaA:19000:0:99999:7:::\nuser:*:19000::::::\n";
        let errors = texts(parse("s", shadow, "time", &["a"]));
        assert_eq!(
            errors,
            vec!["s:1: is not a CSV file: its first line is not a header of names ('name [unit]', separated by commas)"]
        );
        let long = "time [s],a [m]\n0,c2VjcmV0aGFzaGMyVmpjbVYw\n1,x\x1b]0;\n";
        let errors = texts(parse("l", long, "time", &["a"]));
        assert_eq!(
            errors,
            vec![
                "l:2: column 'a': <24 characters> is not a number",
                "l:3: column 'a': <5 characters, not all printable> is not a number",
            ]
        );
        let unit = parse(
            "u",
            "time [s],a [c2VjcmV0aGFzaGMyVmpjbVYw]\n0,1\n",
            "time",
            &["a"],
        );
        assert_eq!(
            texts(unit),
            vec!["u:1: column 'a': unknown unit <24 characters>"]
        );
    }
}
