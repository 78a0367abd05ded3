//! The `[phase_plane]` table: the grid of initial states a phase-plane analysis runs.

use cosim::Causality;

use crate::components::Resolved;
use crate::context::{join, Context};
use crate::document::{Entry, Node};
pub use crate::model::{Axis, PhasePlaneSpec};

/// The HW3 defaults: β and γ over ±1.5 with 0.25 spacing, 5 s, within 0.02 of the root.
const DEFAULT_RANGE: f64 = 1.5;
const DEFAULT_SPACING: f64 = 0.25;
const DEFAULT_HORIZON: f64 = 5.0;
const DEFAULT_TOLERANCE: f64 = 0.02;
const DEFAULT_RECORD_EVERY: i64 = 10;
const DEFAULT_NEWTON_GRID: i64 = 7;
/// The most steps a phase plane may run over all its trajectories: about an hour of one
/// core at a few tenths of a microsecond a step (the HW3 grid is 169 × 5000 ≈ 8.5e5).
const MAX_STEPS: f64 = 1e10;

const KEYS: &[&str] = &[
    "plant",
    "beta_range",
    "gamma_range",
    "beta_spacing",
    "gamma_spacing",
    "beta_tolerance",
    "gamma_tolerance",
    "horizon",
    "record_every",
    "newton_grid",
];

pub fn read(
    cx: &mut Context,
    entry: Option<&Entry>,
    components: &[Resolved],
    step_size: Option<f64>,
) -> Option<PhasePlaneSpec> {
    let entry = entry?;
    let table = cx.table(entry, "phase_plane")?;
    cx.check_keys(table, "phase_plane", KEYS);
    let key = |k: &str| join("phase_plane", k);
    let plant_name = match table.get("plant") {
        Some(e) => cx.string(&e.item, &key("plant"))?.to_string(),
        None => "plant".to_string(),
    };
    let Some(plant) = cx.component(&plant_name) else {
        cx.error(
            entry.key_origin,
            &key("plant"),
            format!("no component '{plant_name}' to vary"),
        );
        return None;
    };
    let description = &components[plant].spec.description;
    for (state, rate) in [("beta", "beta_dot"), ("gamma", "gamma_dot")] {
        let settable = description
            .variable(state)
            .is_some_and(|v| v.start_settable);
        let has_rate = description
            .variable(rate)
            .is_some_and(|v| v.causality == Causality::Output);
        if !settable || !has_rate {
            let message = format!(
                "'{plant_name}' ({}) needs a settable state '{state}' and an output '{rate}'",
                description.kind
            );
            cx.error(entry.key_origin, "phase_plane", message);
            return None;
        }
    }
    let number = |cx: &mut Context, k: &str, default: f64| -> Option<f64> {
        match table.get(k) {
            Some(e) => cx.number(&e.item, &key(k)),
            None => Some(default),
        }
    };
    let axis = |cx: &mut Context, state: &'static str, rate: &'static str| -> Option<Axis> {
        let range_key = format!("{state}_range");
        let (from, to) = match table.get(&range_key) {
            None => (-DEFAULT_RANGE, DEFAULT_RANGE),
            Some(e) => match &e.item.node {
                Node::Array(items) if items.len() == 2 => (
                    cx.number(&items[0], &key(&range_key))?,
                    cx.number(&items[1], &key(&range_key))?,
                ),
                _ => {
                    cx.error(e.item.origin, &key(&range_key), "must be [from, to]");
                    return None;
                }
            },
        };
        let spacing = number(cx, &format!("{state}_spacing"), DEFAULT_SPACING)?;
        let tolerance = number(cx, &format!("{state}_tolerance"), DEFAULT_TOLERANCE)?;
        let valid =
            from.is_finite() && to.is_finite() && to >= from && spacing > 0.0 && tolerance > 0.0;
        if !valid || (to - from) / spacing > 10_000.0 {
            let message = format!("needs from <= to, spacing > 0 (at most 10000 points) and tolerance > 0 for {state}");
            cx.error(entry.key_origin, "phase_plane", message);
            return None;
        }
        Some(Axis {
            state,
            rate,
            from,
            to,
            spacing,
            tolerance,
        })
    };
    let beta = axis(cx, "beta", "beta_dot")?;
    let gamma = axis(cx, "gamma", "gamma_dot")?;
    let horizon = number(cx, "horizon", DEFAULT_HORIZON)?;
    let integer = |cx: &mut Context, k: &str, default: i64| -> Option<i64> {
        match table.get(k).map(|e| (&e.item.node, e.item.origin)) {
            None => Some(default),
            Some((Node::Int(i), _)) if *i >= 1 => Some(*i),
            Some((_, origin)) => {
                cx.error(origin, &key(k), "must be a whole number >= 1");
                None
            }
        }
    };
    let record_every = integer(cx, "record_every", DEFAULT_RECORD_EVERY)? as u64;
    let newton_grid = integer(cx, "newton_grid", DEFAULT_NEWTON_GRID)? as usize;
    let h = step_size?;
    let steps = (horizon / h).round();
    if horizon.is_nan() || horizon <= 0.0 || ((horizon / h) - steps).abs() > 1e-6 * steps.max(1.0) {
        let message =
            format!("the horizon ({horizon} s) must be a positive whole number of steps of {h} s");
        cx.error(entry.key_origin, &key("horizon"), message);
        return None;
    }
    let trajectories = (beta.count() * gamma.count()) as f64;
    if trajectories * steps > MAX_STEPS {
        let message = format!(
            "{trajectories} trajectories of {steps} steps ({horizon} s of {h} s) are {:e} steps; at most {MAX_STEPS:e}",
            trajectories * steps
        );
        cx.error(entry.key_origin, &key("horizon"), message);
        return None;
    }
    Some(PhasePlaneSpec {
        plant,
        axes: [beta, gamma],
        steps: steps as u64,
        record_every,
        newton_grid: newton_grid.min(100),
    })
}
