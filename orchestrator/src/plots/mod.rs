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
pub mod figure;
pub mod homework;

use std::path::PathBuf;

use data::RunLog;
use figure::{color, Figure, Format, Panel, Series};

/// Why no figure was made: bad input (exit code 2) or a file that cannot be written (3).
#[derive(Debug, Clone, PartialEq)]
pub struct PlotError {
    pub output: bool,
    pub message: String,
}

impl PlotError {
    pub fn input(message: impl Into<String>) -> Self {
        PlotError {
            output: false,
            message: message.into(),
        }
    }

    pub fn output(message: impl Into<String>) -> Self {
        PlotError {
            output: true,
            message: message.into(),
        }
    }

    fn exit_code(&self) -> i32 {
        if self.output {
            crate::cli::EXIT_IO
        } else {
            crate::cli::EXIT_CONFIG
        }
    }
}

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// Display conversions of logged SI units: `(from, to, factor)`.
const CONVERSIONS: &[(&str, &str, f64)] = &[
    ("rad", "deg", 180.0 / std::f64::consts::PI),
    ("rad/s", "deg/s", 180.0 / std::f64::consts::PI),
    ("rad/s^2", "deg/s^2", 180.0 / std::f64::consts::PI),
    ("m/s", "km/h", 3.6),
    ("Pa", "MPa", 1e-6),
];

/// The factor from a logged unit to the unit asked for, and the unit the values are then
/// in: the logged one where no conversion is known (or none was asked for).
pub fn convert(logged: &str, wanted: &str) -> (f64, String) {
    if wanted.is_empty() || wanted == logged {
        return (1.0, logged.to_string());
    }
    CONVERSIONS
        .iter()
        .find(|(from, to, _)| *from == logged && *to == wanted)
        .map_or((1.0, logged.to_string()), |(_, to, f)| (*f, to.to_string()))
}

/// The degrees version of an angle unit, for the default display of `plot --signals`.
fn degrees_of(unit: &str) -> &'static str {
    match unit {
        "rad" => "deg",
        "rad/s" => "deg/s",
        "rad/s^2" => "deg/s^2",
        _ => "",
    }
}

pub fn format_seconds(s: f64) -> String {
    crate::analysis::steady_state::format_number(s)
}

#[derive(Debug, Clone, clap::Args)]
pub struct PlotArgs {
    /// Run folders (with log.csv) or log files; phase-plane folders for --homework hw3/hw4.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Signals to plot, comma-separated: component.variable, or a variable that one
    /// component logs (beta).
    #[arg(long, value_delimiter = ',', required_unless_present = "homework")]
    pub signals: Vec<String>,
    /// The x axis: time, or a signal (plant.X with plant.Y, --equal-axes, for a trajectory).
    #[arg(long, default_value = "time")]
    pub x: String,
    /// All signals in one axes instead of one panel per signal.
    #[arg(long)]
    pub overlay: bool,
    /// The same scale on both axes.
    #[arg(long)]
    pub equal_axes: bool,
    /// Keep the logged SI units (default: angles in deg, rates in deg/s).
    #[arg(long)]
    pub si: bool,
    /// A homework sheet's figure set instead of --signals: hw1, hw2, hw3, hw4, hw5.
    #[arg(long, conflicts_with = "signals")]
    pub homework: Option<String>,
    /// Folder for the figures (default: RUN/plots for one run, else runs/plots/<date-time>-<pid>/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// File name (without extension) of the --signals figure.
    #[arg(long, default_value = "signals")]
    pub name: String,
    /// Formats, comma-separated: png, svg.
    #[arg(long, value_delimiter = ',', default_value = "png,svg")]
    pub format: Vec<String>,
    /// Figure size in pixels, WIDTHxHEIGHT (default 1200x800).
    #[arg(long)]
    pub size: Option<String>,
}

pub fn run(args: &PlotArgs) -> i32 {
    match plot(args) {
        Ok((dir, files)) => {
            for f in &files {
                println!("{}", f.display());
            }
            println!("plots: {}", dir.display());
            0
        }
        Err(e) => {
            eprintln!("error: {e}");
            e.exit_code()
        }
    }
}

fn parse_size(s: &str) -> Result<(u32, u32), PlotError> {
    let bad = || {
        PlotError::input(format!(
            "--size '{s}': expected WIDTHxHEIGHT in pixels, e.g. 1200x800"
        ))
    };
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if (200..=8000).contains(&w) && (200..=8000).contains(&h) {
        Ok((w, h))
    } else {
        Err(bad())
    }
}

fn out_dir(args: &PlotArgs) -> Result<PathBuf, PlotError> {
    let dir = match (&args.out, args.inputs.as_slice()) {
        (Some(d), _) => d.clone(),
        (None, [one]) if one.is_dir() => one.join("plots"),
        (None, [one]) => one
            .parent()
            .map_or_else(|| PathBuf::from("plots"), |p| p.join("plots")),
        (None, _) => {
            return crate::run_dir::create(None, "plots")
                .map_err(|e| PlotError::output(format!("runs/plots: cannot create: {e}")))
        }
    };
    std::fs::create_dir_all(&dir)
        .map_err(|e| PlotError::output(format!("{}: cannot create: {e}", dir.display())))?;
    Ok(dir)
}

/// Makes the figures the arguments ask for; returns the folder and the files written.
pub fn plot(args: &PlotArgs) -> Result<(PathBuf, Vec<PathBuf>), PlotError> {
    let formats = args
        .format
        .iter()
        .map(|f| Format::parse(f).map_err(PlotError::input))
        .collect::<Result<Vec<_>, _>>()?;
    let size = args.size.as_deref().map(parse_size).transpose()?;
    let mut figures = match &args.homework {
        Some(name) => {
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
            unique_input_labels(&mut inputs);
            (set.build)(&inputs)?
        }
        None => {
            let mut runs = load_runs(&args.inputs)?;
            let paths: Vec<PathBuf> = runs.iter().map(|r| r.path.clone()).collect();
            let mut labels: Vec<String> = runs.iter().map(|r| r.label.clone()).collect();
            data::unique_labels(&mut labels, &paths);
            for (r, l) in runs.iter_mut().zip(labels) {
                r.label = l;
            }
            let options = SignalOptions {
                x: args.x.clone(),
                overlay: args.overlay,
                equal_axes: args.equal_axes,
                si: args.si,
            };
            vec![signal_figure(&args.name, &runs, &args.signals, &options)?]
        }
    };
    if figures.is_empty() {
        return Err(PlotError::input("nothing to plot for these inputs"));
    }
    if let Some(size) = size {
        for f in &mut figures {
            f.size = size;
        }
    }
    let dir = out_dir(args)?;
    let mut files = Vec::new();
    for f in &figures {
        files.extend(figure::write(f, &dir, &formats)?);
    }
    Ok((dir, files))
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
