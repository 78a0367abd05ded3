//! The JSON sidecar of a figure: what was drawn (series names, sources, point counts,
//! first/last/min/max values, legend boxes), so tests can check the data behind a figure
//! without looking at pixels.

use serde_json::{json, Value as Json};

use super::geometry::{data_ranges, Drawn};
use super::model::{legend_text, Figure, Series, Style};

fn finite_number(x: f64) -> Json {
    serde_json::Number::from_f64(x).map_or(Json::Null, Json::Number)
}

fn series_json(s: &Series) -> Json {
    let finite: Vec<&(f64, f64)> = s
        .points
        .iter()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let min = finite.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let max = finite.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    let mut j = json!({
        "name": s.name,
        "source": s.source,
        "points": s.points.len(),
        "finite_points": finite.len(),
        "x_first": s.points.first().map_or(Json::Null, |p| finite_number(p.0)),
        "x_last": s.points.last().map_or(Json::Null, |p| finite_number(p.0)),
        "y_first": s.points.first().map_or(Json::Null, |p| finite_number(p.1)),
        "y_last": s.points.last().map_or(Json::Null, |p| finite_number(p.1)),
        "y_min": finite_number(min),
        "y_max": finite_number(max),
        "style": match s.style {
            Style::Line { dash, .. } => dash.name(),
            Style::Markers { .. } => "markers",
        },
        "width": match s.style {
            Style::Line { width, .. } => width,
            Style::Markers { size, .. } => size,
        },
        "color": s.color,
        "legend": s.legend,
        "legend_text": s.legend.then(|| legend_text(s)),
        "identical_to": s.identical_to,
        "arrows": s.arrows,
    });
    if let (Some(info), Some(map)) = (&s.info, j.as_object_mut()) {
        map.insert("info".into(), info.clone());
    }
    j
}

pub(super) fn sidecar_json(figure: &Figure, files: &[String], drawn: &[Drawn]) -> Json {
    let panels: Vec<Json> = figure
        .panels
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let view = drawn.get(i);
            let legend = view.and_then(|d| d.legend).map(|b| {
                json!({
                    "corner": format!("{:?}", b.corner),
                    "x": [finite_number(b.x.0), finite_number(b.x.1)],
                    "y": [finite_number(b.y.0), finite_number(b.y.1)],
                    "points_under": b.points_under,
                    "headroom": b.headroom,
                })
            });
            let (x, y) = data_ranges(p);
            json!({
                "title": p.title,
                "x_label": p.x_label,
                "y_label": p.y_label,
                "equal_axes": p.equal_axes,
                "x_data_range": [finite_number(x.0), finite_number(x.1)],
                "y_data_range": [finite_number(y.0), finite_number(y.1)],
                // The axes' ranges as drawn (after equal scales and the legend's room).
                "x_view": view.map(|d| [finite_number(d.x_view.0), finite_number(d.x_view.1)]),
                "y_view": view.map(|d| [finite_number(d.y_view.0), finite_number(d.y_view.1)]),
                "note": p.note,
                "integer_y": p.integer_y,
                "legend_box": legend,
                "series": p.series.iter().map(series_json).collect::<Vec<_>>(),
            })
        })
        .collect();
    json!({
        "figure": figure.name,
        "title": figure.title,
        "size_px": [figure.size.0, figure.size.1],
        "files": files,
        "panels": panels,
    })
}
