//! `orchestrator plot`: figures of finished runs, PNG and SVG, each with a JSON sidecar
//! that records the series drawn.
//!
//! * `orchestrator plot RUN... --signals plant.beta,plant.gamma [--x time] [--overlay]`:
//!   one panel per signal (or all in one with `--overlay`), the runs overlaid as variants
//!   with their scenario names in the legend. Angles are shown in degrees (`--si` keeps
//!   the logged SI units).
//! * `orchestrator plot --homework hw1 RUN...`: a homework sheet's figure set
//!   (see [`homework::SETS`]); `hw3` takes phase-plane folders.
//!
//! Figures go to `--out DIR`, by default the run's `plots/` folder for a single run, else
//! `runs/plots/<date-time>-<pid>/`.

pub mod data;
pub mod error;
pub mod figure;
pub mod homework;
pub mod study;

use std::path::{Path, PathBuf};

use cosim::display::{convert, degrees_of};
use data::RunLog;
pub use error::PlotError;
pub use figure::Format;
use figure::{color, Figure, Panel, Series};

/// What to draw: chosen signals, or a homework sheet's figure set.
#[derive(Debug, Clone)]
pub enum Selection {
    /// One panel per signal (`component.variable`, or a variable one component logs),
    /// the runs overlaid, in a figure named `name`.
    Signals {
        name: String,
        signals: Vec<String>,
        options: SignalOptions,
    },
    /// A homework's figure set (see [`homework::SETS`]); `hw3` takes phase-plane folders.
    Homework(String),
}

/// The figures to make of finished runs.
#[derive(Debug, Clone)]
pub struct PlotRequest {
    /// Run folders (with log.csv) or log files; phase-plane folders for hw3/hw4 sets.
    pub inputs: Vec<PathBuf>,
    pub selection: Selection,
    /// Folder for the figures (default: RUN/plots for one run, else
    /// runs/plots/<date-time>-<pid>/).
    pub out: Option<PathBuf>,
    pub formats: Vec<Format>,
    /// Figure size in pixels (default 1200x800).
    pub size: Option<(u32, u32)>,
    /// A copy of the bundled font that the SVGs reference instead of each embedding it
    /// (see [`figure::write_font_file`]).
    pub font_file: Option<PathBuf>,
    /// Keep the logged SI units in phase planes (default: angles in deg, as time plots).
    pub si: bool,
}

fn out_dir(args: &PlotRequest) -> Result<PathBuf, PlotError> {
    let dir = match (&args.out, args.inputs.as_slice()) {
        (Some(d), _) => d.clone(),
        (None, [one]) if one.is_dir() => one.join("plots"),
        (None, [one]) => one
            .parent()
            .map_or_else(|| PathBuf::from("plots"), |p| p.join("plots")),
        (None, _) => {
            return engine::run_dir::create(None, "plots")
                .map_err(|e| PlotError::output(format!("runs/plots: cannot create: {e}")))
        }
    };
    std::fs::create_dir_all(&dir)
        .map_err(|e| PlotError::output(format!("{}: cannot create: {e}", dir.display())))?;
    Ok(dir)
}

/// Makes the figures asked for; returns the folder and the files written.
pub fn plot(args: &PlotRequest) -> Result<(PathBuf, Vec<PathBuf>), PlotError> {
    let mut figures = match &args.selection {
        Selection::Homework(name) => {
            let Some(set) = homework::find(name) else {
                let known: Vec<_> = homework::SETS
                    .iter()
                    .map(|s| format!("  {}: {}", s.name, s.summary))
                    .collect();
                return Err(PlotError::input(format!(
                    "unknown homework '{name}'; the figure sets are:\n{}",
                    known.join("\n")
                )));
            };
            let mut inputs = args
                .inputs
                .iter()
                .map(|p| homework::Input::load(p))
                .collect::<Result<Vec<_>, _>>()?;
            if !args.si {
                for input in &mut inputs {
                    if let homework::Input::PhasePlane(p) = input {
                        p.in_degrees();
                    }
                }
            }
            unique_input_labels(&mut inputs);
            (set.build)(&inputs)?
        }
        Selection::Signals {
            name,
            signals,
            options,
        } => {
            let mut runs = load_runs(&args.inputs)?;
            let paths: Vec<PathBuf> = runs.iter().map(|r| r.path.clone()).collect();
            let mut labels: Vec<String> = runs.iter().map(|r| r.label.clone()).collect();
            data::unique_labels(&mut labels, &paths);
            for (r, l) in runs.iter_mut().zip(labels) {
                r.label = l;
            }
            vec![signal_figure(name, &runs, signals, options)?]
        }
    };
    if figures.is_empty() {
        return Err(PlotError::input("nothing to plot for these inputs"));
    }
    if let Some(size) = args.size {
        for f in &mut figures {
            f.size = size;
        }
    }
    let dir = out_dir(args)?;
    let mut files = Vec::new();
    for f in &figures {
        files.extend(figure::write(
            f,
            &dir,
            &args.formats,
            args.font_file.as_deref(),
        )?);
    }
    Ok((dir, files))
}

/// The homework's figure set when the scenario is one of a homework (`hw2_…`), with the
/// runs (a sweep's variants) overlaid; `None` when the scenario belongs to no figure set.
pub fn homework_figures(
    scenario: &str,
    runs: &[PathBuf],
    out: &Path,
) -> Option<Result<(PathBuf, Vec<PathBuf>), PlotError>> {
    let homework = ["hw1", "hw2", "hw4", "hw5"]
        .into_iter()
        .find(|h| scenario.starts_with(h))?;
    Some(plot(&PlotRequest {
        inputs: runs.to_vec(),
        selection: Selection::Homework(homework.to_string()),
        out: Some(out.to_path_buf()),
        formats: vec![Format::Png, Format::Svg],
        size: None,
        font_file: None,
        si: false,
    }))
}

fn unique_input_labels(inputs: &mut [homework::Input]) {
    let mut labels: Vec<String> = Vec::new();
    let mut paths: Vec<PathBuf> = Vec::new();
    for i in inputs.iter() {
        match i {
            homework::Input::Run(r) => {
                labels.push(r.label.clone());
                paths.push(r.path.clone());
            }
            homework::Input::PhasePlane(p) => {
                labels.push(p.label.clone());
                paths.push(p.path.clone());
            }
        }
    }
    data::unique_labels(&mut labels, &paths);
    for (i, l) in inputs.iter_mut().zip(labels) {
        match i {
            homework::Input::Run(r) => r.label = l,
            homework::Input::PhasePlane(p) => p.label = l,
        }
    }
}

pub fn load_runs(paths: &[PathBuf]) -> Result<Vec<RunLog>, PlotError> {
    paths.iter().map(|p| RunLog::load(p)).collect()
}

#[derive(Debug, Clone)]
pub struct SignalOptions {
    pub x: String,
    pub overlay: bool,
    pub equal_axes: bool,
    pub si: bool,
}

struct Column<'a> {
    values: Vec<f64>,
    name: &'a str,
    unit: String,
    source: String,
}

fn column<'a>(run: &'a RunLog, signal: &str, si: bool) -> Result<Column<'a>, PlotError> {
    let i = run.find(signal)?;
    let logged = &run.columns[i];
    let wanted = if si { "" } else { degrees_of(&logged.unit) };
    let (factor, unit) = convert(&logged.unit, wanted);
    let mut source = format!("{}: {} [{}]", run.path.display(), logged.name, logged.unit);
    if factor != 1.0 {
        source.push_str(&format!(" x {factor} -> {unit}"));
    }
    Ok(Column {
        values: run.data[i].iter().map(|v| v * factor).collect(),
        name: &logged.name,
        unit,
        source,
    })
}

fn label_with_unit(name: &str, unit: &str) -> String {
    if unit.is_empty() || unit == "1" {
        format!("{name} [-]")
    } else {
        format!("{name} [{unit}]")
    }
}

/// The `--signals` figure: a panel per signal with every run overlaid (or, with
/// `overlay`, every signal of every run in one panel). A signal or an x column missing
/// from a run is an error naming the log and the column.
pub fn signal_figure(
    name: &str,
    runs: &[RunLog],
    signals: &[String],
    options: &SignalOptions,
) -> Result<Figure, PlotError> {
    if runs.is_empty() || signals.is_empty() {
        return Err(PlotError::input("give at least one run and one signal"));
    }
    let scenarios: Vec<&str> = runs.iter().map(|r| r.label.as_str()).collect();
    let title = if runs.len() == 1 {
        format!("{}: {}", scenarios[0], signals.join(", "))
    } else {
        format!("{} runs: {}", runs.len(), signals.join(", "))
    };
    let mut figure = Figure::new(name, title);
    let time_axis = options.x == "time";
    let new_panel = |title: String, x_label: String, y_label: String| {
        let mut p = Panel::new(title, x_label, y_label);
        p.tight_x = time_axis;
        p.equal_axes = options.equal_axes;
        p
    };
    let mut panels: Vec<Panel> = Vec::new();
    let mut overlay_units: Vec<String> = Vec::new();
    for (r, run) in runs.iter().enumerate() {
        let x = column(run, &options.x, options.si)?;
        for (k, signal) in signals.iter().enumerate() {
            let y = column(run, signal, options.si)?;
            let points: Vec<(f64, f64)> = x.values.iter().copied().zip(y.values).collect();
            let source = format!("x: {}; y: {}", x.source, y.source);
            let x_label = label_with_unit(x.name, &x.unit);
            if options.overlay {
                let series_name = if runs.len() == 1 {
                    label_with_unit(y.name, &y.unit)
                } else {
                    format!("{}: {}", run.label, label_with_unit(y.name, &y.unit))
                };
                let c = color(r * signals.len() + k);
                if panels.is_empty() {
                    panels.push(new_panel(signals.join(", "), x_label, String::new()));
                }
                let unit_label = label_with_unit(y.name, &y.unit);
                if !overlay_units.contains(&unit_label) {
                    overlay_units.push(unit_label);
                }
                panels[0]
                    .series
                    .push(Series::line(series_name, source, points, c));
            } else {
                if panels.len() <= k {
                    panels.push(new_panel(
                        y.name.to_string(),
                        x_label,
                        label_with_unit(y.name, &y.unit),
                    ));
                }
                panels[k]
                    .series
                    .push(Series::line(run.label.clone(), source, points, color(r)));
            }
        }
    }
    if options.overlay {
        if let Some(p) = panels.first_mut() {
            p.y_label = overlay_units.join(", ");
        }
    }
    let n = panels.len();
    figure.columns = if n > 3 { 2 } else { 1 };
    let rows = n.div_ceil(figure.columns);
    if rows > 2 {
        figure.size = (figure.size.0, (rows as u32 * 330).min(4000));
    }
    figure.panels = panels;
    Ok(figure)
}
