//! Phase-plane analysis: trajectories from a grid of initial states `(β₀, γ₀)`, the
//! equilibria of the vector field, and which starts converge to a stable one.
//!
//! Everything runs the scenario's own components in-process — open loop, or closed loop
//! with its controllers — one trajectory per grid start, spread over the machine's cores.
//! Results are collected by start index, so the files are byte-identical run after run.

use std::io::Write;
use std::path::{Path, PathBuf};

use cosim::Value;
use serde::Serialize;

use crate::equilibria::{self, Equilibrium};
use crate::parallel;
use hosting::in_process::InProcess;
use master::{self, ObserverError, StepObserver};
use observers::csv_log::push_number;
use scenario::phase_plane::PhasePlaneSpec;
use scenario::{ConfigErrors, Scenario};

pub const TRAJECTORIES_FILE: &str = "phase_plane.csv";

/// One trajectory's recorded points: `[t, β, β̇, γ, γ̇]`.
struct Trajectory {
    points: Vec<[f64; 5]>,
    error: Option<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Start {
    pub beta0: f64,
    pub gamma0: f64,
    pub final_beta: f64,
    pub final_gamma: f64,
    /// Index into `equilibria` of the stable equilibrium reached, if any.
    pub converged_to: Option<usize>,
    pub error: Option<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct PhasePlaneReport {
    pub scenario: String,
    pub config_hash: String,
    pub horizon_s: f64,
    pub tolerance: [f64; 2],
    pub equilibria: Vec<Equilibrium>,
    pub starts: Vec<Start>,
    pub converged: usize,
    pub total: usize,
}

/// Records every `record_every`-th step (and the last) of the plant's phase variables.
struct Recorder {
    plant: usize,
    columns: [usize; 4],
    every: u64,
    last: u64,
    points: Vec<[f64; 5]>,
}

impl StepObserver for Recorder {
    fn observe(&mut self, step: u64, time: f64, outputs: &[Vec<f64>]) -> Result<(), ObserverError> {
        if step.is_multiple_of(self.every) || step == self.last {
            let o = &outputs[self.plant];
            let c = self.columns;
            self.points.push([time, o[c[0]], o[c[1]], o[c[2]], o[c[3]]]);
        }
        Ok(())
    }
}

fn with_start(scenario: &Scenario, spec: &PhasePlaneSpec, x: [f64; 2]) -> Scenario {
    let mut s = scenario.clone();
    let parameters = &mut s.components[spec.plant].parameters;
    parameters.set(spec.axes[0].state, Value::Real(x[0]));
    parameters.set(spec.axes[1].state, Value::Real(x[1]));
    s.run.steps = spec.steps;
    s
}

fn output_index(scenario: &Scenario, spec: &PhasePlaneSpec, name: &str) -> usize {
    scenario.components[spec.plant]
        .description
        .output_index(name)
        .expect("validated with the config")
}

fn trajectory(scenario: &Scenario, spec: &PhasePlaneSpec, x0: [f64; 2]) -> Trajectory {
    let s = with_start(scenario, spec, x0);
    let [b, g] = &spec.axes;
    let mut recorder = Recorder {
        plant: spec.plant,
        columns: [b.state, b.rate, g.state, g.rate].map(|n| output_index(&s, spec, n)),
        every: spec.record_every,
        last: spec.steps,
        points: Vec::new(),
    };
    let error = match InProcess::new(&s, Default::default()) {
        Err(fault) => Some(fault.to_string()),
        Ok(mut backend) => master::run(&s, &mut backend, &mut recorder, &|| false)
            .stop
            .map(|e| e.to_string()),
    };
    Trajectory {
        points: recorder.points,
        error,
    }
}

/// Runs the analysis and writes its two files into `out_dir`.
pub fn analyse(
    scenario: &Scenario,
    spec: &PhasePlaneSpec,
    out_dir: &Path,
) -> std::io::Result<PhasePlaneReport> {
    let [b, g] = &spec.axes;
    let grid: Vec<[f64; 2]> = b
        .values()
        .into_iter()
        .flat_map(|beta| g.values().into_iter().map(move |gamma| [beta, gamma]))
        .collect();
    let trajectories = parallel::map(
        grid.len(),
        parallel::default_jobs(),
        |i| trajectory(scenario, spec, grid[i]),
        |_| {},
    );

    let (rate_b, rate_g) = (
        output_index(scenario, spec, b.rate),
        output_index(scenario, spec, g.rate),
    );
    let field = |x: [f64; 2]| -> Option<[f64; 2]> {
        let s = with_start(scenario, spec, x);
        let mut backend = InProcess::new(&s, Default::default()).ok()?;
        let out = backend.probe_at_start(&s, spec.plant).ok()?;
        let f = [out[rate_b], out[rate_g]];
        (f[0].is_finite() && f[1].is_finite()).then_some(f)
    };
    let newton_axis = |a: &scenario::phase_plane::Axis| -> Vec<f64> {
        let n = spec.newton_grid.max(1);
        (0..n)
            .map(|i| {
                if n == 1 {
                    0.0
                } else {
                    a.from + (a.to - a.from) * i as f64 / (n - 1) as f64
                }
            })
            .collect()
    };
    let mut newton_starts = vec![[0.0, 0.0]];
    for beta in newton_axis(b) {
        for gamma in newton_axis(g) {
            newton_starts.push([beta, gamma]);
        }
    }
    let equilibria = equilibria::find_all(&field, &newton_starts);

    let starts: Vec<Start> = grid
        .iter()
        .zip(&trajectories)
        .map(|(x0, t)| {
            let last = t
                .points
                .last()
                .copied()
                .unwrap_or([0.0, f64::NAN, 0.0, f64::NAN, 0.0]);
            let converged_to = equilibria.iter().position(|e| {
                e.kind.is_stable()
                    && (last[1] - e.state[0]).abs() <= b.tolerance
                    && (last[3] - e.state[1]).abs() <= g.tolerance
            });
            Start {
                beta0: x0[0],
                gamma0: x0[1],
                final_beta: last[1],
                final_gamma: last[3],
                converged_to: if t.error.is_some() {
                    None
                } else {
                    converged_to
                },
                error: t.error.clone(),
            }
        })
        .collect();

    write_trajectories(&out_dir.join(TRAJECTORIES_FILE), spec, &grid, &trajectories)?;
    let report = PhasePlaneReport {
        scenario: scenario.name.clone(),
        config_hash: scenario.config_hash.clone(),
        horizon_s: spec.steps as f64 * scenario.run.step_size,
        tolerance: [b.tolerance, g.tolerance],
        converged: starts.iter().filter(|s| s.converged_to.is_some()).count(),
        total: starts.len(),
        equilibria,
        starts,
    };
    let text = serde_json::to_string_pretty(&report).map_err(std::io::Error::other)?;
    std::fs::write(out_dir.join(engine::run_dir::PHASE_PLANE_FILE), text + "\n")?;
    Ok(report)
}

fn write_trajectories(
    path: &Path,
    spec: &PhasePlaneSpec,
    grid: &[[f64; 2]],
    trajectories: &[Trajectory],
) -> std::io::Result<()> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    let [b, g] = &spec.axes;
    writeln!(
        out,
        "start,{0}0 [rad],{1}0 [rad/s],time [s],{0} [rad],{2} [rad/s],{1} [rad/s],{3} [rad/s^2]",
        b.state, g.state, b.rate, g.rate
    )?;
    let mut line = String::new();
    for (i, (x0, t)) in grid.iter().zip(trajectories).enumerate() {
        for p in &t.points {
            line.clear();
            line.push_str(&i.to_string());
            for x in x0.iter().chain(p.iter()) {
                line.push(',');
                push_number(&mut line, *x);
            }
            line.push('\n');
            out.write_all(line.as_bytes())?;
        }
    }
    out.flush()
}

/// The phase planes a config asks for: its own, or one per variant of its `[sweep]` (a
/// steering angle, a speed …), each with the name of its results subfolder. `overrides`
/// (the command line's `--set`, with which `scenario` was loaded) come before each
/// variant's own.
pub fn planes_of(
    path: &Path,
    scenario: &Scenario,
    overrides: &[String],
) -> Result<Vec<(String, Scenario)>, ConfigErrors> {
    if scenario.sweep.is_empty() {
        return Ok(vec![(scenario.name.clone(), scenario.clone())]);
    }
    let mut planes = Vec::new();
    for variant in &scenario.sweep {
        if variant.scaled.is_some() {
            return Err(ConfigErrors(vec![scenario::ConfigError::new(
                None,
                "sweep.scale",
                format!(
                    "variant '{}' is scaled by a measurement: run it with `orchestrator sweep`, not as a phase plane",
                    variant.name
                ),
            )]));
        }
        let all: Vec<String> = overrides
            .iter()
            .chain(&variant.overrides)
            .cloned()
            .collect();
        let mut s = Scenario::load_with(path, &all).map_err(|e| e.in_variant(&variant.name))?;
        s.name = format!("{} ({})", scenario.name, variant.name);
        planes.push((format!("{}/{}", scenario.name, variant.name), s));
    }
    Ok(planes)
}

/// Analyses phase planes (from [`planes_of`]) into `out`: straight into it for one plane,
/// into one subfolder per plane, named as `planes_of` names them, for several.
pub fn analyse_planes(
    planes: &[(String, Scenario)],
    out: &Path,
) -> Result<Vec<PhasePlaneReport>, PhasePlaneError> {
    let several = planes.len() > 1;
    let mut reports = Vec::new();
    for (name, plane) in planes {
        let Some(spec) = &plane.phase_plane else {
            return Err(PhasePlaneError::NoGrid(plane.path.clone()));
        };
        let dir = if several {
            out.join(name)
        } else {
            out.to_path_buf()
        };
        let report = std::fs::create_dir_all(&dir)
            .and_then(|()| analyse(plane, spec, &dir))
            .map_err(|source| PhasePlaneError::Io { path: dir, source })?;
        reports.push(report);
    }
    Ok(reports)
}

/// Why a phase-plane study could not be made.
#[derive(Debug)]
pub enum PhasePlaneError {
    /// The config has no `[phase_plane]` table.
    NoGrid(PathBuf),
    /// A variant of its `[sweep]` is wrong.
    Config(ConfigErrors),
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

impl std::fmt::Display for PhasePlaneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PhasePlaneError::NoGrid(path) => {
                write!(f, "{}: no [phase_plane] table", path.display())
            }
            PhasePlaneError::Config(errors) => errors.fmt(f),
            PhasePlaneError::Io { path, source } => {
                write!(f, "cannot write {}: {source}", path.display())
            }
        }
    }
}

impl std::error::Error for PhasePlaneError {}

impl PhasePlaneReport {
    pub fn text(&self) -> String {
        let mut out = format!(
            "phase plane {}: {} of {} starts converge within {:?} of a stable equilibrium in {} s\n",
            self.scenario, self.converged, self.total, self.tolerance, self.horizon_s
        );
        for e in &self.equilibria {
            out.push_str(&format!(
                "  equilibrium beta = {:.6} rad, gamma = {:.6} rad/s: {:?}, eigenvalues {:.4}{:+.4}i, {:.4}{:+.4}i, residual {:.1e}\n",
                e.state[0], e.state[1], e.kind, e.eigenvalues.re[0], e.eigenvalues.im[0], e.eigenvalues.re[1], e.eigenvalues.im[1], e.residual
            ));
        }
        out
    }
}
