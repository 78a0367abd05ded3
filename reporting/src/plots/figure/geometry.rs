//! Where things go on a panel, in data coordinates: its view, lines clipped to it and
//! thinned to what shows, arrowheads, and the legend's corner.

use super::model::{LegendAt, Panel};

/// Longest path drawn as one polygon in a bitmap.
const MAX_PATH_POINTS: usize = 256;
/// Shortest segment of a drawn line [px].
const THIN_PX: f64 = 1.5;
/// Share of the data's span added on each side of a panel's view.
const PADDING: f64 = 0.04;

/// The data's extent over every finite point of a panel's series, `((x0, x1), (y0, y1))`.
pub(super) fn data_ranges(panel: &Panel) -> ((f64, f64), (f64, f64)) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &panel.series {
        for &(px, py) in &s.points {
            if px.is_finite() && py.is_finite() {
                x = (x.0.min(px), x.1.max(px));
                y = (y.0.min(py), y.1.max(py));
            }
        }
    }
    (x, y)
}

/// A range with some room: padded by `pad` of its span, widened where it is a point.
fn padded(r: (f64, f64), pad: f64) -> (f64, f64) {
    if !(r.0.is_finite() && r.1.is_finite()) {
        return (0.0, 1.0);
    }
    let span = r.1 - r.0;
    if span <= f64::EPSILON * r.0.abs().max(r.1.abs()).max(1e-300) {
        let half = if r.0 == 0.0 { 1.0 } else { 0.1 * r.0.abs() };
        return (r.0 - half, r.1 + half);
    }
    (r.0 - pad * span, r.1 + pad * span)
}

/// The panel's view: fixed ranges, or the data's with padding; for equal axes, widened
/// so that one unit has the same length in pixels on both axes.
pub(super) fn view(panel: &Panel, plot_px: (u32, u32)) -> ((f64, f64), (f64, f64)) {
    let (dx, dy) = data_ranges(panel);
    let mut x = panel
        .x_range
        .unwrap_or_else(|| padded(dx, if panel.tight_x { 0.0 } else { PADDING }));
    let mut y = panel.y_range.unwrap_or_else(|| {
        if panel.integer_y && dy.0.is_finite() && dy.1.is_finite() {
            (dy.0.floor() - 0.5, dy.1.ceil() + 0.5)
        } else {
            padded(dy, PADDING)
        }
    });
    if panel.equal_axes && plot_px.0 > 0 && plot_px.1 > 0 {
        let per_px = ((x.1 - x.0) / plot_px.0 as f64).max((y.1 - y.0) / plot_px.1 as f64);
        let (cx, cy) = ((x.0 + x.1) / 2.0, (y.0 + y.1) / 2.0);
        let (hx, hy) = (
            per_px * plot_px.0 as f64 / 2.0,
            per_px * plot_px.1 as f64 / 2.0,
        );
        x = (cx - hx, cx + hx);
        y = (cy - hy, cy + hy);
    }
    (x, y)
}

/// The pieces of a polyline inside a rectangle: broken at non-finite points and where
/// the line leaves the view (plotters does not clip lines to the plotting area).
pub fn clip(points: &[(f64, f64)], x: (f64, f64), y: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut pieces: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let inside = |p: (f64, f64)| p.0 >= x.0 && p.0 <= x.1 && p.1 >= y.0 && p.1 <= y.1;
    let finite = |p: (f64, f64)| p.0.is_finite() && p.1.is_finite();
    let mut flush = |current: &mut Vec<(f64, f64)>| {
        if !current.is_empty() {
            pieces.push(std::mem::take(current));
        }
    };
    if points.len() == 1 && finite(points[0]) && inside(points[0]) {
        return vec![points.to_vec()];
    }
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        if !(finite(a) && finite(b)) {
            flush(&mut current);
            continue;
        }
        match clip_segment(a, b, x, y) {
            Some((p, q)) => {
                if current.last() != Some(&p) {
                    flush(&mut current);
                    current.push(p);
                }
                current.push(q);
                if q != b {
                    flush(&mut current);
                }
            }
            None => flush(&mut current),
        }
    }
    flush(&mut current);
    pieces
}

/// Drops the points of a polyline that lie within [`THIN_PX`] of the last point kept
/// (the first and last are always kept): they do not show, make an SVG huge, and
/// sub-pixel segments of a wide line are drawn faint.
pub fn thin(
    points: &[(f64, f64)],
    x: (f64, f64),
    y: (f64, f64),
    plot_px: (u32, u32),
) -> Vec<(f64, f64)> {
    let sx = f64::from(plot_px.0.max(1)) / (x.1 - x.0);
    let sy = f64::from(plot_px.1.max(1)) / (y.1 - y.0);
    let mut kept: Vec<(f64, f64)> =
        Vec::with_capacity(points.len().min(4 * plot_px.0 as usize + 2));
    for (i, p) in points.iter().enumerate() {
        let keep = match kept.last() {
            None => true,
            Some(q) => {
                i + 1 == points.len() || ((p.0 - q.0) * sx).hypot((p.1 - q.1) * sy) >= THIN_PX
            }
        };
        if keep {
            kept.push(*p);
        }
    }
    kept
}

/// Pieces of a polyline (sharing their end points) with no turn sharper than 90°
/// inside, and at most [`MAX_PATH_POINTS`] points each.
pub fn split_at_turns(
    points: &[(f64, f64)],
    x: (f64, f64),
    y: (f64, f64),
    plot_px: (u32, u32),
) -> Vec<Vec<(f64, f64)>> {
    let sx = f64::from(plot_px.0.max(1)) / (x.1 - x.0);
    let sy = f64::from(plot_px.1.max(1)) / (y.1 - y.0);
    let mut parts = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for &p in points {
        if current.len() >= 2 {
            let (a, b) = (current[current.len() - 2], current[current.len() - 1]);
            let u = ((b.0 - a.0) * sx, (b.1 - a.1) * sy);
            let v = ((p.0 - b.0) * sx, (p.1 - b.1) * sy);
            if u.0 * v.0 + u.1 * v.1 < 0.0 || current.len() >= MAX_PATH_POINTS {
                parts.push(std::mem::replace(&mut current, vec![b]));
            }
        }
        current.push(p);
    }
    if !current.is_empty() {
        parts.push(current);
    }
    parts
}

/// Liang–Barsky: the part of segment `a`–`b` inside the rectangle.
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    x: (f64, f64),
    y: (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x.0),
        (dx, x.1 - a.0),
        (-dy, a.1 - y.0),
        (dy, y.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    let at = |t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            (a.0 + t * dx, a.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// An arrowhead (a triangle, 12 px long, times `k`) where a polyline has covered 40 % of
/// its length in view, pointing along it; `None` for a line too short to show one.
pub fn arrowhead(
    points: &[(f64, f64)],
    x: (f64, f64),
    y: (f64, f64),
    plot_px: (u32, u32),
    k: f64,
) -> Option<Vec<(f64, f64)>> {
    let sx = f64::from(plot_px.0.max(1)) / (x.1 - x.0);
    let sy = f64::from(plot_px.1.max(1)) / (y.1 - y.0);
    let inside = |p: &(f64, f64)| p.0 >= x.0 && p.0 <= x.1 && p.1 >= y.0 && p.1 <= y.1;
    let px = |p: &(f64, f64)| ((p.0 - x.0) * sx, (p.1 - y.0) * sy);
    let visible: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.0.is_finite() && p.1.is_finite() && inside(p))
        .map(px)
        .collect();
    let length: f64 = visible
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
        .sum();
    if length < 30.0 * k {
        return None;
    }
    let mut walked = 0.0;
    for w in visible.windows(2) {
        let d = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
        walked += d;
        if walked >= 0.4 * length && d > 0.0 {
            let (ux, uy) = ((w[1].0 - w[0].0) / d, (w[1].1 - w[0].1) / d);
            let tip = w[1];
            let back = (tip.0 - 12.0 * k * ux, tip.1 - 12.0 * k * uy);
            let corners = [
                tip,
                (back.0 - 5.0 * k * uy, back.1 + 5.0 * k * ux),
                (back.0 + 5.0 * k * uy, back.1 - 5.0 * k * ux),
            ];
            return Some(
                corners
                    .iter()
                    .map(|c| (x.0 + c.0 / sx, y.0 + c.1 / sy))
                    .collect(),
            );
        }
    }
    None
}

/// What a panel was drawn as (for the sidecar): its axes' ranges and its legend's box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drawn {
    pub x_view: (f64, f64),
    pub y_view: (f64, f64),
    pub legend: Option<LegendBox>,
}

/// Where a panel's legend was drawn, in data coordinates, and how many points lie under
/// it (for the sidecar).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegendBox {
    pub corner: LegendAt,
    pub x: (f64, f64),
    pub y: (f64, f64),
    pub points_under: usize,
    /// Whether the y range was raised to make room for it above the data.
    pub headroom: bool,
}

/// Finite points of the panel's series inside the box.
fn points_inside(panel: &Panel, x: (f64, f64), y: (f64, f64)) -> usize {
    panel
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| p.0 >= x.0 && p.0 <= x.1 && p.1 >= y.0 && p.1 <= y.1)
        .count()
}

/// The legend's place: the first corner (as asked, else upper right, upper left, lower
/// right, lower left) whose box covers no point; where every corner covers some and the
/// y range is raised until the box fits above the data (or above a fixed range, to which
/// the lines stay clipped). `size` is the box in pixels, `plot_px` the plotting area.
pub(super) fn place_legend(
    panel: &Panel,
    xr: (f64, f64),
    yr: (f64, f64),
    plot_px: (u32, u32),
    size: (f64, f64),
) -> ((f64, f64), LegendBox) {
    let (pw, ph) = (f64::from(plot_px.0.max(1)), f64::from(plot_px.1.max(1)));
    let bounds = |corner: LegendAt, yr: (f64, f64)| {
        let left = matches!(corner, LegendAt::UpperLeft | LegendAt::LowerLeft);
        let upper = !matches!(corner, LegendAt::LowerLeft | LegendAt::LowerRight);
        let x_px = if left { 5.0 } else { pw - size.0 - 5.0 };
        let y_px = if upper { 5.0 } else { ph - size.1 - 5.0 };
        let (sx, sy) = ((xr.1 - xr.0) / pw, (yr.1 - yr.0) / ph);
        (
            (xr.0 + x_px * sx, xr.0 + (x_px + size.0) * sx),
            (yr.1 - (y_px + size.1) * sy, yr.1 - y_px * sy),
        )
    };
    // Only what is drawn counts: the points inside the view before any raising (a fixed
    // range's lines are clipped to it).
    let shown = yr;
    let make = |corner, yr, headroom| {
        let (x, y) = bounds(corner, yr);
        let under = (y.0.max(shown.0), y.1.min(shown.1));
        LegendBox {
            corner,
            x,
            y,
            points_under: if under.0 <= under.1 {
                points_inside(panel, x, under)
            } else {
                0
            },
            headroom,
        }
    };
    if panel.legend != LegendAt::Auto {
        return (yr, make(panel.legend, yr, false));
    }
    let order = [
        LegendAt::UpperRight,
        LegendAt::UpperLeft,
        LegendAt::LowerRight,
        LegendAt::LowerLeft,
    ];
    let tried: Vec<LegendBox> = order.iter().map(|&c| make(c, yr, false)).collect();
    if let Some(free) = tried.iter().find(|b| b.points_under == 0) {
        return (yr, *free);
    }
    let share = (size.1 + 10.0) / ph;
    if !panel.equal_axes && share < 0.6 {
        // Data top at most (1 - share) of the way up: y1 = (top - share·y0) / (1 - share);
        // a fixed range's top is where its lines are clipped.
        let top = match panel.y_range {
            Some(r) => r.1,
            None => data_ranges(panel).1 .1,
        };
        if top.is_finite() {
            let raised = (yr.0, ((top - share * yr.0) / (1.0 - share)).max(yr.1));
            let b = make(LegendAt::UpperRight, raised, true);
            if b.points_under == 0 {
                return (raised, b);
            }
        }
    }
    let best = tried
        .iter()
        .min_by_key(|b| b.points_under)
        .copied()
        .unwrap_or_else(|| make(LegendAt::UpperRight, yr, false));
    (yr, best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plots::figure::model::{color, Series};

    #[test]
    fn lines_are_clipped_to_the_view_and_broken_at_gaps() {
        let pts = [
            (0.0, 0.0),
            (2.0, 0.0),
            (2.0, 2.0),
            (0.5, 0.5),
            (f64::NAN, 1.0),
            (0.2, 0.2),
            (0.4, 0.4),
        ];
        let pieces = clip(&pts, (-1.0, 1.0), (-1.0, 1.0));
        assert_eq!(pieces[0], vec![(0.0, 0.0), (1.0, 0.0)]);
        assert_eq!(pieces[1], vec![(1.0, 1.0), (0.5, 0.5)]);
        assert_eq!(pieces[2], vec![(0.2, 0.2), (0.4, 0.4)]);
        assert_eq!(pieces.len(), 3);
    }

    #[test]
    fn paths_split_where_they_turn_back() {
        let pts = [(0.0, 0.0), (1.0, 0.0), (2.0, 0.1), (1.0, 0.2), (0.0, 0.3)];
        let parts = split_at_turns(&pts, (0.0, 2.0), (0.0, 2.0), (100, 100));
        assert_eq!(parts, vec![pts[..3].to_vec(), pts[2..].to_vec()]);
    }

    #[test]
    fn thinning_keeps_what_shows() {
        // 10 001 points along a line with one spike: the spike and the ends stay.
        let mut pts: Vec<(f64, f64)> = (0..=10_000).map(|i| (i as f64 / 10_000.0, 0.0)).collect();
        pts[5000].1 = 1.0;
        let kept = thin(&pts, (0.0, 1.0), (0.0, 1.0), (500, 500));
        assert!(kept.len() < 1100, "{}", kept.len());
        assert!(kept.contains(&(0.5, 1.0)));
        assert_eq!(kept.first(), pts.first());
        assert_eq!(kept.last(), pts.last());
    }

    #[test]
    fn equal_axes_give_one_scale() {
        let mut p = Panel::new("t", "X [m]", "Y [m]");
        p.equal_axes = true;
        p.series.push(Series::line(
            "a",
            "",
            vec![(0.0, 0.0), (100.0, 10.0)],
            color(0),
        ));
        let (x, y) = view(&p, (1000, 500));
        let sx = (x.1 - x.0) / 1000.0;
        let sy = (y.1 - y.0) / 500.0;
        assert!((sx - sy).abs() < 1e-12 * sx);
        assert!(x.0 <= 0.0 && x.1 >= 100.0 && y.0 <= 0.0 && y.1 >= 10.0);
    }
}
