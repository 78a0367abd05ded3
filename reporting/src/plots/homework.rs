//! The figure sets of the homework sheets: which signals, in which units (degrees where
//! the sheets use them), overlaid how. A set is a name and a function from the loaded
//! inputs to figures; adding a homework is adding an entry to [`SETS`].
//!
//! Signals are looked up by variable name, preferring the component that the shipped
//! configs give them (`plant.beta`), so a config that names its components differently
//! still plots. A run that lacks a signal is left out of that panel, with a note.

use std::path::Path;

use serde_json::json;

use super::data::{PhasePlane, RunLog};
use super::error::PlotError;
use super::figure::{color, Dash, Figure, Marker, Panel, Series, Style};
use cosim::display::convert;

/// What a figure set reads.
pub enum Input {
    Run(RunLog),
    PhasePlane(PhasePlane),
}

impl Input {
    pub fn load(path: &Path) -> Result<Input, PlotError> {
        if PhasePlane::is_phase_plane_dir(path) {
            PhasePlane::load(path).map(Input::PhasePlane)
        } else {
            RunLog::load(path).map(Input::Run)
        }
    }
}

pub struct HomeworkSet {
    pub name: &'static str,
    /// What it plots, for `--help` and errors.
    pub summary: &'static str,
    pub build: fn(&[Input]) -> Result<Vec<Figure>, PlotError>,
}

pub const SETS: &[HomeworkSet] = &[
    HomeworkSet {
        name: "hw1",
        summary: "beta, gamma and the trajectory of each experiment (step steer by speed, l_f designs, split designs), runs overlaid",
        build: hw1,
    },
    HomeworkSet {
        name: "hw2",
        summary: "y_r, e_L, delta_f, beta, gamma and the trajectory per preview distance L_p, runs overlaid",
        build: hw2,
    },
    HomeworkSet {
        name: "hw3",
        summary: "beta-beta_dot and beta-gamma phase portraits of phase-plane folders, equilibria marked, converging starts distinguished",
        build: hw3,
    },
    HomeworkSet {
        name: "hw4",
        summary: "delta_f, beta, mu, gamma, mode, M_z and the beta-gamma state trajectory, runs overlaid; phase-plane folders as in hw3",
        build: hw4,
    },
    HomeworkSet {
        name: "hw5",
        summary: "per run: speed vs set/preceding speed, clearance vs desired, a_x vs a_des, throttle, brake pressure, gear",
        build: hw5,
    },
];

pub fn find(name: &str) -> Option<&'static HomeworkSet> {
    SETS.iter().find(|s| s.name.eq_ignore_ascii_case(name))
}

/// A signal a homework plots.
#[derive(Clone, Copy)]
struct Sig {
    /// The variable.
    var: &'static str,
    /// Components to look in first.
    prefer: &'static [&'static str],
    /// The unit to show it in ("" keeps the logged unit).
    unit: &'static str,
    /// How a legend or label calls it.
    label: &'static str,
}

const fn sig(
    var: &'static str,
    prefer: &'static [&'static str],
    unit: &'static str,
    label: &'static str,
) -> Sig {
    Sig {
        var,
        prefer,
        unit,
        label,
    }
}

const PLANT: &[&str] = &["plant"];
const BETA_DEG: Sig = sig("beta", PLANT, "deg", "β");
const GAMMA_DEG: Sig = sig("gamma", PLANT, "deg/s", "γ");
const X: Sig = sig("X", PLANT, "m", "X");
const Y: Sig = sig("Y", PLANT, "m", "Y");

/// A signal of a run in display units: the values, the unit shown, the source text.
struct Resolved {
    values: Vec<f64>,
    unit: String,
    source: String,
}

fn resolve(run: &RunLog, s: Sig) -> Option<Resolved> {
    let column = run.find_preferring(s.var, s.prefer)?;
    let logged = &run.columns[column];
    let (factor, unit) = convert(&logged.unit, s.unit);
    let mut source = format!("{}: {} [{}]", run.path.display(), logged.name, logged.unit);
    if factor != 1.0 {
        source.push_str(&format!(" x {factor} -> {unit}"));
    }
    Some(Resolved {
        values: run.data[column].iter().map(|v| v * factor).collect(),
        unit,
        source,
    })
}

fn time(run: &RunLog) -> Result<Vec<f64>, PlotError> {
    run.find("time").map(|i| run.data[i].clone())
}

fn runs_of<'a>(set: &str, inputs: &'a [Input]) -> Result<Vec<&'a RunLog>, PlotError> {
    inputs
        .iter()
        .map(|i| match i {
            Input::Run(r) => Ok(r),
            Input::PhasePlane(p) => Err(PlotError::input(format!(
                "{set} plots run folders (log.csv); {} is a phase-plane result",
                p.path.display()
            ))),
        })
        .collect()
}

fn missing_note(missing: &[&str]) -> Option<String> {
    (!missing.is_empty()).then(|| format!("not logged by: {}", missing.join(", ")))
}

/// One signal of every run against time, the runs as variants.
fn variants_panel(
    title: &str,
    runs: &[&RunLog],
    labels: &[String],
    s: Sig,
) -> Result<Panel, PlotError> {
    let mut series = Vec::new();
    let mut missing = Vec::new();
    let mut unit = s.unit.to_string();
    for (i, run) in runs.iter().enumerate() {
        match resolve(run, s) {
            Some(r) => {
                unit = r.unit.clone();
                let points = time(run)?.into_iter().zip(r.values).collect();
                let mut line = Series::line(labels[i].clone(), r.source, points, color(i));
                line.style = Style::variant(i);
                series.push(line);
            }
            None => missing.push(run.label.as_str()),
        }
    }
    let mut panel = Panel::time(title, axis_label(s.label, &unit));
    panel.series = series;
    panel.note = missing_note(&missing);
    Ok(panel)
}

/// Several signals of one run against time.
fn signals_panel(
    title: &str,
    y_label: &str,
    run: &RunLog,
    sigs: &[Sig],
) -> Result<Panel, PlotError> {
    let t = time(run)?;
    let mut panel = Panel::time(title, y_label);
    let mut missing = Vec::new();
    for (i, s) in sigs.iter().enumerate() {
        match resolve(run, *s) {
            Some(r) => {
                let points = t.iter().copied().zip(r.values).collect();
                let mut series = Series::line(s.label, r.source, points, color(i));
                if i > 0 {
                    series.style = Style::DASHED;
                }
                panel.series.push(series);
            }
            None => missing.push(s.var),
        }
    }
    if !missing.is_empty() {
        panel.note = Some(format!("not in this run: {}", missing.join(", ")));
    }
    Ok(panel)
}

/// `y` against `x` for every run (a trajectory, a state trajectory).
fn xy_panel(
    title: &str,
    runs: &[&RunLog],
    labels: &[String],
    x: Sig,
    y: Sig,
    equal: bool,
) -> Panel {
    let mut panel = Panel::new(title, x.label, y.label);
    let mut missing = Vec::new();
    for (i, run) in runs.iter().enumerate() {
        match (resolve(run, x), resolve(run, y)) {
            (Some(a), Some(b)) => {
                panel.x_label = axis_label(x.label, &a.unit);
                panel.y_label = axis_label(y.label, &b.unit);
                let points = a.values.into_iter().zip(b.values).collect();
                let source = format!("x: {}; y: {}", a.source, b.source);
                let mut line = Series::line(labels[i].clone(), source, points, color(i));
                line.style = Style::variant(i);
                panel.series.push(line);
            }
            _ => missing.push(run.label.as_str()),
        }
    }
    panel.equal_axes = equal;
    panel.note = missing_note(&missing);
    panel
}

/// The trajectory figure with equal scales and, where that makes the path flat (its
/// lateral extent under a fifth of its length), a second one with Y stretched.
fn trajectory_figures(key: &str, title: &str, runs: &[&RunLog], labels: &[String]) -> Vec<Figure> {
    let mut equal = Figure::new(
        format!("{key}_trajectory"),
        format!("{title}: vehicle trajectory"),
    );
    let panel = xy_panel("trajectory (equal scales)", runs, labels, X, Y, true);
    let (mut x, mut y) = (
        (f64::INFINITY, f64::NEG_INFINITY),
        (f64::INFINITY, f64::NEG_INFINITY),
    );
    for p in panel.series.iter().flat_map(|s| s.points.iter()) {
        if p.0.is_finite() && p.1.is_finite() {
            x = (x.0.min(p.0), x.1.max(p.0));
            y = (y.0.min(p.1), y.1.max(p.1));
        }
    }
    let flat = (y.1 - y.0) < 0.2 * (x.1 - x.0);
    // Equal scales: the figure as high as the data's aspect needs (within 60 to 1000 px
    // of plot height), not a mostly empty square, nor a flat path in a tall Y range. The
    // plot is the figure less about 180 px of width and 150 px of height (titles, ticks,
    // labels).
    if x.1 > x.0 && y.1 >= y.0 {
        let plot_width = f64::from(equal.size.0) - 180.0;
        let plot_height = (plot_width * (y.1 - y.0) / (x.1 - x.0)).clamp(60.0, 1000.0);
        equal.size.1 = (plot_height + 150.0) as u32;
        if plot_height >= 1000.0 {
            // A tall path: narrower instead.
            let width = 1000.0 * (x.1 - x.0) / (y.1 - y.0);
            equal.size.0 = (width + 180.0).clamp(400.0, f64::from(equal.size.0)) as u32;
        }
    }
    let mut panel = panel;
    if flat && panel.note.is_none() {
        // A legend in a low strip would raise its Y range many times the path's (and the
        // runs' lateral differences are a few pixels here): the stretched figure, same
        // colours and dashes, carries it.
        for s in &mut panel.series {
            s.legend = false;
        }
        panel.note = Some(format!(
            "legend and Y stretched: {key}_trajectory_stretched"
        ));
    }
    equal.panels.push(panel);
    let mut figures = vec![equal];
    if flat {
        let mut stretched = Figure::new(
            format!("{key}_trajectory_stretched"),
            format!("{title}: vehicle trajectory, Y stretched"),
        );
        stretched.panels.push(xy_panel(
            "trajectory (Y stretched: the scales differ)",
            runs,
            labels,
            X,
            Y,
            false,
        ));
        figures.push(stretched);
    }
    figures
}

fn axis_label(symbol: &str, unit: &str) -> String {
    if unit.is_empty() || unit == "1" {
        format!("{symbol} [-]")
    } else {
        format!("{symbol} [{unit}]")
    }
}

/// An experiment's key: the scenario name without its last `_part`
/// (`hw1_step_30kph` → `hw1_step`, `hw2_lp5` → `hw2`).
pub fn group_key(scenario: &str) -> &str {
    scenario.rsplit_once('_').map_or(scenario, |(head, _)| head)
}

/// Runs grouped by experiment, in the order first seen.
fn groups<'a>(runs: &[&'a RunLog]) -> Vec<(String, Vec<&'a RunLog>)> {
    let mut out: Vec<(String, Vec<&RunLog>)> = Vec::new();
    for run in runs {
        let key = group_key(&run.scenario).to_string();
        match out.iter_mut().find(|(k, _)| *k == key) {
            Some((_, members)) => members.push(run),
            None => out.push((key, vec![run])),
        }
    }
    out
}

/// Legend labels; where the plants' understeer gradients differ within the group (the
/// design experiments), each label says its K_us.
fn design_labels(runs: &[&RunLog]) -> Vec<String> {
    let k: Vec<Option<f64>> = runs.iter().map(|r| r.calculated("plant", "K_us")).collect();
    let differ = k.iter().flatten().any(|a| {
        k.iter()
            .flatten()
            .any(|b| (a - b).abs() > 1e-12 * a.abs().max(1e-12))
    });
    runs.iter()
        .zip(&k)
        .map(|(r, k)| match k {
            Some(k) if differ => {
                let deg_per_g = k.to_degrees() * cosim::units::STANDARD_GRAVITY;
                let deg_per_g = if deg_per_g.abs() < 5e-3 {
                    0.0
                } else {
                    deg_per_g
                };
                format!("{} (K_us = {deg_per_g:+.2} deg/g)", r.label)
            }
            _ => r.label.clone(),
        })
        .collect()
}

fn hw1_title(key: &str) -> String {
    match key {
        "hw1_step" => "HW1 item 1: step steer".to_string(),
        "hw1_lf" => "HW1 item 2: l_f designed for K_us, sine steer".to_string(),
        "hw1_split" => "HW1 item 3: C_f/C_r split designed for K_us, sine steer".to_string(),
        other => format!("HW1: {other}"),
    }
}

fn hw1(inputs: &[Input]) -> Result<Vec<Figure>, PlotError> {
    let runs = runs_of("hw1", inputs)?;
    let mut figures = Vec::new();
    for (key, members) in groups(&runs) {
        let labels = design_labels(&members);
        let title = hw1_title(&key);
        figures.push(beta_gamma_figure(&key, &title, &members, &labels)?);
        figures.extend(trajectory_figures(&key, &title, &members, &labels));
    }
    Ok(figures)
}

/// β and γ of every run, one panel each: the figure HW1 and HW2 both ask for.
fn beta_gamma_figure(
    key: &str,
    title: &str,
    members: &[&RunLog],
    labels: &[String],
) -> Result<Figure, PlotError> {
    let mut states = Figure::new(
        format!("{key}_beta_gamma"),
        format!("{title}: body slip angle and yaw rate"),
    );
    states.panels.push(variants_panel(
        "body slip angle",
        members,
        labels,
        BETA_DEG,
    )?);
    states
        .panels
        .push(variants_panel("yaw rate", members, labels, GAMMA_DEG)?);
    Ok(states)
}

fn hw2(inputs: &[Input]) -> Result<Vec<Figure>, PlotError> {
    let runs = runs_of("hw2", inputs)?;
    const CTRL: &[&str] = &["controller", "tracking"];
    let mut figures = Vec::new();
    for (key, members) in groups(&runs) {
        let labels: Vec<String> = members.iter().map(|r| r.label.clone()).collect();
        let title = if key == "hw2" {
            "HW2 lane keeping".to_string()
        } else {
            format!("HW2 lane keeping ({key})")
        };
        let mut errors = Figure::new(
            format!("{key}_errors"),
            format!("{title}: lateral position and preview errors"),
        );
        errors.panels.push(variants_panel(
            "lateral position error",
            &members,
            &labels,
            sig("y_r", CTRL, "m", "y_r"),
        )?);
        errors.panels.push(variants_panel(
            "preview distance error",
            &members,
            &labels,
            sig("e_L", CTRL, "m", "e_L"),
        )?);
        figures.push(errors);
        let mut steering = Figure::new(
            format!("{key}_steering"),
            format!("{title}: front steering angle"),
        );
        steering.panels.push(variants_panel(
            "front road-wheel angle",
            &members,
            &labels,
            sig("delta_f", CTRL, "deg", "δ_f"),
        )?);
        figures.push(steering);
        figures.push(beta_gamma_figure(&key, &title, &members, &labels)?);
        figures.extend(trajectory_figures(&key, &title, &members, &labels));
    }
    Ok(figures)
}

/// The β–β̇ and β–γ portraits of one phase-plane result.
pub fn phase_figure(pp: &PhasePlane, title_prefix: &str) -> Figure {
    let converged = (0..pp.trajectories.len())
        .filter(|&i| pp.converges(pp.trajectories[i].start))
        .count();
    let total = pp.trajectories.len();
    let mut figure = Figure::new(
        format!("{}_phase_plane", pp.scenario),
        format!(
            "{title_prefix} {}: {converged} of {total} starts converge in {} s",
            pp.label,
            cosim::display::format_number(pp.horizon_s)
        ),
    );
    figure.columns = 2;
    figure.size = (1600, 800);
    let name = |i: usize| pp.columns.get(i).map_or("?", |c| c.name.as_str());
    let unit = |i: usize| pp.columns.get(i).map_or("", |c| c.unit.as_str());
    let symbol = |n: &str| match n {
        "beta" => "β".to_string(),
        "gamma" => "γ".to_string(),
        "beta_dot" => "dβ/dt".to_string(),
        "gamma_dot" => "dγ/dt".to_string(),
        other => other.to_string(),
    };
    // Columns after start, β0, γ0: time, β, β̇, γ, γ̇ → values[0..4] = β, β̇, γ, γ̇.
    let axis = |k: usize| axis_label(&symbol(name(k + 1)), unit(k + 1));
    let grid = |k: usize| {
        let v: Vec<f64> = pp.trajectories.iter().map(|t| t.x0[k]).collect();
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        widen((lo, hi), 0.15)
    };
    // The β̇ view: the rates at the starts, where the field is largest on the grid.
    let rate_view = {
        let v: Vec<f64> = pp
            .trajectories
            .iter()
            .filter_map(|t| t.values[1].first().copied())
            .filter(|v| v.is_finite())
            .collect();
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        widen((lo, hi), 0.1)
    };
    for (title, y_index, y_view, equilibrium_y) in [
        (
            format!("{}–{} phase plane", symbol(name(1)), symbol(name(2))),
            1usize,
            rate_view,
            None,
        ),
        (
            format!("{}–{} phase plane", symbol(name(1)), symbol(name(3))),
            2usize,
            grid(1),
            Some(1usize),
        ),
    ] {
        let mut panel = Panel::new(title, axis(0), axis(y_index));
        panel.x_range = Some(grid(0));
        panel.y_range = Some(y_view);
        let mut first = [true, true];
        // Those that do not converge under everything; those that do over the markers, so
        // that a trajectory ending in a stable equilibrium is not hidden by its marker.
        let mut converging = Vec::new();
        for t in &pp.trajectories {
            let ok = pp.converges(t.start);
            let class = usize::from(!ok);
            let points = t.values[0]
                .iter()
                .copied()
                .zip(t.values[y_index].iter().copied())
                .collect();
            let mut s = Series::line(
                if ok {
                    format!("converges ({})", starts(converged))
                } else {
                    format!("does not converge ({})", starts(total - converged))
                },
                format!("{}: start {}", pp.path.display(), t.start),
                points,
                if ok { [31, 119, 180] } else { [214, 39, 40] },
            );
            s.style = if ok {
                Style::Line {
                    width: 2,
                    dash: Dash::Solid,
                }
            } else {
                Style::THIN
            };
            s.arrows = true;
            s.legend = first[class];
            first[class] = false;
            s.info = Some(json!({ "start": t.start, "x0": t.x0, "converges": ok }));
            if ok {
                converging.push(s);
            } else {
                panel.series.push(s);
            }
        }
        let starts: Vec<(f64, f64)> = pp
            .trajectories
            .iter()
            .filter_map(|t| Some((*t.values[0].first()?, *t.values[y_index].first()?)))
            .collect();
        let mut s = Series::line(
            "starts",
            format!("{}: first point of each start", pp.path.display()),
            starts,
            [90, 90, 90],
        );
        s.style = Style::Markers {
            shape: Marker::Circle,
            size: 3,
        };
        panel.series.push(s);
        for (i, e) in pp.equilibria.iter().enumerate() {
            let y = equilibrium_y.map_or(0.0, |k| e.state[k]);
            let mut s = Series::line(
                format!(
                    "{} (β = {}, γ = {})",
                    e.kind.replace('_', " "),
                    with_unit(e.state[0], unit(1)),
                    with_unit(e.state[1], unit(3))
                ),
                format!("{}: equilibria[{i}]", pp.path.display()),
                vec![(e.state[0], y)],
                if e.is_stable() {
                    [20, 140, 20]
                } else {
                    [0, 0, 0]
                },
            );
            s.style = Style::Markers {
                shape: if e.is_stable() {
                    Marker::Circle
                } else if e.kind == "saddle" {
                    Marker::Cross
                } else {
                    Marker::Triangle
                },
                size: 9,
            };
            panel.series.push(s);
        }
        panel.series.extend(converging);
        if converged == 0 && total > 0 {
            panel.note = Some(format!(
                "none of the {} converges in {} s",
                self::starts(total),
                cosim::display::format_number(pp.horizon_s)
            ));
        }
        figure.panels.push(panel);
    }
    figure
}

fn with_unit(x: f64, unit: &str) -> String {
    let n = cosim::display::format_number(x);
    if unit.is_empty() || unit == "1" {
        n
    } else {
        format!("{n} {unit}")
    }
}

fn starts(n: usize) -> String {
    if n == 1 {
        "1 start".to_string()
    } else {
        format!("{n} starts")
    }
}

fn widen(r: (f64, f64), share: f64) -> (f64, f64) {
    if !(r.0.is_finite() && r.1.is_finite()) {
        return (-1.0, 1.0);
    }
    let span = (r.1 - r.0).max(1e-9);
    (r.0 - share * span, r.1 + share * span)
}

fn hw3(inputs: &[Input]) -> Result<Vec<Figure>, PlotError> {
    inputs
        .iter()
        .map(|i| match i {
            Input::PhasePlane(p) => Ok(phase_figure(p, "HW3 phase plane")),
            Input::Run(r) => Err(PlotError::input(format!(
                "hw3 plots phase-plane folders (orchestrator phase-plane CONFIG); {} is a run log",
                r.path.display()
            ))),
        })
        .collect()
}

fn hw4(inputs: &[Input]) -> Result<Vec<Figure>, PlotError> {
    let mut figures = Vec::new();
    let runs: Vec<&RunLog> = inputs
        .iter()
        .filter_map(|i| match i {
            Input::Run(r) => Some(r),
            Input::PhasePlane(_) => None,
        })
        .collect();
    const CTRL: &[&str] = &["controller"];
    if !runs.is_empty() {
        let labels: Vec<String> = runs.iter().map(|r| r.label.clone()).collect();
        let mut signals = Figure::new(
            "hw4_signals",
            "HW4 vehicle stability control: 100 km/h, δ_f = const, μ drop",
        );
        signals.columns = 2;
        signals.size = (1600, 1200);
        signals.panels.push(variants_panel(
            "front steering angle",
            &runs,
            &labels,
            sig("delta_f", &["driver"], "deg", "δ_f"),
        )?);
        signals
            .panels
            .push(variants_panel("body slip angle", &runs, &labels, BETA_DEG)?);
        signals.panels.push(variants_panel(
            "friction coefficient",
            &runs,
            &labels,
            sig("mu", &["road"], "1", "μ"),
        )?);
        let mut yaw = variants_panel(
            "yaw rate (thin black dotted: desired)",
            &runs,
            &labels,
            GAMMA_DEG,
        )?;
        // γ_des in its own colour and dash, not a run's; once where every run has the same
        // (the legend then has one entry for it, not one per run).
        let mut desired: Vec<Series> = Vec::new();
        for (i, run) in runs.iter().enumerate() {
            if let Some(r) = resolve(run, sig("gamma_des", CTRL, "deg/s", "γ_des")) {
                let points = time(run)?.into_iter().zip(r.values).collect();
                let name = format!("{} γ_des", labels[i]);
                let mut s = Series::line(name, r.source, points, [0, 0, 0]);
                s.style = Style::Line {
                    width: 1,
                    dash: Dash::Dotted,
                };
                desired.push(s);
            }
        }
        if desired.windows(2).all(|w| w[0].points == w[1].points) {
            desired.truncate(1);
            if let Some(s) = desired.first_mut() {
                s.name = "γ_des (desired)".into();
            }
        }
        yaw.series.extend(desired);
        signals.panels.push(yaw);
        signals.panels.push(variants_panel(
            "control mode (0 off, 1 reaching, 2 boundary layer)",
            &runs,
            &labels,
            sig("mode", CTRL, "1", "mode"),
        )?);
        signals.panels.push(variants_panel(
            "yaw moment input",
            &runs,
            &labels,
            sig("M_z", CTRL, "N*m", "M_z"),
        )?);
        figures.push(signals);
        let mut states = Figure::new(
            "hw4_state_trajectory",
            "HW4 vehicle stability control: state trajectory",
        );
        states.panels.push(xy_panel(
            "β–γ state trajectory",
            &runs,
            &labels,
            BETA_DEG,
            GAMMA_DEG,
            false,
        ));
        figures.push(states);
    }
    for input in inputs {
        if let Input::PhasePlane(p) = input {
            figures.push(phase_figure(p, "HW4 closed-loop phase plane"));
        }
    }
    Ok(figures)
}

fn hw5(inputs: &[Input]) -> Result<Vec<Figure>, PlotError> {
    let runs = runs_of("hw5", inputs)?;
    const SCC: &[&str] = &["scc", "controller"];
    const V_P: Sig = sig("v_p", &["lead"], "km/h", "v_p (preceding)");
    let mut figures = Vec::new();
    for run in runs {
        // Problem 1 has no car ahead: no preceding speed, and a clearance that means
        // nothing (the controller's 0 m would read like a collision).
        let preceding = resolve(run, V_P).is_some();
        let mut f = Figure::new(
            format!("{}_signals", run.scenario),
            if preceding {
                format!("HW5 smart cruise control: {}", run.label)
            } else {
                format!(
                    "HW5 smart cruise control: {} (no preceding vehicle)",
                    run.label
                )
            },
        );
        f.columns = 2;
        f.size = (1600, 1200);
        let mut speeds = vec![
            sig("v", PLANT, "km/h", "v"),
            sig("v_set", &["driver"], "km/h", "v_set"),
        ];
        if preceding {
            speeds.push(V_P);
        }
        f.panels
            .push(signals_panel("speed", "speed [km/h]", run, &speeds)?);
        if preceding {
            f.panels.push(signals_panel(
                "clearance",
                "clearance [m]",
                run,
                &[
                    sig("clearance", SCC, "m", "clearance"),
                    sig("clearance_des", SCC, "m", "desired"),
                ],
            )?);
        }
        f.panels.push(signals_panel(
            "acceleration",
            "acceleration [m/s^2]",
            run,
            &[
                sig("a_x", PLANT, "m/s^2", "a_x"),
                sig("a_des", SCC, "m/s^2", "a_des"),
            ],
        )?);
        f.panels.push(signals_panel(
            "throttle",
            "throttle [%]",
            run,
            &[sig("throttle", SCC, "%", "throttle")],
        )?);
        f.panels.push(signals_panel(
            "brake pressure",
            "brake pressure [MPa]",
            run,
            &[sig("P_b", SCC, "MPa", "P_b")],
        )?);
        let mut gear = signals_panel("gear", "gear [-]", run, &[sig("gear", PLANT, "1", "gear")])?;
        gear.integer_y = true;
        f.panels.push(gear);
        figures.push(f);
    }
    Ok(figures)
}

#[cfg(test)]
mod tests {
    use super::group_key;

    #[test]
    fn experiments_group_by_name() {
        assert_eq!(group_key("hw1_step_30kph"), "hw1_step");
        assert_eq!(group_key("hw1_lf_us2"), "hw1_lf");
        assert_eq!(group_key("hw2_lp5"), "hw2");
        assert_eq!(group_key("lecture"), "lecture");
    }
}
