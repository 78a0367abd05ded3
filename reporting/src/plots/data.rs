//! Reading what the runs wrote: a run's `log.csv` (with its `summary.json` for the
//! scenario name and the design results), and a phase-plane analysis'
//! `phase_plane.csv` and `phase_plane.json`. Every error names the file, and the line or
//! column at fault.

use std::path::{Path, PathBuf};

use engine::run_dir::{LOG_FILE, PHASE_PLANE_FILE as PHASE_SUMMARY, SUMMARY_FILE};
use engine::summary::Summary;
use serde_json::Value as Json;

use super::error::PlotError;
use studies::phase_plane::TRAJECTORIES_FILE;

/// A column of a log: `component.variable` (or `time`) and its unit as written.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    pub name: String,
    pub unit: String,
}

/// A run's signal log, column by column.
#[derive(Debug, Clone)]
pub struct RunLog {
    /// The scenario name (from `summary.json`, else the folder's or file's name).
    pub scenario: String,
    /// What a legend calls this run (the scenario name, made unique among the runs).
    pub label: String,
    /// The log file.
    pub path: PathBuf,
    pub columns: Vec<Column>,
    /// One vector per column, all of the same length.
    pub data: Vec<Vec<f64>>,
    /// Boxed: a summary is large beside the rest.
    pub summary: Option<Box<Summary>>,
}

fn read_text(path: &Path) -> Result<String, PlotError> {
    std::fs::read_to_string(path)
        .map_err(|e| PlotError::input(format!("{}: cannot read: {e}", path.display())))
}

/// `name [unit]` → (`name`, `unit`); a header cell without a unit has unit "".
fn split_header(cell: &str) -> Column {
    let cell = cell.trim();
    match cell.rsplit_once(" [") {
        Some((name, unit)) if unit.ends_with(']') => Column {
            name: name.trim().to_string(),
            unit: unit.trim_end_matches(']').to_string(),
        },
        _ => Column {
            name: cell.to_string(),
            unit: String::new(),
        },
    }
}

impl RunLog {
    /// Reads `path`: a run folder (its `log.csv`) or a log file itself.
    pub fn load(path: &Path) -> Result<RunLog, PlotError> {
        let (dir, file) = if path.is_dir() {
            (path.to_path_buf(), path.join(LOG_FILE))
        } else {
            let dir = path.parent().map_or_else(PathBuf::new, Path::to_path_buf);
            (dir, path.to_path_buf())
        };
        if !file.exists() {
            return Err(PlotError::input(format!(
                "{}: no such file (give a run folder with a {LOG_FILE}, or a log file)",
                file.display()
            )));
        }
        let text = read_text(&file)?;
        let (columns, data) = parse_csv(&file, &text)?;
        let summary_path = dir.join(SUMMARY_FILE);
        let summary = if summary_path.exists() {
            let summary =
                Summary::read(&summary_path).map_err(|e| PlotError::input(e.to_string()))?;
            Some(Box::new(summary))
        } else {
            None
        };
        let scenario = summary
            .as_ref()
            .map(|s| s.scenario.clone())
            .filter(|s| !s.is_empty())
            .or_else(|| {
                let named = if path.is_dir() { path } else { &file };
                named.file_stem().map(|s| s.to_string_lossy().into_owned())
            })
            .unwrap_or_else(|| "run".to_string());
        Ok(RunLog {
            label: scenario.clone(),
            scenario,
            path: file,
            columns,
            data,
            summary,
        })
    }

    /// The column a signal names: `component.variable` (or `time`) exactly, or a bare
    /// variable name that exactly one component logs.
    pub fn find(&self, signal: &str) -> Result<usize, PlotError> {
        if let Some(i) = self.columns.iter().position(|c| c.name == signal) {
            return Ok(i);
        }
        let candidates = self.by_variable(signal);
        match candidates.as_slice() {
            [i] => Ok(*i),
            [] => Err(PlotError::input(format!(
                "{}: no column '{signal}'; the log has: {}{}",
                self.path.display(),
                self.columns
                    .iter()
                    .map(|c| c.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
                scenario::suggest::did_you_mean(
                    signal,
                    self.columns.iter().map(|c| c.name.as_str())
                )
            ))),
            several => Err(PlotError::input(format!(
                "{}: '{signal}' is ambiguous: {}; name the component",
                self.path.display(),
                several
                    .iter()
                    .map(|&i| self.columns[i].name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))),
        }
    }

    /// Columns whose variable part (after the component's dot) is `variable`.
    pub fn by_variable(&self, variable: &str) -> Vec<usize> {
        if variable.contains('.') {
            return Vec::new();
        }
        self.columns
            .iter()
            .enumerate()
            .filter(|(_, c)| c.name.rsplit_once('.').is_some_and(|(_, v)| v == variable))
            .map(|(i, _)| i)
            .collect()
    }

    /// The first column, in `prefer`'s order of components, that logs `variable`; then
    /// any component that does.
    pub fn find_preferring(&self, variable: &str, prefer: &[&str]) -> Option<usize> {
        for component in prefer {
            let name = format!("{component}.{variable}");
            if let Some(i) = self.columns.iter().position(|c| c.name == name) {
                return Some(i);
            }
        }
        self.by_variable(variable).first().copied()
    }

    /// A calculated parameter (design result) of a component, from `summary.json`.
    pub fn calculated(&self, component: &str, name: &str) -> Option<f64> {
        self.summary
            .as_ref()?
            .components
            .iter()
            .find(|c| c.name == component)?
            .calculated_parameters
            .get(name)
            .copied()
            .filter(|v| v.is_finite())
    }
}

/// Parses a log: a header `name [unit],…` and rows of numbers, each as long as the header.
pub fn parse_csv(path: &Path, text: &str) -> Result<(Vec<Column>, Vec<Vec<f64>>), PlotError> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        return Err(PlotError::input(format!(
            "{}: empty file, no header",
            path.display()
        )));
    };
    let columns: Vec<Column> = header.split(',').map(split_header).collect();
    let mut data: Vec<Vec<f64>> = vec![Vec::new(); columns.len()];
    for (index, line) in lines {
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != columns.len() {
            return Err(PlotError::input(format!(
                "{}:{}: {} cells, the header has {} columns",
                path.display(),
                index + 1,
                cells.len(),
                columns.len()
            )));
        }
        for (c, cell) in cells.iter().enumerate() {
            let value: f64 = cell.trim().parse().map_err(|_| {
                PlotError::input(format!(
                    "{}:{}: column '{}': '{cell}' is not a number",
                    path.display(),
                    index + 1,
                    columns[c].name
                ))
            })?;
            data[c].push(value);
        }
    }
    if data.first().is_none_or(Vec::is_empty) {
        return Err(PlotError::input(format!(
            "{}: no rows below the header",
            path.display()
        )));
    }
    Ok((columns, data))
}

/// One trajectory of a phase-plane analysis.
#[derive(Debug, Clone, Default)]
pub struct Trajectory {
    pub start: usize,
    pub x0: [f64; 2],
    pub time: Vec<f64>,
    /// `[state 1, its rate, state 2, its rate]` (β, β̇, γ, γ̇), point by point.
    pub values: [Vec<f64>; 4],
}

#[derive(Debug, Clone)]
pub struct PhaseEquilibrium {
    pub state: [f64; 2],
    /// `stable_focus`, `saddle`, …
    pub kind: String,
}

impl PhaseEquilibrium {
    pub fn is_stable(&self) -> bool {
        self.kind.starts_with("stable")
    }
}

/// A phase-plane analysis' results.
#[derive(Debug, Clone)]
pub struct PhasePlane {
    pub scenario: String,
    pub label: String,
    /// The trajectories file.
    pub path: PathBuf,
    /// The columns of the trajectories file after `start`, `β0`, `γ0`: time, β, β̇, γ, γ̇.
    pub columns: Vec<Column>,
    pub trajectories: Vec<Trajectory>,
    pub equilibria: Vec<PhaseEquilibrium>,
    /// Per start index: whether it converges to a stable equilibrium.
    pub converged: Vec<bool>,
    pub horizon_s: f64,
}

impl PhasePlane {
    pub fn is_phase_plane_dir(path: &Path) -> bool {
        path.is_dir() && path.join(TRAJECTORIES_FILE).exists()
    }

    pub fn load(dir: &Path) -> Result<PhasePlane, PlotError> {
        let csv = dir.join(TRAJECTORIES_FILE);
        let json_path = dir.join(PHASE_SUMMARY);
        let (columns, data) = parse_csv(&csv, &read_text(&csv)?)?;
        if columns.len() != 8 {
            return Err(PlotError::input(format!(
                "{}: expected 8 columns (start, beta0, gamma0, time, beta, beta_dot, gamma, gamma_dot), found {}",
                csv.display(),
                columns.len()
            )));
        }
        let text = read_text(&json_path)?;
        let summary: Json = serde_json::from_str(&text)
            .map_err(|e| PlotError::input(format!("{}: not JSON: {e}", json_path.display())))?;
        let field = |name: &str| {
            summary
                .get(name)
                .ok_or_else(|| PlotError::input(format!("{}: no '{name}'", json_path.display())))
        };
        let mut equilibria = Vec::new();
        for (i, e) in field("equilibria")?
            .as_array()
            .into_iter()
            .flatten()
            .enumerate()
        {
            let state = e.get("state").and_then(Json::as_array);
            let value = |k: usize| state.and_then(|s| s.get(k)).and_then(Json::as_f64);
            let (Some(b), Some(g)) = (value(0), value(1)) else {
                return Err(PlotError::input(format!(
                    "{}: equilibria[{i}] has no state [beta, gamma]",
                    json_path.display()
                )));
            };
            let kind = e
                .get("type")
                .and_then(Json::as_str)
                .unwrap_or("unknown")
                .to_string();
            equilibria.push(PhaseEquilibrium {
                state: [b, g],
                kind,
            });
        }
        let converged: Vec<bool> = field("starts")?
            .as_array()
            .into_iter()
            .flatten()
            .map(|s| s.get("converged_to").is_some_and(|c| !c.is_null()))
            .collect();
        let mut trajectories: Vec<Trajectory> = Vec::new();
        for (row, &start) in data[0].iter().enumerate() {
            if !start.is_finite() || start < 0.0 || start.fract() != 0.0 {
                return Err(PlotError::input(format!(
                    "{}:{}: column 'start': {start} is not a start index",
                    csv.display(),
                    row + 2
                )));
            }
            let start = start as usize;
            if trajectories.last().is_none_or(|t| t.start != start) {
                trajectories.push(Trajectory {
                    start,
                    x0: [data[1][row], data[2][row]],
                    ..Trajectory::default()
                });
            }
            if let Some(t) = trajectories.last_mut() {
                t.time.push(data[3][row]);
                for (k, values) in t.values.iter_mut().enumerate() {
                    values.push(data[4 + k][row]);
                }
            }
        }
        let scenario = summary
            .get("scenario")
            .and_then(Json::as_str)
            .map(str::to_string)
            .or_else(|| dir.file_name().map(|s| s.to_string_lossy().into_owned()))
            .unwrap_or_else(|| "phase_plane".to_string());
        Ok(PhasePlane {
            label: scenario.clone(),
            scenario,
            path: csv,
            columns: columns[3..].to_vec(),
            trajectories,
            equilibria,
            converged,
            horizon_s: summary
                .get("horizon_s")
                .and_then(Json::as_f64)
                .unwrap_or(f64::NAN),
        })
    }

    pub fn converges(&self, start: usize) -> bool {
        self.converged.get(start).copied().unwrap_or(false)
    }

    /// The angles and their rates in degrees (`rad` → `deg`, `rad/s` → `deg/s`, …), as
    /// the time plots show them: trajectories, starts and equilibria. The columns' units
    /// say what the values are in.
    pub fn in_degrees(&mut self) {
        let factors: Vec<f64> = self
            .columns
            .iter_mut()
            .map(|c| {
                let (factor, unit) =
                    cosim::display::convert(&c.unit, cosim::display::degrees_of(&c.unit));
                c.unit = unit;
                factor
            })
            .collect();
        // columns: time, β, β̇, γ, γ̇ → values[k] has factor factors[k + 1].
        let factor = |k: usize| factors.get(k + 1).copied().unwrap_or(1.0);
        for t in &mut self.trajectories {
            for (k, values) in t.values.iter_mut().enumerate() {
                let f = factor(k);
                values.iter_mut().for_each(|v| *v *= f);
            }
            t.x0 = [t.x0[0] * factor(0), t.x0[1] * factor(2)];
        }
        for e in &mut self.equilibria {
            e.state = [e.state[0] * factor(0), e.state[1] * factor(2)];
        }
    }
}

/// Makes the labels of runs unique: a repeated scenario gets its folder's name added, as
/// a sweep's variant (`L_p = 5 m`) with the unit of the parameter it sets; where every run
/// is of one scenario (one sweep), the variant alone, without the sweep's name.
pub fn unique_labels(labels: &mut [String], paths: &[PathBuf]) {
    let original: Vec<String> = labels.to_vec();
    let one_scenario = original.len() > 1 && original.iter().all(|l| *l == original[0]);
    for (i, label) in labels.iter_mut().enumerate() {
        if original.iter().filter(|l| **l == original[i]).count() > 1 {
            let run_dir = paths[i]
                .parent()
                .map_or_else(PathBuf::new, Path::to_path_buf);
            let folder = run_dir
                .file_name()
                .map(|s| variant_label(&s.to_string_lossy(), &run_dir))
                .unwrap_or_else(|| format!("#{}", i + 1));
            *label = if one_scenario {
                folder
            } else {
                format!("{} ({folder})", original[i])
            };
        }
    }
}

/// A sweep variant's folder name as a legend shows it: each `key=value` the sweep set
/// as `key = value unit` (`L_p=5` → `L_p = 5 m`, `v_x_kph=30` → `v_x = 30 km/h`), the
/// unit from the key's suffix or the component's description of the parameter; other
/// names as they are.
pub fn variant_label(folder: &str, run_dir: &Path) -> String {
    if !folder.contains('=') {
        return folder.to_string();
    }
    let summary = Summary::of_run(run_dir).ok();
    let described_unit = |key: &str| -> Option<String> {
        summary.as_ref()?.components.iter().find_map(|c| {
            let description = scenario::kinds::description(&c.kind)?;
            description
                .variables
                .iter()
                .find(|v| v.name == key)
                .map(|v| v.unit.clone())
        })
    };
    folder
        .split(',')
        .map(|part| {
            let Some((key, value)) = part.split_once('=') else {
                return part.to_string();
            };
            let key = key.rsplit('.').next().unwrap_or(key);
            let suffixed = cosim::units::KEY_SUFFIXES
                .iter()
                .find_map(|(suffix, unit)| {
                    key.strip_suffix(suffix)
                        .filter(|k| !k.is_empty())
                        .map(|k| (k.to_string(), unit.to_string()))
                });
            let (name, unit) = match suffixed {
                Some(found) => found,
                None => (key.to_string(), described_unit(key).unwrap_or_default()),
            };
            if unit.is_empty() || unit == "1" || value.parse::<f64>().is_err() {
                format!("{name} = {value}")
            } else {
                format!("{name} = {value} {unit}")
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_split_into_name_and_unit() {
        let c = split_header("plant.gamma_dot [rad/s^2]");
        assert_eq!(
            (c.name.as_str(), c.unit.as_str()),
            ("plant.gamma_dot", "rad/s^2")
        );
        assert_eq!(split_header("start").unit, "");
    }

    #[test]
    fn bad_logs_name_the_file_line_and_column() {
        let p = Path::new("x/log.csv");
        let e = parse_csv(p, "time [s],plant.beta [rad]\n0,0\n0.1,abc\n").unwrap_err();
        assert!(
            e.message.contains("x/log.csv:3: column 'plant.beta'"),
            "{e}"
        );
        let e = parse_csv(p, "time [s],plant.beta [rad]\n0\n").unwrap_err();
        assert!(e.message.contains("x/log.csv:2: 1 cells"), "{e}");
        assert!(parse_csv(p, "time [s]\n").is_err());
        let (cols, data) = parse_csv(p, "time [s],a.b [m]\n0,NaN\n1,2\n").unwrap();
        assert_eq!(cols.len(), 2);
        assert!(data[1][0].is_nan() && data[1][1] == 2.0);
    }
}
