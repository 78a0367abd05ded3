//! A study's numbers and figures: each variant's `[sweep.metrics]` from its run folder
//! (the log read as every figure reads it, the verdicts from `summary.json`), and a
//! figure per metric over the study's numeric parameters.

use std::path::{Path, PathBuf};

use scenario::{Metric, MetricExpr};
use serde_json::{Map, Value as Json};
use studies::sweep::VariantOutcome;

use super::data::RunLog;
use super::error::PlotError;
use super::figure::{self, color, Figure, Format, Marker, Panel, Series, Style};

/// The value of one metric for a run folder.
pub fn metric_value(metric: &Metric, run: &RunLog) -> Result<Option<f64>, PlotError> {
    match &metric.expr {
        MetricExpr::Verdict(name) => {
            let summary = run.summary.as_ref().ok_or_else(|| {
                PlotError::input(format!("{}: no summary.json", run.path.display()))
            })?;
            let verdict = summary.verdicts.iter().find(|v| &v.name == name);
            Ok(verdict.and_then(|v| v.value).filter(|x| x.is_finite()))
        }
        MetricExpr::Signal {
            reduction,
            magnitude,
            signal,
        } => {
            let column = &run.data[run.find(signal)?];
            Ok(if *magnitude {
                let abs: Vec<f64> = column.iter().map(|x| x.abs()).collect();
                reduction.of(&abs)
            } else {
                reduction.of(column)
            })
        }
    }
}

/// Every metric of a run, by name: null where the run has no value (a verdict not
/// evaluated, an unreadable log).
pub fn metrics(metrics: &[Metric], run_dir: &Path) -> Map<String, Json> {
    let run = RunLog::load(run_dir).ok();
    metrics
        .iter()
        .map(|m| {
            let value = run
                .as_ref()
                .and_then(|r| metric_value(m, r).ok().flatten())
                .and_then(serde_json::Number::from_f64)
                .map_or(Json::Null, Json::Number);
            (m.name.clone(), value)
        })
        .collect()
}

/// How the variants were chosen, which decides how a figure joins their points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Design {
    /// Every combination: lines through the points of one parameter, one line per value
    /// of the others.
    Grid,
    /// Scattered points.
    Sample,
}

/// One figure per metric, `study_<metric>` in `out` (PNG, SVG and the JSON sidecar):
/// a panel per numeric parameter with the metric over it. Variants that did not
/// complete, or lack the metric, are left out; a metric no variant has gives no figure.
pub fn study_figures(
    outcomes: &[VariantOutcome],
    metric_names: &[String],
    design: Design,
    out: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let mut keys: Vec<&str> = Vec::new();
    for o in outcomes {
        for (k, v) in &o.parameters {
            if v.is_number() && !keys.contains(&k.as_str()) {
                keys.push(k);
            }
        }
    }
    let mut written = Vec::new();
    if keys.is_empty() {
        return Ok(written);
    }
    std::fs::create_dir_all(out)
        .map_err(|e| PlotError::output(format!("{}: cannot create: {e}", out.display())))?;
    for metric in metric_names {
        let points: Vec<(&VariantOutcome, f64)> = outcomes
            .iter()
            .filter_map(|o| Some((o, o.metrics.get(metric)?.as_f64()?)))
            .collect();
        if points.is_empty() {
            continue;
        }
        let mut fig = Figure::new(
            format!("study_{}", file_stem(metric)),
            format!(
                "{metric} over the study's parameters ({} variants)",
                points.len()
            ),
        );
        for key in &keys {
            fig.panels.push(panel(metric, key, &points, design));
        }
        fig.columns = if fig.panels.len() > 1 { 2 } else { 1 };
        if fig.panels.len() > 4 {
            fig.size = (
                fig.size.0,
                (fig.panels.len().div_ceil(2) as u32 * 360).min(4000),
            );
        }
        written.extend(figure::write(&fig, out, &[Format::Png, Format::Svg], None)?);
    }
    Ok(written)
}

/// The metric over `key`: for a grid, a line through the points that share the other
/// parameters' values (each a series named by them); for a sample, markers.
fn panel(metric: &str, key: &str, points: &[(&VariantOutcome, f64)], design: Design) -> Panel {
    let short = |k: &str| k.rsplit('.').next().unwrap_or(k).to_string();
    let mut p = Panel::new(format!("{metric} over {}", short(key)), short(key), metric);
    let x_of = |o: &VariantOutcome| o.parameters.get(key).and_then(Json::as_f64);
    let source = |o: &VariantOutcome| o.run_dir.display().to_string();
    match design {
        Design::Sample => {
            let xy: Vec<(f64, f64)> = points
                .iter()
                .filter_map(|(o, y)| Some((x_of(o)?, *y)))
                .collect();
            let mut s = Series::line(
                format!("{} samples", xy.len()),
                "sweep.json: parameters and metrics of each variant",
                xy,
                color(0),
            );
            s.style = Style::Markers {
                shape: Marker::Circle,
                size: 5,
            };
            p.series.push(s);
        }
        Design::Grid => {
            // Group by the other parameters' values, in the variants' order.
            let mut groups: Vec<Group> = Vec::new();
            for (o, y) in points {
                let Some(x) = x_of(o) else { continue };
                let label: Vec<String> = o
                    .parameters
                    .iter()
                    .filter(|(k, _)| *k != key)
                    .map(|(k, v)| format!("{}={}", short(k), shown(v)))
                    .collect();
                let label = label.join(", ");
                match groups.iter_mut().find(|g| g.0 == label) {
                    Some(g) => {
                        g.1.push((x, *y));
                        g.2.push(source(o));
                    }
                    None => groups.push((label, vec![(x, *y)], vec![source(o)])),
                }
            }
            for (i, (label, mut xy, runs)) in groups.into_iter().enumerate() {
                xy.sort_by(|a, b| a.0.total_cmp(&b.0));
                let name = if label.is_empty() {
                    metric.to_string()
                } else {
                    label
                };
                let line = Series::line(name.clone(), runs.join("; "), xy.clone(), color(i));
                let mut dots = Series::line(name, "the same points", xy, color(i));
                dots.style = Style::Markers {
                    shape: Marker::Circle,
                    size: 5,
                };
                dots.legend = false;
                p.series.push(line);
                p.series.push(dots);
            }
        }
    }
    p
}

/// The points of a grid that share the other parameters' values: their label, the
/// points, the run folders they come from.
type Group = (String, Vec<(f64, f64)>, Vec<String>);

fn shown(v: &Json) -> String {
    v.as_str().map_or_else(|| v.to_string(), str::to_string)
}

fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}
